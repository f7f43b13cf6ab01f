"""Tidy pandas frames from the results store (read only; see docs/ARCHITECTURE.md, "Results store").

The analysis never trusts a folder that the runner has not closed: only cells with a ``DONE`` marker
are read; the others are reported (a warning naming each folder) and skipped, so a figure drawn
while a run is still going shows what is finished and says what is not. A damaged CSV in a finished
cell is an error naming the file, because silently dropping it would bias every aggregate.

A cell is labelled by its suite folder, with one exception: a ``pegs14`` cell whose config.json
records no ``grasp`` was made before ``pegs14``'s grasp error followed the board's clearance, with
the +-1 mm / +-1 deg grasp that ``pegs14-loosegrasp`` now draws, so it is read as a
``pegs14-loosegrasp`` cell (``LEGACY_READINGS``; the shipped reference logs predate the record).
"""

from __future__ import annotations

import csv
import io
import json
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis.methods import SUITES

TRAIN_COLUMNS = ("iteration", "env_steps", "method", "task", "metric", "value")
ADAPT_COLUMNS = ("task", "label", "session", "trial", "env_steps", "metric", "value")
ADAPT_METRICS = ("return", "success", "insertion_step", "peak_force")
_SEED_DIR = re.compile(r"^seed=(-?\d+)$")
LEGACY_READINGS = {"pegs14": "pegs14-loosegrasp"}
"""A cell of the key suite whose config.json records no ``grasp`` ran the value's grasp reading."""


class IncompleteCellWarning(UserWarning):
    """A cell folder without its ``DONE`` marker (still running, crashed or killed): skipped."""


@dataclass(frozen=True)
class Cell:
    """One finished cell of the store."""

    suite: str
    method: str
    seed: int
    path: Path


@dataclass
class Results:
    """Everything the figures, tables and claims read, as tidy frames.

    ``train``: long rows of every ``train.csv`` with ``suite``, ``seed`` and ``cell_method`` (the
    recipe owner whose cell wrote it; the ``method`` column is the evaluated protocol) added.
    ``adapt``: long rows of every ``adapt.csv`` with ``suite``, ``method`` and ``seed`` added.
    ``trials``: ``adapt`` pivoted to one row per trial with one column per metric.
    """

    root: Path
    profile: str
    cells: list[Cell]
    incomplete: list[Path]
    train: pd.DataFrame
    adapt: pd.DataFrame
    trials: pd.DataFrame = field(repr=False)
    relabelled: list[Path] = field(default_factory=list)
    """Cell folders read under another suite than their folder's (``LEGACY_READINGS``)."""

    def methods(self, suite: str) -> list[str]:
        """Methods with adaptation rows on ``suite``."""
        return sorted(self.adapt.loc[self.adapt["suite"] == suite, "method"].unique())

    def seeds(self, suite: str, method: str) -> list[int]:
        return sorted({c.seed for c in self.cells if c.suite == suite and c.method == method})


def find_profile_dir(results_dir: Path, profile: str | None = None) -> Path:
    """The profile folder to read: ``results_dir`` itself, or the one profile folder below it.

    A profile folder holds ``sim/`` or ``pegs14/`` (``results/default``). Below a folder that is
    none, profile folders are looked for one and two levels down, so ``results/`` finds both
    ``results/smoke`` and ``results/reference/default``. When there are several, ``profile`` picks
    one by relative path (``reference/default``) or by name (``default``, if only one has it);
    otherwise that is an error listing them.
    """
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise ValueError(f"results folder {results_dir} does not exist or is not a folder")
    if _is_profile_dir(results_dir):
        if profile is None or results_dir.name == profile:
            return results_dir
        raise ValueError(f"{results_dir} is the profile folder {results_dir.name!r}, not {profile!r}")
    found = sorted(
        p for p in [*results_dir.glob("*"), *results_dir.glob("*/*")] if p.is_dir() and _is_profile_dir(p)
    )
    names = ", ".join(p.relative_to(results_dir).as_posix() for p in found) or "none"
    if profile is not None:
        chosen = [p for p in found if p.relative_to(results_dir).as_posix() == profile.strip("/")]
        chosen = chosen or [p for p in found if p.name == profile]
        if not chosen:
            raise ValueError(f"no profile folder {profile!r} in {results_dir} (found: {names})")
        if len(chosen) > 1:
            raise ValueError(f"profile {profile!r} is ambiguous in {results_dir} ({names}); give its path")
        return chosen[0]
    if not found:
        raise ValueError(
            f"no results in {results_dir}: expected <profile>/<suite>/<method>/seed=<n>/ folders"
        )
    if len(found) > 1:
        raise ValueError(f"{results_dir} holds several profiles ({names}); name one (--profile)")
    return found[0]


