"""The README's side-by-side of the paper's text and the authors' task, drawn from real logs.

The smoke store's ``sim`` cells stand for the default profile; the cheap methods run on
``sim-authors`` (the authors' task, true-distance reward) stand for the authors' profile. Each
side's claims report writes its CSVs, and the two tables must show each side's own numbers.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from benchmark.analysis import claims, load_results, sensitivity, side_by_side

AUTHORS_GRID = ["--suites", "sim-authors", "--methods", "he-dg", "random-search", "--seeds", "0", "1", "2"]


@pytest.fixture(scope="module")
def figures(smoke_store, grid_runner, tmp_path_factory) -> Path:
    """``<tmp>/figures`` (the smoke store's claims CSVs) with ``authors/`` (the sim-authors run's)."""
    out = tmp_path_factory.mktemp("side_by_side") / "figures"
    claims.write(load_results(smoke_store), out)
    sensitivity.write(load_results(smoke_store), out)
    authors_results = tmp_path_factory.mktemp("authors") / "results"
    done = grid_runner(authors_results, AUTHORS_GRID)
    assert done.returncode == 0, done.stderr[-2000:]
    claims.write(load_results(authors_results), out / side_by_side.AUTHORS_FOLDER)
    sensitivity.write(load_results(authors_results), out / side_by_side.AUTHORS_FOLDER)
    return out


def test_each_side_shows_its_own_zero_trial_rows(figures: Path) -> None:
    lines = side_by_side.zero_trial(figures)
    text = pd.read_csv(figures / "zero_trial.csv")
    authors = pd.read_csv(figures / "authors" / "zero_trial.csv")
    assert set(authors["suite"]) == {"sim-authors"}
    hedg = [line for line in lines if "| HE-DG |" in line]
    assert len(hedg) == 1
    cells = [c.strip() for c in hedg[0].strip("|").split("|")]
    for frame, cell in ((text, cells[2]), (authors, cells[3])):
        row = frame[(frame["method"] == "he-dg") & frame["suite"].isin(["sim", "sim-authors"])].iloc[0]
        assert cell.startswith(f"{100 * row.success:.0f} % [{100 * row.low:.0f}, {100 * row.high:.0f}]")
        assert cell.endswith("(3 seeds)")
    maml = [line for line in lines if "| MAML |" in line]
    assert maml and maml[0].rstrip(" |").endswith("not run")  # MAML ran on sim only


def test_verdicts_name_each_sides_reading(figures: Path) -> None:
    lines = side_by_side.verdicts(figures)
    assert lines[0].startswith("| claim | the paper's text") and "`sim-authors`" in lines[0]
    body = "\n".join(lines[2:])
    assert "`sim`: " in body and "`sim-authors`: " in body
    assert len(lines) - 2 == len(pd.read_csv(figures / "verdicts.csv")["claim"].unique())


def _findings(figures: Path, methods: tuple[str, ...]) -> dict[str, list[str]]:
    """The verdict table's rows by question, each its cells (one per side)."""
    rows = {}
    for line in side_by_side.findings(figures, methods)[2:]:
        question, *cells = [c.strip() for c in line.strip("|").split("|")]
        rows[question] = cells
    return rows


def test_the_verdict_table_reads_each_sides_differences(figures: Path) -> None:
    # The smoke store's learned methods with enough seeds stand for MRPL: MAML (3 seeds)
    rows = _findings(figures, ("maml",))
    assert len(rows) == len(side_by_side.FINDINGS_ROWS) + 1
    against = pd.read_csv(figures / "zero_trial_against.csv")
    maml = against[(against["suite"] == "sim") & (against["method"] == "maml")]
    assert set(maml["reference"]) >= {"random-search", "he-dg"}
    question = next(q for q in rows if q.startswith("MAML"))
    text, authors = rows[question]
    for row in maml.itertuples(index=False):
        low, high = f"{100 * row.low:+.0f}", f"{100 * row.high:+.0f}"
        assert f"{100 * row.difference:+.0f} [{low}, {high}] ({row.reading})" in text
    assert authors == "not run"  # the authors' stand-in ran two baselines, no learned method
    # The best a real robot could run on each side is that side's top zero-trial row
    best = rows[side_by_side.FINDINGS_ROWS["real"]]
    for cell, folder in zip(best, (figures, figures / "authors"), strict=True):
        table = pd.read_csv(folder / "zero_trial.csv")
        table = table[(table["role"] != "bracket") & table["suite"].isin(["sim", "sim-authors"])]
        top = table.sort_values("success", ascending=False, kind="stable").iloc[0]
        assert cell.startswith(f"{top.display_name} {100 * top.success:.0f} %")


def test_a_missing_authors_folder_says_so(figures: Path, tmp_path: Path) -> None:
    alone = tmp_path / "figures"
    alone.mkdir()
    for name in ("verdicts.csv", "zero_trial.csv", "zero_trial_against.csv", "gains.csv"):
        (alone / name).write_bytes((figures / name).read_bytes())
    tables = [
        ("verdicts.csv", side_by_side.verdicts(alone)),
        ("zero_trial.csv", side_by_side.zero_trial(alone)),
        ("zero_trial.csv", side_by_side.findings(alone)),  # the first file it reads
    ]
    for name, table in tables:
        assert all(
            line.rstrip(" |").endswith(f"not shipped (no figures/authors/{name})") for line in table[2:]
        )
