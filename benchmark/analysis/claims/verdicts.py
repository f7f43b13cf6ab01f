"""The words of the claims report: verdicts, a claim, and the rules that turn an interval into a verdict."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from benchmark.analysis import stats
from benchmark.analysis.frames import Results

HOLDS, REFUTED, INCONCLUSIVE = "holds", "refuted", "inconclusive"
REPRODUCED, NOT_REPRODUCED = "reproduced in simulation", "not reproduced in simulation"
NO_DATA, NOT_RUN = "not enough data", "not run"
VERDICTS = (HOLDS, REFUTED, REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NO_DATA, NOT_RUN)
"""Every verdict, in the order the counts list them."""
IN_SIMULATION = {HOLDS: REPRODUCED, REFUTED: NOT_REPRODUCED}
"""The words of a verdict on a claim the paper makes on its real robot, judged in simulation."""


@dataclass(frozen=True)
class Verdict:
    status: str
    statistic: str
    seeds: tuple[tuple[str, int], ...] = ()
    """(method, seeds) of every score matrix the verdict rests on."""
    flags: tuple[str, ...] = ()
    """What weakens it: fewer seeds than the profile names, a training run the plateau rule flags."""


@dataclass(frozen=True)
class Claim:
    key: str
    text: str
    test: str
    figure: str
    evaluate: Callable[[Results], Verdict]
    suite: str | None = None
    """The suite the claim is about (None: the paper's simulated suite, ``suite_roles.paper_sim``; or
    the pegs): it is checked on every reading of it."""
    about: str | None = None
    """The method the claim is about, whose other readings (``data.METHOD_READINGS``) it is also
    checked under; None when it is about none of them."""


class NotEnoughData(Exception):
    """Raised inside a test when a method, suite or seed it needs is missing."""


def judge(interval: stats.Interval, bound: float, above: bool = True, strict: bool = True) -> str:
    """The verdict on "statistic > bound" (``above``; ``>=`` unless ``strict``) or "< bound" (not ``above``;
    ``<=`` unless ``strict``): holds when the whole interval satisfies it, refuted when none of it does."""
    low, high = interval.low, interval.high
    if not (np.isfinite(low) and np.isfinite(high)):
        return INCONCLUSIVE
    if above:
        supports, excludes = (low > bound, high <= bound) if strict else (low >= bound, high < bound)
    else:
        supports, excludes = (high < bound, low >= bound) if strict else (high <= bound, low > bound)
    return HOLDS if supports else REFUTED if excludes else INCONCLUSIVE


def combine(statuses: list[str]) -> str:
    """A claim of several parts: holds when all do, refuted when one is, inconclusive otherwise."""
    if all(s == HOLDS for s in statuses):
        return HOLDS
    return REFUTED if REFUTED in statuses else INCONCLUSIVE
