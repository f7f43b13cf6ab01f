"""Table I (pegs14): success rate, insertion steps and zero-trial insertion per peg, beside the paper's.

The paper: "The results in TABLE I are average performance after the adaptation, where the end of
the adaptation refers to the robot inserting the peg into the hole for the first time." So Table I
measures, per session, the trials *after* its first insertion:

- success rate (%): successful trials / trials after the session's first insertion; a session with
  no insertion counts as failed throughout (all its trials enter as failures), and the caption
  says how many there were;
- insertion steps: mean ``insertion_step`` over the successful trials after the first insertion;
- zero-trial insertion: a check mark when the zero-trial (trial 0) success rate over all seeds and
  sessions of the peg is at least 50 % (a point estimate, as the paper's mark is), the rate beneath.

The all-trials reading (every trial, the zero-trial included) is kept beside it in
``table1_extended`` and the CSVs. Each number is a mean over seeds of the seed's value (its sessions
pooled), and its 95 % CI in the CSV resamples seeds: the trained model is the unit
(``benchmark.analysis.aggregate``). The paper's MRPL zero-trial row has 7 legible marks in the text
available here; they are assigned to the first 7 pegs by position (S-2 to T-2), the rest shown '?'.
The pegs are simulated models of the paper's real pegs, evaluated with the policy trained on the
``sim`` suite without further training, under every grasp-error reading of them
(``suite_roles.peg_readings``); the paper's numbers come from a real robot.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from agents import registry
from agents.registry import PRIVILEGED_MARK
from benchmark.analysis import lineups, roles, suite_roles
from benchmark.analysis.frames import LEGACY_READINGS, Results
from benchmark.analysis.methods import display_name
from benchmark.analysis.percent import CSV_FLOAT_FORMAT
from benchmark.analysis.table_stats import (
    _ROW_COLUMNS,
    PAPER_COLUMNS,
    SESSION_KEYS,
    ZERO_TRIAL_MARK,
    TableI,
    after_first_insertion,
    compute,
    load_paper_table,
)

LEGIBLE_MARKS = 7
"""MRPL's zero-trial marks legible in the paper's text: assigned to the first 7 pegs by position."""
HOW = (
    "Success rate: successful trials / trials after each session's first insertion (the paper's "
    "'average performance after the adaptation'); a session with no insertion counts as failed "
    "throughout. Insertion steps: mean over the successful trials after the first insertion. Each number is "
    "the mean over seeds of the seed's value (its sessions pooled); the CSV adds a 95 % bootstrap CI "
    "over seeds (a t-interval: the trained model as the unit) and the all-trials reading (zero-trial "
    "included). "
    f"Zero-trial: check mark when the trial-0 success rate over all seeds and sessions is >= "
    f"{ZERO_TRIAL_MARK:.0%} (a point estimate), the rate beneath it. The paper's MRPL zero-trial row has "
    f"{LEGIBLE_MARKS} legible marks in its text; they are assigned to the first {LEGIBLE_MARKS} pegs by "
    "position (S-2 to T-2), the others shown '?'. Pegs simulated (Table I's real pegs modelled at their "
    "clearances), policy trained on sim, no further training; the paper's numbers are from a real robot "
    "(3 evaluations per peg)."
)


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


def _paper_methods(table: TableI) -> set[str]:
    """The methods whose published numbers the paper's Table I gives (its CSV's methods)."""
    return set(table.paper["method"])


def _first_rows(frame: pd.DataFrame, where: np.ndarray | None = None) -> dict[tuple, pd.Series]:
    """(method, peg) -> the first row of ``frame`` (among ``where``) with that method and peg."""
    first: dict[tuple, int] = {}
    keys = zip(frame["method"].tolist(), frame["peg"].tolist(), strict=True)
    for position, key in enumerate(keys):
        if key not in first and (where is None or where[position]):
            first[key] = position
    return {key: frame.iloc[position] for key, position in first.items()}


class _Lookup:
    """Our row and the paper's of each (method, peg) of a table, found once for every cell of its grid."""

    def __init__(self, table: TableI):
        self.ours = _first_rows(table.rows, table.rows["n_seeds"].notna().to_numpy())
        self.theirs = _first_rows(table.paper)

    def cell(self, method: str, peg: str):
        """Our row of ``method`` on ``peg``, or None when the store has none."""
        return self.ours.get((method, peg))

    def paper(self, method: str, peg: str, key: str):
        found = self.theirs.get((method, peg))
        return None if found is None else found[key]


GROUPS = (
    ("Success rate (%)", "success_rate", 0),
    ("Insertion steps", "insertion_steps", 1),
)
"""Table I's groups: after each session's first insertion (the paper's rule)."""
EXTENDED_GROUPS = (
    ("Success rate (%), after the first insertion", "success_rate", 0),
    ("Success rate (%), all trials", "success_rate_all", 0),
    ("Insertion steps, after the first insertion", "insertion_steps", 1),
    ("Insertion steps, all trials", "insertion_steps_all", 1),
)
"""Table I extended's groups: the paper's rule and the all-trials reading beside it."""


