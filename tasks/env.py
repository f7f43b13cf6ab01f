"""One peg-in-hole task as a ``dm_env.Environment`` (a thin subclass of dm_control's ``control.Environment``).

The episode rules (state frame, reward, success, termination, time limit, reset draws) are those
of ``tasks.episode``, which the batched ``RolloutSampler`` uses too: the env's task hooks step a
one-row ``tasks.episode.Episodes`` over the env's own physics, so one reset stepped here and by
``run_episodes`` with the same actions gives the same numbers bit for bit.

* Observation: ``"state"``, the paper's 3-D state ``ee_position - assumed_goal + noise`` (m). The
  assumed goal is the fully inserted end-effector position displaced horizontally by the task's
  hole-position error; ``noise`` is a horizontal offset drawn at every reset (the paper's "fixed
  horizontal noise added to the state after each reset", U(-1, 1) mm on ``sim``). On ``pegs14`` a
  grasp pose error of the peg in the gripper (horizontal and yaw, within the peg's clearance; on
  ``pegs14-loosegrasp`` U(-1, 1) mm and U(-1, 1) deg; applied to the physics) plays that role
  instead. Beyond the paper's state, the observation also holds two
  readings a real force-torque sensor gives: ``"wrench"`` (filtered contact wrench on the peg at
  the end of the step, N and N m) and ``"peak_force"`` (largest contact force during the step, N).
* Privileged quantities (the true offset of the tip to its inserted position, the true goal, the
  grasp error) are never observed: ``env.last_info["true_rel_pos"]`` after a step and
  ``env.privileged_info()`` at any time after a reset hold them, for analysis only.
* Reward: the task's reward reading (``tasks.episode.REWARD_READINGS``).
* Success: the tip within ``SUCCESS_DEPTH`` = 5 mm of full depth and inside the hole. On a task of
  the ``terminal`` episode-end reading (``tasks.episode.EPISODE_ENDS``, every suite but
  ``sim-authors``) the episode ends there: a LAST step with discount 0. On a ``fixed-horizon`` one
  (``sim-authors``), and on any episode that does not succeed, it ends after ``max_steps`` = 50
  steps with discount 1 (a time limit, not a terminal state).
* Initial state: the peg tip 10 mm above the rim, horizontally at the assumed goal plus a seeded
  U(-0.5, 0.5) mm offset per axis, at rest. The same convention holds for every suite, so a
  policy trained on ``sim`` sees the same start on ``pegs14``.
* One step is Algorithm 3 (``tasks.executor``) on the clipped action; the executed action is
  in ``env.last_info["action"]``.

The peg's position is taken from the slide joints (the wrist) plus the grasp offset; the wrist's
small rotational compliance (< 0.1 deg at 10 N) is neglected there.

Units: metres (and N, N m, rad), as everywhere in ``tasks`` and in the logs. The scale a learner
may want (the state is a few thousandths of a metre) lives in the gymnasium interface,
``tasks.gym_env`` (its ``scale`` option, centimetres by default), never here.

``TaskSpec``, ``draw_episode`` and the other episode helpers are re-exported from
``tasks.episode`` for the callers that import them from here.
"""

from __future__ import annotations

from collections import OrderedDict

import dm_env
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from tasks import executor
from tasks.controllers import ACTION_LIMIT
from tasks.episode import (
    MAX_STEPS,
    MM,
    SUCCESS_DEPTH,
    EpisodeInit,
    Episodes,
    TaskSpec,
    apply_episode,
    clip_action,
    draw_episode,
    reset_data,
)
from tasks.scene import compile_scene

__all__ = [
    "MAX_STEPS",
    "MM",
    "SUCCESS_DEPTH",
    "EpisodeInit",
    "PegInHoleEnv",
    "PegInHoleTask",
    "TaskSpec",
    "apply_episode",
    "clip_action",
    "draw_episode",
    "reset_data",
]


