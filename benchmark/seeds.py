"""The published seed list and the derivation of every seed the runner hands out.

Every random draw of a run is traced back to one of the published seeds and to the *identity* of
what draws it (suite, method, task, session), never to the order in which the work happens to
run. That is what lets a cell run alone, in a pool or on a cluster and give the same numbers.
Names are hashed with CRC-32, because Python's ``hash()`` of a string is salted per process.
"""

from __future__ import annotations

import zlib

import numpy as np

PUBLISHED_SEEDS: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9)
"""The run seeds of the paper-scale profile; smaller profiles use a prefix of this list."""


def stable_hash(name: str) -> int:
    """A hash of ``name`` that is the same in every process, on every machine (CRC-32 of UTF-8)."""
    return zlib.crc32(name.encode("utf-8"))


def derive_seed(seed: int, *parts: str | int) -> int:
    """A 32-bit seed from a run seed and an identity (names are hashed, integers taken as they are).

    32 bits because every consumer (numpy, torch, the agents' registry) accepts it.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"a seed must be a non-negative integer, got {seed!r}")
    entropy = [seed]
    for part in parts:
        if isinstance(part, str):
            entropy += [0, stable_hash(part)]  # the tag keeps "3" and 3 apart
        else:
            entropy += [1, int(part)]
    return int(np.random.SeedSequence(entropy).generate_state(1, np.uint32)[0])


def cell_seed(seed: int, suite: str, method: str) -> int:
    """The seed of the cell (suite, method, seed): its agent and its adaptation draws."""
    return derive_seed(seed, suite, method)


def training_seed(seed: int, recipe: str) -> int:
    """The seed that trains ``recipe``: that of its owner's ``sim`` cell, so all its protocols share it."""
    return cell_seed(seed, "sim", recipe)


def session_seed(cell: int, task_id: int, session: int) -> int:
    """The seed of one adaptation session on one task of a cell, independent of the order of tasks."""
    return derive_seed(cell, "session", task_id, session)
