"""One peg-in-hole task as a ``dm_env.Environment`` (a thin subclass of dm_control's ``control.Environment``).

Conventions (shared by the single env and the batched ``RolloutSampler``, through ``EpisodeBatch``):

* State (the policy input, observation key ``"state"``): ``ee_position - assumed_goal + noise``
  (m). The assumed goal is the fully inserted end-effector position displaced horizontally by the
  task's hole-position error; ``noise`` is a horizontal offset drawn at every reset (the paper's
  "fixed horizontal noise added to the state after each reset", U(-1, 1) mm on ``sim``). On
  ``pegs14`` a grasp pose error of the peg in the gripper (horizontal offset U(-1, 1) mm, yaw
  U(-1, 1) deg, applied to the physics) plays that role instead.
* The observation also holds, for analysis only: ``"true_rel_pos"`` (peg tip minus the fully
  inserted tip position), ``"wrench"`` (filtered contact wrench on the peg, N and N m) and
  ``"peak_force"`` (largest contact force seen during the step, N).
* Reward: minus the Euclidean distance (m) from the peg tip to its fully inserted position.
* Success: the tip within ``SUCCESS_DEPTH`` = 5 mm of full depth and inside the hole. By default
  (``terminate_on_success``) the episode ends there: a LAST step with discount 0. Otherwise it
  ends after ``max_steps`` = 50 steps with discount 1 (a time limit, not a terminal state).
* Initial state: the peg tip 10 mm above the rim, horizontally at the assumed goal plus a seeded
  U(-0.5, 0.5) mm offset per axis, at rest. The same convention holds for every suite, so a
  policy trained on ``sim`` sees the same start on ``pegs14``.
* One step is Algorithm 3 (``tasks.executor``) on the clipped action; the executed action is
  in ``env.last_info["action"]``.

The peg's position is taken from the slide joints (the wrist) plus the grasp offset; the wrist's
small rotational compliance (< 0.1 deg at 10 N) is neglected there.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import dm_env
import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from tasks import executor
from tasks.controllers import ACTION_LIMIT
from tasks.pegs import PegSpec
from tasks.scene import HOLE_DEPTH, compile_scene

SUCCESS_DEPTH = 0.005
MAX_STEPS = 50
MM = 1e-3


@dataclass(frozen=True, eq=False)
class TaskSpec:
    """Everything that defines one task and the randomness of its resets (lengths in metres)."""

    peg: PegSpec
    label: str
    hole_error: tuple[float, float] = (0.0, 0.0)
    state_noise: float = 1.0 * MM
    fixed_noise: tuple[float, float] = (0.0, 0.0)
    """A horizontal state offset shared by every reset of the task (m): the per-task reading of the
    paper's state noise (suite ``sim-tasknoise``), added to the per-reset draw of ``state_noise``."""
    grasp_error: float = 0.0
    grasp_yaw: float = 0.0
    start_offset: float = 0.5 * MM
    start_height: float = 10.0 * MM
    max_steps: int = MAX_STEPS
    terminate_on_success: bool = True

    def __post_init__(self) -> None:
        for name in ("state_noise", "grasp_error", "grasp_yaw", "start_offset"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise ValueError(f"TaskSpec.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.start_height <= 0:
            raise ValueError(f"TaskSpec.start_height must be > 0 m, got {self.start_height!r}")
        if self.max_steps < 1:
            raise ValueError(f"TaskSpec.max_steps must be >= 1, got {self.max_steps!r}")
        if len(self.fixed_noise) != 2 or not np.all(np.isfinite(self.fixed_noise)):
            raise ValueError(f"TaskSpec.fixed_noise must be 2 finite numbers, got {self.fixed_noise!r}")
        if len(self.hole_error) != 2:
            raise ValueError(f"TaskSpec.hole_error must have 2 entries, got {self.hole_error!r}")


@dataclass(frozen=True)
class EpisodeInit:
    """One reset's draws: state noise (3,), grasp offset (x, y, yaw), start end-effector position (3,)."""

    noise: np.ndarray
    grasp: np.ndarray
    start: np.ndarray


def draw_episode(spec: TaskSpec, rng: np.random.Generator) -> EpisodeInit:
    """Draw one reset of ``spec`` from ``rng`` (always 7 uniforms, in a fixed order)."""
    u = rng.uniform(-1.0, 1.0, size=7)
    noise = np.array([u[0], u[1], 0.0]) * spec.state_noise + np.array([*spec.fixed_noise, 0.0])
    grasp = np.array([u[2] * spec.grasp_error, u[3] * spec.grasp_error, u[4] * spec.grasp_yaw])
    start = np.array([spec.hole_error[0] + u[5] * spec.start_offset,
                      spec.hole_error[1] + u[6] * spec.start_offset,
                      HOLE_DEPTH + spec.start_height])
    return EpisodeInit(noise=noise, grasp=grasp, start=start)


def apply_episode(model: mujoco.MjModel, peg_body: int, init: EpisodeInit) -> None:
    """Put the grasp pose of ``init`` into ``model`` (the peg body's pose under the wrist)."""
    model.body_pos[peg_body] = (init.grasp[0], init.grasp[1], 0.0)
    half = init.grasp[2] / 2
    model.body_quat[peg_body] = (np.cos(half), 0.0, 0.0, np.sin(half))


def reset_data(model: mujoco.MjModel, data: mujoco.MjData, init: EpisodeInit) -> None:
    """Reset ``data`` to the start of an episode: at rest, set-point at the start position."""
    mujoco.mj_resetData(model, data)
    data.qpos[:3] = init.start
    data.ctrl[:3] = init.start
    mujoco.mj_forward(model, data)


class EpisodeBatch:
    """The task-frame bookkeeping of n episodes (states, rewards, success) as arrays."""

    def __init__(self, specs_: list[TaskSpec], inits: list[EpisodeInit]) -> None:
        self.assumed_goal = np.array([[s.hole_error[0], s.hole_error[1], 0.0] for s in specs_])
        self.grasp = np.array([[i.grasp[0], i.grasp[1], 0.0] for i in inits])
        self.noise = np.array([i.noise for i in inits])
        # Where the tip may be while below the rim without having gone through a wall.
        self.inside = np.array([s.peg.radius + s.peg.clearance + 1 * MM for s in specs_])

    def state(self, ee: np.ndarray) -> np.ndarray:
        return ee - self.assumed_goal + self.noise

    def true_goal_state(self) -> np.ndarray:
        """The true fully inserted end-effector position in the state frame (the expert's goal)."""
        return -self.grasp - self.assumed_goal + self.noise

    def true_rel(self, ee: np.ndarray) -> np.ndarray:
        return ee + self.grasp

    def reward(self, ee: np.ndarray) -> np.ndarray:
        rel = self.true_rel(ee)
        return -np.sqrt(np.einsum("ij,ij->i", rel, rel))

    def success(self, ee: np.ndarray) -> np.ndarray:
        rel = self.true_rel(ee)
        return (rel[:, 2] <= SUCCESS_DEPTH) & (np.hypot(rel[:, 0], rel[:, 1]) <= self.inside)


def clip_action(action: object) -> np.ndarray:
    """Validate a (3,) displacement and clip it to +-ACTION_LIMIT per axis (the executed u')."""
    a = np.asarray(action, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"action must have shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite, got {a}")
    return np.clip(a, -ACTION_LIMIT, ACTION_LIMIT)


class PegInHoleTask(control.Task):
    """The dm_control task: resets, observations, reward and termination of one peg-in-hole task."""

    def __init__(self, spec: TaskSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self._rng = rng
        self.episode: EpisodeBatch | None = None
        self.init: EpisodeInit | None = None
        self.report: executor.StepReport | None = None
        self.filt = np.zeros((1, 6))
        scene = compile_scene(spec.peg)
        self.peg_body = scene.peg_body
        self.tare = scene.tare[None]

    @property
    def random(self) -> np.random.Generator:
        return self._rng

    def initialize_episode(self, physics) -> None:
        self.init = draw_episode(self.spec, self._rng)
        apply_episode(physics.model.ptr, self.peg_body, self.init)
        reset_data(physics.model.ptr, physics.data.ptr, self.init)
        self.episode = EpisodeBatch([self.spec], [self.init])
        self.filt = np.zeros((1, 6))
        self.report = None

    def before_step(self, action, physics) -> None:  # the executor replaces physics.step
        pass

    def ee(self, physics) -> np.ndarray:
        return physics.data.qpos[None, :3].copy()

    def get_observation(self, physics) -> OrderedDict:
        ee = self.ee(physics)
        wrench = self.filt[0] if self.report is None else self.report.wrench[0]
        peak = 0.0 if self.report is None else float(self.report.peak_force[0])
        return OrderedDict(
            state=self.episode.state(ee)[0],
            true_rel_pos=self.episode.true_rel(ee)[0],
            wrench=wrench.copy(),
            peak_force=np.float64(peak),
        )

    def observation_spec(self, physics) -> OrderedDict:
        return OrderedDict(
            state=specs.Array((3,), np.float64, "state"),
            true_rel_pos=specs.Array((3,), np.float64, "true_rel_pos"),
            wrench=specs.Array((6,), np.float64, "wrench"),
            peak_force=specs.Array((), np.float64, "peak_force"),
        )

    def get_reward(self, physics) -> float:
        return float(self.episode.reward(self.ee(physics))[0])

    def success(self, physics) -> bool:
        return bool(self.episode.success(self.ee(physics))[0])

    def get_termination(self, physics) -> float | None:
        return 0.0 if self.spec.terminate_on_success and self.success(physics) else None

    def action_spec(self, physics) -> specs.BoundedArray:
        return specs.BoundedArray((3,), np.float64, -ACTION_LIMIT, ACTION_LIMIT, "displacement")


class PegInHoleEnv(control.Environment):
    """A peg-in-hole task; ``step`` runs Algorithm 3 instead of a fixed number of substeps.

    ``last_info`` holds the per-step facts: ``success``, ``insertion_step`` (1-based, or None),
    ``peak_force`` (N), ``guard`` / ``lifted`` (Algorithm 3 branches taken), ``substeps``,
    ``warnings`` (MuJoCo warnings raised during the step) and ``action`` (the executed u').
    """

    def __init__(self, spec: TaskSpec, rng: np.random.Generator | int = 0) -> None:
        if not isinstance(rng, np.random.Generator):
            rng = np.random.default_rng(rng)
        scene = compile_scene(spec.peg)
        physics = dm_mujoco.Physics.from_model(wrapper.MjModel(scene.new_model()))
        super().__init__(physics, PegInHoleTask(spec, rng), legacy_step=False)
        self.spec = spec
        self._stepper = executor.SerialStepper([physics.model.ptr], [physics.data.ptr])
        self._ids = np.zeros(1, dtype=np.int64)
        self.last_info: dict = {}
        self._insertion_step: int | None = None

    def reset(self) -> dm_env.TimeStep:
        self._insertion_step = None
        self.last_info = {}
        return super().reset()

    def step(self, action) -> dm_env.TimeStep:
        if self._reset_next_step:
            return self.reset()
        task = self._task
        u = clip_action(action)
        warn0 = self._stepper.warnings(self._ids)
        task.report = executor.execute(self._stepper, self._ids, u[None], task.filt, task.tare)
        self._step_count += 1
        success = task.success(self._physics)
        if success and self._insertion_step is None:
            self._insertion_step = self._step_count
        self.last_info = dict(
            success=success, insertion_step=self._insertion_step,
            peak_force=float(task.report.peak_force[0]), guard=bool(task.report.guard[0]),
            lifted=bool(task.report.lifted[0]), substeps=int(task.report.substeps[0]),
            warnings=int(self._stepper.warnings(self._ids)[0] - warn0[0]), action=u,
        )
        reward = task.get_reward(self._physics)
        obs = task.get_observation(self._physics)
        discount = task.get_termination(self._physics)
        if discount is None and self._step_count >= self.spec.max_steps:
            discount = 1.0
        if discount is not None:
            self._reset_next_step = True
            return dm_env.TimeStep(dm_env.StepType.LAST, reward, discount, obs)
        return dm_env.TimeStep(dm_env.StepType.MID, reward, 1.0, obs)

    def expert_goal(self) -> np.ndarray:
        """The accurate goal of the current episode in its state frame (for the expert)."""
        return self._task.episode.true_goal_state()[0]
