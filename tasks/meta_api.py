"""A Meta-World-style task API over the suites: train and test task sets, one env, ``set_task``.

Meta-RL code written for Meta-World's benchmark objects (``ML1``: ``train_tasks``, ``test_tasks``,
``env.set_task(task)``) runs on a suite through this module, with each task's one demonstration
beside it::

    bench = MetaBenchmark("sim")           # train tasks 0-39, test tasks 40-59
    env = bench.make_env("train")           # one gymnasium env for the train tasks
    env.set_task(bench.train_tasks[0])      # takes effect at the next reset
    obs, info = env.reset(seed=0)
    bench.train_tasks[0].demonstration      # the expert's episode (a Trajectory, in the env's scale)
    bench.train_tasks[0].context            # its (T, 10) context rows (s, u', r, s')

* Splits: the test tasks are the suite's ``test`` split; the train tasks are the ``train`` split
  of the suite its models are trained on (``SuiteInfo.trained_on``), so ``pegs14``'s train tasks
  are ``sim``'s, as the benchmark meta-trains on ``sim`` and evaluates on ``pegs14``.
* One episode path: the env is a ``tasks.gym_env.PegInHoleGymEnv`` whose ``set_task`` swaps in
  the task's dm_env (``Suite.env``, built once per task); its steps are that env's, so its numbers
  are the rollouts' (``tests/tasks/test_episode_paths.py``). The demonstration is
  ``Suite.demonstration``, the one the benchmark's methods are handed.
* Scale: ``scale`` (``tasks.gym_env.DEFAULT_SCALE`` by default) applies to the env and to every
  task's demonstration alike (``tasks.gym_env.scaled_trajectory``), so a context and an
  observation are in the same unit.
* Privileged quantities (``tasks.gym_env.PRIVILEGED_KEYS``) join the env's ``info`` and the
  demonstrations' ``info`` only with ``privileged_info=True``.
* Bad input is one clear error: an unknown suite, split or task id, a task of another split or
  benchmark handed to ``set_task``, ``reset`` before any ``set_task``, ``step`` after a
  ``set_task`` without the ``reset`` it takes effect at.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from tasks import suites
from tasks.env import PegInHoleEnv
from tasks.gym_env import DEFAULT_SCALE, PRIVILEGED_KEYS, PegInHoleGymEnv, check_scale, scaled_trajectory
from tasks.trajectory import Trajectory

SPLITS = ("train", "test")


@functools.cache
def _suite(name: str, split: str, seed: int) -> suites.Suite:
    """One ``Suite`` per (name, split, seed), shared so that its demonstrations are computed once."""
    return suites.load(name, split, seed)


@dataclass(frozen=True)
class Task:
    """One task of a :class:`MetaBenchmark`: a value (picklable, comparable), as Meta-World's are.

    ``suite`` / ``split`` / ``task_id`` name the task in ``tasks.suites``; ``benchmark`` is the
    suite the benchmark was made for, ``scale`` and ``privileged_info`` its settings, which the
    demonstration follows."""

    benchmark: str
    suite: str
    split: str
    task_id: int
    label: str
    suite_seed: int
    scale: float
    privileged_info: bool

    @property
    def demonstration(self) -> Trajectory:
        """The expert's episode on this task (``Suite.demonstration``), in the benchmark's scale; its
        ``info`` holds the privileged quantities only with ``privileged_info``."""
        demo = _suite(self.suite, self.split, self.suite_seed).demonstration(self.task_id)
        if not self.privileged_info:
            demo = dataclasses.replace(
                demo, info={k: v for k, v in demo.info.items() if k not in PRIVILEGED_KEYS}
            )
        return scaled_trajectory(demo, self.scale)

    @property
    def context(self) -> np.ndarray:
        """The demonstration as (T, 10) context rows (s, u', r, s'): ``Trajectory.transitions``."""
        return self.demonstration.transitions()

    @property
    def name(self) -> str:
        """``suite/split/task_id``, as errors and logs print the task."""
        return f"{self.suite}/{self.split}/{self.task_id}"


class MetaBenchmark:
    """The train and test tasks of suite ``suite`` (see the module docstring), and envs to run them.

    ``suite_seed`` is the seed the suite's tasks are drawn from (0 as in the benchmark); ``scale``
    the envs' and demonstrations' length units per metre; ``privileged_info`` the opt-in to the
    privileged quantities."""

    def __init__(
        self,
        suite: str,
        suite_seed: int = 0,
        scale: float = DEFAULT_SCALE,
        privileged_info: bool = False,
    ) -> None:
        entry = suites.info(suite)  # an unknown suite fails here
        if isinstance(suite_seed, bool) or not isinstance(suite_seed, int | np.integer):
            raise ValueError(f"suite_seed must be an int, got {suite_seed!r}")
        self.name = suite
        self.suite_seed = int(suite_seed)
        self.scale = check_scale(scale)
        self.privileged_info = bool(privileged_info)
        self._sources = {"train": entry.trained_on, "test": suite}
        self._tasks = {split: self._build(split) for split in SPLITS}

    def _build(self, split: str) -> dict[int, Task]:
        suite = _suite(self._sources[split], split, self.suite_seed)
        return {
            t: Task(
                self.name,
                suite.name,
                split,
                t,
                suite.label(t),
                self.suite_seed,
                self.scale,
                self.privileged_info,
            )
            for t in suite
        }

    @property
    def train_tasks(self) -> list[Task]:
        """The tasks to meta-train on, in task-id order."""
        return self.tasks("train")

    @property
    def test_tasks(self) -> list[Task]:
        """The held-out tasks to adapt to and evaluate on, in task-id order."""
        return self.tasks("test")

    def _split(self, split: str) -> dict[int, Task]:
        if split not in SPLITS:
            raise KeyError(f"split must be one of {SPLITS}, got {split!r}")
        return self._tasks[split]

    def tasks(self, split: str) -> list[Task]:
        """The tasks of ``split`` ('train' or 'test'), in task-id order."""
        return list(self._split(split).values())

    def task(self, split: str, task_id: int) -> Task:
        """Task ``task_id`` of ``split``; a one-line KeyError naming the split's ids otherwise."""
        tasks = self._split(split)
        if isinstance(task_id, bool) or not isinstance(task_id, int | np.integer) or task_id not in tasks:
            ids = list(tasks)
            raise KeyError(
                f"benchmark {self.name!r} has no {split} task {task_id!r}; its {split} task ids are "
                f"{ids[0]}..{ids[-1]}"
            )
        return tasks[int(task_id)]

    def make_env(self, split: str, render_mode: str | None = None) -> TaskSetEnv:
        """One gymnasium env for the tasks of ``split``; ``set_task`` picks the task before a reset."""
        return TaskSetEnv(self, split, render_mode=render_mode)

    def __repr__(self) -> str:
        return (
            f"MetaBenchmark({self.name!r}, suite_seed={self.suite_seed}, scale={self.scale}, "
            f"privileged_info={self.privileged_info}: {len(self.train_tasks)} train tasks from "
            f"{self._sources['train']!r}, {len(self.test_tasks)} test tasks)"
        )


