"""The one resolver from a results path to the profile folder a command reads or writes.

A results root (``results/``) holds profile folders one or two levels down (``results/smoke``,
``results/reference/default``), and ``.last-run`` names the profile last run into it. Every reader
(``figures``, ``table``, ``status``, ``render``, ``run``, the analysis's ``load_results`` and the
tools) resolves a path through this module, so that they all agree on which folder a path means
and refuse an ambiguous one with the same one-line error.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from benchmark.store.layout import SEED_PREFIX, StoreError, is_profile_dir
from benchmark.store.runs import last_run


def find_profile_dir(results_dir: Path, profile: str | None = None) -> Path:
    """The profile folder to read: ``results_dir`` itself, or the one profile folder below it.

    A profile folder holds ``sim/`` or ``pegs14/`` (``results/default``). Below a folder that is
    none, profile folders are looked for one and two levels down, so ``results/`` finds both
    ``results/smoke`` and ``results/reference/default``. When there are several, ``profile`` picks
    one by relative path (``reference/default``) or by name (``default``, if only one has it);
    otherwise that is an error listing them. Errors are one-line StoreErrors (ValueErrors).
    """
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise StoreError(f"results folder {results_dir} does not exist or is not a folder")
    if is_profile_dir(results_dir):
        if profile is None or results_dir.name == profile:
            return results_dir
        raise StoreError(f"{results_dir} is the profile folder {results_dir.name!r}, not {profile!r}")
    found = sorted(
        p for p in [*results_dir.glob("*"), *results_dir.glob("*/*")] if p.is_dir() and is_profile_dir(p)
    )
    names = ", ".join(p.relative_to(results_dir).as_posix() for p in found) or "none"
    if profile is not None:
        chosen = [p for p in found if p.relative_to(results_dir).as_posix() == profile.strip("/")]
        chosen = chosen or [p for p in found if p.name == profile]
        if not chosen:
            raise StoreError(f"no profile folder {profile!r} in {results_dir} (found: {names})")
        if len(chosen) > 1:
            raise StoreError(f"profile {profile!r} is ambiguous in {results_dir} ({names}); give its path")
        return chosen[0]
    if not found:
        raise StoreError(
            f"no results in {results_dir}: expected <profile>/<suite>/<method>/{SEED_PREFIX}<n>/ folders"
        )
    if len(found) > 1:
        raise StoreError(f"{results_dir} holds several profiles ({names}); name one (--profile)")
    return found[0]


def profile_to_read(results: Path, profile: str | None, report: Callable[[str], None]) -> Path:
    """The profile folder ``figures`` and ``table`` read: ``profile`` if named, else the only one
    under ``results``, else the one last run into ``results``.

    Without ``profile``, a folder that is not the one last run into ``results`` (a fresh clone's
    ``results/`` holds only ``reference/default``) is named through ``report``, so that nobody
    mistakes the figures of one profile for those of another.
    """
    results = Path(results)
    if not results.is_dir():
        raise StoreError(f"no results folder {results}")
    if profile is not None:
        return find_profile_dir(results, profile)
    last = last_run(results)
    try:
        chosen = find_profile_dir(results, None)
    except StoreError as err:
        if last is None or "several profiles" not in str(err):
            raise
        report(
            f"reading {results / last['profile']}, the profile last run into {results} "
            f"(--profile names another)"
        )
        return find_profile_dir(results, last["profile"])
    if chosen != results and (last is None or chosen != results / last["profile"]):
        report(f"reading {chosen}, the only profile folder under {results} (--profile names another)")
    return chosen


def profile_or_last_run(results: Path, profile: str | None, default: str, field: str = "source") -> str:
    """The profile a command without a results path of its own uses: ``profile`` if given, else the
    one last run into ``results``, else ``default``. ``field`` ``source``: as that run was given it
    (a name or a .toml path, what ``run`` and ``status`` load); ``profile``: its folder name under
    ``results`` (what ``render`` reads)."""
    if profile is not None:
        return profile
    last = last_run(results)
    return last[field] if last else default
