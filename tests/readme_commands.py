"""The README's commands run as a user types them, and the one smoke run the tests share."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def readme(folder: Path, command: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """One README command line (``python -m benchmark ...``) run in ``folder``."""
    args = command.split()
    assert args[:3] == ["python", "-m", "benchmark"], command
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(REPO), PYTHONHASHSEED="0")
    return subprocess.run(
        [sys.executable, *args[1:]], cwd=folder, env=env, capture_output=True, text=True, timeout=timeout
    )


def smoke_checkout(folder: Path) -> Path:
    """``folder`` laid out like the checkout (``results/reference``, ``paper_figures``), after the
    README's ``run --profile smoke``: the smoke profile's cells in ``results/smoke``."""
    shutil.copytree(REPO / "results" / "reference", folder / "results" / "reference")
    shutil.copytree(REPO / "paper_figures", folder / "paper_figures")
    out = readme(folder, "python -m benchmark run --profile smoke")
    assert out.returncode == 0, f"smoke profile failed (exit {out.returncode}): {out.stderr[-3000:]}"
    assert "cells complete in results/smoke" in out.stderr
    return folder
