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
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from agents import registry
from agents.registry import PRIVILEGED_MARK
from benchmark.analysis import budgets, frames, gains, methods, stats
from benchmark.analysis.aggregate import TRAIN_RUN, Matrix, compare, score_matrix, shares_model
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import PEGS14, PEGS_06MM, PEGS_2MM, demonstrations_used, display_name
from benchmark.analysis.table import ZERO_TRIAL_MARK, after_first_insertion

HOLDS, REFUTED, INCONCLUSIVE = "holds", "refuted", "inconclusive"
REPRODUCED, NOT_REPRODUCED = "reproduced in simulation", "not reproduced in simulation"
NO_DATA, NOT_RUN = "not enough data", "not run"
VERDICTS = (HOLDS, REFUTED, REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NO_DATA, NOT_RUN)
"""Every verdict, in the order the counts list them."""
IN_SIMULATION = {HOLDS: REPRODUCED, REFUTED: NOT_REPRODUCED}
"""The words of a verdict on a claim the paper makes on its real robot, judged in simulation."""
MIN_SEEDS = 3
"""Fewest seeds (trained models) per method for an interval: with two, a t-interval has one degree
of freedom (t = 12.7) and says next to nothing."""
ALMOST_ALL_PEGS = 12
"""'Almost all' of the 14 pegs, for MRPL's zero-trial claim: at least this many."""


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


# ---------------------------------------------------------------- score matrices per claim


def _trials(results: Results, suite: str, method: str) -> pd.DataFrame:
    rows = results.trials[(results.trials["suite"] == suite) & (results.trials["method"] == method)]
    if rows.empty:
        raise NotEnoughData(f"no finished {suite} cells of {display_name(method)}")
    return rows


def _checked(matrix: Matrix, what: str) -> Matrix:
    if matrix.n_seeds < MIN_SEEDS:
        raise NotEnoughData(f"{what}: {matrix.values.shape[0]} seed(s), a CI needs at least {MIN_SEEDS}")
    return matrix


def at_trial(
    results: Results, suite: str, method: str, which: str, metric: str = "return", task: str = "task"
) -> Matrix:
    """(seeds, tasks) of ``metric`` at the zero-trial (``which="first"``), the last trial, or averaged."""
    rows = _trials(results, suite, method)
    if which == "first":
        rows = rows[rows["trial"] == 0]
    elif which == "last":
        rows = rows[rows["trial"] == rows["trial"].max()]
    elif which != "all":
        raise ValueError(f"unknown trial selection {which!r}")
    return _checked(score_matrix(rows, metric, task=task), f"{display_name(method)} on {suite}")


def after_adaptation(results: Results, suite: str, method: str, metric: str) -> Matrix:
    """(seeds, pegs) of ``metric`` over the trials after each session's first insertion (Table I's rule).

    The adaptation trials are blanked (NaN), not dropped, so every seed keeps every peg even where all
    its sessions first inserted at the last trial; aggregate with ``stats.nanmean``.
    """
    rows = _trials(results, suite, method)
    kept = rows.index.isin(after_first_insertion(rows).index)
    masked = rows.assign(**{metric: rows[metric].where(kept)})
    return _checked(score_matrix(masked, metric, task="label"), f"{display_name(method)} on {suite}")


def same_data(results: Results, suite: str, method: str, other: str) -> tuple[Matrix, Matrix]:
    """Mean return over the episodes-of-data range both methods cover (Fig. 3b's shifted x axis)."""
    a, b = _trials(results, suite, method), _trials(results, suite, other)
    a = a.assign(x=a["trial"] + demonstrations_used(method))
    b = b.assign(x=b["trial"] + demonstrations_used(other))
    common = sorted(set(a["x"]) & set(b["x"]))
    if not common:
        raise NotEnoughData(f"{display_name(method)} and {display_name(other)} share no x range")
    return tuple(
        _checked(score_matrix(f[f["x"].isin(common)], "return"), display_name(m))
        for f, m in ((a, method), (b, other))
    )


def training_matrix(results: Results, method: str, which: str, horizon: float | None = None) -> Matrix:
    """(seeds, tasks) of the final eval return, of its mean over [0, horizon] env steps (``"auc"``), or
    of the mean over [0, horizon] of its gain over its own iteration-0 value (``"gain"``: what training
    added, whatever level pi_H started the curve at)."""
    train = results.train
    rows = train[
        (train["suite"] == "sim")
        & (train["method"] == method)
        & (train["metric"] == "eval_return")
        & train["task"].notna()
    ]
    if rows.empty:
        raise NotEnoughData(f"no meta-training evaluations of {display_name(method)} on sim")
    if which == "final":
        last = rows.groupby("seed")["iteration"].transform("max")
        return _checked(
            score_matrix(rows[rows["iteration"] == last], "value", run=TRAIN_RUN),
            f"{display_name(method)} training",
        )
    grid = np.linspace(0.0, float(horizon), 51)
    records = []
    for (seed, task), curve in rows.groupby(["seed", "task"], sort=True):
        curve = curve.sort_values("env_steps")
        value = np.interp(grid, curve["env_steps"].to_numpy(float), curve["value"].to_numpy(float))
        if which == "gain":
            value = value - float(curve.loc[curve["iteration"] == curve["iteration"].min(), "value"].iloc[0])
        records.append({"seed": seed, "task": task, "value": float(value.mean())})
    return _checked(
        score_matrix(pd.DataFrame(records), "value", run=TRAIN_RUN), f"{display_name(method)} training"
    )


