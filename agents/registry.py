"""The method registry: one name -> (factory, config class, recipe), for built-ins and users alike.

``make(name, seed=0, device="cpu", **config)`` validates the config overrides against the method's
frozen config dataclass (unknown fields and values of the wrong type fail with a one-line error
naming the field), builds the config and calls the factory. Built-in methods are registered by
module path and imported on first use, so a method whose dependencies fail to import (e.g. MAML)
breaks only itself. ``register`` is the same call a user makes from their own code; see
``docs/adding_a_method.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents.interface import Agent
from agents.typecheck import checked

Factory = Callable[..., Agent]
"""``factory(config, *, seed: int, device: str) -> Agent``."""


@dataclass(frozen=True)
class _Entry:
    factory: Factory | str          # a callable, or "module:attribute" imported lazily
    config_cls: type | str
    recipe: str


_REGISTRY: dict[str, _Entry] = {}


def _resolve(ref: Any, name: str, what: str) -> Any:
    if not isinstance(ref, str):
        return ref
    module, _, attr = ref.partition(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except Exception as err:  # the method's own import failure, reported as such
        raise ImportError(f"method '{name}': cannot import its {what} {ref} "
                          f"({type(err).__name__}: {err})") from err


def register(name: str, factory: Factory | str, config_cls: type | str, recipe: str | None = None, *,
             overwrite: bool = False) -> None:
    """Register a method under ``name``.

    ``factory(config, seed=..., device=...)`` returns an ``agents.interface.Agent``; ``config_cls``
    is a frozen dataclass whose every field has a default (``make`` builds it from overrides);
    ``recipe`` names the trained model the method uses (default: ``name``); methods with the same
    recipe must accept each other's ``state_dict``. Either may be a ``"module:attribute"`` string,
    imported on first use. Re-registering a name needs ``overwrite=True``.
    """
    if not isinstance(name, str) or not name or name != name.strip():
        raise ValueError(f"a method name must be a non-empty string without surrounding spaces, got {name!r}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"method '{name}' is already registered (pass overwrite=True to replace it)")
    if not isinstance(factory, str) and not callable(factory):
        raise TypeError(f"method '{name}': factory must be callable or 'module:attribute', got {factory!r}")
    if not isinstance(config_cls, str) and not dataclasses.is_dataclass(config_cls):
        raise TypeError(f"method '{name}': config_cls must be a dataclass, got {config_cls!r}")
    _REGISTRY[name] = _Entry(factory, config_cls, recipe or name)


def names() -> list[str]:
    """Every registered method name, sorted."""
    return sorted(_REGISTRY)


def _entry(name: str) -> _Entry:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown method '{name}' (known: {', '.join(names())})") from None


def recipe_of(name: str) -> str:
    """The trained model that ``name`` uses (methods of one recipe share one training run)."""
    return _entry(name).recipe


def config_class(name: str) -> type:
    """The frozen config dataclass of ``name`` (its field docstrings are the --help text)."""
    return _resolve(_entry(name).config_cls, name, "config class")


def build_config(name: str, **overrides: Any) -> Any:
    """The config of ``name`` with ``overrides`` applied, each checked against its field's type."""
    cls = config_class(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(overrides) - set(fields))
    if unknown:
        raise KeyError(f"unknown config field(s) {', '.join(unknown)} for method '{name}' "
                       f"(fields: {', '.join(fields) or 'none'})")
    hints = typing.get_type_hints(cls)
    checked_values = {key: checked(value, hints[key], f"{cls.__name__}.{key}")
                      for key, value in overrides.items()}
    return cls(**checked_values)


def make(name: str, seed: int = 0, device: str = "cpu", **config: Any) -> Agent:
    """A fresh agent of method ``name`` with config overrides ``config``."""
    entry = _entry(name)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"make('{name}'): seed must be a non-negative integer, got {seed!r}")
    cfg = build_config(name, **config)
    factory = _resolve(entry.factory, name, "factory")
    agent = factory(cfg, seed=seed, device=device)
    if not isinstance(agent, Agent):
        raise TypeError(f"method '{name}': factory returned {type(agent).__name__}, not an agents.Agent")
    if getattr(agent, "recipe", entry.recipe) != entry.recipe:
        raise ValueError(f"method '{name}': agent says recipe '{agent.recipe}', "
                         f"registry says '{entry.recipe}'")
    agent.name = name
    agent.recipe = entry.recipe
    return agent


def _mrpl_factory(variant: str) -> Factory:
    """A factory for one MRPL-family method that imports ``agents.mrpl`` only when called."""

    def factory(config: Any, *, seed: int, device: str) -> Agent:
        from agents.mrpl import MRPLAgent

        return MRPLAgent(config, variant=variant, seed=seed, device=device)

    return factory


def _register_builtins() -> None:
    for variant in ("mrpl", "mrpl-nodemo", "mrpl-noresi", "mrpl-noresi-nodemo", "pearl"):
        register(variant, _mrpl_factory(variant), "agents.mrpl:MRPLConfig",
                 recipe="mrpl" if variant in ("mrpl", "mrpl-nodemo") else "mrpl-noresi")
    register("maml", "agents.maml:MAMLAgent", "agents.maml:MAMLConfig", recipe="maml")
    register("he-ng", "agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig")
    register("he-dg", "agents.baselines:HEDGAgent", "agents.baselines:HandEngineeredConfig")
    register("random-search", "agents.baselines:RandomSearchAgent", "agents.baselines:RandomSearchConfig")


_register_builtins()
