"""Table I (pegs14): success rate, insertion steps and zero-trial insertion per peg, beside the paper's.

How each number is computed (the paper's exact protocol is not stated: it reports "average
performance after the adaptation" over three evaluations per peg, and rates such as 83 % or 97 %
that three evaluations alone cannot give, so its rate is over trials):

- success rate (%): successful trials / all adaptation trials (zero-trial included), pooled over
  seeds x sessions x trials of the peg;
- insertion steps: mean ``insertion_step`` over the successful trials of the peg (empty when none);
- zero-trial insertion: a check mark when the zero-trial (trial 0) success rate over seeds x
  sessions is at least 50 %, with that rate beneath it.

The success-rate interval in the CSV is a 95 % bootstrap CI over runs (seed x session) of the peg.
The pegs are simulated models of the paper's real pegs, evaluated with the policy trained on the
``sim`` suite without further training; the paper's numbers come from a real robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.analysis import stats
from benchmark.analysis.aggregate import score_matrix
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import PEGS14, display_name, sort_methods

ZERO_TRIAL_MARK = 0.5
"""A peg gets the zero-trial check mark when at least this share of its zero-trials succeed."""

MAIN_METHODS = ("mrpl", "mrpl-privileged", "pearl")
"""The methods of Table I: the paper's two, and our privileged variant beside MRPL (marked as such)."""
PAPER_METHODS = ("mrpl", "pearl")
"""The methods whose published numbers the paper's Table I gives."""
PAPER_COLUMNS = ("peg", "method", "success_rate", "insertion_steps", "zero_trial")
HOW = (
    "Success rate: successful trials / all adaptation trials (zero-trial included), pooled over seeds x "
    "sessions x trials. Insertion steps: mean over successful trials. Zero-trial: check mark when the "
    f"trial-0 success rate over seeds x sessions is >= {ZERO_TRIAL_MARK:.0%}, the rate beneath it. "
    "Pegs simulated (Table I's real pegs modelled at their clearances), policy trained on sim, "
    "no further training; the paper's numbers are from a real robot (3 evaluations per peg). "
    "The CSV adds a 95 % bootstrap CI of each success rate over runs (seed x session)."
)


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
    """Our Table I (every method) joined with the paper's numbers where the paper has them."""

    rows: pd.DataFrame
    paper: pd.DataFrame
    pegs: list[str]
    methods: list[str]
    missing_methods: list[str]
    missing_pegs: list[str]


def compute(results: Results, paper: pd.DataFrame | None = None) -> TableI:
    """Per (method, peg): our success rate, insertion steps, zero-trial rate, and the paper's."""
    trials = results.trials[results.trials["suite"] == "pegs14"]
    labels = set(trials["label"])
    pegs = list(PEGS14) + sorted(labels - set(PEGS14))
    methods = sort_methods(trials["method"].unique())
    records = []
    for method in methods:
        for peg in pegs:
            own = trials[(trials["method"] == method) & (trials["label"] == peg)]
            if own.empty:
                continue
            records.append(_peg_row(method, peg, own))
    rows = pd.DataFrame(records, columns=_ROW_COLUMNS)
    paper = load_paper_table() if paper is None else paper
    paper_columns = {
        "success_rate": "paper_success_rate",
        "insertion_steps": "paper_insertion_steps",
        "zero_trial": "paper_zero_trial",
    }
    rows = rows.merge(paper.rename(columns=paper_columns), on=["method", "peg"], how="outer")
    rows["success_rate_diff"] = rows["success_rate"] - rows["paper_success_rate"]
    rows["insertion_steps_diff"] = rows["insertion_steps"] - rows["paper_insertion_steps"]
    order = {m: i for i, m in enumerate(sort_methods(rows["method"].unique()))}
    peg_order = {p: i for i, p in enumerate(pegs)}
    rows = rows.sort_values(
        ["method", "peg"], key=lambda c: c.map(order if c.name == "method" else peg_order), ignore_index=True
    )
    return TableI(
        rows,
        paper,
        pegs,
        methods,
        [m for m in MAIN_METHODS if m not in methods],
        [p for p in PEGS14 if p not in labels],
    )


_ROW_COLUMNS = [
    "method",
    "peg",
    "success_rate",
    "success_low",
    "success_high",
    "insertion_steps",
    "zero_trial_rate",
    "zero_trial",
    "n_seeds",
    "n_runs",
    "n_trials",
    "n_successes",
]


