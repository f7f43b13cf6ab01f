"""Cells: their state on disk, completion markers, and the checks that catch damage.

``DONE`` is a cell's last write and holds the SHA-256 of every result file: a cell whose marker is
missing is partial (resumed from its last checkpoint), and one whose files no longer match their
hashes (a truncated CSV, say) is corrupt and recomputed. A cell must also sit in its own place: a
symbolic link, or a config.json recording another cell's identity, makes it corrupt too. Only
``manifest.json`` (times, host) may differ between two equal runs.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmark.store.files import canonical_json, sha256, write_atomic
from benchmark.store.layout import (
    ADAPT_CSV,
    CHECKPOINTS,
    CONFIG,
    CSV_COLUMNS,
    DONE,
    MANIFEST,
    PROGRESS,
    RESULT_FILES,
    SEED_PREFIX,
    TRAIN_CSV,
    CellId,
    StoreError,
    latest_checkpoint_iteration,
    place_of,
)
from benchmark.store.validate import check_csv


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
    if ADAPT_CSV not in recorded or CONFIG not in recorded:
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
    from benchmark.runner.seeds import cell_seed

    folder = Path(folder)
    place = place_of(folder)
    if place is None:
        return f"{folder.name} is not a {SEED_PREFIX}<n> folder"
    try:
        config = json.loads((folder / CONFIG).read_text())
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
    if name in CSV_COLUMNS:
        problem = check_csv(path)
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
    return sorted(p.parent for p in Path(profile_dir).glob(f"*/*/{SEED_PREFIX}*/{DONE}") if p.parent.is_dir())


def verify_logs(profile_dir: Path) -> None:
    """Refuse results whose finished cells fail the checksums their markers record (a StoreError
    naming each damaged cell), before anything is drawn from them.

    A CSV cut at a line boundary, or a config.json overwritten with garbage, still parses; only
    the marker's hashes tell, and a damaged cell drawn into Table I would be silently wrong.
    """
    damaged = []
    for folder in finished_cell_folders(profile_dir):
        state = inspect_logs(folder)
        if state.state != "done":
            damaged.append(f"{folder.relative_to(profile_dir).as_posix()} ({state.reason})")
    if damaged:
        raise StoreError(
            f"damaged results in {profile_dir}, nothing drawn: {'; '.join(damaged)}; "
            f"rerun python -m benchmark run with the same options to recompute them"
        )


def read_config(folder: Path) -> dict[str, Any]:
    """The config.json of the cell in ``folder``; a one-line StoreError naming it when it is not a
    readable JSON object."""
    path = Path(folder) / CONFIG
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise StoreError(f"corrupt results file {path}: unreadable ({error})") from None
    if not isinstance(config, dict):
        raise StoreError(f"corrupt results file {path}: not a JSON object")
    return config


def holds_cells(profile_dir: Path) -> bool:
    """Whether ``profile_dir`` holds any cell folder (finished or not) or a running cell's progress."""
    profile_dir = Path(profile_dir)
    return any(p.is_dir() for p in profile_dir.glob(f"*/*/{SEED_PREFIX}*")) or any(
        profile_dir.glob(f"{PROGRESS}/*.json")
    )


def mark_done(folder: Path, files: Sequence[str]) -> None:
    """Write the completion marker, with the hash of every result file, as the cell's last write."""
    digests = {name: sha256(Path(folder) / name) for name in files}
    write_atomic(Path(folder) / DONE, canonical_json({"files": digests}))


def clear_results(folder: Path) -> None:
    """Remove a partial or corrupt cell's result files, keeping its config and checkpoints."""
    for name in (DONE, MANIFEST, TRAIN_CSV, ADAPT_CSV):
        path = Path(folder) / name
        if path.exists():
            path.unlink()


