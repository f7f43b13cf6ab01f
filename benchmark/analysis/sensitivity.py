"""How the paper's central claim depends on the reading of its state noise: ``sim`` against ``sim-tasknoise``.

The paper's text draws the state noise anew at every reset (``sim``); the authors' released code
keeps it fixed (``sim-tasknoise``). Under the first reading one demonstration reveals the hole only
up to its own reset's noise, under the second exactly, so what a demonstration is worth differs.
This module puts the zero-trial success of the methods that bracket the question side by side on
both suites, each model trained on its own suite: the paper's MRPL and its no-demo twin, our
privileged variant and its twin, the two oracle brackets and the two hand-engineered controllers.

Outputs ``sensitivity.csv`` (one row per suite and method: rate, 95 % CI, seeds, sessions, tasks,
trials), ``sensitivity.md`` and ``sensitivity.png``/``.pdf``. Intervals are the stratified bootstrap
of ``benchmark.analysis.stats`` over seeds (trained models, each the mean of its sessions) within
tasks.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure

from benchmark.analysis import stats
from benchmark.analysis.aggregate import score_matrix
from benchmark.analysis.figures import _caption, _style, save
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import color, display_name, is_privileged, marker

SENSITIVITY_METHODS: tuple[str, ...] = (
    "mrpl", "mrpl-demo-aim", "mrpl-nodemo", "mrpl-privileged", "mrpl-privileged-nodemo",
    "oracle", "oracle-demo", "he-dg", "he-ng",
)  # fmt: skip
"""The methods of the study, in the order it lists them."""
READINGS: dict[str, str] = {
    "sim": "noise drawn at every reset (the paper's text)",
    "sim-tasknoise": "noise fixed per task (the authors' code)",
}
"""The two suites of the study and the reading of the state noise each implements."""
COLUMNS = (
    "suite",
    "method",
    "privileged",
    "zero_trial_success",
    "low",
    "high",
    "n_seeds",
    "n_sessions",
    "n_tasks",
    "n_trials",
)


@dataclass(frozen=True)
class Sensitivity:
    rows: pd.DataFrame
    """One row per (suite, method) with data, columns ``COLUMNS``."""

    def rate(self, suite: str, method: str) -> stats.Interval | None:
        """The zero-trial success interval of ``method`` on ``suite`` (None when it has no data)."""
        own = self.rows[(self.rows["suite"] == suite) & (self.rows["method"] == method)]
        if own.empty:
            return None
        row = own.iloc[0]
        return stats.Interval(
            float(row.zero_trial_success),
            float(row.low),
            float(row.high),
            (int(row.n_seeds),),
            int(row.n_tasks),
        )


def compute(results: Results) -> Sensitivity:
    """Zero-trial success with its 95 % CI for every method of the study on both suites (where present)."""
    records = []
    trials = results.trials
    for suite in READINGS:
        for method in SENSITIVITY_METHODS:
            rows = trials[(trials["suite"] == suite) & (trials["method"] == method) & (trials["trial"] == 0)]
            if rows.empty:
                continue
            matrix = score_matrix(rows, "success")
            interval = stats.bootstrap_interval(stats.mean, matrix.values)
            records.append(
                {
                    "suite": suite,
                    "method": method,
                    "privileged": is_privileged(method),
                    "zero_trial_success": interval.point,
                    "low": interval.low,
                    "high": interval.high,
                    "n_seeds": matrix.n_seeds,
                    "n_sessions": matrix.n_sessions,
                    "n_tasks": matrix.values.shape[1],
                    "n_trials": len(rows),
                }
            )
    return Sensitivity(pd.DataFrame.from_records(records, columns=list(COLUMNS)))


def _percent(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{100 * value:.0f}"


def markdown(result: Sensitivity, profile: str) -> str:
    """The study as a Markdown table, methods as rows and the two readings as columns."""
    lines = [
        f"# Sensitivity of the zero-trial claim to the noise reading (profile `{profile}`)",
        "",
        "Zero-trial success (%) on the unseen test tasks, with its 95 % stratified-bootstrap CI "
        f"(seeds resampled within tasks, each seed the mean of its sessions; {stats.REPS} replicates, "
        f"seed {stats.BOOTSTRAP_SEED}). Each model is trained on the suite it is evaluated on. Methods "
        "marked [privileged] use simulator knowledge a real robot lacks (the task's goal offset in "
        "training, and for the oracle rows also at test time): they are reference brackets, not "
        "competitors.",
        "",
        "| method | " + " | ".join(f"`{s}`: {r}" for s, r in READINGS.items()) + " |",
        "|---|" + "---|" * len(READINGS),
    ]
    for method in SENSITIVITY_METHODS:
        cells = []
        for suite in READINGS:
            interval = result.rate(suite, method)
            if interval is None:
                cells.append("no data")
            else:
                own = result.rows[(result.rows["suite"] == suite) & (result.rows["method"] == method)].iloc[0]
                cells.append(
                    f"{_percent(interval.point)} [{_percent(interval.low)}, {_percent(interval.high)}] "
                    f"({int(own.n_seeds)} seeds, {int(own.n_trials)} zero-trials)"
                )
        if any(c != "no data" for c in cells):
            lines.append(f"| {display_name(method)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(result: Sensitivity, out_dir: Path, profile: str) -> list[Path]:
    """Zero-trial success per method, one colour per method, the two readings side by side."""
    with _style():
        fig = Figure(figsize=(7.0, 3.4), layout="constrained")
        ax = fig.subplots()
        suites = list(READINGS)
        methods = [m for m in SENSITIVITY_METHODS if m in set(result.rows["method"])]
        width = 0.8 / max(1, len(methods))
        for i, method in enumerate(methods):
            for j, suite in enumerate(suites):
                interval = result.rate(suite, method)
                if interval is None:
                    continue
                x = j + (i - (len(methods) - 1) / 2) * width
                ax.errorbar(
                    [x],
                    [interval.point],
                    yerr=[[interval.point - interval.low], [interval.high - interval.point]],
                    fmt=marker(method),
                    color=color(method),
                    markersize=5,
                    capsize=2,
                    linewidth=1,
                    label=display_name(method) if j == 0 else None,
                )
        ax.set_xticks(range(len(suites)), [f"{s}\n({READINGS[s]})" for s in suites], fontsize=7)
        ax.set_ylabel("zero-trial success")
        ax.set_ylim(-0.02, 1.02)
        sns.despine(fig=fig)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, ncols=2, frameon=True, loc="lower right")
        _caption(
            fig,
            f"Zero-trial success on unseen tasks under the two readings of the state noise, mean and "
            f"95 % stratified-bootstrap CI over seeds, each the mean of its sessions (profile {profile}; "
            "see sensitivity.md for the counts). "
            "[privileged] rows use simulator knowledge.",
            width=120,
        )
        return save(fig, out_dir, "sensitivity")


def write(results: Results, out_dir: Path) -> tuple[Sensitivity, list[Path]]:
    """``sensitivity.csv``, ``.md``, ``.png`` and ``.pdf`` into ``out_dir``."""
    result = compute(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "sensitivity.csv"
    result.rows.to_csv(csv, index=False, float_format="%.6g", lineterminator="\n")
    md = out_dir / "sensitivity.md"
    md.write_text(markdown(result, results.profile), encoding="utf-8")
    return result, [csv, md, *figure(result, out_dir, results.profile)]
