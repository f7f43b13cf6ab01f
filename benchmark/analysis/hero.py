"""The front-door figure: every method's zero-trial success and insertion step on the paper's suites.

A newcomer's first question is who inserts, how often and how fast, before any adaptation. This
module answers it in one picture from the same trial frame the other figures read: for each suite
of ``hero_suites()`` that the results hold and each method with zero-trial rows there, the success rate
and the mean insertion step of the successful zero-trials, each with its 95 % t-interval over seeds
(a seed scored by its mean over the suite's tasks, sessions averaged: the trained model is the
unit, as everywhere in ``benchmark.analysis``). Privileged methods are drawn hollow and named with
their mark. Outputs ``hero.csv`` (the numbers, which the README's headline table reads) and
``hero.png``/``.pdf``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure

from benchmark.analysis import stats, suite_roles
from benchmark.analysis.aggregate import score_matrix
from benchmark.analysis.figures import _caption, _style, save
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name, is_privileged, sort_methods
from benchmark.analysis.percent import CSV_FLOAT_FORMAT

"""The suites the figure compares: the paper's simulated tasks and its 14 pegs (trained on ``sim``)."""

COLUMNS = (
    "suite",
    "method",
    "display_name",
    "privileged",
    "success",
    "success_low",
    "success_high",
    "seeds",
    "steps",
    "steps_low",
    "steps_high",
    "steps_seeds",
)


def hero_suites() -> tuple[str, ...]:
    """The suites the hero figure shows, by their declared tags: the paper's text, then its pegs."""
    return (suite_roles.paper_sim(), suite_roles.paper_pegs())


def compute(results: Results) -> pd.DataFrame:
    """One row per (suite, method) with zero-trial rows: success and insertion step with t-intervals."""
    trials = results.trials
    records = []
    for suite in hero_suites():
        at_zero = trials[(trials["suite"] == suite) & (trials["trial"] == 0)]
        for method in sort_methods(at_zero["method"].unique()):
            rows = at_zero[at_zero["method"] == method]
            success = stats.mean_interval(score_matrix(rows, "success").values, bounds=(0.0, 1.0))
            steps = stats.mean_interval(score_matrix(rows, "insertion_step").values)
            records.append(
                {
                    "suite": suite,
                    "method": method,
                    "display_name": display_name(method),
                    "privileged": is_privileged(method),
                    "success": success.point,
                    "success_low": success.low,
                    "success_high": success.high,
                    "seeds": success.n_runs[0],
                    "steps": steps.point,
                    "steps_low": steps.low,
                    "steps_high": steps.high,
                    "steps_seeds": steps.n_runs[0],
                }
            )
    return pd.DataFrame.from_records(records, columns=list(COLUMNS))


def figure(frame: pd.DataFrame, out_dir: Path, profile: str, reward: str) -> list[Path]:
    """Two panels, success and insertion step, methods as rows and one marker per suite."""
    suites = [s for s in hero_suites() if s in set(frame["suite"])]
    methods = sort_methods(frame["method"].unique())
    palette = dict(zip(suites, sns.color_palette("colorblind", len(suites)), strict=True))
    with _style():
        fig = Figure(figsize=(7.0, 0.26 * len(methods) + 1.6), layout="constrained")
        axes = fig.subplots(1, 2, sharey=True)
        panels = (("success", "zero-trial success"), ("steps", "insertion step (successful zero-trials)"))
        for ax, (column, label) in zip(axes, panels, strict=True):
            for j, suite in enumerate(suites):
                own = frame[frame["suite"] == suite].set_index("method")
                offset = (j - (len(suites) - 1) / 2) * 0.3
                for i, method in enumerate(methods):
                    if method not in own.index or not np.isfinite(own.loc[method, column]):
                        continue
                    row = own.loc[method]
                    labelled = set(ax.get_legend_handles_labels()[1])
                    hollow = bool(row["privileged"])
                    ax.errorbar(
                        [row[column]],
                        [i + offset],
                        xerr=[[row[column] - row[f"{column}_low"]], [row[f"{column}_high"] - row[column]]],
                        marker="o",
                        markersize=4,
                        markerfacecolor="white" if hollow else palette[suite],
                        color=palette[suite],
                        linestyle="none",
                        capsize=1.5,
                        linewidth=0.9,
                        label=None if suite in labelled else suite,
                    )
            ax.set_xlabel(label)
            ax.grid(axis="x", linewidth=0.4, alpha=0.5)
        axes[0].set_xlim(-0.02, 1.02)
        axes[0].set_yticks(range(len(methods)), [display_name(m) for m in methods], fontsize=7)
        axes[0].invert_yaxis()
        handles, labels = axes[0].get_legend_handles_labels()
        unique = dict(zip(labels, handles, strict=True))
        axes[1].legend(unique.values(), unique.keys(), fontsize=7, frameon=True, loc="lower right")
        sns.despine(fig=fig)
        _caption(
            fig,
            "Zero-trial success (left) and mean insertion step of the successful zero-trials (right) on "
            f"the unseen test tasks of {' and '.join(suites)}, mean and 95 % t-interval over seeds (each "
            "seed the mean over the suite's tasks, sessions averaged; the pegs use the models trained on "
            f"sim). Hollow markers, names marked [privileged]: simulator knowledge a real robot lacks. "
            f"Profile {profile}. {reward}",
            width=120,
        )
        return save(fig, out_dir, "hero")


def write(results: Results, out_dir: Path) -> list[Path]:
    """``hero.csv``, ``hero.png`` and ``hero.pdf`` into ``out_dir`` (nothing when no suite has data)."""
    frame = compute(results)
    if frame.empty:
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "hero.csv"
    frame.to_csv(csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    reward = results.reward_caption(tuple(s for s in hero_suites() if s in set(frame["suite"])))
    return [csv, *figure(frame, out_dir, results.profile, reward)]