def _peg_row(method: str, peg: str, own: pd.DataFrame) -> dict:
    matrix = score_matrix(own, "success", task="label")
    interval = stats.bootstrap_interval(stats.mean, matrix.values)
    successes = own[own["success"] == 1]
    zero = own[own["trial"] == 0]
    zero_rate = float(zero["success"].mean()) if not zero.empty else np.nan
    return {
        "method": method,
        "peg": peg,
        "success_rate": 100.0 * float(own["success"].mean()),
        "success_low": 100.0 * interval.low,
        "success_high": 100.0 * interval.high,
        "insertion_steps": float(successes["insertion_step"].mean()) if not successes.empty else np.nan,
        "zero_trial_rate": 100.0 * zero_rate,
        "zero_trial": bool(zero_rate >= ZERO_TRIAL_MARK) if np.isfinite(zero_rate) else pd.NA,
        "n_seeds": matrix.n_seeds,
        "n_runs": len(matrix.runs),
        "n_trials": len(own),
        "n_successes": len(successes),
    }


# ---------------------------------------------------------------- rendering


def _number(value, digits: int = 0, signed: bool = False) -> str:
    if value is None or pd.isna(value):
        return "-"
    text = f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"
    return text.replace("-", "−") if signed else text


def _mark(flag, latex: bool) -> str:
    if flag is None or pd.isna(flag):
        return "?"
    if latex:
        return r"\checkmark" if flag else r"$\times$"
    return "✓" if flag else "✗"


def _cell(table: TableI, method: str, peg: str):
    """Our row of ``method`` on ``peg``, or None when the store has none."""
    rows = table.rows
    found = rows[(rows["method"] == method) & (rows["peg"] == peg) & rows["n_runs"].notna()]
    return None if found.empty else found.iloc[0]


def _paper(table: TableI, method: str, peg: str, key: str):
    found = table.paper[(table.paper["method"] == method) & (table.paper["peg"] == peg)]
    return None if found.empty else found.iloc[0][key]


def _grid(table: TableI, methods, latex: bool, with_paper: bool) -> list[tuple[str, str, list[str]]]:
    """Rows (group, row label, one cell per peg) in the paper's layout."""
    out = []
    newline = r"\\" if latex else "<br>"
    for group, key, digits in (
        ("Success rate (%)", "success_rate", 0),
        ("Insertion steps", "insertion_steps", 1),
    ):
        for method in methods:
            ours = [_cell(table, method, p) for p in table.pegs]
            out.append(
                (
                    group,
                    display_name(method),
                    [_number(c[key] if c is not None else None, digits) for c in ours],
                )
            )
            if with_paper and method in PAPER_METHODS:
                paper = [_paper(table, method, p, key) for p in table.pegs]
                diff = [c[f"{key}_diff"] if c is not None else None for c in ours]
                out.append((group, f"{display_name(method)} (paper)", [_number(v, digits) for v in paper]))
                out.append(
                    (
                        group,
                        f"{display_name(method)} (ours − paper)",
                        [_number(v, digits, signed=True) for v in diff],
                    )
                )
    group = f"Zero-trial insertion (rate ≥ {ZERO_TRIAL_MARK:.0%}; rate %)"
    for method in methods:
        ours = [_cell(table, method, p) for p in table.pegs]
        cells = []
        for c in ours:
            if c is None:
                cells.append("-")
                continue
            text = f"{_mark(c['zero_trial'], latex)}{newline}{_number(c['zero_trial_rate'])}"
            cells.append(rf"\shortstack{{{text}}}" if latex else text)
        out.append((group, display_name(method), cells))
        if with_paper and method in PAPER_METHODS:
            out.append(
                (
                    group,
                    f"{display_name(method)} (paper)",
                    [_mark(_paper(table, method, p, "zero_trial"), latex) for p in table.pegs],
                )
            )
    return out


def markdown(table: TableI, methods, with_paper: bool, title: str) -> str:
    grid = _grid(table, methods, latex=False, with_paper=with_paper)
    header = "| | | " + " | ".join(table.pegs) + " |"
    rule = "|---|---|" + "---|" * len(table.pegs)
    lines = [f"**{title}**", "", header, rule]
    previous = None
    for group, label, cells in grid:
        lines.append(f"| {group if group != previous else ''} | {label} | " + " | ".join(cells) + " |")
        previous = group
    return "\n".join(lines) + "\n"


