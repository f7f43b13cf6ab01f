"""PEARL's point robot (oyster's ``point-robot``), rebuilt as an outside check of the meta-RL code.

Why it is here: on the peg tasks the goal offset reaches the reward only at second order, so a
task encoder that learns nothing there says little about the code. On this task the reward is the
distance to the goal itself, PEARL is known to solve it, and the same learner should too.

The rules (oyster, ``rlkit/envs/point_robot.py`` and ``configs/point-robot.json``): a point in the
plane, s' = s + a with a in [-0.1, 0.1]^2 (the policy's [-1, 1] scaled and clipped), reward
-||s' - g||, start U(-1, 1)^2 at every reset, goals U(-1, 1)^2, horizon 20, no early end. oyster
draws its 100 goals after ``np.random.seed(1337)`` in (x, y) pairs; ``draw_goals`` draws the same
numbers from an explicit ``RandomState(1337)``. The first 80 train, the last 20 test.

Embedding in the project's 3-D interfaces (``Policy``, ``Trajectory``, ``Sampler``): one oyster
unit is ``UNIT`` metres, chosen so that oyster's step bound 0.1 is exactly the project's
``ACTION_LIMIT``; states carry a third coordinate that is always 0, and the third action axis is
clipped and recorded like the others but moves nothing (a dead axis), so the critics only ever
judge actions the data contain. Trajectories are in metres like every other task's; ``oyster``
helpers convert back.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np

from tasks.controllers import ACTION_LIMIT
from tasks.policy import Policy, reward_observer
from tasks.trajectory import Trajectory

MAX_STEP = 0.1
"""oyster's action bound per axis, in its units."""
UNIT = ACTION_LIMIT / MAX_STEP
"""Metres per oyster unit: the point world is a 4 cm square and a full step is ``ACTION_LIMIT``."""
HORIZON = 20
"""Steps per episode (oyster's ``max_path_length``); episodes never end early."""
NUM_GOALS = 100
NUM_TRAIN = 80
"""The first 80 goals train, the last 20 test (oyster's ``n_train_tasks`` / ``n_eval_tasks``)."""
GOAL_SEED = 1337
"""oyster's ``np.random.seed`` before drawing its goals."""
TRAIN_IDS = tuple(range(NUM_TRAIN))
TEST_IDS = tuple(range(NUM_TRAIN, NUM_GOALS))


def draw_goals(seed: int = GOAL_SEED, count: int = NUM_GOALS) -> np.ndarray:
    """(count, 2) goals U(-1, 1)^2 in oyster units, from an explicit generator (oyster's numbers)."""
    if count < 1:
        raise ValueError(f"draw_goals: count must be >= 1, got {count}")
    return np.random.RandomState(seed).uniform(-1.0, 1.0, size=(count, 2))


def oyster_step(state: np.ndarray, action: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One step in oyster units: (N, 2) states, (N, 2) requested actions, (N, 2) goals.

    Returns (next state, reward); the action is clipped to +-``MAX_STEP`` per axis first.
    """
    next_state = state + np.clip(action, -MAX_STEP, MAX_STEP)
    return next_state, -np.linalg.norm(next_state - goal, axis=-1)


def greedy_return(start: np.ndarray, target: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Return (oyster units) of stepping each axis towards ``target`` at full speed from ``start``.

    With ``target = goal`` this is the goal-aware optimum: after t steps the reachable set is the
    box of half-width 0.1 t around the start, per-axis full-speed motion sits at the point of that
    box nearest the goal (per-axis clipping is the projection onto a box) at every t at once, so no
    policy has a larger return. With ``target = 0`` it is the move-to-the-centre policy, the best
    a policy that does not know the goal can do against goals uniform on the square (the centre
    minimises the expected distance). (N, 2) arrays in, (N,) returns out.
    """
    state = np.array(start, dtype=float)
    total = np.zeros(len(state))
    for _ in range(HORIZON):
        state, reward = oyster_step(state, target - state, goal)
        total += reward
    return total


class PointRobotSampler:
    """Rollouts of a ``Policy`` on point-robot goals (implements ``agents.interface.Sampler``).

    ``goals`` (G, 2) in oyster units, indexed by task id; ``task_ids`` the tasks it trains on.
    Starts are drawn from ``rng`` in row order (task-major), one per episode.
    """

    def __init__(self, goals: np.ndarray, task_ids: Sequence[int], rng: np.random.Generator) -> None:
        self.goals = np.asarray(goals, dtype=float)
        if self.goals.ndim != 2 or self.goals.shape[1] != 2:
            raise ValueError(f"PointRobotSampler: goals must have shape (G, 2), got {self.goals.shape}")
        self.task_ids = [int(t) for t in task_ids]
        self._check(self.task_ids)
        self.rng = rng
        self.env_steps = 0

    def _check(self, task_ids: Sequence[int]) -> None:
        unknown = [t for t in task_ids if not 0 <= t < len(self.goals)]
        if unknown:
            raise KeyError(f"PointRobotSampler: unknown task ids {unknown} (goals 0..{len(self.goals) - 1})")

    def rollouts(self, task_ids: Sequence[int], policy: Policy, episodes: int = 1) -> list[Trajectory]:
        if episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {episodes}")
        task_ids = [int(t) for t in task_ids]
        self._check(task_ids)
        rows = [t for t in task_ids for _ in range(episodes)]
        n = len(rows)
        goal = self.goals[rows]
        state = self.rng.uniform(-1.0, 1.0, size=(n, 2))
        obs = np.zeros((HORIZON + 1, n, 3))
        act = np.zeros((HORIZON, n, 3))
        rew = np.zeros((HORIZON, n))
        obs[0, :, :2] = state * UNIT
        policy.reset(rows)
        observer = reward_observer(policy)
        for t in range(HORIZON):
            a = np.asarray(policy.act(obs[t].copy(), t), dtype=float)
            if a.shape != (n, 3):
                raise ValueError(f"policy.act returned shape {a.shape}, expected {(n, 3)}")
            executed = np.clip(a / UNIT, -MAX_STEP, MAX_STEP)
            state, reward = oyster_step(state, executed[:, :2], goal)
            act[t] = executed * UNIT
            rew[t] = reward * UNIT
            obs[t + 1, :, :2] = state * UNIT
            if observer is not None:
                observer(rew[t].copy(), t)
        self.env_steps += n * HORIZON
        no_success = np.zeros(HORIZON, dtype=bool)
        return [
            Trajectory(
                task_id=rows[i],
                obs=obs[:-1, i].copy(),
                actions=act[:, i].copy(),
                rewards=rew[:, i].copy(),
                next_obs=obs[1:, i].copy(),
                success=no_success.copy(),
            )
            for i in range(n)
        ]

    def state_dict(self) -> dict[str, Any]:
        return {"rng": copy.deepcopy(self.rng.bit_generator.state), "env_steps": self.env_steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = copy.deepcopy(state["rng"])
        self.env_steps = int(state["env_steps"])


def oyster_states(trajectory: Trajectory) -> np.ndarray:
    """The (T + 1, 2) visited states of a trajectory in oyster units (start first)."""
    return np.vstack([trajectory.obs[:1, :2], trajectory.next_obs[:, :2]]) / UNIT


def oyster_return(trajectory: Trajectory) -> float:
    """A trajectory's return in oyster units (minus the summed distances)."""
    return trajectory.episode_return / UNIT
