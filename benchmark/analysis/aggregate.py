"""From tidy frames to score matrices and aggregate curves with their intervals.

The unit the bootstrap resamples is the *trained model*: one seed of a method. The sessions of a
seed adapt the same model, so they are not independent draws of what the method would score if
trained again: a row of a score matrix is one seed, its cell the mean over that seed's sessions
(and trials, where several are pooled) on the task. Resampling seeds (within each task as the
stratum) makes an interval as wide as the seeds disagree, however well the sessions of one seed
agree. A seed is scored by its mean over the tasks (a test task of ``sim``, a peg of ``pegs14``),
and an interval is the t-interval of the seed scores (``benchmark.analysis.stats`` says why). For
meta-training the unit is the seed as well. Every aggregate here says how many seeds, sessions and
tasks it pooled.

Methods of one recipe share their trained model: seed n of MRPL, MRPL-NoDemo and MRPL-DemoAim is
one model evaluated three ways (``agents.registry.recipe_of``), on ``sim`` and on the pegs alike
(the pegs cells load the ``sim`` model of their seed). Their difference is taken per seed and its
interval is paired (``compare``). Methods of different recipes are different trained models (each
cell's seed derives from the suite, the method and the seed), so seed 0 of MRPL and seed 0 of PEARL
share nothing: their difference is Welch's, each method's seeds on their own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from agents import registry
from benchmark.analysis import grouped, stats
from benchmark.analysis.methods import demonstrations_used, sort_methods

ADAPT_RUN = ("seed",)
"""The unit of adaptation results: a seed (its sessions averaged into one row)."""
TRAIN_RUN = ("seed",)
STATISTICS = {"mean": stats.mean, "iqm": stats.iqm}
RATES = ("success", "eval_success")
"""Metrics that are rates: their intervals are clipped to [0, 1]."""


def interval_of(statistic: str, values: np.ndarray, metric: str) -> stats.Interval:
    """The mean's t-interval over seed scores, or the IQM's seed-bootstrap t-interval."""
    bounds = (0.0, 1.0) if metric in RATES else None
    if statistic == "mean":
        return stats.mean_interval(values, bounds=bounds)
    return stats.bootstrap_interval(STATISTICS[statistic], values, bounds=bounds)


def shares_model(x: str, y: str) -> bool:
    """Whether seed n of ``x`` and of ``y`` is one trained model (same recipe, and a recipe that trains)."""
    names = set(registry.names())
    if x not in names or y not in names:
        return False
    return (
        registry.info(x).trains and registry.info(y).trains and registry.recipe_of(x) == registry.recipe_of(y)
    )


def compare(x: Matrix, y: Matrix, method_x: str, method_y: str, metric: str = "") -> stats.Interval:
    """Mean seed score of ``x`` minus ``y``'s on the tasks both cover: per seed and paired where the
    two methods share their trained models (on the seeds both have), Welch's t otherwise."""
    common = [t for t in x.tasks if t in set(y.tasks)]
    if not common:
        raise ValueError("the two methods share no tasks")
    a = x.values[:, [x.tasks.index(t) for t in common]]
    b = y.values[:, [y.tasks.index(t) for t in common]]
    bounds = (-1.0, 1.0) if metric in RATES else None
    if shares_model(method_x, method_y):
        seeds = [r for r in x.runs if r in set(y.runs)]
        a = a[[x.runs.index(r) for r in seeds]]
        b = b[[y.runs.index(r) for r in seeds]]
        return stats.difference_interval(a, b, paired=True, bounds=bounds)
    return stats.difference_interval(a, b, paired=False, bounds=bounds)


@dataclass(frozen=True)
class Matrix:
    """A ``(runs, tasks)`` score matrix with the identity of its rows and columns."""

    values: np.ndarray
    runs: list[tuple]
    tasks: list
    n_seeds: int
    n_sessions: int | None = None
    """Sessions per seed averaged into each row (the most any seed has; None for meta-training)."""


