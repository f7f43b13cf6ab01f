"""A real results store for the analysis tests: the runner's smoke grid of the cheap methods.

The figures, tables and claims are tested on logs the real runner wrote from the real task suite
(never on hand-written CSVs). The hand-engineered baselines and random search train nothing, so
their grid takes seconds: ``sim`` with three seeds (the claims' statistics need three runs) and
MAML meta-trained for one iteration (so that Fig. 3a has a real training curve), then ``pegs14``
widened to all 14 pegs (two seeds, two trials) so that Table I and Fig. 7 have every peg. Skips,
with the reason, when the runner or the task suite cannot be imported here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CHEAP_METHODS = ("he-ng", "he-dg", "random-search")
COMMON = ["--profile", "smoke", "--backend", "serial", "--set", "run.skip=[]"]
"""The grids below are the tests' own; the profile's skip list names cells outside them."""
GRIDS = (
    [
        "--suites",
        "sim",
        "--methods",
        *CHEAP_METHODS,
        "maml",
        "--seeds",
        "0",
        "1",
        "2",
        "--set",
        "run.iterations=1",
    ],
    ["--suites", "pegs14", "--methods", *CHEAP_METHODS, "--seeds", "0", "1"]
    + ["--set", "run.test_tasks=14", "--set", "run.adapt_trials=2"],
)


def run_grid(results: Path, grid: list[str]) -> subprocess.CompletedProcess:
    env = {
        **os.environ,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "OMP_NUM_THREADS": "1",
        "PYTHONHASHSEED": "0",
    }
    return subprocess.run(
        [sys.executable, "-m", "benchmark", "run", *COMMON, *grid, "--results", str(results)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="session")
def grid_runner():
    """``run_grid(results, grid_args)``: the runner's CLI on the smoke profile, in a subprocess."""
    return run_grid


@pytest.fixture(scope="session")
def smoke_store(tmp_path_factory) -> Path:
    """``<tmp>/results/smoke/{sim,pegs14}/{he-ng,he-dg,random-search}/seed=<n>/``."""
    try:
        import benchmark.cli  # noqa: F401
        import tasks.suites  # noqa: F401
    except ImportError as error:
        pytest.skip(f"the runner or the task suite is not importable yet ({error})")
    results = tmp_path_factory.mktemp("analysis") / "results"
    for grid in GRIDS:
        done = run_grid(results, grid)
        if done.returncode != 0:
            pytest.fail(f"the smoke grid failed (exit {done.returncode}): {done.stderr.strip()[-2000:]}")
    return results
