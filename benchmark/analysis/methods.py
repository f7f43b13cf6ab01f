"""What the analysis needs to know about each method and suite: display names, colours, demonstrations.

Names, display names, demonstration use and the privileged flag come from the method registry
(``agents.registry``, which builds no agent and imports no torch), suite names and peg labels from
``tasks``: this module only adds what is the analysis's own (colours, markers, orders of groups).
"""

from __future__ import annotations

import warnings

import seaborn as sns

from agents import registry
from tasks import pegs
from tasks import suites as task_suites

METHODS: tuple[str, ...] = tuple(entry[0] for entry in registry.BUILTINS)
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

_PALETTE = sns.color_palette("colorblind", 10)
_PALETTE_INDEX = {
    "mrpl": 0, "mrpl-noresi": 2, "mrpl-nodemo": 9, "mrpl-demo-aim": 5, "mrpl-noresi-nodemo": 6,
    "pearl": 3, "maml": 4, "random-search": 8, "he-ng": 7, "he-dg": 1,
}  # fmt: skip
COLORS: dict[str, tuple[float, float, float]] = {m: _PALETTE[i] for m, i in _PALETTE_INDEX.items()}
COLORS["random-search"] = (0.15, 0.15, 0.15)  # the palette's tan is too close to HE-DG's orange
# Privileged reference rows: shades of purple and grey, apart from the palette above.
COLORS.update(
    {
        "mrpl-privileged": (0.46, 0.17, 0.60),
        "mrpl-privileged-nodemo": (0.72, 0.56, 0.82),
        "oracle": (0.35, 0.35, 0.35),
        "oracle-demo": (0.62, 0.62, 0.62),
        "oracle-trials": (0.50, 0.50, 0.50),
        "true-aim": (0.27, 0.12, 0.38),
    }
)
"""A fixed colour per method (colour-blind safe), the same in every figure."""

_MARKER_SHAPES = "osD^vpP<>dX*hH8+x|_"
if len(_MARKER_SHAPES) < len(METHODS):
    raise RuntimeError(f"{len(METHODS)} built-in methods but {len(_MARKER_SHAPES)} marker shapes: add shapes")
MARKERS: dict[str, str] = dict(zip(METHODS, _MARKER_SHAPES, strict=False))
"""A marker per method too, so curves stay apart in greyscale print."""


def display_name(method: str) -> str:
    """The name figures and tables show (the paper's, marked when privileged); unregistered: the name."""
    return registry.info(method).display_name if method in registry.names() else method


def is_privileged(method: str) -> bool:
    return method in registry.names() and registry.info(method).privileged


def color(method: str) -> tuple[float, float, float]:
    """A fixed colour per method, so a method looks the same in every figure."""
    if method in COLORS:
        return COLORS[method]
    extra = sns.color_palette("dark", 10)
    return extra[sum(method.encode()) % len(extra)]


def marker(method: str) -> str:
    return MARKERS.get(method, "o")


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
    """Methods in the paper's order, unknown ones after them alphabetically."""
    known = [m for m in METHODS if m in set(methods)]
    return known + sorted(set(methods) - set(METHODS))