def last_env_steps(results: Results, method: str) -> float:
    rows = results.train[
        (results.train["suite"] == "sim")
        & (results.train["method"] == method)
        & (results.train["metric"] == "eval_return")
    ]
    if rows.empty:
        raise NotEnoughData(f"no meta-training evaluations of {display_name(method)} on sim")
    return float(rows.groupby("seed")["env_steps"].max().min())


def _aligned(x: Matrix, y: Matrix) -> tuple[np.ndarray, np.ndarray]:
    common = [t for t in x.tasks if t in set(y.tasks)]
    if not common:
        raise NotEnoughData("the two methods share no tasks")
    return (x.values[:, [x.tasks.index(t) for t in common]], y.values[:, [y.tasks.index(t) for t in common]])


def difference(x: Matrix, y: Matrix, method_x: str, method_y: str, metric: str = "") -> stats.Interval:
    """Mean seed score of ``x`` minus ``y``'s, paired where the two share their trained models."""
    _aligned(x, y)
    if shares_model(method_x, method_y) and len([r for r in x.runs if r in set(y.runs)]) < MIN_SEEDS:
        raise NotEnoughData(
            f"{display_name(method_x)} and {display_name(method_y)} share fewer than {MIN_SEEDS} seeds"
        )
    return compare(x, y, method_x, method_y, metric)


def _pool(interval: stats.Interval) -> str:
    if interval.how == "paired t":
        return f"paired over {interval.n_runs[0]} shared models x {interval.n_tasks} tasks"
    seeds = " and ".join(str(n) for n in interval.n_runs)
    return f"{seeds} seeds x {interval.n_tasks} tasks" + (", Welch" if interval.how == "Welch t" else "")


def _difference_text(name_x: str, name_y: str, interval: stats.Interval, what: str, metric: str) -> str:
    text = interval.format(percent=True) if metric == "success" else interval.format(3)
    return f"{name_x} - {name_y} on {what} = {text} ({_pool(interval)})"


def _pairs_hold(
    pairs: list[tuple[str, str]],
    matrices: Callable[[str, str], tuple[Matrix, Matrix]],
    what: str,
    metric: str = "return",
) -> Verdict:
    texts, statuses, seeds = [], [], []
    for x, y in pairs:
        a, b = matrices(x, y)
        interval = difference(a, b, x, y, metric)
        texts.append(_difference_text(display_name(x), display_name(y), interval, what, metric))
        statuses.append(judge(interval, 0.0))
        seeds += [(x, a.n_seeds), (y, b.n_seeds)]
    return Verdict(combine(statuses), "; ".join(texts), tuple(seeds))


def _optional_pairs(results: Results, required: tuple[str, str], optional: tuple[str, str]) -> list:
    pairs = [required]
    present = set(results.trials.loc[results.trials["suite"] == "sim", "method"])
    if set(optional) <= present:
        pairs.append(optional)
    return pairs


# ---------------------------------------------------------------- the claims


def _trains_faster(results: Results) -> Verdict:
    def matrices(x: str, y: str):
        horizon = min(last_env_steps(results, x), last_env_steps(results, y))
        return training_matrix(results, x, "gain", horizon), training_matrix(results, y, "gain", horizon)

    return _pairs_hold(
        [("mrpl", "pearl"), ("mrpl", "maml")],
        matrices,
        "mean gain in eval return over its iteration 0, over the common env-step range",
    )


def _converges_higher(results: Results) -> Verdict:
    def matrices(x: str, y: str):
        return training_matrix(results, x, "final"), training_matrix(results, y, "final")

    return _pairs_hold([("mrpl", "pearl"), ("mrpl", "maml")], matrices, "final eval return")


def _adapts_better(results: Results) -> Verdict:
    others = ["pearl", "maml", "random-search", "he-ng", "he-dg"]
    return _pairs_hold(
        [("mrpl", o) for o in others],
        lambda x, y: same_data(results, "sim", x, y),
        "mean return at equal episodes of data",
    )


def _starts_high_for(method: str) -> Callable[[Results], Verdict]:
    """The zero-trial claim for ``method``: the lower CI bound of its sim zero-trial success >= the mark."""

    def evaluate(results: Results) -> Verdict:
        matrix = at_trial(results, "sim", method, "first", metric="success")
        interval = stats.mean_interval(matrix.values, bounds=(0.0, 1.0))
        return Verdict(
            judge(interval, ZERO_TRIAL_MARK, strict=False),
            f"{display_name(method).removesuffix(PRIVILEGED_MARK)} zero-trial success rate = "
            f"{interval.format(percent=True)} ({_pool(interval)})",
            ((method, matrix.n_seeds),),
        )

    return evaluate


