"""A run's user modules (``run.imports``, ``--import``): imported where the grid is planned and in
every worker before its cell, so that the methods they register exist in each process."""

from __future__ import annotations

import importlib
from collections.abc import Sequence


def import_modules(names: Sequence[str]) -> None:
    """Import the run's user modules (which register methods) in this process."""
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as err:  # noqa: BLE001 - any failure of a user's module is reported as such
            raise ValueError(
                f"cannot import module {name!r} of run.imports: {type(err).__name__}: {err}"
            ) from None
