"""The tasks of the built-in suites of ``tasks.suites``: the 60 ``sim`` draws under each state-noise
reading (``sim_tasks``: ``sim``, ``sim-tasknoise``, ``sim-authors``) and the 14 ``pegs14`` tasks
under each grasp reading (``pegs14_tasks``: within the board's clearance, or loose), with the
constants they draw from. They live apart from ``tasks.suites`` so that it holds the ``Suite`` and
``TaskOracle`` objects and the registry, whose builders wrap these task dicts in a ``Suite``; this
module imports nothing of ``tasks.suites`` (no cycle), which re-exports its public names. What each
suite is, and why, is in ``tasks.suites``' docstring.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterable

import numpy as np

from tasks import pegs
from tasks.env import MM, TaskSpec

SIM_TRAIN, SIM_TEST = 40, 20
HOLE_ERROR = 2.0 * MM
STATE_NOISE = 1.0 * MM


def seed_tag(text: str) -> int:
    """A stable integer for ``text`` in a ``SeedSequence`` (crc32, never Python's ``hash``)."""
    return zlib.crc32(text.encode())


def _sim_draws(seed: int) -> Iterable[tuple[int, str, float, np.ndarray]]:
    """The 60 tasks of the simulated suite (shape, size, hole error), shared by both noise readings."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), seed_tag("sim"), seed_tag("tasks")]))
    for tid in range(SIM_TRAIN + SIM_TEST):
        shape = "circle" if rng.uniform() < 0.5 else "square"
        size = rng.uniform(15 * MM, 16 * MM)
        err = rng.uniform(-HOLE_ERROR, HOLE_ERROR, size=2)
        yield tid, shape, size, err


AUTHORS_NOISE = (-1.0 * MM, -1.0 * MM, -1.0 * MM)
"""The authors' state noise: ``np.random.uniform(-r, -r)`` with r = 1 mm, i.e. -1 mm on each axis."""


def sim_tasks(name: str, split: str, seed: int, noise: str) -> dict[int, TaskSpec]:
    """The ``sim`` tasks of ``split`` (suite ``name``) under a noise reading: ``reset`` (drawn at
    every reset), ``task`` (drawn once per task) or ``authors`` (the authors' constant offset)."""
    if split not in ("train", "test"):
        raise KeyError(f"suite {name!r} has splits 'train' and 'test', not {split!r}")
    noise_rng = np.random.default_rng(
        np.random.SeedSequence([int(seed), seed_tag("sim"), seed_tag("task-noise")])
    )
    tasks = {}
    for tid, shape, size, err in _sim_draws(seed):
        fixed = noise_rng.uniform(-STATE_NOISE, STATE_NOISE, size=2)
        in_split = tid < SIM_TRAIN if split == "train" else tid >= SIM_TRAIN
        if not in_split:
            continue
        peg, label = pegs.sim_peg(shape, size), f"sim-{shape}"
        if noise == "authors":
            tasks[tid] = TaskSpec(
                peg, label, hole_error=(err[0], err[1]), state_noise=0.0, fixed_noise=AUTHORS_NOISE
            )
        elif noise == "task":
            tasks[tid] = TaskSpec(
                peg,
                label,
                hole_error=(err[0], err[1]),
                state_noise=0.0,
                fixed_noise=(float(fixed[0]), float(fixed[1])),
            )
        else:
            tasks[tid] = TaskSpec(peg, label, hole_error=(err[0], err[1]), state_noise=STATE_NOISE)
    return tasks


LOOSE_GRASP = (1.0 * MM, float(np.deg2rad(1.0)))
"""``pegs14-loosegrasp``'s grasp error for every peg: +-1 mm per horizontal axis, +-1 deg of yaw."""
GRASP_WITHIN_CLEARANCE = "within the clearance: +-c/2 per axis, yaw +-c/(2w)"
GRASP_LOOSE = "+-1 mm per axis, yaw +-1 deg"
"""What each pegs suite's cells record as their ``grasp`` in config.json. A ``pegs14`` cell with no
record was made before the grasp followed the clearance, with +-1 mm / +-1 deg (the analysis reads
it as ``pegs14-loosegrasp``: ``benchmark.analysis.frames``)."""


def half_width(peg: pegs.PegSpec) -> float:
    """The larger half-extent of the peg's cross-section (m): 8 mm for a 16 mm square, 6 mm for USB."""
    return float(max(np.max(np.abs(p)) for p in peg.pieces))


def grasp_within_clearance(peg: pegs.PegSpec) -> tuple[float, float]:
    """The grasp error bounds (position per axis in m, yaw in rad) of a peg picked from a board of its
    own clearance c: position c/2 (the per-side gap) and yaw c/(2w) (the yaw at which a corner at the
    half-width w takes up that gap); see the module docstring."""
    gap = peg.clearance / 2
    return gap, gap / half_width(peg)


def pegs14_tasks(
    name: str, split: str, seed: int, grasp: Callable[[pegs.PegSpec], tuple[float, float]]
) -> dict[int, TaskSpec]:
    """The 14 ``pegs14`` tasks (suite ``name``, split ``test`` only), the grasp error bounds of each
    peg given by ``grasp`` (position per axis in m, yaw in rad)."""
    if split != "test":
        raise KeyError(f"suite {name!r} has only split 'test', not {split!r}")
    # Both grasp readings draw the same hole errors: the tasks differ only in the grasp.
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), seed_tag("pegs14"), seed_tag("tasks")]))
    tasks = {}
    for tid, label in enumerate(pegs.PEGS14_LABELS):
        err = rng.uniform(-HOLE_ERROR, HOLE_ERROR, size=2)
        peg = pegs.peg(label)
        position, yaw = grasp(peg)
        tasks[tid] = TaskSpec(
            peg,
            label,
            hole_error=(err[0], err[1]),
            state_noise=0.0,
            grasp_error=position,
            grasp_yaw=yaw,
        )
    return tasks