def _demo_raises_beginning(results: Results) -> Verdict:
    pairs = _optional_pairs(results, ("mrpl", "mrpl-nodemo"), ("mrpl-noresi", "mrpl-noresi-nodemo"))
    return _pairs_hold(
        pairs,
        lambda x, y: (at_trial(results, "sim", x, "first"), at_trial(results, "sim", y, "first")),
        "zero-trial return",
    )


def _residual_raises_convergence(results: Results) -> Verdict:
    pairs = _optional_pairs(results, ("mrpl", "mrpl-noresi"), ("mrpl-nodemo", "mrpl-noresi-nodemo"))
    return _pairs_hold(
        pairs,
        lambda x, y: (at_trial(results, "sim", x, "last"), at_trial(results, "sim", y, "last")),
        "last-trial return",
    )


def _hand_engineered_poor(results: Results) -> Verdict:
    return _pairs_hold(
        [("mrpl", "he-ng"), ("mrpl", "he-dg")],
        lambda x, y: (at_trial(results, "sim", x, "all"), at_trial(results, "sim", y, "all")),
        "return averaged over all trials",
    )


def _zero_trial_difference(results: Results, x: str, y: str) -> tuple[stats.Interval, tuple]:
    """Zero-trial success of ``x`` minus ``y`` on sim, with its 95 % CI (paired where they share models)."""
    a = at_trial(results, "sim", x, "first", metric="success")
    b = at_trial(results, "sim", y, "first", metric="success")
    return difference(a, b, x, y, "success"), ((x, a.n_seeds), (y, b.n_seeds))


def _starts_above(x: str, *others: str) -> Callable[[Results], Verdict]:
    """``x``'s sim zero-trial success exceeds each of ``others``': every difference's lower CI bound > 0."""

    def evaluate(results: Results) -> Verdict:
        texts, statuses, seeds = [], [], ()
        for y in others:
            interval, used = _zero_trial_difference(results, x, y)
            names = " - ".join(display_name(m).removesuffix(PRIVILEGED_MARK) for m in (x, y))
            texts.append(f"zero-trial success {names} = {interval.format(percent=True)} ({_pool(interval)})")
            statuses.append(judge(interval, 0.0))
            seeds += used
        return Verdict(combine(statuses), "; ".join(texts), seeds)

    return evaluate


PEG_BASELINES = ("pearl", "maml", "random-search", "he-ng", "he-dg")


def _pegs_curves(results: Results) -> Verdict:
    def matrices(which: str):
        def pair(x: str, y: str):
            return tuple(at_trial(results, "pegs14", m, which, task="label") for m in (x, y))

        return pair

    first = _pairs_hold([("mrpl", b) for b in PEG_BASELINES], matrices("first"), "zero-trial return")
    last = _pairs_hold([("mrpl", b) for b in PEG_BASELINES], matrices("last"), "last-trial return")
    return Verdict(
        combine([first.status, last.status]), f"{first.statistic}; {last.statistic}", first.seeds + last.seeds
    )


def _pegs_success(results: Results) -> Verdict:
    x, y = (after_adaptation(results, "pegs14", m, "success") for m in ("mrpl", "pearl"))
    interval = difference(x, y, "mrpl", "pearl", "success")
    return Verdict(
        judge(interval, 0.0, strict=False),
        "success rate after the first insertion MRPL - PEARL, mean over pegs = "
        f"{interval.format(percent=True)} ({_pool(interval)})",
        (("mrpl", x.n_seeds), ("pearl", y.n_seeds)),
    )


def _pegs_steps(results: Results) -> Verdict:
    """Insertion steps of both methods over one peg set: the pegs on which every seed of both methods has
    a successful trial after its first insertion (a mean over different pegs would compare the pegs)."""
    x, y = (after_adaptation(results, "pegs14", m, "insertion_step") for m in ("mrpl", "pearl"))
    pegs = [p for p in x.tasks if p in set(y.tasks)]
    pegs = [
        p
        for p in pegs
        if np.isfinite(x.values[:, x.tasks.index(p)]).all()
        and np.isfinite(y.values[:, y.tasks.index(p)]).all()
    ]
    if not pegs:
        raise NotEnoughData("no peg on which every seed of MRPL and of PEARL has a successful insertion")
    same = [
        Matrix(m.values[:, [m.tasks.index(p) for p in pegs]], m.runs, pegs, m.n_seeds, m.n_sessions)
        for m in (x, y)
    ]
    interval = difference(*same, "mrpl", "pearl")
    return Verdict(
        judge(interval, 0.0, above=False),
        f"insertion steps MRPL - PEARL (successful trials after the first insertion, mean over the "
        f"{len(pegs)} pegs on which every seed of both inserted: {', '.join(pegs)}) = {interval.format(1)} "
        f"({_pool(interval)})",
        (("mrpl", x.n_seeds), ("pearl", y.n_seeds)),
    )


