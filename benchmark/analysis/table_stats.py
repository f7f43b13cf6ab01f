"""The statistics of Table I (pegs14): per (method, peg) of a pegs suite, the success rate and
insertion steps after each session's first insertion and over all trials (means over seeds of the
seed's value, t-intervals over seeds), the zero-trial rate and its mark, joined with the paper's
published numbers (``load_paper_table``) in a ``TableI``. Apart from ``benchmark.analysis.table``,
which renders it (Markdown, LaTeX, the captions' notes) and writes the files, and re-exports these
names; the reading of Table I is described there.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis import lineups, stats, suite_roles
from benchmark.analysis.aggregate import score_matrix
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import PEGS14, sort_methods

ZERO_TRIAL_MARK = 0.5
"""A peg gets the zero-trial check mark when at least this share of its zero-trials succeed."""

PAPER_COLUMNS = ("peg", "method", "success_rate", "insertion_steps", "zero_trial")


def load_paper_table(path: Path | None = None) -> pd.DataFrame:
    """The paper's published Table I (``benchmark/data/paper_table1.csv``), one row per peg and method."""
    if path is None:
        source = resources.files("benchmark").joinpath("data/paper_table1.csv")
        with resources.as_file(source) as file:
            return load_paper_table(Path(file))
    frame = pd.read_csv(
        path,
        comment="#",
        dtype={"zero_trial": "string"},
        keep_default_na=False,
        na_values={"success_rate": [""], "insertion_steps": [""]},
    )
    if tuple(frame.columns) != PAPER_COLUMNS:
        raise ValueError(f"{path}: columns {list(frame.columns)}, expected {list(PAPER_COLUMNS)}")
    bad = ~frame["zero_trial"].isin(["yes", "no", ""])
    if bad.any():
        raise ValueError(
            f"{path}: zero_trial must be yes, no or empty, got {frame.loc[bad, 'zero_trial'].iloc[0]!r}"
        )
    frame["zero_trial"] = frame["zero_trial"].map({"yes": True, "no": False, "": pd.NA}).astype("boolean")
    return frame


@dataclass(frozen=True)
class TableI:
    """Our Table I of one pegs suite (every method) joined with the paper's numbers where it has them."""

    suite: str
    rows: pd.DataFrame
    paper: pd.DataFrame
    pegs: list[str]
    methods: list[str]
    missing_methods: list[str]
    missing_pegs: list[str]
    markdown: str = ""
    """What ``write`` wrote to ``table1.md`` (empty before it is written)."""


def compute(results: Results, paper: pd.DataFrame | None = None, suite: str | None = None) -> TableI:
    """Per (method, peg) of ``suite`` (the paper's pegs by default): our success rate, insertion steps,
    zero-trial rate, and the paper's."""
    suite = suite or suite_roles.paper_pegs()
    trials = results.trials[results.trials["suite"] == suite]
    labels = set(trials["label"])
    pegs = list(PEGS14) + sorted(labels - set(PEGS14))
    methods = sort_methods(trials["method"].unique())
    after = _after_mask(trials, ("method", *SESSION_KEYS))
    records = []
    for method in methods:
        for peg in pegs:
            where = ((trials["method"] == method) & (trials["label"] == peg)).to_numpy()
            if not where.any():
                continue
            records.append(_peg_row(method, peg, trials[where], after[where]))
    rows = pd.DataFrame(records, columns=_ROW_COLUMNS[1:])
    paper = load_paper_table() if paper is None else paper
    paper_columns = {
        "success_rate": "paper_success_rate",
        "insertion_steps": "paper_insertion_steps",
        "zero_trial": "paper_zero_trial",
    }
    rows = rows.merge(paper.rename(columns=paper_columns), on=["method", "peg"], how="outer")
    rows.insert(0, "suite", suite)
    rows["success_rate_diff"] = rows["success_rate"] - rows["paper_success_rate"]
    rows["insertion_steps_diff"] = rows["insertion_steps"] - rows["paper_insertion_steps"]
    order = {m: i for i, m in enumerate(sort_methods(rows["method"].unique()))}
    peg_order = {p: i for i, p in enumerate(pegs)}
    rows = rows.sort_values(
        ["method", "peg"], key=lambda c: c.map(order if c.name == "method" else peg_order), ignore_index=True
    )
    return TableI(
        suite,
        rows,
        paper,
        pegs,
        methods,
        [m for m in lineups.TABLE_I if m not in methods],
        [p for p in PEGS14 if p not in labels],
    )


