"""What a cell's ``manifest.json`` records: where, when, with what and how long a cell ran.

The manifest is the one file of a cell that may differ between two equal runs (times, host), so
it holds what describes the run but cannot change its results, and the completion marker does
not hash it.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import socket
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmark.runner.cellspec import CellSpec

PACKAGES = ("mrpl-bench", "numpy", "scipy", "torch", "mujoco", "dm-control", "pandas", "ray")
"""The distributions whose versions a manifest records."""


def manifest(spec: CellSpec, started: float, resumed_from: int | None) -> dict[str, Any]:
    """The manifest of ``spec``'s cell, which started at ``started`` (seconds since the epoch) and,
    when it resumed training from a checkpoint, did so at iteration ``resumed_from``."""
    import torch

    return {
        "cell": str(spec.cell),
        "seed": spec.cell.seed,
        "cell_seed": spec.seed,
        "reward": spec.config.get("reward"),
        "episode_end": spec.config.get("episode_end"),
        "packages": package_versions(),
        "code": spec.code,
        "host": socket.gethostname(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "torch_threads": torch.get_num_threads(),
        "device": spec.run.device,
        "precision": "bfloat16" if getattr(spec.settings, "amp_bf16", False) else "float32",
        "start": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        "wall_s": round(time.time() - started, 3),
        "resumed_from_iteration": resumed_from,
    }


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str | None]:
    """The installed version of each distribution in ``names`` (None where it is not installed)."""
    versions: dict[str, str | None] = {}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def cpu_fields(cpuinfo: Path = Path("/proc/cpuinfo")) -> dict[str, str]:
    """The first processor's fields of /proc/cpuinfo, keys lower-cased (empty where unreadable)."""
    fields: dict[str, str] = {}
    try:
        text = cpuinfo.read_text()
    except OSError:
        return fields
    for line in text.split("\n\n", 1)[0].splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip().lower(), value.strip())
    return fields


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    return cpu_fields().get("model name") or platform.processor() or platform.machine()