def _pearl_loses_zero_trial(results: Results) -> Verdict:
    matrix = at_trial(results, "pegs14", "pearl", "first", metric="success", task="label")
    fine = [matrix.tasks.index(p) for p in PEGS_06MM if p in matrix.tasks]
    coarse = [matrix.tasks.index(p) for p in PEGS_2MM if p in matrix.tasks]
    if not fine or not coarse:
        raise NotEnoughData("needs PEARL on both 2 mm and 0.6 mm pegs")
    at_fine = stats.mean_interval(matrix.values[:, fine], bounds=(0.0, 1.0))
    # the same model on both peg sets: the drop is taken per seed (paired)
    drop = stats.difference_interval(
        matrix.values[:, coarse], matrix.values[:, fine], paired=True, bounds=(-1, 1)
    )
    return Verdict(
        combine([judge(at_fine, ZERO_TRIAL_MARK, above=False), judge(drop, 0.0)]),
        f"PEARL zero-trial success at 0.6 mm = {at_fine.format(percent=True)}, "
        f"2 mm minus 0.6 mm = {drop.format(percent=True)} (per seed, {_pool(at_fine)})",
        (("pearl", matrix.n_seeds),),
    )


def _mrpl_zero_trial_pegs(results: Results) -> Verdict:
    matrix = at_trial(results, "pegs14", "mrpl", "first", metric="success", task="label")
    if len(matrix.tasks) < len(PEGS14):
        raise NotEnoughData(f"MRPL has results on {len(matrix.tasks)} of {len(PEGS14)} pegs")
    per_peg = {
        peg: judge(
            stats.mean_interval(matrix.values[:, [matrix.tasks.index(peg)]], bounds=(0.0, 1.0)),
            ZERO_TRIAL_MARK,
            strict=False,
        )
        for peg in PEGS14
    }
    marked = [p for p in PEGS14 if per_peg[p] == HOLDS]
    excluded = [p for p in PEGS14 if per_peg[p] == REFUTED]
    if len(marked) >= ALMOST_ALL_PEGS and per_peg["USB"] == HOLDS:
        status = HOLDS
    elif len(excluded) > len(PEGS14) - ALMOST_ALL_PEGS or per_peg["USB"] == REFUTED:
        status = REFUTED
    else:
        status = INCONCLUSIVE
    return Verdict(
        status,
        f"zero-trial success CI (t over {matrix.n_seeds} seeds) >= {ZERO_TRIAL_MARK:.0%} on {len(marked)} of "
        f"{len(PEGS14)} pegs, < {ZERO_TRIAL_MARK:.0%} on {len(excluded)} "
        f"({', '.join(excluded) or 'none'}), straddling on {len(PEGS14) - len(marked) - len(excluded)}",
        (("mrpl", matrix.n_seeds),),
    )


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "trains-faster",
        "MRPL meta-trains faster than PEARL and MAML (sim).",
        "lower CI bound of MRPL - X > 0 for X in PEARL, MAML, on the gain in eval return over each curve's "
        "own iteration 0, averaged over the env-step range both reach (each seed's curve interpolated at 51 "
        "points): learning speed, not pi_H's head start",
        "fig3.png",
        _trains_faster,
    ),
    Claim(
        "converges-higher",
        "MRPL converges to a higher return than PEARL and MAML (sim).",
        "lower CI bound of MRPL - X > 0 for X in PEARL, MAML, on the final eval return",
        "fig3.png",
        _converges_higher,
    ),
    Claim(
        "adapts-better",
        "MRPL adapts better than every baseline with the same amount of data (sim).",
        "lower CI bound of MRPL - X > 0 for every baseline X, on the mean return over the "
        "episodes-of-data range (demonstrations + trials) both cover",
        "fig3.png",
        _adapts_better,
    ),
    Claim(
        "zero-trial",
        "MRPL's adaptation starts high: zero-trial success on unseen sim tasks.",
        f"lower CI bound of MRPL's zero-trial success rate >= {ZERO_TRIAL_MARK:.0%}",
        "fig3.png",
        _starts_high_for("mrpl"),
    ),
    Claim(
        "demo-beginning",
        "The demonstration raises the beginning value of adaptation (sim).",
        "lower CI bound of (with demo - without) > 0 on the zero-trial return, paired per shared model, for "
        "MRPL vs MRPL-NoDemo and, when present, MRPL-NoResi vs MRPL-NoResi-NoDemo",
        "fig4.png",
        _demo_raises_beginning,
    ),
    Claim(
        "residual-convergence",
        "The residual raises the converged value of adaptation (sim).",
        "lower CI bound of (residual - none) > 0 on the last-trial return, for MRPL vs MRPL-NoResi and, "
        "when present, MRPL-NoDemo vs MRPL-NoResi-NoDemo",
        "fig4.png",
        _residual_raises_convergence,
    ),
    Claim(
        "hand-engineered-poor",
        "Hand-engineered controllers (HE-NG, HE-DG) do poorly (sim).",
        "lower CI bound of MRPL - X > 0 for X in HE-NG, HE-DG, on the return averaged over all trials",
        "fig3.png",
        _hand_engineered_poor,
    ),
    Claim(
        "pegs-curves",
        "On the 14 pegs MRPL has higher beginning and converged values than the baselines.",
        "lower CI bound of MRPL - X > 0 on both the zero-trial and the last-trial return, for X in "
        "PEARL, MAML, random search, HE-NG, HE-DG (tasks = pegs)",
        "fig7.png",
        _pegs_curves,
    ),
    Claim(
        "pegs-success",
        "On the 14 pegs MRPL's success rate is at least PEARL's.",
        "lower CI bound of the mean-over-pegs success rate MRPL - PEARL >= 0 (Table I's rule: the trials "
        "after each session's first insertion)",
        "table1.md",
        _pegs_success,
    ),
    Claim(
        "pegs-steps",
        "On the 14 pegs MRPL needs fewer insertion steps than PEARL.",
        "upper CI bound of the mean insertion steps MRPL - PEARL < 0 (successful trials after each "
        "session's first insertion, on the pegs where every seed of both inserted)",
        "table1.md",
        _pegs_steps,
    ),
    Claim(
        "pearl-0.6mm",
        "PEARL loses zero-trial insertion at 0.6 mm clearance.",
        f"upper CI bound of PEARL's zero-trial success on the 0.6 mm pegs < {ZERO_TRIAL_MARK:.0%} and "
        "lower CI bound of (2 mm rate - 0.6 mm rate) > 0",
        "table1.md",
        _pearl_loses_zero_trial,
    ),
    Claim(
        "mrpl-zero-trial-pegs",
        "MRPL achieves zero-trial insertion on almost all pegs, USB included.",
        f"the CI of the zero-trial success rate >= {ZERO_TRIAL_MARK:.0%} on at least {ALMOST_ALL_PEGS} of 14 "
        f"pegs, USB among them (refuted: below {ZERO_TRIAL_MARK:.0%} on more than {14 - ALMOST_ALL_PEGS}, "
        "or on USB)",
        "table1.md",
        _mrpl_zero_trial_pegs,
    ),
)


