"""Measure the benchmarks of a base commit on this machine, as the regression gate's baseline.

``python -m tools.bench_base REF OUT.json`` checks REF out into a temporary git worktree and
runs its pytest-benchmark benchmarks there (its own code on the Python path, this environment's
packages) into OUT.json. ``tox -e bench`` does this first when ``BENCH_BASE`` names a ref (for
example ``BENCH_BASE=origin/main tox -e bench``), so the gate compares two runs measured in the
same job on the same machine: timings from another machine, or another day of a shared machine,
say nothing. Without ``BENCH_BASE`` it does nothing, and the gate then finds no baseline, says so
and passes. Benchmarks that time a command through its command line (``CARRIED``) are copied into a
base commit that predates them, so that the gate compares the base's time of that command too.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CARRIED = ("tests/bench/test_bench_figures.py",)
"""Benchmarks that need nothing of the code they time but its command line: carried into a base
commit that lacks them (a base that has one keeps its own)."""


def measure(ref: str, out: Path, repo: Path) -> int:
    """Exit status of the base commit's benchmark run (0 also when it has no benchmarks yet)."""
    with tempfile.TemporaryDirectory(prefix="bench-base-") as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), ref],
            check=True,
            capture_output=True,
            text=True,
        )
        try:
            for name in CARRIED:
                if not (tree / name).exists() and (repo / name).is_file():
                    shutil.copyfile(repo / name, tree / name)
            env = {**os.environ, "PYTHONPATH": str(tree)}
            done = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pytest",
                    "-q",
                    "-p",
                    "no:cacheprovider",
                    "-m",
                    "bench",
                    "--benchmark-enable",
                    f"--benchmark-json={out}",
                ],
                cwd=tree,
                env=env,
            )
            return 0 if done.returncode == 5 else done.returncode
        finally:
            subprocess.run(
                ["git", "-C", str(repo), "worktree", "remove", "--force", str(tree)], capture_output=True
            )


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m tools.bench_base REF OUT.json (empty REF: nothing to do)", file=sys.stderr)
        return 2
    ref, out = args
    if not ref:
        print("bench_base: no BENCH_BASE ref given, no baseline measured")
        return 0
    repo = Path(__file__).resolve().parents[1]
    out_path = Path(out).resolve()
    out_path.parent.mkdir(parents=True, exist_ok=True)
    try:
        return measure(ref, out_path, repo)
    except subprocess.CalledProcessError as error:
        print(f"bench_base: cannot check out {ref!r}: {error.stderr.strip()}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