_ROW_COLUMNS = [
    "suite",
    "method",
    "peg",
    "success_rate",
    "success_low",
    "success_high",
    "insertion_steps",
    "success_rate_all",
    "success_all_low",
    "success_all_high",
    "insertion_steps_all",
    "zero_trial_rate",
    "zero_trial",
    "n_seeds",
    "n_seeds_steps",
    "n_sessions",
    "n_sessions_no_insertion",
    "n_trials_after",
    "n_trials",
    "n_successes",
]


def after_first_insertion(trials: pd.DataFrame) -> pd.DataFrame:
    """The trials after each session's first insertion; every trial of a session that never inserted.

    A session is one (seed, task, session): its trials up to and including the first success are the
    adaptation; a session with no success keeps all its trials, each a failure (failed throughout).
    """
    return trials[_after_mask(trials, SESSION_KEYS)]


SESSION_KEYS = ("seed", "task", "label", "session")
"""The columns that tell one adaptation session from another (those a frame holds)."""


def _after_mask(trials: pd.DataFrame, keys: tuple[str, ...]) -> np.ndarray:
    """Per row, whether ``after_first_insertion`` keeps it, the sessions told apart by ``keys``
    (``("method", *SESSION_KEYS)``: a whole suite's trials in one group-by, for ``compute``)."""
    keys = tuple(k for k in keys if k in trials)
    success_trial = trials["trial"].where(trials["success"] == 1)
    first = success_trial.groupby([trials[k] for k in keys]).transform("min")
    return (first.isna() | (trials["trial"] > first)).to_numpy()


def _seed_mean(trials: pd.DataFrame, value: str) -> tuple[stats.Interval, float]:
    """The t-interval over seeds of the mean of ``value`` (one task column) and its mean over the seeds
    that have one (NaN skipped: a seed with no successful trial has no insertion steps)."""
    if trials.empty:
        return stats.Interval(np.nan, np.nan, np.nan, (0,), 1), np.nan
    matrix = score_matrix(trials, value, task="label")
    interval = stats.mean_interval(matrix.values, bounds=(0.0, 1.0) if value == "success" else None)
    return interval, interval.point


def _peg_row(method: str, peg: str, own: pd.DataFrame, after_mask: np.ndarray) -> dict:
    after = own[after_mask]
    rate, rate_point = _seed_mean(after, "success")
    rate_all, rate_all_point = _seed_mean(own, "success")
    steps_interval, steps = _seed_mean(after, "insertion_step")
    _, steps_all = _seed_mean(own, "insertion_step")
    sessions = own.groupby(["seed", "task", "session"])["success"].max()
    zero = own[own["trial"] == 0]
    zero_rate = float(zero["success"].mean()) if not zero.empty else np.nan
    matrix = score_matrix(own, "success", task="label")
    return {
        "method": method,
        "peg": peg,
        "success_rate": 100.0 * rate_point,
        "success_low": 100.0 * rate.low,
        "success_high": 100.0 * rate.high,
        "insertion_steps": steps,
        "success_rate_all": 100.0 * rate_all_point,
        "success_all_low": 100.0 * rate_all.low,
        "success_all_high": 100.0 * rate_all.high,
        "insertion_steps_all": steps_all,
        "zero_trial_rate": 100.0 * zero_rate,
        "zero_trial": bool(zero_rate >= ZERO_TRIAL_MARK) if np.isfinite(zero_rate) else pd.NA,
        "n_seeds": matrix.n_seeds,
        "n_seeds_steps": steps_interval.n_runs[0],
        "n_sessions": len(sessions),
        "n_sessions_no_insertion": int((sessions < 1).sum()),
        "n_trials_after": len(after),
        "n_trials": len(own),
        "n_successes": int((own["success"] == 1).sum()),
    }
