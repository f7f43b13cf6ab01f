"""From a profile to the ordered list of cells a run must compute, checked before anything is written.

The grid is every (suite, method, seed) the profile asks for, plus the training cell of each needed
recipe's owner on the suite that trains the cell's models (``tasks.suites.SuiteInfo.trained_on``: a
method that shares a recipe, and every ``pegs14`` cell of a learning method, loads that cell's
trained model). Owners come first, so every backend can respect the order.
Planning also checks each cell's folder on disk: a cell computed with another config is an error
naming it, before any work starts.
"""

from __future__ import annotations

import dataclasses
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmark import store
from benchmark.config import ConfigError, Profile, RunConfig, check_names, method_settings, settings_dict
from benchmark.runner.cellspec import CellSpec, cell_config
from benchmark.runner.user_modules import import_modules
from benchmark.store import CellId

REPO_ROOT = Path(__file__).resolve().parents[2]
"""The checkout (benchmark/runner/ is two levels below it), whose git commit the manifests record."""


@dataclass(frozen=True)
class PlannedMethod:
    """A method as one profile runs it: its resolved config object and the trained model it uses
    (what the method *is* comes from its registration, ``agents.registry.MethodInfo``)."""

    name: str
    settings: Any | None
    """The method's config object (None for a method without settings), built once."""
    recipe: str | None
    """None for methods that train nothing (their cells need no trained model)."""

    @property
    def config(self) -> dict[str, Any]:
        """The settings as config.json records them."""
        return settings_dict(self.settings)


def planned_method(profile: Profile, method: str) -> PlannedMethod:
    """The method's resolved config and, if its registration says it trains, its recipe."""
    from agents import registry

    declared = registry.info(method)
    settings = method_settings(profile, method)
    if getattr(settings, "amp_bf16", False) is None:
        # Asked for "bf16 where native": resolved here, so config.json records the precision the
        # cell runs in (agents.precision).
        from agents.precision import resolve_amp

        settings = dataclasses.replace(settings, amp_bf16=resolve_amp(None, profile.run.device))
    return PlannedMethod(method, settings, declared.recipe if declared.trains else None)


OUTPUT_PATHS = (":(exclude)results", ":(exclude)paper_figures")
"""What ``code_version`` leaves out of the dirty check (git pathspecs): the run's own outputs."""


