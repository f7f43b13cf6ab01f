"""The method registry: one registration per method, for built-ins and users alike.

A method is declared once, by one ``register(...)`` call in the module that defines its class: its
factory, config class, recipe, flags (trains, uses_demonstration, privileged) and how figures and
tables show it (display name, colour, marker, line style, listing order). That registration
(:class:`MethodInfo`) is the one source the runner, the analysis and the figures read, without
building an agent. The built-in modules (``BUILTIN_MODULES``) are imported once, at the end of this
module, and register themselves; a user's module registers its methods the same way, imported with
``--import`` (see ``docs/adding_a_method.md``). A factory or config class may also be given as a
``"module:attribute"`` string, imported on first use, so that a user method whose dependencies fail
to import breaks only itself.

``make(name, seed=0, device="cpu", **config)`` validates the config overrides against the method's
frozen config dataclass (unknown fields and values of the wrong type fail with a one-line error
naming the field), builds the config, calls the factory and sets the registration's name, recipe
and flags on the agent it returns.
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
"""``factory(config, *, seed: int, device: str) -> Agent`` (plus ``variant=name`` for a method
registered with a ``variant``)."""
Color = str | tuple[float, float, float]
"""A matplotlib colour: a hex string or an RGB triple in [0, 1]."""

FLAGS = ("trains", "uses_demonstration", "privileged")
"""The flags a registration declares and ``make`` sets on every agent it builds."""
ROLES = ("method", "ablation", "baseline", "bracket")
"""What a method is to the analysis, which places it by this role, never by its name: a learned
``method`` (Fig. 3, Table I, the zero-trial comparisons), an ``ablation`` of another method (Fig. 4,
beside what it ablates), a ``baseline`` controller (Fig. 3b, Table I) or a privileged ``bracket`` that
shows what is reachable (drawn dashed, named as privileged)."""


@dataclass(frozen=True)
class MethodInfo:
    """What a method's registration declares: everything the runner and the analysis need to know
    about it without building an agent."""

    name: str
    recipe: str
    """The trained model the method uses; methods of one recipe share one training run."""
    trains: bool
    """False for methods with nothing to meta-train (their cells load no model)."""
    uses_demonstration: bool
    """Whether the adapter reads the task's demonstration before the zero-trial."""
    privileged: bool
    """Whether the method is handed simulator knowledge a real robot lacks (a ``tasks.suites.TaskOracle``)."""
    role: str
    """One of ``ROLES``: where the analysis places the method."""
    ablation_of: str | None
    """The method this one ablates (it removes or changes one part of it), or None."""
    display_name: str
    """The name figures and tables show; privileged methods carry ``PRIVILEGED_MARK`` in it."""
    color: Color | None
    """Its colour in every figure (None: the analysis picks one from the name)."""
    marker: str | None
    """Its matplotlib marker in every figure (None: the analysis's default)."""
    line_style: str
    """Its matplotlib line style: dashed for privileged methods unless given."""
    order: int | None
    """Where legends and tables list it (lowest first); None: after the ordered ones, by name."""
    variant: Any
    """Class-specific settings that make this method out of a class serving several (e.g.
    ``agents.mrpl.MRPLVariant``); None for a class that is one method. The factory of a method with
    a variant is called with ``variant=name`` and reads it back with :func:`info`."""
    builtin: bool
    """Registered by one of ``BUILTIN_MODULES`` (the paper's methods and ours), not by a user."""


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
BUILTIN_MODULES = (
    "agents.mrpl",
    "agents.privileged",
    "agents.demogoal",
    "agents.maml",
    "agents.baselines",
    "agents.probe_baselines",
)
"""The modules whose import registers the built-in methods (each next to its class)."""
_loading_builtins = False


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


