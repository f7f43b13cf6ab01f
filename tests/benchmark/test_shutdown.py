"""Stopping a run: real signals on a real ``python -m benchmark run`` with the process pool.

SIGTERM (``kill``, a scheduler's timeout) and SIGINT (Ctrl-C) stop the pool's workers and end the
run with one line saying it can be resumed; a SIGKILLed run's workers find their parent gone and
stop by themselves. The rerun resumes the interrupted cell from its checkpoint to the bytes of a run
that was never interrupted. While a run holds its results folder, a second run is refused with one
line naming the holder; a lock whose holder is gone is taken over with a notice.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from benchmark_helpers import REPO, TINY, cli_args, run_cli, snapshot

from benchmark import store
from benchmark.cli import main

CELL = ["--methods", "mrpl", "--suites", "sim", "--seeds", "0"]
LOCAL = [*CELL, "--backend", "local", "--workers", "1"]
MRPL = "smoke/sim/mrpl/seed=0"
SETS = [s for s in TINY if not s.startswith("run.iterations=")] + ["run.iterations=10"]
"""Long enough that the cell is still training well after its first checkpoint."""


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    root = tmp_path_factory.mktemp("uninterrupted")
    out = run_cli(cli_args(root, *CELL, "--backend", "serial", sets=SETS))
    assert out.returncode == 0, out.stderr
    return snapshot(root / "smoke")


def _start(root: Path) -> subprocess.Popen:
    """The run, its stderr into ``<root>.stderr`` (a file, not a pipe: a worker that outlived the
    run would hold a pipe open, and reading it would wait for that worker)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MUJOCO_GL="egl", PYTHONPATH=str(REPO))
    with open(f"{root}.stderr", "w") as stderr:
        return subprocess.Popen(
            [sys.executable, "-m", "benchmark", *cli_args(root, *LOCAL, sets=SETS)],
            cwd=REPO,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            # A shell without job control starts background jobs with SIGINT ignored, and a child
            # inherits that (then Python raises no KeyboardInterrupt): give the run the default, as
            # a terminal's Ctrl-C finds it.
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )


def _stop(run: subprocess.Popen, workers: set[int]) -> None:
    """Whatever a failed check left running: the run and its workers (by their pids)."""
    for pid in [run.pid, *workers]:
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)
    run.wait(timeout=30)


def _wait_for(run: subprocess.Popen, path: Path, timeout: float = 120) -> None:
    """Until ``path`` exists (written by the run or its worker)."""
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert run.poll() is None, "the run ended early"
        assert time.monotonic() < deadline, f"no {path} in time"
        time.sleep(0.05)


def _descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (from /proc: the pool's workers and helpers)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has stopped; only its exit status waits to be collected


def _gone_within(pids: set[int], seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return {p for p in pids if _alive(p)}


pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signalled_run_stops_its_workers_says_so_and_resumes_bit_identically(
    tmp_path, capsys, request, signum
):
    root = tmp_path / "results"
    run, workers = _start(root), set()
    try:
        cell = store.progress_path(root / "smoke", store.CellId("sim", "mrpl", 0))
        if signum == signal.SIGTERM:  # meanwhile, a second run on the same folder is refused
            _wait_for(run, cell)
            assert main(cli_args(root, *CELL, "--backend", "serial", sets=SETS)) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1, err
            assert err.startswith(f"error: {root / 'smoke'} is in use by another run (pid {run.pid} on ")
            assert f"on {socket.gethostname()} since " in err
            _wait_for(run, store.checkpoint_path(root / MRPL, 1))  # the rerun resumes from it
        else:
            _wait_for(run, cell)  # a worker runs the cell
        workers = _descendants(run.pid)
        assert workers, "the local backend runs its cells in worker processes"
        run.send_signal(signum)
        run.wait(timeout=60)
        assert _gone_within(workers, 5) == set(), "workers outlived their run"
    finally:
        _stop(run, workers)
    err = Path(f"{root}.stderr").read_text()
    assert run.returncode == 128 + signum, err
    name = signal.Signals(signum).name
    assert err.splitlines()[-1] == (
        f"error: run stopped by {name}: its workers are stopped, the 0 finished cell(s) of 1 in "
        f"{root / 'smoke'} are intact; rerun the same command to resume"
    ), err
    assert "Traceback" not in err and err.count("error:") == 1, err
    if signum != signal.SIGTERM:
        return  # resuming after either signal is the same: checked once (each rerun costs a cell)
    assert main(cli_args(root, *CELL, "--backend", "serial", sets=SETS)) == 0
    assert "recomputing from its last good checkpoint" in capsys.readouterr().err
    assert snapshot(root / "smoke") == request.getfixturevalue("uninterrupted")


def test_workers_of_a_killed_run_stop_by_themselves(tmp_path):
    """SIGKILL cannot be handled: the workers notice that their parent is gone."""
    root = tmp_path / "results"
    run, workers = _start(root), set()
    try:
        _wait_for(run, store.progress_path(root / "smoke", store.CellId("sim", "mrpl", 0)))
        workers = _descendants(run.pid)
        assert workers
        run.kill()
        run.wait(timeout=30)
        assert _gone_within(workers, 10) == set(), "workers outlived their killed parent"
    finally:
        _stop(run, workers)


def test_a_lock_left_by_a_run_that_is_gone_is_taken_over_with_a_notice(tmp_path, capsys):
    root = tmp_path / "results"
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True)
    pid = int(gone.stdout)  # a process that has ended
    profile_dir = root / "smoke"
    profile_dir.mkdir(parents=True)
    record = f'{{"pid": {pid}, "host": "{socket.gethostname()}", "started": 0}}'
    (profile_dir / store.RUN_LOCK).write_text(record)
    grid = ["--methods", "he-ng", "--suites", "sim", "--seeds", "0", "--backend", "serial"]
    assert main(cli_args(root, *grid, sets=TINY)) == 0
    err = capsys.readouterr().err.splitlines()
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(0))
    assert err[0] == (
        f"taking over the lock of {profile_dir} from a run that is gone "
        f"(pid {pid} on {socket.gethostname()} since {since})"
    )
    assert (profile_dir / store.RUN_LOCK).read_text() == ""  # released, no holder left behind
