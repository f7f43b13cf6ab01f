"""The README's side-by-side of the paper's text and the authors' task, drawn from real logs.

The smoke store's ``sim`` cells stand for the default profile; the cheap methods run on
``sim-authors`` (the authors' task, true-distance reward) stand for the authors' profile. Each
side's claims report writes its CSVs, and the two tables must show each side's own numbers.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from benchmark.analysis import claims, load_results, side_by_side

AUTHORS_GRID = ["--suites", "sim-authors", "--methods", "he-dg", "random-search", "--seeds", "0", "1", "2"]


@pytest.fixture(scope="module")
def figures(smoke_store, grid_runner, tmp_path_factory) -> Path:
    """``<tmp>/figures`` (the smoke store's claims CSVs) with ``authors/`` (the sim-authors run's)."""
    out = tmp_path_factory.mktemp("side_by_side") / "figures"
    claims.write(load_results(smoke_store), out)
    authors_results = tmp_path_factory.mktemp("authors") / "results"
    done = grid_runner(authors_results, AUTHORS_GRID)
    assert done.returncode == 0, done.stderr[-2000:]
    claims.write(load_results(authors_results), out / side_by_side.AUTHORS_FOLDER)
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


def test_a_missing_authors_folder_says_so(figures: Path, tmp_path: Path) -> None:
    alone = tmp_path / "figures"
    alone.mkdir()
    for name in ("verdicts.csv", "zero_trial.csv"):
        (alone / name).write_bytes((figures / name).read_bytes())
    tables = {"verdicts.csv": side_by_side.verdicts(alone), "zero_trial.csv": side_by_side.zero_trial(alone)}
    for name, table in tables.items():
        assert all(
            line.rstrip(" |").endswith(f"not shipped (no figures/authors/{name})") for line in table[2:]
        )
