"""The rules of a peg-in-hole episode, in one place for every way of stepping one.

The batched rollouts (``tasks.rollout.run_episodes``, which training uses), the ``dm_env``
(``tasks.env.PegInHoleEnv``) and the gymnasium env (``tasks.gym_env``) all step their episodes
through :class:`Episodes`, so they cannot disagree on what a step does. The rules:

* Task and reset: a :class:`TaskSpec` fixes a task; :func:`draw_episode` draws one reset of it
  (state noise, grasp pose error, start position) from a generator, always 7 uniforms in a fixed
  order; :func:`apply_episode` / :func:`reset_data` put that reset into a simulation.
* State (the policy input): ``ee_position - assumed_goal + noise`` (m); the assumed goal is the
  fully inserted end-effector position displaced horizontally by the task's hole-position error.
* Action: a displacement, clipped to +-``ACTION_LIMIT`` per axis (the executed u'), run by
  Algorithm 3 (``tasks.executor``).
* Reward: one of two readings (:data:`REWARD_READINGS`), declared by the task's suite and computed by
  :func:`reward` alone. ``estimated`` (the paper's text, the default): minus the norm of the state,
  the distance the robot *estimates* between where it is and the fully inserted position it
  assumes, a function of what it observes. ``true-distance`` (the authors' released code): minus
  the Euclidean distance (m) from the peg tip to its true fully inserted position; it leaks the goal
  (four states that are not coplanar and their rewards place it exactly by least squares).
* Success: the tip within ``SUCCESS_DEPTH`` = 5 mm of full depth and inside the hole.
* End: one of two readings (:data:`EPISODE_ENDS`), declared by the task's suite and decided by
  :func:`ends_at_success` alone. ``terminal`` (the default): the episode ends at its first success,
  a terminal state (dm_env discount 0), else after ``max_steps`` steps (a time limit, discount 1).
  ``fixed-horizon`` (the authors' released code, whose ``done`` is always False): every episode runs
  its ``max_steps`` steps and ends at the time limit (discount 1), never in a terminal state; its
  success is the last step's, its insertion step the first success. Ended episodes stop stepping.

Privileged quantities (the true offset to the inserted position, the true goal in the state
frame, the grasp error) are computed here but never form part of a state; callers expose them as
info for analysis only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from tasks import executor
from tasks.controllers import ACTION_LIMIT
from tasks.pegs import PegSpec
from tasks.scene import HOLE_DEPTH

SUCCESS_DEPTH = 0.005
MAX_STEPS = 50
MM = 1e-3

ESTIMATED = "estimated"
TRUE_DISTANCE = "true-distance"
REWARD_READINGS = {
    ESTIMATED: "r = -||s||, the state's norm (the paper's text)",
    TRUE_DISTANCE: "r = -||tip - true inserted position|| (the authors' code; leaks the goal)",
}
"""The reward readings a task may declare, each with the one-line description captions show."""

TERMINAL = "terminal"
FIXED_HORIZON = "fixed-horizon"
EPISODE_ENDS = {
    TERMINAL: "the episode ends at its first success, a terminal state (dm_env discount 0)",
    FIXED_HORIZON: "every episode runs its 50 steps, no terminal state; success is the last step's "
    "(the authors' code)",
}
"""The episode-end readings a task may declare, each with the one-line description captions show."""


def check_reward_reading(reading: object) -> str:
    """``reading`` if it names a reward reading, else a one-line ValueError naming the known ones."""
    if reading not in REWARD_READINGS:
        raise ValueError(f"unknown reward reading {reading!r}; known: {', '.join(REWARD_READINGS)}")
    return str(reading)


def check_episode_end(reading: object) -> str:
    """``reading`` if it names an episode-end reading, else a one-line ValueError naming the known ones."""
    if reading not in EPISODE_ENDS:
        raise ValueError(f"unknown episode-end reading {reading!r}; known: {', '.join(EPISODE_ENDS)}")
    return str(reading)


def ends_at_success(episode_end: str) -> bool:
    """Whether an episode of this episode-end reading ends at its first success (a terminal state).

    The one place that decides it: the rollouts, the dm_env, the gymnasium env, the demonstrations,
    the replay's terminal flags (through ``Trajectory.terminal``) and the evaluation all follow it.
    """
    return check_episode_end(episode_end) == TERMINAL


def reward(true_distance: np.ndarray, state: np.ndarray, true_rel: np.ndarray) -> np.ndarray:
    """The (n,) rewards of n episodes: row i under ``true-distance`` where ``true_distance[i]``, else
    under ``estimated`` (an (n,) bool array, fixed per episode: see ``EpisodeFrame``).

    ``state`` (n, 3) is what the robot observes, ``true_rel`` (n, 3) the privileged tip minus its
    fully inserted position; only the ``true-distance`` rows read the latter. The one function that
    turns a step into a reward: the rollouts, the dm_env and the gymnasium env all call it.
    """
    estimated = np.sqrt(np.einsum("ij,ij->i", state, state))
    true = np.sqrt(np.einsum("ij,ij->i", true_rel, true_rel))
    return -np.where(true_distance, true, estimated)


@dataclass(frozen=True, eq=False)
class TaskSpec:
    """Everything that defines one task and the randomness of its resets (lengths in metres)."""

    peg: PegSpec
    label: str
    hole_error: tuple[float, float] = (0.0, 0.0)
    state_noise: float = 1.0 * MM
    fixed_noise: tuple[float, ...] = (0.0, 0.0)
    """A state offset shared by every reset of the task (m), (x, y) or (x, y, z): the per-task reading
    of the paper's state noise (suite ``sim-tasknoise``) or the authors' constant one (``sim-authors``),
    added to the per-reset draw of ``state_noise``."""
    grasp_error: float = 0.0
    grasp_yaw: float = 0.0
    start_offset: float = 0.5 * MM
    start_height: float = 10.0 * MM
    max_steps: int = MAX_STEPS
    reward: str = ESTIMATED
    """The reward reading (:data:`REWARD_READINGS`); a suite sets it for all its tasks."""
    episode_end: str = TERMINAL
    """The episode-end reading (:data:`EPISODE_ENDS`); a suite sets it for all its tasks."""

    @property
    def terminate_on_success(self) -> bool:
        """Whether an episode of this task ends at its first success (:func:`ends_at_success`)."""
        return ends_at_success(self.episode_end)

    def __post_init__(self) -> None:
        for name in ("state_noise", "grasp_error", "grasp_yaw", "start_offset"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise ValueError(f"TaskSpec.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.start_height <= 0:
            raise ValueError(f"TaskSpec.start_height must be > 0 m, got {self.start_height!r}")
        if self.max_steps < 1:
            raise ValueError(f"TaskSpec.max_steps must be >= 1, got {self.max_steps!r}")
        if len(self.fixed_noise) not in (2, 3) or not np.all(np.isfinite(self.fixed_noise)):
            raise ValueError(f"TaskSpec.fixed_noise must be 2 or 3 finite numbers, got {self.fixed_noise!r}")
        check_reward_reading(self.reward)
        check_episode_end(self.episode_end)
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
    fixed = np.zeros(3)
    fixed[: len(spec.fixed_noise)] = spec.fixed_noise
    noise = np.array([u[0], u[1], 0.0]) * spec.state_noise + fixed
    grasp = np.array([u[2] * spec.grasp_error, u[3] * spec.grasp_error, u[4] * spec.grasp_yaw])
    start = np.array(
        [
            spec.hole_error[0] + u[5] * spec.start_offset,
            spec.hole_error[1] + u[6] * spec.start_offset,
            HOLE_DEPTH + spec.start_height,
        ]
    )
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


def clip_action(action: object) -> np.ndarray:
    """Validate a (3,) displacement and clip it to +-ACTION_LIMIT per axis (the executed u')."""
    a = np.asarray(action, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"action must have shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite, got {a}")
    return np.clip(a, -ACTION_LIMIT, ACTION_LIMIT)


class EpisodeFrame:
    """The task-frame bookkeeping of n episodes (states, rewards, success), from end-effector positions."""

    def __init__(self, specs_: Sequence[TaskSpec], inits: Sequence[EpisodeInit]) -> None:
        self.assumed_goal = np.array([[s.hole_error[0], s.hole_error[1], 0.0] for s in specs_])
        self.grasp = np.array([[i.grasp[0], i.grasp[1], 0.0] for i in inits])
        self.noise = np.array([i.noise for i in inits])
        # Where the tip may be while below the rim without having gone through a wall.
        self.inside = np.array([s.peg.radius + s.peg.clearance + 1 * MM for s in specs_])
        self.true_distance = np.array([s.reward == TRUE_DISTANCE for s in specs_])

    def state(self, ee: np.ndarray) -> np.ndarray:
        return ee - self.assumed_goal + self.noise

    def true_goal_state(self) -> np.ndarray:
        """The true fully inserted end-effector position in the state frame (the expert's goal)."""
        return -self.grasp - self.assumed_goal + self.noise

    def true_rel(self, ee: np.ndarray) -> np.ndarray:
        """The peg tip minus its fully inserted position (privileged)."""
        return ee + self.grasp

    def reward(self, ee: np.ndarray) -> np.ndarray:
        """Each row's reward under its task's reading (:func:`reward`)."""
        return reward(self.true_distance, self.state(ee), self.true_rel(ee))

    def success(self, ee: np.ndarray) -> np.ndarray:
        rel = self.true_rel(ee)
        return (rel[:, 2] <= SUCCESS_DEPTH) & (np.hypot(rel[:, 0], rel[:, 1]) <= self.inside)


@dataclass(frozen=True)
class StepOutcome:
    """One step of n episodes; rows not in ``live`` had ended before it and did not move."""

    live: np.ndarray  # (k,) indices of the rows that stepped
    actions: np.ndarray  # (n, 3) the clipped displacements (meaningful on live rows)
    state: np.ndarray  # (n, 3) states after the step
    reward: np.ndarray  # (n,)
    success: np.ndarray  # (n,) bool
    true_rel: np.ndarray  # (n, 3) privileged: tip minus fully inserted position
    wrench: np.ndarray  # (n, 6) filtered contact wrench on the peg at the end of the step (N, N m)
    peak_force: np.ndarray  # (n,) largest contact force seen during the step (N)


class Episodes:
    """n episodes that started together, stepped by Algorithm 3 under the rules of this module.

    ``steppers`` pairs each group of rows (an index array into the n rows) with the
    ``executor.Stepper`` that holds their simulations (the group's k-th row is the stepper's
    simulation k); ``tare`` (n, 6) is each simulation's F/T reading at rest in free space. The
    simulations must already be reset to ``inits``. ``count_warnings`` also records the MuJoCo
    warnings each step raised (a per-step cost the batched rollouts skip).
    """

    def __init__(
        self,
        specs_: Sequence[TaskSpec],
        inits: Sequence[EpisodeInit],
        steppers: Sequence[tuple[np.ndarray, executor.Stepper]],
        tare: np.ndarray,
        count_warnings: bool = False,
    ) -> None:
        n = len(specs_)
        self.n = n
        self.frame = EpisodeFrame(specs_, inits)
        self.steppers = list(steppers)
        self.tare = np.asarray(tare)
        self.limit = np.array([s.max_steps for s in specs_])
        self.max_steps = int(self.limit.max())
        self.stop_on_success = np.array([ends_at_success(s.episode_end) for s in specs_])
        self.count_warnings = count_warnings
        self.inits = list(inits)
        self.filt = np.zeros((n, 6))
        self.length = np.zeros(n, dtype=np.int64)
        self.alive = np.ones(n, dtype=bool)
        self.terminal = np.zeros(n, dtype=bool)  # ended in a terminal state (success on a terminal task)
        self.insertion_step = np.zeros(n, dtype=np.int64)  # 1-based step of the first success, 0: none yet
        self.wrench = np.zeros((n, 6))
        self.peak_force = np.zeros(n)
        self.guard = np.zeros(n, dtype=bool)
        self.lifted = np.zeros(n, dtype=bool)
        self.substeps = np.zeros(n, dtype=np.int64)
        self.warnings = np.zeros(n, dtype=np.int64)
        self.last: StepOutcome | None = None
        self.ee = self._gather()

    def _gather(self) -> np.ndarray:
        ee = np.zeros((self.n, 3))
        for rows, stepper in self.steppers:
            ee[rows] = stepper.qpos3(np.arange(len(rows)))
        return ee

    @property
    def done(self) -> bool:
        """True when every episode has ended."""
        return not self.alive.any()

    def state(self) -> np.ndarray:
        """(n, 3) current states (the policy input)."""
        return self.frame.state(self.ee)

    def step(self, actions: np.ndarray) -> StepOutcome:
        """Clip ``actions`` (n, 3) and run Algorithm 3 on every running episode; apply the end rules."""
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.n, 3):
            raise ValueError(f"actions have shape {a.shape}, expected {(self.n, 3)} (one row per episode)")
        if not np.all(np.isfinite(a[self.alive])):
            raise ValueError("actions of running episodes must be finite")
        if self.done:
            raise RuntimeError("every episode has ended; start new ones")
        a = np.clip(a, -ACTION_LIMIT, ACTION_LIMIT)
        alive = self.alive
        live = np.flatnonzero(alive)
        for group_rows, stepper in self.steppers:
            mask = alive[group_rows]
            if not mask.any():
                continue
            ids = np.flatnonzero(mask)
            r = group_rows[ids]
            warn0 = stepper.warnings(ids) if self.count_warnings else None
            f = self.filt[r]
            rep = executor.execute(stepper, ids, a[r], f, self.tare[r])
            self.filt[r] = f
            self.wrench[r] = rep.wrench
            self.peak_force[r] = rep.peak_force
            self.guard[r], self.lifted[r], self.substeps[r] = rep.guard, rep.lifted, rep.substeps
            if warn0 is not None:
                self.warnings[r] = stepper.warnings(ids) - warn0
        self.ee = np.where(alive[:, None], self._gather(), self.ee)
        success = self.frame.success(self.ee)
        self.length[live] += 1
        first = alive & success & (self.insertion_step == 0)
        self.insertion_step[first] = self.length[first]
        self.terminal |= alive & success & self.stop_on_success
        self.alive = alive & ~(success & self.stop_on_success) & (self.length < self.limit)
        self.last = StepOutcome(
            live=live,
            actions=a,
            state=self.frame.state(self.ee),
            reward=self.frame.reward(self.ee),
            success=success,
            true_rel=self.frame.true_rel(self.ee),
            wrench=self.wrench.copy(),
            peak_force=self.peak_force.copy(),
        )
        return self.last

    def discount(self, row: int) -> float | None:
        """The dm_env discount of ``row``'s last step: 0 at a terminal state, 1 at the time limit,
        None while the episode runs."""
        if self.alive[row]:
            return None
        return 0.0 if self.terminal[row] else 1.0

    def step_info(self, row: int) -> dict:
        """Facts of ``row``'s last step: ``success``, ``insertion_step`` (1-based or None),
        ``peak_force`` (N), ``guard`` / ``lifted`` (Algorithm 3 branches taken), ``substeps``,
        ``warnings`` (MuJoCo warnings raised; counted only with ``count_warnings``), ``action`` (the
        executed u') and, privileged, ``true_rel_pos``."""
        out = self.last
        if out is None:
            raise RuntimeError("no step taken yet")
        ins = int(self.insertion_step[row])
        return dict(
            success=bool(out.success[row]),
            insertion_step=ins if ins else None,
            peak_force=float(out.peak_force[row]),
            guard=bool(self.guard[row]),
            lifted=bool(self.lifted[row]),
            substeps=int(self.substeps[row]),
            warnings=int(self.warnings[row]),
            action=out.actions[row].copy(),
            true_rel_pos=out.true_rel[row].copy(),
        )

    def privileged(self, row: int) -> dict:
        """What the simulator knows of ``row`` and a policy must not see: ``true_rel_pos`` (tip minus its
        fully inserted position, m), ``true_goal_state`` (that position in the state frame: the expert's
        goal), ``grasp_error`` (x, y in m, yaw in rad) and ``state_noise`` (this reset's offset, m)."""
        ee = self.ee[row : row + 1]
        return dict(
            true_rel_pos=self.frame.true_rel(ee)[0],
            true_goal_state=self.frame.true_goal_state()[row].copy(),
            grasp_error=self.inits[row].grasp.copy(),
            state_noise=self.inits[row].noise.copy(),
        )
