"""Two baselines that learn nothing and keep the comparison honest: HE-Probe and HE-Spiral.

* ``he-probe`` (a leak detector, issue 28): a few fixed probing moves, then pi_H aimed at the goal
  that the rewards seen so far place by least squares, re-estimated every step. If the reward is the
  exact distance to the true fully inserted position (``r = -||s - g||``, the authors' code:
  ``true-distance``), ``||s - g||^2 = r^2`` is linear in ``(g, ||g||^2)`` and four states that are
  not coplanar fix the true goal ``g`` exactly: it then inserts on (almost) every episode without
  any learning, demonstration or privileged knowledge. If the reward is the paper's ``-||s||``
  (``estimated``), the same equations are solved by ``g = 0``: it aims at the assumed goal and does
  what HE-NG does. Its success above HE-NG's measures how much the reward gives away.
* ``he-spiral`` (the practitioner's baseline): pi_H aimed at the demonstration's goal (as HE-DG
  reads it, ``tasks.controllers.demonstration_goal``), with the set-point held a little below the
  board's surface instead of 2 mm into it (so the force guard never lifts the peg); once the peg
  rests on the board, an Archimedean spiral around that goal, pressed into the board, until the peg
  drops into the hole; then straight down. It reads no reward.

Both read only what a real robot has: the states (and, for he-probe, the rewards of its own
episode, through ``tasks.policy``'s optional ``observe_reward``), he-spiral also the demonstration
and the board's known hole depth (``tasks.scene.HOLE_DEPTH``: the fixture's drawing). Both are
declared (in ``agents.catalogue``) with ``trains=False``, non-privileged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agents.baselines import _FixedPolicyAdapter, _NonLearningAgent
from agents.interface import Adapter
from tasks.controllers import ACTION_LIMIT, demonstration_goal, pi_h
from tasks.policy import Policy
from tasks.scene import HOLE_DEPTH
from tasks.trajectory import Trajectory

MM = 1e-3
_PROBE = 1.5 * MM


@dataclass(frozen=True)
class ProbeConfig:
    """HE-Probe: the probing moves; the rest (least squares, pi_H) has nothing to tune."""

    probe_moves: tuple[tuple[float, float, float], ...] = (
        (_PROBE, 0.0, 0.0),
        (0.0, _PROBE, 0.0),
        (0.0, 0.0, -_PROBE),
        (-_PROBE, -_PROBE, 0.0),
    )
    """The displacements (m, each axis within +-``ACTION_LIMIT``) commanded at steps 0, 1, ...
    before pi_H takes over. A reward is paired with the state it was received in (the state after
    each move), so the states after the moves must not be coplanar: moves 2 to the last must span
    the three axes. The default: four moves of 1.5 mm (+x, +y, down, back -x -y), which leave the
    peg well above the board (it starts 10 mm above it) and fix the four unknowns
    ``(g, ||g||^2)`` after four rewards; pi_H takes over at step 4."""

    def __post_init__(self) -> None:
        moves = np.asarray(self.probe_moves, dtype=float)
        if moves.ndim != 2 or moves.shape[1] != 3 or len(moves) < 4:
            raise ValueError(
                f"ProbeConfig.probe_moves must be 4 or more (x, y, z) moves, got {self.probe_moves!r}"
            )
        if not np.all(np.isfinite(moves)) or np.abs(moves).max() > ACTION_LIMIT:
            raise ValueError(f"ProbeConfig.probe_moves must lie within +-{ACTION_LIMIT} m per axis")
        if np.linalg.matrix_rank(moves[1:], tol=1e-9) < 3:
            raise ValueError(
                "ProbeConfig.probe_moves: the states after the moves are coplanar (moves 2 to the last "
                "must span the three axes), so the rewards cannot place the goal"
            )


def least_squares_goal(states: np.ndarray, rewards: np.ndarray) -> np.ndarray:
    """The goals ``g`` (N, 3) that best explain ``|reward| = ||state - g||`` over each row's pairs.

    ``states`` (N, m, 3) and ``rewards`` (N, m). ``||s_i - g||^2 = r_i^2`` is linear in ``h = g -
    mean(s)`` and ``||h||^2``: ``2 d_i . h - ||h||^2 = ||d_i||^2 - r_i^2`` with ``d_i = s_i -
    mean(s)`` (centred, so the system is well conditioned). Solved by least squares (the
    pseudo-inverse, batched over rows); exact when the rewards are exact distances to one point and
    m >= 4 states are not coplanar."""
    states = np.asarray(states, dtype=float)
    rewards = np.asarray(rewards, dtype=float)
    centre = states.mean(axis=1, keepdims=True)
    d = states - centre
    a = np.concatenate([2.0 * d, -np.ones(d.shape[:2] + (1,))], axis=2)
    b = np.einsum("nmi,nmi->nm", d, d) - rewards**2
    x = np.linalg.pinv(a) @ b[..., None]
    return centre[:, 0] + x[:, :3, 0]


class ProbePolicy:
    """HE-Probe as a batched ``Policy`` that reads its rewards (``observe_reward``), one estimate per row."""

    def __init__(self, config: ProbeConfig) -> None:
        self.config = config
        self._moves = np.asarray(config.probe_moves, dtype=float)
        self._states: list[np.ndarray] = []
        self._rewards: list[np.ndarray] = []
        self._pending: np.ndarray | None = None
        self._n: int | None = None
        self.goal: np.ndarray | None = None
        """The goal (N, 3) the last ``act`` aimed at (None while probing), for analysis and tests."""

    def reset(self, task_ids: Sequence[int]) -> None:
        self._n = len(task_ids)
        self._states, self._rewards, self._pending, self.goal = [], [], None, None

    def observe_reward(self, reward: np.ndarray, step: int) -> None:
        """The rewards of step ``step``: those of the states the next ``act`` is handed."""
        self._pending = np.asarray(reward, dtype=float).copy()

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        if self._n is None:
            raise RuntimeError("ProbePolicy.act called before reset")
        obs = np.asarray(obs, dtype=float)
        if self._pending is not None:  # the reward received in the state handed now
            self._states.append(obs.copy())
            self._rewards.append(self._pending)
            self._pending = None
        if step < len(self._moves):
            return np.broadcast_to(self._moves[step], obs.shape).copy()
        if len(self._states) < 4:  # a loop that hands out no rewards: the assumed goal (HE-NG)
            goal = np.zeros_like(obs)
        else:
            goal = least_squares_goal(np.stack(self._states, axis=1), np.stack(self._rewards, axis=1))
            goal = np.where(np.isfinite(goal), goal, 0.0)
        self.goal = goal
        return pi_h(obs, step, goal)


@dataclass(frozen=True)
class SpiralConfig:
    """HE-Spiral: pi_H to the demonstration's goal, a guarded descent onto the board, a spiral search.

    The defaults were chosen by the sweep of ``tools/tune_spiral.py`` on the 40 ``train`` tasks of
    ``sim`` only (5 episodes each, sampler seed 0), never on a test split; its rows are in
    ``results/spiral_tuning/sim-train.csv``. Stage 1: press 0.25/0.5/0.75 mm x pitch 0.5/0.75/1.0 mm
    x arc step 0.5/1.0/1.5 mm (radius 3 mm); stage 2 at the winner: radius 2-3.5 mm x drop-in
    0.1-0.4 mm. A stage's winner: the best success, then among those within one binomial standard
    error of it the fewest mean insertion steps. Chosen: press 0.25 mm, pitch 0.5 mm, arc 1.5 mm,
    radius 3 mm, drop-in 0.1 mm: 0.99 of 200 train episodes at 28.8 steps (stage 1's other cells
    0.88-0.985; a deeper press inserts a few steps sooner but less often; radius 3 and 3.5 mm and
    drop-in 0.1 and 0.15 mm tie, the first of each kept). ``surface_uncertainty`` was not swept: it
    is the authors' 1 mm of z noise."""

    press: float = 0.00025
    """How far below the peg (while descending onto the board) or below the board's surface (while
    searching on it) the set-point is held (m): the guarded descent's step. At the wrist's 10 kN/m
    each 0.1 mm presses with ~1 N: enough to drop in the moment the peg is over the hole, and under
    the executor's 10 N force guard (which would lift the peg 3 mm). Swept: 0.25 mm (~2.5 N)
    inserted most often; at 0.5 and 0.75 mm the peg catches the rim more, and the guard lifts it."""
    pitch: float = 0.0005
    """Distance between successive turns of the spiral (m); under the width of the region where the
    peg fits (the total clearance: 1-2 mm on ``sim``), so no turn steps over the hole."""
    max_radius: float = 0.003
    """Radius (m) at which the search starts again from the centre. The demonstration's goal is off
    the episode's by the difference of two resets' state noise (up to 2 mm per axis on ``sim``)."""
    arc_step: float = 0.0015
    """Arc length of the spiral covered per step (m); the peg slides along the chord between the
    points, dropping in wherever it crosses the hole."""
    drop_depth: float = 0.0001
    """How far below the board's surface (m) the peg must be to count as in the hole; from then on
    it goes straight down."""
    surface_uncertainty: float = 0.001
    """How far (m) the board's surface may be from where the state frame puts it (``HOLE_DEPTH``
    above the assumed inserted position; the authors' constant -1 mm of state noise on z moves it
    by 1 mm). The approach moves fast down to this far above the nominal surface, then descends by
    ``press`` per step until the peg is blocked (it moved less than half the commanded step: the
    surface, found, is where the peg rests) or is this far (plus ``drop_depth``) below the nominal
    surface without having been blocked (it went into the hole)."""

    def __post_init__(self) -> None:
        for name in ("press", "pitch", "max_radius", "arc_step", "drop_depth", "surface_uncertainty"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"SpiralConfig.{name} must be positive, got {value!r}")
        if self.drop_depth >= self.press:
            raise ValueError(
                f"SpiralConfig.drop_depth ({self.drop_depth}) must be under press ({self.press}): "
                "a peg held at the press depth over the hole must count as in it"
            )
        if self.press > ACTION_LIMIT:
            raise ValueError(f"SpiralConfig.press must be at most ACTION_LIMIT ({ACTION_LIMIT} m)")
        if self.max_radius < self.pitch:
            raise ValueError("SpiralConfig.max_radius must be at least one pitch")


