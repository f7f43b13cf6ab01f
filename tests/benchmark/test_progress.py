"""The live display: what it shows from the workers' progress files, and its quiet non-terminal mode."""

from __future__ import annotations

import io
import time

from benchmark import store
from benchmark.config import RunConfig
from benchmark.runner.cellspec import CellSpec
from benchmark.runner.display import Display, format_duration
from benchmark.store import CellId


def _spec(tmp_path, method: str, trains: bool) -> CellSpec:
    return CellSpec(
        cell=CellId("sim", method, 0),
        profile_dir=str(tmp_path),
        run=RunConfig(),
        settings=None,
        recipe=method if trains else None,
        trains=trains,
    )


def test_status_line_shows_cells_iteration_env_steps_and_eta(tmp_path):
    owner, baseline = _spec(tmp_path, "mrpl", True), _spec(tmp_path, "he-ng", False)
    display = Display([owner, baseline], stream=io.StringIO())
    store.write_progress(
        tmp_path,
        owner.cell,
        state="running",
        phase="train",
        iteration=3,
        iterations=10,
        env_steps=12345,
        started=time.time() - 20,
    )
    line = display.status_line()
    assert line.startswith("0/2 cells done")
    assert "sim/mrpl/seed=0 train it 3/10 env 12,345" in line
    # 2 iterations took 20 s, 8 remain: about 80 s
    eta = line.split("ETA ")[1]
    assert eta in {format_duration(s) for s in range(78, 83)}


def test_not_a_terminal_prints_one_line_per_cell(tmp_path):
    stream = io.StringIO()
    specs = [_spec(tmp_path, "mrpl", True), _spec(tmp_path, "he-ng", False)]
    with Display(specs, stream=stream) as display:
        display.finished(specs[0], 61.0)
        display.finished(specs[1], 2.0, "ValueError: boom")
    assert stream.getvalue().splitlines() == [
        "[1/2] sim/mrpl/seed=0 done in 1:01",
        "[2/2] sim/he-ng/seed=0 FAILED: ValueError: boom",
    ]
