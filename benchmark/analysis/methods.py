"""What the analysis needs to know about each method and peg: display names, colours, demonstrations.

How a method is shown -- its display name (marked when privileged), colour, marker and line style
-- is the presentation layer's own: ``STYLES`` for the built-in methods, what a user's
``agents.register`` call passed of it (``agents.registry.presentation``) for theirs, and the
defaults below for anything neither names. What a method *is* -- its listing order (the built-ins
in ``agents.catalogue``'s row order), demonstration use and privileged flag -- comes from its
registration (``agents.registry``); peg labels come from ``tasks``, and which suites the analysis
shows from their tags (``benchmark.analysis.suite_roles``).
"""

from __future__ import annotations

import warnings

import seaborn as sns
from matplotlib.colors import to_rgb

from agents import registry
from agents.registry import PRIVILEGED_MARK
from tasks import pegs

METHODS: tuple[str, ...] = tuple(registry.builtin_names())
"""Every built-in method, in the order legends and tables list them."""

PRIVILEGED: tuple[str, ...] = tuple(m for m in METHODS if registry.info(m).privileged)
"""Methods that use simulator knowledge a real robot lacks: shown as reference rows, marked so."""

PEGS14: tuple[str, ...] = tuple(pegs.PEGS14_LABELS)
"""The 14 pegs of the paper's Table I, in its column order."""

PEGS_2MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-2"))
PEGS_06MM: tuple[str, ...] = tuple(p for p in PEGS14 if p.endswith("-0.6"))

_DEFAULT_MARKER = "o"

STYLES: dict[str, dict[str, str | tuple[float, float, float]]] = {
    # The MRPL family (seaborn's colour-blind palette).
    "mrpl": {"display_name": "MRPL", "color": "#0173b2", "marker": "o"},
    "mrpl-noresi": {"display_name": "MRPL-NoResi", "color": "#029e73", "marker": "s"},
    "mrpl-nodemo": {"display_name": "MRPL-NoDemo", "color": "#56b4e9", "marker": "D"},
    "mrpl-demo-aim": {"display_name": "MRPL-DemoAim", "color": "#ca9161", "marker": "^"},
    "mrpl-noresi-nodemo": {"display_name": "MRPL-NoResi-NoDemo", "color": "#fbafe4", "marker": "v"},
    "mrpl-authorsac": {"display_name": "MRPL-AuthorSAC", "color": "#004c6d", "marker": "$A$"},
    "pearl": {"display_name": "PEARL", "color": "#d55e00", "marker": "p"},
    "mrpl-demogoal": {"display_name": "MRPL-DemoGoal", "color": "#00798c", "marker": "x"},
    "mrpl-demogoal-ten": {"display_name": "MRPL-DemoGoal-TEN", "color": "#66c2a5", "marker": "2"},
    "mrpl-spiral": {"display_name": "MRPL-Spiral", "color": "#e41a1c", "marker": "$S$"},
    "mrpl-spiral-trials": {"display_name": "MRPL-Spiral-Trials", "color": "#f781bf", "marker": "$T$"},
    # Our extension and the oracle brackets: all privileged, so their display names carry the
    # privileged mark and their curves are dashed (purples and greys, apart from the palette of the
    # paper's methods).
    "mrpl-privileged": {"display_name": "MRPL-Privileged", "color": (0.46, 0.17, 0.60), "marker": "P"},
    "mrpl-privileged-nodemo": {
        "display_name": "MRPL-Privileged-NoDemo",
        "color": (0.72, 0.56, 0.82),
        "marker": "<",
    },
    "oracle": {"display_name": "Oracle", "color": (0.35, 0.35, 0.35), "marker": ">"},
    "oracle-demo": {"display_name": "Oracle-Demo", "color": (0.62, 0.62, 0.62), "marker": "d"},
    "oracle-trials": {"display_name": "Oracle-Trials", "color": (0.50, 0.50, 0.50), "marker": "X"},
    # MAML and the baselines (seaborn's colour-blind palette, except random search, whose palette
    # tan is too close to HE-DG's orange; true-aim among the privileged purples).
    "maml": {"display_name": "MAML", "color": "#cc78bc", "marker": "*"},
    "random-search": {"display_name": "Random search", "color": (0.15, 0.15, 0.15), "marker": "h"},
    "he-ng": {"display_name": "HE-NG", "color": "#949494", "marker": "H"},
    "he-dg": {"display_name": "HE-DG", "color": "#de8f05", "marker": "8"},
    "he-spiral": {"display_name": "HE-Spiral", "color": "#808000", "marker": "$@$"},
    "he-spiral-trials": {"display_name": "HE-Spiral-Trials", "color": "#b8b800", "marker": "$&$"},
    "true-aim": {"display_name": "True-hole aim", "color": (0.27, 0.12, 0.38), "marker": "+"},
    "he-probe": {"display_name": "HE-Probe", "color": "#a50026", "marker": "1"},
}
"""How figures and tables show each built-in method, by name: ``display_name`` (without the
privileged mark, which ``display_name()`` appends), ``color`` (a matplotlib colour), ``marker`` and,
where it is not the default (dashed if privileged, else solid), ``line_style``. A method not named
here gets what its registration passed (``agents.registry.presentation``), else the defaults."""


def _style(method: str) -> dict:
    """What is declared of how ``method`` is shown: a user's registration over ``STYLES``."""
    return {**STYLES.get(method, {}), **registry.presentation(method)}


def display_name(method: str) -> str:
    """The name figures and tables show (the paper's, marked when privileged); undeclared: the name."""
    shown = _style(method).get("display_name") or method
    if is_privileged(method) and not shown.endswith(PRIVILEGED_MARK):
        shown += PRIVILEGED_MARK
    return shown


def is_privileged(method: str) -> bool:
    return method in registry.names() and registry.info(method).privileged


def color(method: str) -> tuple[float, float, float]:
    """The method's colour, so a method looks the same in every figure; a method that declares none
    gets one of seaborn's dark palette, fixed by its name."""
    declared = _style(method).get("color")
    if declared is not None:
        return to_rgb(declared)
    extra = sns.color_palette("dark", 10)
    return extra[sum(method.encode()) % len(extra)]


def marker(method: str) -> str:
    """The method's marker (curves stay apart in greyscale print), else a circle."""
    return _style(method).get("marker") or _DEFAULT_MARKER


def line_style(method: str) -> str:
    """The method's line style: as declared, else dashed for privileged methods, solid otherwise."""
    return _style(method).get("line_style") or ("--" if is_privileged(method) else "-")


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
    """Methods in listing order: the built-ins in ``agents.catalogue``'s (the paper's), then those
    whose registration passed an ``order`` (lowest first, then by name), then the others by name."""
    unique = set(methods)
    builtins = [m for m in registry.builtin_names() if m in unique]
    rest = unique - set(builtins)
    ordered = sorted((m for m in rest if "order" in registry.presentation(m)), key=lambda m: (_order(m), m))
    return builtins + ordered + sorted(rest - set(ordered))


def _order(method: str) -> int:
    return registry.presentation(method)["order"]
