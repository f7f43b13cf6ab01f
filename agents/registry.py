"""The method registry: one registration per method, for built-ins and users alike.

A method is declared once: its factory, config class, recipe, flags (trains, uses_demonstration,
privileged), role, what it ablates and its variant. That registration (:class:`MethodInfo`) is the
one source the runner and the analysis read, without building an agent. The built-in methods are
the rows of ``agents.catalogue``, registered when this module is imported, their factories and
config classes as ``"module:attribute"`` strings imported on first use, so importing the registry
imports no method module (nor torch). A user's module registers its methods with :func:`register`,
imported with ``--import`` (see ``docs/adding_a_method.md``); a factory or config class may also be
given there as a ``"module:attribute"`` string, so that a user method whose dependencies fail to
import breaks only itself.

How figures and tables show a method (display name, colour, marker, line style, listing order) is
the analysis's (``benchmark.analysis.methods``); ``register`` only stores what a user passes of it,
uninterpreted, for the analysis to read (:func:`presentation`).

``make(name, seed=0, device="cpu", **config)`` validates the config overrides against the method's
frozen config dataclass (unknown fields and values of the wrong type fail with a one-line error
naming the field), builds the config, calls the factory (with ``variant=`` the method's variant
object, for a method that has one) and sets the registration's name, recipe and flags on the agent
it returns.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents import catalogue
from agents.interface import Agent
from agents.typecheck import build
from tasks.runtime import DEFAULT_RUNTIME

Factory = Callable[..., Agent]
"""``factory(config, *, seed: int, device: str) -> Agent`` (plus ``variant=`` the variant object,
for a method registered with a ``variant``)."""
Color = str | tuple[float, float, float]
"""A matplotlib colour: a hex string or an RGB triple in [0, 1]."""
PRESENTATION = ("display_name", "color", "marker", "line_style", "order")
"""How figures and tables show a method, which a user's ``register`` call may pass: stored as given,
read by ``benchmark.analysis.methods`` (:func:`presentation`), never by the runner."""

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
    variant: Any
    """Class-specific settings that make this method out of a class serving several (e.g.
    ``agents.variants.MRPLVariant``); None for a class that is one method. The factory of a method
    with a variant is called with ``variant=`` this object."""
    builtin: bool
    """A row of ``agents.catalogue`` (the paper's methods and ours), not registered by a user."""


@dataclass(frozen=True)
class _Entry:
    factory: Factory | str  # a callable, or "module:attribute" imported lazily
    config_cls: type | str
    info: MethodInfo


_REGISTRY: dict[str, _Entry] = {}
_PRESENTATION: dict[str, dict[str, Any]] = {}
NAME_PATTERN = re.compile(r"[a-z0-9][a-z0-9_-]*")
"""What a method name may be: it becomes a folder of the results store, so no separator, no
``..``, no upper case (two names that differ only in case would share a folder on some disks)."""
PRIVILEGED_MARK = " [privileged]"
"""Appended to the display name of every privileged method, so no figure or table hides it
(``benchmark.analysis.methods.display_name`` appends it)."""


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
    variant: Any = None,
    overwrite: bool = False,
    display_name: str | None = None,
    color: Color | None = None,
    marker: str | None = None,
    line_style: str | None = None,
    order: int | None = None,
) -> None:
    """Register a method under ``name``: the one place it is declared.

    ``factory(config, seed=..., device=...)`` returns an ``agents.interface.Agent`` (with a
    ``variant``, it is also passed ``variant=`` that object); ``config_cls`` is a frozen dataclass
    whose every field has a default (``make`` builds it from overrides); ``recipe`` names the
    trained model the method uses (default: ``name``); methods with the same recipe must accept
    each other's ``state_dict``. Either may be a ``"module:attribute"`` string, imported on first
    use. ``role`` (one of ``ROLES``) and ``ablation_of`` tell the analysis where the method belongs.
    Re-registering a name needs ``overwrite=True``.

    ``display_name``, ``color``, ``marker``, ``line_style`` and ``order`` (``PRESENTATION``) are how
    figures and tables show the method: stored as given for ``benchmark.analysis.methods``, which
    applies its defaults to what is not given (the name, with ``PRIVILEGED_MARK`` when privileged;
    a colour picked from the name; a circle; dashed if privileged; listed after the built-ins).
    """
    _add(
        name,
        factory,
        config_cls,
        recipe,
        trains=trains,
        uses_demonstration=uses_demonstration,
        privileged=privileged,
        role=role,
        ablation_of=ablation_of,
        variant=variant,
        overwrite=overwrite,
        builtin=False,
    )
    shown = {
        "display_name": display_name,
        "color": color,
        "marker": marker,
        "line_style": line_style,
        "order": order,
    }
    _PRESENTATION[name] = {k: v for k, v in shown.items() if v is not None}


