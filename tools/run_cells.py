"""What the tools that re-run a finished run's cells share: finding them, checked before any work.

``tools.latent_readings`` and ``tools.trial_information`` both take a results path, a suite, some
methods and seeds; both must refuse a path that holds no profile, or lacks one of those cells, with
one line naming what is missing, before they load a model.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class CellsMissing(ValueError):
    """The results path holds no profile, or not every cell a tool was asked to re-run."""


def profile_with_cells(path: Path, suite: str, methods: Sequence[str], seeds: Sequence[int]) -> Path:
    """The profile folder at or below ``path`` that holds a ``suite`` cell for every method and seed."""
    from benchmark.store import CellId, StoreError, cell_dir, find_profile_dir

    try:
        profile_dir = find_profile_dir(path)
    except StoreError as err:
        raise CellsMissing(str(err)) from None
    missing = [
        f"{m} seed {s}"
        for m in methods
        for s in seeds
        if not cell_dir(profile_dir, CellId(suite, m, s)).is_dir()
    ]
    if missing:
        raise CellsMissing(f"no cell of {suite} for {', '.join(missing)} under {profile_dir}")
    return profile_dir
