"""A cache of the tidy frames read from a profile's logs, keyed by the bytes of the logs themselves.

Reading and checking 180 cells' CSVs line by line takes most of a figures run's first seconds; the
frames they give depend only on those bytes (and on this reader's code). So the frames of one set
of logs are written once, after the logs passed every check, into ``.cache/analysis/`` of the
checkout (gitignored; ``MRPL_ANALYSIS_CACHE`` names another folder, or ``off``), under the SHA-256
of every cell's identity and the SHA-256 of its CSVs. A changed, added or removed log changes the
key, so a stale entry is never read; a damaged log misses the cache and fails its check as before.
Entries are plain NumPy arrays (``np.load`` without pickle), so reading one runs no code from it.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.store import ADAPT_CSV, TRAIN_CSV, sha256

FORMAT = 1
"""Bumped whenever the frames a reader builds from the same logs change (new columns, dtypes)."""
CACHE_ENV = "MRPL_ANALYSIS_CACHE"
DEFAULT_FOLDER = Path(__file__).resolve().parents[2] / ".cache" / "analysis"
KEEP = 4
"""Entries kept: the newest few (the reference, the smoke results, a run in progress)."""


def folder() -> Path | None:
    """Where entries live, or None when the cache is off (``MRPL_ANALYSIS_CACHE=off``)."""
    chosen = os.environ.get(CACHE_ENV, "")
    if chosen.lower() == "off":
        return None
    return Path(chosen) if chosen else DEFAULT_FOLDER


def key(cells: Sequence, names: Sequence[str]) -> str:
    """The SHA-256 of the reader's format, the ``names`` its name columns may hold, and, per cell in
    order, its suite, method, seed and the SHA-256 of each of its CSVs (``-`` for a missing one)."""
    digest = hashlib.sha256(f"format {FORMAT}\nnames {' '.join(names)}\n".encode())
    for cell in cells:
        files = [cell.path / name for name in (ADAPT_CSV, TRAIN_CSV)]
        hashes = [sha256(path) if path.is_file() else "-" for path in files]
        digest.update(f"{cell.suite}/{cell.method}/{cell.seed} {' '.join(hashes)}\n".encode())
    return digest.hexdigest()


def read(entry_key: str) -> dict[str, pd.DataFrame] | None:
    """The frames stored under ``entry_key``, or None when there are none (or they are unreadable)."""
    where = folder()
    if where is None:
        return None
    path = where / f"{entry_key}.npz"
    try:
        with np.load(path, allow_pickle=False) as stored:
            arrays = {name: stored[name] for name in stored.files}
    except (OSError, ValueError, KeyError):
        return None
    frames = {}
    for name in arrays["frames"].tolist():
        columns = {}
        for column in arrays[f"{name}/columns"].tolist():
            prefix = f"{name}/{column}"
            if f"{prefix}/categories" in arrays:
                dtype = pd.CategoricalDtype(arrays[f"{prefix}/categories"].tolist())
                columns[column] = pd.Categorical.from_codes(arrays[f"{prefix}/codes"], dtype=dtype)
            else:
                columns[column] = arrays[prefix]
        frames[name] = pd.DataFrame(columns)
    os.utime(path)  # the newest-used entries are the ones kept
    return frames


def write(entry_key: str, frames: Mapping[str, pd.DataFrame]) -> None:
    """Store ``frames`` (columns of numbers or categories only) under ``entry_key``; a folder that
    cannot be written leaves the cache empty, never the reader failed."""
    where = folder()
    if where is None:
        return
    arrays: dict[str, np.ndarray] = {"frames": np.array(list(frames), dtype=str)}
    for name, frame in frames.items():
        arrays[f"{name}/columns"] = np.array(list(frame.columns), dtype=str)
        for column in frame.columns:
            values = frame[column]
            if isinstance(values.dtype, pd.CategoricalDtype):
                if not all(isinstance(c, str) for c in values.cat.categories):
                    return  # categories of names only: stored as text
                arrays[f"{name}/{column}/categories"] = np.array(values.cat.categories.tolist(), dtype=str)
                arrays[f"{name}/{column}/codes"] = values.cat.codes.to_numpy()
            elif values.dtype.kind in "iuf":
                arrays[f"{name}/{column}"] = values.to_numpy()
            else:
                return  # a column of another kind: not cached, read from the logs every time
    try:
        where.mkdir(parents=True, exist_ok=True)
        partial = where / f".{entry_key}.{os.getpid()}.npz"
        with open(partial, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(partial, where / f"{entry_key}.npz")
        _prune(where)
    except OSError:
        return


def _prune(where: Path) -> None:
    """Remove all but the ``KEEP`` most recently used entries."""
    entries = sorted(where.glob("*.npz"), key=lambda p: p.stat().st_mtime, reverse=True)
    for stale in entries[KEEP:]:
        stale.unlink(missing_ok=True)


__all__ = ["CACHE_ENV", "folder", "key", "read", "write"]
