"""What the tools that re-run a finished run's cells share: finding them, checked before any work,
and loading one of them as its sessions ran.

``tools.latent_readings`` and ``tools.trial_information`` both take a results path, a suite, some
methods and seeds; both must refuse a path that holds no profile, or lacks one of those cells, with
one line naming what is missing, before they load a model; both then re-run a cell's sessions from
what :func:`rerun` reads (its recorded config, its suite's test split, its recipe's trained state and
its seeds).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class CellsMissing(ValueError):
    """The results path holds no profile, or not every cell a tool was asked to re-run."""


def profile_with_cells(path: Path, suite: str, methods: Sequence[str], seeds: Sequence[int]) -> Path:
    """The profile folder at or below ``path`` that holds a ``suite`` cell for every method and seed."""
    from benchmark.store import CellId, StoreError, cell_dir, find_profile_dir

    try:
        profile_dir = find_profile_dir(path)
    except StoreError as err:
        raise CellsMissing(str(err)) from None
    missing = [
        f"{m} seed {s}"
        for m in methods
        for s in seeds
        if not cell_dir(profile_dir, CellId(suite, m, s)).is_dir()
    ]
    if missing:
        raise CellsMissing(f"no cell of {suite} for {', '.join(missing)} under {profile_dir}")
    return profile_dir


@dataclass(frozen=True)
class Rerun:
    """One finished cell, as its adaptation sessions ran: what a tool needs to run them again."""

    config: dict
    """The cell's config.json."""
    suite: Any
    """The suite's test split at the cell's task seed (``tasks.suites.Suite``)."""
    state: dict | None
    """The trained state of the cell's recipe (None when ``trained`` is False)."""
    seeds: Any
    """The cell's seeds (``benchmark.runner.seeds.CellSeeds``)."""


def rerun(
    profile_dir: Path, suite_name: str, method: str, seed: int, tool: str, trained: bool = True
) -> Rerun:
    """Cell (``suite_name``, ``method``, ``seed``) of ``profile_dir``: its config, suite, seeds and, when
    ``trained``, its recipe's trained state at the run's last iteration (a one-line StoreError naming
    ``tool`` when the checkpoint is missing)."""
    from agents import registry
    from benchmark.runner.seeds import CellSeeds
    from benchmark.store import CellId, cell_dir, load_trained_state, read_config
    from tasks import suites

    config = read_config(cell_dir(profile_dir, CellId(suite_name, method, seed)))
    suite = suites.load(suite_name, "test", int(config["run"]["task_seed"]))
    state = None
    if trained:
        owner = CellId(suite_name, registry.recipe_of(method), seed)
        state = load_trained_state(profile_dir, owner, int(config["run"]["iterations"]), tool)
    return Rerun(config, suite, state, CellSeeds.of(seed, suite_name, method, config.get("recipe")))
