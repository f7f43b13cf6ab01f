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
    ``success[t]`` says whether the peg was inserted after step t. On a ``terminal`` task (the
    episode-end reading, ``tasks.episode.EPISODE_ENDS``) an episode stops at its first success, so
    only its last entry can be True; on a ``fixed-horizon`` one every step runs and any may be.
    ``terminal`` says whether the episode ended in a terminal state (its success on a ``terminal``
    task): the replay's "done" flag, never set on a ``fixed-horizon`` episode.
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
    terminal: bool = False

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
        """True when the peg was inserted at the episode's last step: the success of either episode-end
        reading (a ``terminal`` episode's last step is its first success, if any; a ``fixed-horizon``
        episode is scored at its last step, as the authors' evaluation is)."""
        return bool(len(self.success)) and bool(self.success[-1])

    @property
    def insertion_step(self) -> int | None:
        """Number of env steps until the first insertion (1-based), or None when the peg never was."""
        hits = np.flatnonzero(self.success)
        return int(hits[0]) + 1 if len(hits) else None

    def terminals(self) -> np.ndarray:
        """The (T,) float "done" flags of the replay: 1 at the last step of an episode that ended in a
        terminal state, else 0 (a ``fixed-horizon`` step is never terminal: its value bootstraps)."""
        done = np.zeros(len(self), dtype=float)
        if self.terminal and len(self):
            done[-1] = 1.0
        return done

    def transitions(self) -> np.ndarray:
        """The (T, 10) context rows (s, u', r, s') used by the task encoder."""
        return np.concatenate([self.obs, self.actions, self.rewards[:, None], self.next_obs], axis=1)