def _grid(table: TableI, methods, latex: bool, with_paper: bool) -> list[tuple[str, str, list[str]]]:
    """Rows (group, row label, one cell per peg) in the paper's layout."""
    out = []
    found = _Lookup(table)
    newline = r"\\" if latex else "<br>"
    for group, key, digits in GROUPS if with_paper else EXTENDED_GROUPS:
        for method in methods:
            ours = [found.cell(method, p) for p in table.pegs]
            out.append(
                (
                    group,
                    display_name(method),
                    [_number(c[key] if c is not None else None, digits) for c in ours],
                )
            )
            if with_paper and method in _paper_methods(table):
                paper = [found.paper(method, p, key) for p in table.pegs]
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
        ours = [found.cell(method, p) for p in table.pegs]
        cells = []
        for c in ours:
            if c is None:
                cells.append("-")
                continue
            text = f"{_mark(c['zero_trial'], latex)}{newline}{_number(c['zero_trial_rate'])}"
            cells.append(rf"\shortstack{{{text}}}" if latex else text)
        out.append((group, display_name(method), cells))
        if with_paper and method in _paper_methods(table):
            out.append(
                (
                    group,
                    f"{display_name(method)} (paper)",
                    [_mark(found.paper(method, p, "zero_trial"), latex) for p in table.pegs],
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
    """``table1.{csv,md,tex}`` (the paper's pegs: MRPL and PEARL beside the paper) and
    ``table1_extended.*`` (every method on every grasp reading, with the all-trials reading and the
    bracket row)."""
    computed: dict[str, TableI] = {}

    def reading_of(suite: str) -> TableI:  # each reading computed once, however often it is shown
        if suite not in computed:
            computed[suite] = compute(results, suite=suite)
        return computed[suite]

    table, stand_in = _shown_reading(reading_of)
    out_dir.mkdir(parents=True, exist_ok=True)
    methods = list(lineups.TABLE_I) + [m for m in lineups.TABLE_I_WHERE_RUN if m in table.methods]
    theirs = ", ".join(display_name(m) for m in methods if m in _paper_methods(table))
    ours = ", ".join(
        display_name(m).removesuffix(PRIVILEGED_MARK) for m in methods if m not in _paper_methods(table)
    )
    title = (
        f"Table I ({table.suite}, simulated: {suite_roles.description(table.suite)}): {theirs} and our "
        f"{ours}, beside the paper's published numbers"
    )
    csv = out_dir / "table1.csv"
    table.rows[table.rows["method"].isin(methods)].to_csv(
        csv, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n"
    )
    note = stand_in + _note(table, results, methods)
    body = markdown(table, methods, True, title)
    md = out_dir / "table1.md"
    table = dataclasses.replace(table, markdown=body + "\n" + note + "\n")
    md.write_text(table.markdown, encoding="utf-8")
    tex = out_dir / "table1.tex"
    tex.write_text(latex(table, methods, True, title) + _tex_note(note), encoding="utf-8")
    readings = [reading_of(s) for s in suite_roles.peg_readings()]
    return table, [csv, md, tex, *_write_extended(readings, results, out_dir)]


def _shown_reading(reading_of) -> tuple[TableI, str]:
    """The reading Table I shows (``reading_of``: suite -> its ``TableI``): the paper's pegs, or, when
    they have no finished cells, the first other grasp reading that has, with the note saying so."""
    table = reading_of(suite_roles.paper_pegs())
    stand_in = ""
    paper_reading, *others = suite_roles.peg_readings()
    for other in others if not table.methods else ():
        # Results made before pegs14's grasp followed the clearance hold only the loose reading: the
        # table shows the first other reading they hold, titled as such, rather than a grid of dashes.
        reading = reading_of(other)
        if reading.methods:
            table = reading
            stand_in = (
                f"The `{paper_reading}` reading ({suite_roles.description(paper_reading)}) has no finished "
                f"cells in these results; this table shows the `{reading.suite}` reading instead. "
            )
            break
    return table, stand_in


def _write_extended(readings: list[TableI], results: Results, out_dir: Path) -> list[Path]:
    """``table1_extended.{csv,md,tex}``: every method of each grasp reading in ``readings``."""
    frames, mds, texs = [], [], []
    for reading in readings:
        title = (
            f"Table I extended ({reading.suite}, simulated: {suite_roles.description(reading.suite)}): "
            "every method"
        )
        frames.append(reading.rows.loc[reading.rows["n_seeds"].notna(), _ROW_COLUMNS])
        if not reading.methods:
            mds.append(f"**{title}**\n\nNot run: no finished `{reading.suite}` cells in these results.\n")
            texs.append(f"% {title}: not run\n")
            continue
        note = _note(reading, results, reading.methods, bracket=True)
        mds.append(markdown(reading, reading.methods, False, title) + "\n" + note + "\n")
        texs.append(latex(reading, reading.methods, False, title) + _tex_note(note))
    csv_ext = out_dir / "table1_extended.csv"
    pd.concat(frames, ignore_index=True).to_csv(
        csv_ext, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n"
    )
    md_ext = out_dir / "table1_extended.md"
    md_ext.write_text("\n".join(mds), encoding="utf-8")
    tex_ext = out_dir / "table1_extended.tex"
    tex_ext.write_text("".join(texs), encoding="utf-8")
    return [csv_ext, md_ext, tex_ext]


def _tex_note(note: str) -> str:
    return "% " + note.replace("\n", "\n% ") + "\n"


def _note(table: TableI, results: Results, methods: list[str], bracket: bool = False) -> str:
    parts = [HOW, f"Profile {results.profile}.", results.reward_caption([table.suite])]
    rows = table.rows[table.rows["method"].isin(methods) & table.rows["n_seeds"].notna()]
    if rows.empty:
        parts.append(
            f"Not run: no finished {table.suite} cells of these methods ('-' in every cell of ours)."
        )
    else:
        parts += _pooling_notes(rows, results, methods)
    missing = [m for m in methods if m not in table.methods]
    if missing:
        parts.append("Missing (no finished cells): " + ", ".join(display_name(m) for m in missing) + ".")
    if bracket:
        bracket = next(iter(roles.untrained_brackets(registry.builtin_names())), None)
        name = display_name(bracket) if bracket else "the bracket row"
        if bracket in table.methods:
            parts.append(
                f"{name}: the bracket row, a straight-down insertion aimed at the true hole and not told the "
                "grasp error (what perfect vision plus the demonstration allow)."
            )
        else:
            parts.append(
                f"{name} (the bracket row, aimed at the true hole, not told the grasp error): not run."
            )
    relabelled = [p for p in results.relabelled if LEGACY_READINGS.get(p.parent.parent.name) == table.suite]
    if relabelled:
        folder = relabelled[0].parent.parent.name
        parts.append(
            f"{len(relabelled)} cells of `{folder}/` record no grasp reading (made before its grasp error "
            f"followed the clearance, with +-1 mm / +-1 deg): read as {table.suite}."
        )
    if table.missing_pegs and not rows.empty:
        parts.append("Pegs missing: " + ", ".join(table.missing_pegs) + ".")
    return " ".join(parts)


def _pooling_notes(rows: pd.DataFrame, results: Results, methods: list[str]) -> list[str]:
    """The note's sentences on what ``rows`` (our finished cells) pool: seeds and sessions per method,
    the cells resting on fewer seeds than the profile's, and the sessions with no insertion."""
    parts: list[str] = []
    pooled = rows.groupby("method")[["n_seeds", "n_sessions"]].max()
    counts = {(int(r.n_seeds), int(r.n_sessions)) for r in pooled.itertuples()}
    if len(counts) == 1:
        seeds, sessions = counts.pop()
        parts.append(f"Pooled per peg and method: {seeds} seed(s), {sessions} sessions in all.")
    else:
        parts.append(
            "Pooled per peg: "
            + "; ".join(
                f"{display_name(m)} {int(r.n_seeds)} seed(s), {int(r.n_sessions)} sessions"
                for m, r in pooled.loc[[m for m in methods if m in pooled.index]].iterrows()
            )
            + "."
        )
    expected = results.profile_seeds()
    short = [
        f"{display_name(r.method)} {r.peg} ({what} {int(n)} seed{'s' if int(n) != 1 else ''})"
        for r in rows.itertuples()
        for what, n in (("all numbers from", r.n_seeds), ("insertion steps from", r.n_seeds_steps))
        if np.isfinite(n)
        and int(n) < expected
        and (what != "insertion steps from" or np.isfinite(r.insertion_steps))
    ]
    if short:
        parts.append(f"Cells resting on fewer than the profile's {expected} seeds: " + ", ".join(short) + ".")
    failed = rows.groupby("method")["n_sessions_no_insertion"].sum()
    total = rows.groupby("method")["n_sessions"].sum()
    parts.append(
        "Sessions with no insertion (failed throughout), of all sessions over the pegs: "
        + ", ".join(
            f"{display_name(m)} {int(failed[m])} of {int(total[m])}" for m in methods if m in failed.index
        )
        + "."
    )
    return parts


__all__ = [
    "PAPER_COLUMNS",
    "SESSION_KEYS",
    "ZERO_TRIAL_MARK",
    "TableI",
    "after_first_insertion",
    "compute",
    "load_paper_table",
    "markdown",
    "latex",
    "write",
]
