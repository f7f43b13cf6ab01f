"""The record of one episode, shared by the tasks (which produce it) and the agents (which learn from it).

It lives in ``tasks`` because that is the lowest layer: demonstrations are produced here, and the
agents and the runner only read them. All arrays are numpy, all lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """One episode of one task, as transitions (s_t, u'_t, r_t, s_{t+1}).

    ``actions`` are the displacements that were *executed* (u' in the paper, after clipping to the
    action range). A residual agent recovers its own part as ``u = u' - pi_H(s, t)``.
    ``success[t]`` says whether the peg was inserted after step t; an episode stops at the first
    success, so only its last entry can be True.
    ``info`` holds per-step arrays for analysis (e.g. ``peak_force`` (T,), ``true_rel_pos`` (T, 3),
    ``wrench`` (T, 6)); learning code must not read it.
    """

    task_id: int
    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    success: np.ndarray
    info: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.rewards)
        for name in ("obs", "actions", "next_obs", "success"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"Trajectory.{name} has {len(getattr(self, name))} rows, rewards has {n}")

    def __len__(self) -> int:
        return len(self.rewards)

    @property
    def episode_return(self) -> float:
        """Sum of rewards (undiscounted)."""
        return float(np.sum(self.rewards))

    @property
    def succeeded(self) -> bool:
        """True when the peg was inserted at some step of the episode."""
        return bool(np.any(self.success))

    @property
    def insertion_step(self) -> int | None:
        """Number of env steps until insertion (1-based), or None when the episode failed."""
        hits = np.flatnonzero(self.success)
        return int(hits[0]) + 1 if len(hits) else None

    def transitions(self) -> np.ndarray:
        """The (T, 10) context rows (s, u', r, s') used by the task encoder."""
        return np.concatenate([self.obs, self.actions, self.rewards[:, None], self.next_obs], axis=1)
