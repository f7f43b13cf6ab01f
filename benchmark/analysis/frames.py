"""Tidy pandas frames from the results store (read only; see docs/ARCHITECTURE.md, "Results store").

The analysis never trusts a folder that the runner has not closed: only cells with a ``DONE`` marker
are read; the others are reported (a warning naming each folder) and skipped, so a figure drawn
while a run is still going shows what is finished and says what is not. A damaged CSV in a finished
cell is an error naming the file, because silently dropping it would bias every aggregate.

A cell is labelled by its suite folder, with one exception: a ``pegs14`` cell whose config.json
records no ``grasp`` was made before ``pegs14``'s grasp error followed the board's clearance, with
the +-1 mm / +-1 deg grasp that ``pegs14-loosegrasp`` now draws, so it is read as a
``pegs14-loosegrasp`` cell (``LEGACY_READINGS``; the shipped reference logs predate the record).

Every cell also ran one reading of the reward (config.json's ``"reward"``): ``estimated`` (the
paper's text: r = -||s||, from the state the robot observes) or ``true-distance`` (the authors'
code: the exact distance to the true hole). A cell whose config.json records none was made before
the readings existed and ran ``true-distance`` (``LEGACY_REWARD``: the shipped ``results/long`` cells);
``reward_caption`` says which reading the cells of the suites a figure or table shows ran.

Every cell also ran one reading of the episode's end (config.json's ``"episode_end"``,
``tasks.episode.EPISODE_ENDS``): ``terminal`` (an episode ends at its first success) or
``fixed-horizon`` (the authors' code: every episode runs 50 steps, success is the last step's). A
cell whose config.json records none was made before the readings existed, when every episode ended
at its first success (``LEGACY_EPISODE_END``); ``reward_caption`` names the episode end too.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis import logcache
from benchmark.store import (
    ADAPT_COLUMNS,
    ADAPT_CSV,
    ADAPT_METRICS,
    DONE,
    TEXT_COLUMNS,
    TRAIN_COLUMNS,
    TRAIN_CSV,
    CellId,
    CsvProblem,
    cell_folders,
    find_profile_dir,
    read_config,
    read_rows,
)


class _LegacyReadings(Mapping):
    """The paper's pegs (the suite tagged ``PAPER_PEGS``) -> their reading whose grasp is the loose
    one (``tasks.suites.GRASP_LOOSE``): what a cell of the pegs that records no grasp ran. Read from
    the suite registry when first asked (importing the analysis imports no simulator)."""

    def _readings(self) -> dict[str, str]:
        from benchmark.analysis import suite_roles
        from tasks import suites

        pegs = suite_roles.paper_pegs()
        loose = [r for r in suite_roles.peg_readings() if suites.SUITES[r].grasp == suites.GRASP_LOOSE]
        return {pegs: loose[0]} if loose and loose[0] != pegs else {}

    def __getitem__(self, suite: str) -> str:
        return self._readings()[suite]

    def __iter__(self) -> Iterator[str]:
        return iter(self._readings())

    def __len__(self) -> int:
        return len(self._readings())


LEGACY_READINGS: Mapping[str, str] = _LegacyReadings()
"""A cell of the key suite whose config.json records no ``grasp`` ran the value's grasp reading."""


REWARD_READINGS = {
    "estimated": "r = -||s||, the estimated distance (the paper's text)",
    "true-distance": "r = minus the exact distance to the true hole (the authors' code)",
}
"""The readings of the reward a cell may record, with what each hands the learner."""
LEGACY_REWARD = "true-distance"
"""The reward reading of a cell whose config.json records none (made before the readings existed)."""


def reward_of(config: dict) -> str:
    """The reward reading a cell's config.json records, ``LEGACY_REWARD`` when it records none."""
    return str(config.get("reward", LEGACY_REWARD))


EPISODE_ENDS = {
    "terminal": "an episode ends at its first success",
    "fixed-horizon": "every episode runs its 50 steps, success read at the last (the authors' code)",
}
"""The readings of the episode's end a cell may record, with what each means for a trial."""
LEGACY_EPISODE_END = "terminal"
"""The episode-end reading of a cell whose config.json records none (made before the readings existed)."""


def episode_end_of(config: dict) -> str:
    """The episode-end reading a cell's config.json records, ``LEGACY_EPISODE_END`` when it records none."""
    return str(config.get("episode_end", LEGACY_EPISODE_END))


class IncompleteCellWarning(UserWarning):
    """A cell folder without its ``DONE`` marker (still running, crashed or killed): skipped."""