EXTENSION_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "privileged-zero-trial",
        "[ours, privileged training] MRPL-Privileged's adaptation starts high: zero-trial success on unseen "
        "sim tasks.",
        f"lower CI bound of MRPL-Privileged's zero-trial success rate >= {ZERO_TRIAL_MARK:.0%}",
        "sensitivity.md",
        _starts_high_for("mrpl-privileged"),
    ),
    Claim(
        "privileged-demo",
        "[ours, privileged training] With a task encoder that works, the demonstration raises the zero-trial "
        "success (sim).",
        "lower CI bound of the zero-trial success difference MRPL-Privileged - MRPL-Privileged-NoDemo > 0",
        "sensitivity.md",
        _starts_above("mrpl-privileged", "mrpl-privileged-nodemo"),
    ),
    Claim(
        "privileged-vs-hedg",
        "[ours, privileged training] MRPL-Privileged starts higher than the controller aimed at the "
        "demonstration (HE-DG) (sim).",
        "lower CI bound of the zero-trial success difference MRPL-Privileged - HE-DG > 0",
        "sensitivity.md",
        _starts_above("mrpl-privileged", "he-dg"),
    ),
    Claim(
        "demogoal-vs-baselines",
        "[ours] Fusing one demonstration with a residual policy, trained without simulator knowledge "
        "(MRPL-DemoGoal), beats HE-DG and the spiral search (HE-Spiral) at zero trial (sim).",
        "lower CI bound of the zero-trial success differences MRPL-DemoGoal - HE-DG > 0 and "
        "MRPL-DemoGoal - HE-Spiral > 0 (Welch: different models)",
        "sensitivity.md",
        _starts_above("mrpl-demogoal", "he-dg", "he-spiral"),
    ),
)
"""Claims about our privileged extension (not the paper's), reported apart from the paper's."""

SIM_READINGS = ("sim", "sim-tasknoise")
"""Suites that are readings of the paper's simulated suite: every sim claim is checked on each."""
PEG_READINGS = tuple(methods.PEG_READINGS)
"""Readings of the paper's pegs (the grasp error within the board's clearance, and +-1 mm / +-1 deg):
every peg claim is checked on each, with the same sim-trained models."""


def readings_of(claim: Claim) -> tuple[str, ...]:
    """The suites a claim is checked on: the paper's reading first."""
    return SIM_READINGS if _uses_sim(claim) else PEG_READINGS


def as_reading(results: Results, suite: str, base: str = "sim") -> Results:
    """``results`` with the cells of ``suite`` standing in for ``base`` (``sim`` or ``pegs14``), so that every
    claim about ``base`` can be checked under another reading of its noise (or grasp error)."""
    if suite == base:
        return results

    def swap(frame: pd.DataFrame) -> pd.DataFrame:
        if frame.empty or "suite" not in frame:
            return frame
        kept = frame[frame["suite"] != base].copy()
        kept.loc[kept["suite"] == suite, "suite"] = base
        return kept

    return dataclasses.replace(
        results, train=swap(results.train), adapt=swap(results.adapt), trials=swap(results.trials)
    )


def _uses_sim(claim: Claim) -> bool:
    return not claim.key.startswith(("pegs-", "pearl-0.6", "mrpl-zero-trial-pegs"))


