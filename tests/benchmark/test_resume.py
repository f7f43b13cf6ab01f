"""Kill a run with SIGKILL in the middle of meta-training, damage its newest checkpoint, rerun the
same command, and get final logs bit-identical to a run that was never interrupted."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from benchmark_helpers import REPO, TINY, cli_args, run_cli, snapshot

from benchmark import store

SETS = [*TINY, "run.iterations=6", "methods.mrpl.num_train_steps_per_itr=30"]
GRID = ["--methods", "mrpl", "--suites", "sim", "--seeds", "0", "--backend", "serial"]


def test_sigkill_mid_training_then_resume_is_bit_identical(tmp_path):
    reference = tmp_path / "reference"
    out = run_cli(cli_args(reference, *GRID, sets=SETS))
    assert out.returncode == 0, out.stderr

    killed = tmp_path / "killed"
    cell = killed / "smoke/sim/mrpl/seed=0"
    env = dict(os.environ, OMP_NUM_THREADS="1", MUJOCO_GL="egl", PYTHONPATH=str(REPO))
    process = subprocess.Popen(
        [sys.executable, "-m", "benchmark", *cli_args(killed, *GRID, sets=SETS)],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 300
        # wait until two checkpoints exist and training goes on: then kill it, mid-iteration
        while store.latest_checkpoint_iteration(cell) is None or store.latest_checkpoint_iteration(cell) < 2:
            assert process.poll() is None, "the run ended before it could be killed"
            assert time.time() < deadline
            time.sleep(0.02)
        progress = store.read_progress(killed / "smoke", store.CellId("sim", "mrpl", 0))
        os.kill(process.pid, signal.SIGKILL)
        assert process.wait(timeout=60) == -signal.SIGKILL
    finally:
        if process.poll() is None:
            process.kill()
    # what the live display and `status` read while it ran
    assert progress["state"] == "running" and progress["pid"] == process.pid
    assert progress["phase"] in ("train", "evaluate") and progress["iteration"] >= 2
    interrupted_at = store.latest_checkpoint_iteration(cell)
    assert 2 <= interrupted_at < 6
    assert store.inspect_cell(cell).state == "partial"
    assert not (cell / "train.csv").exists()

    # and the newest checkpoint is damaged too (as if the disk had filled while it was written)
    newest = store.checkpoint_path(cell, interrupted_at)
    newest.write_bytes(newest.read_bytes()[:1000])

    out = run_cli(cli_args(killed, *GRID, sets=SETS))
    assert out.returncode == 0, out.stderr
    assert f"iter_{interrupted_at:06d}.pt is unreadable" in out.stderr
    manifest = (cell / "manifest.json").read_text()
    assert f'"resumed_from_iteration": {interrupted_at - 1}' in manifest
    assert snapshot(killed / "smoke") == snapshot(reference / "smoke")