@dataclass(frozen=True)
class Cell:
    """One finished cell of the store."""

    suite: str
    method: str
    seed: int
    path: Path
    reward: str = LEGACY_REWARD
    """The reward reading the cell ran (``reward_of`` its config.json)."""
    reward_recorded: bool = False
    """Whether config.json records it (False: a cell made before the readings, read as ``LEGACY_REWARD``)."""
    episode_end: str = LEGACY_EPISODE_END
    """The episode-end reading the cell ran (``episode_end_of`` its config.json)."""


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

    def profile_seeds(self) -> int:
        """How many seeds the profile names (its TOML's ``run.seeds``), or, for a profile folder named
        after no known profile, the most seeds any (suite, method) of these results holds."""
        held = max((len(self.seeds(c.suite, c.method)) for c in self.cells), default=0)
        try:
            from benchmark.config import load_profile

            return max(held, len(load_profile(self.profile).run.seeds))
        except Exception:  # noqa: BLE001 - a profile folder named after no shipped profile
            return held

    def rewards(self, suites=None) -> dict[str, list[Cell]]:
        """The reward readings of the cells of ``suites`` (all when None), each with its cells."""
        out: dict[str, list[Cell]] = {}
        for cell in self.cells:
            if suites is None or cell.suite in suites:
                out.setdefault(cell.reward, []).append(cell)
        return dict(sorted(out.items()))

    def reward_caption(self, suites=None) -> str:
        """'Reward: true-distance (...). Episode end: ...', for a caption: the reward reading the cells of
        ``suites`` ran, with a count per reading when they differ and a note when a cell predates the
        record, then their episode-end reading (``episode_end_caption``): every caption that names
        the reward names the episode end."""
        readings = self.rewards(suites)
        if not readings:
            return "Reward: no finished cells."
        legacy = sum(not c.reward_recorded for cells in readings.values() for c in cells)
        note = (
            f" ({legacy} cell(s) record none: made before the readings existed, read as {LEGACY_REWARD})"
            if legacy
            else ""
        )
        ends = self.episode_end_caption(suites)
        if len(readings) == 1:
            (reading,) = readings
            return f"Reward: {reading}, {REWARD_READINGS.get(reading, 'an unknown reading')}{note}. {ends}"
        parts = ", ".join(f"{r} ({len(c)} cells)" for r, c in readings.items())
        return f"Rewards MIXED: {parts}{note}. {ends}"

    def episode_ends(self, suites=None) -> dict[str, list[Cell]]:
        """The episode-end readings of the cells of ``suites`` (all when None), each with its cells."""
        out: dict[str, list[Cell]] = {}
        for cell in self.cells:
            if suites is None or cell.suite in suites:
                out.setdefault(cell.episode_end, []).append(cell)
        return dict(sorted(out.items()))

    def episode_end_caption(self, suites=None) -> str:
        """'Episode end: terminal (...).', for a caption: the reading the cells of ``suites`` ran, with a
        count per reading when they differ ('' when no cell is finished: the reward says so)."""
        ends = self.episode_ends(suites)
        if not ends:
            return ""
        if len(ends) == 1:
            (end,) = ends
            return f"Episode end: {end}, {EPISODE_ENDS.get(end, 'an unknown reading')}."
        parts = ", ".join(f"{e} ({len(c)} cells)" for e, c in ends.items())
        return f"Episode ends MIXED: {parts}."


def scan_cells(profile_dir: Path) -> tuple[list[Cell], list[Path]]:
    """Finished cells and unfinished cell folders under ``profile_dir``, in a fixed (sorted) order."""
    cells: list[Cell] = []
    incomplete: list[Path] = []
    for cell, folder in cell_folders(profile_dir):
        if (folder / DONE).is_file():
            cells.append(Cell(cell.suite, cell.method, cell.seed, folder))
        else:
            incomplete.append(folder)
    cells = [_reading(_reward(c)) for c in cells]
    identities = [(c.suite, c.method, c.seed) for c in cells]
    for cell in cells:
        if (
            identities.count((cell.suite, cell.method, cell.seed)) > 1
            and cell.path.parent.parent.name != cell.suite
        ):
            raise ValueError(
                f"{cell.path} records no grasp reading (read as {cell.suite}), but "
                f"{CellId(cell.suite, cell.method, cell.seed)} exists too: move or remove one of them"
            )
    cells.sort(key=lambda c: (c.suite, c.method, c.seed))
    return cells, incomplete


def _reward(cell: Cell) -> Cell:
    """``cell`` with the reward and episode-end readings its config.json records (the legacy ones when
    none)."""
    config = read_config(cell.path)
    return dataclasses.replace(
        cell,
        reward=reward_of(config),
        reward_recorded="reward" in config,
        episode_end=episode_end_of(config),
    )


def _reading(cell: Cell) -> Cell:
    """``cell`` under the suite whose grasp reading it ran (see ``LEGACY_READINGS``)."""
    if cell.suite not in LEGACY_READINGS:
        return cell
    if "grasp" in read_config(cell.path):
        return cell
    return dataclasses.replace(cell, suite=LEGACY_READINGS[cell.suite])


