"""The paper's Table I as transcribed in benchmark/data/paper_table1.csv, and the method table."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from benchmark.analysis import methods
from benchmark.analysis.table import load_paper_table

# The paper's text lies in the workspace's shared/ folder, beside the repository (not shipped in it).
PAPER_TEXT = Path(__file__).resolve().parents[3] / "shared" / "paper" / "000_2562b57620349d7b.txt"


def test_paper_table_has_every_peg_for_both_methods():
    paper = load_paper_table()
    assert list(paper[paper["method"] == "mrpl"]["peg"]) == list(methods.PEGS14)
    assert list(paper[paper["method"] == "pearl"]["peg"]) == list(methods.PEGS14)
    assert paper["success_rate"].between(0, 100).all()
    assert paper["insertion_steps"].between(1, 50).all()
    assert paper.loc[paper["method"] == "pearl", "zero_trial"].notna().all()


@pytest.mark.skipif(not PAPER_TEXT.is_file(), reason="the paper's text is not on this machine")
def test_paper_table_matches_the_papers_text():
    """Every number and mark of the transcription against the table rows of the paper's text."""
    lines = PAPER_TEXT.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "TABLE I")
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in lines[start : start + 12]
        if line.startswith("|") and not set(line) <= set("|- ")
    ]
    table = {(r[0] or previous, r[1]): r[2:] for r, previous in _with_group(rows)}
    header = table[("", "Peg")]
    assert header == list(methods.PEGS14)
    paper = load_paper_table().set_index(["method", "peg"])
    mark = {r"\checkmark": True, "X": False, "×": False}
    for group, column in (
        ("Success Rate", "success_rate"),
        ("Insertion Steps", "insertion_steps"),
        ("Zero-trial Insertion", "zero_trial"),
    ):
        for method, name in (("mrpl", "MRPL"), ("pearl", "PEARL [7]")):
            cells = table[(group, name)]
            for peg, cell in zip(header, cells, strict=False):
                expected = mark[cell] if column == "zero_trial" else float(cell)
                assert paper.loc[(method, peg), column] == expected, (method, peg, column)
            for peg in header[len(cells) :]:  # cells the text does not hold are left empty
                assert pd.isna(paper.loc[(method, peg), column]), (method, peg, column)


def _with_group(rows):
    previous = ""
    for row in rows:
        yield row, previous
        previous = row[0] or previous


def test_demonstration_counts_match_the_agents():
    """The registration (which the analysis reads) agrees with what each built agent does."""
    from agents import registry

    for name in methods.METHODS:
        agent = registry.make(name)
        assert int(bool(agent.uses_demonstration)) == methods.demonstrations_used(name), name
        assert bool(getattr(agent, "privileged", False)) == methods.is_privileged(name), name


def test_display_names_and_colours_cover_every_method():
    assert len({methods.color(m) for m in methods.METHODS}) == len(methods.METHODS)
    assert len({methods.marker(m) for m in methods.METHODS}) == len(methods.METHODS)
    for name in methods.METHODS:
        assert methods.line_style(name) == ("--" if methods.is_privileged(name) else "-"), name
    for name in methods.PRIVILEGED:
        assert "privileged" in methods.display_name(name).lower(), name
    assert {"oracle", "oracle-demo", "mrpl-privileged", "mrpl-privileged-nodemo"} <= set(methods.PRIVILEGED)
    assert methods.sort_methods(["he-dg", "zzz", "mrpl"]) == ["mrpl", "he-dg", "zzz"]
    assert re.fullmatch(r"[A-Z]+-0\.6", methods.PEGS_06MM[0])
