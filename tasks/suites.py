"""Task suites, registered by name and built with ``load(name, split, seed)``.

``sim`` (paper §V-B): each task is a circle or square peg (equal odds) of size U(15, 16) mm in a
17 mm hole of the same shape (1-2 mm total clearance), with a hole-position error U(-2, 2) mm
per horizontal axis (the assumed goal is off by it) and state noise U(-1, 1) mm per axis drawn
at every reset. The 60 tasks are drawn in one stream from ``SeedSequence([seed, crc32("sim")])``:
the first 40 are the ``train`` split (task ids 0-39), the next 20 the ``test`` split (task ids
40-59). Train and test are thus disjoint draws from the same distribution, fixed by the seed.

``pegs14`` (Table I, only split ``test``): task ids 0-13, one per peg in the table's order, each
with a hole-position error U(-2, 2) mm drawn from the suite seed (the noisy assumed goal standing
in for the vision system) and, at every reset, a grasp pose error of the peg in the gripper
(horizontal U(-1, 1) mm, yaw U(-1, 1) deg) in place of the state noise.

Every random stream is derived from the suite seed and the task's identity with
``numpy.random.SeedSequence`` over stable integers (never Python's ``hash``).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np

from tasks import pegs
from tasks.controllers import ExpertPolicy
from tasks.env import MM, PegInHoleEnv, TaskSpec, draw_episode
from tasks.rollout import RolloutSampler, run_episodes
from tasks.trajectory import Trajectory

SIM_TRAIN, SIM_TEST = 40, 20
HOLE_ERROR = 2.0 * MM


def _tag(text: str) -> int:
    return zlib.crc32(text.encode())


class Suite:
    """A named set of tasks of one split; see the module docstring for ``sim`` and ``pegs14``."""

    def __init__(self, name: str, split: str, seed: int, tasks: dict[int, TaskSpec]) -> None:
        self.name, self.split, self.seed = name, split, int(seed)
        self.tasks = tasks
        self.task_ids = sorted(tasks)
        self._demos: dict[int, Trajectory] = {}

    def _spec(self, task_id: int) -> TaskSpec:
        if task_id not in self.tasks:
            raise KeyError(f"suite {self.name!r} split {self.split!r} has no task {task_id!r}; "
                           f"task ids are {self.task_ids[0]}..{self.task_ids[-1]}")
        return self.tasks[task_id]

    def label(self, task_id: int) -> str:
        return self._spec(task_id).label

    def spec(self, task_id: int) -> TaskSpec:
        return self._spec(task_id)

    def _seq(self, *parts: int) -> np.random.SeedSequence:
        return np.random.SeedSequence([self.seed, _tag(self.name), *[int(p) for p in parts]])

    def env(self, task_id: int, seed: int = 0) -> PegInHoleEnv:
        """A fresh dm_env of ``task_id`` whose resets are drawn from ``seed``."""
        spec = self._spec(task_id)
        return PegInHoleEnv(spec, np.random.default_rng(self._seq(task_id, _tag("env"), seed)))

    def demonstration(self, task_id: int) -> Trajectory:
        """The expert's episode on ``task_id`` (accurate goal, true peg pose); the same every call."""
        spec = self._spec(task_id)
        if task_id not in self._demos:
            rng = np.random.default_rng(self._seq(task_id, _tag("demo")))
            init = draw_episode(spec, rng)
            self._demos[task_id] = run_episodes([task_id], [spec], [init], ExpertPolicy(), batched=False)[0]
        return self._demos[task_id]

    def sampler(self, seed: int = 0, batched: bool = True, threads: int = 2) -> RolloutSampler:
        """A RolloutSampler over this split's tasks, its resets drawn from ``seed``."""
        rng = np.random.default_rng(self._seq(_tag("sampler"), seed))
        return RolloutSampler(self.tasks, self.task_ids, rng, batched=batched, threads=threads)


def _sim(split: str, seed: int) -> Suite:
    if split not in ("train", "test"):
        raise KeyError(f"suite 'sim' has splits 'train' and 'test', not {split!r}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _tag("sim"), _tag("tasks")]))
    tasks = {}
    for tid in range(SIM_TRAIN + SIM_TEST):
        shape = "circle" if rng.uniform() < 0.5 else "square"
        size = rng.uniform(15 * MM, 16 * MM)
        err = rng.uniform(-HOLE_ERROR, HOLE_ERROR, size=2)
        in_split = tid < SIM_TRAIN if split == "train" else tid >= SIM_TRAIN
        if in_split:
            tasks[tid] = TaskSpec(pegs.sim_peg(shape, size), f"sim-{shape}", hole_error=(err[0], err[1]))
    return Suite("sim", split, seed, tasks)


def _pegs14(split: str, seed: int) -> Suite:
    if split != "test":
        raise KeyError(f"suite 'pegs14' has only split 'test', not {split!r}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _tag("pegs14"), _tag("tasks")]))
    tasks = {}
    for tid, label in enumerate(pegs.PEGS14_LABELS):
        err = rng.uniform(-HOLE_ERROR, HOLE_ERROR, size=2)
        tasks[tid] = TaskSpec(pegs.peg(label), label, hole_error=(err[0], err[1]), state_noise=0.0,
                              grasp_error=1.0 * MM, grasp_yaw=float(np.deg2rad(1.0)))
    return Suite("pegs14", split, seed, tasks)


SUITES: dict[str, Callable[[str, int], Suite]] = {"sim": _sim, "pegs14": _pegs14}


def names() -> list[str]:
    return sorted(SUITES)


def load(name: str, split: str = "test", seed: int = 0) -> Suite:
    """Build suite ``name`` (``"sim"`` or ``"pegs14"``), split ``split``, from ``seed``."""
    if name not in SUITES:
        raise KeyError(f"unknown suite {name!r}; known: {', '.join(names())}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"suite seed must be an int, got {seed!r}")
    return SUITES[name](split, int(seed))
