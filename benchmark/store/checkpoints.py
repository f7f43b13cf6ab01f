"""Checkpoints: ``torch.save`` of a tree that ``torch.load(weights_only=True)`` accepts.

A cell keeps its newest checkpoints (resume falls back to the older one when the newest is bad);
the final one is the trained model other cells and ``render`` load, through
:func:`load_trained_state` only, and only from a complete cell.
"""

from __future__ import annotations

import io
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.store.cells import inspect_cell, inspect_logs
from benchmark.store.files import write_atomic
from benchmark.store.layout import CellId, StoreError, cell_dir, checkpoint_iterations, checkpoint_path

KEEP_CHECKPOINTS = 2
"""How many checkpoints a cell keeps: the newest, and one to fall back to if the newest is bad."""
CHECKPOINT_KEYS = ("iteration", "env_steps", "agent", "sampler", "rows")
"""What every checkpoint holds: where training stood, the agent's and the sampler's state, and the
train.csv rows so far (so that a resumed cell writes the same log as an uninterrupted one)."""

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


def load_latest_checkpoint(
    folder: Path, required: Sequence[str], report: Callable[[str], None]
) -> dict[str, Any] | None:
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
