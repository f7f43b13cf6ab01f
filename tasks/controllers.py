"""The paper's hand-engineered controller pi_H (§V-B) and the policies built from it.

``pi_h(obs, step, goal)`` is the P controller ``k_p(step) * (goal - obs)`` with
``k_p = [0.2, 0.2, 0]`` for steps 0-2 (align first) and ``[0.2, 0.2, 0.2]`` afterwards (then
insert). The state is the end-effector position relative to the *assumed* goal, so the default
goal is the origin and the controller needs no task knowledge. It does not clip: the environment
clips the executed displacement to ``ACTION_LIMIT``.

Policies (all implement ``tasks.policy.Policy``):

* ``HandEngineeredPolicy()`` -- HE-NG, the controller on the noisy assumed goal;
  ``HandEngineeredPolicy(goals={task_id: goal})`` -- HE-DG, aimed at a per-task goal in the
  state frame (the last state of the task's demonstration).
* ``ExpertPolicy(goals)`` -- the controller with the accurate goal: the true fully inserted
  position of the peg as it sits in the gripper, (N, 3) in each episode's state frame. It is
  *privileged*, and only what holds the truth builds one: ``TaskOracle.expert_rollouts`` (handed
  to privileged methods only), ``Suite.demonstration``, or a caller that drew the resets itself.
  The rollout code never hands a policy the goals.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

ACTION_LIMIT = 0.002
ALIGN_STEPS = 3
KP_ALIGN = np.array([0.2, 0.2, 0.0])
KP_INSERT = np.array([0.2, 0.2, 0.2])


def pi_h(obs: np.ndarray, step: int, goal: np.ndarray | None = None) -> np.ndarray:
    """The P controller of §V-B on (N, 3) or (3,) states; returns displacements of the same shape (m)."""
    obs = np.asarray(obs, dtype=float)
    if obs.shape[-1] != 3 or obs.ndim not in (1, 2):
        raise ValueError(f"pi_h expects states of shape (3,) or (N, 3), got {obs.shape}")
    if step < 0:
        raise ValueError(f"pi_h: step must be >= 0, got {step}")
    kp = KP_ALIGN if step < ALIGN_STEPS else KP_INSERT
    target = 0.0 if goal is None else np.asarray(goal, dtype=float)
    return kp * (target - obs)


def demonstration_goal(demonstration) -> np.ndarray:
    """The goal a demonstration (a ``tasks.trajectory.Trajectory``) reveals in the state frame: the
    state it ended in, its last ``next_obs``. HE-DG aims pi_H there, and so does ``mrpl-demo-aim``."""
    if len(demonstration) == 0:
        raise ValueError("an empty demonstration reveals no goal")
    return np.asarray(demonstration.next_obs[-1], dtype=float).reshape(3)


class HandEngineeredPolicy:
    """pi_H on the assumed goal (HE-NG) or, with ``goals``, on a per-task goal (HE-DG)."""

    def __init__(self, goals: Mapping[int, np.ndarray] | None = None) -> None:
        self.goals = None
        if goals is not None:
            self.goals = {int(k): np.asarray(v, float).reshape(3) for k, v in goals.items()}
        self._goal: np.ndarray | None = None

    def reset(self, task_ids: Sequence[int]) -> None:
        if self.goals is None:
            self._goal = None
            return
        missing = [t for t in task_ids if int(t) not in self.goals]
        if missing:
            raise KeyError(f"HandEngineeredPolicy has no goal for tasks {missing}")
        self._goal = np.array([self.goals[int(t)] for t in task_ids])

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        return pi_h(obs, step, self._goal)


class ExpertPolicy:
    """pi_H with the accurate goal (true hole position, true peg pose): the demonstrator.

    ``goals`` (N, 3) holds the true goal of each row of the one batch it is reset for, in that
    episode's state frame (``tasks.episode.EpisodeFrame.true_goal_state``).
    """

    def __init__(self, goals: np.ndarray) -> None:
        goals = np.asarray(goals, dtype=float)
        if goals.ndim != 2 or goals.shape[1] != 3:
            raise ValueError(f"ExpertPolicy needs (N, 3) goals, one per episode row, got shape {goals.shape}")
        self._goal = goals

    def reset(self, task_ids: Sequence[int]) -> None:
        if len(task_ids) != len(self._goal):
            raise ValueError(
                f"ExpertPolicy holds goals for {len(self._goal)} episode rows, reset with {len(task_ids)}"
            )

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        return pi_h(obs, step, self._goal)