def evaluate(results: Results, claims: tuple[Claim, ...] | None = None) -> list[tuple[Claim, Verdict]]:
    """Every claim's verdict on the paper's reading; a missing method or seed gives 'not enough data'."""
    out = []
    for claim in CLAIMS if claims is None else claims:
        try:
            verdict = claim.evaluate(results)
        except NotEnoughData as reason:
            verdict = Verdict(NO_DATA, str(reason))
        out.append((claim, verdict))
    return out


def trained_on(suite: str) -> str:
    """The suite whose models ``suite``'s cells use (``tasks.suites``; itself when unknown)."""
    from tasks import suites as task_suites

    try:
        return task_suites.info(suite).trained_on
    except Exception:  # noqa: BLE001 - a suite this checkout does not register
        return suite


def _qualified(verdict: Verdict, claim: Claim, suite: str, plateau: pd.DataFrame, expected: int) -> Verdict:
    """``verdict`` in simulation's words for a claim on the paper's real robot, with what weakens it:
    fewer seeds than the profile names, a training run the plateau rule flags."""
    status = verdict.status
    if on_real_robot(claim):
        status = IN_SIMULATION.get(status, status)
    flags: list[str] = []
    seeds = dict(sorted(set(verdict.seeds)))
    for method, n in seeds.items():
        if n < expected:
            flags.append(f"{display_name(method)} rests on {n} of the profile's {expected} seeds")
    recipes = []
    for method in seeds:
        if method in registry.names() and registry.info(method).trains:
            recipe = registry.recipe_of(method)
            if recipe not in recipes:
                recipes.append(recipe)
    for recipe in recipes:
        flags += [
            f"{display_name(recipe)}'s training {text}"
            for text in budgets.flags(plateau, trained_on(suite), recipe)
        ]
    statistic = verdict.statistic + (f" [**{'; '.join(flags)}**]" if flags else "")
    return dataclasses.replace(verdict, status=status, statistic=statistic, flags=tuple(flags))


def on_real_robot(claim: Claim) -> bool:
    """Whether the paper makes ``claim`` on its real robot (the pegs of Table I and Fig. 7)."""
    return claim in CLAIMS and not _uses_sim(claim)


def evaluate_readings(
    results: Results, claims: tuple[Claim, ...], plateau: pd.DataFrame | None = None
) -> list[tuple[Claim, list[tuple[str, Verdict]]]]:
    """Per claim, its verdict on each reading of its suite (``not run`` where the results hold none),
    in simulation's words for a claim on the paper's real robot, flagged where it rests on fewer seeds
    than the profile names or on a training run off its plateau (``plateau``: the plateau rule's table
    of the results as trained, when ``results`` stand one method's rows in for another's)."""
    present = set(results.trials["suite"]) if not results.trials.empty else set()
    if plateau is None:
        plateau = budgets.verdicts(budgets.curves(results))
    expected = results.profile_seeds()
    out = []
    for claim in claims:
        readings = readings_of(claim)
        verdicts = []
        for suite in readings:
            if suite not in present:
                verdicts.append((suite, Verdict(NOT_RUN, f"no finished `{suite}` cells in these results")))
                continue
            verdict = evaluate(as_reading(results, suite, readings[0]), (claim,))[0][1]
            verdicts.append((suite, _qualified(verdict, claim, suite, plateau, expected)))
        out.append((claim, verdicts))
    return out


def counts(by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]], slot: int) -> str:
    """'3 holds, 5 refuted, 4 inconclusive' over the claims' verdicts on reading ``slot`` (0: the paper's)."""
    statuses = [verdicts[slot][1].status for _, verdicts in by_claim if slot < len(verdicts)]
    return ", ".join(f"{statuses.count(v)} {v}" for v in VERDICTS if statuses.count(v))


METHOD_READINGS: dict[str, str] = {
    "mrpl": "the text's (pi_H on the assumed goal; the demonstration reaches MRPL only through the TEN)",
    "mrpl-demo-aim": "the authors' code's (useDemo: pi_H aimed at the demonstration's goal, as HE-DG)",
}
"""The two readings of the paper's MRPL at adaptation: the method whose rows stand for MRPL in each."""


def as_method_reading(results: Results, method: str) -> Results:
    """``results`` with the rows of ``method`` standing in for MRPL's (train.csv evaluation rows and
    adaptation rows), so that every claim about MRPL can be checked under the authors' evaluation path."""
    if method == "mrpl":
        return results

    def swap(frame: pd.DataFrame) -> pd.DataFrame:
        if frame.empty or "method" not in frame:
            return frame
        kept = frame[frame["method"] != "mrpl"].copy()
        kept.loc[kept["method"] == method, "method"] = "mrpl"
        return kept

    return dataclasses.replace(
        results, train=swap(results.train), adapt=swap(results.adapt), trials=swap(results.trials)
    )


def about_mrpl(claim: Claim) -> bool:
    """Whether a claim of the paper is about MRPL (checked under both readings of the method)."""
    return claim.key != "pearl-0.6mm"