def score_matrix(
    frame: pd.DataFrame, value: str, run: tuple[str, ...] = ADAPT_RUN, task: str = "task"
) -> Matrix:
    """Rows ``run`` (seeds), columns ``task``, cells the mean of ``value`` over the rest (NaN skipped).

    The rest are a seed's sessions and trials on the task: averaged, never rows of their own.

    Every run must cover every task (a finished cell always does); a gap means the store mixes
    cells of different task lists, which no aggregate could pool honestly.
    """
    if frame.empty:
        raise ValueError(f"no rows to build a score matrix of {value!r}")
    return _matrices(frame, value, run, task, [np.arange(len(frame))])[0]


def score_matrices(
    frame: pd.DataFrame, value: str, by: str, run: tuple[str, ...] = ADAPT_RUN, task: str = "task"
) -> list[tuple[object, Matrix]]:
    """``(key, score_matrix(rows of key))`` for each key of column ``by`` in sorted order (as a sorted
    group-by lists them, rows of a missing key left out), with the same bits, in one pass: the key
    columns are coded once and every group's means are summed in one ``grouped.group_means``."""
    if frame.empty:
        return []
    codes, keys = grouped.key_codes(frame[by])
    order = np.argsort(codes, kind="stable")
    counts = np.bincount(codes[codes >= 0], minlength=len(keys))
    starts = np.concatenate(([0], np.cumsum(counts)))[:-1] + int((codes < 0).sum())
    groups = [order[start : start + count] for start, count in zip(starts, counts, strict=True)]
    return list(zip(keys, _matrices(frame, value, run, task, groups), strict=True))


def _subset_codes(coded: tuple[np.ndarray, list], rows: np.ndarray) -> tuple[np.ndarray, list]:
    """``grouped.key_codes`` of the column's rows ``rows``, from the codes of the whole column."""
    codes, keys = coded
    sub = codes[rows]
    used = np.unique(sub[sub >= 0])
    positions = np.full(len(keys) + 1, -1, dtype=np.intp)
    positions[used] = np.arange(len(used))
    return positions[sub], [keys[i] for i in used]


def _matrices(
    frame: pd.DataFrame, value: str, run: tuple[str, ...], task: str, groups: list[np.ndarray]
) -> list[Matrix]:
    """``score_matrix`` of each group of rows (positions in ``frame``, ascending, none empty)."""
    run_coded = [grouped.key_codes(frame[column]) for column in run]
    task_coded = grouped.key_codes(frame[task])
    with_sessions = "session" in frame and "session" not in run
    session_coded = grouped.key_codes(frame["session"]) if with_sessions else None
    values_all = frame[value].to_numpy()
    shapes, parts, offset = [], [], 0
    for rows in groups:
        run_keys = [_subset_codes(coded, rows) for coded in run_coded]
        task_codes, tasks = _subset_codes(task_coded, rows)
        run_sizes = [len(keys) for _, keys in run_keys]
        run_codes = grouped.joint_codes([codes for codes, _ in run_keys], run_sizes)
        cell_codes = grouped.joint_codes([run_codes, task_codes], [int(np.prod(run_sizes)), len(tasks)])
        present_runs = np.unique(run_codes[cell_codes >= 0])
        runs = [tuple(_unravel(code, run_keys)) for code in present_runs]
        cells = len(present_runs) * len(tasks)
        row_of = np.searchsorted(present_runs, run_codes)
        cell_codes = np.where(cell_codes >= 0, row_of * len(tasks) + task_codes, -1)
        rows_per_cell = np.bincount(cell_codes[cell_codes >= 0], minlength=cells)
        if (rows_per_cell == 0).any():
            first = int(np.flatnonzero(rows_per_cell == 0)[0])
            raise ValueError(
                f"unbalanced results: run {runs[first // len(tasks)]} has no rows for task "
                f"{tasks[first % len(tasks)]!r} ({value})"
            )
        seeds = {r[0] for r in runs}
        sessions = None
        if session_coded is not None:
            session_codes, session_keys = _subset_codes(session_coded, rows)
            pairs = grouped.joint_codes(
                [run_codes, session_codes], [int(np.prod(run_sizes)), len(session_keys)]
            )
            distinct = np.unique(pairs[pairs >= 0]) // max(len(session_keys), 1)
            sessions = int(np.bincount(np.unique(distinct, return_inverse=True)[1]).max(initial=0))
        shapes.append((runs, tasks, len(seeds), sessions, offset, cells))
        parts.append((rows, np.where(cell_codes >= 0, cell_codes + offset, -1)))
        offset += cells
    rows = np.concatenate([r for r, _ in parts])
    means = grouped.group_means(values_all[rows], np.concatenate([c for _, c in parts]), offset)
    return [
        Matrix(means[start : start + cells].reshape(len(runs), len(tasks)), runs, tasks, n_seeds, sessions)
        for runs, tasks, n_seeds, sessions, start, cells in shapes
    ]