def read_csv_checked(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """Read one metrics CSV, raising a one-line ValueError naming the file when it is damaged.

    The store's validator (``benchmark.store.validate``) checks it, NaN counting as missing here
    since it would silently bias every aggregate; then each numeric column is converted, its
    allowed empty fields (``insertion_step`` of a failed trial, the ``task`` of a loss row) as NaN.
    The frame is built column by column, each numeric one converted from a plain array of its
    fields: the same values and types as converting the columns of a frame of text, without
    pandas' element-by-element walk over a text column (most of a first run's reading).
    """
    try:
        rows = read_rows(path, columns, nan_is_missing=True)
    except CsvProblem as problem:
        raise ValueError(f"corrupt results file {path}: {problem}") from None
    fields = list(zip(*rows, strict=True)) if rows else [()] * len(columns)
    data = {}
    for column, values in zip(columns, fields, strict=True):
        if column in TEXT_COLUMNS:
            data[column] = pd.Series(list(values), dtype=str)
        else:
            array = np.array(values, dtype=object)
            array[array == ""] = np.nan
            data[column] = pd.to_numeric(array, errors="coerce")
    return pd.DataFrame(data, columns=list(columns))


def _read_cell(cell: Cell) -> tuple[pd.DataFrame | None, pd.DataFrame]:
    adapt_path = cell.path / ADAPT_CSV
    if not adapt_path.is_file():
        raise ValueError(f"corrupt results cell {cell.path}: {DONE} but no {ADAPT_CSV}")
    adapt = read_csv_checked(adapt_path, ADAPT_COLUMNS)
    unknown = sorted(set(adapt["metric"]) - set(ADAPT_METRICS))
    if unknown:
        raise ValueError(f"corrupt results file {adapt_path}: unknown metrics {unknown}")
    adapt.insert(0, "seed", cell.seed)
    adapt.insert(0, "method", cell.method)
    adapt.insert(0, "suite", cell.suite)
    train = None
    train_path = cell.path / TRAIN_CSV
    if train_path.is_file():
        train = read_csv_checked(train_path, TRAIN_COLUMNS)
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
    train, adapt, trials = read_frames(cells)
    relabelled = [c.path for c in cells if c.path.parent.parent.name != c.suite]
    return Results(profile_dir, profile_dir.name, cells, incomplete, train, adapt, trials, relabelled)


def read_frames(cells: list[Cell]) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """The ``train``, ``adapt`` and ``trials`` frames of ``cells``: from the cache when these very
    logs were read before (``logcache``), else read and checked here, and then cached."""
    names = known_names()
    entry = logcache.key(cells, names) if cells else None
    cached = logcache.read(entry) if entry else None
    if cached is not None:
        return cached["train"], cached["adapt"], cached["trials"]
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
    train, adapt = as_categories(names, train, adapt)
    trials = pivot_trials(adapt)
    if entry and not (train.empty or adapt.empty):
        logcache.write(entry, {"train": train, "adapt": adapt, "trials": trials})
    return train, adapt, trials


NAME_COLUMNS = ("suite", "method", "cell_method", *TEXT_COLUMNS)
"""Columns of names, held as categories: selecting and grouping by a name then compares small
integer codes instead of half a million strings."""


def known_names() -> list[str]:
    """Every registered method's and every suite's name: categories of every name column, held or
    not, so that a reading that relabels rows (``claims.readings``) may write any of them."""
    from agents import registry
    from tasks import suites

    return sorted({*registry.names(), *suites.names()})


def as_categories(known: list[str], *frames: pd.DataFrame) -> tuple[pd.DataFrame, ...]:
    """``frames`` with every one of their ``NAME_COLUMNS`` of one categorical type, whose categories
    are the ``known`` names and every name any of the frames holds, sorted: one type, so that two
    name columns compare with each other (``train.method == train.cell_method``) as strings do, and
    sorted, so that a sort or a group by names keeps the order of the strings."""
    names = set(known)
    for frame in frames:
        for column in NAME_COLUMNS:
            if column in frame.columns:
                names.update(frame[column].unique())
    dtype = pd.CategoricalDtype(sorted(names))
    for frame in frames:
        for column in NAME_COLUMNS:
            if column in frame.columns:
                frame[column] = frame[column].astype(dtype)
    return frames


def pivot_trials(adapt: pd.DataFrame) -> pd.DataFrame:
    """One row per (suite, method, seed, task, session, trial) with a column per metric."""
    keys = ["suite", "method", "seed", "task", "label", "session", "trial"]
    if adapt.empty:
        return pd.DataFrame(columns=[*keys, "env_steps", *ADAPT_METRICS])
    duplicated = adapt.duplicated([*keys, "metric"])
    if duplicated.any():
        row = adapt[duplicated].iloc[0]
        raise ValueError(
            f"corrupt results: {CellId(row['suite'], row['method'], row['seed'])} has two {row['metric']!r} "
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