def _needs(text: Verdict, code: Verdict) -> str:
    """Which reading of the method a verdict needs, from the two readings' verdicts."""
    for missing in (NOT_RUN, NO_DATA):
        if missing in (text.status, code.status):
            return f"{missing} under " + " and ".join(
                name for name, v in (("the text's", text), ("the code's", code)) if v.status == missing
            )
    holds = (text.status == HOLDS, code.status == HOLDS)
    return {
        (True, True): "holds under either reading",
        (True, False): "holds only under the text's reading",
        (False, True): "holds only under the code's reading (pi_H aimed at the demonstration)",
        (False, False): "holds under neither reading",
    }[holds]


def _method_readings_section(results: Results) -> list[str]:
    """claims.md's section: every claim about MRPL under both readings of the method (and of the noise)."""
    claims = tuple(c for c in CLAIMS if about_mrpl(c))
    # Per method reading, per claim (by position): the verdict on each reading of its suite.
    plateau = budgets.verdicts(budgets.curves(results))  # the recipes as trained, whichever method stands in
    by_method = {
        m: [
            dict(verdicts)
            for _, verdicts in evaluate_readings(as_method_reading(results, m), claims, plateau)
        ]
        for m in METHOD_READINGS
    }
    noise = list(SIM_READINGS)
    columns = [(m, r) for r in noise for m in METHOD_READINGS]
    lines = [
        "## The paper's MRPL under both readings of the method",
        "",
        "The paper's text adapts MRPL with pi_H on the assumed goal, the demonstration reaching it only "
        "through the task encoder (`mrpl`); the authors' released code (`useDemo`, set for MRPL) also aims "
        "pi_H at the demonstration's goal, HE-DG's aim, and adds the same residual policy (`mrpl-demo-aim`, "
        "the same trained model). Each claim about MRPL is checked with each standing for MRPL (in the "
        "statistics, 'MRPL' is then the reading of the column); the last column says which reading the "
        "`sim` verdict needs. " + " ".join(f"`{m}`: {text}." for m, text in METHOD_READINGS.items()),
        "",
        "| claim | " + "".join(f"`{m}` on `{r}` | " for m, r in columns) + "the `sim` verdict needs |",
        "|---|" + "---|" * len(columns) + "---|",
    ]
    for index, claim in enumerate(claims):
        cells = []
        for method, reading in columns:
            if not _uses_sim(claim):
                cells.append("n/a (a claim on the pegs: see above) | ")
                continue
            verdict = by_method[method][index][reading]
            cells.append(f"**{verdict.status}**: {verdict.statistic} | ")
        if _uses_sim(claim):
            needs = _needs(by_method["mrpl"][index]["sim"], by_method["mrpl-demo-aim"][index]["sim"])
        else:
            needs = "n/a (checked on the pegs above)"
        lines.append(f"| {claim.text} | {''.join(cells)}{needs} |")
    return lines


def _brackets(results: Results) -> list[str]:
    """Generated sentences placing the paper's MRPL between the privileged brackets, per reading."""
    from benchmark.analysis import sensitivity

    table = sensitivity.compute(results)
    lines = []
    for suite in SIM_READINGS:
        methods = ("mrpl", "mrpl-demo-aim", "mrpl-nodemo", "mrpl-demogoal", "he-dg", "he-spiral", "he-probe")
        methods += ("mrpl-privileged", "oracle-demo", "oracle")
        shown = [(m, table.rate(suite, m)) for m in methods]
        shown = [(m, i) for m, i in shown if i is not None]
        if not shown:
            continue
        parts = ", ".join(f"{display_name(m)} {i.format(percent=True)}" for m, i in shown)
        lines.append(f"- `{suite}` ({sensitivity.READINGS[suite]}), zero-trial success: {parts}.")
    return lines


def relabelled_note(results: Results) -> str:
    """Which cells were read under another suite than their folder's, and why (``frames.LEGACY_READINGS``)."""
    folders = sorted(path.parent.parent.name for path in results.relabelled)
    return " ".join(
        f"{folders.count(folder)} `{folder}` cell(s) record no grasp reading in config.json: made before "
        f"`{folder}`'s grasp error followed the board's clearance, with +-1 mm / +-1 deg, they are read as "
        f"`{frames.LEGACY_READINGS[folder]}`."
        for folder in sorted(set(folders))
    )


def _cell(suite: str, verdict: Verdict) -> str:
    return f"`{suite}`: **{verdict.status}**: {verdict.statistic}"


