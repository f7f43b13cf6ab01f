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

from benchmark.analysis.claims.sections import ROLE_WORDS

ROLE_ORDER = tuple(ROLE_WORDS)
"""Rows of the zero-trial table by role, in the order the claims report lists them."""


@dataclass(frozen=True)
class Side:
    """One profile's figures folder and how a column names it."""

    folder: Path
    name: str
    """e.g. "the paper's text (default profile)"."""
    sim_suite: str
    """The suite whose zero-trial rows the column shows (``sim`` or ``sim-authors``)."""
    shown: str
    """The folder as the README names it (``paper_figures/authors``), whatever the working directory."""

    def read(self, name: str) -> pd.DataFrame | None:
        path = self.folder / name
        return pd.read_csv(path, keep_default_na=False) if path.is_file() else None

    def label(self, frame: pd.DataFrame | None) -> str:
        """The column's heading: the side's name, and the suites (reward readings) its file holds."""
        if frame is None or frame.empty:
            return self.name
        held = dict.fromkeys(f"`{row.suite}` ({row.reward})" for row in frame.itertuples(index=False))
        return f"{self.name}: " + ", ".join(held)


AUTHORS_FOLDER = "authors"
"""Where the authors' profile's figures lie inside the default's figures folder (``paper_figures``)."""


def compared(figures: Path) -> tuple[Side, Side]:
    """The two profiles the README compares: the default's figures folder and the authors' inside it."""
    figures = Path(figures)
    authors = f"{figures.name}/{AUTHORS_FOLDER}"
    return (
        Side(figures, "the paper's text (default profile)", "sim", figures.name),
        Side(figures / AUTHORS_FOLDER, "the authors' task (authors profile)", "sim-authors", authors),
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
    return f"{100 * row.success:.0f} % [{100 * row.low:.0f}, {100 * row.high:.0f}] ({row.seeds} seeds)"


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


BLOCKS = {"side-by-side-verdicts": verdicts, "side-by-side-zero-trial": zero_trial}
"""The README blocks this module generates, by marker name."""
