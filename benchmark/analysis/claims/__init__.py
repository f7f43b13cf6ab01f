"""The paper's claims, each with a precise test on the results, a verdict and the statistic behind it.

Verdicts, three-valued on the 95 % interval of the claim's statistic: ``holds`` (the interval
supports the claim: every value in it satisfies it), ``refuted`` (the interval excludes it: no
value in it does), ``inconclusive`` (the interval straddles the claim's boundary); and ``not enough
data`` (a method or enough seeds are missing) or ``not run`` (a reading of a suite the results do
not hold). A claim the paper makes on its real robot (the pegs of Table I, Fig. 7), judged here on
simulated pegs, reads ``reproduced in simulation`` or ``not reproduced in simulation`` instead of
holds or refuted: a simulation can fail to reproduce a real-robot result, not refute it. A claim
made of several comparisons holds when all hold, is refuted when one is, and is inconclusive
otherwise.

The unit of every interval is the trained model (``benchmark.analysis.stats``): a seed is scored by
its mean over the suite's tasks (its sessions averaged first), and a comparison is the difference of
two methods' mean seed scores with its Student t-interval: paired (per-seed differences) where the
two methods share their trained models (same recipe and seed, ``aggregate.shares_model``), Welch's
otherwise. A comparison holds when the interval lies above 0 and is refuted when it lies at or
below 0. At least ``MIN_SEEDS`` seeds per method are needed. A verdict that rests on fewer seeds
than the profile names, or on a training run that the plateau rule flags (off its plateau, or ending
below its start: ``benchmark.analysis.budgets``), says so in the same line.

Modules, one job each: ``verdicts`` (the verdict words, ``Claim``, ``judge``, ``combine``),
``selectors`` (the score matrices a claim tests and the difference of two methods' scores),
``checks`` (the tests, each a factory over the methods it names), ``data`` (the claims as data: the
one place they name methods), ``readings`` (every claim under every reading of its suite and of the
paper's MRPL), ``sections`` and ``writer`` (``claims.md`` and ``verdicts.md``). Every method the
results hold, a user's included, is listed by its declared role in the report's by-role section.
"""

from __future__ import annotations

from benchmark.analysis.claims.checks import pairs_hold
from benchmark.analysis.claims.data import (
    ALMOST_ALL_PEGS,
    CLAIMS,
    EXTENSION_CLAIMS,
    METHOD_READINGS,
    PAPER_BASELINES,
    ZERO_TRIAL_REFERENCES,
)
from benchmark.analysis.claims.readings import (
    about_mrpl,
    as_method_reading,
    as_reading,
    counts,
    evaluate,
    evaluate_readings,
    on_real_robot,
    qualified,
    readings_of,
)
from benchmark.analysis.claims.sections import brackets, by_role, relabelled_note
from benchmark.analysis.claims.selectors import (
    MIN_SEEDS,
    after_adaptation,
    aligned,
    at_trial,
    checked,
    difference,
    last_env_steps,
    same_data,
    training_matrix,
    zero_trial_difference,
)
from benchmark.analysis.claims.verdicts import (
    HOLDS,
    IN_SIMULATION,
    INCONCLUSIVE,
    NO_DATA,
    NOT_REPRODUCED,
    NOT_RUN,
    REFUTED,
    REPRODUCED,
    VERDICTS,
    Claim,
    NotEnoughData,
    Verdict,
    combine,
    judge,
)
from benchmark.analysis.claims.writer import WRITTEN, summary, write

__all__ = [
    "ALMOST_ALL_PEGS",
    "CLAIMS",
    "EXTENSION_CLAIMS",
    "HOLDS",
    "INCONCLUSIVE",
    "IN_SIMULATION",
    "METHOD_READINGS",
    "MIN_SEEDS",
    "NOT_REPRODUCED",
    "NOT_RUN",
    "NO_DATA",
    "PAPER_BASELINES",
    "REFUTED",
    "REPRODUCED",
    "VERDICTS",
    "WRITTEN",
    "ZERO_TRIAL_REFERENCES",
    "Claim",
    "NotEnoughData",
    "Verdict",
    "about_mrpl",
    "after_adaptation",
    "aligned",
    "as_method_reading",
    "as_reading",
    "at_trial",
    "brackets",
    "by_role",
    "checked",
    "combine",
    "counts",
    "difference",
    "evaluate",
    "evaluate_readings",
    "judge",
    "last_env_steps",
    "on_real_robot",
    "pairs_hold",
    "qualified",
    "readings_of",
    "relabelled_note",
    "same_data",
    "summary",
    "training_matrix",
    "write",
    "zero_trial_difference",
]
