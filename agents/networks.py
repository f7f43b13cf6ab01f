"""The networks of MRPL (and of PEARL, its non-residual special case), built for batched updates.

Why a module of its own: the update pushes every task of the meta-batch through the same shared
networks in one pass (tasks x batch rows, only z differs per task), so the layers here are plain
matrix products over a flat batch. The two Q networks are stored as one two-member ensemble and
evaluated with one batched matrix product per layer instead of two separate passes.

Initialisation draws from an explicit ``torch.Generator``: ``nn.Linear``'s constructor would draw
from torch's global RNG, which the project never touches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn
from torch.nn import functional as F

LOG_STD_MIN = -20.0
"""Lower clamp of the policy's log standard deviation (as in SAC/PEARL): keeps log-probs finite."""
LOG_STD_MAX = 2.0
"""Upper clamp of the policy's log standard deviation."""
VAR_MIN = 1e-7
"""Smallest per-transition variance the encoder may predict: keeps 1/var of eq. 3 finite."""
LAST_LAYER_INIT = 3e-3
"""Half-width of the uniform init of output layers (SAC/PEARL): outputs start near zero."""


def _uniform(
    shape: Sequence[int], bound: float, generator: torch.Generator, device: torch.device
) -> torch.Tensor:
    """U(-bound, bound) drawn on CPU from ``generator`` (bit-identical on every device), then moved."""
    values = torch.empty(*shape, dtype=torch.float32).uniform_(-bound, bound, generator=generator)
    return values.to(device)


def _layer_bounds(sizes: Sequence[int]) -> list[tuple[int, int, float]]:
    """(fan_in, fan_out, init bound) of each layer: 1/sqrt(fan_in), the last ``LAST_LAYER_INIT``."""
    last = len(sizes) - 2
    return [
        (fan_in, fan_out, LAST_LAYER_INIT if i == last else 1.0 / math.sqrt(fan_in))
        for i, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:], strict=True))
    ]


