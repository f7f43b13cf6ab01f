"""How the paper's central claim depends on the reading of its state noise: ``sim`` and its
other readings.

The paper's text draws the state noise anew at every reset (``sim``); the authors' released code
keeps it fixed (``sim-tasknoise``). Under the first reading one demonstration reveals the hole only
up to its own reset's noise, under the second exactly, so what a demonstration is worth differs. The
suites of the study are the paper's simulated suite and every suite tagged a reading of it
(``suite_roles.sim_readings``), each described by its registration. This module puts the zero-trial
success of every method run under more than one reading side by side on the suites, each model
trained on its own suite, whatever its role (a user's method included: ``study_methods``): in the
default profile the paper's MRPL under both evaluation paths and its no-demo twin, our privileged
variant and its twin, the oracle brackets and the hand-engineered controllers.

Outputs ``sensitivity.csv`` (one row per suite and method: rate, 95 % CI, seeds, sessions, tasks,
trials), ``sensitivity.md`` and ``sensitivity.png``/``.pdf``; and, since a zero-trial is only the
start of adaptation, the success of the same methods at every adaptation trial on both suites:
``sensitivity_by_trial.csv`` and a table per suite in ``sensitivity.md``. Intervals are the
t-intervals of ``benchmark.analysis.stats`` over seed scores (trained models, each the mean of its
sessions and the suite's tasks). ``sensitivity.md`` also holds every learned method's gain over its
start (``benchmark.analysis.gains``, ``gains.csv``), and every caption says which reward reading the
cells ran.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure

from benchmark.analysis import gains, roles, stats, suite_roles
from benchmark.analysis.aggregate import adaptation_curves, score_matrix
from benchmark.analysis.figures import _caption, _style, save
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import color, display_name, is_privileged, marker
from benchmark.analysis.percent import CSV_FLOAT_FORMAT, percent


def study_methods(results: Results) -> list[str]:
    """The methods of the study: every method, whatever its role, with cells under at least two of the
    readings (all of the one reading when the results hold only one), in listing order."""
    trials = results.trials
    readings = suite_roles.sim_readings()
    held = set(trials["suite"]) & set(readings) if not trials.empty else set()
    return roles.on_suites(trials, readings, min(2, max(1, len(held))))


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
    by_trial: pd.DataFrame
    """Success per (suite, method, trial): ``adaptation_curves``' mean rows with a ``suite`` column."""
    gains: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    """Every learned method's gain over its start (``benchmark.analysis.gains.compute``)."""
    suites: tuple[str, ...] = ()
    """The suites of the study (``suite_roles.sim_readings``) with data, in its order."""
    reward: str = ""
    """The reward reading those suites' cells ran, for captions (``Results.reward_caption``)."""
    methods: tuple[str, ...] = ()
    """The methods of the study (``study_methods``), in the order it lists them."""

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
    study = study_methods(results)
    readings = suite_roles.sim_readings()
    for suite in readings:
        for method in study:
            rows = trials[(trials["suite"] == suite) & (trials["method"] == method) & (trials["trial"] == 0)]
            if rows.empty:
                continue
            matrix = score_matrix(rows, "success")
            interval = stats.mean_interval(matrix.values, bounds=(0.0, 1.0))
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
    curves = []
    for suite in readings:
        curve = adaptation_curves(trials, suite, study, "success", False, ("mean",))
        if not curve.empty:
            curves.append(curve.assign(suite=suite))
    by_trial = pd.concat(curves, ignore_index=True) if curves else pd.DataFrame()
    rows = pd.DataFrame.from_records(records, columns=list(COLUMNS))
    suites = tuple(s for s in readings if s in set(rows["suite"]))
    reward = results.reward_caption(suites)
    return Sensitivity(rows, by_trial, gains.compute(results), suites, reward, tuple(study))


def by_trial_markdown(result: Sensitivity) -> list[str]:
    """One table per suite: success (%) at each adaptation trial, mean [95 % CI] over seeds."""
    frame = result.by_trial
    if frame.empty:
        return []
    lines = [
        "",
        "## Success by adaptation trial",
        "",
        "Success (%) at each adaptation trial (trial 0 is the zero-trial), mean and 95 % "
        "t-interval over seeds, each seed the mean of its sessions and of the same tasks. Oracle-Trials "
        "[privileged] is told the goal that the demonstration and the earlier "
        "successful trials reveal (the mean of where they ended): what the context of each trial "
        "holds.",
    ]
    for suite in result.suites:
        own = frame[frame["suite"] == suite]
        if own.empty:
            continue
        trials = sorted(own["trial"].unique())
        lines += [
            "",
            f"`{suite}` ({suite_roles.description(suite)}):",
            "",
            "| method | " + " | ".join(f"trial {t}" for t in trials) + " |",
            "|---|" + "---|" * len(trials),
        ]
        for method in result.methods:
            mine = own[own["method"] == method].set_index("trial")
            if mine.empty:
                continue
            cells = []
            for t in trials:
                if t not in mine.index:
                    cells.append("-")
                    continue
                row = mine.loc[t]
                cells.append(f"{percent(row.point)} [{percent(row.low)}, {percent(row.high)}]")
            lines.append(f"| {display_name(method)} | " + " | ".join(cells) + " |")
    return lines


