"""The claims report: ``claims.md`` (every claim's verdict and statistic on each reading, its test and
figure, and the sections beside it), ``verdicts.md`` (the counts and one line per claim, for the
README), and the same verdicts, every method's zero-trial success and its difference from each
baseline as CSV (``verdicts.csv``, ``zero_trial.csv``, ``zero_trial_against.csv``) for the README's
side-by-side of two profiles."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from benchmark.analysis import gains
from benchmark.analysis.claims import sections
from benchmark.analysis.claims.data import CLAIMS, EXTENSION_CLAIMS
from benchmark.analysis.claims.prose import prose
from benchmark.analysis.claims.readings import counts_by_column, evaluate_readings, reading_columns
from benchmark.analysis.claims.verdicts import NO_DATA, NOT_REPRODUCED, NOT_RUN, REPRODUCED, Claim, Verdict
from benchmark.analysis.frames import Results
from benchmark.analysis.percent import CSV_FLOAT_FORMAT

ByClaim = list[tuple[Claim, list[tuple[str, Verdict]]]]
VERDICT_COLUMNS = ("claim", "text", "suite", "reward", "verdict", "flags")
"""The columns of ``verdicts.csv`` (``reward``: the reading(s) the suite's cells ran)."""


def summary(results: Results, by_claim: ByClaim) -> list[str]:
    """The counts of each verdict and one line per claim (``verdicts.md``, embedded in the README)."""
    columns = reading_columns(by_claim)
    lines = [
        *prose(
            "verdicts_intro.md",
            counts=counts_by_column(by_claim),
            claims=len(by_claim),
            reward_caption=results.reward_caption(),
        ),
        "",
        "| claim | " + " | ".join(columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    for claim, verdicts in by_claim:
        cells = [
            f"`{suite}`: {verdict.status}" + (f" ({'; '.join(verdict.flags)})" if verdict.flags else "")
            for suite, verdict in verdicts
        ]
        cells += ["-"] * (len(columns) - len(cells))
        lines.append(f"| {claim.text} | {' | '.join(cells)} |")
    return lines


def rows(results: Results, by_claim: ByClaim) -> list[dict[str, str]]:
    """``verdicts.csv``: one row per claim and reading (its position, text, suite, verdict, flags), what
    the README's side-by-side of two profiles reads (``benchmark.analysis.side_by_side``)."""
    return [
        {
            "claim": str(index),
            "text": claim.text,
            "suite": suite,
            "reward": sections.suite_reward(results, suite),
            "verdict": verdict.status,
            "flags": "; ".join(verdict.flags),
        }
        for index, (claim, verdicts) in enumerate(by_claim)
        for suite, verdict in verdicts
    ]


WRITTEN = ("claims.md", "verdicts.md", "verdicts.csv", "zero_trial.csv", "zero_trial_against.csv")
"""The files ``write`` puts in its folder."""


def write(results: Results, out_dir: Path) -> tuple[list[tuple[Claim, Verdict]], Path]:
    """``claims.md`` (one line per claim: its verdict and statistic on each reading, its test and figure)
    and ``verdicts.md`` (the counts and one verdict line per claim, for the README)."""
    by_claim = evaluate_readings(results, CLAIMS)
    extension = evaluate_readings(results, EXTENSION_CLAIMS)
    lines = _intro(results, by_claim) + _body(results, extension) + _notes(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "claims.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    head = [f"# Verdicts on the paper's claims (profile `{results.profile}`)", ""]
    (out_dir / "verdicts.md").write_text(
        "\n".join(head + summary(results, by_claim)) + "\n", encoding="utf-8"
    )
    pd.DataFrame(rows(results, by_claim), columns=VERDICT_COLUMNS).to_csv(
        out_dir / "verdicts.csv", index=False
    )
    zero = pd.DataFrame(sections.zero_trial_rows(results), columns=sections.ZERO_TRIAL_COLUMNS)
    zero.to_csv(out_dir / "zero_trial.csv", index=False, float_format=CSV_FLOAT_FORMAT)
    against = pd.DataFrame(sections.against_rows(results), columns=sections.AGAINST_COLUMNS)
    against.to_csv(out_dir / "zero_trial_against.csv", index=False, float_format=CSV_FLOAT_FORMAT)
    return [(claim, verdicts[0][1]) for claim, verdicts in by_claim], path


def _intro(results: Results, by_claim: ByClaim) -> list[str]:
    """claims.md's heading, how its intervals and verdicts read, the counts, and the verdict table."""
    return [
        *prose(
            "claims_intro.md",
            profile=results.profile,
            reproduced=REPRODUCED,
            not_reproduced=NOT_REPRODUCED,
            no_data=NO_DATA,
            not_run=NOT_RUN,
            reward_caption=results.reward_caption(),
            counts=counts_by_column(by_claim),
        ),
        "",
        *sections.verdict_table(
            [f"verdict on {label}" for label in reading_columns(by_claim)], by_claim, True
        ),
    ]


def _body(results: Results, extension: ByClaim) -> list[str]:
    """claims.md's sections after the verdict table: brackets, method readings, gains, our extension's
    claims, every method at zero trial by role."""
    return [
        "",
        *prose("claims_brackets.md"),
        "",
        *sections.brackets(results),
        "",
        *sections.method_readings(results),
        "",
        *gains.markdown(gains.compute(results)),
        "",
        *prose("claims_extension.md", counts=counts_by_column(extension)),
        "",
        *sections.verdict_table(
            [f"verdict on {label}" for label in reading_columns(extension)], extension, False
        ),
        "",
        *sections.by_role(results),
    ]


def _notes(results: Results) -> list[str]:
    """The cells read under another reading than their folder's, and the unfinished cells skipped."""
    lines = []
    if results.relabelled:
        lines += ["", sections.relabelled_note(results)]
    if results.incomplete:
        lines += [
            "",
            f"{len(results.incomplete)} unfinished cell(s) skipped: "
            + ", ".join(f"`{p.relative_to(results.root)}`" for p in results.incomplete)
            + ".",
        ]
    return lines