def check_config(
    folder: Path, config: dict[str, Any], cell: CellId, replace: Callable[[str], None] | None = None
) -> bool:
    """Whether the cell in ``folder`` may be computed with ``config``; True if it was replaced.

    A cell whose completion marker vouches for its config.json (the hash matches) and whose
    config differs is an error: it holds finished work of another configuration, which is never
    overwritten. Which run settings a config records is the runner's to say (each ``RunConfig``
    field declares whether it shapes results, ``benchmark.config.run_setting``): a new
    results-shaping field makes every cell finished without it stale, and one that shapes nothing
    leaves them valid. A cell that never finished (or whose config.json is damaged) under another
    config holds nothing worth keeping and would only block the corrected rerun (its
    checkpoints belong to the other config): with ``replace`` (the runner, about to compute the
    cell) it is removed and ``replace`` receives a one-line notice; without it (planning, which
    writes nothing) it is accepted as it is.
    """
    folder = Path(folder)
    link = link_problem(folder)
    if link:
        raise StoreError(f"cell {cell}: {link}; replace the link by the cell's own folder or remove it")
    path = folder / CONFIG
    if not path.exists():
        return False
    existing, diff = _config_difference(path, config)
    if diff is None:
        return False
    vouched = existing is not None and _config_vouched(folder)
    if vouched and existing.get("reward") != config.get("reward"):
        raise StoreError(stale_reading(cell, folder, existing.get("reward"), config.get("reward")))
    wanted_end = episode_end_reading(config)
    if vouched and episode_end_reading(existing) != wanted_end:
        raise StoreError(stale_episode_end(cell, folder, existing.get("episode_end"), wanted_end))
    if vouched:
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


LEGACY_REWARD = "true-distance"
"""The reward reading of a cell whose config.json records none: made before the readings existed,
when every reward was the exact distance to the true hole."""


def reward_reading(config: dict[str, Any]) -> str:
    """The reward reading a cell's config.json says it ran (``LEGACY_REWARD`` where it records none)."""
    return str(config.get("reward") or LEGACY_REWARD)


def stale_reading(cell: CellId, folder: Path, recorded: str | None, wanted: str | None) -> str:
    """The one-line refusal of a cell made under another reward reading than the run asks for."""
    made = f"{recorded!r}" if recorded else f"{LEGACY_REWARD!r} (it records none: made before the readings)"
    return (
        f"cell {cell} in {folder} is stale: it was made under reward reading {made}, this run uses "
        f"{wanted!r}; use another --results folder or remove that cell"
    )


LEGACY_EPISODE_END = "terminal"
"""The episode-end reading of a cell whose config.json records none: made before the readings existed,
when every episode ended at its first success. Such a cell matches a config that records
``terminal`` (it ran exactly that), so the shipped cells of ``terminal`` suites stay valid."""


def episode_end_reading(config: dict[str, Any]) -> str:
    """The episode-end reading a cell's config.json says it ran (``LEGACY_EPISODE_END`` where none)."""
    return str(config.get("episode_end") or LEGACY_EPISODE_END)


def stale_episode_end(cell: CellId, folder: Path, recorded: str | None, wanted: str) -> str:
    """The one-line refusal of a cell made under another episode-end reading than the run asks for."""
    made = (
        f"{recorded!r}"
        if recorded
        else f"{LEGACY_EPISODE_END!r} (it records none: made before the episode-end readings)"
    )
    return (
        f"cell {cell} in {folder} is stale: it was made under episode-end reading {made}, this run uses "
        f"{wanted!r}; use another --results folder or remove that cell"
    )


def _config_difference(path: Path, config: dict[str, Any]) -> tuple[Any, str | None]:
    """The config.json at ``path`` (None if unreadable) and its first difference from ``config``; a
    config.json that records no episode end is compared as recording ``LEGACY_EPISODE_END``."""
    try:
        existing = json.loads(path.read_text())
    except (OSError, ValueError):
        return None, "config.json is unreadable"  # a damaged config, whatever it was
    wanted = json.loads(canonical_json(config))
    compared = existing
    if isinstance(existing, dict) and "episode_end" in wanted and "episode_end" not in existing:
        compared = {**existing, "episode_end": LEGACY_EPISODE_END}
    return existing, None if compared == wanted else _first_difference(compared, wanted)


def finished_under_other_config(folder: Path, config: dict[str, Any]) -> str | None:
    """How the finished cell in ``folder`` differs from ``config`` when its marker vouches for
    another config (the cell :func:`check_config` refuses), else None: ``status`` says so."""
    path = Path(folder) / CONFIG
    if not path.exists() or not _config_vouched(folder):
        return None
    return _config_difference(path, config)[1]


def _config_vouched(folder: Path) -> bool:
    """Whether the completion marker records config.json with the hash it has now."""
    recorded = _recorded(folder)
    if not recorded or CONFIG not in recorded:
        return False
    try:
        return sha256(Path(folder) / CONFIG) == recorded[CONFIG]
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
