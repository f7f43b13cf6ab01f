"""What importing the light parts of the package loads: the method registry and the commands that
only read (``status``, ``fields``) and the analysis need no torch. Each check runs in a fresh
interpreter, since this test process has long imported torch."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "mujoco", "dm_control")

_REPORT = f"\nimport json, sys\nprint(json.dumps({{m: m in sys.modules for m in {HEAVY!r}}}))\n"


def _loaded(code: str) -> dict[str, bool]:
    """Which of ``HEAVY`` are in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    done = subprocess.run(
        [sys.executable, "-c", code + _REPORT],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def _command(*args: str) -> str:
    """Python code running ``python -m benchmark ARGS`` in-process (its exit is caught)."""
    return (
        "import contextlib, io, runpy, sys\n"
        f"sys.argv = ['benchmark', *{list(args)!r}]\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        runpy.run_module('benchmark', run_name='__main__', alter_sys=True)\n"
        "    except SystemExit as stop:\n"
        "        assert stop.code in (0, None), stop.code\n"
    )


def test_the_registry_imports_no_torch_and_no_simulator() -> None:
    loaded = _loaded(
        "import agents.registry\n"
        "agents.registry.names()\n"
        "agents.registry.info('mrpl')\n"
        "agents.registry.config_class('he-ng')\n"
    )
    assert loaded == dict.fromkeys(HEAVY, False), loaded


def test_making_a_method_imports_its_module_then() -> None:
    loaded = _loaded("import agents\nagents.make('pearl')\n")
    assert loaded["torch"], loaded


@pytest.mark.parametrize(
    "code",
    [
        _command("status", "--help"),
        _command("fields"),
        "import benchmark.analysis\n",
    ],
    ids=["status --help", "fields", "import benchmark.analysis"],
)
def test_reading_commands_and_the_analysis_import_no_torch(code: str) -> None:
    assert not _loaded(code)["torch"]


def test_every_config_class_imports_no_torch() -> None:
    """Each built-in method's config class lives in a module without torch (``agents.mrpl_config``)."""
    loaded = _loaded(
        "from agents import registry\n"
        "for name in registry.builtin_names():\n"
        "    registry.config_class(name)\n"
    )
    assert not loaded["torch"], loaded


@pytest.mark.parametrize(
    "args",
    [
        ("status", "--results", "results/reference", "--profile", "default"),
        ("fields", "mrpl", "--profile", "default"),
        ("fields", "mrpl-demogoal", "--profile", "default"),
        ("fields", "maml", "--profile", "default"),
    ],
    ids=" ".join,
)
def test_status_and_fields_resolve_every_cell_without_torch(args: tuple[str, ...]) -> None:
    """``status`` resolves every cell's config of the shipped reference (as ``run`` would) and
    ``fields`` a method's settings: neither needs torch."""
    assert not _loaded(_command(*args))["torch"]


def test_drawing_table_i_from_the_shipped_logs_imports_no_torch(tmp_path: Path) -> None:
    """``table`` goes the way of ``figures`` (verify the store, load the logs, draw) without torch."""
    out = tmp_path / "table"
    assert not _loaded(_command("table", "--results", "results/reference", "--out", str(out)))["torch"]
    assert (out / "table1.md").is_file()
