"""The results store: one folder per cell, written atomically and closed by a completion marker.

Layout (docs/ARCHITECTURE.md, the contract with the analysis)::

    <root>/<profile>/<suite>/<method>/seed=<n>/
        config.json  manifest.json  train.csv (recipe owners)  adapt.csv  checkpoints/  DONE

Every file is written to a temporary name and renamed over its target, so a killed process leaves
either the old file or the new one, never half of one. ``DONE`` is written last and holds the
SHA-256 of every result file: a cell whose marker is missing is partial (resumed from its last
checkpoint), and one whose files no longer match their hashes (a truncated CSV, say) is corrupt
and recomputed. Only ``manifest.json`` (times, host) may differ between two equal runs; CSV floats
are written with ``repr`` so that equal numbers give equal bytes.

Next to the cells, ``<root>/<profile>/.progress/`` holds one small JSON file per running or failed
cell (for the live display and ``status``); it is not part of the results.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

TRAIN_COLUMNS = ("iteration", "env_steps", "method", "task", "metric", "value")
ADAPT_COLUMNS = ("task", "label", "session", "trial", "env_steps", "metric", "value")
RESULT_FILES = ("config.json", "train.csv", "adapt.csv")
DONE = "DONE"
MANIFEST = "manifest.json"
CHECKPOINTS = "checkpoints"
KEEP_CHECKPOINTS = 2
"""How many checkpoints a cell keeps: the newest, and one to fall back to if the newest is bad."""


class StoreError(ValueError):
    """Results that cannot be used as asked (e.g. a cell computed with another config)."""


@dataclass(frozen=True)
class CellId:
    """The identity of a cell in the grid."""

    suite: str
    method: str
    seed: int

    def __str__(self) -> str:
        return f"{self.suite}/{self.method}/seed={self.seed}"

    @property
    def key(self) -> str:
        """A file-name-safe form of the identity."""
        return f"{self.suite}.{self.method}.seed={self.seed}"


def cell_dir(profile_dir: Path, cell: CellId) -> Path:
    """The folder of ``cell`` under a profile's results folder."""
    return Path(profile_dir) / cell.suite / cell.method / f"seed={cell.seed}"


# ---------------------------------------------------------------------------------------------
# Atomic files


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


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


def check_csv(path: Path, columns: Sequence[str]) -> str | None:
    """Why the CSV at ``path`` is unusable (wrong header, ragged or cut-off rows), or None if it is fine."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        return f"{path.name} unreadable: {err}"
    if not text.endswith("\n"):
        return f"{path.name} is truncated (no final newline)"
    lines = text.splitlines()
    if not lines or tuple(lines[0].split(",")) != tuple(columns):
        return f"{path.name} has a wrong header"
    value_at = columns.index("value")
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != len(columns):
            return f"{path.name} line {number} has {len(fields)} fields, expected {len(columns)}"
        if fields[value_at]:
            try:
                float(fields[value_at])
            except ValueError:
                return f"{path.name} line {number} has a non-numeric value {fields[value_at]!r}"
    return None


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ---------------------------------------------------------------------------------------------
# Cells: state, completion, cleaning


@dataclass(frozen=True)
class CellState:
    """What is on disk for a cell: ``missing``, ``partial`` (no marker), ``corrupt`` or ``done``."""

    state: str
    reason: str = ""
    checkpoint_iteration: int | None = None


def inspect_cell(folder: Path) -> CellState:
    """The state of the cell in ``folder``; a ``done`` cell has a marker whose hashes all match."""
    folder = Path(folder)
    checkpoint = latest_checkpoint_iteration(folder)
    if not folder.exists():
        return CellState("missing")
    marker = folder / DONE
    if not marker.exists():
        return CellState("partial", "no completion marker", checkpoint)
    try:
        recorded = json.loads(marker.read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return CellState("corrupt", "unreadable completion marker", checkpoint)
    for name, digest in recorded.items():
        path = folder / name
        if not path.exists():
            return CellState("corrupt", f"{name} is missing", checkpoint)
        if name.endswith(".csv"):
            columns = TRAIN_COLUMNS if name == "train.csv" else ADAPT_COLUMNS
            problem = check_csv(path, columns)
            if problem:
                return CellState("corrupt", problem, checkpoint)
        if sha256(path) != digest:
            return CellState("corrupt", f"{name} differs from what was written", checkpoint)
    if not (folder / MANIFEST).exists():
        return CellState("corrupt", "manifest.json is missing", checkpoint)
    return CellState("done")


def mark_done(folder: Path, files: Sequence[str]) -> None:
    """Write the completion marker, with the hash of every result file, as the cell's last write."""
    digests = {name: sha256(Path(folder) / name) for name in files}
    write_atomic(Path(folder) / DONE, canonical_json({"files": digests}))


def clear_results(folder: Path) -> None:
    """Remove a partial or corrupt cell's result files, keeping its config and checkpoints."""
    for name in (DONE, MANIFEST, "train.csv", "adapt.csv"):
        path = Path(folder) / name
        if path.exists():
            path.unlink()


def check_config(folder: Path, config: dict[str, Any], cell: CellId) -> None:
    """Raise if the cell in ``folder`` was computed with a config other than ``config``."""
    path = Path(folder) / "config.json"
    if not path.exists():
        return
    try:
        existing = json.loads(path.read_text())
    except ValueError:
        return  # a cut-off config of a cell that never finished: rewritten
    wanted = json.loads(canonical_json(config))
    if existing != wanted:
        diff = _first_difference(existing, wanted)
        raise StoreError(f"cell {cell} in {folder} was computed with another config ({diff}); "
                         f"use another --results folder or remove that cell")


