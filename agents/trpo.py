"""Trust-region policy optimisation's update (Schulman et al. 2015), written for any objective.

It knows nothing of MAML: it takes leaf parameters and a function that returns the surrogate
loss and the KL to the pre-step policy at the parameters' current values. The step direction
solves ``F x = -g`` by conjugate gradient, where ``F`` (the KL Hessian, plus damping) is only
ever touched through Hessian-vector products; the step is scaled to the KL bound under the
quadratic model, and a backtracking line search keeps the first fraction that both lowers the
surrogate and keeps the *measured* KL within the bound. When every fraction fails the
parameters are put back exactly as they were.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch

from agents.trpo_settings import TRPOSettings

Objective = Callable[[bool], tuple[torch.Tensor, torch.Tensor]]
"""``objective(create_graph) -> (surrogate loss, KL)`` at the parameters' current values."""


def conjugate_gradient(
    matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int, residual_tol: float = 1e-10
) -> torch.Tensor:
    """Approximate ``A^-1 b`` for a symmetric positive-definite ``A`` given only ``v -> A v``."""
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = torch.dot(r, r)
    for _ in range(iters):
        if rr.item() < residual_tol:
            break
        ap = matvec(p)
        alpha = rr / torch.dot(p, ap)
        x = x + alpha * p
        r = r - alpha * ap
        rr_new = torch.dot(r, r)
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def flat(tensors: Sequence[torch.Tensor]) -> torch.Tensor:
    """Concatenate tensors into one vector."""
    return torch.cat([t.reshape(-1) for t in tensors])


@torch.no_grad()
def assign(params: Sequence[torch.Tensor], vector: torch.Tensor) -> None:
    """Copy a flat vector into the parameters in place."""
    offset = 0
    for p in params:
        n = p.numel()
        p.copy_(vector[offset : offset + n].view_as(p))
        offset += n


@dataclass(frozen=True)
class TRPOResult:
    """What one TRPO update did (all plain floats, for logging)."""

    loss_before: float
    loss_after: float
    kl: float
    """Measured KL after the step (0 when the step was rejected)."""
    step_fraction: float
    """Fraction of the full step that was accepted (0 when every fraction was rejected)."""
    backtracks: int
    """Line-search fractions that were tried."""
    accepted: bool
    grad_norm: float


def trpo_step(params: Sequence[torch.Tensor], objective: Objective, settings: TRPOSettings) -> TRPOResult:
    """One TRPO update of ``params`` in place (see the module docstring)."""
    params = list(params)
    with torch.enable_grad():
        loss, kl = objective(True)
        grads = torch.autograd.grad(loss, params, retain_graph=True)
        g = flat(grads).detach()
        kl_grads = flat(torch.autograd.grad(kl, params, create_graph=True))

    def fisher_vector(v: torch.Tensor) -> torch.Tensor:
        with torch.enable_grad():
            hv = torch.autograd.grad(torch.dot(kl_grads, v), params, retain_graph=True)
        return flat(hv).detach() + settings.damping * v

    loss_before = float(loss.detach())
    direction = conjugate_gradient(fisher_vector, -g, settings.cg_iters)
    curvature = torch.dot(direction, fisher_vector(direction)).item()
    old = flat([p.detach() for p in params]).clone()
    if not math.isfinite(curvature) or curvature <= 0.0:
        return TRPOResult(loss_before, loss_before, 0.0, 0.0, 0, False, float(g.norm()))
    full_step = direction * math.sqrt(2.0 * settings.max_kl / curvature)

    fraction = 1.0
    for tries in range(1, settings.max_backtracks + 1):
        assign(params, old + fraction * full_step)
        with torch.enable_grad():
            new_loss, new_kl = objective(False)
        new_loss_f, new_kl_f = float(new_loss.detach()), float(new_kl.detach())
        if math.isfinite(new_loss_f) and new_loss_f < loss_before and new_kl_f <= settings.max_kl:
            return TRPOResult(loss_before, new_loss_f, new_kl_f, fraction, tries, True, float(g.norm()))
        fraction *= settings.backtrack_ratio
    assign(params, old)
    return TRPOResult(loss_before, loss_before, 0.0, 0.0, settings.max_backtracks, False, float(g.norm()))
