"""The README reads as a front door, and no page of the documentation points where a reader cannot go.

A newcomer reads the README's first screen: the pitch, the figure and the commands must stand in
it. Its tables and paragraphs stay short enough to read (``MAX_CELL_WORDS``, ``MAX_PARAGRAPH_WORDS``),
generated blocks included. No text refers to an issue number, which a reader of the repository
cannot open, and every link to a page of the repository reaches a file and, where it names one, a
heading of it.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from benchmark.analysis import readme

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
MAX_LINES = 250
FIRST_SCREEN = 40
MAX_CELL_WORDS = 40
MAX_PARAGRAPH_WORDS = 120
ISSUE_REFERENCE = re.compile(r"\bissues? ?#?\d+|\bthe issue's\b|#\d{1,4}\b", re.IGNORECASE)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _outside_code(text: str) -> list[str]:
    lines, fenced = [], False
    for line in text.split("\n"):
        if line.startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(line)
    return lines


def table_cells(text: str) -> list[str]:
    """Every cell of every Markdown table outside code fences."""
    cells = []
    for line in _outside_code(text):
        if line.startswith("|") and not re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", line):
            cells += [c.strip() for c in line.strip().strip("|").split("|")]
    return cells


def paragraphs(text: str) -> list[str]:
    """Prose paragraphs outside code fences and tables; each list item is a paragraph of its own."""
    out, current = [], []
    for line in [*_outside_code(text), ""]:
        starts_item = re.match(r"\s*(?:[-*]|\d+\.) ", line)
        if not line.strip() or line.startswith(("|", "#", "<!--", "![")) or starts_item:
            if current:
                out.append(" ".join(current))
            current = [line] if starts_item else []
            continue
        current.append(line)
    return out


def words(text: str) -> int:
    return len(text.split())


def long_cells(text: str) -> list[str]:
    return [c for c in table_cells(text) if words(c) > MAX_CELL_WORDS]


def long_paragraphs(text: str) -> list[str]:
    return [p for p in paragraphs(text) if words(p) > MAX_PARAGRAPH_WORDS]


def test_the_readme_is_short_and_opens_with_the_figure_and_the_commands() -> None:
    lines = README.read_text(encoding="utf-8").split("\n")
    assert len(lines) <= MAX_LINES + 1, f"README has {len(lines)} lines (at most {MAX_LINES})"
    first = "\n".join(lines[:FIRST_SCREEN])
    assert "![" in first and "paper_figures/hero.png" in first
    for command in ("tox -e test", "tox -e reproduce", "python -m benchmark run --profile smoke"):
        assert command in first, f"{command!r} is not within the README's first {FIRST_SCREEN} lines"


def test_no_readme_table_cell_or_paragraph_is_too_long() -> None:
    text = README.read_text(encoding="utf-8")
    assert not long_cells(text), f"cells over {MAX_CELL_WORDS} words: {long_cells(text)}"
    assert not long_paragraphs(text), f"paragraphs over {MAX_PARAGRAPH_WORDS} words: {long_paragraphs(text)}"


def test_a_long_cell_or_paragraph_is_caught() -> None:
    text = README.read_text(encoding="utf-8")
    cell = "| claim | " + "word " * (MAX_CELL_WORDS + 1) + "| x |\n"
    assert len(long_cells(text + "\n" + cell)) == 1
    paragraph = "\n\n" + ("word " * 12 + "\n") * 11
    assert len(long_paragraphs(text + paragraph)) == 1
    assert not long_paragraphs(text + "\n\n" + ("word " * 12 + "\n") * 9)


@pytest.mark.parametrize("document", readme.documents(REPO), ids=lambda p: p.relative_to(REPO).as_posix())
def test_no_text_refers_to_an_issue_number(document: Path) -> None:
    found = ISSUE_REFERENCE.findall(document.read_text(encoding="utf-8"))
    assert not found, f"{document.relative_to(REPO)} refers to issues a reader cannot open: {found}"


def test_an_issue_reference_is_caught() -> None:
    for text in ("as issue 22 showed", "the issue's bar", "see #41", "Issue 30 measured"):
        assert ISSUE_REFERENCE.search(text), text
    assert not ISSUE_REFERENCE.search("Fig. 4 and Table I; 5 seeds, 20 tasks")


def _anchors(page: Path) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation dropped, spaces as hyphens."""
    anchors = set()
    for line in _outside_code(page.read_text(encoding="utf-8")):
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            anchors.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return anchors


@pytest.mark.parametrize("document", readme.documents(REPO), ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_link_into_the_repository_resolves(document: Path) -> None:
    broken = []
    for target in LINK.findall(document.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        page = (document.parent / path).resolve() if path else document
        if not page.exists():
            broken.append(target)
        elif anchor and page.suffix == ".md" and anchor not in _anchors(page):
            broken.append(target)
    assert not broken, f"{document.relative_to(REPO)} links nowhere: {broken}"