def _is_profile_dir(path: Path) -> bool:
    return any((path / suite).is_dir() for suite in SUITES)


def scan_cells(profile_dir: Path) -> tuple[list[Cell], list[Path]]:
    """Finished cells and unfinished cell folders under ``profile_dir``, in a fixed (sorted) order."""
    cells: list[Cell] = []
    incomplete: list[Path] = []
    for suite_dir in sorted(p for p in profile_dir.iterdir() if p.is_dir()):
        for method_dir in sorted(p for p in suite_dir.iterdir() if p.is_dir()):
            for seed_dir in sorted(p for p in method_dir.iterdir() if p.is_dir()):
                match = _SEED_DIR.match(seed_dir.name)
                if match is None:
                    continue
                if (seed_dir / "DONE").is_file():
                    cells.append(Cell(suite_dir.name, method_dir.name, int(match.group(1)), seed_dir))
                else:
                    incomplete.append(seed_dir)
    cells = [_reading(c) for c in cells]
    identities = [(c.suite, c.method, c.seed) for c in cells]
    for cell in cells:
        if (
            identities.count((cell.suite, cell.method, cell.seed)) > 1
            and cell.path.parent.parent.name != cell.suite
        ):
            raise ValueError(
                f"{cell.path} records no grasp reading (read as {cell.suite}), but "
                f"{cell.suite}/{cell.method}/seed={cell.seed} exists too: move or remove one of them"
            )
    cells.sort(key=lambda c: (c.suite, c.method, c.seed))
    return cells, incomplete


def _reading(cell: Cell) -> Cell:
    """``cell`` under the suite whose grasp reading it ran (see ``LEGACY_READINGS``)."""
    if cell.suite not in LEGACY_READINGS:
        return cell
    path = cell.path / "config.json"
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"corrupt results file {path}: unreadable ({error})") from None
    if not isinstance(config, dict):
        raise ValueError(f"corrupt results file {path}: not a JSON object")
    if "grasp" in config:
        return cell
    return Cell(LEGACY_READINGS[cell.suite], cell.method, cell.seed, cell.path)


