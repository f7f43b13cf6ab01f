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


def test_figures_killed_while_drawing_leave_the_previous_set_whole(finished, tmp_path, capsys, monkeypatch):
    """SIGKILL during figures, over a table of other results (without pegs14/he-dg), leaves that
    previous set exactly as it was. A publish cut short (the disk fails between two renames of
    table) has no record, so figures says it replaces an incomplete set; the rerun leaves exactly the new
    set, recorded with the results it was drawn from, and no staging folder."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from benchmark.runner import outputs

    root, out = tmp_path / "results", tmp_path / "figures"
    shutil.copytree(finished[0], root)
    shutil.move(root / "smoke/pegs14/he-dg", tmp_path / "aside")
    assert main(["table", "--results", str(root), "--out", str(out)]) == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    assert outputs.check_set(out) is None and "table1_extended.md" in old
    shutil.move(tmp_path / "aside", root / "smoke/pegs14/he-dg")

    env = dict(os.environ, OMP_NUM_THREADS="1", MUJOCO_GL="egl", PYTHONPATH=str(REPO))
    args = [sys.executable, "-m", "benchmark", "figures", "--results", str(root), "--out", str(out)]
    drawing = subprocess.Popen(args, cwd=REPO, env=env, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not any(p.is_file() for p in out.glob(f"{outputs.STAGING}*/*")):  # half-way through
        assert drawing.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    drawing.send_signal(signal.SIGKILL)
    drawing.communicate(timeout=30)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == old
    assert outputs.check_set(out) is None

    real_replace, moved = os.replace, []

    def failing_disk(source, target):
        if len(moved) == 2:
            raise OSError(28, "No space left on device")
        moved.append(target)
        real_replace(source, target)

    monkeypatch.setattr(outputs.os, "replace", failing_disk)
    assert main(["table", "--results", str(root), "--out", str(out)]) == 1
    monkeypatch.undo()
    assert "No space left on device" in capsys.readouterr().err
    assert (
        outputs.check_set(out)
        == f"{out} has no readable {outputs.RECORD} (a figures run that did not finish, or none)"
    )

    assert main(["figures", "--results", str(root), "--out", str(out)]) == 0
    assert capsys.readouterr().err.startswith("replacing an incomplete set of figures: ")
    assert outputs.check_set(out) is None
    new = {p.name: p.read_bytes() for p in out.iterdir()}  # files only: no staging folder left
    assert new["table1_extended.md"] != old["table1_extended.md"] and "fig3.pdf" in new
    record = outputs.read_record(out)
    assert sorted(record["files"]) == sorted(set(new) - {outputs.RECORD})
    assert record["profile"] == "smoke" and "pegs14/he-dg/seed=0" in record["cells"]
    assert record["cells"]["sim/he-ng/seed=0"] == store.sha256(root / "smoke/sim/he-ng/seed=0" / store.DONE)


def test_a_table_rerun_keeps_the_figures_of_the_same_results_and_drops_those_of_others(
    finished, tmp_path, capsys
):
    from benchmark.runner import outputs

    root, out = tmp_path / "results", tmp_path / "figures"
    shutil.copytree(finished[0], root)
    (out / "fig3.png").parent.mkdir()
    staging = out / "staging"
    staging.mkdir()
    (staging / "fig3.png").write_bytes(b"a figure")
    outputs.publish(staging, out, outputs.sources(root / "smoke"))
    assert main(["table", "--results", str(root), "--out", str(out)]) == 0
    assert (out / "fig3.png").read_bytes() == b"a figure" and outputs.check_set(out) is None
    shutil.rmtree(root / "smoke/pegs14/he-dg")  # other results now
    assert main(["table", "--results", str(root), "--out", str(out)]) == 0
    assert not (out / "fig3.png").exists() and outputs.check_set(out) is None


def test_status_and_run_agree_on_a_user_profile_named_like_a_built_in_one(finished, tmp_path, capsys):
    """A user's smoke.toml writes into the built-in smoke's folder: run refuses its finished cells
    (another config), and status says so instead of calling them done and nothing more."""
    root = tmp_path / "results"
    shutil.copytree(finished[0], root)
    mine = tmp_path / "smoke.toml"
    mine.write_text(
        (REPO / "benchmark/profiles/smoke.toml").read_text().replace("adapt_trials = 3", "adapt_trials = 4")
    )
    sets = [s for s in TINY if not s.startswith("run.adapt_trials")]
    grid = cli_args(root, *CELLS, sets=sets, profile=str(mine))[1:]
    assert main(["run", *grid, "--backend", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "was computed with another config (run.adapt_trials: 2 on disk, 4" in err
    assert main(["status", *grid]) == 0
    out = capsys.readouterr().out
    line = next(line for line in out.splitlines() if "sim/he-ng/seed=0" in line)
    assert line.startswith("done      sim/he-ng/seed=0  took ")
    assert line.endswith(
        "computed with another config (run.adapt_trials: 2 on disk, 4 requested): run refuses it "
        "(another --results folder, or remove the cell)"
    )
