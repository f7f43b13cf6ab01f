"""Run the independent parts of a figures run (each figure, each table, the claims) side by side.

Each part reads the same loaded results and writes its own files, and none depends on another's
order (every bootstrap interval starts from its own fixed seed), so drawing them in separate
processes gives the same bytes as drawing them one after another. Worker processes are forked, so
they share the parent's loaded results without copying them; where fork is unavailable (macOS and
Windows start processes differently) or only one CPU is usable, the parts run in this process.
``MRPL_FIGURE_WORKERS`` sets the number of worker processes (1: none).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from benchmark.errors import UserError

WORKERS_ENV = "MRPL_FIGURE_WORKERS"
_PR_SET_PDEATHSIG = 1
"""prctl(2)'s option that signals a process when its parent ends."""

Part = tuple[Callable[..., Any], tuple[Any, ...]]
"""A function and the arguments that follow the shared ones (the results and the output folder)."""

_shared: tuple[Any, ...] = ()
"""The shared arguments, set before the workers fork so that each inherits them."""


def chosen_workers() -> int | None:
    """``MRPL_FIGURE_WORKERS`` as a number (None when unset); a UserError naming it when it is not
    a whole number of at least 1 (``figures`` asks before any work starts)."""
    chosen = os.environ.get(WORKERS_ENV, "")
    if not chosen:
        return None
    if not chosen.isdigit() or int(chosen) < 1:
        raise UserError(f"{WORKERS_ENV} must be a whole number of at least 1, got {chosen!r}")
    return int(chosen)


def workers(parts: int) -> int:
    """How many processes draw ``parts`` parts: ``MRPL_FIGURE_WORKERS``, else the usable CPUs."""
    count = chosen_workers()
    if count is None:
        count = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if not sys.platform.startswith("linux"):
        count = 1
    return max(1, min(count, parts))


def run(shared: tuple[Any, ...], parts: Mapping[str, Part]) -> dict[str, Any]:
    """Each part's result, by name; called as ``function(*shared, *arguments)``. Parts start in the
    order given (list the longest first, so that the last one to finish is short)."""
    global _shared
    count = workers(len(parts))
    if count == 1:
        return {name: function(*shared, *arguments) for name, (function, arguments) in parts.items()}
    _shared = shared
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(count, mp_context=context, initializer=_die_with_parent) as pool:
            futures = {
                name: pool.submit(_call, function, arguments) for name, (function, arguments) in parts.items()
            }
            return {name: future.result() for name, future in futures.items()}
    finally:
        _shared = ()


def _die_with_parent() -> None:
    """A worker ends when the figures process does (Linux's parent-death signal): a ``figures`` killed
    mid-drawing must leave no worker behind still writing into its staging folder."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:  # the parent died before the signal was armed
            os._exit(1)


def _call(function: Callable[..., Any], arguments: tuple[Any, ...]) -> Any:
    return function(*_shared, *arguments)


__all__ = ["WORKERS_ENV", "chosen_workers", "run", "workers"]