def code_version() -> dict[str, Any]:
    """The git commit of the code and whether the working tree's code differs from it (None outside
    git). Results folders and the figures are outputs, not code: a run that replaces cells of
    ``results/`` or redraws ``paper_figures/`` leaves the flag as the code has it."""

    def git(*args: str) -> str | None:
        try:
            return subprocess.run(
                ["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=30, check=True
            ).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no", "--", ".", *OUTPUT_PATHS)
    return {"commit": commit, "dirty": None if status is None else bool(status)}


def check_results_root(results_root: Path) -> None:
    """The results folder must be a folder (or not exist yet)."""
    if results_root.exists() and not results_root.is_dir():
        raise ConfigError(f"--results {results_root} is a file, not a folder")


def _profile_dir(profile: Profile, results_root: Path) -> Path:
    """The profile's folder below ``results_root``, which must be folders (or not exist yet)."""
    check_results_root(results_root)
    profile_dir = results_root / profile.name
    if profile_dir.exists() and not profile_dir.is_dir():
        raise ConfigError(f"results folder {profile_dir} is a file, not a folder")
    return profile_dir


def _check_grid(run: RunConfig, suites: list[str], methods: list[str]) -> None:
    """Privileged methods only on suites that can tell the task; every skip entry a known cell."""
    from agents import registry
    from tasks import suites as task_suites

    for suite in suites:
        for method in methods:
            if registry.info(method).privileged and not task_suites.info(suite).knows_tasks:
                raise ConfigError(
                    f"method {method} is privileged, but suite {suite} cannot supply the task "
                    f"knowledge it needs"
                )
    for entry in run.skip:  # entries outside a narrowed grid (--suites, --methods) simply do not apply
        suite, sep, method = entry.partition("/")
        if not sep or suite not in task_suites.SUITES or method not in registry.names():
            raise ConfigError(f"run.skip entry {entry!r} is not suite/method with a known suite and method")


class _Methods(dict):
    """Each method's :class:`PlannedMethod`, resolved once on first use."""

    def __init__(self, profile: Profile):
        super().__init__()
        self.profile = profile

    def __missing__(self, method: str) -> PlannedMethod:
        self[method] = planned_method(self.profile, method)
        return self[method]


def _cells(run: RunConfig, suites: list[str], methods: list[str], info: _Methods) -> list[CellId]:
    """Every wanted cell, each preceded by its recipe owner's training cell (once)."""
    from tasks import suites as task_suites

    cells: dict[CellId, None] = {}
    for cell in [CellId(s, m, seed) for s in suites for m in methods for seed in run.seeds]:
        if f"{cell.suite}/{cell.method}" in run.skip:
            continue
        recipe = info[cell.method].recipe
        if recipe is not None:
            cells.setdefault(CellId(task_suites.info(cell.suite).trained_on, recipe, cell.seed))
        cells.setdefault(cell)
    return list(cells)


def _spec(cell: CellId, run: RunConfig, profile_dir: Path, info: _Methods, code: dict[str, Any]) -> CellSpec:
    """The cell's spec: whether it trains, the model it loads, its config.json."""
    from agents import registry
    from tasks import suites as task_suites

    method = info[cell.method]
    recipe = method.recipe
    trained_on = task_suites.info(cell.suite).trained_on
    trains = recipe is not None and trained_on == cell.suite and cell.method == recipe
    if recipe is not None and not trains and info[recipe].recipe != recipe:
        raise ConfigError(f"method {cell.method} uses recipe {recipe!r}, which no method trains")
    evaluated = {}
    if trains:  # every method of the recipe, evaluated periodically while it trains
        evaluated = {m: info[m].settings for m in registry.names() if info[m].recipe == recipe}
    return CellSpec(
        cell=cell,
        profile_dir=str(profile_dir),
        run=run,
        settings=method.settings,
        recipe=recipe,
        trains=trains,
        evaluated=evaluated,
        config=cell_config(cell, run, method.config, recipe, info[recipe].config if recipe else None),
        code=code,
        owner=None if trains or recipe is None else CellId(trained_on, recipe, cell.seed),
    )


def _in_order(specs: list[CellSpec]) -> list[CellSpec]:
    """Training cells first, then by the suites' and the registry's listing order, then seed."""
    from agents import registry
    from tasks import suites as task_suites

    suite_order = {s: i for i, s in enumerate(task_suites.names())}
    method_order = {m: i for i, m in enumerate(registry.names())}
    return sorted(
        specs,
        key=lambda s: (
            not s.trains,
            suite_order.get(s.cell.suite, 9),
            method_order.get(s.cell.method, 99),
            s.cell.seed,
        ),
    )


def plan(profile: Profile, results_root: Path, check_disk: bool = True) -> list[CellSpec]:
    """The cells of ``profile`` under ``results_root/<profile>/``, recipe owners first.

    Every name and config is validated, and (with ``check_disk``) every existing cell folder is
    compared with the config it would get; nothing is written.
    """
    profile_dir = _profile_dir(profile, Path(results_root))
    try:
        import_modules(profile.run.imports)
    except ValueError as err:
        raise ConfigError(str(err)) from None
    suites, methods = check_names(profile)
    _check_grid(profile.run, suites, methods)
    info = _Methods(profile)
    cells = _cells(profile.run, suites, methods, info)
    code = code_version()
    specs = _in_order([_spec(cell, profile.run, profile_dir, info, code) for cell in cells])
    if check_disk:
        for spec in specs:
            store.check_config(spec.folder, spec.config, spec.cell)
    return specs
