"""Results are never silently wrong: ``figures``, ``table`` and ``status`` verify the checksums that
``DONE`` records, so a CSV cut at a line boundary (which still parses) or a config.json overwritten
with garbage is named in one line and never drawn; ``run`` recomputes such cells to the same bytes.
A cell that never finished under another config is replaced with a notice instead of blocking."""

from __future__ import annotations

import shutil

import pytest
from benchmark_helpers import REPO, TINY, cli_args, run_cli, snapshot

from benchmark import store
from benchmark.cli import main

CELLS = ["--methods", "he-ng", "he-dg", "--suites", "sim", "pegs14", "--seeds", "0"]
GRID = [*CELLS, "--backend", "serial"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    root = tmp_path_factory.mktemp("results")
    out = run_cli(cli_args(root, *GRID))
    assert out.returncode == 0, out.stderr
    return root, snapshot(root / "smoke")


@pytest.fixture
def damaged(finished, tmp_path):
    """A copy of the finished store with two cells damaged in ways no parser notices."""
    root = tmp_path / "results"
    shutil.copytree(finished[0], root)
    adapt = root / "smoke/sim/he-ng/seed=0/adapt.csv"
    lines = adapt.read_bytes().splitlines(keepends=True)
    adapt.write_bytes(b"".join(lines[: len(lines) // 2]))  # cut at a line boundary
    assert store.check_csv(adapt, store.ADAPT_COLUMNS) is None
    (root / "smoke/pegs14/he-dg/seed=0/config.json").write_text('{"garbage": true}\n')
    return root


@pytest.mark.parametrize("command", ["figures", "table"])
def test_damaged_cells_are_named_in_one_line_and_nothing_is_drawn(damaged, tmp_path, capsys, command):
    out = tmp_path / "out"
    assert main([command, "--results", str(damaged), "--out", str(out)]) != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: damaged results in "), err
    assert "sim/he-ng/seed=0 (adapt.csv differs from what was written)" in err
    assert "pegs14/he-dg/seed=0 (config.json differs from what was written)" in err
    assert "nothing drawn" in err
    assert not out.exists() or not any(out.iterdir())


def test_status_names_the_damage_and_run_recomputes_it_to_the_same_bytes(damaged, finished, capsys):
    grid = cli_args(damaged, *CELLS)[1:]
    assert main(["status", *grid]) == 0
    out = capsys.readouterr().out
    assert "remaining sim/he-ng/seed=0  damaged: adapt.csv differs from what was written" in out
    assert "remaining pegs14/he-dg/seed=0  damaged: config.json differs from what was written" in out
    assert "2 done, 0 running, 0 failed, 2 remaining of 4 cells" in out

    assert main(["run", *grid, "--backend", "serial"]) == 0
    err = capsys.readouterr().err
    assert "cell sim/he-ng/seed=0: adapt.csv differs from what was written; recomputing" in err
    assert "cell pegs14/he-dg/seed=0: config.json differs from what was written (" in err
    assert "on disk" in err and "starting it afresh" in err
    assert snapshot(damaged / "smoke") == finished[1]
    assert main(["table", "--results", str(damaged)]) == 0
    assert (damaged / "smoke/figures/table1_extended.csv").is_file()


def test_unfinished_cell_with_another_config_is_replaced_not_a_blocker(finished, tmp_path, capsys):
    """E.g. a run that failed on a bad setting, rerun with the setting corrected."""
    root = tmp_path / "results"
    shutil.copytree(finished[0], root)
    cell = root / "smoke/sim/he-ng/seed=0"
    (cell / store.DONE).unlink()  # it never finished ...
    grid = ["--methods", "he-ng", "--suites", "sim", "--seeds", "0", "--backend", "serial"]
    sets = [s for s in TINY if not s.startswith("run.adapt_trials")] + ["run.adapt_trials=3"]
    assert main(cli_args(root, *grid, sets=sets)) == 0  # ... and is rerun with another setting
    err = capsys.readouterr().err
    notice = [line for line in err.splitlines() if "never finished" in line]
    assert notice == [
        "cell sim/he-ng/seed=0: never finished, under another config "
        "(run.adapt_trials: 2 on disk, 3 requested); starting it afresh"
    ], err
    assert store.inspect_cell(cell).state == "done"
    assert '"adapt_trials": 3' in (cell / "config.json").read_text()


def test_shipped_logs_without_checkpoints_are_done_for_status(capsys):
    """The reference run ships its logs but not its checkpoints: its training cells are complete
    for the figures, and status says so instead of calling them remaining."""
    reference = REPO / "results" / "reference"
    assert main(["status", "--results", str(reference), "--profile", "default"]) == 0
    out = capsys.readouterr().out
    for seed in (0, 1, 2):
        for method in ("mrpl", "mrpl-noresi", "maml"):
            assert f"done      sim/{method}/seed={seed}  logs complete, checkpoint not shipped" in out, out
    assert "damaged" not in out


@pytest.mark.parametrize("kind", ["copy", "link"])
def test_a_cell_in_another_cells_place_is_named_and_never_drawn(finished, tmp_path, capsys, kind):
    """HE-DG's cell copied (or linked) into HE-NG's place passes every checksum; only its recorded
    identity tells. figures, table and status name it; run refuses to compute through a link."""
    root = tmp_path / "results"
    shutil.copytree(finished[0], root)
    place, other = root / "smoke/sim/he-ng/seed=0", root / "smoke/sim/he-dg/seed=0"
    shutil.rmtree(place)
    if kind == "copy":
        shutil.copytree(other, place)
        why = "config.json is that of cell sim/he-dg/seed=0, not of the cell whose place it sits in"
    else:
        place.symlink_to(other, target_is_directory=True)
        why = f"seed=0 is a symbolic link (to {other}); a cell must be a folder of its own"
    out = tmp_path / "out"
    for command in ("figures", "table"):
        assert main([command, "--results", str(root), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"sim/he-ng/seed=0 ({why})" in err, err
        assert not out.exists() or not any(out.iterdir())
    grid = cli_args(root, *CELLS)[1:]
    assert main(["status", *grid]) == 0
    assert f"remaining sim/he-ng/seed=0  damaged: {why}" in capsys.readouterr().out
    if kind == "link":
        before = snapshot(other)
        (other / "adapt.csv").write_bytes(b"task\n")  # damaged: a rerun would rewrite it
        assert main(["run", *grid, "--backend", "serial"]) == 2
        err = capsys.readouterr().err
        fix = "replace the link by the cell's own folder or remove it"
        assert err == f"error: cell sim/he-ng/seed=0: {why}; {fix}\n"
        assert (other / "adapt.csv").read_bytes() == b"task\n" and before != snapshot(other)
