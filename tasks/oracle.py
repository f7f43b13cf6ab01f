"""``TaskOracle``: the privileged task knowledge of a suite's tasks (each task's goal offset, the
part of a reset a demonstration cannot reveal, and the expert's episodes), the one door to it.
``Suite.oracle`` builds one from its task specs; it lives apart from ``tasks.suites`` (which
re-exports it) because it needs nothing of a suite but those specs, and keeps that module to the
suites and their registry.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tasks.controllers import ExpertPolicy
from tasks.env import TaskSpec
from tasks.episode import EpisodeFrame
from tasks.rollout import RolloutSampler
from tasks.trajectory import Trajectory


class TaskOracle:
    """What the simulator knows about tasks and a real method would not: handed only to methods that
    declare themselves privileged (see ``agents.registry``), never part of an observation.

    ``goal_offset(task_id)``: the task's fixed goal offset in the state frame (m, 2-D): the true
    fully inserted position is at ``-goal_offset`` (plus any per-reset noise) in the state. It is
    the hole-position error minus the task's fixed state noise. ``reset_uncertainty(task_id)``:
    the half-width (m) of the per-reset state noise, which a demonstration of the task cannot
    reveal because each reset draws it anew (0 where the noise is fixed per task).
    """

    def __init__(self, tasks: dict[int, TaskSpec]) -> None:
        self._tasks = dict(tasks)

    def merged(self, *others: TaskOracle) -> TaskOracle:
        """One oracle over this one's tasks and those of ``others`` (e.g. the train and test splits)."""
        tasks = dict(self._tasks)
        for other in others:
            tasks.update(other._tasks)
        return TaskOracle(tasks)

    @property
    def task_ids(self) -> list[int]:
        return sorted(self._tasks)

    def _spec(self, task_id: int) -> TaskSpec:
        try:
            return self._tasks[int(task_id)]
        except KeyError:
            raise KeyError(f"the task oracle knows no task {task_id!r} (it knows {self.task_ids})") from None

    def goal_offset(self, task_id: int) -> np.ndarray:
        spec = self._spec(task_id)
        return np.asarray(spec.hole_error, dtype=float) - np.asarray(spec.fixed_noise[:2], dtype=float)

    def reset_uncertainty(self, task_id: int) -> float:
        return float(self._spec(task_id).state_noise)

    def expert_rollouts(
        self, sampler: RolloutSampler, task_ids: Sequence[int], episodes: int = 1
    ) -> list[Trajectory]:
        """``sampler.rollouts(task_ids, expert, episodes)`` for the expert (pi_H aimed at each
        episode's true goal): the same resets from the sampler's generator, the same env steps
        counted; the goals come from this oracle's task specs and the drawn resets."""
        if not isinstance(sampler, RolloutSampler):
            raise TypeError(
                f"expert_rollouts needs a tasks.rollout.RolloutSampler, got {type(sampler).__name__}"
            )
        known = {int(t): self._spec(t) for t in task_ids}  # an unknown task fails before any draw
        rows, specs_, inits = sampler._draw(task_ids, episodes)
        goals = EpisodeFrame([known[t] for t in rows], inits).true_goal_state()
        return sampler._run(rows, specs_, inits, ExpertPolicy(goals))
