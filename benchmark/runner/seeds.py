"""The published seed list and the derivation of every seed the runner hands out.

Every random draw of a run is traced back to one of the published seeds and to the *identity* of
what draws it (suite, method, task, session), never to the order in which the work happens to
run. That is what lets a cell run alone, in a pool or on a cluster and give the same numbers.
Names are hashed with CRC-32, because Python's ``hash()`` of a string is salted per process.

The tree: a published seed and a cell's identity give its cell seed (:func:`cell_seed`) and, for a
method that uses a trained model, the seed that trained it (:func:`training_seed`); every other
seed a cell hands out (its training sampler, the agents and samplers of its periodic evaluation
and of its adaptation sessions) hangs below those two in :class:`CellSeeds`, which a cell spec
derives from its identity (``CellSpec.seeds``) and the cell, ``render`` and the tools read. Below
an agent's seed the agent derives its own streams (``agents``); below a sampler's seed the suite
derives its resets (``tasks.suites``).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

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


def sequence_seed(*parts: int) -> int:
    """A 32-bit seed from plain integers (``numpy.random.SeedSequence(parts)``), for the tools that set
    methods side by side on the same resets (``tools/measure_baselines.py``,
    ``tools/tune_demogoal_noise.py``): what their shipped results were drawn with. The runner's
    sessions draw theirs from :func:`session_seed`."""
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(1)[0])


def cell_seed(seed: int, suite: str, method: str) -> int:
    """The seed of the cell (suite, method, seed): its agent and its adaptation draws."""
    return derive_seed(seed, suite, method)


def training_seed(seed: int, recipe: str) -> int:
    """The seed that trains ``recipe``: that of its owner's ``sim`` cell, so all its methods share it."""
    return cell_seed(seed, "sim", recipe)


def session_seed(cell: int, task_id: int, session: int) -> int:
    """The seed of one adaptation session on one task of a cell, independent of the order of tasks."""
    return derive_seed(cell, "session", task_id, session)


@dataclass(frozen=True)
class CellSeeds:
    """Every seed one cell hands out, from its identity (``of``): the one derivation of them."""

    cell: int
    """The cell's own seed: its adaptation sessions' agents and samplers."""
    training: int | None
    """The seed that trains the cell's recipe (None for a method that trains nothing): the
    training sampler and the periodic evaluation of every method sharing the recipe."""

    @classmethod
    def of(cls, seed: int, suite: str, method: str, recipe: str | None) -> CellSeeds:
        """The seeds of cell (suite, method, seed) whose method uses ``recipe``'s model."""
        return cls(cell_seed(seed, suite, method), None if recipe is None else training_seed(seed, recipe))

    def _trained(self) -> int:
        if self.training is None:
            raise ValueError("this cell trains nothing: it has no training seed")
        return self.training

    def training_sampler(self) -> int:
        """The sampler whose resets the recipe's training draws."""
        return derive_seed(self._trained(), "train-sampler")

    def evaluation_agent(self, method: str) -> int:
        """The agent that evaluates ``method`` during training. One per method: its draws depend
        on its seed and the task, so evaluations are independent of their order."""
        return derive_seed(self._trained(), "eval", method)

    def evaluation_rollout(self, method: str, iteration: int, task_id: int) -> int:
        """The sampler of the evaluation of ``method`` on ``task_id`` at ``iteration``."""
        return derive_seed(self._trained(), "eval", method, iteration, task_id)

    def adaptation_agent(self, session: int) -> int:
        """The agent of adaptation session ``session``. One agent per session serves every task:
        an adapter's draws (z, exploration) depend on its agent's seed and the task, so sessions
        are independent and the order of the tasks does not matter."""
        return derive_seed(self.cell, "agent", session)

    def adaptation_rollout(self, task_id: int, session: int) -> int:
        """The sampler of session ``session`` on ``task_id``."""
        return session_seed(self.cell, task_id, session)
