"""MAML's Gaussian MLP policy: the differentiable module and the numpy-facing rollout policy.

Units. The tasks speak metres: states are a few centimetres at most and actions at most
``ACTION_LIMIT`` (2 mm). Fed raw, such values make an MLP's input and output vanish next to its
weights, so the module works in *normalised* units: its input is ``obs * obs_scale`` and its
action space is ``u = action / action_limit``, in which the executable range is [-1, 1].

Bounded actions. The mean is ``tanh``-bounded to [-1, 1] and a sample ``u ~ N(mean, std)`` is
clipped to [-1, 1] before it is executed (the environment clips to the same box). The stored,
executed action is therefore a sample of a *censored* Gaussian: interior values have the normal
density, and the two bounds carry the probability mass of the tails. ``log_prob`` is the exact
log-likelihood of that mixed distribution, so the likelihood-ratio gradient stays unbiased
although the trajectory only records clipped actions (no bookkeeping of raw samples is needed).

KL. TRPO bounds the KL between the *uncensored* Gaussians. Clipping is a deterministic map, so by
the data-processing inequality the KL between the executed-action distributions is never larger:
the bound is conservative.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import torch
from torch import nn
from torch.func import functional_call

Params = dict[str, torch.Tensor]
"""Parameters of a :class:`GaussianMLP` by name, as ``torch.func.functional_call`` takes them."""

_BOUND_TOL = 1e-6
"""A normalised action within this distance of +-1 counts as clipped (float round-off of u' / limit)."""

_ACTIVATIONS: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
    "relu": torch.relu,
    "tanh": torch.tanh,
}


class GaussianMLP(nn.Module):
    """A state-conditioned diagonal Gaussian in normalised action units, with a learned log-std.

    Weights are drawn from ``generator`` (uniform +-1/sqrt(fan_in), the usual linear-layer
    initialisation) so that construction never touches torch's global RNG. The generator is a
    CPU one and the draws are moved to ``device``, so every device starts from the same weights.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden_sizes: Sequence[int],
        activation: str,
        init_std: float,
        generator: torch.Generator,
        dtype: torch.dtype = torch.float32,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; choose one of {sorted(_ACTIVATIONS)}")
        if init_std <= 0:
            raise ValueError(f"init_std must be positive, got {init_std}")
        self.activation = activation
        sizes = [obs_dim, *hidden_sizes, action_dim]
        self.layers = nn.ModuleList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            layer = nn.Linear(fan_in, fan_out, dtype=dtype, device=device)
            bound = 1.0 / math.sqrt(fan_in)
            with torch.no_grad():
                for tensor in (layer.weight, layer.bias):
                    noise = torch.rand(tensor.shape, generator=generator, dtype=dtype)
                    tensor.copy_(((2.0 * noise - 1.0) * bound).to(device))
            self.layers.append(layer)
        self.log_std = nn.Parameter(torch.full((action_dim,), math.log(init_std), dtype=dtype, device=device))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean (tanh-bounded, normalised units) and log-std of the action for scaled states."""
        act = _ACTIVATIONS[self.activation]
        x = obs
        for layer in self.layers[:-1]:
            x = act(layer(x))
        return torch.tanh(self.layers[-1](x)), self.log_std


def detached_params(module: nn.Module) -> Params:
    """A detached copy of ``module``'s parameters (a snapshot that later updates do not move)."""
    return {name: p.detach().clone() for name, p in module.named_parameters()}