def spiral_point(arc: np.ndarray, pitch: float) -> np.ndarray:
    """Points (N, 2) of the Archimedean spiral ``r = pitch * theta / (2 pi)`` (centred on the origin,
    starting at angle 0) at arc lengths ``arc`` (N,) from its centre (m).

    The arc length is ``s(theta) = b/2 (theta sqrt(1 + theta^2) + asinh(theta))`` with ``b = pitch /
    (2 pi)``; ``theta(s)`` by Newton's method from ``sqrt(2 s / b)`` (its value for large theta)."""
    b = pitch / (2 * np.pi)
    arc = np.asarray(arc, dtype=float)
    theta = np.sqrt(2 * arc / b)
    for _ in range(8):
        root = np.sqrt(1 + theta**2)
        theta = theta - (0.5 * b * (theta * root + np.arcsinh(theta)) - arc) / (b * root)
    theta = np.maximum(theta, 0.0)
    r = b * theta
    return np.column_stack([r * np.cos(theta), r * np.sin(theta)])


class SpiralPolicy:
    """HE-Spiral as a batched ``Policy``: each row approaches, searches on the board, or inserts.

    Per row, from the state alone: *in the hole* when the peg is ``drop_depth`` below the surface it
    found, or ``surface_uncertainty + drop_depth`` below the nominal surface (then straight down at
    the action limit); else *searching* once it has found the surface (the next point of the
    spiral around the demonstration's goal, ``arc_step`` further along it, the set-point ``press``
    below the surface); else *approaching* (pi_H at the demonstration's goal, its set-point no lower
    than ``surface_uncertainty`` above the nominal surface, from there down by ``press`` per step).
    A peg lifted out of the hole (the force guard) is back to searching."""

    def __init__(
        self, config: SpiralConfig, goals: dict[int, np.ndarray], plan: SearchPlan | None = None
    ) -> None:
        self.config = config
        self.goals = {int(k): np.asarray(v, float).reshape(3) for k, v in goals.items()}
        self.plan = plan
        """How each row's search is laid out (None: from the spiral's centre, unrotated)."""
        self._goal: np.ndarray | None = None

    def reset(self, task_ids: Sequence[int]) -> None:
        missing = [t for t in task_ids if int(t) not in self.goals]
        if missing:
            raise KeyError(f"SpiralPolicy has no goal for tasks {missing}")
        self.start(np.array([self.goals[int(t)] for t in task_ids]), self.plan)

    def start(self, goals: np.ndarray, plan: SearchPlan | None = None) -> None:
        """Start a batch with one goal (N, 3) per row, every row's search laid out by ``plan``
        (None: from the spiral's centre, unrotated); ``reset`` is this with each task's goal."""
        goals = np.asarray(goals, dtype=float).reshape(-1, 3)
        n = len(goals)
        plan = plan or SearchPlan()
        self._goal = goals.copy()
        self._arc = np.zeros(n)
        """Arc length of the spiral searched so far (m)."""
        self._turn = plan.rotation
        self._pitch = self.config.pitch * plan.scale
        self._arc_step = self.config.arc_step * plan.scale
        self._last_z = np.full(n, np.nan)
        self._guarded = np.zeros(n, dtype=bool)  # the last step was a guarded descent
        self._near = np.zeros(n, dtype=bool)  # the last step approached from below the hover height
        self._descent = np.zeros(n)  # the z displacement the last step commanded (m)
        self.surface = np.full(n, np.nan)
        """Each row's board surface in the state frame (m) once found (NaN before), for analysis and tests."""

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        if self._goal is None:
            raise RuntimeError("SpiralPolicy.act called before reset")
        cfg = self.config
        obs = np.asarray(obs, dtype=float)
        z = obs[:, 2]
        # a guarded descent that moved less than half its step (and was not lifted) found the surface
        moved = z - self._last_z
        found = self._guarded & np.isnan(self.surface) & (moved > 0.5 * self._descent) & (moved < cfg.press)
        self.surface = np.where(found, z, self.surface)
        known = ~np.isnan(self.surface)
        nominal = HOLE_DEPTH  # the surface where the state frame puts it
        in_hole = (known & (z < np.where(known, self.surface, 0.0) - cfg.drop_depth)) | (
            z < nominal - cfg.surface_uncertainty - cfg.drop_depth
        )
        search = known & ~in_hole
        approach = ~known & ~in_hole
        self.approaching = approach
        """Which rows the last ``act`` approached the board in (neither searching nor in the hole)."""
        out = pi_h(obs, step, self._goal)
        # approach: fast down to the hover height, then down by ``press`` per step
        hover = nominal + cfg.surface_uncertainty
        above = z > hover + 0.5 * cfg.press
        out[:, 2] = np.where(above, np.maximum(out[:, 2], hover - z), -cfg.press)
        self._guarded = approach & ~above & (out[:, 2] < 0)
        self._near = approach & ~above
        # search: the next point of the spiral around the goal, pressed into the board
        if search.any():
            arc = self._arc[search] + self._arc_step
            target = spiral_point(arc, self._pitch)
            if self._turn:
                c, s_ = np.cos(self._turn), np.sin(self._turn)
                target = target @ np.array([[c, s_], [-s_, c]])
            past = np.hypot(target[:, 0], target[:, 1]) > cfg.max_radius
            arc = np.where(past, 0.0, arc)  # past the largest radius: again from the centre
            target[past] = 0.0
            self._arc[search] = arc
            out[search, :2] = self._goal[search, :2] + target - obs[search, :2]
            out[search, 2] = self.surface[search] - cfg.press - z[search]
        # in the hole: straight down
        out[in_hole, :2] = 0.0
        out[in_hole, 2] = -ACTION_LIMIT
        self._last_z = z.copy()
        out = np.clip(out, -ACTION_LIMIT, ACTION_LIMIT)
        self._descent = out[:, 2].copy()
        return out

    def executed(self, action: np.ndarray) -> None:
        """The command really sent after ``act`` (N, 3), when something was added to the spiral's
        (a residual): the blocked test of the guarded descent then compares the peg's motion with
        the descent that was commanded, and only a real descent (over half a press) can find it."""
        self._descent = np.clip(np.asarray(action, dtype=float)[:, 2], -ACTION_LIMIT, ACTION_LIMIT)
        self._guarded = self._near & (self._descent < -0.5 * self.config.press)


GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))
"""The turn (rad) between successive passes of a search repeated across trials: the spiral's turns
(and points) of each new pass fall between all earlier ones, as the golden angle spaces seeds."""
FINE_SEARCH = 0.5
"""The scale of the spiral (its pitch and arc step, as a fraction of ``SpiralConfig``'s) once a trial
of the session has failed. A failed trial's states show the spiral sliding over its region without
dropping in: on a tight clearance the peg crosses the hole faster than it falls into it (HE-Spiral's
steps were tuned where the clearance is 1-2 mm). Halving was fixed beforehand, not swept; what it
measured against repeating the same search, on the ``sim`` train tasks, is in
``tools/tune_spiral_trials.py``."""


@dataclass(frozen=True)
class SearchPlan:
    """How a trial's spiral search is laid out: the whole spiral turned by ``rotation`` radians about
    its centre, its pitch and arc step ``scale`` times ``SpiralConfig``'s."""

    rotation: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rotation) and np.isfinite(self.scale) and 0 < self.scale <= 1):
            raise ValueError(f"SearchPlan needs a finite rotation and a scale in (0, 1], got {self}")

    def after(self, trial: Trajectory) -> SearchPlan:
        """The plan of the next trial after ``trial`` (searched with this plan): after a success the
        same search again; after a failure the search starts again from its centre on a spiral
        ``FINE_SEARCH`` as coarse (the finer pass covers the gaps the coarser one stepped over),
        turned by the golden angle so that no pass retraces an earlier one (the frame moves between
        resets by the state noise, so this holds up to that noise)."""
        if trial.succeeded:
            return self
        return SearchPlan(self.rotation + GOLDEN_ANGLE, min(self.scale, FINE_SEARCH))


