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
cell (for the live display and ``status``), and ``<root>/.last-run`` names the profile last run
into ``<root>`` (so that ``figures`` and ``status`` read the run just made when a root holds
several); neither is part of the results.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import shutil
import socket
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.errors import UserError

TRAIN_COLUMNS = ("iteration", "env_steps", "method", "task", "metric", "value")
ADAPT_COLUMNS = ("task", "label", "session", "trial", "env_steps", "metric", "value")
RESULT_FILES = ("config.json", "train.csv", "adapt.csv")
DONE = "DONE"
MANIFEST = "manifest.json"
CHECKPOINTS = "checkpoints"
KEEP_CHECKPOINTS = 2
"""How many checkpoints a cell keeps: the newest, and one to fall back to if the newest is bad."""
CHECKPOINT_KEYS = ("iteration", "env_steps", "agent", "sampler", "rows")
"""What every checkpoint holds: where training stood, the agent's and the sampler's state, and the
train.csv rows so far (so that a resumed cell writes the same log as an uninterrupted one)."""


class StoreError(UserError):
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
    link = link_problem(folder)
    if link:
        return CellState("corrupt", link)
    checkpoint = latest_checkpoint_iteration(folder)
    if not folder.exists():
        return CellState("missing")
    marker = folder / DONE
    if not marker.exists():
        return CellState("partial", "no completion marker", checkpoint)
    recorded = _recorded(folder)
    if recorded is None:
        return CellState("corrupt", "unreadable completion marker", checkpoint)
    for name, digest in recorded.items():
        problem = _file_problem(folder, name, digest)
        if problem:
            return CellState("corrupt", problem, checkpoint)
    if not (folder / MANIFEST).exists():
        return CellState("corrupt", "manifest.json is missing", checkpoint)
    problem = placement_problem(folder)
    if problem:
        return CellState("corrupt", problem, checkpoint)
    return CellState("done")


