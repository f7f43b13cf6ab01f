"""Task suites, registered by name and built with ``load(name, split, seed)``.

``sim`` (paper §V-B): each task is a circle or square peg (equal odds) of size U(15, 16) mm in a
17 mm hole of the same shape (1-2 mm total clearance), with a hole-position error U(-2, 2) mm
per horizontal axis (the assumed goal is off by it) and state noise U(-1, 1) mm per axis drawn
at every reset. The 60 tasks are drawn in one stream from ``SeedSequence([seed, crc32("sim")])``:
the first 40 are the ``train`` split (task ids 0-39), the next 20 the ``test`` split (task ids
40-59). Train and test are thus disjoint draws from the same distribution, fixed by the seed.

``pegs14`` (Table I, only split ``test``): task ids 0-13, one per peg in the table's order, each
with a hole-position error U(-2, 2) mm drawn from the suite seed (the noisy assumed goal standing
in for the vision system) and, at every reset, a grasp pose error of the peg in the gripper in
place of the state noise. The paper attributes the grasp error to the tolerances of the board the
peg is picked from, so it is bounded by that board's clearance (``grasp_within_clearance``): for a
peg of total clearance c, the position error is U(-c/2, c/2) per horizontal axis and the yaw error
U(-c/(2w), c/(2w)) rad, w the peg's half-width (the larger half-extent of its cross-section): a
yaw θ moves a corner at half-width w by about w·θ across the flat beside it, so c/(2w) is the yaw
at which that corner takes up the per-side gap c/2. Each bound holds on its own (independent
draws), not jointly as the board's wall would impose.

``pegs14-loosegrasp``: the same 14 tasks (the same hole-error draws), with the grasp error
U(-1, 1) mm per axis and U(-1, 1) deg of yaw for every peg: 3.3x the per-side clearance at 0.6 mm,
5x for USB and 6.7x for RJ45. Both readings evaluate the ``sim``-trained models.

``sim-tasknoise``: the same 60 tasks as ``sim`` (the same draws), but the state noise is drawn
once per task (U(-1, 1) mm per horizontal axis, from its own stream) and shared by every reset
of that task, so a demonstration and every trial see the same offset; ``sim`` keeps the per-reset
reading of the paper's text. (The authors' released code draws ``uniform(-r, -r)`` with r = 1 mm:
a constant -1 mm on every axis for every task and reset. What ``sim-tasknoise`` shares with it is
that a demonstration and every trial of a task see the same noise; it differs in drawing another
offset per task.) Which reading a result used changes what one demonstration can reveal.

``sim-authors``: the task of the authors' released code, kept by name. The same 60 tasks as ``sim``
(the same draws), with the authors' state noise -- their ``uniform(-r, -r)`` with r = 1 mm, a
constant -1 mm on x, y and z for every task and every reset -- and their reward, the exact
distance to the true hole (``true-distance``), which leaks the goal.

``sim-fixedhorizon``: ``sim`` (the same 60 tasks, the same estimated reward, the state noise drawn at
every reset) under the authors' episode end, ``fixed-horizon``, and nothing else of theirs: the
termination study (profile ``termination``) reads what the episode end alone changes for the
learners, since a terminal state at success changes what SAC's soft value prefers. Its episodes
differ from ``sim``'s, so it trains its own models; its resets are drawn from its own name, as every
suite's.

Reward readings (``tasks.episode.REWARD_READINGS``): each suite declares one in its
:class:`SuiteInfo`, and :func:`load` sets it on every task it builds (the one source). Every suite
but ``sim-authors`` uses ``estimated``, the paper's text: r = -||s||, the norm of the state.

Episode-end readings (``tasks.episode.EPISODE_ENDS``) are declared beside them, the same way: every
suite but ``sim-authors`` and ``sim-fixedhorizon`` uses ``terminal`` (an episode ends at its first
success, a terminal state); those two use ``fixed-horizon``, the authors' code (``done`` is always
False there): every episode runs its 50 steps, success is the last step's and the insertion step the
first success.

Every random stream is derived from the suite seed and the task's identity with
``numpy.random.SeedSequence`` over stable integers (never Python's ``hash``).

Each suite declares its role (:class:`SuiteInfo`): whether its ``train`` split meta-trains
models, or which suite's trained models it evaluates (``pegs14`` evaluates the ``sim`` ones,
as the paper deploys its simulated policy); a one-line description; and its tags, by which the
analysis picks it (``sim`` is the paper's text, ``pegs14`` the paper's pegs, the others readings of
one of them, ``sim-authors`` also the authors' task). A user's module adds a suite with
:func:`register` (``docs/adding_a_suite.md``).

Privileged knowledge (:class:`TaskOracle`, from :meth:`Suite.oracle`) is the task's *goal
offset*: where the true goal lies relative to the assumed one in the state frame, as far as it is
fixed per task (the hole-position error, minus the fixed state noise on ``sim-tasknoise``), and
the part of a reset that a demonstration of the task cannot reveal (the per-reset state noise),
and the expert's episodes (:meth:`TaskOracle.expert_rollouts`: pi_H aimed at each episode's true
goal). Only methods registered as privileged are handed one (``benchmark.runner.sessions.make_agent``):
it is the one door to privileged knowledge, since a rollout hands a policy its states only. The
suite's own demonstrations aim the expert from the resets the suite draws itself.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial

import numpy as np

from tasks import pegs
from tasks.controllers import ExpertPolicy
from tasks.env import PegInHoleEnv, TaskSpec, draw_episode
from tasks.episode import (
    ESTIMATED,
    FIXED_HORIZON,
    TERMINAL,
    TRUE_DISTANCE,
    EpisodeFrame,
    check_episode_end,
    check_reward_reading,
)
from tasks.oracle import TaskOracle
from tasks.rollout import RolloutSampler, run_episodes
from tasks.runtime import DEFAULT_RUNTIME
from tasks.suite_tasks import (
    AUTHORS_NOISE as AUTHORS_NOISE,
)
from tasks.suite_tasks import (
    GRASP_LOOSE,
    GRASP_WITHIN_CLEARANCE,
    LOOSE_GRASP,
    grasp_within_clearance,
    pegs14_tasks,
    sim_tasks,
)
from tasks.suite_tasks import (
    HOLE_ERROR as HOLE_ERROR,
)
from tasks.suite_tasks import (
    SIM_TEST as SIM_TEST,
)
from tasks.suite_tasks import (
    SIM_TRAIN as SIM_TRAIN,
)
from tasks.suite_tasks import (
    STATE_NOISE as STATE_NOISE,
)
from tasks.suite_tasks import (
    half_width as half_width,
)
from tasks.suite_tasks import seed_tag as _tag
from tasks.trajectory import Trajectory

NAME_PATTERN = re.compile(r"[a-z0-9][a-z0-9_-]*")
"""What a suite name may be: it names a folder of the results store."""


class Suite:
    """A named set of tasks of one split; see the module docstring for ``sim`` and ``pegs14``."""

    def __init__(self, name: str, split: str, seed: int, tasks: dict[int, TaskSpec]) -> None:
        self.name, self.split, self.seed = name, split, int(seed)
        self.tasks = tasks
        readings = {spec.reward for spec in tasks.values()}
        if len(readings) > 1:
            raise ValueError(f"suite {name!r} mixes reward readings {sorted(readings)}; a suite has one")
        self.reward = readings.pop() if readings else ESTIMATED
        """The suite's reward reading (``tasks.episode.REWARD_READINGS``)."""
        ends = {spec.episode_end for spec in tasks.values()}
        if len(ends) > 1:
            raise ValueError(f"suite {name!r} mixes episode-end readings {sorted(ends)}; a suite has one")
        self.episode_end = ends.pop() if ends else TERMINAL
        """The suite's episode-end reading (``tasks.episode.EPISODE_ENDS``)."""
        self.task_ids = sorted(tasks)
        self._demos: dict[int, Trajectory] = {}

    def __len__(self) -> int:
        """The number of tasks in this split."""
        return len(self.task_ids)

    def __iter__(self) -> Iterator[int]:
        """The task ids of this split, in increasing order (``for task_id in suite``)."""
        return iter(self.task_ids)

    def _spec(self, task_id: int) -> TaskSpec:
        if task_id not in self.tasks:
            raise KeyError(
                f"suite {self.name!r} split {self.split!r} has no task {task_id!r}; "
                f"task ids are {self.task_ids[0]}..{self.task_ids[-1]}"
            )
        return self.tasks[task_id]

    def label(self, task_id: int) -> str:
        return self._spec(task_id).label

    def spec(self, task_id: int) -> TaskSpec:
        return self._spec(task_id)

    def oracle(self) -> TaskOracle:
        """Privileged task knowledge of this split, for methods registered as privileged only."""
        entry = SUITES.get(self.name)
        if entry is not None and not entry.knows_tasks:
            raise ValueError(f"suite {self.name!r} cannot supply task knowledge to a privileged method")
        return TaskOracle({t: self.tasks[t] for t in self.task_ids})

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
            expert = ExpertPolicy(EpisodeFrame([spec], [init]).true_goal_state())
            self._demos[task_id] = run_episodes([task_id], [spec], [init], expert, batched=False)[0]
        return self._demos[task_id]

    def sampler(
        self, seed: int = 0, batched: bool = True, threads: int = DEFAULT_RUNTIME.sim_threads
    ) -> RolloutSampler:
        """A RolloutSampler over this split's tasks, its resets drawn from ``seed``."""
        rng = np.random.default_rng(self._seq(_tag("sampler"), seed))
        return RolloutSampler(self.tasks, self.task_ids, rng, batched=batched, threads=threads)


