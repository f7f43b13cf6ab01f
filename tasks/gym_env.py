"""Every suite task as a gymnasium environment: a thin wrapper of ``tasks.env.PegInHoleEnv``.

For users of gymnasium-based libraries; the benchmark itself steps ``RolloutSampler``. The
wrapper adds no episode rule of its own: it steps the dm_env, whose step is the one of
``tasks.episode`` that the rollouts use, so the numbers are the same as everywhere else (times
the env's ``scale``, below).

Usage (gymnasium is an optional dependency, imported only by this module)::

    import gymnasium
    import tasks.gym_env  # registers the ids below

    env = gymnasium.make("mrpl_bench/PegInHole-v0", suite="sim", split="test", task_id=40)
    # or, without the import: gymnasium.make("tasks.gym_env:mrpl_bench/PegInHole-v0", suite=..., ...)
    # or: env = tasks.gym_env.make("pegs14", "test", 12)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Two ids for every task, ``mrpl_bench/PegInHole-v0`` (``ENV_ID``, the default scale) and
``mrpl_bench/PegInHoleMetres-v0`` (``METRES_ENV_ID``, metres): ``suite`` (``tasks.suites.names()``),
``split``, ``task_id`` (``list(tasks.suites.load(suite, split))``) and ``suite_seed`` (the seed the
suite's tasks are drawn from, 0 as in the benchmark) pick the task.

* Scale: ``scale`` (a constructor option) is how many of the env's length units make a metre.
  The observation, the action and the reward (a distance) are all in that unit. The default,
  ``DEFAULT_SCALE`` = 100 (centimetres), is what an off-the-shelf agent needs: in metres the state
  is hundredths and thousandths, which a default MLP barely distinguishes from zero (MRPL's networks see
  positions times 100 for the same reason: ``agents.mrpl``'s ``obs_scale``). ``ENV_ID`` uses it;
  ``METRES_ENV_ID`` is ``scale=1``, the dm_env's metres, bit for bit.
  The dm_env (``tasks.env``) and the rollouts stay in metres; only this interface scales.
* Observation: the paper's 3-D state (float64, times ``scale``) in a Box of +-``STATE_BOUND`` m.
* Action: a displacement (times ``scale``) in a Box of +-``ACTION_LIMIT`` m; larger ones are clipped.
* Reward: the suite's reward (a distance, times ``scale``).
* ``terminated``: the peg was inserted on a ``terminal`` task (a terminal state); ``truncated``: the
  50-step time limit, which ends every episode of a ``fixed-horizon`` task (``sim-authors``: the
  episode-end reading of ``tasks.episode.EPISODE_ENDS``, decided by the dm_env it wraps).
* ``info``: ``success``, ``insertion_step``, ``peak_force``, ``wrench``, ``guard``, ``lifted``,
  ``substeps``, ``warnings``, ``action`` (the executed u'), in the dm_env's SI units (m, N) in
  either scale. The privileged quantities
  (``PRIVILEGED_KEYS``: ``true_rel_pos``, ``true_goal_state``, ``grasp_error``, ``state_noise``)
  would tell an agent the answer, so they join ``info`` only in an env made with
  ``privileged_info=True``, an explicit opt-in for analysis; ``privileged_info()`` reads them on
  request either way.
* Seeding: ``reset(seed=s)`` reseeds the reset draws (gymnasium's ``np_random``, i.e.
  ``numpy.random.default_rng(s)``), so the episode equals the first one of
  ``PegInHoleEnv(spec, s)``; two ``reset(seed=s)`` give identical states.
* ``render_mode="rgb_array"``: ``render()`` returns the side camera's image (``tasks.render``).

``tasks.meta_api`` builds on this env: one env whose task is chosen with ``set_task``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without gymnasium
    raise ImportError(
        "tasks.gym_env needs gymnasium (pip install gymnasium); the rest of tasks does not"
    ) from e

from tasks import render, suites
from tasks.controllers import ACTION_LIMIT
from tasks.env import PegInHoleEnv
from tasks.trajectory import Trajectory

ENV_ID = "mrpl_bench/PegInHole-v0"
"""The id of the env in ``DEFAULT_SCALE`` (what ``make`` builds)."""
METRES_ENV_ID = "mrpl_bench/PegInHoleMetres-v0"
"""The id of the env in metres (``scale=1``), the dm_env's units."""
DEFAULT_SCALE = 100.0
"""Env length units per metre by default: centimetres, where the state is of order 0.1-3 (see the
module docstring); the scale that Stable-Baselines3's SAC with its defaults learns the task in
(``docs/environments.md`` gives the measurement)."""
PRIVILEGED_KEYS = ("true_rel_pos", "true_goal_state", "grasp_error", "state_noise")
"""The keys of ``info`` that only an env made with ``privileged_info=True`` fills."""
STATE_BOUND = 1.0
"""Half-width of the observation Box (m). An episode starts within 30 mm of the goal and a step moves
the set-point by at most 2 mm per axis (plus a 3 mm lift), so 50 steps stay well inside 1 m."""


