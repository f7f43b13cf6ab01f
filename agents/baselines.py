"""The methods of §V-A that learn nothing: HE-NG, HE-DG and random search.

They sit behind the same interface as the learners so that the runner, the figures and the tables
treat every method alike: ``train_iteration`` does nothing, each is declared (in
``agents.catalogue``) with ``trains=False``, and the adapter hands out the same controller for every
trial.

* ``he-ng``: the hand-engineered P controller pi_H aimed at the noisy assumed goal (the origin of
  the state frame): ``tasks.controllers.HandEngineeredPolicy()``.
* ``he-dg``: pi_H aimed at the goal read from the demonstration, i.e. the state in which the
  demonstration ended (its last ``next_obs``): ``HandEngineeredPolicy(goals={task: goal})``.
* ``true-aim`` [privileged]: pi_H aimed at the true hole, read from the task oracle the runner hands
  privileged methods (``tasks.suites.TaskOracle.goal_offset``), and not told the reset's grasp error
  or per-reset noise: the bracket of what perfect vision plus the demonstration allow a straight-down
  insertion (Table I extended's bracket row). It reads no demonstration.
* ``random-search`` (§V-A, after [29]): pick a point uniformly in a 3 mm square centred on the
  assumed goal, move above it, move down; when the descent stalls above full depth (no new lowest
  point for ``stall_steps`` steps: the peg rests on the surface, or the executor's force guard keeps
  lifting it), lift a little and try the next point; at most ``max_attempts`` points per episode.
  The points come from a generator seeded by the agent's seed and the task id.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.interface import Adapter, Agent, Sampler
from tasks.controllers import ACTION_LIMIT, HandEngineeredPolicy, demonstration_goal
from tasks.policy import Policy
from tasks.runtime import DEFAULT_RUNTIME
from tasks.trajectory import Trajectory


@dataclass(frozen=True)
class HandEngineeredConfig:
    """HE-NG and HE-DG have nothing to tune: the controller is the paper's P controller."""


@dataclass(frozen=True)
class RandomSearchConfig:
    """Random search of §V-A."""

    square_size: float = 0.003
    """Side of the square, centred on the assumed goal, from which insertion points are drawn (m)."""
    max_attempts: int = 10
    """Insertion points tried per episode at most (after the last one the search keeps pressing)."""
    stall_steps: int = 2
    """Descent steps without a new lowest point that make an attempt count as failed."""
    progress: float = 0.0002
    """How much lower than the lowest point so far a step must end to count as progress (m)."""
    lift: float = 0.002
    """How far the peg is raised above the stall height before moving to the next point (m)."""
    align_tolerance: float = 0.0002
    """Horizontal distance to the point (m) below which the descent starts."""

    def __post_init__(self) -> None:
        for name in ("square_size", "max_attempts", "stall_steps", "progress", "align_tolerance"):
            if getattr(self, name) <= 0:
                raise ValueError(f"RandomSearchConfig.{name} must be positive, got {getattr(self, name)!r}")
        if self.lift < 0:
            raise ValueError(f"RandomSearchConfig.lift must be >= 0, got {self.lift!r}")


class _FixedPolicyAdapter(Adapter):
    """An adaptation session that hands out the same policy for every trial."""

    def __init__(self, policy: Policy) -> None:
        self._policy = policy

    def policy(self) -> Policy:
        return self._policy

    def observe(self, trial: Trajectory) -> None:
        """Nothing to learn from a trial."""


class _NonLearningAgent(Agent):
    """Common part of the baselines: no training, no state beyond the config."""

    config_cls: type = HandEngineeredConfig

    def __init__(self, config: Any = None, *, seed: int = 0, device: str = DEFAULT_RUNTIME.device) -> None:
        self.config = config if config is not None else self.config_cls()
        self.seed = int(seed)
        self.device = device

    def train_iteration(self, sampler: Sampler) -> dict[str, float]:
        return {}

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state:
            raise ValueError(f"method '{self.name}' has no trained state, got keys {sorted(state)}")


class HENGAgent(_NonLearningAgent):
    """HE-NG: pi_H on the noisy assumed goal."""

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        return _FixedPolicyAdapter(HandEngineeredPolicy())


