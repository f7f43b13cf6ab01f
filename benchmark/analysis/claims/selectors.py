"""The score matrices the claims test, and the difference of two methods' scores.

Every matrix is (seeds, tasks): a seed (a trained model) is scored by its mean over the suite's
tasks, its sessions averaged first (``benchmark.analysis.aggregate``); at least ``MIN_SEEDS`` seeds
are needed for an interval.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from benchmark.analysis import stats, suite_roles
from benchmark.analysis.aggregate import TRAIN_RUN, Matrix, compare, score_matrix, shares_model
from benchmark.analysis.claims.verdicts import NotEnoughData
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import demonstrations_used, display_name
from benchmark.analysis.table import after_first_insertion

MIN_SEEDS = 3
"""Fewest seeds (trained models) per method for an interval: with two, a t-interval has one degree
of freedom (t = 12.7) and says next to nothing."""


_memo: list[tuple[tuple[pd.DataFrame, pd.DataFrame], dict]] = []
"""What the selectors computed from the last few results read, with their frames (held, to tell them
apart): every claim, under every reading (``readings.as_reading``), asks for the same methods' rows
and training matrices again."""
MEMO_RESULTS = 4


def _memoised(results: Results, key: tuple, compute: Callable[[], Any]) -> Any:
    """``compute()``, once per ``key`` for each of the last ``MEMO_RESULTS`` results (by their frames)."""
    frames = (results.trials, results.train)
    values = next((v for f, v in _memo if f[0] is frames[0] and f[1] is frames[1]), None)
    if values is None:
        values = {}
        _memo.insert(0, (frames, values))
        del _memo[MEMO_RESULTS:]
    if key not in values:
        values[key] = compute()
    return values[key]


def _trials(results: Results, suite: str, method: str) -> pd.DataFrame:
    trials = results.trials
    groups = _memoised(
        results, ("trials by suite and method",), lambda: trials.groupby(["suite", "method"]).indices
    )
    positions = groups.get((suite, method))
    if positions is None or len(positions) == 0:
        raise NotEnoughData(f"no finished {suite} cells of {display_name(method)}")
    return trials.iloc[positions]


def checked(matrix: Matrix, what: str) -> Matrix:
    if matrix.n_seeds < MIN_SEEDS:
        raise NotEnoughData(f"{what}: {matrix.values.shape[0]} seed(s), a CI needs at least {MIN_SEEDS}")
    return matrix


def at_trial(
    results: Results, suite: str, method: str, which: str, metric: str = "return", task: str = "task"
) -> Matrix:
    """(seeds, tasks) of ``metric`` at the zero-trial (``which="first"``), the last trial, averaged over
    the trials after the zero-trial (``"later"``), or over all."""
    rows = _trials(results, suite, method)
    if which == "first":
        rows = rows[rows["trial"] == 0]
    elif which == "later":
        rows = rows[rows["trial"] > 0]
    elif which == "last":
        rows = rows[rows["trial"] == rows["trial"].max()]
    elif which != "all":
        raise ValueError(f"unknown trial selection {which!r}")
    return checked(score_matrix(rows, metric, task=task), f"{display_name(method)} on {suite}")


def after_adaptation(results: Results, suite: str, method: str, metric: str) -> Matrix:
    """(seeds, pegs) of ``metric`` over the trials after each session's first insertion (Table I's rule).

    The adaptation trials are blanked (NaN), not dropped, so every seed keeps every peg even where all
    its sessions first inserted at the last trial; aggregate with ``stats.nanmean``.
    """
    rows = _trials(results, suite, method)
    kept = rows.index.isin(after_first_insertion(rows).index)
    masked = rows.assign(**{metric: rows[metric].where(kept)})
    return checked(score_matrix(masked, metric, task="label"), f"{display_name(method)} on {suite}")


def same_data(results: Results, suite: str, method: str, other: str) -> tuple[Matrix, Matrix]:
    """Mean return over the episodes-of-data range both methods cover (Fig. 3b's shifted x axis)."""
    a, b = _trials(results, suite, method), _trials(results, suite, other)
    a = a.assign(x=a["trial"] + demonstrations_used(method))
    b = b.assign(x=b["trial"] + demonstrations_used(other))
    common = sorted(set(a["x"]) & set(b["x"]))
    if not common:
        raise NotEnoughData(f"{display_name(method)} and {display_name(other)} share no x range")
    return tuple(
        checked(score_matrix(f[f["x"].isin(common)], "return"), display_name(m))
        for f, m in ((a, method), (b, other))
    )


def training_matrix(results: Results, method: str, which: str, horizon: float | None = None) -> Matrix:
    """(seeds, tasks) of the final eval return, of its mean over [0, horizon] env steps (``"auc"``), or
    of the mean over [0, horizon] of its gain over its own iteration-0 value (``"gain"``: what training
    added, whatever level pi_H started the curve at)."""
    key = ("training", method, which, horizon)
    return _memoised(results, key, lambda: _training_matrix(results, method, which, horizon))


def _training_matrix(results: Results, method: str, which: str, horizon: float | None) -> Matrix:
    train = results.train
    rows = train[
        (train["suite"] == suite_roles.paper_sim())
        & (train["method"] == method)
        & (train["metric"] == "eval_return")
        & train["task"].notna()
    ]
    if rows.empty:
        raise NotEnoughData(
            f"no meta-training evaluations of {display_name(method)} on {suite_roles.paper_sim()}"
        )
    if which == "final":
        last = rows.groupby("seed")["iteration"].transform("max")
        return checked(
            score_matrix(rows[rows["iteration"] == last], "value", run=TRAIN_RUN),
            f"{display_name(method)} training",
        )
    grid = np.linspace(0.0, float(horizon), 51)
    records = []
    for (seed, task), curve in rows.groupby(["seed", "task"], sort=True):
        curve = curve.sort_values("env_steps")
        value = np.interp(grid, curve["env_steps"].to_numpy(float), curve["value"].to_numpy(float))
        if which == "gain":
            value = value - float(curve.loc[curve["iteration"] == curve["iteration"].min(), "value"].iloc[0])
        records.append({"seed": seed, "task": task, "value": float(value.mean())})
    return checked(
        score_matrix(pd.DataFrame(records), "value", run=TRAIN_RUN), f"{display_name(method)} training"
    )


def last_env_steps(results: Results, method: str) -> float:
    rows = results.train[
        (results.train["suite"] == suite_roles.paper_sim())
        & (results.train["method"] == method)
        & (results.train["metric"] == "eval_return")
    ]
    if rows.empty:
        raise NotEnoughData(
            f"no meta-training evaluations of {display_name(method)} on {suite_roles.paper_sim()}"
        )
    return float(rows.groupby("seed")["env_steps"].max().min())


def aligned(x: Matrix, y: Matrix) -> tuple[np.ndarray, np.ndarray]:
    common = [t for t in x.tasks if t in set(y.tasks)]
    if not common:
        raise NotEnoughData("the two methods share no tasks")
    return (x.values[:, [x.tasks.index(t) for t in common]], y.values[:, [y.tasks.index(t) for t in common]])


def difference(x: Matrix, y: Matrix, method_x: str, method_y: str, metric: str = "") -> stats.Interval:
    """Mean seed score of ``x`` minus ``y``'s, paired where the two share their trained models."""
    aligned(x, y)
    if shares_model(method_x, method_y) and len([r for r in x.runs if r in set(y.runs)]) < MIN_SEEDS:
        raise NotEnoughData(
            f"{display_name(method_x)} and {display_name(method_y)} share fewer than {MIN_SEEDS} seeds"
        )
    return compare(x, y, method_x, method_y, metric)


def pool(interval: stats.Interval) -> str:
    if interval.how == "paired t":
        return f"paired over {interval.n_runs[0]} shared models x {interval.n_tasks} tasks"
    seeds = " and ".join(str(n) for n in interval.n_runs)
    return f"{seeds} seeds x {interval.n_tasks} tasks" + (", Welch" if interval.how == "Welch t" else "")


def difference_text(name_x: str, name_y: str, interval: stats.Interval, what: str, metric: str) -> str:
    text = interval.format(percent=True) if metric == "success" else interval.format(3)
    return f"{name_x} - {name_y} on {what} = {text} ({pool(interval)})"


def zero_trial_difference(
    results: Results, x: str, y: str, suite: str | None = None
) -> tuple[stats.Interval, tuple]:
    """Zero-trial success of ``x`` minus ``y`` on ``suite`` (the paper's simulated suite by default), with
    its 95 % CI (paired where they share models), and the (method, seeds) it rests on."""
    suite = suite or suite_roles.paper_sim()
    a = at_trial(results, suite, x, "first", metric="success")
    b = at_trial(results, suite, y, "first", metric="success")
    return difference(a, b, x, y, "success"), ((x, a.n_seeds), (y, b.n_seeds))
