"""Correctness of MAML's pieces on small problems built here (no environment needed).

The meta-gradient test is the central one: the gradient of the post-adaptation TRPO surrogate
with respect to the *initial* parameters, taken by autograd through the functional inner step,
must equal a central finite difference of that same function in float64 -- which only holds
when the second-order terms (the inner loss's Hessian) are included; the first-order
approximation is shown to miss it on the same problem.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from agents.maml_objective import OuterTask, adapt, inner_loss, outer_task, outer_terms
from agents.maml_policy import (
    GaussianMLP,
    Params,
    SampledGaussianPolicy,
    censored_log_prob,
    detached_params,
    gaussian_kl,
)
from agents.maml_returns import (
    LinearFeatureBaseline,
    TaskBatch,
    baseline_features,
    discounted_cumsum,
    gae_advantages,
)
from agents.trpo import TRPOSettings, assign, conjugate_gradient, flat, trpo_step

torch.set_num_threads(1)
F64 = torch.float64


def _module(seed: int = 0, hidden: tuple[int, ...] = (8,), activation: str = "tanh") -> GaussianMLP:
    g = torch.Generator().manual_seed(seed)
    return GaussianMLP(3, 3, hidden, activation, 0.6, g, F64)


def _batch(seed: int, n: int = 40) -> TaskBatch:
    """A fixed batch: scaled states, normalised actions (a fifth of them clipped), advantages."""
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(n, 3, generator=g, dtype=F64)
    actions = torch.clamp(torch.randn(n, 3, generator=g, dtype=F64) * 0.8, -1.0, 1.0)
    actions[: n // 5, 0] = 1.0
    actions[n // 5 : 2 * n // 5, 1] = -1.0
    adv = torch.randn(n, generator=g, dtype=F64)
    return TaskBatch(obs, actions, (adv - adv.mean()) / adv.std(), None)


def _leaf(params: Params) -> Params:
    return {k: v.detach().clone().requires_grad_(True) for k, v in params.items()}


# -- the censored Gaussian -----------------------------------------------------------------------


@pytest.mark.parametrize(("mean", "std"), [(0.3, 0.5), (-0.9, 1.2), (0.95, 0.2)])
def test_censored_likelihood_is_a_probability_distribution(mean: float, std: float) -> None:
    """Interior density integrates, with the two bound masses, to 1 (one dimension at a time)."""
    m = torch.full((1, 3), mean, dtype=F64)
    ls = torch.full((3,), math.log(std), dtype=F64)
    grid = torch.linspace(-1 + 2e-6, 1 - 2e-6, 200001, dtype=F64)
    u = grid[:, None].expand(-1, 3).contiguous()
    dens = torch.exp(censored_log_prob(m.expand_as(u), ls, u) / 3)  # equal dims: the cube root
    interior = torch.trapezoid(dens, grid)
    upper = torch.exp(censored_log_prob(m, ls, torch.ones(1, 3, dtype=F64)) / 3)
    lower = torch.exp(censored_log_prob(m, ls, -torch.ones(1, 3, dtype=F64)) / 3)
    assert float(interior + upper + lower) == pytest.approx(1.0, abs=1e-5)


def test_gaussian_kl_matches_torch_distributions() -> None:
    g = torch.Generator().manual_seed(1)
    mp, mq = torch.randn(5, 3, generator=g, dtype=F64), torch.randn(5, 3, generator=g, dtype=F64)
    sp, sq = torch.randn(3, generator=g, dtype=F64) * 0.3, torch.randn(3, generator=g, dtype=F64) * 0.3
    ours = gaussian_kl(mp, sp.expand_as(mp), mq, sq.expand_as(mq))
    p = torch.distributions.Normal(mp, sp.exp())
    q = torch.distributions.Normal(mq, sq.exp())
    ref = torch.distributions.kl_divergence(p, q).sum(-1)
    torch.testing.assert_close(ours, ref)


def test_sampled_policy_respects_limit_and_is_seeded() -> None:
    module = _module()
    params = detached_params(module)

    def run(seed: int) -> np.ndarray:
        pol = SampledGaussianPolicy(module, {None: params}, torch.Generator().manual_seed(seed), 500.0, 0.002)
        pol.reset([3, 3, 5, 7])
        obs = np.random.default_rng(0).normal(0, 0.01, size=(4, 3))
        return np.stack([pol.act(obs, t) for t in range(20)])

    a, b, c = run(0), run(0), run(1)
    assert np.max(np.abs(a)) <= 0.002
    assert np.any(np.abs(a) == 0.002), "a wide Gaussian must sometimes be clipped to the limit"
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_sampled_policy_uses_each_tasks_parameters() -> None:
    """Rows of a task act with that task's parameters (seen through a shifted output bias)."""
    module = _module()
    base = detached_params(module)
    shifted = {k: v.clone() for k, v in base.items()}
    last_bias = [k for k in shifted if k.endswith("bias")][-1]
    shifted[last_bias] += 50.0  # tanh saturates: the mean is +1, so all actions clip to +limit
    shifted["log_std"] = torch.full((3,), -60.0, dtype=F64)
    pol = SampledGaussianPolicy(
        module, {None: base, 9: shifted}, torch.Generator().manual_seed(0), 500.0, 0.002
    )
    pol.reset([1, 9, 2, 9])
    act = pol.act(np.zeros((4, 3)), 0)
    np.testing.assert_array_equal(act[[1, 3]], np.full((2, 3), 0.002))
    assert not np.all(act[[0, 2]] == 0.002)
    with pytest.raises(KeyError, match="no policy parameters for task 4"):
        SampledGaussianPolicy(module, {9: shifted}, torch.Generator(), 500.0, 0.002).reset([4])


