"""One MRPL update against a plain reference: the paper's eqs. 3-9 written out network by network.

The learner forms every loss from one set of batched passes (twin Q as one ensemble, all tasks
flattened into one batch) and takes one backward pass over their sum. The reference here does the
straightforward thing instead: Q1 and Q2 as separate MLPs built from the ensemble's member
weights, each network's gradient taken from its own objective alone, in float64, then Adam and the
soft target update by the textbook formulas. From the same parameters, batch and noise, the
learner's gradients and parameter changes must match to float32 rounding.
"""

from __future__ import annotations

import torch

from agents.mrpl_learner import MRPLLearner, Scales
from agents.networks import LOG_STD_MAX, LOG_STD_MIN, VAR_MIN
from agents.replay import COLUMNS, ROW_DIM

TASKS, BATCH, CONTEXT_ROWS, LATENT = 3, 16, 12, 4
SETTINGS = {
    "gamma": 0.9,
    "tau": 0.005,
    "kl_weight": 0.1,
    "policy_mean_reg": 1e-3,
    "policy_std_reg": 1e-3,
    "lr": 3e-4,
    "target_entropy": -3.0,
}
SCALES = Scales(position=100.0, action_limit=0.002, reward_scale=300.0)


def _learner() -> MRPLLearner:
    return MRPLLearner(
        latent_size=LATENT,
        policy_hidden=(32, 32),
        critic_hidden=(32, 32),
        encoder_hidden=(24, 24, 24),
        clip_aware_critic=True,
        amp_bf16=False,
        scales=SCALES,
        generator=torch.Generator().manual_seed(0),
        device=torch.device("cpu"),
        **SETTINGS,
    )


