"""The layout of a results folder: cell identities, folder and file names, the CSV columns.

The one statement of where everything lives (docs/ARCHITECTURE.md, "Results store")::

    <root>/.last-run
    <root>/<profile>/.progress/<suite>.<method>.seed=<n>.json   .run.lock
    <root>/<profile>/<suite>/<method>/seed=<n>/
        config.json  manifest.json  train.csv (recipe owners)  adapt.csv  checkpoints/  DONE

The runner, the analysis, the CLI and the tools all name these places through this module, so
that a change of layout is made once. Nothing here writes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from benchmark.errors import UserError


class StoreError(UserError):
    """Results that cannot be used as asked (e.g. a cell computed with another config)."""


CONFIG = "config.json"
TRAIN_CSV = "train.csv"
ADAPT_CSV = "adapt.csv"
RESULT_FILES = (CONFIG, TRAIN_CSV, ADAPT_CSV)
DONE = "DONE"
MANIFEST = "manifest.json"
CHECKPOINTS = "checkpoints"
PROGRESS = ".progress"
"""The folder of progress files inside a profile folder (display and ``status``; not results)."""
RUN_LOCK = ".run.lock"
"""The advisory lock file of a profile folder, held by the ``run`` that writes into it."""
LAST_RUN = ".last-run"
"""The record, in a results root, of the profile last run into it."""

TRAIN_COLUMNS = ("iteration", "env_steps", "method", "task", "metric", "value")
ADAPT_COLUMNS = ("task", "label", "session", "trial", "env_steps", "metric", "value")
CSV_COLUMNS = {TRAIN_CSV: TRAIN_COLUMNS, ADAPT_CSV: ADAPT_COLUMNS}
ADAPT_METRICS = ("return", "success", "insertion_step", "peak_force")
"""The metrics of adapt.csv, one row each per trial."""
TEXT_COLUMNS = ("method", "label", "metric")
"""Columns that hold names, never empty; every other column holds numbers."""
MAY_BE_EMPTY: dict[tuple[str, ...], dict[str, str | None]] = {
    TRAIN_COLUMNS: {"task": None},
    ADAPT_COLUMNS: {"value": "insertion_step"},
}
"""Per CSV, the numeric columns that may be empty: for the rows of one metric only (a failed
trial's ``insertion_step``), or always (None: the ``task`` of a loss row)."""

SEED_PREFIX = "seed="
_SEED_FOLDER = re.compile(rf"^{SEED_PREFIX}(-?\d+)$")


@dataclass(frozen=True)
class CellId:
    """The identity of a cell in the grid."""

    suite: str
    method: str
    seed: int

    def __str__(self) -> str:
        return f"{self.suite}/{self.method}/{SEED_PREFIX}{self.seed}"

    @property
    def key(self) -> str:
        """A file-name-safe form of the identity."""
        return f"{self.suite}.{self.method}.{SEED_PREFIX}{self.seed}"


def cell_dir(profile_dir: Path, cell: CellId) -> Path:
    """The folder of ``cell`` under a profile's results folder."""
    return Path(profile_dir) / cell.suite / cell.method / f"{SEED_PREFIX}{cell.seed}"


def seed_of_folder(name: str) -> int | None:
    """The seed a ``seed=<n>`` folder name stands for, or None when it is no such name."""
    match = _SEED_FOLDER.match(name)
    return int(match.group(1)) if match else None


def place_of(folder: Path) -> CellId | None:
    """The cell whose place ``folder`` (``<suite>/<method>/seed=<n>``) is, or None if it is none."""
    folder = Path(folder)
    seed = seed_of_folder(folder.name)
    return None if seed is None else CellId(folder.parent.parent.name, folder.parent.name, seed)


def cell_folders(profile_dir: Path) -> list[tuple[CellId, Path]]:
    """Every cell folder under ``profile_dir``, finished or not, in a fixed (sorted) order."""
    found = []
    for suite_dir in sorted(p for p in Path(profile_dir).iterdir() if p.is_dir()):
        for method_dir in sorted(p for p in suite_dir.iterdir() if p.is_dir()):
            for seed_dir in sorted(p for p in method_dir.iterdir() if p.is_dir()):
                seed = seed_of_folder(seed_dir.name)
                if seed is not None:
                    found.append((CellId(suite_dir.name, method_dir.name, seed), seed_dir))
    return found


def is_profile_dir(path: Path) -> bool:
    """Whether ``path`` is a profile folder: one that holds a suite's folder (``results/default/sim``)."""
    from tasks import suites

    return any((Path(path) / suite).is_dir() for suite in suites.names())


def checkpoint_path(folder: Path, iteration: int) -> Path:
    """The checkpoint file of ``iteration`` in a cell folder."""
    return Path(folder) / CHECKPOINTS / f"iter_{iteration:06d}.pt"


def checkpoint_iterations(folder: Path) -> list[int]:
    """Iterations of the checkpoints on disk, newest first."""
    found = []
    for path in (Path(folder) / CHECKPOINTS).glob("iter_*.pt"):
        try:
            found.append(int(path.stem.removeprefix("iter_")))
        except ValueError:
            continue
    return sorted(found, reverse=True)


def latest_checkpoint_iteration(folder: Path) -> int | None:
    """The iteration of the newest checkpoint on disk, or None when there is none."""
    iterations = checkpoint_iterations(folder)
    return iterations[0] if iterations else None


def progress_path(profile_dir: Path, cell: CellId) -> Path:
    """The progress file of ``cell`` in a profile folder."""
    return Path(profile_dir) / PROGRESS / f"{cell.key}.json"