PAPER_TEXT = "paper-text"
"""Tag of the paper's simulated suite as its text reads it: Fig. 3 and Fig. 4, the claims about simulation."""
PAPER_PEGS = "paper-pegs"
"""Tag of the paper's Table I pegs: Table I, Fig. 7 and the claims about the pegs."""
AUTHORS_TASK = "authors-task"
"""Tag of the task of the authors' released code: the other column of the README's side-by-side."""
READING_OF = "reading-of:"
"""Prefix of the tag ``reading-of:<suite>``: another reading of that suite's task, checked wherever it is
(the sensitivity study, every claim about it, Table I and Fig. 7 for the pegs)."""


def reading_of(base: str) -> str:
    """The tag of a suite that is another reading of suite ``base``'s task."""
    return f"{READING_OF}{base}"


@dataclass(frozen=True)
class SuiteInfo:
    """A suite's role in a run: how to build it, whose trained models it evaluates, what it is (a
    one-line description) and which figures, tables and claims take it (its tags)."""

    name: str
    build: Callable[[str, int], Suite]
    trained_on: str
    """The suite whose ``train`` split trains the models this suite's cells use (itself: it trains)."""
    knows_tasks: bool = True
    """Whether the suite can hand privileged methods a :class:`TaskOracle` (a suite of real tasks
    could not)."""
    grasp: str | None = None
    """Which grasp error the suite draws (its cells record it in config.json; None: no grasp error)."""
    reward: str = ESTIMATED
    """The suite's reward reading (``tasks.episode.REWARD_READINGS``): set on every task it builds,
    recorded in each of its cells' config.json and manifest, shown in every caption."""
    episode_end: str = TERMINAL
    """The suite's episode-end reading (``tasks.episode.EPISODE_ENDS``), declared like ``reward``: set on
    every task it builds (``tasks.episode.ends_at_success`` reads it on every path), recorded in each
    of its cells' config.json and manifest, shown in every caption."""
    description: str = ""
    """What the suite draws, in one line: shown beside its name in tables, figures and reports."""
    tags: tuple[str, ...] = ()
    """What the analysis picks the suite by (``PAPER_TEXT``, ``PAPER_PEGS``, ``AUTHORS_TASK``,
    ``reading_of(base)``), never by its name: a suite tagged ``reading_of("pegs14")`` is in Table I
    extended, a Fig. 7 of its own and every claim about the pegs."""

    def __post_init__(self) -> None:
        check_reward_reading(self.reward)
        check_episode_end(self.episode_end)
        if "\n" in self.description:
            raise ValueError(f"suite {self.name!r}: its description must be one line")
        if isinstance(self.tags, str) or not all(isinstance(t, str) for t in self.tags):
            raise ValueError(f"suite {self.name!r}: tags must be a tuple of strings, got {self.tags!r}")

    @property
    def trains(self) -> bool:
        return self.trained_on == self.name


