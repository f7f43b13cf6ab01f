"""Run settings as frozen dataclasses, the TOML profiles that fill them, and command-line overrides.

A profile is a TOML file with a ``[run]`` table (fields of :class:`RunConfig`) and one optional
``[methods.<name>]`` table per method, whose keys are fields of that method's config class in
``agents.registry``. Settings that several methods share (a recipe family's networks and schedule)
are stated once, in a ``[shared.<name>]`` table whose ``methods`` key lists the methods that take
them: each listed method's own table is laid over them, field by field. ``--set
run.iterations=3``, ``--set methods.mrpl.batch_size=64`` or ``--set shared.<name>.gamma=0.95``
overrides any of them. Everything is checked before anything is written: a typo in a field name must never
silently run the default instead. A field's docstring (the string literal after it) is its
``--help`` text, read by :func:`field_help`.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.typecheck import build, checked
from benchmark.errors import UserError
from benchmark.runner.seeds import PUBLISHED_SEEDS
from benchmark.settings_meta import ADAPTATION as ADAPTATION
from benchmark.settings_meta import SHAPES_RESULTS as SHAPES_RESULTS
from benchmark.settings_meta import TRAINING as TRAINING
from benchmark.settings_meta import field_help as field_help
from benchmark.settings_meta import results_settings as results_settings
from benchmark.settings_meta import run_setting as run_setting
from tasks.runtime import DEFAULT_RUNTIME

PROFILE_DIR = Path(__file__).with_name("profiles")


class ConfigError(UserError):
    """A bad setting; its message is one line that names the setting."""


@dataclass(frozen=True)
class RunConfig:
    """What a run computes: its grid and its budgets. Every cell's results depend only on these."""

    suites: tuple[str, ...] = run_setting(("sim", "pegs14"), shapes=())
    "Task suites to run (names in tasks.suites: sim, sim-tasknoise, pegs14, pegs14-loosegrasp); the pegs "
    "suites evaluate sim's models."
    methods: tuple[str, ...] = run_setting((), shapes=())
    "Methods to run (names in agents.registry); empty means every registered method."
    skip: tuple[str, ...] = run_setting((), shapes=())
    "Cells of the suites x methods grid to leave out, as suite/method (e.g. sim-tasknoise/maml)."
    seeds: tuple[int, ...] = run_setting(PUBLISHED_SEEDS[:3], shapes=())
    "Run seeds (non-negative integers); the published list is benchmark.runner.seeds.PUBLISHED_SEEDS."
    iterations: int = run_setting(20, shapes=(TRAINING,))
    "Meta-training iterations of each recipe (Algorithm 1's outer loop)."
    train_tasks: int = run_setting(40, shapes=(TRAINING,))
    "How many of the sim training tasks meta-training uses (the first ones; the suite has 40)."
    eval_every: int = run_setting(5, shapes=(TRAINING,))
    "Evaluate the recipe on the sim test tasks every this many iterations (and at the first and last)."
    eval_trials: int = run_setting(1, shapes=(TRAINING,))
    "Adaptation trials per test task in a periodic evaluation; the last trial's return and success count"
    eval_tasks: int = run_setting(5, shapes=(TRAINING,))
    "How many of the sim test tasks a periodic evaluation uses (the first ones)."
    checkpoint_every: int = run_setting(5, shapes=())
    "Save a resumable checkpoint every this many iterations (and after the last)."
    adapt_trials: int = run_setting(10, shapes=(ADAPTATION,))
    "Adaptation trials per test task after training; trial 0 is the zero-trial."
    test_tasks: int = run_setting(20, shapes=(ADAPTATION,))
    "How many test tasks adaptation uses (the first ones of the suite's test split; pegs14 has 14)."
    sessions: int = run_setting(3, shapes=(ADAPTATION,))
    "Independent adaptation sessions per test task of every suite (the paper evaluates each peg three times)."
    task_seed: int = run_setting(0, shapes=(ADAPTATION, TRAINING))
    "Seed that draws the suites' tasks; the same for every run seed, so all seeds see the same tasks."
    torch_threads: int = run_setting(DEFAULT_RUNTIME.torch_threads, shapes=(ADAPTATION,))
    "Torch intra-op threads inside every cell, whatever the backend, so that results are bit-identical."
    sim_threads: int = run_setting(DEFAULT_RUNTIME.sim_threads, shapes=())
    "MuJoCo threads of each cell's batched rollouts (results do not depend on it; the cores are shared)."
    device: str = run_setting(DEFAULT_RUNTIME.device, shapes=(ADAPTATION,))
    "Torch device of the agents: cpu or cuda (cuda:N)."
    imports: tuple[str, ...] = run_setting((), shapes=())
    "Python modules imported before the grid is built and in every worker (e.g. one registering a method)."

    def __post_init__(self) -> None:
        positive = (
            "iterations",
            "train_tasks",
            "eval_every",
            "eval_trials",
            "eval_tasks",
            "checkpoint_every",
            "adapt_trials",
            "test_tasks",
            "sessions",
            "torch_threads",
            "sim_threads",
        )
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(f"run.{name} must be a positive integer, got {getattr(self, name)}")
        if self.task_seed < 0:
            raise ConfigError(f"run.task_seed must be a non-negative integer, got {self.task_seed}")
        if not self.suites:
            raise ConfigError("run.suites is empty")
        if not self.seeds:
            raise ConfigError("run.seeds is empty")
        for seed in self.seeds:
            if seed < 0:
                raise ConfigError(f"run.seeds must be non-negative integers, got {seed}")
        for name in ("suites", "methods", "seeds"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise ConfigError(f"run.{name} lists an entry twice: {list(values)}")
        if not (self.device == "cpu" or self.device == "cuda" or self.device.startswith("cuda:")):
            raise ConfigError(f"run.device must be cpu or cuda[:N], got {self.device!r}")


@dataclass(frozen=True)
class Profile:
    """A named profile, resolved: run settings plus the override tables of the methods."""

    name: str
    run: RunConfig
    method_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------
# Values: TOML or command-line text, checked against a dataclass field's type


def coerce(value: Any, hint: Any, where: str) -> Any:
    """``value`` checked against type ``hint`` (``agents.typecheck``), a ``ConfigError`` naming ``where``."""
    return checked(value, hint, where, ConfigError)


def parse_value(text: str) -> Any:
    """A command-line value as TOML (``3``, ``2.5``, ``true``, ``["sim"]``, ``"x"``), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if any(c in text for c in "[]{}=\"'\n") or not text.strip():
            raise ConfigError(f"malformed value {text!r}") from None
        return text


def build_dataclass(cls: type, values: Mapping[str, Any], where: str) -> Any:
    """An instance of dataclass ``cls`` from ``values``, every key and type checked; any error,
    the class's own checks included, is a one-line ConfigError naming ``where``."""
    return build(cls, values, where, ConfigError)


# ---------------------------------------------------------------------------------------------
# Profiles


def profile_names() -> list[str]:
    """The profiles shipped with the package."""
    return sorted(p.stem for p in PROFILE_DIR.glob("*.toml"))


def profile_path(name: str) -> Path:
    """The TOML file of profile ``name``, or of a user's own profile given as a path to a .toml file."""
    if name.endswith(".toml"):
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"profile file {name} does not exist")
        return path
    path = PROFILE_DIR / f"{name}.toml"
    if not path.is_file():
        raise ConfigError(f"unknown profile {name!r} (known: {', '.join(profile_names())})")
    return path