def _verdict_table(
    columns: list[str], by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]], figure: bool
) -> list[str]:
    """The claims as Markdown rows: the claim, a verdict and statistic per reading, the test (and figure)."""
    header = ["claim", *columns, "test"] + (["figure"] if figure else [])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for claim, verdicts in by_claim:
        cells = [claim.text, *(_cell(suite, verdict) for suite, verdict in verdicts), claim.test]
        cells += [f"[{claim.figure}]({claim.figure})"] if figure else []
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def summary(results: Results, by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]]) -> list[str]:
    """The counts of each verdict and one line per claim (``verdicts.md``, embedded in the README)."""
    lines = [
        f"Verdicts on the paper's readings (`sim`, `pegs14`): {counts(by_claim, 0)}; on the other readings "
        f"(`sim-tasknoise`, `pegs14-loosegrasp`): {counts(by_claim, 1)} (of {len(by_claim)} claims; "
        "holds: the 95 % interval supports the claim, refuted: it excludes it, inconclusive: neither; a "
        "claim the paper makes on its real robot, judged on simulated pegs, is reproduced or not reproduced "
        "in simulation instead; the unit of every interval is the trained model: a t-interval over seed "
        "scores, paired where two methods share their models; a verdict resting on fewer seeds than the "
        "profile names or on a training run the plateau rule flags says so in brackets; statistics and tests "
        f"in `claims.md`). {results.reward_caption()}",
        "",
        "| claim | paper's reading | other reading |",
        "|---|---|---|",
    ]
    for claim, verdicts in by_claim:
        cells = " | ".join(
            f"`{suite}`: {verdict.status}" + (f" ({'; '.join(verdict.flags)})" if verdict.flags else "")
            for suite, verdict in verdicts
        )
        lines.append(f"| {claim.text} | {cells} |")
    return lines


def write(results: Results, out_dir: Path) -> tuple[list[tuple[Claim, Verdict]], Path]:
    """``claims.md`` (one line per claim: its verdict and statistic on each reading, its test and figure)
    and ``verdicts.md`` (the counts and one verdict line per claim, for the README)."""
    by_claim = evaluate_readings(results, CLAIMS)
    extension = evaluate_readings(results, EXTENSION_CLAIMS)
    lines = [
        f"# Claims of the paper, checked on the results (profile `{results.profile}`)",
        "",
        "Generated by `benchmark.analysis` from the results store; do not edit by hand. Intervals: 95 % "
        "Student t-intervals whose unit is the trained model: a seed is scored by its mean over the suite's "
        "tasks, each seed the mean of its adaptation sessions (sessions of one seed share its model, so they "
        "are never counted as runs); a difference of two methods that share their trained models (same "
        "recipe and seed) is taken per seed and its interval is paired, that of two methods of different "
        "models is Welch's (`benchmark/analysis/stats.py` says why a percentile bootstrap over 3 seeds "
        "cannot reach 95 %). Verdicts: **holds** (the interval supports the claim), **refuted** (the "
        "interval excludes it), **inconclusive** (it straddles the claim's boundary); a claim the paper "
        f"makes on its real robot, judged on the simulated pegs, is **{REPRODUCED}** or "
        f"**{NOT_REPRODUCED}**; "
        f"**{NO_DATA}** and **{NOT_RUN}** say what is missing. A verdict that rests on fewer seeds than the "
        "profile names, or on a training run that the plateau rule flags (off its plateau, or ending below "
        "its start), says so in brackets in its line. `pegs14` is a simulated version of the paper's "
        f"real-world pegs. {results.reward_caption()}",
        "",
        f"Counts on the paper's readings (`sim`, `pegs14`): {counts(by_claim, 0)}. On the other readings "
        f"(`sim-tasknoise`, `pegs14-loosegrasp`): {counts(by_claim, 1)}.",
        "",
        "Each claim about `sim` is also checked under the other reading of the paper's state noise "
        "(`sim-tasknoise`: the noise drawn once per task; each model trained on its own suite), see "
        "[sensitivity.md](sensitivity.md); each claim about the pegs under both grasp errors (`pegs14`: "
        "within the clearance of the board the peg is picked from; `pegs14-loosegrasp`: +-1 mm and "
        "+-1 deg for every peg), with the same `sim`-trained models.",
        "",
        *_verdict_table(["verdict on the paper's reading", "verdict on the other reading"], by_claim, True),
        "",
        "## Where the paper's MRPL stands, between privileged brackets",
        "",
        "Generated from the results: [privileged] methods use simulator knowledge a real robot lacks "
        "(Oracle: the true task at test time; Oracle-Demo: trained on it, told at test time only what the "
        "demonstration's last state reveals; MRPL-Privileged: our extension, trained with it, then adapting "
        "from the demonstration alone through its task encoder).",
        "",
        *_brackets(results),
        "",
        *_method_readings_section(results),
        "",
        *gains.markdown(gains.compute(results)),
        "",
        "## Claims about our extension (not the paper's)",
        "",
        f"Counts on `sim`: {counts(extension, 0)}; on `sim-tasknoise`: {counts(extension, 1)}.",
        "",
        *_verdict_table(["verdict on `sim`", "verdict on `sim-tasknoise`"], extension, False),
    ]
    if results.relabelled:
        lines += ["", relabelled_note(results)]
    if results.incomplete:
        lines += [
            "",
            f"{len(results.incomplete)} unfinished cell(s) skipped: "
            + ", ".join(f"`{p.relative_to(results.root)}`" for p in results.incomplete)
            + ".",
        ]
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "claims.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    head = [f"# Verdicts on the paper's claims (profile `{results.profile}`)", ""]
    (out_dir / "verdicts.md").write_text(
        "\n".join(head + summary(results, by_claim)) + "\n", encoding="utf-8"
    )
    return [(claim, verdicts[0][1]) for claim, verdicts in by_claim], path
