"""From tidy frames to score matrices and aggregate curves with their intervals.

A *run* is what the bootstrap resamples: for adaptation, one session of one seed on one task (the
sessions of a seed are independent adaptations of the same trained model, as the paper's three
independent evaluations per peg are); for meta-training, one seed. A *task* is a stratum (a test
task of ``sim``, a peg of ``pegs14``). Every aggregate here says how many of each it pooled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from benchmark.analysis import stats
from benchmark.analysis.methods import demonstrations_used, sort_methods

ADAPT_RUN = ("seed", "session")
TRAIN_RUN = ("seed",)
STATISTICS = {"mean": stats.mean, "iqm": stats.iqm}


@dataclass(frozen=True)
class Matrix:
    """A ``(runs, tasks)`` score matrix with the identity of its rows and columns."""

    values: np.ndarray
    runs: list[tuple]
    tasks: list
    n_seeds: int


def score_matrix(
    frame: pd.DataFrame, value: str, run: tuple[str, ...] = ADAPT_RUN, task: str = "task"
) -> Matrix:
    """Rows ``run``, columns ``task``, cells the mean of ``value`` over the rest (NaN skipped).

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
    return Matrix(table.to_numpy(dtype=float), runs, list(table.columns), len(seeds))


def pooled(frame: pd.DataFrame, methods: list[str]) -> str:
    """What an interval pooled, for captions: seeds (x sessions, for adaptation) x tasks per method."""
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
            [_plural(s, "seed")] + ([_plural(e, "session")] if e is not None else []) + [_plural(t, "task")]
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
    """Per method and trial: mean and IQM of ``metric`` with 95 % CIs (runs = seed x session).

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
    """Per method and evaluation point: mean and IQM of ``metric`` on the test tasks (runs = seeds)."""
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


_CURVE_COLUMNS = ["method", "statistic", "point", "low", "high", "n_runs", "n_seeds", "n_tasks"]


def _row(method: str, interval: stats.Interval, matrix: Matrix, statistic: str, **where) -> dict:
    return {
        "method": method,
        "statistic": statistic,
        "point": interval.point,
        "low": interval.low,
        "high": interval.high,
        "n_runs": interval.n_runs[0],
        "n_seeds": matrix.n_seeds,
        "n_tasks": interval.n_tasks,
        **where,
    }
