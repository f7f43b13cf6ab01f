"""Shared pieces of the runner tests: a tiny but real grid, and byte-level snapshots of a store."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

TINY = [
    # real agents, real physics, small numbers: every code path of a cell in seconds
    "run.iterations=2",
    "run.eval_every=1",
    "run.checkpoint_every=1",
    "run.eval_tasks=1",
    "run.test_tasks=2",
    "run.adapt_trials=2",
    "run.sessions=2",
    "run.train_tasks=3",
    "methods.mrpl.policy_hidden=[32, 32]",
    "methods.mrpl.critic_hidden=[32, 32]",
    "methods.mrpl.encoder_hidden=[32, 32]",
    "run.skip=[]",  # the tests pick their own grid (the profile's skip list names cells outside it)
]

BACKEND_GRID = ["--methods", "mrpl", "pearl", "maml", "he-dg", "--suites", "sim", "pegs14", "--seeds", "1"]
"""The grid every backend runs in the backend tests (local and on a real Ray cluster): 9 cells."""
BACKEND_SETS = [
    *TINY,
    "methods.mrpl-noresi.policy_hidden=[32, 32]",
    "methods.mrpl-noresi.critic_hidden=[32, 32]",
    "methods.mrpl-noresi.encoder_hidden=[32, 32]",
    "methods.maml.hidden_sizes=[16]",
]


def cli_args(results: Path, *extra: str, sets: list[str] = TINY, profile: str = "smoke") -> list[str]:
    args = ["run", "--profile", profile, "--results", str(results)]
    for assignment in sets:
        args += ["--set", assignment]
    return args + list(extra)


def run_cli(
    args: list[str], timeout: float = 600, cwd: Path = REPO, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """``python -m benchmark ...`` in a fresh process with one torch thread (from ``cwd``; ``env``
    adds variables)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MUJOCO_GL="egl", PYTHONPATH=str(REPO), **(env or {}))
    return subprocess.run(
        [sys.executable, "-m", "benchmark", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def snapshot(profile_dir: Path) -> dict[str, bytes]:
    """Every result file of a store (config, metrics, markers) by relative path; not the manifests
    (times and hosts may differ), the checkpoints, the progress files or the run's lock file."""
    files = {}
    for path in sorted(Path(profile_dir).rglob("*")):
        rel = path.relative_to(profile_dir)
        if (
            path.is_file()
            and rel.parts[0] != ".progress"
            and "checkpoints" not in rel.parts
            and path.name not in ("manifest.json", ".run.lock")
        ):
            files[str(rel)] = path.read_bytes()
    return files