class PegInHoleTask(control.Task):
    """The dm_control task: its hooks draw a reset, run the shared episode step and read its results.

    ``stepper`` is the ``executor.Stepper`` over the env's physics; the env sets it (a caller may
    swap in one that records the substeps) and every reset builds the episode over it.
    """

    def __init__(self, spec: TaskSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self._rng = rng
        self.stepper: executor.Stepper | None = None
        self.episode: Episodes | None = None
        self.init: EpisodeInit | None = None
        scene = compile_scene(spec.peg)
        self.peg_body = scene.peg_body
        self.tare = scene.tare[None]

    @property
    def random(self) -> np.random.Generator:
        return self._rng

    def reseed(self, rng: np.random.Generator) -> None:
        """Draw the following resets from ``rng``."""
        self._rng = rng

    def initialize_episode(self, physics) -> None:
        self.init = draw_episode(self.spec, self._rng)
        apply_episode(physics.model.ptr, self.peg_body, self.init)
        reset_data(physics.model.ptr, physics.data.ptr, self.init)
        self.episode = Episodes(
            [self.spec],
            [self.init],
            [(np.zeros(1, dtype=np.int64), self.stepper)],
            self.tare,
            count_warnings=True,
        )

    def before_step(self, action, physics) -> None:
        """Run the step (Algorithm 3 and the episode rules) on the clipped ``action`` (3,)."""
        self.episode.step(clip_action(action)[None])

    def get_observation(self, physics) -> OrderedDict:
        ep = self.episode
        return OrderedDict(
            state=ep.state()[0], wrench=ep.wrench[0].copy(), peak_force=np.float64(ep.peak_force[0])
        )

    def observation_spec(self, physics) -> OrderedDict:
        return OrderedDict(
            state=specs.Array((3,), np.float64, "state"),
            wrench=specs.Array((6,), np.float64, "wrench"),
            peak_force=specs.Array((), np.float64, "peak_force"),
        )

    def get_reward(self, physics) -> float:
        return float(self.episode.last.reward[0])

    def get_termination(self, physics) -> float | None:
        return self.episode.discount(0)

    def action_spec(self, physics) -> specs.BoundedArray:
        return specs.BoundedArray((3,), np.float64, -ACTION_LIMIT, ACTION_LIMIT, "displacement")


class PegInHoleEnv(control.Environment):
    """A peg-in-hole task; a step runs Algorithm 3 (through the task's hooks) instead of fixed substeps.

    ``last_info`` holds the facts of the last step: ``success``, ``insertion_step`` (1-based, or
    None), ``peak_force`` (N), ``guard`` / ``lifted`` (Algorithm 3 branches taken), ``substeps``,
    ``warnings`` (MuJoCo warnings raised during the step), ``action`` (the executed u') and,
    privileged, ``true_rel_pos``. ``privileged_info()`` gives the privileged quantities of the
    current state.
    """

    def __init__(self, spec: TaskSpec, rng: np.random.Generator | int = 0) -> None:
        if not isinstance(rng, np.random.Generator):
            rng = np.random.default_rng(rng)
        scene = compile_scene(spec.peg)
        physics = dm_mujoco.Physics.from_model(wrapper.MjModel(scene.new_model()))
        super().__init__(physics, PegInHoleTask(spec, rng), legacy_step=False)
        self.spec = spec
        self._stepper: executor.Stepper = executor.SerialStepper([physics.model.ptr], [physics.data.ptr])
        self.last_info: dict = {}

    def reset(self) -> dm_env.TimeStep:
        self.last_info = {}
        self._task.stepper = self._stepper
        return super().reset()

    def reseed(self, rng: np.random.Generator | int) -> None:
        """Draw the following resets from ``rng`` (a generator, or a seed for a new one)."""
        self._task.reseed(rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng))

    def step(self, action) -> dm_env.TimeStep:
        """dm_env plumbing only: the task's hooks run the step and decide its reward and end."""
        if self._reset_next_step:
            return self.reset()
        task = self._task
        task.before_step(action, self._physics)
        self._step_count += 1
        self.last_info = task.episode.step_info(0)
        reward = task.get_reward(self._physics)
        obs = task.get_observation(self._physics)
        discount = task.get_termination(self._physics)
        if discount is not None:
            self._reset_next_step = True
            return dm_env.TimeStep(dm_env.StepType.LAST, reward, discount, obs)
        return dm_env.TimeStep(dm_env.StepType.MID, reward, 1.0, obs)

    def privileged_info(self) -> dict:
        """The current episode's privileged quantities (see ``tasks.episode.Episodes.privileged``)."""
        if self._task.episode is None:
            raise RuntimeError("privileged_info() needs a reset first")
        return self._task.episode.privileged(0)

    def expert_goal(self) -> np.ndarray:
        """The accurate goal of the current episode in its state frame (for the expert)."""
        return self.privileged_info()["true_goal_state"]
