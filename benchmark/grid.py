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
from benchmark.cell import import_modules
from benchmark.cellspec import CellSpec, cell_config
from benchmark.config import ConfigError, Profile, check_names, method_settings, settings_dict
from benchmark.store import CellId

REPO_ROOT = Path(__file__).resolve().parent.parent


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
        # Resolved here, so config.json records the precision the cell runs in (agents.precision).
        from agents.precision import resolve_amp

        settings = dataclasses.replace(settings, amp_bf16=resolve_amp(None, profile.run.device))
    return PlannedMethod(method, settings, declared.recipe if declared.trains else None)


def code_version() -> dict[str, Any]:
    """The git commit of the code and whether the working tree differs from it (None outside git)."""

    def git(*args: str) -> str | None:
        try:
            return subprocess.run(
                ["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=30, check=True
            ).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit, "dirty": None if status is None else bool(status)}


def check_results_root(results_root: Path) -> None:
    """The results folder must be a folder (or not exist yet)."""
    if results_root.exists() and not results_root.is_dir():
        raise ConfigError(f"--results {results_root} is a file, not a folder")


def plan(profile: Profile, results_root: Path, check_disk: bool = True) -> list[CellSpec]:
    """The cells of ``profile`` under ``results_root/<profile>/``, recipe owners first.

    Every name and config is validated, and (with ``check_disk``) every existing cell folder is
    compared with the config it would get; nothing is written.
    """
    results_root = Path(results_root)
    check_results_root(results_root)
    profile_dir = results_root / profile.name
    if profile_dir.exists() and not profile_dir.is_dir():
        raise ConfigError(f"results folder {profile_dir} is a file, not a folder")
    try:
        import_modules(profile.run.imports)
    except ValueError as err:
        raise ConfigError(str(err)) from None
    suites, methods = check_names(profile)
    run = profile.run
    infos: dict[str, PlannedMethod] = {}

    def info(method: str) -> PlannedMethod:
        if method not in infos:
            infos[method] = planned_method(profile, method)
        return infos[method]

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
    wanted: list[CellId] = [
        CellId(s, m, seed)
        for s in suites
        for m in methods
        for seed in run.seeds
        if f"{s}/{m}" not in run.skip
    ]
    cells: dict[CellId, None] = {}
    for cell in wanted:
        recipe = info(cell.method).recipe
        if recipe is not None:
            cells.setdefault(CellId(task_suites.info(cell.suite).trained_on, recipe, cell.seed))
        cells.setdefault(cell)

    code = code_version()
    specs = []
    for cell in cells:
        method = info(cell.method)
        recipe = method.recipe
        trained_on = task_suites.info(cell.suite).trained_on
        trains = recipe is not None and trained_on == cell.suite and cell.method == recipe
        if recipe is not None and not trains and info(recipe).recipe != recipe:
            raise ConfigError(f"method {cell.method} uses recipe {recipe!r}, which no method trains")
        evaluated = {}
        if trains:  # every method of the recipe, evaluated periodically while it trains
            evaluated = {m: info(m).settings for m in registry.names() if info(m).recipe == recipe}
        config = cell_config(cell, run, method.config, recipe, info(recipe).config if recipe else None)
        specs.append(
            CellSpec(
                cell=cell,
                profile_dir=str(profile_dir),
                run=run,
                settings=method.settings,
                recipe=recipe,
                trains=trains,
                evaluated=evaluated,
                config=config,
                code=code,
                owner=None if trains or recipe is None else CellId(trained_on, recipe, cell.seed),
            )
        )
    suite_order = {s: i for i, s in enumerate(task_suites.names())}
    method_order = {m: i for i, m in enumerate(registry.names())}
    specs.sort(
        key=lambda s: (
            not s.trains,
            suite_order.get(s.cell.suite, 9),
            method_order.get(s.cell.method, 99),
            s.cell.seed,
        )
    )
    if check_disk:
        for spec in specs:
            store.check_config(spec.folder, spec.config, spec.cell)
    return specs