def _sim_split(name: str, split: str, seed: int, noise: str) -> Suite:
    """The ``sim`` tasks of ``split`` under a noise reading (``tasks.suite_tasks.sim_tasks``), served as
    suite ``name``: each ``sim`` reading's builder is this with its name and noise bound (``partial``)."""
    return Suite(name, split, seed, sim_tasks(name, split, seed, noise))


def _pegs14_tasks(
    name: str, split: str, seed: int, grasp: Callable[[pegs.PegSpec], tuple[float, float]]
) -> Suite:
    return Suite(name, split, seed, pegs14_tasks(name, split, seed, grasp))


def _pegs14(split: str, seed: int) -> Suite:
    return _pegs14_tasks("pegs14", split, seed, grasp_within_clearance)


def _pegs14_loosegrasp(split: str, seed: int) -> Suite:
    return _pegs14_tasks("pegs14-loosegrasp", split, seed, lambda peg: LOOSE_GRASP)


SUITES: dict[str, SuiteInfo] = {
    "sim": SuiteInfo(
        "sim",
        partial(_sim_split, "sim", noise="reset"),
        trained_on="sim",
        description="noise drawn at every reset (the paper's text)",
        tags=(PAPER_TEXT,),
    ),
    "sim-tasknoise": SuiteInfo(
        "sim-tasknoise",
        partial(_sim_split, "sim-tasknoise", noise="task"),
        trained_on="sim-tasknoise",
        description="noise fixed per task (the authors' code)",
        tags=(reading_of("sim"),),
    ),
    "pegs14": SuiteInfo(
        "pegs14",
        _pegs14,
        trained_on="sim",
        grasp=GRASP_WITHIN_CLEARANCE,
        description="grasp error within the clearance of the board the peg is picked from",
        tags=(PAPER_PEGS,),
    ),
    "pegs14-loosegrasp": SuiteInfo(
        "pegs14-loosegrasp",
        _pegs14_loosegrasp,
        trained_on="sim",
        grasp=GRASP_LOOSE,
        description="grasp error +-1 mm and +-1 deg for every peg",
        tags=(reading_of("pegs14"),),
    ),
    "sim-authors": SuiteInfo(
        "sim-authors",
        partial(_sim_split, "sim-authors", noise="authors"),
        trained_on="sim-authors",
        reward=TRUE_DISTANCE,
        episode_end=FIXED_HORIZON,
        description="the authors' code's task: a constant -1 mm noise and the true-distance reward",
        tags=(reading_of("sim"), AUTHORS_TASK),
    ),
    "sim-fixedhorizon": SuiteInfo(
        "sim-fixedhorizon",
        partial(_sim_split, "sim-fixedhorizon", noise="reset"),
        trained_on="sim-fixedhorizon",
        episode_end=FIXED_HORIZON,
        description="sim under the authors' episode end: every episode runs 50 steps, success is the last's",
        tags=(reading_of("sim"),),
    ),
}
"""Every suite, in the order tables list them: the one source of suite names, roles, descriptions
and tags. A user's module adds its own with :func:`register` (passed with ``--import``)."""