class TaskSetEnv(PegInHoleGymEnv):
    """A ``PegInHoleGymEnv`` over the tasks of one split of a :class:`MetaBenchmark`, chosen with
    :meth:`set_task`, which takes effect at the next ``reset`` (as in Meta-World)."""

    def __init__(self, bench: MetaBenchmark, split: str, render_mode: str | None = None) -> None:
        tasks = bench._split(split)
        self._configure(render_mode, bench.privileged_info, bench.scale)
        self.benchmark, self.split, self.suite_seed = bench.name, split, bench.suite_seed
        self._tasks = dict(tasks)
        self._suite = _suite(bench._sources[split], split, bench.suite_seed)
        self._dm_envs: dict[int, PegInHoleEnv] = {}
        self.task: Task | None = None
        """The task set last (None until the first ``set_task``)."""
        self._reset_since_set = False

    def set_task(self, task: Task) -> None:
        """Run ``task`` from the next reset on (a running episode ends here: ``step`` then needs a
        ``reset``); it must be a task of this env's split of its benchmark."""
        if not isinstance(task, Task):
            raise TypeError(
                f"set_task needs a tasks.meta_api.Task (from bench.train_tasks or bench.test_tasks), "
                f"got {type(task).__name__}"
            )
        if (task.benchmark, task.suite_seed, task.scale) != (self.benchmark, self.suite_seed, self.scale):
            raise ValueError(
                f"task {task.name} is of benchmark {task.benchmark!r} (suite_seed {task.suite_seed}, "
                f"scale {task.scale}); this env is of {self.benchmark!r} (suite_seed {self.suite_seed}, "
                f"scale {self.scale})"
            )
        if task.split != self.split:
            raise ValueError(
                f"task {task.name} is a {task.split} task; this env runs the {self.split} tasks "
                f"(make_env({task.split!r}) runs {task.split} tasks)"
            )
        if self._tasks.get(task.task_id) != task:
            raise KeyError(f"this env's {self.split} tasks have no task {task.name}")
        if task.task_id not in self._dm_envs:
            self._dm_envs[task.task_id] = self._suite.env(task.task_id)
        self._use_task(self._suite, task.task_id, self._dm_envs[task.task_id])  # ends a running episode
        self.task = task
        self._reset_since_set = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if self.task is None:
            raise RuntimeError("call env.set_task(task) before reset(): a task-set env has no task yet")
        self._reset_since_set = True
        return super().reset(seed=seed, options=options)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.task is None:
            raise RuntimeError("call env.set_task(task) and reset() before step()")
        if not self._reset_since_set:
            raise RuntimeError(
                f"set_task({self.task.name}) takes effect at a reset: call reset() before step()"
            )
        return super().step(action)

    def render(self) -> np.ndarray | None:
        if self.task is None:
            raise RuntimeError("call env.set_task(task) and reset() before render()")
        return super().render()
