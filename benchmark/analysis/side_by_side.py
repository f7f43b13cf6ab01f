"""The paper's claims and every method's zero-trial success on two profiles, side by side.

The default profile runs the paper's text (``sim``, ``pegs14``: the reward -||s|| a real robot can
compute); the ``authors`` profile runs the task of the authors' released code (``sim-authors``: their
constant noise and the true-distance reward, which leaks the goal). Each figures folder writes its
verdicts and zero-trial rows as CSV (``verdicts.csv``, ``zero_trial.csv``, from
``benchmark.analysis.claims``); this module reads the two and writes the README's two side-by-side
tables, so every number in them comes from the shipped logs. A folder that does not exist (the
authors' results not yet shipped) gives a column saying so, not an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from benchmark.analysis import lineups, suite_roles
from benchmark.analysis.claims.sections import ROLE_WORDS
from benchmark.analysis.methods import display_name
from benchmark.analysis.percent import percent

ROLE_ORDER = tuple(ROLE_WORDS)
"""Rows of the zero-trial table by role, in the order the claims report lists them."""


@dataclass(frozen=True)
class Side:
    """One profile's figures folder and how a column names it."""

    folder: Path
    name: str
    """e.g. "the paper's text (default profile)"."""
    sim_suite: str
    """The suite whose zero-trial rows the column shows (``suite_roles.paper_sim`` or ``authors_task``)."""
    shown: str
    """The folder as the README names it (``paper_figures/authors``), whatever the working directory."""

    def read(self, name: str) -> pd.DataFrame | None:
        path = self.folder / name
        return pd.read_csv(path, keep_default_na=False) if path.is_file() else None

    def label(self, frame: pd.DataFrame | None) -> str:
        """The column's heading: the side's name, and the suites (reward readings) its file holds."""
        if frame is None or frame.empty:
            return self.name
        held = dict.fromkeys(
            f"`{row.suite}` ({row.reward or 'not run'})" for row in frame.itertuples(index=False)
        )
        return f"{self.name}: " + ", ".join(held)


AUTHORS_FOLDER = "authors"
"""Where the authors' profile's figures lie inside the default's figures folder (``paper_figures``)."""


def compared(figures: Path) -> tuple[Side, Side]:
    """The two profiles the README compares: the default's figures folder and the authors' inside it."""
    figures = Path(figures)
    authors = f"{figures.name}/{AUTHORS_FOLDER}"
    return (
        Side(figures, "the paper's text (default profile)", suite_roles.paper_sim(), figures.name),
        Side(
            figures / AUTHORS_FOLDER,
            "the authors' task (authors profile)",
            suite_roles.authors_task(),
            authors,
        ),
    )


def _missing(side: Side, name: str) -> str:
    """'not shipped (no paper_figures/authors/verdicts.csv)'."""
    return f"not shipped (no {side.shown}/{name})"


def _verdict_cells(frame: pd.DataFrame | None) -> dict[str, str]:
    """Claim text -> that side's verdicts, one per reading it holds ("`sim`: refuted")."""
    if frame is None:
        return {}
    cells: dict[str, list[str]] = {}
    for row in frame.itertuples(index=False):
        cells.setdefault(row.text, []).append(f"`{row.suite}`: {row.verdict}")
    return {text: "; ".join(parts) for text, parts in cells.items()}


def verdicts(figures: Path) -> list[str]:
    """The README's table: each of the paper's claims, its verdict on each side (``compared(figures)``)."""
    sides = list(compared(figures))
    frames = [s.read("verdicts.csv") for s in sides]
    claims: list[str] = []
    for frame in frames:
        if frame is not None:
            claims += [c for c in dict.fromkeys(frame["text"]) if c not in claims]
    cells = [_verdict_cells(frame) for frame in frames]
    lines = [
        "| claim | " + " | ".join(s.label(f) for s, f in zip(sides, frames, strict=True)) + " |",
        "|---|" + "---|" * len(sides),
    ]
    for claim in claims:
        shown = [
            own.get(claim, "not run") if frame is not None else _missing(side, "verdicts.csv")
            for own, frame, side in zip(cells, frames, sides, strict=True)
        ]
        lines.append(f"| {claim} | " + " | ".join(shown) + " |")
    if not claims:
        lines.append(
            "| (no verdicts shipped) | " + " | ".join(_missing(s, "verdicts.csv") for s in sides) + " |"
        )
    return lines


