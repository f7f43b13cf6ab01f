"""Every result percentage the README and the docs pages quote comes from a shipped file: a generated
block, or a file the paragraph cites.

The generated blocks (``benchmark.analysis.readme``) are copies of ``paper_figures/``; the prose
around them quotes numbers too. In the README and the pages that report results (``PAGES``), every
percentage must be found either in a generated block of any of them or in a shipped file that its
own paragraph cites (a path under ``results/`` or ``paper_figures/`` in backticks; a paragraph under
a lead, a bold-lead paragraph or a heading, such as a list of bullets, also reads the lead's): as
the same number in a Markdown or text file, or as a value of a CSV or JSON file that rounds to it
(as a fraction x 100 or as it stands). Bounds a test or a rule sets ("at least 70 %", "threshold
65 %") are not measurements and are skipped; so are the paragraphs on timings (``TIMINGS``) and the
timings page (``docs/performance.md``), which no results log holds.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

from benchmark.analysis import readme

REPO = Path(__file__).resolve().parents[2]
PAGES = (
    "README.md",
    "docs/results.md",
    "docs/verdict.md",
    "docs/extensions.md",
    "docs/differences.md",
    "docs/point_robot.md",
)
"""The documents that report results, each read whole."""
TIMINGS = ("**Five seeds**", "**The paper profile's cost**", "**Batched stepping**", "**Cost per peg**")
"""Paragraphs (up to the next bold lead) of measured timings, which no results log holds."""
BOUND_WORDS = ("at least", "threshold", "bar", ">=", "≥", "under", "within", "at most", "above")
PERCENT = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)(?: ?%|(?=(?:, \d+(?:\.\d+)?)*,? (?:and )?\d+(?:\.\d+)? ?%))")
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")
CITED = re.compile(r"`((?:results|paper_figures)/[^`\s]*)`")


def _without_blocks(text: str) -> tuple[str, str]:
    """(the document without its generated blocks, the blocks' text)."""
    blocks = []
    for name in readme.block_names(text):
        begin, end = readme.markers(name)
        head, rest = text.split(begin, 1)
        block, tail = rest.split(end, 1)
        blocks.append(block)
        text = head + tail
    return text, "\n".join(blocks)


def _paragraphs(section: str) -> list[tuple[str, str]]:
    """(paragraph, the bold-lead paragraph it follows) for every paragraph of ``section`` outside the
    timings: a lead paragraph names its results folder, the paragraphs (bullets) under it quote it."""
    paragraphs, timing, lead_text = [], False, ""
    for paragraph in re.split(r"\n\s*\n", section):
        lead = paragraph.lstrip()
        if lead.startswith(("**", "#")):
            timing, lead_text = lead.startswith(TIMINGS), paragraph
        if not timing:
            paragraphs.append((paragraph, lead_text))
    return paragraphs


@cache
def _file_numbers(path: Path) -> tuple[set[str], list[float]]:
    text = path.read_text(encoding="utf-8", errors="replace")
    tokens = set(NUMBER.findall(text))
    values = [float(t) for t in tokens] if path.suffix in (".csv", ".json") else []
    return tokens, values


def _files(cited: str, root: Path) -> list[Path]:
    path = root / cited.rstrip("/")
    if path.is_file():
        return [path]
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.suffix in (".csv", ".json", ".md", ".txt"))
    return []


def _found(number: str, sources: list[Path], blocks: set[str]) -> bool:
    if number in blocks:
        return True
    digits = len(number.split(".")[1]) if "." in number else 0
    target = float(number)
    for path in sources:
        tokens, values = _file_numbers(path)
        if number in tokens:
            return True
        if any(round(100 * v, digits) == target or round(v, digits) == target for v in values):
            return True
    return False


@cache
def _all_block_numbers(root: Path = REPO) -> frozenset[str]:
    """The numbers of every generated block of every document: what a page may quote from another."""
    texts = [_without_blocks(p.read_text(encoding="utf-8"))[1] for p in readme.documents(root)]
    return frozenset(NUMBER.findall("\n".join(texts)))


def _unbacked(text: str, root: Path = REPO) -> list[tuple[str, str]]:
    prose, blocks = _without_blocks(text)
    block_numbers = set(NUMBER.findall(blocks)) | _all_block_numbers()
    missing = []
    for section in [prose]:
        for paragraph, lead in _paragraphs(section):
            cited = CITED.findall(paragraph) + CITED.findall(lead)
            sources = [f for path in cited for f in _files(path, root)]
            for match in PERCENT.finditer(paragraph):
                before = paragraph[max(0, match.start() - 14) : match.start()].lower()
                if any(word in before for word in BOUND_WORDS):
                    continue
                if not _found(match.group(1), sources, block_numbers):
                    context = paragraph[max(0, match.start() - 60) : match.end() + 20].replace("\n", " ")
                    missing.append((match.group(1), context))
    return missing


@pytest.mark.parametrize("page", PAGES)
def test_every_result_percentage_comes_from_a_shipped_file(page):
    missing = _unbacked((REPO / page).read_text(encoding="utf-8"))
    assert not missing, f"{page} percentages no shipped file backs:\n" + "\n".join(
        f"  {number} %: ...{context}..." for number, context in missing
    )


def test_a_typed_number_is_caught(tmp_path):
    """The check fails on a number that no block and no cited file holds, and passes once the paragraph
    cites a shipped CSV that holds it as a fraction."""
    text = (REPO / "docs" / "verdict.md").read_text(encoding="utf-8")
    heading = "## So the verdict\n"
    typed = text.replace(heading, heading + "\nMRPL inserts on 12.3 % of the pegs.\n", 1)
    assert [n for n, _ in _unbacked(typed)].count("12.3") == 1
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "x.csv").write_text("method,value\nmrpl,0.123\n", encoding="utf-8")
    cited = text.replace(heading, heading + "\nMRPL inserts on 12.3 % of the pegs (`results/x.csv`).\n", 1)
    assert "12.3" not in [n for n, _ in _unbacked(cited, tmp_path)]


@pytest.mark.parametrize("number", ["76.7", "63.3", "43.0", "40.7", "92.5"])
def test_the_unbacked_readings_are_gone(number):
    for page in PAGES:
        prose, _ = _without_blocks((REPO / page).read_text(encoding="utf-8"))
        assert f"{number} %" not in prose, page