def register(
    name: str,
    factory: Factory | str,
    config_cls: type | str,
    recipe: str | None = None,
    *,
    trains: bool = True,
    uses_demonstration: bool = False,
    privileged: bool = False,
    role: str = "method",
    ablation_of: str | None = None,
    display_name: str | None = None,
    color: Color | None = None,
    marker: str | None = None,
    line_style: str | None = None,
    order: int | None = None,
    variant: Any = None,
    overwrite: bool = False,
) -> None:
    """Register a method under ``name``: the one place it is declared.

    ``factory(config, seed=..., device=...)`` returns an ``agents.interface.Agent`` (with a
    ``variant``, it is also passed ``variant=name``); ``config_cls`` is a frozen dataclass whose
    every field has a default (``make`` builds it from overrides); ``recipe`` names the trained
    model the method uses (default: ``name``); methods with the same recipe must accept each
    other's ``state_dict``. Either may be a ``"module:attribute"`` string, imported on first use.
    ``display_name`` defaults to ``name`` and gets ``PRIVILEGED_MARK`` when ``privileged``;
    ``line_style`` defaults to dashed for privileged methods, solid otherwise. ``role`` (one of
    ``ROLES``) and ``ablation_of`` tell the analysis where the method belongs. Re-registering a
    name needs ``overwrite=True``.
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
    if role not in ROLES:
        raise ValueError(f"method '{name}': role {role!r} is not one of {', '.join(ROLES)}")
    named = isinstance(ablation_of, str) and NAME_PATTERN.fullmatch(ablation_of)
    if ablation_of is not None and not named:
        raise ValueError(f"method '{name}': ablation_of must name a method, got {ablation_of!r}")
    shown = display_name or name
    if privileged and not shown.endswith(PRIVILEGED_MARK):
        shown += PRIVILEGED_MARK
    info = MethodInfo(
        name=name,
        recipe=recipe or name,
        trains=bool(trains),
        uses_demonstration=bool(uses_demonstration),
        privileged=bool(privileged),
        role=role,
        ablation_of=ablation_of,
        display_name=shown,
        color=color,
        marker=marker,
        line_style=line_style or ("--" if privileged else "-"),
        order=order,
        variant=variant,
        builtin=_loading_builtins,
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


def make(
    name: str, seed: int = 0, device: str = DEFAULT_RUNTIME.device, *, settings: Any = None, **config: Any
) -> Agent:
    """A fresh agent of method ``name`` with config overrides ``config``, or with ``settings``, a
    config object already built (the runner builds each method's once and passes it down).

    The agent gets the registration's ``name``, ``recipe`` and flags as attributes: the runner
    reads them there, and the class declares none of its own (one that does, and disagrees, is
    refused, since the registration is the method's one declaration).
    """
    entry = _entry(name)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"make('{name}'): seed must be a non-negative integer, got {seed!r}")
    if settings is None:
        cfg = build_config(name, **config)
    elif config:
        raise TypeError(f"make('{name}'): give settings or config fields, not both")
    elif not isinstance(settings, config_class(name)):
        raise TypeError(
            f"make('{name}'): settings is a {type(settings).__name__}, not a {config_class(name).__name__}"
        )
    else:
        cfg = settings
    factory = _resolve(entry.factory, name, "factory")
    declared = entry.info
    variant = {} if declared.variant is None else {"variant": name}
    agent = factory(cfg, seed=seed, device=device, **variant)
    if not isinstance(agent, Agent):
        raise TypeError(f"method '{name}': factory returned {type(agent).__name__}, not an agents.Agent")
    for flag in FLAGS:
        own = getattr(type(agent), flag, None)
        if own is not None and bool(own) != getattr(declared, flag):
            raise ValueError(
                f"method '{name}': its class says {flag}={bool(own)}, its registration says "
                f"{getattr(declared, flag)} (declare {flag}= in register only)"
            )
        setattr(agent, flag, getattr(declared, flag))
    agent.name = name
    agent.recipe = declared.recipe
    return agent


def builtin_names() -> list[str]:
    """The built-in methods in the order legends and tables list them."""
    return listing_order(n for n in names() if info(n).builtin)


def listing_order(methods: Any) -> list[str]:
    """``methods`` in listing order: registered ones by their ``order``, then the rest by name."""
    unique = set(methods)
    ordered = sorted(
        (m for m in unique if m in _REGISTRY and info(m).order is not None), key=lambda m: (info(m).order, m)
    )
    return ordered + sorted(unique - set(ordered))


def _load_builtins() -> None:
    """Import the built-in modules once; each registers the methods of the classes it defines."""
    global _loading_builtins
    _loading_builtins = True
    try:
        for module in BUILTIN_MODULES:
            importlib.import_module(module)
    finally:
        _loading_builtins = False


_load_builtins()
