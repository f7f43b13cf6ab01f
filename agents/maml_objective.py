"""MAML's two losses as pure functions of parameters: the inner VPG step and the outer TRPO terms.

The inner update is functional (``torch.func.functional_call`` on a parameter dict), so
``adapt(..., create_graph=True)`` returns adapted parameters that are differentiable functions of
the initial ones: the outer gradient then includes the second-order terms (the Hessian of the
inner loss), which is what distinguishes MAML from its first-order approximation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch

from agents.maml_policy import GaussianMLP, Params, censored_log_prob, distribution, gaussian_kl
from agents.maml_returns import TaskBatch


def log_probs(module: GaussianMLP, params: Params, batch: TaskBatch) -> torch.Tensor:
    """Per-step log-likelihood of the batch's executed actions under ``params``."""
    mean, log_std = distribution(module, params, batch.obs, batch.mean_offset)
    return censored_log_prob(mean, log_std, batch.actions)


def inner_loss(
    module: GaussianMLP, params: Params, batch: TaskBatch, behaviour_log_probs: torch.Tensor | None = None
) -> torch.Tensor:
    """The vanilla policy-gradient loss ``-mean(log pi(a|s) * A)``.

    With ``behaviour_log_probs`` (data from older policies, used by adaptation over all trials)
    the loss is importance-weighted, ``-mean(pi / pi_b * A)``, whose gradient at the current
    parameters is the off-policy policy gradient.
    """
    logp = log_probs(module, params, batch)
    if behaviour_log_probs is None:
        return -(logp * batch.advantages).mean()
    return -(torch.exp(logp - behaviour_log_probs) * batch.advantages).mean()


def inner_step(
    module: GaussianMLP,
    params: Params,
    batch: TaskBatch,
    lr: float,
    create_graph: bool,
    behaviour_log_probs: torch.Tensor | None = None,
) -> Params:
    """One gradient step ``theta - lr * grad L_inner(theta)``; differentiable when ``create_graph``."""
    loss = inner_loss(module, params, batch, behaviour_log_probs)
    names = list(params)
    grads = torch.autograd.grad(loss, [params[n] for n in names], create_graph=create_graph)
    return {n: params[n] - lr * g for n, g in zip(names, grads, strict=True)}


def adapt(
    module: GaussianMLP, params: Params, batches: Sequence[TaskBatch], lr: float, create_graph: bool
) -> Params:
    """Successive inner steps, step ``k`` on ``batches[k]`` (sampled from the step-``k`` policy)."""
    for batch in batches:
        params = inner_step(module, params, batch, lr, create_graph)
    return params


@dataclass(frozen=True)
class OuterTask:
    """One meta-batch task's data for the outer step, with its pre-step adapted policy frozen.

    ``old_log_probs``, ``old_mean`` and ``old_log_std`` are those of the adapted policy at the
    parameters before the TRPO step, on the post-update batch: the surrogate's denominator and
    the KL's reference distribution.
    """

    inner_batches: tuple[TaskBatch, ...]
    outer_batch: TaskBatch
    old_log_probs: torch.Tensor
    old_mean: torch.Tensor
    old_log_std: torch.Tensor


def outer_task(
    module: GaussianMLP, params: Params, inner_batches: Sequence[TaskBatch], outer_batch: TaskBatch, lr: float
) -> OuterTask:
    """Freeze the adapted policy of ``params`` on one task (first-order adaptation suffices here)."""
    with torch.enable_grad():
        adapted = adapt(module, params, inner_batches, lr, create_graph=False)
    with torch.no_grad():
        mean, log_std = distribution(module, adapted, outer_batch.obs, outer_batch.mean_offset)
        logp = censored_log_prob(mean, log_std, outer_batch.actions)
    return OuterTask(tuple(inner_batches), outer_batch, logp, mean, log_std)


def outer_terms(
    module: GaussianMLP, params: Params, tasks: Sequence[OuterTask], lr: float, create_graph: bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """Meta-batch means of the TRPO surrogate loss and of KL(old adapted || new adapted).

    The surrogate is ``-mean(pi_theta'(a|s) / pi_old'(a|s) * A)`` on the post-update batch, where
    ``theta'`` is the adaptation of ``params``. ``create_graph`` keeps the inner step
    differentiable (needed for the meta-gradient and the KL Hessian); the line search passes
    False, since it only evaluates.
    """
    losses, kls = [], []
    for task in tasks:
        adapted = adapt(module, params, task.inner_batches, lr, create_graph)
        batch = task.outer_batch
        mean, log_std = distribution(module, adapted, batch.obs, batch.mean_offset)
        logp = censored_log_prob(mean, log_std, batch.actions)
        ratio = torch.exp(logp - task.old_log_probs)
        losses.append(-(ratio * batch.advantages).mean())
        kls.append(
            gaussian_kl(
                task.old_mean, task.old_log_std.expand_as(task.old_mean), mean, log_std.expand_as(mean)
            ).mean()
        )
    return torch.stack(losses).mean(), torch.stack(kls).mean()