def read_csv_checked(
    path: Path, columns: tuple[str, ...], may_be_empty: dict[str, str | None]
) -> pd.DataFrame:
    """Read one metrics CSV, raising a one-line ValueError naming the file when it is damaged.

    Every field is read as text and converted here, so a cut-off file, a short row, a stray
    string or an empty field is caught and named rather than turned into NaN. ``may_be_empty`` maps
    a numeric column to the metric for which it may be empty (``insertion_step`` of a failed trial),
    or to None when it may always be empty (the ``task`` of a loss row); the text columns
    ``method``, ``label`` and ``metric`` must never be empty.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"corrupt results file {path}: unreadable ({error})") from None
    if not text.endswith("\n"):  # the store ends every file with a newline: without it, cut off
        raise ValueError(f"corrupt results file {path}: truncated (empty or no final newline)")
    rows = list(csv.reader(io.StringIO(text)))
    if tuple(rows[0]) != columns:
        raise ValueError(f"corrupt results file {path}: columns {rows[0]}, expected {list(columns)}")
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise ValueError(
                f"corrupt results file {path}: line {number} has {len(row)} fields, expected {len(columns)}"
            )
    frame = pd.DataFrame(rows[1:], columns=list(columns), dtype=str)
    for column in columns:
        empty = frame[column] == ""
        if column in _TEXT_COLUMNS:
            bad = empty
        else:
            converted = pd.to_numeric(frame[column].where(~empty), errors="coerce")
            allowed = empty & _may_be_empty(frame, column, may_be_empty)
            bad = converted.isna() & ~allowed
            frame[column] = converted
        if bad.any():
            line = int(np.flatnonzero(bad.to_numpy())[0]) + 2
            raise ValueError(
                f"corrupt results file {path}: line {line} has a missing or non-numeric {column!r}"
            )
    return frame


_TEXT_COLUMNS = ("method", "label", "metric")


def _may_be_empty(frame: pd.DataFrame, column: str, may_be_empty: dict[str, str | None]) -> pd.Series:
    if column not in may_be_empty:
        return pd.Series(False, index=frame.index)
    metric = may_be_empty[column]
    if metric is None:
        return pd.Series(True, index=frame.index)
    return frame["metric"] == metric


def _read_cell(cell: Cell) -> tuple[pd.DataFrame | None, pd.DataFrame]:
    adapt_path = cell.path / "adapt.csv"
    if not adapt_path.is_file():
        raise ValueError(f"corrupt results cell {cell.path}: DONE but no adapt.csv")
    adapt = read_csv_checked(adapt_path, ADAPT_COLUMNS, {"value": "insertion_step"})
    unknown = sorted(set(adapt["metric"]) - set(ADAPT_METRICS))
    if unknown:
        raise ValueError(f"corrupt results file {adapt_path}: unknown metrics {unknown}")
    adapt.insert(0, "seed", cell.seed)
    adapt.insert(0, "method", cell.method)
    adapt.insert(0, "suite", cell.suite)
    train = None
    train_path = cell.path / "train.csv"
    if train_path.is_file():
        train = read_csv_checked(train_path, TRAIN_COLUMNS, {"task": None})
        train.insert(0, "seed", cell.seed)
        train.insert(0, "cell_method", cell.method)
        train.insert(0, "suite", cell.suite)
    return train, adapt


def load_results(results_dir: Path, profile: str | None = None) -> Results:
    """Read every finished cell of one profile into tidy frames (see ``find_profile_dir``)."""
    profile_dir = find_profile_dir(Path(results_dir), profile)
    cells, incomplete = scan_cells(profile_dir)
    for path in incomplete:
        warnings.warn(
            f"skipping unfinished cell {path} (no DONE marker)", IncompleteCellWarning, stacklevel=2
        )
    trains, adapts = [], []
    for cell in cells:
        train, adapt = _read_cell(cell)
        adapts.append(adapt)
        if train is not None:
            trains.append(train)
    train_cols = ["suite", "cell_method", "seed", *TRAIN_COLUMNS]
    adapt_cols = ["suite", "method", "seed", *ADAPT_COLUMNS]
    train = pd.concat(trains, ignore_index=True) if trains else pd.DataFrame(columns=train_cols)
    adapt = pd.concat(adapts, ignore_index=True) if adapts else pd.DataFrame(columns=adapt_cols)
    relabelled = [c.path for c in cells if c.path.parent.parent.name != c.suite]
    return Results(
        profile_dir, profile_dir.name, cells, incomplete, train, adapt, pivot_trials(adapt), relabelled
    )


def pivot_trials(adapt: pd.DataFrame) -> pd.DataFrame:
    """One row per (suite, method, seed, task, session, trial) with a column per metric."""
    keys = ["suite", "method", "seed", "task", "label", "session", "trial"]
    if adapt.empty:
        return pd.DataFrame(columns=[*keys, "env_steps", *ADAPT_METRICS])
    duplicated = adapt.duplicated([*keys, "metric"])
    if duplicated.any():
        row = adapt[duplicated].iloc[0]
        raise ValueError(
            f"corrupt results: {row['suite']}/{row['method']}/seed={row['seed']} has two {row['metric']!r} "
            f"rows for task {row['task']} session {row['session']} trial {row['trial']}"
        )
    wide = adapt.pivot(index=keys, columns="metric", values="value")
    steps = adapt.groupby(keys, sort=True)["env_steps"].max()
    wide = wide.join(steps).reset_index()
    for metric in ADAPT_METRICS:
        if metric not in wide.columns:
            wide[metric] = np.nan
    wide.columns.name = None
    return wide[[*keys, "env_steps", *ADAPT_METRICS]].sort_values(keys, ignore_index=True)


def eval_rows(results: Results, suite: str = "sim", metric: str = "eval_return") -> pd.DataFrame:
    """The periodic evaluation rows of meta-training (one per seed, protocol, task and iteration)."""
    train = results.train
    rows = train[(train["suite"] == suite) & (train["metric"] == metric) & train["task"].notna()]
    return rows.reset_index(drop=True)