def register(entry: SuiteInfo) -> None:
    """Add suite ``entry`` (a user's, from a module passed with ``--import``): it runs like a built-in
    and the analysis takes it wherever its tags place it. A taken or malformed name fails here."""
    if not isinstance(entry, SuiteInfo):
        raise TypeError(f"register takes a tasks.suites.SuiteInfo, got {type(entry).__name__}")
    if entry.name in SUITES:
        raise ValueError(f"suite {entry.name!r} is already registered")
    if not NAME_PATTERN.fullmatch(entry.name):
        raise ValueError(f"suite name {entry.name!r} must match {NAME_PATTERN.pattern} (it names a folder)")
    known = (*SUITES, entry.name)
    for name in (
        entry.trained_on,
        *(t.removeprefix(READING_OF) for t in entry.tags if t.startswith(READING_OF)),
    ):
        if name not in known:
            raise ValueError(f"suite {entry.name!r} names unknown suite {name!r} (known: {', '.join(known)})")
    SUITES[entry.name] = entry


def names() -> list[str]:
    """Suite names in their listing order (training suites first)."""
    return list(SUITES)


def tagged(tag: str) -> list[str]:
    """The suites carrying ``tag``, in listing order."""
    return [name for name, entry in SUITES.items() if tag in entry.tags]


def the(tag: str) -> str:
    """The one suite carrying ``tag`` (``PAPER_TEXT``, ``PAPER_PEGS``, ``AUTHORS_TASK``)."""
    found = tagged(tag)
    if len(found) != 1:
        raise LookupError(f"{len(found)} suites carry tag {tag!r} ({', '.join(found) or 'none'}); one must")
    return found[0]


def readings(base: str) -> list[str]:
    """Suite ``base`` and every suite tagged a reading of it, in listing order (``base`` first)."""
    return [base, *(name for name in tagged(reading_of(base)) if name != base)]


def info(name: str) -> SuiteInfo:
    """The role of suite ``name``; a one-line KeyError for an unknown name."""
    if name not in SUITES:
        raise KeyError(f"unknown suite {name!r}; known: {', '.join(names())}")
    return SUITES[name]


def load(name: str, split: str = "test", seed: int = 0) -> Suite:
    """Build suite ``name`` (see :data:`SUITES`), split ``split``, from ``seed``."""
    entry = info(name)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"suite seed must be an int, got {seed!r}")
    suite = entry.build(split, int(seed))
    tasks = {
        t: dataclasses.replace(spec, reward=entry.reward, episode_end=entry.episode_end)
        for t, spec in suite.tasks.items()
    }
    return Suite(suite.name, suite.split, suite.seed, tasks)
