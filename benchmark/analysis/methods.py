"""What the analysis needs to know about each method and suite: display names, colours, demonstrations.

Everything about a method -- its display name (marked when privileged), colour, marker, line style,
listing order, demonstration use and privileged flag -- comes from its one registration
(``agents.registry``, filled by the modules that define the methods); suite names and peg labels
come from ``tasks``. This module only adds what is the analysis's own: the fallbacks for a method
that declares no colour or marker, and the peg groups.
"""

from __future__ import annotations

import warnings

import seaborn as sns
from matplotlib.colors import to_rgb

from agents import registry
from tasks import pegs
from tasks import suites as task_suites

METHODS: tuple[str, ...] = tuple(registry.builtin_names())
"""Every built-in method, in the order legends and tables list them."""

PRIVILEGED: tuple[str, ...] = tuple(m for m in METHODS if registry.info(m).privileged)
"""Methods that use simulator knowledge a real robot lacks: shown as reference rows, marked so."""

SUITES: tuple[str, ...] = tuple(task_suites.names())

PEGS14: tuple[str, ...] = tuple(pegs.PEGS14_LABELS)
"""The 14 pegs of the paper's Table I, in its column order."""

PEG_READINGS: dict[str, str] = {
    "pegs14": "grasp error within the clearance of the board the peg is picked from",
    "pegs14-loosegrasp": "grasp error +-1 mm and +-1 deg for every peg",
}
"""The two readings of the pegs' grasp error (``tasks.suites``), the paper's first, with what each draws."""

PEGS_2MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-2"))
PEGS_06MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-0.6"))

_DEFAULT_MARKER = "o"


def _declared(method: str) -> registry.MethodInfo | None:
    return registry.info(method) if method in registry.names() else None


def display_name(method: str) -> str:
    """The name figures and tables show (the paper's, marked when privileged); unregistered: the name."""
    declared = _declared(method)
    return declared.display_name if declared else method


def is_privileged(method: str) -> bool:
    declared = _declared(method)
    return bool(declared and declared.privileged)


def color(method: str) -> tuple[float, float, float]:
    """The method's registered colour, so a method looks the same in every figure; a method that
    declares none gets one of seaborn's dark palette, fixed by its name."""
    declared = _declared(method)
    if declared is not None and declared.color is not None:
        return to_rgb(declared.color)
    extra = sns.color_palette("dark", 10)
    return extra[sum(method.encode()) % len(extra)]


def marker(method: str) -> str:
    """The method's registered marker (curves stay apart in greyscale print), else a circle."""
    declared = _declared(method)
    return declared.marker if declared is not None and declared.marker is not None else _DEFAULT_MARKER


def line_style(method: str) -> str:
    """The method's registered line style (dashed for privileged methods); solid when unregistered."""
    declared = _declared(method)
    return declared.line_style if declared is not None else "-"


def demonstrations_used(method: str) -> int:
    """How many demonstrations ``method`` reads before its first trial (Fig. 3b shifts its curve)."""
    if method in registry.names():
        return int(registry.info(method).uses_demonstration)
    warnings.warn(
        f"method {method!r} is not registered (pass --import with the module that registers it); "
        f"not shifting its curve",
        stacklevel=2,
    )
    return 0


def sort_methods(methods) -> list[str]:
    """Methods in their registered listing order (the paper's for the built-ins), the others after
    them alphabetically."""
    return registry.listing_order(methods)