def _first_difference(old: Any, new: Any, where: str = "") -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            if old.get(key, "<absent>") != new.get(key, "<absent>"):
                return _first_difference(old.get(key, "<absent>"), new.get(key, "<absent>"), f"{where}.{key}")
    return f"{where.lstrip('.')}: {old!r} on disk, {new!r} requested"


# ---------------------------------------------------------------------------------------------
# Checkpoints: torch.save of a tree that torch.load(weights_only=True) accepts

_NDARRAY = "__ndarray__"


def to_safe(value: Any) -> Any:
    """``value`` with numpy arrays and scalars turned into tagged bytes, so ``weights_only`` loads it,
    and tensors copied into storage of their own size: ``torch.save`` writes a view's whole storage,
    which would make the bytes of a checkpoint depend on how its tensors came to be, not only on
    their values (the completion marker holds the final checkpoint's hash)."""
    import torch

    if isinstance(value, torch.Tensor):
        return value.detach().clone(memory_format=torch.contiguous_format)
    if isinstance(value, np.ndarray | np.generic):
        array = np.asarray(value)
        if array.dtype.hasobject:
            raise StoreError("a state dict holds a numpy object array, which cannot be checkpointed safely")
        return {_NDARRAY: np.ascontiguousarray(array).tobytes(), "dtype": array.dtype.str,
                "shape": list(array.shape), "scalar": isinstance(value, np.generic)}
    if isinstance(value, str):
        # one object per distinct string: pickle's memo then writes the same bytes whether a string
        # was created in this run or came back from a checkpoint
        return sys.intern(value)
    if isinstance(value, dict):
        return {to_safe(k): to_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [to_safe(v) for v in value]
    if isinstance(value, tuple):
        return tuple(to_safe(v) for v in value)
    return value


def from_safe(value: Any) -> Any:
    """The inverse of :func:`to_safe`."""
    if isinstance(value, dict):
        if _NDARRAY in value:
            array = np.frombuffer(value[_NDARRAY], dtype=np.dtype(value["dtype"]))
            array = array.reshape(value["shape"]).copy()
            return array[()] if value["scalar"] else array
        return {k: from_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [from_safe(v) for v in value]
    if isinstance(value, tuple):
        return tuple(from_safe(v) for v in value)
    return value


def checkpoint_path(folder: Path, iteration: int) -> Path:
    return Path(folder) / CHECKPOINTS / f"iter_{iteration:06d}.pt"


def checkpoint_iterations(folder: Path) -> list[int]:
    """Iterations of the checkpoints on disk, newest first."""
    found = []
    for path in (Path(folder) / CHECKPOINTS).glob("iter_*.pt"):
        try:
            found.append(int(path.stem.removeprefix("iter_")))
        except ValueError:
            continue
    return sorted(found, reverse=True)


def latest_checkpoint_iteration(folder: Path) -> int | None:
    iterations = checkpoint_iterations(folder)
    return iterations[0] if iterations else None


def save_checkpoint(folder: Path, iteration: int, payload: dict[str, Any]) -> Path:
    """Save ``payload`` as the checkpoint of ``iteration`` (atomically) and prune older ones."""
    import torch

    buffer = io.BytesIO()
    torch.save(to_safe(payload), buffer)
    path = checkpoint_path(folder, iteration)
    write_atomic(path, buffer.getvalue())
    for old in checkpoint_iterations(folder)[KEEP_CHECKPOINTS:]:
        checkpoint_path(folder, old).unlink(missing_ok=True)
    return path


def load_checkpoint(path: Path, required: Sequence[str] = ()) -> dict[str, Any]:
    """A checkpoint, loaded with ``weights_only=True``; raises StoreError if it is unreadable."""
    import torch

    try:
        payload = torch.load(path, weights_only=True, map_location="cpu")
    except Exception as err:  # noqa: BLE001 - any failure to unpickle means a bad file
        raise StoreError(f"checkpoint {path} is unreadable: {type(err).__name__}: {err}") from None
    if not isinstance(payload, dict) or any(k not in payload for k in required):
        raise StoreError(f"checkpoint {path} lacks one of {list(required)}")
    return from_safe(payload)


def load_latest_checkpoint(folder: Path, required: Sequence[str], report) -> dict[str, Any] | None:
    """The newest good checkpoint of a cell; bad ones are reported, removed and skipped."""
    for iteration in checkpoint_iterations(folder):
        path = checkpoint_path(folder, iteration)
        try:
            return load_checkpoint(path, required)
        except StoreError as err:
            report(f"{err}; falling back to an earlier one")
            path.unlink(missing_ok=True)
    return None


# ---------------------------------------------------------------------------------------------
# Progress files (live display and `status`; not results)

PROGRESS = ".progress"


def progress_path(profile_dir: Path, cell: CellId) -> Path:
    return Path(profile_dir) / PROGRESS / f"{cell.key}.json"


def write_progress(profile_dir: Path, cell: CellId, **fields: Any) -> None:
    """Record what a cell is doing now (state, iteration, env steps, times, error)."""
    fields.setdefault("updated", time.time())
    write_atomic(progress_path(profile_dir, cell), json.dumps(fields).encode())


def read_progress(profile_dir: Path, cell: CellId) -> dict[str, Any] | None:
    path = progress_path(profile_dir, cell)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def clear_progress(profile_dir: Path, cell: CellId) -> None:
    progress_path(profile_dir, cell).unlink(missing_ok=True)
