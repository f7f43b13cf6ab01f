"""Benchmark of ``python -m benchmark figures`` on the shipped reference logs (wall time, 2 CPUs).

The command is timed as a user runs it, in a subprocess of its own tree (imports, the logs'
checks, every figure, table and the claims), with the analysis cache first off (a first run on
logs never read here) and then warm (a rerun on the same logs: ``benchmark.analysis.logcache``).
It only runs the command line, so ``tools.bench_base`` carries this file into a base commit that
predates it and the gate compares the two trees' times measured in the same job. That the command
writes ``paper_figures/`` byte for byte is checked by ``tests/test_readme_flow.py``; here it must
only succeed.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
"""The tree whose code is timed (a base commit's checkout when ``tools.bench_base`` runs this)."""
pytestmark = pytest.mark.bench


def figures_command(out: Path, cache: str) -> None:
    env = {
        **os.environ,
        "MUJOCO_GL": "egl",
        "PYTHONHASHSEED": "0",
        "OMP_NUM_THREADS": "1",
        "MRPL_ANALYSIS_CACHE": cache,
        "PYTHONPATH": str(REPO),
    }
    command = [
        sys.executable,
        "-m",
        "benchmark",
        "figures",
        "--results",
        "results/reference",
        "--out",
        str(out),
    ]
    done = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (out / "index.md").is_file()


def cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def test_figures_command_first_run(benchmark, tmp_path: Path) -> None:
    benchmark.extra_info["cpus"] = cpus()
    benchmark.pedantic(figures_command, args=(tmp_path / "out", "off"), rounds=1, iterations=1)


def test_figures_command_rerun(benchmark, tmp_path: Path) -> None:
    cache = str(tmp_path / "cache")
    benchmark.extra_info["cpus"] = cpus()
    figures_command(tmp_path / "first", cache)  # fills the cache (a base commit has none: no effect)
    benchmark.pedantic(figures_command, args=(tmp_path / "out", cache), rounds=1, iterations=1)
