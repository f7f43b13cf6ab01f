"""Whether each trained recipe's budget reached its learning plateau, read off its evaluation curve.

The runner evaluates every recipe on its suite's test tasks every ``eval_every`` iterations
(``train.csv``, metric ``eval_success``). The plateau rule: at least ``MIN_EVALUATIONS`` evaluations,
and the mean eval success of the last two within ``PLATEAU_TOLERANCE`` of the mean of the two before,
pooled over seeds and tasks. The curve is the recipe owner's own protocol (``mrpl`` for recipe
``mrpl``); every training suite is checked. Writes ``budgets.csv`` (the curves) and ``budgets.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name

PLATEAU_TOLERANCE = 0.08
MIN_EVALUATIONS = 6


def curves(results: Results) -> pd.DataFrame:
    """Per (suite, recipe, iteration): env steps, mean eval success pooled over seeds and tasks, rows."""
    train = results.train
    if train.empty:
        return pd.DataFrame(columns=["suite", "recipe", "iteration", "env_steps", "eval_success", "n"])
    rows = train[(train["metric"] == "eval_success") & (train["method"] == train["cell_method"])]
    grouped = rows.groupby(["suite", "cell_method", "iteration"], sort=True)
    out = grouped.agg(env_steps=("env_steps", "mean"), eval_success=("value", "mean"), n=("value", "size"))
    return out.reset_index().rename(columns={"cell_method": "recipe"})


def verdicts(curve: pd.DataFrame) -> pd.DataFrame:
    """One row per (suite, recipe): evaluations, last-two and previous-two means, and whether it plateaued."""
    records = []
    for (suite, recipe), own in curve.groupby(["suite", "recipe"], sort=True):
        values = own.sort_values("iteration")["eval_success"].to_numpy(float)
        last = float(np.mean(values[-2:])) if len(values) >= 2 else float("nan")
        before = float(np.mean(values[-4:-2])) if len(values) >= 4 else float("nan")
        ok = len(values) >= MIN_EVALUATIONS and abs(last - before) <= PLATEAU_TOLERANCE
        records.append(
            {
                "suite": suite,
                "recipe": recipe,
                "evaluations": len(values),
                "iterations": int(own["iteration"].max()),
                "last_two": last,
                "two_before": before,
                "plateau": bool(ok),
            }
        )
    return pd.DataFrame.from_records(
        records, columns=["suite", "recipe", "evaluations", "iterations", "last_two", "two_before", "plateau"]
    )


def write(results: Results, out_dir: Path) -> list[Path]:
    curve = curves(results)
    table = verdicts(curve)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "budgets.csv"
    curve.to_csv(csv, index=False, float_format="%.6g", lineterminator="\n")
    lines = [
        f"# Meta-training budgets and the plateau rule (profile `{results.profile}`)",
        "",
        f"Rule: at least {MIN_EVALUATIONS} evaluations, and the mean eval success of the last two within "
        f"{PLATEAU_TOLERANCE} of the two before, pooled over seeds and test tasks (the recipe owner's own "
        "protocol; the curves are in [budgets.csv](budgets.csv)).",
        "",
        "| suite | recipe | iterations | evaluations | last two | two before | plateau |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in table.itertuples():
        lines.append(
            f"| {row.suite} | {display_name(row.recipe)} | {row.iterations} | {row.evaluations} | "
            f"{row.last_two:.3f} | {row.two_before:.3f} | {'yes' if row.plateau else '**no**'} |"
        )
    md = out_dir / "budgets.md"
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [csv, md]