def _percent(row) -> str:
    return f"{percent(row.success)} % [{percent(row.low)}, {percent(row.high)}] ({row.seeds} seeds)"


def zero_trial(figures: Path) -> list[str]:
    """The README's table: every method's zero-trial success on each side's ``sim`` reading, with its
    95 % t-interval over seeds, methods by role (a method one side lacks reads "not run")."""
    sides = list(compared(figures))
    frames = [s.read("zero_trial.csv") for s in sides]
    rows: dict[str, tuple[str, str, list[str]]] = {}
    for index, (frame, side) in enumerate(zip(frames, sides, strict=True)):
        if frame is None:
            continue
        for row in frame[frame["suite"] == side.sim_suite].itertuples(index=False):
            _, _, cells = rows.setdefault(row.method, (row.role, row.display_name, ["not run"] * len(sides)))
            cells[index] = _percent(row)
    for index, (frame, side) in enumerate(zip(frames, sides, strict=True)):
        if frame is None:
            for _, _, cells in rows.values():
                cells[index] = _missing(side, "zero_trial.csv")
    lines = [
        "| role | method | "
        + " | ".join(
            s.label(None if f is None else f[f["suite"] == s.sim_suite])
            for s, f in zip(sides, frames, strict=True)
        )
        + " |",
        "|---|---|" + "---|" * len(sides),
    ]
    order = {role: i for i, role in enumerate(ROLE_ORDER)}
    listed = sorted(rows.items(), key=lambda item: order.get(item[1][0], len(order)))
    for _, (role, name, cells) in listed:
        lines.append(f"| {ROLE_WORDS.get(role, role)} | {name} | " + " | ".join(cells) + " |")
    return lines


def _points(value: float) -> str:
    """A difference in percentage points, signed ('+14', '-3')."""
    return percent(value, signed=True)


def _difference(row) -> str:
    """'+14 [+6, +23] (above)': a difference of zero-trial success with its interval and reading."""
    return f"{_points(row.difference)} [{_points(row.low)}, {_points(row.high)}] ({row.reading})"


def _gain(row) -> str:
    """'MRPL -14 [-33, +5]'; a gain on too few seeds for an interval says so."""
    name, gain = display_name(row.method), _points(row.gain)
    if pd.isna(row.gain_low):
        return f"{name} {gain} (no interval: {row.n_seeds} seed)"
    return f"{name} {gain} [{_points(row.gain_low)}, {_points(row.gain_high)}]"


FINDINGS_FILES = ("zero_trial.csv", "zero_trial_against.csv", "gains.csv")
"""What the verdict table reads of each side's figures folder, in the order it reads them."""
FINDINGS_ROWS = {
    "learn": "Learned methods that gain over their own start (eval success, iteration 0 to the last two "
    "evaluations, in points; the interval over seeds lies above 0)",
    "flat": "Learned methods with no gain shown (the interval reaches 0 or below)",
    "probe": "HE-Probe (learns nothing: four probing steps, then the goal solved from the rewards), "
    "zero-trial success",
    "real": "The best three at zero trial that a real robot could run",
    "bracket": "What simulator knowledge reaches: the best three privileged brackets at zero trial",
}
"""The verdict table's questions, by key; each method of ``lineups.FINDINGS`` gets its row after "flat"."""


def _method_question(method: str) -> str:
    note = dict(lineups.FINDINGS_NOTES).get(method, "")
    return f"{display_name(method)}{note} at zero trial minus each baseline (points)"