class SpiralTrialsAdapter(Adapter):
    """HE-Spiral continued across trials: each trial's search laid out by ``SearchPlan.after`` the
    one before it (finer and turned once a trial has failed)."""

    def __init__(self, config: SpiralConfig, task_id: int, goal: np.ndarray) -> None:
        self._config = config
        self._task_id = int(task_id)
        self._goal = np.asarray(goal, float).reshape(3)
        self._plan = SearchPlan()

    def policy(self) -> Policy:
        return SpiralPolicy(self._config, {self._task_id: self._goal}, self._plan)

    def observe(self, trial: Trajectory) -> None:
        if trial.task_id != self._task_id:
            raise ValueError(f"adapter of task {self._task_id} got a trial of task {trial.task_id}")
        self._plan = self._plan.after(trial)


class ProbeAgent(_NonLearningAgent):
    """HE-Probe: probing moves, then pi_H at the least-squares goal of the rewards seen so far."""

    config_cls = ProbeConfig

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        return _FixedPolicyAdapter(ProbePolicy(self.config))


class SpiralAgent(_NonLearningAgent):
    """HE-Spiral: pi_H to the demonstration's goal, then a spiral search around it on the board."""

    config_cls = SpiralConfig

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        if demonstration is None or len(demonstration) == 0:
            raise ValueError(
                "method 'he-spiral' searches around the goal of a demonstration, but none was given"
            )
        goal = demonstration_goal(demonstration)
        return _FixedPolicyAdapter(SpiralPolicy(self.config, {int(task_id): goal}))


class SpiralTrialsAgent(SpiralAgent):
    """HE-Spiral-Trials: HE-Spiral whose search goes on across the trials (``SpiralTrialsAdapter``)."""

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        if demonstration is None or len(demonstration) == 0:
            raise ValueError(
                f"method '{self.name}' searches around the goal of a demonstration, but none was given"
            )
        return SpiralTrialsAdapter(self.config, task_id, demonstration_goal(demonstration))