def latex(table: TableI, methods, with_paper: bool, title: str) -> str:
    grid = _grid(table, methods, latex=True, with_paper=with_paper)
    spec = "ll" + "c" * len(table.pegs)
    lines = [
        r"% generated by benchmark.analysis; \checkmark needs \usepackage{amssymb}",
        r"\begin{table*}",
        r"\centering",
        rf"\caption{{{_tex(title)}}}",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\hline",
        " & Peg & " + " & ".join(_tex(p) for p in table.pegs) + r" \\",
        r"\hline",
    ]
    previous = None
    for group, label, cells in grid:
        if previous is not None and group != previous:
            lines.append(r"\hline")
        first = _tex(group) if group != previous else ""
        lines.append(
            f"{first} & {_tex(label)} & " + " & ".join(c.replace("−", "$-$") for c in cells) + r" \\"
        )
        previous = group
    lines += [r"\hline", r"\end{tabular}", r"\end{table*}"]
    return "\n".join(lines) + "\n"


def _tex(text: str) -> str:
    return text.replace("%", r"\%").replace("≥", r"$\geq$").replace("−", "$-$").replace("_", r"\_")


def write(results: Results, out_dir: Path) -> tuple[TableI, list[Path]]:
    """``table1.{csv,md,tex}`` (MRPL and PEARL beside the paper) and ``table1_extended.*`` (every method)."""
    table = compute(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, methods, with_paper, title in (
        (
            "table1",
            list(MAIN_METHODS),
            True,
            "Table I (pegs14, simulated): MRPL, PEARL and our MRPL-Privileged, beside the paper's published "
            "numbers",
        ),
        ("table1_extended", table.methods, False, "Table I extended (pegs14, simulated): every method"),
    ):
        chosen = table.rows[table.rows["method"].isin(methods)]
        if not with_paper:
            chosen = chosen.loc[chosen["n_runs"].notna(), _ROW_COLUMNS]
        csv = out_dir / f"{stem}.csv"
        chosen.to_csv(csv, index=False, float_format="%.6g", lineterminator="\n")
        md = out_dir / f"{stem}.md"
        body = markdown(table, methods, with_paper, title) if methods else f"**{title}**\n\nNo results.\n"
        note = _note(table, results, methods)
        md.write_text(body + "\n" + note + "\n", encoding="utf-8")
        tex = out_dir / f"{stem}.tex"
        tex.write_text(
            (latex(table, methods, with_paper, title) if methods else "")
            + "% "
            + note.replace("\n", "\n% ")
            + "\n",
            encoding="utf-8",
        )
        paths += [csv, md, tex]
    return table, paths


def _note(table: TableI, results: Results, methods: list[str]) -> str:
    parts = [HOW, f"Profile {results.profile}."]
    rows = table.rows[table.rows["method"].isin(methods) & table.rows["n_runs"].notna()]
    if rows.empty:
        parts.append("No finished pegs14 cells of these methods: nothing to tabulate.")
    else:
        pooled = rows.groupby("method")[["n_seeds", "n_runs"]].max()
        counts = {(int(r.n_seeds), int(r.n_runs)) for r in pooled.itertuples()}
        if len(counts) == 1:
            seeds, runs = counts.pop()
            parts.append(f"Pooled per peg and method: {seeds} seed(s), {runs} runs (seed x session).")
        else:
            parts.append(
                "Pooled per peg: "
                + "; ".join(
                    f"{display_name(m)} {int(r.n_seeds)} seed(s), {int(r.n_runs)} runs (seed x session)"
                    for m, r in pooled.loc[[m for m in methods if m in pooled.index]].iterrows()
                )
                + "."
            )
    missing = [m for m in methods if m not in table.methods]
    if missing:
        parts.append("Missing (no finished cells): " + ", ".join(display_name(m) for m in missing) + ".")
    if table.missing_pegs and not rows.empty:
        parts.append("Pegs missing: " + ", ".join(table.missing_pegs) + ".")
    parts.append("Paper zero-trial marks shown '?' are not legible in the paper's text available here.")
    return " ".join(parts)