SHARED_MEMBERS = "methods"
"""The key of a ``[shared.<name>]`` table that lists the methods taking its settings."""


def apply_override(tables: dict[str, Any], assignment: str) -> None:
    """Apply one ``run.field=value``, ``methods.<name>.field=value`` or ``shared.<name>.field=value``
    to the raw profile tables."""
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"malformed override {assignment!r}: expected section.field=value")
    parts = key.split(".")
    value = parse_value(text.strip())
    if parts[0] == "run" and len(parts) == 2:
        tables.setdefault("run", {})[parts[1]] = value
    elif parts[0] in ("methods", "shared") and len(parts) == 3:
        tables.setdefault(parts[0], {}).setdefault(parts[1], {})[parts[2]] = value
    else:
        raise ConfigError(
            f"malformed override key {key!r}: expected run.<field>, methods.<method>.<field> or "
            "shared.<name>.<field>"
        )


def _profile_tables(path: Path, chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The raw tables of the profile at ``path``, with those of the profile it ``extends`` beneath.

    A profile that says ``extends = "default"`` takes that profile's [run] fields and [methods.*]
    and [shared.*] tables, then its own on top (a run field replaces the base's; a method or shared
    table's fields replace the base's fields one by one), so that a study run "at the default
    budgets" states only how it differs and cannot drift from the default.
    """
    try:
        tables = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"profile {path} is not valid TOML: {err}") from None
    if not tables:  # an empty file would silently run every built-in default (the whole grid)
        raise ConfigError(f"profile {path} is empty: give it a [run] table (see benchmark/profiles/)")
    unknown = set(tables) - {"run", "methods", "shared", "extends"}
    if unknown:
        raise ConfigError(
            f"profile {path.name} has unknown table(s) {sorted(unknown)} "
            "(known: extends, run, methods, shared)"
        )
    base_name = tables.pop("extends", None)
    if base_name is None:
        return tables
    if not isinstance(base_name, str):
        raise ConfigError(f"profile {path.name}: extends must name a profile, got {base_name!r}")
    base_path = profile_path(base_name)
    if base_path.resolve() in {p.resolve() for p in (*chain, path)}:
        raise ConfigError(f"profile {path.name} extends {base_name!r}, which extends it back")
    merged = _profile_tables(base_path, (*chain, path))
    merged.setdefault("run", {}).update(tables.get("run", {}))
    for section in ("methods", "shared"):
        below = merged.setdefault(section, {})
        for name, table in tables.get(section, {}).items():
            if isinstance(table, dict) and isinstance(below.get(name), dict):
                below[name] = {**below[name], **table}
            else:
                below[name] = table
    return merged


def _with_shared(tables: dict[str, Any]) -> dict[str, Any]:
    """The method tables of a profile's raw ``tables`` with each ``[shared.<name>]`` table laid under
    the methods it lists (a method's own fields win); a method listed by two shared tables that set
    one field differently, or a malformed shared table, is a one-line error."""
    methods = {name: table for name, table in tables.get("methods", {}).items()}
    given: dict[str, dict[str, tuple[str, Any]]] = {}
    for name, table in tables.get("shared", {}).items():
        members = table.get(SHARED_MEMBERS) if isinstance(table, dict) else None
        if not (isinstance(members, list) and members and all(isinstance(m, str) for m in members)):
            raise ConfigError(f"shared.{name} must be a table whose {SHARED_MEMBERS} lists method names")
        fields = {k: v for k, v in table.items() if k != SHARED_MEMBERS}
        for method in members:
            for field_name, value in fields.items():
                source, before = given.setdefault(method, {}).get(field_name, (name, value))
                if before != value:
                    raise ConfigError(
                        f"method {method} takes {field_name} from shared.{source} and shared.{name}, "
                        "which differ: set it in one of them, or in methods." + method
                    )
                given[method][field_name] = (source, value)
    for method, fields in given.items():
        own = methods.get(method, {})
        if not isinstance(own, dict):
            continue  # load_profile names the malformed method table
        methods[method] = {**{k: v for k, (_, v) in fields.items()}, **own}
    return methods


def load_profile(name: str, overrides: Sequence[str] = (), **run_overrides: Any) -> Profile:
    """Profile ``name`` with ``--set`` overrides and then command-line options (suites, seeds, ...)
    applied; the run settings are checked here, the method tables by :func:`method_config`."""
    path = profile_path(name)
    tables = _profile_tables(path)
    for assignment in overrides:
        apply_override(tables, assignment)
    run_table = dict(tables.get("run", {}))
    run_table.update({k: v for k, v in run_overrides.items() if v is not None})
    run = build_dataclass(RunConfig, run_table, "run")
    methods = _with_shared(tables)
    for method, table in methods.items():
        if not isinstance(table, dict):
            raise ConfigError(f"methods.{method} must be a table of fields")
    return Profile(
        name=Path(name).stem if name.endswith(".toml") else name,
        run=run,
        method_overrides={m: dict(t) for m, t in methods.items()},
    )


def method_settings(profile: Profile, method: str) -> Any | None:
    """The resolved config object of ``method`` (None for a method without settings): the
    registry's defaults, then the overrides of its recipe's owner (so that every method of a
    recipe builds the same networks), then its own, checked by building the config class.

    Built once per method by the grid and passed down as this object to the agent; the plain
    dict of config.json is derived from it (:func:`settings_dict`)."""
    from agents import registry

    cls = registry.config_class(method)
    recipe = registry.recipe_of(method)
    merged: dict[str, Any] = {}
    if recipe and recipe != method:
        merged.update(profile.method_overrides.get(recipe, {}))
    merged.update(profile.method_overrides.get(method, {}))
    if cls is None:
        if merged:
            raise ConfigError(f"method {method} has no settings, but methods.{method} sets {sorted(merged)}")
        return None
    return build_dataclass(cls, merged, f"methods.{method}")


def settings_dict(settings: Any | None) -> dict[str, Any]:
    """A config object as config.json records it: every field, JSON-able (tuples as lists)."""
    if settings is None:
        return {}
    return json.loads(json.dumps(dataclasses.asdict(settings)))


def method_config(profile: Profile, method: str) -> dict[str, Any]:
    """``method_settings`` as a plain dict (what config.json records; tests and tools merge it)."""
    return settings_dict(method_settings(profile, method))


def check_names(profile: Profile) -> tuple[list[str], list[str]]:
    """The profile's suites and methods, each checked against its registry (empty methods: all)."""
    from agents import registry

    known_methods = list(registry.names())
    methods = list(profile.run.methods) or known_methods
    for method in methods:
        if method not in known_methods:
            raise ConfigError(f"unknown method {method!r} (known: {', '.join(known_methods)})")
    for method in profile.method_overrides:
        if method not in known_methods:
            raise ConfigError(
                f"unknown method {method!r} in [methods.{method}] or a [shared.*] table's methods "
                f"(known: {', '.join(known_methods)})"
            )
    from tasks import suites as task_suites

    suites = list(profile.run.suites)
    for suite in suites:
        if suite not in task_suites.SUITES:
            raise ConfigError(f"unknown suite {suite!r} (known: {', '.join(task_suites.names())})")
    return suites, methods


def check_task_counts(run: RunConfig) -> None:
    """Refuse task counts the suites cannot supply, in one line, before anything is written.

    A count larger than its split would otherwise be cut to the split silently while config.json
    records the number asked for. The split sizes come from ``tasks.suites`` (never hard-coded):
    ``train_tasks`` and ``eval_tasks`` are bounded by the training and test splits of every suite
    the run trains on; ``test_tasks`` by the largest test split of any suite, since a suite with
    fewer test tasks (pegs14 has 14 pegs) uses all of its own, as the field's help says.
    """
    from tasks import suites as task_suites

    def size(name: str, split: str) -> int:
        return len(task_suites.load(name, split, run.task_seed).task_ids)

    for name in sorted({task_suites.info(s).trained_on for s in run.suites}):
        for field_name, split, what in (("train_tasks", "train", "training"), ("eval_tasks", "test", "test")):
            available = size(name, split)
            if getattr(run, field_name) > available:
                raise ConfigError(
                    f"run.{field_name}={getattr(run, field_name)}, but suite {name} has "
                    f"{available} {what} tasks"
                )
    sizes = {name: size(name, "test") for name in task_suites.names()}
    if run.test_tasks > max(sizes.values()):
        listed = ", ".join(f"{name}: {n}" for name, n in sizes.items())
        raise ConfigError(
            f"run.test_tasks={run.test_tasks}, but no suite has that many test tasks ({listed})"
        )