# -- returns, baseline, GAE ---------------------------------------------------------------------


def test_discounted_cumsum_and_gae() -> None:
    r = np.array([1.0, -2.0, 3.0, 0.5])
    v = np.array([0.3, -0.1, 0.7, 0.2])
    gamma = 0.9
    ret = discounted_cumsum(r, gamma)
    assert ret[0] == pytest.approx(1 - 2 * 0.9 + 3 * 0.81 + 0.5 * 0.729)
    np.testing.assert_allclose(gae_advantages(r, v, gamma, 1.0), ret - v)  # lambda 1: MC minus baseline
    td = r + gamma * np.append(v[1:], 0.0) - v
    np.testing.assert_allclose(gae_advantages(r, v, gamma, 0.0), td)  # lambda 0: one-step TD error


def test_linear_baseline_recovers_a_function_in_its_span() -> None:
    rng = np.random.default_rng(0)
    feats = [baseline_features(rng.normal(size=(30, 3))) for _ in range(4)]
    w = rng.normal(size=feats[0].shape[1])
    coeffs = LinearFeatureBaseline(1e-8).fit(feats, [f @ w for f in feats])
    for f in feats:
        np.testing.assert_allclose(f @ coeffs, f @ w, atol=1e-5)


# -- the meta-gradient --------------------------------------------------------------------------


def _meta_problem(seed: int = 0, inner_steps: int = 1) -> tuple[GaussianMLP, Params, list[OuterTask]]:
    """Two tasks, each with ``inner_steps`` fixed inner batches and a fixed outer batch."""
    module = _module(seed)
    theta0 = detached_params(module)
    tasks = [
        outer_task(
            module,
            _leaf(theta0),
            [_batch(100 * i + 10 * k + 1) for k in range(inner_steps)],
            _batch(100 * i + 2),
            0.5,
        )
        for i in range(2)
    ]
    return module, theta0, tasks


def _meta_objective(
    module: GaussianMLP, tasks: list[OuterTask], theta: Params, create_graph: bool
) -> torch.Tensor:
    return outer_terms(module, theta, tasks, 0.5, create_graph)[0]


def _fd_gradient(fn, theta: Params, eps: float = 1e-6) -> torch.Tensor:
    """Central finite differences of ``fn(theta)`` over every parameter entry."""
    names = list(theta)
    vec = flat([theta[n] for n in names])
    grad = torch.zeros_like(vec)
    shapes = [theta[n].shape for n in names]

    def unflat(v: torch.Tensor) -> Params:
        out, i = {}, 0
        for n, s in zip(names, shapes, strict=True):
            k = int(np.prod(s))
            out[n] = v[i : i + k].view(s).clone().requires_grad_(True)
            i += k
        return out

    for j in range(len(vec)):
        e = torch.zeros_like(vec)
        e[j] = eps
        grad[j] = (float(fn(unflat(vec + e))) - float(fn(unflat(vec - e)))) / (2 * eps)
    return grad


