"""Progress of a run: the live display on stderr, and ``status`` (what each cell of a grid is doing).

Workers (in this process, in a pool, or on Ray nodes that share the results folder) record what
they are doing in the progress files of the store; a daemon thread here reads them twice a second
and redraws one status line: cells done of the total, the current cells' iteration and env steps,
and an ETA. When stderr is not a terminal (CI, logs) it stays quiet except for one line per
finished cell. ``status`` reads the same files afterwards, from any process: a progress file says
``running`` until its cell ends, so a cell counts as running only while its process is alive.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from benchmark import store
from benchmark.runner.cellspec import CellSpec


def format_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Display:
    """Progress of the cells of one run; thread-safe ``finished`` calls from the scheduler."""

    def __init__(self, specs: Sequence[CellSpec], stream: TextIO | None = None, interval: float = 0.5):
        self.specs = list(specs)
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = interval
        self.started = time.time()
        self.done = 0
        self.failed = 0
        self.durations: dict[bool, list[float]] = {True: [], False: []}
        self.finished_cells: set = set()
        self.lock = threading.Lock()
        self.stop_event = threading.Event()
        self.thread: threading.Thread | None = None
        self.width = 0

    # -- lifecycle -----------------------------------------------------------------------------

    def __enter__(self) -> Display:
        if self.tty:
            self.thread = threading.Thread(target=self._loop, daemon=True)
            self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop_event.set()
        if self.thread is not None:
            self.thread.join(timeout=2)
        if self.tty:
            self._write("\r" + " " * self.width + "\r")

    def _loop(self) -> None:
        while not self.stop_event.wait(self.interval):
            self.redraw()

    def _write(self, text: str) -> None:
        with self.lock:
            self.stream.write(text)
            self.stream.flush()

    # -- events --------------------------------------------------------------------------------

    def skipped(self, count: int) -> None:
        """Cells found complete on disk: counted as done, nothing to do."""
        self.done += count
        if count:
            self.line(f"{count} of {len(self.specs)} cells already complete, skipped")

    def finished(self, spec: CellSpec, seconds: float, error: str | None = None) -> None:
        self.finished_cells.add(spec.cell)
        if error is None:
            self.done += 1
            self.durations[spec.trains].append(seconds)
            self.line(
                f"[{self.done + self.failed}/{len(self.specs)}] {spec.cell} done in "
                f"{format_duration(seconds)}"
            )
        else:
            self.failed += 1
            self.line(f"[{self.done + self.failed}/{len(self.specs)}] {spec.cell} FAILED: {error}")

    def line(self, text: str) -> None:
        """A permanent line (above the status line on a terminal)."""
        clear = "\r" + " " * self.width + "\r" if self.tty else ""
        self._write(f"{clear}{text}\n")

    # -- the status line -----------------------------------------------------------------------

    def status_line(self) -> str:
        now = time.time()
        running = []
        remaining_estimate = 0.0
        for spec in self.specs:
            if spec.cell in self.finished_cells:
                continue
            info = store.read_progress(Path(spec.profile_dir), spec.cell)
            if info and info.get("state") == "running":
                running.append((spec, info))
            remaining_estimate += self._estimate(spec, info, now)
        failed = f", {self.failed} failed" if self.failed else ""
        parts = [f"{self.done}/{len(self.specs)} cells done{failed}"]
        for spec, info in running[:2]:
            text = f"{spec.cell} {info.get('phase', '')}"
            if info.get("phase") in ("train", "evaluate") and info.get("iterations"):
                text += (
                    f" it {info.get('iteration')}/{info.get('iterations')} env {info.get('env_steps', 0):,}"
                )
            elif info.get("phase") == "adapt":
                text += f" trial {info.get('trial')}/{info.get('trials')}"
            parts.append(text)
        if len(running) > 2:
            parts.append(f"+{len(running) - 2} running")
        parts.append(f"elapsed {format_duration(now - self.started)}")
        if remaining_estimate > 0:
            workers = max(1, len(running))
            parts.append(f"ETA {format_duration(remaining_estimate / workers)}")
        return " | ".join(parts)

    def _estimate(self, spec: CellSpec, info: dict | None, now: float) -> float:
        """Seconds this unfinished cell still needs: from its own iteration rate while it trains,
        else the mean duration of finished cells of its kind."""
        if info and info.get("iterations") and info.get("iteration", 0) > 1:
            spent = now - info.get("started", now)
            per_iteration = spent / (info["iteration"] - 1)
            return per_iteration * (info["iterations"] - info["iteration"] + 1)
        same = self.durations[spec.trains]
        return sum(same) / len(same) if same else 0.0

    def redraw(self) -> None:
        text = self.status_line()
        pad = max(0, self.width - len(text))
        self.width = max(self.width, len(text))
        self._write("\r" + text + " " * pad)


# ---------------------------------------------------------------------------------------------
# status


def alive(info: dict) -> bool:
    """Whether the process named in a progress file still runs (unknowable on another host, where a
    file updated within the hour is taken to be alive)."""
    if info.get("host") != socket.gethostname():
        return time.time() - info.get("updated", 0) < 3600
    try:
        os.kill(int(info.get("pid", -1)), 0)
    except (OSError, ValueError):
        return False
    return True


def describe_cell(spec: CellSpec, now: float) -> tuple[str, str]:
    """The kind (done, running, failed, remaining) of one cell of the grid and a detail to show."""
    kind, detail = _describe(spec, now)
    other = store.finished_under_other_config(spec.folder, spec.config) if kind == "done" else None
    if other is not None:  # the cell run refuses: said here too, so that the two agree
        detail = (
            f"{detail + '; ' if detail else ''}computed with another config ({other}): "
            f"run refuses it (another --results folder, or remove the cell)"
        )
    return kind, detail


def _describe(spec: CellSpec, now: float) -> tuple[str, str]:
    state = store.inspect_cell(spec.folder)
    info = store.read_progress(Path(spec.profile_dir), spec.cell)
    if state.state == "done":
        wall, resumed = cell_time(spec.folder)
        detail = "" if wall is None else f"took {format_duration(wall)}"
        if resumed is not None:
            detail += f" (its last run, resumed from iteration {resumed})"
        return "done", detail
    if info and info.get("state") == "running" and alive(info):
        detail = f"{info.get('phase', '')} elapsed {format_duration(now - info.get('started', now))}"
        if info.get("phase") == "train":
            detail += f" iteration {info.get('iteration')}/{info.get('iterations')}"
        return "running", detail
    if info and info.get("state") == "failed":
        return "failed", info.get("error", "")
    if (
        state.state == "corrupt"
        and store.unshipped_checkpoints(spec.folder)
        and store.inspect_logs(spec.folder).state == "done"
    ):
        # the logs figures read are intact; only the trained model is absent (run retrains it)
        return "done", "logs complete, checkpoint not shipped"
    detail = ""
    if state.state == "corrupt":
        detail = f"damaged: {state.reason}"
    elif state.state == "partial":
        detail = state.reason
    if state.checkpoint_iteration is not None:
        detail += f" (checkpoint at iteration {state.checkpoint_iteration})"
    return "remaining", detail


def cell_time(folder: Path) -> tuple[float | None, int | None]:
    """A finished cell's wall time from its manifest (None when unreadable) and the iteration its last
    run resumed from (None when it ran from the start): a resumed cell's time is its last run's only."""
    try:
        manifest = json.loads((Path(folder) / store.MANIFEST).read_text())
    except (OSError, ValueError):
        return None, None
    wall = manifest.get("wall_s") if isinstance(manifest, dict) else None
    resumed = manifest.get("resumed_from_iteration") if isinstance(manifest, dict) else None
    wall = float(wall) if isinstance(wall, (int, float)) else None
    return wall, resumed if isinstance(resumed, int) else None


def summed_time(walls: Sequence[tuple[float | None, int | None]]) -> str:
    """'summed cell time 2:31:07 over 9 finished cells (2 resumed: their last runs only)' from the
    finished cells' ``cell_time``, or '' when none has a readable time."""
    known = [wall for wall, _ in walls if wall is not None]
    if not known:
        return ""
    resumed = sum(r is not None for _, r in walls)
    note = f" ({resumed} resumed: their last runs only)" if resumed else ""
    return f"summed cell time {format_duration(sum(known))} over {len(known)} finished cells{note}"


def print_status(specs: Sequence[CellSpec], where: Path, stream: TextIO | None = None) -> int:
    """``status``: one line per cell of the grid (done and how long it took, running and for how
    long, failed and why, remaining), the finished cells' summed time (what the grid costs a machine,
    whatever ran in parallel), then the counts; returns the exit status (0)."""
    stream = stream or sys.stdout
    counts = {"done": 0, "running": 0, "failed": 0, "remaining": 0}
    now = time.time()
    walls = []
    for spec in specs:
        kind, detail = describe_cell(spec, now)
        counts[kind] += 1
        if kind == "done":
            walls.append(cell_time(spec.folder))
        print(f"{kind:9s} {spec.cell}  {detail}".rstrip(), file=stream)
    total = summed_time(walls)
    if total:
        print(total, file=stream)
    print(  # last, as the summary
        ", ".join(f"{n} {k}" for k, n in counts.items()) + f" of {len(specs)} cells in {where}", file=stream
    )
    return 0
