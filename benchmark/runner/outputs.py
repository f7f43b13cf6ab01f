"""A figures folder as one set: drawn in a staging folder, moved in by renames, recorded last.

``figures`` and ``table`` write many files (PNG, PDF, CSV, Markdown, LaTeX); a process killed while
writing them used to leave 0-byte or truncated files under their final names, or new figures beside
old tables of other results. Here the analysis writes into a staging folder inside the output
folder (same filesystem), and :func:`publish` then

1. removes the folder's record (:data:`RECORD`), so a folder caught half-way has none;
2. renames every new file over its final name (each rename is atomic: a file is old or new, whole);
3. removes the files of the previous set that this set does not write (when the previous set was
   drawn from other results), so no table names methods absent from these results;
4. writes the record, atomically, last: the profile, every finished cell's completion-marker hash
   (which covers its logs) and every file of the set with its hash.

A folder whose record is missing, or lists a file that differs, is not a complete set
(:func:`check_set`); the next ``figures`` run replaces it. Files the record never listed (a user's
own, in an ``--out`` folder they share) are left alone.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from benchmark import store

RECORD = "drawn-from.json"
"""The record of a figures folder: which results its files were drawn from, and the files."""
STAGING = ".drawing-"
"""Prefix of the staging folder (``.drawing-<pid>``) inside the output folder."""


def sources(profile_dir: Path) -> dict[str, Any]:
    """What a set of figures is drawn from: the profile and each finished cell's marker hash."""
    profile_dir = Path(profile_dir)
    cells = {
        folder.relative_to(profile_dir).as_posix(): store.sha256(folder / store.DONE)
        for folder in store.finished_cell_folders(profile_dir)
    }
    return {"profile": profile_dir.name, "cells": cells}


def read_record(out: Path) -> dict[str, Any] | None:
    try:
        record = json.loads((Path(out) / RECORD).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and isinstance(record.get("files"), dict) else None


def check_set(out: Path) -> str | None:
    """Why ``out`` is not a complete set of figures (no record, or a file missing or changed), or None."""
    record = read_record(out)
    if record is None:
        return f"{out} has no readable {RECORD} (a figures run that did not finish, or none)"
    for name, digest in sorted(record["files"].items()):
        path = Path(out) / name
        if not path.is_file() or store.sha256(path) != digest:
            return f"{name} in {out} is not the file its {RECORD} records"
    return None


@contextlib.contextmanager
def staged(out: Path, drawn_from: dict[str, Any]) -> Iterator[Path]:
    """A staging folder to draw into; on success its files are published to ``out`` as one set.

    On any failure (or a signal) the staging folder is removed and ``out`` keeps its previous set.
    Staging folders left by killed runs are removed first (not those of a run still drawing).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for leftover in out.glob(f"{STAGING}*"):
        if leftover.is_dir() and not _running(leftover.name.removeprefix(STAGING)):
            shutil.rmtree(leftover, ignore_errors=True)
    staging = out / f"{STAGING}{os.getpid()}"
    staging.mkdir()
    try:
        yield staging
        publish(staging, out, drawn_from)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _running(pid: str) -> bool:
    """Whether the process that made a staging folder still runs (a figures run beside this one)."""
    try:
        os.kill(int(pid), 0)
    except (OSError, ValueError):
        return False
    return True


def publish(staging: Path, out: Path, drawn_from: dict[str, Any]) -> list[Path]:
    """Move every file of ``staging`` into ``out`` as one set (see the module docstring)."""
    staging, out = Path(staging), Path(out)
    previous = read_record(out)
    (out / RECORD).unlink(missing_ok=True)
    names = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*") if p.is_file())
    files = {}
    for name in names:
        files[name] = store.sha256(staging / name)
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / name, out / name)
    if previous is not None:
        same_results = {k: previous.get(k) for k in drawn_from} == drawn_from
        for name, digest in previous["files"].items():
            if name in files:
                continue
            path = out / name
            if same_results and path.is_file() and store.sha256(path) == digest:
                files[name] = digest  # e.g. the figures beside a rerun of `table`: still this set
            else:
                path.unlink(missing_ok=True)  # drawn from other results: not part of this set
    record = {**drawn_from, "files": dict(sorted(files.items()))}
    store.write_atomic(out / RECORD, store.canonical_json(record))
    return [out / name for name in names]