def _gain_cells(gains: pd.DataFrame) -> dict[str, str]:
    """'learn' and 'flat': the learned methods whose gain interval lies above 0, and the others."""
    gains = gains.copy()
    for column in ("gain", "gain_low", "gain_high"):
        gains[column] = pd.to_numeric(gains[column], errors="coerce")
    gains = gains[gains["gain"].notna()]
    if gains.empty:
        return dict.fromkeys(("learn", "flat"), "no learned method run")
    rising = gains["gain_low"] > 0
    return {
        key: ", ".join(_gain(r) for r in gains[keep].itertuples(index=False)) or "none"
        for key, keep in (("learn", rising), ("flat", ~rising))
    }


def _against_cell(against: pd.DataFrame, method: str) -> str:
    """'Random search: +25 [+17, +34] (above); HE-DG: ...': ``method`` minus each baseline."""
    rows = against[against["method"] == method].itertuples(index=False)
    return "; ".join(f"{display_name(r.reference)}: {_difference(r)}" for r in rows) or "not run"


def _probe_cell(zero: pd.DataFrame, against: pd.DataFrame) -> str:
    probe = zero[zero["method"] == lineups.PROBE]
    if probe.empty:
        return "not run"
    versus = against[(against["method"] == lineups.PROBE) & (against["reference"] == lineups.SEARCH_BASELINE)]
    return _percent(next(probe.itertuples(index=False))) + "".join(
        f"; minus random search {_difference(r)}" for r in versus.itertuples(index=False)
    )


def _best(zero: pd.DataFrame, privileged: bool) -> str:
    """The three highest zero-trial successes among the brackets (``privileged``) or the others."""
    shown = zero[(zero["role"] == "bracket") == privileged]
    shown = shown.sort_values("success", ascending=False, kind="stable").head(3)
    return ", ".join(f"{r.display_name} {_percent(r)}" for r in shown.itertuples(index=False)) or "not run"


def _findings_cells(side: Side, methods: tuple[str, ...]) -> dict[str, str]:
    """One side's answers to ``findings``' questions, each drawn from its figures folder's CSVs."""
    frames = [side.read(name) for name in FINDINGS_FILES]
    for name, frame in zip(FINDINGS_FILES, frames, strict=True):
        if frame is None:
            return dict.fromkeys([*FINDINGS_ROWS, *methods], _missing(side, name))
    zero, against, gains = (frame[frame["suite"] == side.sim_suite] for frame in frames)
    return {
        **_gain_cells(gains),
        **{method: _against_cell(against, method) for method in methods},
        "probe": _probe_cell(zero, against),
        "real": _best(zero, privileged=False),
        "bracket": _best(zero, privileged=True),
    }


def findings(figures: Path, methods: tuple[str, ...] = lineups.FINDINGS) -> list[str]:
    """The README's verdict table: on each side, which methods learn at all, where ``methods`` (MRPL
    and our extension) stand against random search, HE-DG and the spiral, what the probe shows and
    what the privileged brackets reach, every number from that side's figures folder."""
    sides = list(compared(figures))
    answers = [_findings_cells(side, methods) for side in sides]
    questions = list(FINDINGS_ROWS.items())
    at = [key for key, _ in questions].index("flat") + 1
    questions[at:at] = [(method, _method_question(method)) for method in methods]
    lines = [
        "| question | " + " | ".join(f"{s.name}: `{s.sim_suite}`" for s in sides) + " |",
        "|---|" + "---|" * len(sides),
    ]
    for key, question in questions:
        lines.append(f"| {question} | " + " | ".join(a[key] for a in answers) + " |")
    return lines


BLOCKS = {
    "side-by-side-verdicts": verdicts,
    "side-by-side-zero-trial": zero_trial,
    "side-by-side-findings": findings,
}
"""The README blocks this module generates, by marker name."""