class HEDGAgent(_NonLearningAgent):
    """HE-DG: pi_H aimed at where the demonstration ended (the demo's final next_obs)."""

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        if demonstration is None or len(demonstration) == 0:
            raise ValueError("method 'he-dg' aims at the goal of a demonstration, but none was given")
        return _FixedPolicyAdapter(
            HandEngineeredPolicy(goals={int(task_id): demonstration_goal(demonstration)})
        )


class TrueAimAgent(_NonLearningAgent):
    """True-hole aim [privileged]: pi_H aimed at the task's true hole, not told the grasp error.

    The true fully inserted position lies at ``-goal_offset`` in the state frame, up to the reset's
    grasp error and per-reset noise, which no demonstration can reveal and which it is not told.
    """

    def __init__(self, config: Any = None, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, seed=seed, device=device)
        self._oracle = None

    def attach_oracle(self, oracle: Any) -> None:
        """Take the simulator's task knowledge (a ``tasks.suites.TaskOracle``)."""
        self._oracle = oracle

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        if self._oracle is None:
            raise RuntimeError(
                "method 'true-aim' is privileged and needs a task oracle (attach_oracle), "
                "which this caller did not provide"
            )
        offset = np.asarray(self._oracle.goal_offset(int(task_id)), dtype=float)
        goal = np.array([-offset[0], -offset[1], 0.0])
        return _FixedPolicyAdapter(HandEngineeredPolicy(goals={int(task_id): goal}))


class RandomSearchPolicy:
    """The random search of §V-A as a batched, stateful ``Policy`` (one search per row)."""

    def __init__(self, config: RandomSearchConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self._points: np.ndarray | None = None

    def reset(self, task_ids: Sequence[int]) -> None:
        n, cfg = len(task_ids), self.config
        half = 0.5 * cfg.square_size
        self._points = self.rng.uniform(-half, half, size=(n, cfg.max_attempts, 2))
        self._attempt = np.zeros(n, dtype=int)
        self._descending = np.zeros(n, dtype=bool)
        self._hold_z = np.zeros(n)
        self._lowest = np.full(n, np.inf)
        self._stalled = np.zeros(n, dtype=int)

    def attempts(self) -> np.ndarray:
        """Points tried so far per row (1-based), for analysis and tests."""
        return self._attempt + 1

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        if self._points is None:
            raise RuntimeError("RandomSearchPolicy.act called before reset")
        cfg = self.config
        obs = np.asarray(obs, dtype=float)
        rows = np.arange(len(obs))
        if step == 0:
            self._hold_z = obs[:, 2].copy()
        # Bookkeeping of the descent that the previous action made.
        progressed = obs[:, 2] < self._lowest - cfg.progress
        self._lowest = np.where(self._descending, np.minimum(self._lowest, obs[:, 2]), self._lowest)
        self._stalled = np.where(self._descending & ~progressed, self._stalled + 1, 0)
        more_left = self._attempt < cfg.max_attempts - 1
        failed = self._descending & (self._stalled >= cfg.stall_steps) & more_left
        self._attempt = np.where(failed, self._attempt + 1, self._attempt)
        self._hold_z = np.where(failed, obs[:, 2] + cfg.lift, self._hold_z)
        self._descending &= ~failed
        # Move above the current point at the hold height; descend once aligned.
        target = self._points[rows, self._attempt]
        offset = target - obs[:, :2]
        aligned = np.hypot(offset[:, 0], offset[:, 1]) <= cfg.align_tolerance
        start = ~self._descending & aligned
        self._descending |= start
        self._lowest = np.where(start, obs[:, 2], self._lowest)
        self._stalled = np.where(start, 0, self._stalled)
        dz = np.where(self._descending, -ACTION_LIMIT, self._hold_z - obs[:, 2])
        return np.clip(np.column_stack([offset, dz]), -ACTION_LIMIT, ACTION_LIMIT)


class RandomSearchAgent(_NonLearningAgent):
    """Random search: seeded by the agent's seed and the task id."""

    config_cls = RandomSearchConfig

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, int(task_id)]))
        # One policy for the whole session: its generator moves on from trial to trial.
        return _FixedPolicyAdapter(RandomSearchPolicy(self.config, rng))
