"""Gain over the start: what meta-training added to every learned method, against its own iteration 0.

A learned method's curve starts wherever its untrained model and pi_H put it (``train.csv``'s
periodic evaluation at iteration 0, before any update), and the residual methods start high: pi_H
alone inserts on about half the ``sim`` tasks. A level says nothing about learning, so every learned
method (registered ``trains=True``) gets its **gain**: the mean eval success of its last
``LAST_EVALUATIONS`` evaluations minus that of its iteration-0 evaluation, per seed (one trained
model: the two are paired by construction), with the t-interval over seeds
(``benchmark.analysis.stats``). Beside it, each method's zero-trial success at adaptation against
random search's on the same suite (Welch's t: different models), since a learned method that ends
below a search that learns nothing has not earned its training.

Rows with ``ends_below_start`` (gain < 0) and ``below_random_search`` (zero-trial success below
random search's) are said in plain words by ``plain_words``, which the claims report, the
sensitivity report and the README carry.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from agents import registry
from benchmark.analysis import lineups, stats
from benchmark.analysis.aggregate import TRAIN_RUN, Matrix, compare, score_matrix
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name, sort_methods
from benchmark.analysis.percent import percent

LAST_EVALUATIONS = 2
"""The end of a curve: the mean of its last two evaluations (the plateau rule's 'last two')."""
BASELINE = lineups.SEARCH_BASELINE
"""The search that learns nothing, against which every learned method's zero-trial is set."""
COLUMNS = (
    "suite",
    "method",
    "recipe",
    "start",
    "end",
    "gain",
    "gain_low",
    "gain_high",
    "n_seeds",
    "ends_below_start",
    "zero_trial",
    "random_search",
    "vs_random_search",
    "vs_low",
    "vs_high",
    "below_random_search",
)


def learned(method: str) -> bool:
    """Whether ``method`` meta-trains (its registration's ``trains``; an unregistered one with
    training evaluations counts as learned)."""
    return registry.info(method).trains if method in registry.names() else True


def eval_matrices(results: Results, suite: str, method: str, metric: str = "eval_success"):
    """(start, end): ``(seeds, tasks)`` of ``metric`` at iteration 0 and over each seed's last
    ``LAST_EVALUATIONS`` evaluations; None when the method has no evaluations there."""
    train = results.train
    rows = train[
        (train["suite"] == suite)
        & (train["method"] == method)
        & (train["metric"] == metric)
        & train["task"].notna()
    ]
    if rows.empty or not (rows["iteration"] == 0).any():
        return None
    rank = rows.groupby("seed")["iteration"].rank(method="dense", ascending=False)
    start = score_matrix(rows[rows["iteration"] == 0], "value", run=TRAIN_RUN)
    end = score_matrix(rows[rank <= LAST_EVALUATIONS], "value", run=TRAIN_RUN)
    return start, end


def gain_interval(start: Matrix, end: Matrix, metric: str = "eval_success") -> stats.Interval:
    """End minus start per seed (the same model), its t-interval over seeds."""
    seeds = [r for r in end.runs if r in set(start.runs)]
    a = end.values[[end.runs.index(r) for r in seeds]]
    b = start.values[[start.runs.index(r) for r in seeds]]
    bounds = (-1.0, 1.0) if metric == "eval_success" else None
    return stats.difference_interval(a, b, paired=True, bounds=bounds)


def _zero_trial(results: Results, suite: str, method: str) -> Matrix | None:
    trials = results.trials
    rows = trials[(trials["suite"] == suite) & (trials["method"] == method) & (trials["trial"] == 0)]
    return score_matrix(rows, "success") if not rows.empty else None


def compute(results: Results) -> pd.DataFrame:
    """One row per (suite, learned method with training evaluations): start, end, gain with its CI,
    its zero-trial success against random search's (``COLUMNS``)."""
    train = results.train
    if train.empty:
        return pd.DataFrame(columns=list(COLUMNS))
    evaluated = train[(train["metric"] == "eval_success") & train["task"].notna()]
    records = []
    for suite in sorted(evaluated["suite"].unique()):
        baseline = _zero_trial(results, suite, BASELINE)
        for method in sort_methods(evaluated.loc[evaluated["suite"] == suite, "method"].unique()):
            if not learned(method):
                continue
            found = eval_matrices(results, suite, method)
            if found is None:
                continue
            start, end = found
            gain = gain_interval(start, end)
            zero = _zero_trial(results, suite, method)
            versus = (
                compare(zero, baseline, method, BASELINE, "success")
                if zero is not None and baseline is not None
                else None
            )
            records.append(
                {
                    "suite": suite,
                    "method": method,
                    "recipe": registry.recipe_of(method) if method in registry.names() else method,
                    "start": float(np.mean(stats.seed_scores(start.values))),
                    "end": float(np.mean(stats.seed_scores(end.values))),
                    "gain": gain.point,
                    "gain_low": gain.low,
                    "gain_high": gain.high,
                    "n_seeds": gain.n_runs[0],
                    "ends_below_start": bool(gain.point < 0),
                    "zero_trial": float(np.mean(stats.seed_scores(zero.values)))
                    if zero is not None
                    else np.nan,
                    "random_search": float(np.mean(stats.seed_scores(baseline.values)))
                    if baseline is not None
                    else np.nan,
                    "vs_random_search": versus.point if versus else np.nan,
                    "vs_low": versus.low if versus else np.nan,
                    "vs_high": versus.high if versus else np.nan,
                    "below_random_search": bool(versus is not None and versus.point < 0),
                }
            )
    return pd.DataFrame.from_records(records, columns=list(COLUMNS))


def _signed(point: float, low: float, high: float) -> str:
    """'+14 [+6, +23]': a difference in points with its interval."""
    return f"{percent(point, True)} [{percent(low, True)}, {percent(high, True)}]"


def _excluded(low: float, high: float) -> str:
    """'(interval below 0)' etc.: whether the interval excludes zero."""
    if np.isfinite(high) and high < 0:
        return ", interval below 0"
    if np.isfinite(low) and low > 0:
        return ", interval above 0"
    return ""


def plain_words(table: pd.DataFrame) -> list[str]:
    """One sentence per suite naming the learned methods that end below their start or, at the
    zero-trial, below random search (with their numbers); nothing when none does."""
    lines = []
    for suite in sorted(table["suite"].unique()) if not table.empty else []:
        own = table[table["suite"] == suite]
        below = own[own["ends_below_start"]]
        parts = []
        if not below.empty:
            parts.append(
                "end below their own start (eval success, last two evaluations against iteration 0): "
                + ", ".join(
                    f"{display_name(r.method)} {percent(r.end)} % from {percent(r.start)} % "
                    f"({_signed(r.gain, r.gain_low, r.gain_high)}"
                    f"{_excluded(r.gain_low, r.gain_high)})"
                    for r in below.itertuples()
                )
            )
        under = own[own["below_random_search"]]
        if not under.empty:
            parts.append(
                f"start adaptation below random search's {percent(float(under['random_search'].iloc[0]))} % "
                "zero-trial success: "
                + ", ".join(
                    f"{display_name(r.method)} {percent(r.zero_trial)} % "
                    f"({_signed(r.vs_random_search, r.vs_low, r.vs_high)}"
                    f"{_excluded(r.vs_low, r.vs_high)})"
                    for r in under.itertuples()
                )
            )
        if parts:
            lines.append(f"- On `{suite}`, learned methods that " + "; and that ".join(parts) + ".")
        else:
            lines.append(
                f"- On `{suite}`, every learned method ends at or above its start and random search."
            )
    return lines


def markdown(table: pd.DataFrame, heading: str = "##") -> list[str]:
    """The gain table (percentage points) and its plain words, as Markdown lines."""
    if table.empty:
        return []
    lines = [
        f"{heading} Gain over the start",
        "",
        "Every learned method's eval success (the periodic evaluations of `train.csv`, test tasks) at "
        f"iteration 0, before any update, and over its last {LAST_EVALUATIONS} evaluations, and the gain "
        "(end minus start, per seed: one trained model; its t-interval over seeds), in %; beside it the "
        f"zero-trial success at adaptation against random search's (Welch's t over seeds).",
        "",
        "| suite | method | start | end | gain [95 % CI] | seeds | zero-trial "
        "| minus random search [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        gain = _signed(r.gain, r.gain_low, r.gain_high)
        if r.ends_below_start:
            gain = f"**{gain}**"
        versus = (
            _signed(r.vs_random_search, r.vs_low, r.vs_high)
            if np.isfinite(r.vs_random_search)
            else "no random search here"
        )
        if r.below_random_search:
            versus = f"**{versus}**"
        lines.append(
            f"| {r.suite} | {display_name(r.method)} | {percent(r.start)} | {percent(r.end)} | {gain} | "
            f"{int(r.n_seeds)} | {percent(r.zero_trial)} | {versus} |"
        )
    lines += ["", *plain_words(table)]
    return lines