@pytest.mark.parametrize("inner_steps", [1, 2])
def test_meta_gradient_matches_finite_differences_with_second_order_terms(inner_steps: int) -> None:
    module, theta0, tasks = _meta_problem(inner_steps=inner_steps)
    # Evaluate away from the point where the old policy was frozen, so the ratio is not 1.
    theta = {
        k: v + 0.05 * torch.randn(v.shape, generator=torch.Generator().manual_seed(7), dtype=F64)
        for k, v in theta0.items()
    }
    leaf = _leaf(theta)
    analytic = flat(torch.autograd.grad(_meta_objective(module, tasks, leaf, True), list(leaf.values())))
    fd = _fd_gradient(lambda p: _meta_objective(module, tasks, p, False).detach(), theta)
    torch.testing.assert_close(analytic, fd, rtol=1e-5, atol=1e-7)

    leaf = _leaf(theta)
    first_order = flat(torch.autograd.grad(_meta_objective(module, tasks, leaf, False), list(leaf.values())))
    gap = float((first_order - fd).norm() / fd.norm())
    assert gap > 1e-2, f"first-order MAML should miss the Hessian term here (relative gap {gap:.1e})"


def test_inner_step_follows_the_vpg_gradient() -> None:
    """The functional step is theta - lr * grad(-mean(logp * A)), matching nn.Module autograd."""
    module = _module(3)
    batch = _batch(5)
    params = _leaf(detached_params(module))
    adapted = adapt(module, params, [batch], 0.1, create_graph=False)
    loss = inner_loss(module, dict(module.named_parameters()), batch)
    loss.backward()
    for name, p in module.named_parameters():
        torch.testing.assert_close(adapted[name].detach(), p.detach() - 0.1 * p.grad)


def test_kl_hessian_vector_product_matches_finite_differences() -> None:
    module, theta0, tasks = _meta_problem(1)
    leaf = _leaf(theta0)
    names = list(leaf)
    kl = outer_terms(module, leaf, tasks, 0.5, True)[1]
    kl_grad = flat(torch.autograd.grad(kl, list(leaf.values()), create_graph=True))
    v = torch.randn(kl_grad.shape, generator=torch.Generator().manual_seed(2), dtype=F64)
    hv = flat(torch.autograd.grad(kl_grad @ v, list(leaf.values())))

    def kl_grad_at(shift: float) -> torch.Tensor:
        p = _leaf(theta0)
        assign([p[n] for n in names], flat([theta0[n] for n in names]) + shift * v)
        return flat(torch.autograd.grad(outer_terms(module, p, tasks, 0.5, True)[1], list(p.values())))

    fd = (kl_grad_at(1e-5) - kl_grad_at(-1e-5)) / 2e-5
    torch.testing.assert_close(hv, fd, rtol=1e-4, atol=1e-8)
    assert float(hv @ v) > 0, "the KL Hessian at its minimum must be positive along a random direction"


# -- TRPO -----------------------------------------------------------------------------------------


def test_conjugate_gradient_solves_spd_system() -> None:
    g = torch.Generator().manual_seed(0)
    m = torch.randn(6, 6, generator=g, dtype=F64)
    a = m @ m.T + 6 * torch.eye(6, dtype=F64)
    b = torch.randn(6, generator=g, dtype=F64)
    x = conjugate_gradient(lambda v: a @ v, b, iters=6)
    torch.testing.assert_close(a @ x, b)


def test_trpo_accepted_step_respects_kl_and_improves() -> None:
    module, theta0, tasks = _meta_problem(2)
    params = dict(module.named_parameters())
    names = list(params)
    settings = TRPOSettings(max_kl=0.01, cg_iters=10, damping=1e-5)
    result = trpo_step(
        [params[n] for n in names], lambda cg: outer_terms(module, params, tasks, 0.5, cg), settings
    )
    assert result.accepted
    loss, kl = outer_terms(module, params, tasks, 0.5, False)
    loss, kl = float(loss.detach()), float(kl.detach())
    assert kl <= settings.max_kl
    assert kl == pytest.approx(result.kl)
    assert loss < result.loss_before
    assert kl > 0.1 * settings.max_kl, "the step should use a good part of the trust region"


def test_trpo_rejected_line_search_leaves_parameters_unchanged() -> None:
    """A loss whose minimum lies far inside the trust region: every tried fraction overshoots."""
    theta = torch.zeros(1, dtype=F64, requires_grad=True)
    target = 0.01

    def objective(create_graph: bool):
        loss = (theta - target).pow(2).sum()
        kl = 0.5 * theta.pow(2).sum()  # the KL of N(theta, 1) from N(0, 1)
        return loss, kl

    settings = TRPOSettings(max_kl=0.01, max_backtracks=3)  # fractions 1, 1/2, 1/4 all overshoot
    before = theta.detach().clone()
    result = trpo_step([theta], objective, settings)
    assert not result.accepted
    assert result.step_fraction == 0.0
    assert torch.equal(theta.detach(), before)
    accepted = trpo_step([theta], objective, TRPOSettings(max_kl=0.01, max_backtracks=4))
    assert accepted.accepted and accepted.step_fraction == 0.125  # 1/8 of the full step improves
