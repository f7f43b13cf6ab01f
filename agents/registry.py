"""The method registry: one name -> (factory, config class, recipe), for built-ins and users alike.

``make(name, seed=0, device="cpu", **config)`` validates the config overrides against the method's
frozen config dataclass (unknown fields and values of the wrong type fail with a one-line error
naming the field), builds the config and calls the factory. Built-in methods are registered by
module path and imported on first use, so a method whose dependencies fail to import (e.g. MAML)
breaks only itself. ``register`` is the same call a user makes from their own code; see
``docs/adding_a_method.md``.

A registration is the one source of what the runner and the analysis need to know about a method
without building it (:class:`MethodInfo`): its recipe, whether it trains, whether its adapter reads
the demonstration, whether it uses privileged simulator knowledge, and its display name.
``make`` checks that the agent it builds agrees with its registration.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents.interface import Agent
from agents.typecheck import build
from tasks.runtime import DEFAULT_RUNTIME

Factory = Callable[..., Agent]
"""``factory(config, *, seed: int, device: str) -> Agent``."""


@dataclass(frozen=True)
class MethodInfo:
    """What a method's registration declares (readable without building an agent or importing torch)."""

    name: str
    recipe: str
    """The trained model the method uses; methods of one recipe share one training run."""
    trains: bool
    """False for methods with nothing to meta-train (their cells load no model)."""
    uses_demonstration: bool
    """Whether the adapter reads the task's demonstration before the zero-trial."""
    privileged: bool
    """Whether the method is handed simulator knowledge a real robot lacks (a ``tasks.suites.TaskOracle``)."""
    display_name: str
    """The name figures and tables show; privileged methods carry a marker in it."""


@dataclass(frozen=True)
class _Entry:
    factory: Factory | str  # a callable, or "module:attribute" imported lazily
    config_cls: type | str
    info: MethodInfo


_REGISTRY: dict[str, _Entry] = {}
NAME_PATTERN = re.compile(r"[a-z0-9][a-z0-9_-]*")
"""What a method name may be: it becomes a folder of the results store, so no separator, no
``..``, no upper case (two names that differ only in case would share a folder on some disks)."""
PRIVILEGED_MARK = " [privileged]"
"""Appended to the display name of every privileged method, so no figure or table hides it."""


def _resolve(ref: Any, name: str, what: str) -> Any:
    if not isinstance(ref, str):
        return ref
    module, _, attr = ref.partition(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except Exception as err:  # the method's own import failure, reported as such
        raise ImportError(
            f"method '{name}': cannot import its {what} {ref} ({type(err).__name__}: {err})"
        ) from err


def _declared(factory: Factory | str, flag: str, given: bool | None, default: bool) -> bool:
    """A flag as given, else the factory's class attribute when the factory is a class, else ``default``."""
    if given is not None:
        return bool(given)
    if isinstance(factory, type):
        return bool(getattr(factory, flag, default))
    return default


def register(
    name: str,
    factory: Factory | str,
    config_cls: type | str,
    recipe: str | None = None,
    *,
    trains: bool | None = None,
    uses_demonstration: bool | None = None,
    privileged: bool | None = None,
    display_name: str | None = None,
    overwrite: bool = False,
) -> None:
    """Register a method under ``name``.

    ``factory(config, seed=..., device=...)`` returns an ``agents.interface.Agent``; ``config_cls``
    is a frozen dataclass whose every field has a default (``make`` builds it from overrides);
    ``recipe`` names the trained model the method uses (default: ``name``); methods with the same
    recipe must accept each other's ``state_dict``. Either may be a ``"module:attribute"`` string,
    imported on first use. ``trains``, ``uses_demonstration`` and ``privileged`` default to the
    factory's class attributes when it is a class (else True, False, False); ``display_name``
    defaults to ``name``. Re-registering a name needs ``overwrite=True``.
    """
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise ValueError(
            f"method name {name!r} is not allowed: use lowercase letters, digits, '-' and '_', "
            f"starting with a letter or digit (it names the method's results folder)"
        )
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"method '{name}' is already registered (pass overwrite=True to replace it)")
    if not isinstance(factory, str) and not callable(factory):
        raise TypeError(f"method '{name}': factory must be callable or 'module:attribute', got {factory!r}")
    if not isinstance(config_cls, str) and not dataclasses.is_dataclass(config_cls):
        raise TypeError(f"method '{name}': config_cls must be a dataclass, got {config_cls!r}")
    is_privileged = _declared(factory, "privileged", privileged, False)
    shown = display_name or name
    if is_privileged and not shown.endswith(PRIVILEGED_MARK):
        shown += PRIVILEGED_MARK
    info = MethodInfo(
        name=name,
        recipe=recipe or name,
        trains=_declared(factory, "trains", trains, True),
        uses_demonstration=_declared(factory, "uses_demonstration", uses_demonstration, False),
        privileged=is_privileged,
        display_name=shown,
    )
    _REGISTRY[name] = _Entry(factory, config_cls, info)


def names() -> list[str]:
    """Every registered method name, sorted."""
    return sorted(_REGISTRY)


def _entry(name: str) -> _Entry:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown method '{name}' (known: {', '.join(names())})") from None


def info(name: str) -> MethodInfo:
    """What the registration of ``name`` declares (no agent is built)."""
    return _entry(name).info


def recipe_of(name: str) -> str:
    """The trained model that ``name`` uses (methods of one recipe share one training run)."""
    return _entry(name).info.recipe


def config_class(name: str) -> type:
    """The frozen config dataclass of ``name`` (its field docstrings are the --help text)."""
    return _resolve(_entry(name).config_cls, name, "config class")


