"""The README's own generated blocks: the headline verdicts, the zero-trial table, methods and suites.

The front door shows few numbers, each drawn from a file the figures command wrote
(``verdicts.csv``, ``hero.csv``) or from the declarations themselves (``agents.catalogue`` through
the registry, ``tasks.suites.SUITES``), so a method or suite added there appears here on the next
``python -m benchmark.analysis.readme``. The tables are kept narrow on purpose: a note that several
rows share is printed once, as a numbered note under the table, and a count every row shares (the
seeds) stands in the header.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from benchmark.analysis.methods import sort_methods
from benchmark.analysis.percent import percent

VERDICT_ORDER = (
    "holds",
    "refuted",
    "reproduced in simulation",
    "not reproduced in simulation",
    "inconclusive",
)
"""The order the verdict counts are listed in (any other verdict follows, by name)."""


def _csv(figures: Path, name: str) -> pd.DataFrame:
    path = Path(figures) / name
    if not path.is_file():
        raise ValueError(f"{path} is missing: run python -m benchmark figures --out {figures}")
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def verdicts(figures: Path) -> list[str]:
    """The paper's claims with their verdicts, the flags they share as numbered notes."""
    frame = _csv(figures, "verdicts.csv")
    counts = Counter(frame["verdict"])
    order = [v for v in VERDICT_ORDER if v in counts] + sorted(set(counts) - set(VERDICT_ORDER))
    readings = ", ".join(f"`{r}`" for r in sorted(set(frame["reward"])))
    suites = " and ".join(f"`{s}`" for s in dict.fromkeys(frame["suite"]))
    lines = [
        f"Verdicts on {suites}: " + ", ".join(f"{counts[v]} {v}" for v in order) + f" (of {len(frame)} "
        f"claims; reward reading {readings}).",
        "",
        "| claim | suite | verdict |",
        "|---|---|---|",
    ]
    notes: dict[str, int] = {}
    for row in frame.itertuples(index=False):
        verdict = str(row.verdict)
        flags = row.flags if isinstance(row.flags, str) and row.flags else ""
        if flags:
            number = notes.setdefault(flags, len(notes) + 1)
            verdict += f" (note {number})"
        lines.append(f"| {row.text} | `{row.suite}` | {verdict} |")
    lines += ["", *(f"{n}. {flags}." for flags, n in notes.items())] if notes else []
    return lines


def _steps(value: float, low: float, high: float) -> str:
    if not math.isfinite(value):
        return "-"
    return f"{value:.1f} [{low:.1f}, {high:.1f}]"


def zero_trial(figures: Path) -> list[str]:
    """Every method's zero-trial success and insertion step on each suite of ``hero.csv``."""
    frame = _csv(figures, "hero.csv")
    suites = list(dict.fromkeys(frame["suite"]))
    seeds = sorted(set(frame["seeds"]))
    shared = f", {seeds[0]} seeds" if len(seeds) == 1 else ""
    header = [h for s in suites for h in (f"`{s}` success (%{shared})", f"`{s}` insertion step")]
    lines = [
        "Zero-trial on the unseen test tasks, mean [95 % t-interval] over seeds (each seed the mean of "
        "its sessions and the suite's tasks):",
        "",
        "| method | " + " | ".join(header) + " |",
        "|---|" + "---|" * len(header),
    ]
    for method in sort_methods(frame["method"].unique()):
        own = frame[frame["method"] == method].set_index("suite")
        cells = []
        for suite in suites:
            if suite not in own.index:
                cells += ["not run", "not run"]
                continue
            row = own.loc[suite]
            rate = f"{percent(row.success)} [{percent(row.success_low)}, {percent(row.success_high)}]"
            if len(seeds) > 1:
                rate += f" ({int(row.seeds)} seeds)"
            cells += [rate, _steps(row.steps, row.steps_low, row.steps_high)]
        name = own["display_name"].iloc[0]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def methods(figures: Path) -> list[str]:
    """The built-in methods as the catalogue declares them, in its order."""
    from agents import registry
    from benchmark.analysis.methods import display_name

    lines = [
        "| method | shown as | role | trained model | reads the demonstration | privileged |",
        "|---|---|---|---|---|---|",
    ]
    for name in registry.builtin_names():
        info = registry.info(name)
        role = info.role + (f" of `{info.ablation_of}`" if info.ablation_of else "")
        model = f"`{info.recipe}`" if info.trains else "none (learns nothing)"
        lines.append(
            f"| `{name}` | {display_name(name)} | {role} | {model} | "
            f"{'yes' if info.uses_demonstration else 'no'} | {'yes' if info.privileged else 'no'} |"
        )
    return lines


def _suite_description(name: str, info: object) -> str:
    """The suite's own description where its declaration carries one, else the analysis's reading."""
    declared = getattr(info, "description", "")
    if declared:
        return str(declared)
    from benchmark.analysis.methods import PEG_READINGS
    from benchmark.analysis.sensitivity import READINGS

    return {**READINGS, **PEG_READINGS}.get(name, "")


def suites(figures: Path) -> list[str]:
    """The registered suites (``tasks.suites.SUITES``): what each is, its models, its reward reading."""
    from tasks.suites import SUITES

    lines = [
        "| suite | what it is | its models | reward reading |",
        "|---|---|---|---|",
    ]
    for name, info in SUITES.items():
        models = "trained on it" if info.trains else f"those trained on `{info.trained_on}`"
        lines.append(f"| `{name}` | {_suite_description(name, info)} | {models} | `{info.reward}` |")
    return lines


BLOCKS: dict[str, Callable[[Path], list[str]]] = {
    "headline-verdicts": verdicts,
    "headline-zero-trial": zero_trial,
    "methods": methods,
    "suites": suites,
}
"""The blocks this module generates, by marker name, each from the figures folder it is given."""