def _add(
    name: str,
    factory: Factory | str,
    config_cls: type | str,
    recipe: str | None,
    *,
    trains: bool,
    uses_demonstration: bool,
    privileged: bool,
    role: str,
    ablation_of: str | None,
    variant: Any,
    overwrite: bool,
    builtin: bool,
) -> None:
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
    info = MethodInfo(
        name=name,
        recipe=recipe or name,
        trains=bool(trains),
        uses_demonstration=bool(uses_demonstration),
        privileged=bool(privileged),
        role=role,
        ablation_of=ablation_of,
        variant=variant,
        builtin=builtin,
    )
    _check_one_model_per_recipe(info)
    _REGISTRY[name] = _Entry(factory, config_cls, info)
    _PRESENTATION.pop(name, None)


def _check_one_model_per_recipe(declared: MethodInfo) -> None:
    """Methods of one recipe share one trained model: where their variants say what that model needs
    (``trained_model()``, e.g. ``agents.variants.MRPLVariant``'s residual flag), they must agree."""
    needs = getattr(declared.variant, "trained_model", None)
    if needs is None:
        return
    for other, entry in _REGISTRY.items():
        theirs = getattr(entry.info.variant, "trained_model", None)
        if other == declared.name or entry.info.recipe != declared.recipe or theirs is None:
            continue
        if theirs() != needs():
            raise ValueError(
                f"methods '{declared.name}' and '{other}' share recipe '{declared.recipe}' but not "
                f"their trained model ({needs()} against {theirs()}), so they cannot share one"
            )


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


def presentation(name: str) -> dict[str, Any]:
    """What the registration of ``name`` passed of ``PRESENTATION`` (only what it gave; empty for the
    built-ins, whose presentation is ``benchmark.analysis.methods``'s own, and for unknown names)."""
    return dict(_PRESENTATION.get(name, {}))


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
    variant = {} if declared.variant is None else {"variant": declared.variant}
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
    """The built-in methods in the order legends and tables list them (``agents.catalogue``'s)."""
    return [row.name for row in catalogue.BUILTINS if row.name in _REGISTRY and info(row.name).builtin]


def listing_order(methods: Any) -> list[str]:
    """``methods`` in listing order: the built-ins in theirs, then the rest by name (a user's
    ``order=`` is the analysis's: ``benchmark.analysis.methods.sort_methods``)."""
    unique = set(methods)
    ordered = [m for m in builtin_names() if m in unique]
    return ordered + sorted(unique - set(ordered))


def _load_builtins() -> None:
    """Register the rows of ``agents.catalogue`` (their factories and configs are imported on first use)."""
    for row in catalogue.BUILTINS:
        _add(
            row.name,
            row.factory,
            row.config,
            row.recipe,
            trains=row.trains,
            uses_demonstration=row.uses_demonstration,
            privileged=row.privileged,
            role=row.role,
            ablation_of=row.ablation_of,
            variant=row.variant,
            overwrite=False,
            builtin=True,
        )


_load_builtins()