def _rows(n: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    rows = torch.randn(TASKS, n, ROW_DIM, generator=g) * 0.002
    rows[..., COLUMNS["done"]] = (torch.rand(TASKS, n, 1, generator=g) < 0.2).float()
    rows[..., COLUMNS["reward"]] = -rows[..., COLUMNS["obs"]].norm(dim=-1, keepdim=True)
    rows[..., COLUMNS["base"]] = torch.rand(TASKS, n, 3, generator=g) * 0.006 - 0.003  # some saturate
    return rows


def _mlp(x: torch.Tensor, weights: list[torch.Tensor], biases: list[torch.Tensor]) -> torch.Tensor:
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        x = x @ w + b
        if i < len(weights) - 1:
            x = torch.relu(x)
    return x


def _net(module, member: int | None = None) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Float64 leaf copies of a network's (weights, biases); one member of an ensemble."""

    def leaf(p):
        p = p.detach()[member] if member is not None else p.detach()
        return p.double().clone().requires_grad_(True)

    return [leaf(w) for w in module.weights], [leaf(b).reshape(-1) for b in module.biases]


def reference_step(learner: MRPLLearner, rl: torch.Tensor, ctx: torch.Tensor, seed: int, **changed):
    """Per-network gradients of each network's own objective, in float64, from the learner's weights
    (``changed`` alters settings of the reference only: a wrong update, for the negative control)."""
    cfg = {**SETTINGS, **changed}
    g = torch.Generator().manual_seed(seed)
    z_noise = torch.randn(TASKS, LATENT, generator=g).double()
    a_noise = torch.randn(TASKS * BATCH, 3, generator=g).double()
    enc, pol, v, vt = (
        _net(learner.encoder.net),
        _net(learner.policy.net),
        _net(learner.vf),
        _net(learner.target_vf),
    )
    q = [_net(learner.qf, m) for m in range(2)]
    log_alpha = learner.log_alpha.detach().double().clone().requires_grad_(True)
    pos, lim = SCALES.position, SCALES.action_limit

    # eq. 3: each context row a Gaussian factor, the posterior their normalised product, per task
    c = ctx.double()
    context = torch.cat([c[..., 0:3] * pos, c[..., 3:6] / lim, c[..., 6:7] * pos, c[..., 7:10] * pos], -1)
    mus, kls = [], []
    for t in range(TASKS):
        out = _mlp(context[t], *enc)
        mu_n, var_n = out[:, :LATENT], torch.nn.functional.softplus(out[:, LATENT:]).clamp_min(VAR_MIN)
        var = 1.0 / (1.0 / var_n).sum(0)
        mu = var * (mu_n / var_n).sum(0)
        mus.append(mu + var.sqrt() * z_noise[t])
        kls.append(0.5 * (var + mu**2 - 1.0 - var.log()).sum())
    z = torch.stack(mus).repeat_interleave(BATCH, 0)
    kl = torch.stack(kls).sum()

    r = rl.double().reshape(TASKS * BATCH, ROW_DIM)
    obs, action = r[:, 0:3] * pos, r[:, 3:6] / lim
    reward, next_obs = r[:, 6:7] * SCALES.reward_scale, r[:, 7:10] * pos
    done, base = r[:, 10:11], r[:, 11:14] / lim

    # eqs. 5-6: the twin critics at the stored actions, bootstrapped from the target V
    with torch.no_grad():
        target = reward + (1.0 - done) * cfg["gamma"] * _mlp(torch.cat([next_obs, z], -1), *vt)
    q_sa = [_mlp(torch.cat([obs, action, z], -1), *q[m]) for m in range(2)]
    j_q = sum(((qm - target) ** 2).mean() for qm in q_sa)

    # the actor's fresh, reparameterised sample (tanh-Gaussian), z not trained through it
    zf = z.detach()
    out = _mlp(torch.cat([obs, zf], -1), *pol)
    mean, log_std = out[:, :3], out[:, 3:].clamp(LOG_STD_MIN, LOG_STD_MAX)
    pre = mean + log_std.exp() * a_noise
    new_action = torch.tanh(pre)
    normal = torch.distributions.Normal(mean, log_std.exp())
    log_pi = (normal.log_prob(pre) - torch.log(1.0 - new_action**2)).sum(-1, keepdim=True)
    executed = (base + new_action).clamp(-1.0, 1.0) - base
    frozen = [([w.detach() for w in ws], [b.detach() for b in bs]) for ws, bs in q]
    q_new = torch.min(*[_mlp(torch.cat([obs, executed, zf], -1), *frozen[m]) for m in range(2)])
    alpha = log_alpha.detach().exp()

    j_v = ((_mlp(torch.cat([obs, zf], -1), *v) - (q_new - alpha * log_pi).detach()) ** 2).mean()  # eqs. 7-8
    j_pi = (
        (alpha * log_pi - q_new).mean()  # eq. 9
        + cfg["policy_mean_reg"] * (mean**2).mean()
        + cfg["policy_std_reg"] * (log_std**2).mean()
    )
    j_alpha = -(log_alpha * (log_pi.detach() + cfg["target_entropy"])).mean()
    j_enc = j_q + cfg["kl_weight"] * kl  # eq. 4: the encoder through the critics plus the KL

    def grads(loss, ws_bs):
        params = [p for group in ws_bs for p in group]
        return list(torch.autograd.grad(loss, params, retain_graph=True))

    return {
        "encoder": grads(j_enc, enc),
        "policy": grads(j_pi, pol),
        "qf": [
            torch.stack(pair)
            for pair in zip(*[grads(j_q, q[m]) for m in range(2)], strict=True)  # members stacked
        ],
        "vf": grads(j_v, v),
        "log_alpha": grads(j_alpha, ([log_alpha],)),
    }


def _learner_params(learner: MRPLLearner) -> dict[str, list[torch.Tensor]]:
    def flat(ws, bs):
        return [*ws, *bs]

    return {
        "encoder": flat(learner.encoder.net.weights, learner.encoder.net.biases),
        "policy": flat(learner.policy.net.weights, learner.policy.net.biases),
        "qf": flat(learner.qf.weights, learner.qf.biases),
        "vf": flat(learner.vf.weights, learner.vf.biases),
        "log_alpha": [learner.log_alpha],
    }


def _close(got: torch.Tensor, want: torch.Tensor, rtol: float) -> bool:
    """Agreement relative to the tensor's largest entry (float32 rounding of sums of many terms)."""
    got = got.detach().double().reshape(want.shape)
    scale = want.abs().max().clamp_min(1e-12)
    return bool(((got - want).abs().max() / scale) < rtol)


def _update_and_compare(**changed) -> list[str]:
    learner = _learner()
    rl, ctx = _rows(BATCH, 1), _rows(CONTEXT_ROWS, 2)
    params = _learner_params(learner)
    before = {k: [p.detach().double().clone() for p in ps] for k, ps in params.items()}
    target_before = [p.detach().double().clone() for p in learner.target_vf.parameters()]
    want = reference_step(learner, rl, ctx, seed=7, **changed)
    learner.update(rl, ctx, torch.Generator().manual_seed(7))

    bad = []
    lr, eps = SETTINGS["lr"], 1e-8
    for name, ps in params.items():
        for i, (p, g_ref, p0) in enumerate(zip(ps, want[name], before[name], strict=True)):
            g_ref = g_ref.reshape(p.shape)
            if not _close(p.grad, g_ref, 1e-4):
                bad.append(f"{name}[{i}] gradient")
            # Adam's first step on the learner's own gradient: bias-corrected m = g, v = g^2
            g = p.grad.double()
            step = -lr * g / (g.abs() + eps)
            if not _close(p.detach().double() - p0, step, 1e-3):
                bad.append(f"{name}[{i}] parameter change")
    tau = SETTINGS["tau"]
    for t0, t1, v in zip(target_before, learner.target_vf.parameters(), learner.vf.parameters(), strict=True):
        if not _close(t1.detach(), (1 - tau) * t0 + tau * v.detach().double(), 1e-6):
            bad.append("target V soft update")
    return bad


def test_one_update_matches_the_plain_reference() -> None:
    torch.set_num_threads(1)
    base = _rows(BATCH, 1)[..., COLUMNS["base"]] / SCALES.action_limit
    assert (base.abs() > 0.9).any()  # pi_H near the limit: the clip-aware critic's branch is exercised
    assert _update_and_compare() == []


def test_the_comparison_catches_a_wrong_update() -> None:
    """The same comparison against a reference with another discount or KL weight flags the networks
    those settings reach, and only them."""
    torch.set_num_threads(1)
    gamma = _update_and_compare(gamma=0.5)
    assert any(b.startswith("qf") for b in gamma) and not any(b.startswith("policy") for b in gamma)
    kl = _update_and_compare(kl_weight=0.2)
    assert kl and all(b.startswith("encoder") for b in kl)
