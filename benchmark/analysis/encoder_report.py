"""What each task encoder knows about the goal during meta-training: ``encoder_info.{png,pdf,csv}``.

The runner logs, at every periodic evaluation of a recipe with a TEN, the measures of
``benchmark.runner.encoder_info`` (train.csv rows with an empty task column): the R^2 and the error (mm)
of a linear read-out of the posterior mean after the demonstration, the error of what the
demonstration itself reveals, the mean KL and the posterior's mean std. This figure draws them
against meta-training env steps, one curve per recipe and seed, one row of panels per training
suite, and a last panel with the zero-trial success of the recipe's evaluated methods at the same
evaluations (train.csv ``eval_success``: the last of ``eval_trials`` trials, the zero-trial when a
profile evaluates one trial, as ``long`` does). The CSV holds every point drawn.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from benchmark.analysis import suite_roles
from benchmark.analysis.figures import _caption, _no_data, _style, save
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import color, display_name, marker, sort_methods
from benchmark.analysis.percent import CSV_FLOAT_FORMAT
from benchmark.runner.encoder_info import METRICS

PANELS: tuple[tuple[str, str], ...] = (
    ("encoder_r2", "R\u00b2 of the goal read-out (test tasks)"),
    ("encoder_error_mm", "read-out error (mm)"),
    ("encoder_kl", "KL(q(z|demo) || N(0, I))"),
    ("encoder_std", "posterior std (mean)"),
    ("eval_success", "eval success (test tasks)"),
)
"""The panels, left to right: each metric and its axis label."""
COLUMNS = ["suite", "recipe", "method", "seed", "iteration", "env_steps", "metric", "value"]
LINESTYLES = ("-", "--", ":", "-.")


def points(results: Results) -> pd.DataFrame:
    """Every encoder-information row, and the eval success pooled over the test tasks per evaluation."""
    train = results.train
    if train.empty:
        return pd.DataFrame(columns=COLUMNS)
    encoder = train[train["metric"].isin(METRICS) & train["task"].isna()].assign(recipe=train["cell_method"])
    evals = train[(train["metric"] == "eval_success") & train["task"].notna()]
    evals = evals[evals["cell_method"].isin(set(encoder["cell_method"]))]
    success = (
        evals.groupby(["suite", "cell_method", "method", "seed", "iteration"], sort=True)
        .agg(env_steps=("env_steps", "mean"), value=("value", "mean"))
        .reset_index()
        .rename(columns={"cell_method": "recipe"})
        .assign(metric="eval_success")
    )
    frame = pd.concat([encoder[COLUMNS], success[COLUMNS]], ignore_index=True)
    return frame.sort_values(["suite", "recipe", "method", "seed", "metric", "iteration"], ignore_index=True)


def figure(results: Results, out_dir: Path) -> list[Path]:
    """Draw the figure and write the CSV beside it; returns the written files."""
    frame = points(results)
    suites = sorted(frame["suite"].unique()) or [suite_roles.paper_sim()]
    caption = (
        f"Encoder information during meta-training (profile {results.profile}). Per recipe with a task "
        "encoder, at every periodic evaluation: R\u00b2 and mean horizontal error of a linear read-out of "
        "the posterior mean after the demonstration (fitted on the training tasks, scored on the test "
        "tasks) predicting the true goal offset, the error of what the demonstration's last state reveals "
        "(HE-DG's aim; grey), the mean KL to the prior and the posterior's mean std; last panel: eval "
        "success of the recipe's evaluated methods on the test tasks (the zero-trial when eval_trials = 1). "
        "One line per recipe (or evaluated method) and seed (line style). Iteration 0 is the untrained "
        "encoder: the read-out of random features of the demonstration. The encoder of recipe MRPL-NoResi "
        "is the one PEARL and MRPL-NoResi adapt with."
    )
    with _style():
        fig = Figure(figsize=(17, 3.4 * len(suites) + 0.6), layout="constrained")
        axes = fig.subplots(len(suites), len(PANELS), squeeze=False)
        for row, suite in zip(axes, suites, strict=True):
            own = frame[frame["suite"] == suite]
            for ax, (metric, label) in zip(row, PANELS, strict=True):
                _panel(ax, own[own["metric"] == metric], metric, own)
                ax.set(title=f"{suite}: {label}", xlabel="meta-training env steps", ylabel="")
                ax.title.set_fontsize(8)
                if ax.get_legend_handles_labels()[0]:
                    ax.legend(fontsize=6, frameon=True)
        _caption(fig, caption, width=230)
        paths = save(fig, out_dir, "encoder_info")
    csv = out_dir / "encoder_info.csv"
    frame.to_csv(csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    return [*paths, csv]


def _panel(ax, rows: pd.DataFrame, metric: str, suite_rows: pd.DataFrame) -> None:
    if rows.empty:
        _no_data(ax, metric)
        return
    seeds = sorted(rows["seed"].unique())
    for method in sort_methods(rows["method"].unique()):
        for k, seed in enumerate(seeds):
            line = rows[(rows["method"] == method) & (rows["seed"] == seed)].sort_values("iteration")
            if line.empty:
                continue
            ax.plot(
                line["env_steps"].to_numpy(float),
                line["value"].to_numpy(float),
                color=color(method),
                linestyle=LINESTYLES[k % len(LINESTYLES)],
                marker=marker(method),
                markersize=3,
                linewidth=1.2,
                label=f"{display_name(method)} seed {seed}",
            )
    if metric == "encoder_error_mm":
        demo = suite_rows[suite_rows["metric"] == "demo_error_mm"]
        if not demo.empty:
            ax.axhline(float(demo["value"].mean()), color="0.5", linewidth=1, linestyle="--", label="demo")
