"""What the commands share: the profile a command's options name, the checked plan of its cells,
the user's modules imported, and one-line notices on stderr."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from benchmark import store
from benchmark.cli.parser import DEFAULT_PROFILE
from benchmark.config import ConfigError, Profile, check_task_counts, load_profile


def parse_seeds(values: Sequence[str] | None) -> tuple[int, ...] | None:
    if values is None:
        return None
    seeds = []
    for value in values:
        try:
            seeds.append(int(value, 10))
        except ValueError:
            raise ConfigError(f"seeds must be integers, got {value!r}") from None
    return tuple(seeds)


def profile_source(args: argparse.Namespace) -> str:
    """The profile a command loads: ``--profile``, else the one last run into ``--results``."""
    return store.profile_or_last_run(args.results, args.profile, DEFAULT_PROFILE)


def profile_of(args: argparse.Namespace) -> Profile:
    """The profile of a grid command's options (``--profile``, ``--set``, ``--suites``, ...)."""
    return load_profile(
        profile_source(args),
        args.overrides,
        suites=tuple(args.suites) if args.suites else None,
        methods=tuple(args.methods) if args.methods else None,
        seeds=parse_seeds(args.seeds),
        device=args.device,
        imports=tuple(args.imports) if args.imports else None,
    )


def plan_cells(profile: Profile, results: Path, check_disk: bool = True):
    """The grid's cells, every name, config and task count checked; nothing is written."""
    from benchmark.runner.grid import plan

    specs = plan(profile, results, check_disk=check_disk)
    check_task_counts(profile.run)
    return specs


def import_user_modules(modules: Sequence[str] | None) -> None:
    """Import ``--import``'s modules; one that fails to import is the user's input, one line."""
    from benchmark.runner.user_modules import import_modules

    try:
        import_modules(tuple(modules or ()))
    except ValueError as err:
        raise ConfigError(str(err)) from None


def report(message: str) -> None:
    """A one-line notice on stderr."""
    print(message, file=sys.stderr, flush=True)
