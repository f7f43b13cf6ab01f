"""From trajectories to policy-gradient batches: discounted returns, the linear feature baseline, GAE.

This follows the reference MAML-RL setup (Finn et al. 2017, built on rllab): a linear baseline
over hand-made features of the state and the time step is fit *per task*, in closed form (ridge
regression), to the discounted returns of the very trajectories whose advantages it then
computes; advantages come from GAE and are normalised per task. Because the baseline is refit on
every batch it carries no state from one batch to the next.

Everything here is numpy float64 (no gradient flows through advantages); :func:`task_batch`
converts the result to tensors on the agent's device once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from tasks.trajectory import Trajectory

_TIME_SCALE = 100.0
"""The time feature is step / 100, as in the reference baseline (keeps its cubic term near 1)."""


def discounted_cumsum(x: np.ndarray, discount: float) -> np.ndarray:
    """``y[t] = sum_k discount**k * x[t + k]`` (the episode ends after the last entry)."""
    out = np.empty(len(x), dtype=np.float64)
    running = 0.0
    for t in range(len(x) - 1, -1, -1):
        running = x[t] + discount * running
        out[t] = running
    return out


def baseline_features(obs_scaled: np.ndarray) -> np.ndarray:
    """Features of one episode's scaled states: s, s**2, t, t**2, t**3 and a constant (t = step / 100)."""
    steps = np.arange(len(obs_scaled), dtype=np.float64)[:, None] / _TIME_SCALE
    ones = np.ones_like(steps)
    return np.concatenate([obs_scaled, obs_scaled**2, steps, steps**2, steps**3, ones], axis=1)


@dataclass(frozen=True)
class LinearFeatureBaseline:
    """Ridge regression of returns on :func:`baseline_features`, solved in closed form.

    As in the reference, the ridge coefficient starts at ``reg_coeff`` and grows tenfold (up to
    five times) while the solve is not finite, which guards against singular feature matrices
    (e.g. a single short episode).
    """

    reg_coeff: float = 1e-5

    def fit(self, features: Sequence[np.ndarray], returns: Sequence[np.ndarray]) -> np.ndarray:
        """Coefficients fitted to the concatenated episodes."""
        f = np.concatenate(features)
        y = np.concatenate(returns)
        gram = f.T @ f
        rhs = f.T @ y
        reg = self.reg_coeff
        for _ in range(5):
            coeffs = np.linalg.lstsq(gram + reg * np.eye(gram.shape[0]), rhs, rcond=-1)[0]
            if np.all(np.isfinite(coeffs)):
                return coeffs
            reg *= 10.0
        raise ValueError(f"linear baseline fit is not finite even with ridge {reg / 10.0:g}")


def gae_advantages(rewards: np.ndarray, values: np.ndarray, gamma: float, lam: float) -> np.ndarray:
    """Generalised advantage estimates of one episode, with value 0 after its last step.

    Treating the end as terminal matches the reference (an episode here ends either at insertion,
    a true terminal state, or at the horizon).
    """
    next_values = np.append(values[1:], 0.0)
    deltas = rewards + gamma * next_values - values
    return discounted_cumsum(deltas, gamma * lam)


@dataclass(frozen=True)
class TaskBatch:
    """One task's policy-gradient data, flattened over its episodes, on the agent's device.

    ``obs`` are scaled states, ``actions`` normalised executed actions in [-1, 1], ``advantages``
    fixed weights, ``mean_offset`` the residual controller's normalised action (None when the
    policy is not residual).
    """

    obs: torch.Tensor
    actions: torch.Tensor
    advantages: torch.Tensor
    mean_offset: torch.Tensor | None

    def __len__(self) -> int:
        return int(self.advantages.shape[0])


@dataclass(frozen=True)
class BatchSpec:
    """How trajectories become a :class:`TaskBatch` (the agent's config, in the units it needs)."""

    obs_scale: float
    action_limit: float
    reward_scale: float
    gamma: float
    gae_lambda: float
    normalize_advantages: bool
    baseline: LinearFeatureBaseline
    dtype: torch.dtype
    device: torch.device
    mean_offset_fn: Callable[[np.ndarray, int], np.ndarray] | None = None


def advantages_of(trajectories: Sequence[Trajectory], spec: BatchSpec) -> list[np.ndarray]:
    """Per-episode GAE advantages with a baseline fit to these episodes (not yet normalised)."""
    if not trajectories:
        raise ValueError("cannot build a policy-gradient batch from zero trajectories")
    rewards = [np.asarray(t.rewards, dtype=np.float64) * spec.reward_scale for t in trajectories]
    returns = [discounted_cumsum(r, spec.gamma) for r in rewards]
    features = [baseline_features(np.asarray(t.obs, dtype=np.float64) * spec.obs_scale) for t in trajectories]
    coeffs = spec.baseline.fit(features, returns)
    return [
        gae_advantages(r, f @ coeffs, spec.gamma, spec.gae_lambda)
        for r, f in zip(rewards, features, strict=True)
    ]


def _episode_offsets(traj: Trajectory, fn: Callable[[np.ndarray, int], np.ndarray]) -> np.ndarray:
    """The residual controller's action at every step of one episode, one step at a time."""
    obs = np.asarray(traj.obs, dtype=np.float64)
    return np.concatenate([fn(obs[t : t + 1], t) for t in range(len(obs))], axis=0)


def task_batch(trajectories: Sequence[Trajectory], spec: BatchSpec) -> TaskBatch:
    """The flattened, normalised policy-gradient batch of one task's episodes."""
    adv = np.concatenate(advantages_of(trajectories, spec))
    if spec.normalize_advantages:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    obs = np.concatenate([np.asarray(t.obs, dtype=np.float64) for t in trajectories]) * spec.obs_scale
    actions = np.concatenate([np.asarray(t.actions, dtype=np.float64) for t in trajectories])
    actions = np.clip(actions / spec.action_limit, -1.0, 1.0)

    def tensor(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, dtype=spec.dtype, device=spec.device)

    offset = None
    if spec.mean_offset_fn is not None:
        offset = tensor(np.concatenate([_episode_offsets(t, spec.mean_offset_fn) for t in trajectories]))
    return TaskBatch(tensor(obs), tensor(actions), tensor(adv), offset)