def distribution(
    module: GaussianMLP,
    params: Mapping[str, torch.Tensor],
    obs: torch.Tensor,
    mean_offset: torch.Tensor | None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean and log-std under ``params``; ``mean_offset`` (the residual controller) shifts the mean."""
    mean, log_std = functional_call(module, dict(params), (obs,))
    if mean_offset is not None:
        mean = mean + mean_offset
    return mean, log_std


def censored_log_prob(mean: torch.Tensor, log_std: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """Log-likelihood (summed over action dims) of executed actions ``u`` in [-1, 1].

    A component at a bound has the tail mass ``P(x >= 1)`` or ``P(x <= -1)`` of N(mean, std);
    an interior component has the normal log-density. ``log_ndtr`` keeps the tails finite.
    """
    std = torch.exp(log_std)
    z = (u - mean) / std
    interior = -0.5 * z * z - log_std - 0.5 * math.log(2.0 * math.pi)
    upper = torch.special.log_ndtr((mean - 1.0) / std)
    lower = torch.special.log_ndtr((-1.0 - mean) / std)
    at_upper = u >= 1.0 - _BOUND_TOL
    at_lower = u <= -1.0 + _BOUND_TOL
    logp = torch.where(at_upper, upper, torch.where(at_lower, lower, interior))
    return logp.sum(dim=-1)


def gaussian_kl(
    mean_p: torch.Tensor, log_std_p: torch.Tensor, mean_q: torch.Tensor, log_std_q: torch.Tensor
) -> torch.Tensor:
    """KL(N_p || N_q) per row, summed over the diagonal's dimensions."""
    var_p = torch.exp(2.0 * log_std_p)
    var_q = torch.exp(2.0 * log_std_q)
    kl = log_std_q - log_std_p + (var_p + (mean_p - mean_q) ** 2) / (2.0 * var_q) - 0.5
    return kl.sum(dim=-1)


class SampledGaussianPolicy:
    """A :class:`tasks.policy.Policy` that samples the Gaussian, with one parameter set per task.

    ``params_by_task`` maps a task id to the (detached) parameters its rows use; the key ``None``
    is the fallback for every task not listed (the shared pre-update policy). Noise comes from
    ``generator`` (a CPU generator; the draws are moved to the parameters' device) only: one
    ``(N, action_dim)`` draw per ``act`` call, so the draws depend only on the batch the sampler
    steps, not on the device. ``mean_offset_fn(obs, step)`` (normalised units) adds the
    hand-engineered controller for the residual variant.
    """

    def __init__(
        self,
        module: GaussianMLP,
        params_by_task: Mapping[int | None, Params],
        generator: torch.Generator,
        obs_scale: float,
        action_limit: float,
        mean_offset_fn: Callable[[np.ndarray, int], np.ndarray] | None = None,
    ) -> None:
        self._module = module
        self._params = dict(params_by_task)
        self._generator = generator
        self._obs_scale = obs_scale
        self._action_limit = action_limit
        self._mean_offset_fn = mean_offset_fn
        first = next(iter(self._params.values()))
        self._device = first["log_std"].device
        self._dtype = first["log_std"].dtype
        self._groups: list[tuple[Params, torch.Tensor]] = []
        self._rows = 0

    def reset(self, task_ids: Sequence[int]) -> None:
        """Group the batch's rows by the parameter set that acts on them."""
        rows_by_key: dict[int | None, list[int]] = {}
        for row, task in enumerate(task_ids):
            key = int(task) if int(task) in self._params else None
            if key is None and None not in self._params:
                raise KeyError(f"no policy parameters for task {task}")
            rows_by_key.setdefault(key, []).append(row)
        self._groups = [
            (self._params[key], torch.as_tensor(rows, device=self._device))
            for key, rows in rows_by_key.items()
        ]
        self._rows = len(task_ids)

    @torch.no_grad()
    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        """Sample clipped displacements (metres) for the (N, 3) states at episode step ``step``."""
        if obs.shape[0] != self._rows:
            raise ValueError(f"act got {obs.shape[0]} rows, reset announced {self._rows}")
        x = torch.as_tensor(obs * self._obs_scale, dtype=self._dtype, device=self._device)
        action_dim = self._module.log_std.shape[0]
        mean = torch.empty((self._rows, action_dim), dtype=self._dtype, device=self._device)
        std = torch.empty_like(mean)
        for params, rows in self._groups:
            m, log_std = functional_call(self._module, params, (x[rows],))
            mean[rows] = m
            std[rows] = torch.exp(log_std).expand_as(m)
        if self._mean_offset_fn is not None:
            offset = self._mean_offset_fn(obs, step)
            mean += torch.as_tensor(offset, dtype=self._dtype, device=self._device)
        noise = torch.randn(mean.shape, generator=self._generator, dtype=self._dtype).to(self._device)
        u = torch.clamp(mean + std * noise, -1.0, 1.0)
        return u.to(torch.float64).cpu().numpy() * self._action_limit