def markdown(result: Sensitivity, profile: str) -> str:
    """The study as a Markdown table, methods as rows and the two readings as columns."""
    heading = f"# Sensitivity of the zero-trial claim to the noise reading (profile `{profile}`)"
    return f"{heading}\n\n{body(result)}"


def body(result: Sensitivity) -> str:
    """``markdown`` without its heading: what the figures' index shows."""
    lines = [
        "Zero-trial success (%) on the unseen test tasks, with its 95 % t-interval over seeds (each seed "
        "scored by its mean over the suite's tasks and its sessions: the trained model is the unit). Each "
        "model is trained on the suite it is evaluated on. Methods marked [privileged] use simulator "
        "knowledge a real robot lacks (the task's goal offset in training, and for the oracle rows also at "
        f"test time): they are reference brackets, not competitors. {result.reward}",
        "",
        "| method | " + " | ".join(f"`{s}`: {suite_roles.description(s)}" for s in result.suites) + " |",
        "|---|" + "---|" * len(result.suites),
    ]
    for method in result.methods:
        cells = []
        for suite in result.suites:
            interval = result.rate(suite, method)
            if interval is None:
                cells.append("no data")
            else:
                own = result.rows[(result.rows["suite"] == suite) & (result.rows["method"] == method)].iloc[0]
                cells.append(
                    f"{percent(interval.point)} [{percent(interval.low)}, {percent(interval.high)}] "
                    f"({int(own.n_seeds)} seeds, {int(own.n_trials)} zero-trials)"
                )
        if any(c != "no data" for c in cells):
            lines.append(f"| {display_name(method)} | " + " | ".join(cells) + " |")
    lines += by_trial_markdown(result)
    gain_lines = gains.markdown(result.gains)
    if gain_lines:
        lines += ["", *gain_lines]
    return "\n".join(lines) + "\n"


def figure(result: Sensitivity, out_dir: Path, profile: str) -> list[Path]:
    """Zero-trial success per method, one colour per method, the two readings side by side."""
    with _style():
        fig = Figure(figsize=(7.0, 3.4), layout="constrained")
        ax = fig.subplots()
        suites = list(result.suites)
        methods = [m for m in result.methods if m in set(result.rows["method"])]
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
                    marker=marker(method),  # any matplotlib marker, mathtext ones too
                    linestyle="none",
                    color=color(method),
                    markersize=5,
                    capsize=2,
                    linewidth=1,
                    label=display_name(method) if j == 0 else None,
                )
        ax.set_xticks(
            range(len(suites)), [f"{s}\n({suite_roles.description(s)})" for s in suites], fontsize=7
        )
        ax.set_ylabel("zero-trial success")
        ax.set_ylim(-0.02, 1.02)
        sns.despine(fig=fig)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, ncols=2, frameon=True, loc="lower right")
        _caption(
            fig,
            f"Zero-trial success on unseen tasks under the readings of the state noise, mean and "
            f"95 % t-interval over seeds, each the mean of its sessions and tasks (profile {profile}; "
            f"see sensitivity.md for the counts). [privileged] rows use simulator knowledge. {result.reward}",
            width=120,
        )
        return save(fig, out_dir, "sensitivity")


def write(results: Results, out_dir: Path) -> tuple[Sensitivity, list[Path]]:
    """``sensitivity.csv``, ``.md``, ``.png`` and ``.pdf`` into ``out_dir``."""
    result = compute(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "sensitivity.csv"
    result.rows.to_csv(csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    by_trial = out_dir / "sensitivity_by_trial.csv"
    result.by_trial.to_csv(by_trial, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    gain_csv = out_dir / "gains.csv"
    result.gains.to_csv(gain_csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    md = out_dir / "sensitivity.md"
    md.write_text(markdown(result, results.profile), encoding="utf-8")
    return result, [csv, by_trial, gain_csv, md, *figure(result, out_dir, results.profile)]