def check_scale(scale: object) -> float:
    """``scale`` as a float; a one-line ValueError unless it is a finite number > 0."""
    if isinstance(scale, bool) or not isinstance(scale, int | float | np.integer | np.floating):
        raise ValueError(f"scale must be a number of env length units per metre, got {scale!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be finite and > 0 (env length units per metre), got {scale!r}")
    return float(scale)


def scaled_trajectory(traj: Trajectory, scale: float) -> Trajectory:
    """``traj`` as an env of ``scale`` shows it: states, actions and rewards times ``scale``, ``info``
    in SI units as the env's ``info``; with ``scale=1`` the arrays are the dm_env's, bit for bit."""
    return dataclasses.replace(
        traj,
        obs=traj.obs * scale,
        actions=traj.actions * scale,
        rewards=traj.rewards * scale,
        next_obs=traj.next_obs * scale,
        info=dict(traj.info),
    )


class PegInHoleGymEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One task of a suite (see the module docstring); ``dm_env`` is the wrapped ``PegInHoleEnv``.

    ``scale`` is the env's length units per metre (observation, action, reward; ``DEFAULT_SCALE``
    by default, 1 for metres). ``privileged_info=True`` adds the privileged quantities to every
    ``info`` (for analysis only: an agent that reads them is no longer a fair benchmark entry)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        suite: str,
        split: str = "test",
        task_id: int | None = None,
        suite_seed: int = 0,
        render_mode: str | None = None,
        privileged_info: bool = False,
        scale: float = DEFAULT_SCALE,
    ) -> None:
        self._configure(render_mode, privileged_info, scale)
        tasks = suites.load(suite, split, suite_seed)
        if task_id is None:
            raise TypeError(
                f"PegInHoleGymEnv needs a task_id; suite {suite!r} split {split!r} has "
                f"{list(tasks)[0]}..{list(tasks)[-1]}"
            )
        self._use_task(tasks, task_id)

    def _configure(self, render_mode: str | None, privileged_info: bool, scale: float) -> None:
        """The settings every task of this env shares: rendering, the privileged opt-in, the scale."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.scale = check_scale(scale)
        self.render_mode = render_mode
        self.with_privileged_info = bool(privileged_info)
        bound, limit = STATE_BOUND * self.scale, ACTION_LIMIT * self.scale
        self.observation_space = spaces.Box(-bound, bound, shape=(3,), dtype=np.float64)
        self.action_space = spaces.Box(-limit, limit, shape=(3,), dtype=np.float64)
        self._running = False

    def _use_task(self, tasks: suites.Suite, task_id: int, dm_env: PegInHoleEnv | None = None) -> None:
        """Step task ``task_id`` of ``tasks`` from now on (``dm_env``: its env, if already built)."""
        self.label = tasks.label(int(task_id))  # an unknown task id fails here, before any work
        self.task_id = int(task_id)
        self.dm_env = dm_env if dm_env is not None else tasks.env(self.task_id)
        self._running = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.dm_env.reseed(self.np_random)
        ts = self.dm_env.reset()
        self._running = True
        info = {"success": False, "wrench": ts.observation["wrench"].copy()}
        return ts.observation["state"] * self.scale, self._with_privileged(info)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._running:
            raise RuntimeError("the episode has ended (or never started): call reset()")
        ts = self.dm_env.step(np.asarray(action, dtype=np.float64) / self.scale)
        terminated = ts.last() and ts.discount == 0.0
        truncated = ts.last() and not terminated
        self._running = not ts.last()
        info = {**self.dm_env.last_info, "wrench": ts.observation["wrench"].copy()}
        info = self._with_privileged(info)
        obs, reward = ts.observation["state"] * self.scale, float(ts.reward) * self.scale
        return obs, reward, bool(terminated), bool(truncated), info

    def _with_privileged(self, info: dict[str, Any]) -> dict[str, Any]:
        """``info`` with the privileged quantities when opted in, else with none of them."""
        if self.with_privileged_info:
            return {**info, **self.dm_env.privileged_info()}
        return {k: v for k, v in info.items() if k not in PRIVILEGED_KEYS}

    def privileged_info(self) -> dict[str, np.ndarray]:
        """The current episode's privileged quantities (``PegInHoleEnv.privileged_info``)."""
        return self.dm_env.privileged_info()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return render.frame(self.dm_env)


def make(suite: str, split: str, task_id: int, suite_seed: int = 0, **kwargs: Any) -> gymnasium.Env:
    """``gymnasium.make`` of task ``task_id`` of ``suite`` / ``split`` (with gymnasium's usual wrappers),
    in ``DEFAULT_SCALE`` unless ``scale=`` says otherwise."""
    return gymnasium.make(ENV_ID, suite=suite, split=split, task_id=task_id, suite_seed=suite_seed, **kwargs)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point=f"{__name__}:PegInHoleGymEnv")
if METRES_ENV_ID not in gymnasium.registry:
    gymnasium.register(METRES_ENV_ID, entry_point=f"{__name__}:PegInHoleGymEnv", kwargs={"scale": 1.0})
