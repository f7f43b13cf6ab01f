"""Whether each trained recipe's budget reached its learning plateau, read off its evaluation curve.

The runner evaluates every recipe on its suite's test tasks every ``eval_every`` iterations
(``train.csv``, metric ``eval_success``). The plateau rule: at least ``MIN_EVALUATIONS`` evaluations,
and the mean eval success of the last two within ``PLATEAU_TOLERANCE`` of the mean of the two before,
pooled over seeds and tasks. The rule also flags a curve whose end (the last two) is below its
start (the evaluation at iteration 0, before any update): a budget that ends there has not shown
learning, however flat it is. The curve is the recipe owner's own protocol (``mrpl`` for recipe
``mrpl``); every training suite is checked. Writes ``budgets.csv`` (the curves) and ``budgets.md``;
every learned method's gain over its start, with its interval over seeds, is ``benchmark.analysis.gains``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name
from benchmark.analysis.percent import CSV_FLOAT_FORMAT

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
        start = float(values[0]) if int(own["iteration"].min()) == 0 else float("nan")
        records.append(
            {
                "suite": suite,
                "recipe": recipe,
                "evaluations": len(values),
                "iterations": int(own["iteration"].max()),
                "last_two": last,
                "two_before": before,
                "plateau": bool(ok),
                "start": start,
                "below_start": bool(np.isfinite(start) and last < start),
            }
        )
    return pd.DataFrame.from_records(records, columns=VERDICT_COLUMNS)


VERDICT_COLUMNS = [
    "suite",
    "recipe",
    "evaluations",
    "iterations",
    "last_two",
    "two_before",
    "plateau",
    "start",
    "below_start",
]


def flags(table: pd.DataFrame, suite: str, recipe: str) -> list[str]:
    """What the plateau rule says against the training of ``recipe`` on ``suite``: off its plateau,
    ending below its start (empty when neither, or when the recipe has no curve there)."""
    own = table[(table["suite"] == suite) & (table["recipe"] == recipe)]
    if own.empty:
        return []
    row = own.iloc[0]
    out = []
    if not row.plateau:
        out.append(
            f"off its plateau on {suite} (last two {row.last_two:.2f}, two before {row.two_before:.2f})"
        )
    if row.below_start:
        out.append(
            f"ends below its start on {suite} ({row.last_two:.2f} against {row.start:.2f} at iteration 0)"
        )
    return out


def write(results: Results, out_dir: Path) -> list[Path]:
    curve = curves(results)
    table = verdicts(curve)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "budgets.csv"
    curve.to_csv(csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
    lines = [
        f"# Meta-training budgets and the plateau rule (profile `{results.profile}`)",
        "",
        f"Rule: at least {MIN_EVALUATIONS} evaluations, and the mean eval success of the last two within "
        f"{PLATEAU_TOLERANCE} of the two before, pooled over seeds and test tasks (the recipe owner's own "
        "protocol; the curves are in [budgets.csv](budgets.csv)); flagged as well when the last two end "
        "below the start (iteration 0, before any update). Every learned method's gain over its start, "
        "with its "
        "interval over seeds: sensitivity.md and claims.md.",
        "",
        "| suite | recipe | iterations | evaluations | start | last two | two before | plateau "
        "| end vs start |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in table.itertuples():
        start = f"{row.start:.3f}" if np.isfinite(row.start) else "-"
        lines.append(
            f"| {row.suite} | {display_name(row.recipe)} | {row.iterations} | {row.evaluations} | {start} | "
            f"{row.last_two:.3f} | {row.two_before:.3f} | {'yes' if row.plateau else '**no**'} | "
            f"{'**below its start**' if row.below_start else 'at or above'} |"
        )
    md = out_dir / "budgets.md"
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [csv, md]
