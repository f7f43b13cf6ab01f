"""The batched SAC + encoder update: gradient routing, batching over tasks, the NaN guard, bf16."""

from __future__ import annotations

import pytest
import torch

from agents.mrpl_learner import LOSS_NAMES, MRPLLearner, NonFiniteLossError, Scales
from agents.replay import COLUMNS, ROW_DIM

torch.set_num_threads(1)


def _learner(amp: bool = False, clip_aware: bool = True, **overrides) -> MRPLLearner:
    settings = {
        "latent_size": 3,
        "policy_hidden": (32, 32),
        "critic_hidden": (32, 32),
        "encoder_hidden": (24, 24),
        "lr": 3e-4,
        "gamma": 0.99,
        "tau": 0.005,
        "kl_weight": 0.1,
        "policy_mean_reg": 1e-3,
        "policy_std_reg": 1e-3,
        "clip_aware_critic": clip_aware,
        "amp_bf16": amp,
        "scales": Scales(100.0, 0.002, 100.0),
        "generator": torch.Generator().manual_seed(0),
        "device": torch.device("cpu"),
    }
    return MRPLLearner(**{**settings, **overrides})


def _rows(tasks: int, n: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    rows = torch.randn(tasks, n, ROW_DIM, generator=g) * 0.01
    rows[..., COLUMNS["done"]] = (torch.rand(tasks, n, 1, generator=g) < 0.1).float()
    rows[..., COLUMNS["reward"]] = -rows[..., COLUMNS["obs"]].norm(dim=-1, keepdim=True)
    return rows


def _noise(tasks: int, batch: int, seed: int = 1) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return torch.randn(tasks, 3, generator=g), torch.randn(tasks * batch, 3, generator=g)


def _grads(learner: MRPLLearner, loss: torch.Tensor) -> dict[str, list[torch.Tensor]]:
    nets = {"encoder": learner.encoder, "policy": learner.policy, "qf": learner.qf, "vf": learner.vf}
    out = {}
    for name, net in nets.items():
        params = list(net.parameters())
        grads = torch.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
        out[name] = [torch.zeros_like(p) if g is None else g for p, g in zip(params, grads, strict=True)]
    return out


def test_one_backward_gives_each_network_its_own_objective() -> None:
    """Summed losses + one backward == J_q (eq. 4) for TEN, J_Q for the critics, J_V for V, J_pi for
    the actor."""
    learner = _learner()
    rl, ctx = _rows(3, 16, 0), _rows(3, 12, 1)
    losses, _ = learner.losses(rl, ctx, *_noise(3, 16))
    qf, vf, pol, kl, _ = losses
    total = _grads(learner, losses.sum())
    expected = {
        "encoder": _grads(learner, qf + kl)["encoder"],
        "policy": _grads(learner, pol)["policy"],
        "qf": _grads(learner, qf)["qf"],
        "vf": _grads(learner, vf)["vf"],
    }
    for name in total:
        for got, want in zip(total[name], expected[name], strict=True):
            assert torch.allclose(got, want, atol=1e-6), name
    # The encoder really is trained through the critic loss, and the actor never moves the critics.
    assert any(g.abs().sum() > 0 for g in _grads(learner, qf)["encoder"])
    assert all(g.abs().sum() == 0 for g in _grads(learner, pol)["qf"])
    assert all(g.abs().sum() == 0 for g in _grads(learner, pol)["encoder"])


def test_meta_batch_is_one_pass_equal_to_the_per_task_loop() -> None:
    """Algorithm 1 lines 18-23 task by task, summed, equal the flattened batched losses."""
    learner = _learner()
    tasks, batch = 4, 8
    rl, ctx = _rows(tasks, batch, 2), _rows(tasks, 10, 3)
    z_noise, a_noise = _noise(tasks, batch)
    batched, _ = learner.losses(rl, ctx, z_noise, a_noise)
    per_task = torch.stack(
        [
            learner.losses(
                rl[t : t + 1], ctx[t : t + 1], z_noise[t : t + 1], a_noise[t * batch : (t + 1) * batch]
            )[0]
            for t in range(tasks)
        ]
    )
    names = list(LOSS_NAMES)
    for k in ("qf_loss", "vf_loss", "policy_loss"):  # means over rows: the mean of per-task means
        assert torch.allclose(batched[names.index(k)], per_task[:, names.index(k)].mean(), atol=1e-5), k
    kl = names.index("kl_loss")
    assert torch.allclose(batched[kl], per_task[:, kl].sum(), atol=1e-5)


def test_update_changes_parameters_and_soft_updates_the_target() -> None:
    learner = _learner()
    before = [p.detach().clone() for p in learner.policy.parameters()]
    target_before = [p.detach().clone() for p in learner.target_vf.parameters()]
    out = learner.update(_rows(2, 16, 4), _rows(2, 16, 5), torch.Generator().manual_seed(0))
    assert set(LOSS_NAMES) <= set(out)
    assert any(not torch.equal(a, b) for a, b in zip(before, learner.policy.parameters(), strict=True))
    # target <- (1 - tau) target + tau V, with V just stepped
    for t0, t1, v in zip(target_before, learner.target_vf.parameters(), learner.vf.parameters(), strict=True):
        assert torch.allclose(t1, 0.995 * t0 + 0.005 * v.detach(), atol=1e-7)


def test_non_finite_loss_raises_before_any_parameter_changes() -> None:
    learner = _learner()
    before = {k: v.clone() for k, v in learner.policy.state_dict().items()}
    rl = _rows(2, 16, 6)
    rl[0, 3, COLUMNS["reward"]] = float("inf")
    with pytest.raises(NonFiniteLossError, match="qf_loss"):
        learner.update(rl, _rows(2, 16, 7), torch.Generator().manual_seed(0))
    assert all(torch.equal(before[k], v) for k, v in learner.policy.state_dict().items())


def test_clip_aware_critic_sees_the_executed_residual() -> None:
    """Where pi_H alone saturates the action range, the residual that can act is clipped with it."""
    learner = _learner(clip_aware=True)
    rl = _rows(1, 64, 8)
    rl[..., COLUMNS["base"]] = 0.004  # pi_H = +2 limits: any positive residual is clipped away
    a, b = (
        learner.losses(rl, _rows(1, 8, 9), *_noise(1, 64))[0],
        _learner(clip_aware=False).losses(rl, _rows(1, 8, 9), *_noise(1, 64))[0],
    )
    assert not torch.allclose(a[2], b[2])  # the actor's objective differs
    assert torch.allclose(a[0], b[0])  # the critics' targets do not depend on it


def test_bf16_autocast_losses_track_float32() -> None:
    rl, ctx = _rows(2, 32, 10), _rows(2, 32, 11)
    noise = _noise(2, 32)
    f32, _ = _learner(amp=False).losses(rl, ctx, *noise)
    bf16, _ = _learner(amp=True).losses(rl, ctx, *noise)
    assert bf16.dtype == torch.float32
    assert torch.allclose(f32, bf16, rtol=0.05, atol=0.05)


def test_learned_temperature_tracks_the_target_entropy() -> None:
    """With a target entropy far below the policy's, alpha falls; without one it stays at 1."""
    fixed = _learner()
    learner = _learner(lr=1e-2, target_entropy=-30.0)
    g = torch.Generator().manual_seed(0)
    for i in range(5):
        out = learner.update(_rows(2, 16, 20 + i), _rows(2, 16, 40 + i), g)
        fixed.update(_rows(2, 16, 20 + i), _rows(2, 16, 40 + i), g)
    assert out["alpha"] < 1.0 and float(fixed.log_alpha) == 0.0
    losses, _ = learner.losses(_rows(2, 16, 3), _rows(2, 16, 4), *_noise(2, 16))
    grads = torch.autograd.grad(losses[LOSS_NAMES.index("alpha_loss")], [learner.log_alpha])
    assert grads[0] != 0
