"""A results disk that fills up mid-run: the run stops with one line, every finished cell stays as it
was, and the rerun recomputes the cell that was cut short, to the bytes of a run that never failed.

The full disk is fault injection (the store's atomic write raises ``OSError(ENOSPC)`` from its Nth
call on, as a real full disk would), not a stand-in for a result: every cell is real.
"""

from __future__ import annotations

import errno

import pytest
from benchmark_helpers import TINY, cli_args, snapshot

from benchmark import store
from benchmark.cli import main

GRID = ["--methods", "he-ng", "--suites", "sim", "--seeds", "0", "1", "2", "--backend", "serial"]


def _run(root, capsys) -> tuple[int, str]:
    code = main(cli_args(root, *GRID, sets=TINY))
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The same grid, never interrupted (in a fresh process, so that nothing is patched)."""
    from benchmark_helpers import run_cli

    root = tmp_path_factory.mktemp("reference")
    out = run_cli(cli_args(root, *GRID, sets=TINY))
    assert out.returncode == 0, out.stderr
    return snapshot(root / "smoke")


def test_full_disk_stops_the_run_keeps_finished_cells_and_the_rerun_recomputes(
    tmp_path, capsys, monkeypatch, reference
):
    real_write = store.write_atomic
    adapt_writes = []

    def filling_disk(path, data):
        if path.name == "adapt.csv":
            adapt_writes.append(path)
        if len(adapt_writes) >= 2:  # the second cell's logs, and everything after them
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real_write(path, data)

    monkeypatch.setattr(store, "write_atomic", filling_disk)
    code, err = _run(tmp_path, capsys)
    monkeypatch.setattr(store, "write_atomic", real_write)  # the disk is freed

    profile = tmp_path / "smoke"
    assert code == 1
    stop_lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(stop_lines) == 1, err
    assert stop_lines[0].startswith("error: run stopped: cell sim/he-ng/seed=1 could not write its results")
    assert "No space left on device" in stop_lines[0] and "rerun the same command" in stop_lines[0]
    # the first cell is finished and intact, the second left no half-written file, the third never began
    assert store.inspect_cell(profile / "sim/he-ng/seed=0").state == "done"
    assert {k: v for k, v in snapshot(profile).items() if k.startswith("sim/he-ng/seed=0/")} == {
        k: v for k, v in reference.items() if k.startswith("sim/he-ng/seed=0/")
    }
    second = profile / "sim/he-ng/seed=1"
    assert store.inspect_cell(second).state == "partial"
    assert not any(p.name.startswith(".") for p in second.iterdir()), list(second.iterdir())
    assert not (profile / "sim/he-ng/seed=2").exists()
    done_before = (profile / "sim/he-ng/seed=0" / store.DONE).stat().st_mtime_ns

    code, err = _run(tmp_path, capsys)
    assert code == 0, err
    assert "1 of 3 cells already complete" in err
    recomputed = [line for line in err.splitlines() if "recomputing" in line]
    assert len(recomputed) == 1 and "sim/he-ng/seed=1" in recomputed[0], err
    assert (profile / "sim/he-ng/seed=0" / store.DONE).stat().st_mtime_ns == done_before
    assert snapshot(profile) == reference