def _recorded(folder: Path) -> dict[str, str] | None:
    """The hashes the completion marker records, or None when it is missing or unreadable."""
    try:
        recorded = json.loads((Path(folder) / DONE).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return recorded if isinstance(recorded, dict) else None


def _is_checkpoint(name: str) -> bool:
    return name.startswith(f"{CHECKPOINTS}/")


def inspect_logs(folder: Path) -> CellState:
    """The state of a cell's logs alone: what ``figures``, ``table`` and ``status`` may read.

    Like :func:`inspect_cell`, but the trained model (the final checkpoint the marker also
    records) is not required, since results folders may ship without checkpoints (the reference
    run does). Every log file on disk must be recorded by the marker and match its hash: a CSV
    cut at a line boundary parses, but is caught by its hash.
    """
    folder = Path(folder)
    link = link_problem(folder)
    if link:
        return CellState("corrupt", link)
    if not folder.exists():
        return CellState("missing")
    if not (folder / DONE).exists():
        return CellState("partial", "no completion marker")
    recorded = _recorded(folder)
    if recorded is None:
        return CellState("corrupt", "unreadable completion marker")
    if "adapt.csv" not in recorded or "config.json" not in recorded:
        return CellState("corrupt", "the completion marker does not record adapt.csv and config.json")
    for name in RESULT_FILES:
        if (folder / name).exists() and name not in recorded:
            return CellState("corrupt", f"{name} is not recorded by the completion marker")
    for name, digest in recorded.items():
        if _is_checkpoint(name):
            continue
        problem = _file_problem(folder, name, digest)
        if problem:
            return CellState("corrupt", problem)
    if not (folder / MANIFEST).exists():
        return CellState("corrupt", "manifest.json is missing")
    problem = placement_problem(folder)
    if problem:
        return CellState("corrupt", problem)
    return CellState("done")


def link_problem(folder: Path) -> str | None:
    """Why ``folder`` (``<suite>/<method>/seed=<n>``) cannot be trusted as a cell of its own place:
    it, or its method or suite folder, is a symbolic link. A linked cell reads another cell's
    results under this cell's name, and recomputing it would write through the link, possibly
    outside the results folder; so links are refused, never followed."""
    folder = Path(folder)
    for level in (folder, folder.parent, folder.parent.parent):
        if level.is_symlink():
            target = os.readlink(level)
            return f"{level.name} is a symbolic link (to {target}); a cell must be a folder of its own"
    return None


def placement_problem(folder: Path) -> str | None:
    """Why a finished cell's recorded identity (config.json: suite, method, seed and cell seed)
    does not match the place it sits in, or None if it does: a cell copied or moved into another
    cell's place passes every checksum, and would be drawn as the wrong method."""
    from benchmark.seeds import cell_seed

    folder = Path(folder)
    try:
        place = CellId(folder.parent.parent.name, folder.parent.name, int(folder.name.removeprefix("seed=")))
    except ValueError:
        return f"{folder.name} is not a seed=<n> folder"
    try:
        config = json.loads((folder / "config.json").read_text())
        recorded = CellId(str(config["suite"]), str(config["method"]), int(config["seed"]))
        recorded_seed = int(config["cell_seed"])
    except (OSError, ValueError, KeyError, TypeError):
        return "config.json does not record the cell's suite, method, seed and cell seed"
    if recorded != place:
        return f"config.json is that of cell {recorded}, not of the cell whose place it sits in"
    if recorded_seed != cell_seed(place.seed, place.suite, place.method):
        return f"config.json records cell seed {recorded_seed}, not that of cell {place}"
    return None


def unshipped_checkpoints(folder: Path) -> list[str]:
    """Checkpoints the completion marker records that are absent (not shipped, or removed)."""
    recorded = _recorded(folder) or {}
    return sorted(n for n in recorded if _is_checkpoint(n) and not (Path(folder) / n).exists())


def _file_problem(folder: Path, name: str, digest: str) -> str | None:
    """Why the recorded file ``name`` of a cell is unusable, or None if it matches its hash."""
    path = Path(folder) / name
    if not path.exists():
        return f"{name} is missing"
    if name.endswith(".csv"):
        problem = check_csv(path, TRAIN_COLUMNS if name == "train.csv" else ADAPT_COLUMNS)
        if problem:
            return problem
    try:
        if sha256(path) != digest:
            return f"{name} differs from what was written"
    except OSError as err:
        return f"{name} unreadable: {err.strerror or err}"
    return None


def finished_cell_folders(profile_dir: Path) -> list[Path]:
    """Every ``<suite>/<method>/seed=<n>`` folder under ``profile_dir`` that has a completion marker."""
    return sorted(p.parent for p in Path(profile_dir).glob(f"*/*/seed=*/{DONE}") if p.parent.is_dir())


def holds_cells(profile_dir: Path) -> bool:
    """Whether ``profile_dir`` holds any cell folder (finished or not) or a running cell's progress."""
    profile_dir = Path(profile_dir)
    return any(p.is_dir() for p in profile_dir.glob("*/*/seed=*")) or any(
        profile_dir.glob(f"{PROGRESS}/*.json")
    )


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


def check_config(
    folder: Path, config: dict[str, Any], cell: CellId, replace: Callable[[str], None] | None = None
) -> bool:
    """Whether the cell in ``folder`` may be computed with ``config``; True if it was replaced.

    A cell whose completion marker vouches for its config.json (the hash matches) and whose
    config differs is an error: it holds finished work of another configuration, which is never
    overwritten. A cell that never finished (or whose config.json is damaged) under another
    config holds nothing worth keeping and would only block the corrected rerun (its
    checkpoints belong to the other config): with ``replace`` (the runner, about to compute the
    cell) it is removed and ``replace`` receives a one-line notice; without it (planning, which
    writes nothing) it is accepted as it is.
    """
    folder = Path(folder)
    link = link_problem(folder)
    if link:
        raise StoreError(f"cell {cell}: {link}; replace the link by the cell's own folder or remove it")
    path = folder / "config.json"
    if not path.exists():
        return False
    existing, diff = _config_difference(path, config)
    if diff is None:
        return False
    if existing is not None and _config_vouched(folder):
        raise StoreError(
            f"cell {cell} in {folder} was computed with another config ({diff}); "
            f"use another --results folder or remove that cell"
        )
    if replace is None:
        return False
    why = (
        "never finished, under another config"
        if not (folder / DONE).exists()
        else "config.json differs from what was written"
    )
    remove_cell(folder)
    replace(f"cell {cell}: {why} ({diff}); starting it afresh")
    return True


def _config_difference(path: Path, config: dict[str, Any]) -> tuple[Any, str | None]:
    """The config.json at ``path`` (None if unreadable) and its first difference from ``config``."""
    try:
        existing = json.loads(path.read_text())
    except (OSError, ValueError):
        return None, "config.json is unreadable"  # a damaged config, whatever it was
    wanted = json.loads(canonical_json(config))
    return existing, None if existing == wanted else _first_difference(existing, wanted)


def finished_under_other_config(folder: Path, config: dict[str, Any]) -> str | None:
    """How the finished cell in ``folder`` differs from ``config`` when its marker vouches for
    another config (the cell :func:`check_config` refuses), else None: ``status`` says so."""
    path = Path(folder) / "config.json"
    if not path.exists() or not _config_vouched(folder):
        return None
    return _config_difference(path, config)[1]


def _config_vouched(folder: Path) -> bool:
    """Whether the completion marker records config.json with the hash it has now."""
    recorded = _recorded(folder)
    if not recorded or "config.json" not in recorded:
        return False
    try:
        return sha256(Path(folder) / "config.json") == recorded["config.json"]
    except OSError:
        return False


def remove_cell(folder: Path) -> None:
    """Remove a cell's folder with everything in it (results, marker and checkpoints)."""
    folder = Path(folder)
    if folder.is_dir():
        shutil.rmtree(folder)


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
        return {
            _NDARRAY: np.ascontiguousarray(array).tobytes(),
            "dtype": array.dtype.str,
            "shape": list(array.shape),
            "scalar": isinstance(value, np.generic),
        }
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


def load_trained_state(profile_dir: Path, owner: CellId, iterations: int, needed_by: str) -> dict[str, Any]:
    """The trained model of a recipe: the agent state in the final checkpoint of its owner's cell.

    The one loader of a trained model, for the cells that use one and for ``render``. The owner's
    cell must be complete, its final checkpoint included (the marker holds its hash), so that no
    model of an unfinished or damaged training run is ever used; ``needed_by`` names who asks.
    """
    folder = cell_dir(profile_dir, owner)
    state = inspect_cell(folder)
    path = checkpoint_path(folder, iterations)
    if state.state != "done":
        if not path.exists() and inspect_logs(folder).state == "done":
            raise StoreError(
                f"cell {owner} has its logs but not its trained model {path.name} (checkpoints "
                f"are not shipped with published results): run the cell to retrain it"
            )
        raise StoreError(f"{needed_by} needs the trained model of {owner}, which is {state.state}")
    return load_checkpoint(path, CHECKPOINT_KEYS)["agent"]


# ---------------------------------------------------------------------------------------------
# Progress files (live display and `status`; not results)

PROGRESS = ".progress"


def progress_path(profile_dir: Path, cell: CellId) -> Path:
    return Path(profile_dir) / PROGRESS / f"{cell.key}.json"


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
    path = progress_path(profile_dir, cell)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def clear_progress(profile_dir: Path, cell: CellId) -> None:
    progress_path(profile_dir, cell).unlink(missing_ok=True)


# ---------------------------------------------------------------------------------------------
# One run per results folder

RUN_LOCK = ".run.lock"
"""The advisory lock file of a profile folder, held by the ``run`` that writes into it."""


@contextlib.contextmanager
def run_lock(profile_dir: Path, report: Callable[[str], None]) -> Iterator[None]:
    """Hold the lock of ``profile_dir`` while a run writes into it; a second run is refused.

    Two runs on one folder would each recompute the other's unfinished cells (twice the work and
    a race on every file). The lock is a POSIX record lock (``fcntl.lockf``, which NFS and other
    shared filesystems honour, so the nodes of a Ray cluster see it too) on a file that names its
    holder (pid, host, start time). The kernel drops the lock when its process dies however it
    dies, so a lock file whose holder is gone is taken over, with a notice naming the old holder.
    The file is read and written only through the one descriptor that holds the lock: closing any
    other descriptor of it would drop a POSIX lock.
    """
    import fcntl

    profile_dir = Path(profile_dir)
    profile_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(profile_dir / RUN_LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise StoreError(
                f"{profile_dir} is in use by another run ({_holder(fd)}); wait for it to end, "
                f"or run into another --results folder"
            ) from None
        if os.fstat(fd).st_size:
            report(f"taking over the lock of {profile_dir} from a run that is gone ({_holder(fd)})")
        record = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(record).encode(), 0)
        try:
            yield
        finally:
            os.ftruncate(fd, 0)  # a clean exit leaves no holder behind
    finally:
        os.close(fd)  # drops the lock


def _holder(fd: int) -> str:
    """Who a lock file names: ``pid N on HOST since TIME``."""
    try:
        record = json.loads(os.pread(fd, 4096, 0) or b"{}")
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(record["started"])))
        return f"pid {int(record['pid'])} on {record['host']} since {since}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown"


# ---------------------------------------------------------------------------------------------
# The profile last run into a results root (``figures`` and ``status`` read it by default)

LAST_RUN = ".last-run"


def record_last_run(root: Path, name: str, source: str) -> None:
    """Note that profile ``name`` (loaded from ``source``, a name or a .toml path) runs into ``root``."""
    write_atomic(Path(root) / LAST_RUN, canonical_json({"profile": name, "source": source}))


def last_run(root: Path) -> dict[str, str] | None:
    """The profile last run into ``root`` (keys ``profile`` and ``source``), if its folder is there."""
    try:
        record = json.loads((Path(root) / LAST_RUN).read_text())
        name, source = str(record["profile"]), str(record["source"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not name or "/" in name or not (Path(root) / name).is_dir():
        return None
    return {"profile": name, "source": source}
