"""What the analysis needs to know about each method and suite: display names, colours, demonstrations.

Kept in one small table (rather than importing ``agents``) so that figures can be regenerated from
logs alone, without torch; ``tests/analysis/test_methods.py`` checks the demonstration counts against
``agents.registry`` whenever the agents are importable, so the two cannot drift apart silently.
"""

from __future__ import annotations

import warnings

import seaborn as sns

METHODS: tuple[str, ...] = (
    "mrpl",
    "mrpl-noresi",
    "mrpl-nodemo",
    "mrpl-noresi-nodemo",
    "pearl",
    "maml",
    "random-search",
    "he-ng",
    "he-dg",
)
"""Every method of the paper, in the order legends and tables list them."""

DISPLAY_NAMES: dict[str, str] = {
    "mrpl": "MRPL",
    "mrpl-noresi": "MRPL-NoResi",
    "mrpl-nodemo": "MRPL-NoDemo",
    "mrpl-noresi-nodemo": "MRPL-NoResi-NoDemo",
    "pearl": "PEARL",
    "maml": "MAML",
    "random-search": "Random search",
    "he-ng": "HE-NG",
    "he-dg": "HE-DG",
}

DEMONSTRATIONS_USED: dict[str, int] = {
    "mrpl": 1,
    "mrpl-noresi": 1,
    "mrpl-nodemo": 0,
    "mrpl-noresi-nodemo": 0,
    "pearl": 0,
    "maml": 0,
    "random-search": 0,
    "he-ng": 0,
    "he-dg": 1,
}
"""Demonstrations each method's adapter reads; Fig. 3b shifts a curve right by this many episodes."""

SUITES: tuple[str, ...] = ("sim", "pegs14")

PEGS14: tuple[str, ...] = (
    "S-2",
    "S-0.6",
    "R-2",
    "R-0.6",
    "SC-2",
    "SC-0.6",
    "T-2",
    "T-0.6",
    "H-2",
    "H-0.6",
    "G-2",
    "G-0.6",
    "USB",
    "RJ45",
)
"""The 14 pegs of the paper's Table I, in its column order."""

PEGS_2MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-2"))
PEGS_06MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-0.6"))

_PALETTE = sns.color_palette("colorblind", 10)
_PALETTE_INDEX = {
    "mrpl": 0, "mrpl-noresi": 2, "mrpl-nodemo": 9, "mrpl-noresi-nodemo": 6, "pearl": 3, "maml": 4,
    "random-search": 8, "he-ng": 7, "he-dg": 1,
}  # fmt: skip
COLORS: dict[str, tuple[float, float, float]] = {m: _PALETTE[i] for m, i in _PALETTE_INDEX.items()}
COLORS["random-search"] = (0.15, 0.15, 0.15)  # the palette's tan is too close to HE-DG's orange
"""A fixed colour per method (colour-blind safe), the same in every figure."""

MARKERS: dict[str, str] = dict(zip(METHODS, "osD^vPX*h", strict=True))
"""A marker per method too, so curves stay apart in greyscale print."""


def display_name(method: str) -> str:
    """The name the paper uses for ``method`` (a user's own method keeps its registry name)."""
    return DISPLAY_NAMES.get(method, method)


def color(method: str) -> tuple[float, float, float]:
    """A fixed colour per method, so a method looks the same in every figure."""
    if method in COLORS:
        return COLORS[method]
    extra = sns.color_palette("dark", 10)
    return extra[sum(method.encode()) % len(extra)]


def marker(method: str) -> str:
    return MARKERS.get(method, "o")


def demonstrations_used(method: str) -> int:
    """How many demonstrations ``method`` reads before its first trial (0 or 1 for the paper's)."""
    if method in DEMONSTRATIONS_USED:
        return DEMONSTRATIONS_USED[method]
    try:  # a method a user registered: ask the registry, which knows its agent class
        from agents.registry import make

        return int(bool(make(method).uses_demonstration))
    except Exception as error:  # noqa: BLE001 - any failure means we cannot tell
        warnings.warn(
            f"cannot tell whether method {method!r} uses a demonstration ({error}); not shifting its curve",
            stacklevel=2,
        )
        return 0


def sort_methods(methods) -> list[str]:
    """Methods in the paper's order, unknown ones after them alphabetically."""
    known = [m for m in METHODS if m in set(methods)]
    return known + sorted(set(methods) - set(METHODS))
