"""From tidy frames to score matrices and aggregate curves with their intervals.

The unit the bootstrap resamples is the *trained model*: one seed of a method. The sessions of a
seed adapt the same model, so they are not independent draws of what the method would score if
trained again: a row of a score matrix is one seed, its cell the mean over that seed's sessions
(and trials, where several are pooled) on the task. Resampling seeds (within each task as the
stratum) makes an interval as wide as the seeds disagree, however well the sessions of one seed
agree. A *task* is a stratum (a test task of ``sim``, a peg of ``pegs14``). For meta-training the
unit is the seed as well. Every aggregate here says how many seeds, sessions and tasks it pooled.

Two methods' seeds are different trained models (each cell's seed derives from the suite, the
method and the seed, ``benchmark.seeds.cell_seed``), so seed 0 of MRPL and seed 0 of PEARL share
nothing: a difference or P(X > Y) resamples each method's own seeds independently, never paired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from benchmark.analysis import stats
from benchmark.analysis.methods import demonstrations_used, sort_methods

ADAPT_RUN = ("seed",)
"""The unit of adaptation results: a seed (its sessions averaged into one row)."""
TRAIN_RUN = ("seed",)
STATISTICS = {"mean": stats.mean, "iqm": stats.iqm}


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
    keys = [*run, task]
    table = frame.groupby(keys, sort=True)[value].mean().unstack(task)
    present = frame.groupby(keys, sort=True).size().unstack(task)
    if present.isna().any().any():
        missing = present.isna().stack()
        first = missing[missing].index[0]
        raise ValueError(f"unbalanced results: run {first[:-1]} has no rows for task {first[-1]!r} ({value})")
    runs = [r if isinstance(r, tuple) else (r,) for r in table.index]
    seeds = {r[0] for r in runs}
    sessions = None
    if "session" in frame and "session" not in run:
        sessions = int(frame.groupby(list(run), sort=True)["session"].nunique().max())
    return Matrix(table.to_numpy(dtype=float), runs, list(table.columns), len(seeds), sessions)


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
    """Per method and trial: mean and IQM of ``metric`` with 95 % CIs (units = seeds, sessions averaged).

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
        for trial, at_trial in own.groupby("trial", sort=True):
            matrix = score_matrix(at_trial, metric)
            for name in statistics:
                statistic = STATISTICS[name]
                interval = stats.bootstrap_interval(statistic, matrix.values)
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
            for name, statistic in STATISTICS.items():
                interval = stats.bootstrap_interval(statistic, matrix.values)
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
