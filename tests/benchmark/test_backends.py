"""serial, local (spawn pool) and ray (real Ray, local cluster on loopback) give the same bytes, and
a failed cell fails only the cells that need it, with a summary and a non-zero exit."""

from __future__ import annotations

import pytest
from benchmark_helpers import BACKEND_GRID, BACKEND_SETS, TINY, cli_args, run_cli, snapshot


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    root = tmp_path_factory.mktemp("serial")
    out = run_cli(cli_args(root, *BACKEND_GRID, "--backend", "serial", sets=BACKEND_SETS))
    assert out.returncode == 0, out.stderr
    files = snapshot(root / "smoke")
    assert len([f for f in files if f.endswith("DONE")]) == 9
    return files


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_backend_agrees_with_serial_bit_for_bit(tmp_path, serial, backend):
    args = cli_args(tmp_path, *BACKEND_GRID, "--backend", backend, "--workers", "2", sets=BACKEND_SETS)
    out = run_cli(args)
    assert out.returncode == 0, out.stderr
    assert snapshot(tmp_path / "smoke") == serial


def test_failed_cell_is_summarised_and_others_complete(tmp_path):
    # a real failure: an absurd learning rate drives MRPL's losses to infinity, which stops training
    grid = ["--methods", "mrpl", "he-ng", "--suites", "sim", "pegs14", "--seeds", "0", "--backend", "serial"]
    out = run_cli(
        cli_args(
            tmp_path, *grid, sets=[*TINY, "methods.mrpl.lr=1e30", "methods.mrpl.num_train_steps_per_itr=20"]
        )
    )
    assert out.returncode == 1, out.stderr
    assert "cell(s) failed:" in out.stderr
    assert "sim/mrpl/seed=0: NonFiniteLossError" in out.stderr
    assert "pegs14/mrpl/seed=0: needs the trained model of sim/mrpl/seed=0, which failed" in out.stderr
    assert (tmp_path / "smoke/sim/he-ng/seed=0/DONE").exists()
    assert (tmp_path / "smoke/pegs14/he-ng/seed=0/DONE").exists()
    assert not (tmp_path / "smoke/sim/mrpl/seed=0/DONE").exists()
    status = run_cli(
        [
            "status",
            *cli_args(
                tmp_path,
                *grid[:-2],
                sets=[*TINY, "methods.mrpl.lr=1e30", "methods.mrpl.num_train_steps_per_itr=20"],
            )[1:],
        ]
    )
    assert status.returncode == 0, status.stderr
    assert "failed    sim/mrpl/seed=0  NonFiniteLossError" in status.stdout
    assert "failed    pegs14/mrpl/seed=0  needs the trained model" in status.stdout
    assert "2 done, 0 running, 2 failed, 0 remaining of 4 cells" in status.stdout