class MLP(nn.Module):
    """FC-ReLU-...-FC: hidden layers with ReLU, a linear output layer.

    Hidden layers use PyTorch's default fan-in uniform bound 1/sqrt(fan_in); the output layer starts
    small (``LAST_LAYER_INIT``) so that value estimates and policy residuals start near zero.
    """

    def __init__(
        self,
        in_dim: int,
        hidden: Sequence[int],
        out_dim: int,
        *,
        generator: torch.Generator,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        device = torch.device(device)
        sizes = [in_dim, *hidden, out_dim]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out, bound in _layer_bounds(sizes):
            self.weights.append(nn.Parameter(_uniform((fan_in, fan_out), bound, generator, device)))
            self.biases.append(nn.Parameter(_uniform((fan_out,), bound, generator, device)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.addmm(b, x, w) if x.dim() == 2 else x @ w + b
            if i < last:
                x = F.relu(x)
        return x


class EnsembleMLP(nn.Module):
    """``members`` independent MLPs of one shape, evaluated together with batched matrix products.

    Used for SAC's twin Q networks: Q1 and Q2 see the same input, so one ``baddbmm`` per layer
    replaces two passes. ``forward`` takes (N, in) (shared input) or (members, N, in) and returns
    (members, N, out). ``params`` lets a caller evaluate the ensemble with detached weights (the
    actor's loss must move the actions, not the critics).
    """

    def __init__(
        self,
        members: int,
        in_dim: int,
        hidden: Sequence[int],
        out_dim: int,
        *,
        generator: torch.Generator,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        device = torch.device(device)
        self.members = members
        sizes = [in_dim, *hidden, out_dim]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out, bound in _layer_bounds(sizes):
            # Member by member, so each member's init equals that of a lone MLP drawn in turn.
            w = torch.stack([_uniform((fan_in, fan_out), bound, generator, device) for _ in range(members)])
            b = torch.stack([_uniform((1, fan_out), bound, generator, device) for _ in range(members)])
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(b))

    def forward(
        self, x: torch.Tensor, params: tuple[list[torch.Tensor], list[torch.Tensor]] | None = None
    ) -> torch.Tensor:
        weights, biases = params if params is not None else (list(self.weights), list(self.biases))
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(self.members, *x.shape)
        last = len(weights) - 1
        for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = F.relu(x)
        return x

    def detached_params(self) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        """The weights cut from the autograd graph (no copy): gradients stop at the inputs."""
        return [w.detach() for w in self.weights], [b.detach() for b in self.biases]


class TanhGaussianPolicy(nn.Module):
    """pi_phi(u | s, z): an MLP giving mean and log-std, squashed by tanh into (-1, 1).

    The caller scales (-1, 1) to +-ACTION_LIMIT; log-probabilities are of the squashed action in
    (-1, 1) units, as in SAC/PEARL, so the entropy bonus does not depend on the metre scale.
    """

    def __init__(
        self,
        in_dim: int,
        hidden: Sequence[int],
        action_dim: int,
        *,
        generator: torch.Generator,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        self.action_dim = action_dim
        self.net = MLP(in_dim, hidden, 2 * action_dim, generator=generator, device=device)

    def forward(
        self, x: torch.Tensor, noise: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Returns (action in (-1, 1), log-prob (N,), mean, log_std); ``noise=None`` gives tanh(mean).

        ``noise`` is standard normal of shape (N, action_dim), drawn by the caller from its own
        generator; the sample is reparameterised so gradients reach the policy's weights.
        """
        out = self.net(x).float()
        mean, log_std = out.split(self.action_dim, dim=-1)
        log_std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        if noise is None:
            action = torch.tanh(mean)
            return action, torch.zeros_like(mean[..., 0]), mean, log_std
        pre = mean + log_std.exp() * noise
        action = torch.tanh(pre)
        # log N(pre; mean, std) - log|d tanh/d pre|, the second term in its overflow-free form
        # log(1 - tanh(x)^2) = 2 (log 2 - x - softplus(-2x)).
        log_normal = -0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)
        log_jac = 2.0 * (math.log(2.0) - pre - F.softplus(-2.0 * pre))
        log_prob = (log_normal - log_jac).sum(-1)
        return action, log_prob, mean, log_std


class ContextEncoder(nn.Module):
    """TEN: maps each context transition (s, u, r, s') to a Gaussian factor N(mu_n, var_n) over z."""

    def __init__(
        self,
        in_dim: int,
        hidden: Sequence[int],
        latent_dim: int,
        *,
        generator: torch.Generator,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        self.latent_dim = latent_dim
        self.net = MLP(in_dim, hidden, 2 * latent_dim, generator=generator, device=device)

    def forward(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., N, in_dim) -> per-transition (mu, var), each (..., N, latent_dim), in float32."""
        shape = context.shape
        out = self.net(context.reshape(-1, shape[-1])).float().reshape(*shape[:-1], 2 * self.latent_dim)
        mu, raw = out.split(self.latent_dim, dim=-1)
        return mu, F.softplus(raw).clamp_min(VAR_MIN)


def product_of_gaussians(mu: torch.Tensor, var: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. 3: the normalised product of N Gaussian factors along dim -2.

    prod_n N(mu_n, var_n) is proportional to N(mu, var) with 1/var = sum_n 1/var_n and
    mu = var * sum_n mu_n / var_n. (..., N, L) -> (..., L) each.
    """
    precision = var.reciprocal()
    post_var = precision.sum(-2).reciprocal()
    post_mu = post_var * (mu * precision).sum(-2)
    return post_mu, post_var


def kl_to_standard_normal(mu: torch.Tensor, var: torch.Tensor) -> torch.Tensor:
    """D_KL(N(mu, diag var) || N(0, I)) per distribution, summed over the last dim (eq. 4's term)."""
    return 0.5 * (var + mu.pow(2) - 1.0 - var.log()).sum(-1)