def build_config(name: str, **overrides: Any) -> Any:
    """The config of ``name`` with ``overrides`` applied, each checked against its field's type.

    Unknown fields are a KeyError, values of the wrong type a TypeError; the config class's own
    checks (its ``__post_init__``) raise what they raise.
    """
    cls = config_class(name)

    def unknown(keys: list[str], fields: list[str]) -> KeyError:
        return KeyError(
            f"unknown config field(s) {', '.join(sorted(keys))} for method '{name}' "
            f"(fields: {', '.join(fields) or 'none'})"
        )

    return build(cls, overrides, cls.__name__, TypeError, unknown=unknown, wrap=False)


def make(name: str, seed: int = 0, device: str = DEFAULT_RUNTIME.device, **config: Any) -> Agent:
    """A fresh agent of method ``name`` with config overrides ``config``."""
    entry = _entry(name)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"make('{name}'): seed must be a non-negative integer, got {seed!r}")
    cfg = build_config(name, **config)
    factory = _resolve(entry.factory, name, "factory")
    agent = factory(cfg, seed=seed, device=device)
    if not isinstance(agent, Agent):
        raise TypeError(f"method '{name}': factory returned {type(agent).__name__}, not an agents.Agent")
    declared = entry.info
    if getattr(agent, "recipe", declared.recipe) != declared.recipe:
        raise ValueError(
            f"method '{name}': agent says recipe '{agent.recipe}', registry says '{declared.recipe}'"
        )
    for flag in ("trains", "uses_demonstration", "privileged"):
        if bool(getattr(agent, flag, False)) != getattr(declared, flag):
            raise ValueError(
                f"method '{name}': agent says {flag}={bool(getattr(agent, flag, False))}, "
                f"its registration says {getattr(declared, flag)} (pass {flag}= to register)"
            )
    agent.name = name
    agent.recipe = declared.recipe
    return agent


def _variant_factory(module: str, cls: str, variant: str) -> Factory:
    """A factory for one variant of a multi-method agent class, imported only when called."""

    def factory(config: Any, *, seed: int, device: str) -> Agent:
        agent_cls = getattr(importlib.import_module(module), cls)
        return agent_cls(config, variant=variant, seed=seed, device=device)

    return factory


BUILTINS: tuple[tuple[str, str, bool, bool, bool, str], ...] = (
    # name, recipe, trains, uses_demonstration, privileged, display name
    ("mrpl", "mrpl", True, True, False, "MRPL"),
    ("mrpl-noresi", "mrpl-noresi", True, True, False, "MRPL-NoResi"),
    ("mrpl-nodemo", "mrpl", True, False, False, "MRPL-NoDemo"),
    ("mrpl-demo-aim", "mrpl", True, True, False, "MRPL-DemoAim"),
    ("mrpl-noresi-nodemo", "mrpl-noresi", True, False, False, "MRPL-NoResi-NoDemo"),
    ("pearl", "mrpl-noresi", True, False, False, "PEARL"),
    ("mrpl-privileged", "mrpl-privileged", True, True, True, "MRPL-Privileged"),
    ("mrpl-privileged-nodemo", "mrpl-privileged", True, False, True, "MRPL-Privileged-NoDemo"),
    ("oracle", "oracle", True, False, True, "Oracle"),
    ("oracle-demo", "mrpl-privileged", True, True, True, "Oracle-Demo"),
    ("oracle-trials", "mrpl-privileged", True, True, True, "Oracle-Trials"),
    ("maml", "maml", True, False, False, "MAML"),
    ("random-search", "random-search", False, False, False, "Random search"),
    ("he-ng", "he-ng", False, False, False, "HE-NG"),
    ("he-dg", "he-dg", False, True, False, "HE-DG"),
    ("true-aim", "true-aim", False, False, True, "True-hole aim"),
)
"""The built-in methods in the order legends and tables list them, with what each declares."""

_BUILTIN_CLASSES: dict[str, tuple[str, str]] = {
    "mrpl": ("agents.mrpl:MRPLAgent", "agents.mrpl:MRPLConfig"),
    "mrpl-noresi": ("agents.mrpl:MRPLAgent", "agents.mrpl:MRPLConfig"),
    "mrpl-privileged": ("agents.privileged:PrivilegedAgent", "agents.privileged:PrivilegedConfig"),
    "oracle": ("agents.privileged:PrivilegedAgent", "agents.privileged:PrivilegedConfig"),
    "maml": ("agents.maml:MAMLAgent", "agents.maml:MAMLConfig"),
    "random-search": ("agents.baselines:RandomSearchAgent", "agents.baselines:RandomSearchConfig"),
    "he-ng": ("agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig"),
    "he-dg": ("agents.baselines:HEDGAgent", "agents.baselines:HandEngineeredConfig"),
    "true-aim": ("agents.baselines:TrueAimAgent", "agents.baselines:HandEngineeredConfig"),
}
"""Per recipe: the agent class and its config class (variants of one class share one recipe's class)."""


def _register_builtins() -> None:
    for name, recipe, trains, demo, privileged, shown in BUILTINS:
        agent_ref, config_ref = _BUILTIN_CLASSES[recipe]
        module, _, cls = agent_ref.partition(":")
        variants = cls in ("MRPLAgent", "PrivilegedAgent")
        factory = _variant_factory(module, cls, name) if variants else agent_ref
        register(
            name,
            factory,
            config_ref,
            recipe=recipe,
            trains=trains,
            uses_demonstration=demo,
            privileged=privileged,
            display_name=shown,
        )


_register_builtins()
