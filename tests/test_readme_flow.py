"""The README's commands, as written and in its order, in a scratch copy of the checkout's layout.

The scratch folder holds what a fresh checkout holds that these commands touch (``results/reference``
and ``paper_figures``), and every command runs with it as the working directory, exactly as typed
in the README: ``run --profile smoke``, then ``figures --results results`` (which must pick the run
just made although ``results/`` also holds the reference run, and write beside it, not into the
committed ``paper_figures/``), ``status``, ``render``, ``fields``, and the explicit regeneration of
``paper_figures/`` from the reference logs. The expensive commands (``tox -e reproduce``,
``pytest -m slow``, ``tox -e bench``) are not run here.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.readme_commands import REPO, readme


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def checkout(smoke_checkout: Path) -> Path:
    """A scratch folder laid out like the checkout, after the README's smoke run (tests/conftest.py)."""
    return smoke_checkout


def test_smoke_run_writes_results_smoke(checkout):
    cells = sorted(
        p.parent.relative_to(checkout / "results" / "smoke").as_posix()
        for p in (checkout / "results" / "smoke").glob("*/*/seed=*/DONE")
    )
    assert "sim/mrpl/seed=0" in cells and "pegs14/he-dg/seed=0" in cells
    assert files(checkout / "results" / "reference") == files(REPO / "results" / "reference")


def test_figures_reads_the_run_just_made_and_writes_beside_it(checkout):
    committed = files(checkout / "paper_figures")
    out = readme(checkout, "python -m benchmark figures --results results")
    assert out.returncode == 0, out.stderr
    assert "reading results/smoke, the profile last run into results" in out.stderr
    figures = checkout / "results" / "smoke" / "figures"
    for name in ("fig3.png", "fig4.png", "fig7.png", "table1.md", "claims.md", "index.md"):
        assert (figures / name).is_file(), name
    assert "profile `smoke`" in (figures / "index.md").read_text()
    assert files(checkout / "paper_figures") == committed  # the committed figures are untouched
    assert not (checkout / "results" / "reference" / "default" / "figures").exists()


def test_status_shows_the_run_just_made(checkout):
    out = readme(checkout, "python -m benchmark status")
    assert out.returncode == 0, out.stderr
    summary = out.stdout.strip().splitlines()[-1]
    assert summary.endswith("in results/smoke") and ", 0 remaining of " in summary, summary


def test_status_of_the_reference_run_says_its_checkpoints_are_not_shipped(checkout):
    out = readme(checkout, "python -m benchmark status --results results/reference")
    assert out.returncode == 0, out.stderr
    assert "done      sim/mrpl/seed=0  logs complete, checkpoint not shipped" in out.stdout
    assert "damaged" not in out.stdout


def test_render_a_snapshot_and_a_strip(checkout):
    for command, name in (
        ("python -m benchmark render --out snapshot.png", "snapshot.png"),
        ("python -m benchmark render --frames strip --out strip.png", "strip.png"),
    ):
        out = readme(checkout, command)
        assert out.returncode == 0, out.stderr
        assert (checkout / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fields_lists_the_settings(checkout):
    out = readme(checkout, "python -m benchmark fields mrpl --profile smoke")
    assert out.returncode == 0, out.stderr
    assert "methods.mrpl.batch_size = 32  # default 256" in out.stdout
    out = readme(checkout, "python -m benchmark fields")
    assert out.returncode == 0 and "run.iterations = " in out.stdout


def test_paper_figures_are_regenerated_only_when_asked(checkout):
    index = checkout / "paper_figures" / "index.md"
    index.write_text("stale")
    out = readme(checkout, "python -m benchmark figures --results results/reference --out paper_figures")
    assert out.returncode == 0, out.stderr
    assert "wrote " in out.stderr and "files to paper_figures" in out.stderr
    assert "profile `default`" in index.read_text()
    drawn = {k: v for k, v in files(checkout / "paper_figures").items() if not k.startswith("authors/")}
    shipped = {k: v for k, v in files(REPO / "paper_figures").items() if not k.startswith("authors/")}
    assert drawn.keys() == shipped.keys()
    assert [k for k in drawn if drawn[k] != shipped[k]] == [], "paper_figures/ not redrawn byte for byte"


def _readme_command(prefix: str) -> str:
    """The README's command line that starts with ``prefix``, without its comment."""
    lines = (REPO / "README.md").read_text().splitlines()
    return next(line.split("  #")[0].strip() for line in lines if line.startswith(prefix))


def test_the_readmes_full_render_and_evaluate_commands(checkout):
    render = _readme_command("python -m benchmark render --results")
    out = readme(checkout, render)
    assert out.returncode == 0, out.stderr
    picture = checkout / render.split("--out ")[1].split()[0]
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = readme(checkout, _readme_command("python -m benchmark evaluate"))
    assert out.returncode == 0, out.stderr
    assert "S-0.6" in out.stdout and "success" in out.stdout.lower(), out.stdout
