"""Progress files: what each running or failed cell is doing, for the live display and ``status``.

One small JSON file per cell in ``<profile>/.progress/`` (``layout.progress_path``); not part of
the results, and written on a best-effort basis.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from benchmark.store.files import write_atomic
from benchmark.store.layout import CellId, progress_path


def write_progress(profile_dir: Path, cell: CellId, **fields: Any) -> None:
    """Record what a cell is doing now (state, iteration, env steps, times, error).

    Best effort: progress is advisory (display and ``status``), so a failed write (a full disk)
    is ignored here and surfaces where it matters, at the cell's next result write.
    """
    fields.setdefault("updated", time.time())
    try:
        write_atomic(progress_path(profile_dir, cell), json.dumps(fields).encode())
    except OSError:
        pass


def read_progress(profile_dir: Path, cell: CellId) -> dict[str, Any] | None:
    """The progress file of ``cell``, or None when it has none (or an unreadable one)."""
    path = progress_path(profile_dir, cell)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def clear_progress(profile_dir: Path, cell: CellId) -> None:
    """Remove the progress file of a cell that has finished."""
    progress_path(profile_dir, cell).unlink(missing_ok=True)
