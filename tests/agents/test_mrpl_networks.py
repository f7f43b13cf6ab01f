"""The building blocks of MRPL against independent closed forms (eqs. 3 and 4, the tanh-Gaussian)."""

from __future__ import annotations

import math

import pytest
import torch
from torch.distributions import Normal, TanhTransform, TransformedDistribution, kl_divergence

from agents.networks import (
    MLP,
    EnsembleMLP,
    TanhGaussianPolicy,
    kl_to_standard_normal,
    product_of_gaussians,
)

torch.set_num_threads(1)


def _gen(seed: int = 0) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def test_product_of_gaussians_matches_closed_form() -> None:
    """The log of the product of N Gaussian densities equals log N(z; mu, var) up to a constant in z."""
    g = _gen(1)
    n, latent = 7, 4
    mu_n = torch.randn(n, latent, generator=g, dtype=torch.float64)
    var_n = torch.rand(n, latent, generator=g, dtype=torch.float64) * 2 + 0.05
    mu, var = product_of_gaussians(mu_n, var_n)
    z = torch.randn(50, latent, generator=g, dtype=torch.float64) * 3
    log_product = Normal(mu_n, var_n.sqrt()).log_prob(z[:, None, :]).sum(1)  # (50, latent)
    log_post = Normal(mu, var.sqrt()).log_prob(z)  # (50, latent)
    difference = log_product - log_post
    assert torch.allclose(difference, difference[0].expand_as(difference), atol=1e-9)
    # And a case with a known answer: N equal factors shrink the variance N-fold, keep the mean.
    same_mu, same_var = product_of_gaussians(mu_n[:1].expand(5, -1), var_n[:1].expand(5, -1))
    assert torch.allclose(same_mu, mu_n[0]) and torch.allclose(same_var, var_n[0] / 5)


def test_product_of_gaussians_is_batched_over_tasks() -> None:
    g = _gen(2)
    mu_n, var_n = torch.randn(3, 6, 5, generator=g), torch.rand(3, 6, 5, generator=g) + 0.1
    mu, var = product_of_gaussians(mu_n, var_n)
    for t in range(3):
        m, v = product_of_gaussians(mu_n[t], var_n[t])
        assert torch.allclose(mu[t], m) and torch.allclose(var[t], v)


def test_kl_term_matches_torch_distributions() -> None:
    g = _gen(3)
    mu = torch.randn(4, 5, generator=g, dtype=torch.float64)
    var = torch.rand(4, 5, generator=g, dtype=torch.float64) + 0.01
    prior = Normal(torch.zeros_like(mu), torch.ones_like(var))
    expected = kl_divergence(Normal(mu, var.sqrt()), prior).sum(-1)
    assert torch.allclose(kl_to_standard_normal(mu, var), expected)
    assert torch.all(kl_to_standard_normal(torch.zeros(2, 5), torch.ones(2, 5)) == 0)


def test_tanh_gaussian_log_prob_matches_transformed_distribution() -> None:
    policy = TanhGaussianPolicy(8, (16,), 3, generator=_gen(4))
    x = torch.randn(64, 8, generator=_gen(5))
    noise = torch.randn(64, 3, generator=_gen(6))
    action, log_prob, mean, log_std = policy(x, noise)
    reference = TransformedDistribution(Normal(mean, log_std.exp()), [TanhTransform()])
    pre = mean + log_std.exp() * noise
    assert torch.allclose(action, torch.tanh(pre))
    assert torch.allclose(log_prob, reference.log_prob(action.clamp(-1 + 1e-6, 1 - 1e-6)).sum(-1), atol=1e-3)
    deterministic, _, _, _ = policy(x, None)
    assert torch.allclose(deterministic, torch.tanh(mean))
    assert action.abs().max() < 1


def test_ensemble_equals_separate_networks() -> None:
    ens = EnsembleMLP(2, 11, (32, 32), 1, generator=_gen(7))
    x = torch.randn(20, 11, generator=_gen(8))
    out = ens(x)
    for m in range(2):
        h = x
        for i, (w, b) in enumerate(zip(ens.weights, ens.biases, strict=True)):
            h = h @ w[m] + b[m]
            if i < 2:
                h = torch.relu(h)
        assert torch.allclose(out[m], h, atol=1e-6)
    assert not torch.allclose(out[0], out[1])


def test_init_uses_only_the_given_generator() -> None:
    state = torch.random.get_rng_state()
    a = MLP(5, (16, 16), 2, generator=_gen(9))
    b = MLP(5, (16, 16), 2, generator=_gen(9))
    assert torch.equal(torch.random.get_rng_state(), state)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters(), strict=True))
    bound = 1 / math.sqrt(5)
    assert a.weights[0].abs().max() <= bound and a.weights[-1].abs().max() <= 3e-3


@pytest.mark.parametrize("shape", [(10, 3), (2, 10, 3)])
def test_mlp_accepts_batched_inputs(shape: tuple[int, ...]) -> None:
    net = MLP(3, (8,), 2, generator=_gen(10))
    assert net(torch.zeros(shape)).shape == (*shape[:-1], 2)
