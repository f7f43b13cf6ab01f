"""The live progress display of a run, on stderr.

Workers (in this process, in a pool, or on Ray nodes that share the results folder) record what
they are doing in the progress files of the store; a daemon thread here reads them twice a second
and redraws one status line: cells done of the total, the current cells' iteration and env steps,
and an ETA. When stderr is not a terminal (CI, logs) it stays quiet except for one line per
finished cell.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from benchmark import store
from benchmark.cell import CellSpec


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
            self.line(f"[{self.done + self.failed}/{len(self.specs)}] {spec.cell} done in "
                      f"{format_duration(seconds)}")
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
                text += (f" it {info.get('iteration')}/{info.get('iterations')}"
                         f" env {info.get('env_steps', 0):,}")
            elif info.get("phase") == "adapt":
                text += f" task {info.get('task')}/{info.get('tasks')}"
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