def _unravel(code: int, keys: list[tuple[np.ndarray, list]]) -> list:
    """The key values of joint run code ``code`` (``grouped.joint_codes`` of ``keys``' codes)."""
    out = []
    for _, values in reversed(keys):
        code, index = divmod(int(code), len(values))
        out.append(values[index])
    return out[::-1]


def pooled(frame: pd.DataFrame, methods: list[str]) -> str:
    """What an interval pooled, for captions: seeds (each the mean of its sessions) x tasks per method."""
    parts = set()
    for method in methods:
        rows = frame[frame["method"] == method]
        if rows.empty:
            continue
        sessions = int(rows.groupby("seed")["session"].nunique().max()) if "session" in rows else None
        parts.add((int(rows["seed"].nunique()), sessions, int(rows["task"].nunique())))
    if not parts:
        return "no finished cells"
    return "; ".join(
        " x ".join(
            [_plural(s, "seed") + (f" ({_plural(e, 'session')} each, averaged)" if e is not None else "")]
            + [_plural(t, "task")]
        )
        for s, e, t in sorted(parts, key=lambda p: (p[0], p[1] or 0, p[2]))
    )


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


def adaptation_curves(
    trials: pd.DataFrame,
    suite: str,
    methods: list[str] | None = None,
    metric: str = "return",
    shift: bool = True,
    statistics: tuple[str, ...] = ("mean", "iqm"),
) -> pd.DataFrame:
    """Per method and trial: mean and IQM of ``metric`` with 95 % CIs (units = seeds, sessions averaged;
    the mean's a t-interval over seed scores, the IQM's a seed-bootstrap t-interval).

    ``x`` is the trial index, plus the demonstrations the method used when ``shift`` (Fig. 3b:
    every curve is plotted against the episodes of task data it has seen).
    """
    rows = trials[trials["suite"] == suite]
    present = sort_methods(rows["method"].unique())
    chosen = [m for m in (methods or present) if m in present]
    out = []
    for method in chosen:
        own = rows[rows["method"] == method]
        offset = demonstrations_used(method) if shift else 0
        for trial, matrix in score_matrices(own, metric, "trial"):
            for name in statistics:
                interval = interval_of(name, matrix.values, metric)
                out.append(_row(method, interval, matrix, name, trial=int(trial), x=int(trial) + offset))
    return pd.DataFrame(out, columns=_CURVE_COLUMNS + ["trial", "x"])


def training_curves(
    train: pd.DataFrame, suite: str, methods: list[str], metric: str = "eval_return"
) -> pd.DataFrame:
    """Per method and evaluation point: mean and IQM of ``metric`` on the test tasks (units = seeds)."""
    rows = train[(train["suite"] == suite) & (train["metric"] == metric) & train["task"].notna()]
    out = []
    for method in [m for m in methods if m in set(rows["method"])]:
        own = rows[rows["method"] == method]
        for iteration, at_point in own.groupby("iteration", sort=True):
            matrix = score_matrix(at_point, "value", run=TRAIN_RUN)
            steps = float(at_point["env_steps"].mean())
            for name in STATISTICS:
                interval = interval_of(name, matrix.values, metric)
                out.append(_row(method, interval, matrix, name, iteration=int(iteration), x=steps))
    return pd.DataFrame(out, columns=_CURVE_COLUMNS + ["iteration", "x"])


_CURVE_COLUMNS = ["method", "statistic", "point", "low", "high", "n_seeds", "n_sessions", "n_tasks"]


def _row(method: str, interval: stats.Interval, matrix: Matrix, statistic: str, **where) -> dict:
    return {
        "method": method,
        "statistic": statistic,
        "point": interval.point,
        "low": interval.low,
        "high": interval.high,
        "n_seeds": matrix.n_seeds,
        "n_sessions": matrix.n_sessions,
        "n_tasks": interval.n_tasks,
        **where,
    }
