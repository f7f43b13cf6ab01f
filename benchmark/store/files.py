"""Bytes on disk: atomic writes, exact JSON and CSV encodings, hashes, a writability probe.

Every file of the store is written to a temporary name and renamed over its target, so a killed
process leaves either the old file or the new one, never half of one. JSON has sorted keys and
CSV floats are written with ``repr``, so that equal values give equal bytes (and equal hashes in
the completion marker).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.store.layout import StoreError


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    A failed write (a full disk, say) removes its temporary file and leaves ``path`` as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def check_writable(folder: Path, what: str = "results") -> None:
    """Raise a one-line StoreError unless files can be written in ``folder`` (created if missing).

    Checked by writing and removing a probe file, because permission bits do not tell (root may
    write anywhere the mode forbids, yet not in ``/proc``). Folders this check had to create are
    removed again, so a refused command leaves nothing behind.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise StoreError(f"cannot write {what} to {folder}: it is a file, not a folder")
    missing = []
    parent = folder
    while not parent.exists() and parent != parent.parent:
        missing.append(parent)
        parent = parent.parent
    probe = folder / f".write-probe.{os.getpid()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise StoreError(f"cannot write {what} to {folder}: {err.strerror or err}") from None
    finally:
        for created in missing:  # deepest first
            try:
                created.rmdir()
            except OSError:
                pass


def canonical_json(value: Any) -> bytes:
    """JSON with sorted keys and a fixed layout, so that equal values give equal bytes."""
    return (json.dumps(value, sort_keys=True, indent=2, allow_nan=True) + "\n").encode()


def format_field(value: Any) -> str:
    """One CSV field: ``repr`` of floats (exact round trip), integers as they are, None as empty."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        value = float(value)
        return repr(value) if math.isfinite(value) else {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
    text = str(value)
    if any(c in text for c in ',"\n\r'):
        raise StoreError(f"CSV field {text!r} contains a separator")
    return text


def csv_bytes(columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> bytes:
    """A whole CSV file: the header, then one line per row."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        if len(row) != len(columns):
            raise StoreError(f"row {row!r} has {len(row)} fields, expected {len(columns)}")
        writer.writerow([format_field(v) for v in row])
    return buffer.getvalue().encode()


def sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, as the completion marker records it."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
