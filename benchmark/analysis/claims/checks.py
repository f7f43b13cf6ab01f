"""The tests behind the claims, each a factory: given the methods a claim names, the function that
judges it on a ``Results`` (``claims.data`` binds the paper's methods to them).

A comparison holds when the 95 % interval of the difference lies above 0 and is refuted when it lies
at or below 0; a claim of several comparisons combines them (``verdicts.combine``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from agents.registry import PRIVILEGED_MARK
from benchmark.analysis import stats, suite_roles
from benchmark.analysis.aggregate import Matrix
from benchmark.analysis.claims.selectors import (
    after_adaptation,
    at_trial,
    difference,
    difference_text,
    last_env_steps,
    pool,
    same_data,
    training_matrix,
    zero_trial_difference,
)
from benchmark.analysis.claims.verdicts import (
    HOLDS,
    INCONCLUSIVE,
    REFUTED,
    NotEnoughData,
    Verdict,
    combine,
    judge,
)
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import PEGS14, PEGS_06MM, PEGS_2MM, display_name
from benchmark.analysis.table import ZERO_TRIAL_MARK

Check = Callable[[Results], Verdict]
Pairs = list[tuple[str, str]]


def pairs_hold(
    pairs: Pairs,
    matrices: Callable[[str, str], tuple[Matrix, Matrix]],
    what: str,
    metric: str = "return",
) -> Verdict:
    """Every (x, y) of ``pairs``: x's score minus y's, from ``matrices(x, y)``, lies above 0."""
    texts, statuses, seeds = [], [], []
    for x, y in pairs:
        a, b = matrices(x, y)
        interval = difference(a, b, x, y, metric)
        texts.append(difference_text(display_name(x), display_name(y), interval, what, metric))
        statuses.append(judge(interval, 0.0))
        seeds += [(x, a.n_seeds), (y, b.n_seeds)]
    return Verdict(combine(statuses), "; ".join(texts), tuple(seeds))


def _with_optional(results: Results, required: Pairs, optional: Pairs, suite: str | None = None) -> Pairs:
    """``required``, and each pair of ``optional`` whose two methods the results hold on ``suite`` (the
    paper's simulated suite by default)."""
    suite = suite or suite_roles.paper_sim()
    present = set(results.trials.loc[results.trials["suite"] == suite, "method"])
    return list(required) + [pair for pair in optional if set(pair) <= present]


def _against(method: str, others: tuple[str, ...]) -> Pairs:
    return [(method, other) for other in others]


def trains_faster(method: str, *others: str) -> Check:
    """``method``'s mean gain in eval return over its iteration 0, over the env-step range both reach,
    exceeds each of ``others``'."""

    def evaluate(results: Results) -> Verdict:
        def matrices(x: str, y: str):
            horizon = min(last_env_steps(results, x), last_env_steps(results, y))
            return training_matrix(results, x, "gain", horizon), training_matrix(results, y, "gain", horizon)

        what = "mean gain in eval return over its iteration 0, over the common env-step range"
        return pairs_hold(_against(method, others), matrices, what)

    return evaluate


def converges_higher(method: str, *others: str) -> Check:
    """``method``'s final eval return exceeds each of ``others``'."""

    def evaluate(results: Results) -> Verdict:
        def matrices(x: str, y: str):
            return training_matrix(results, x, "final"), training_matrix(results, y, "final")

        return pairs_hold(_against(method, others), matrices, "final eval return")

    return evaluate


def adapts_better(method: str, *others: str) -> Check:
    """``method``'s mean return at equal episodes of data (Fig. 3b's x axis) exceeds each of ``others``'."""

    def evaluate(results: Results) -> Verdict:
        return pairs_hold(
            _against(method, others),
            lambda x, y: same_data(results, suite_roles.paper_sim(), x, y),
            "mean return at equal episodes of data",
        )

    return evaluate


def higher_at(which: str, what: str, required: Pairs, optional: Pairs = ()) -> Check:
    """Each pair's first method has the higher sim return at trial ``which`` (``first``, ``last`` or
    ``all`` averaged); the ``optional`` pairs count where the results hold both of their methods."""

    def evaluate(results: Results) -> Verdict:
        return pairs_hold(
            _with_optional(results, required, optional),
            lambda x, y: tuple(at_trial(results, suite_roles.paper_sim(), m, which) for m in (x, y)),
            what,
        )

    return evaluate


def starts_high(method: str) -> Check:
    """The zero-trial claim for ``method``: the lower CI bound of its sim zero-trial success >= the mark."""

    def evaluate(results: Results) -> Verdict:
        matrix = at_trial(results, suite_roles.paper_sim(), method, "first", metric="success")
        interval = stats.mean_interval(matrix.values, bounds=(0.0, 1.0))
        return Verdict(
            judge(interval, ZERO_TRIAL_MARK, strict=False),
            f"{display_name(method).removesuffix(PRIVILEGED_MARK)} zero-trial success rate = "
            f"{interval.format(percent=True)} ({pool(interval)})",
            ((method, matrix.n_seeds),),
        )

    return evaluate


def starts_above(x: str, *others: str) -> Check:
    """``x``'s sim zero-trial success exceeds each of ``others``': every difference's lower CI bound > 0."""

    def evaluate(results: Results) -> Verdict:
        texts, statuses, seeds = [], [], ()
        for y in others:
            interval, used = zero_trial_difference(results, x, y)
            names = " - ".join(display_name(m).removesuffix(PRIVILEGED_MARK) for m in (x, y))
            texts.append(f"zero-trial success {names} = {interval.format(percent=True)} ({pool(interval)})")
            statuses.append(judge(interval, 0.0))
            seeds += used
        return Verdict(combine(statuses), "; ".join(texts), seeds)

    return evaluate


def matches_in_fewer_steps(method: str, reference: str, suites: tuple[str, ...], margin: float) -> Check:
    """On each suite, ``method``'s zero-trial success is at least ``reference``'s minus ``margin`` (lower
    CI bound of the difference >= -margin) and its mean insertion step is lower (upper CI bound of
    the step difference < 0; successful zero-trials only)."""

    def evaluate(results: Results) -> Verdict:
        texts, statuses, seeds = [], [], ()
        names = " - ".join(display_name(m).removesuffix(PRIVILEGED_MARK) for m in (method, reference))
        for suite in suites:
            success, used = zero_trial_difference(results, method, reference, suite)
            a = at_trial(results, suite, method, "first", metric="insertion_step")
            b = at_trial(results, suite, reference, "first", metric="insertion_step")
            steps = difference(a, b, method, reference, "insertion_step")
            statuses += [judge(success, -margin, strict=False), judge(steps, 0.0, above=False)]
            texts.append(
                f"{suite}: zero-trial success {names} = {success.format(percent=True)}, mean insertion "
                f"step {names} = {steps.format(2)} ({pool(success)})"
            )
            seeds += used
        return Verdict(combine(statuses), "; ".join(texts), seeds)

    return evaluate


def rises_over_trials(method: str, suite: str, *others: str) -> Check:
    """``method``'s mean success over the trials after the zero-trial exceeds its zero-trial success on
    ``suite`` (lower CI bound of the paired gain > 0) and, over those same trials, each of ``others``'
    success (lower CI bound of the difference > 0): a rise that only catches up with a search that
    needs no learning is no gain."""

    def evaluate(results: Results) -> Verdict:
        later = at_trial(results, suite, method, "later", metric="success")
        first = at_trial(results, suite, method, "first", metric="success")
        gain = difference(later, first, method, method, "success")
        name = display_name(method).removesuffix(PRIVILEGED_MARK)
        statuses = [judge(gain, 0.0)]
        rise = gain.format(percent=True)
        texts = [f"{suite}: {name} success over trials 1+ minus trial 0 = {rise} ({pool(gain)})"]
        seeds = [(method, later.n_seeds)]
        for other in others:
            theirs = at_trial(results, suite, other, "later", metric="success")
            above = difference(later, theirs, method, other, "success")
            statuses.append(judge(above, 0.0))
            what = "success over trials 1+"
            texts.append(difference_text(name, display_name(other), above, what, "success"))
            seeds.append((other, theirs.n_seeds))
        return Verdict(combine(statuses), "; ".join(texts), tuple(seeds))

    return evaluate


def pegs_curves(method: str, *others: str) -> Check:
    """On the pegs, ``method``'s zero-trial and last-trial returns exceed each of ``others``'."""

    def evaluate(results: Results) -> Verdict:
        def matrices(which: str):
            def pair(x: str, y: str):
                return tuple(
                    at_trial(results, suite_roles.paper_pegs(), m, which, task="label") for m in (x, y)
                )

            return pair

        pairs = _against(method, others)
        first = pairs_hold(pairs, matrices("first"), "zero-trial return")
        last = pairs_hold(pairs, matrices("last"), "last-trial return")
        statuses = [first.status, last.status]
        return Verdict(combine(statuses), f"{first.statistic}; {last.statistic}", first.seeds + last.seeds)

    return evaluate


def pegs_success(method: str, other: str) -> Check:
    """On the pegs, ``method``'s success rate after the first insertion (Table I's rule) >= ``other``'s."""

    def evaluate(results: Results) -> Verdict:
        x, y = (after_adaptation(results, suite_roles.paper_pegs(), m, "success") for m in (method, other))
        interval = difference(x, y, method, other, "success")
        return Verdict(
            judge(interval, 0.0, strict=False),
            f"success rate after the first insertion {display_name(method)} - {display_name(other)}, "
            f"mean over pegs = {interval.format(percent=True)} ({pool(interval)})",
            ((method, x.n_seeds), (other, y.n_seeds)),
        )

    return evaluate


def _common_inserted(x: Matrix, y: Matrix) -> list[str]:
    """The pegs on which every seed of both matrices has a finite value (a successful insertion)."""
    pegs = [p for p in x.tasks if p in set(y.tasks)]
    return [
        p
        for p in pegs
        if np.isfinite(x.values[:, x.tasks.index(p)]).all()
        and np.isfinite(y.values[:, y.tasks.index(p)]).all()
    ]


def pegs_steps(method: str, other: str) -> Check:
    """Insertion steps of both methods over one peg set: the pegs on which every seed of both methods has
    a successful trial after its first insertion (a mean over different pegs would compare the pegs)."""

    def evaluate(results: Results) -> Verdict:
        x, y = (
            after_adaptation(results, suite_roles.paper_pegs(), m, "insertion_step") for m in (method, other)
        )
        names = f"{display_name(method)} - {display_name(other)}"
        pegs = _common_inserted(x, y)
        if not pegs:
            raise NotEnoughData(
                f"no peg on which every seed of {display_name(method)} and of {display_name(other)} "
                "has a successful insertion"
            )
        same = [
            Matrix(m.values[:, [m.tasks.index(p) for p in pegs]], m.runs, pegs, m.n_seeds, m.n_sessions)
            for m in (x, y)
        ]
        interval = difference(*same, method, other)
        return Verdict(
            judge(interval, 0.0, above=False),
            f"insertion steps {names} (successful trials after the first insertion, mean over the "
            f"{len(pegs)} pegs on which every seed of both inserted: {', '.join(pegs)}) = "
            f"{interval.format(1)} ({pool(interval)})",
            ((method, x.n_seeds), (other, y.n_seeds)),
        )

    return evaluate


def loses_zero_trial_when_fine(method: str) -> Check:
    """``method``'s zero-trial success on the 0.6 mm pegs is below the mark and below its 2 mm rate."""

    def evaluate(results: Results) -> Verdict:
        name = display_name(method)
        matrix = at_trial(results, suite_roles.paper_pegs(), method, "first", metric="success", task="label")
        fine = [matrix.tasks.index(p) for p in PEGS_06MM if p in matrix.tasks]
        coarse = [matrix.tasks.index(p) for p in PEGS_2MM if p in matrix.tasks]
        if not fine or not coarse:
            raise NotEnoughData(f"needs {name} on both 2 mm and 0.6 mm pegs")
        at_fine = stats.mean_interval(matrix.values[:, fine], bounds=(0.0, 1.0))
        # the same model on both peg sets: the drop is taken per seed (paired)
        drop = stats.difference_interval(
            matrix.values[:, coarse], matrix.values[:, fine], paired=True, bounds=(-1, 1)
        )
        return Verdict(
            combine([judge(at_fine, ZERO_TRIAL_MARK, above=False), judge(drop, 0.0)]),
            f"{name} zero-trial success at 0.6 mm = {at_fine.format(percent=True)}, "
            f"2 mm minus 0.6 mm = {drop.format(percent=True)} (per seed, {pool(at_fine)})",
            ((method, matrix.n_seeds),),
        )

    return evaluate


def _peg_status(per_peg: dict[str, str], almost_all: int, required: str) -> tuple[str, list, list]:
    marked = [p for p in PEGS14 if per_peg[p] == HOLDS]
    excluded = [p for p in PEGS14 if per_peg[p] == REFUTED]
    if len(marked) >= almost_all and per_peg[required] == HOLDS:
        return HOLDS, marked, excluded
    if len(excluded) > len(PEGS14) - almost_all or per_peg[required] == REFUTED:
        return REFUTED, marked, excluded
    return INCONCLUSIVE, marked, excluded


def zero_trial_on_pegs(method: str, almost_all: int, required: str = "USB") -> Check:
    """``method``'s zero-trial success CI >= the mark on at least ``almost_all`` pegs, ``required`` among
    them (refuted: below it on more than the rest, or on ``required``)."""

    def evaluate(results: Results) -> Verdict:
        matrix = at_trial(results, suite_roles.paper_pegs(), method, "first", metric="success", task="label")
        if len(matrix.tasks) < len(PEGS14):
            raise NotEnoughData(
                f"{display_name(method)} has results on {len(matrix.tasks)} of {len(PEGS14)} pegs"
            )
        per_peg = {
            peg: judge(
                stats.mean_interval(matrix.values[:, [matrix.tasks.index(peg)]], bounds=(0.0, 1.0)),
                ZERO_TRIAL_MARK,
                strict=False,
            )
            for peg in PEGS14
        }
        status, marked, excluded = _peg_status(per_peg, almost_all, required)
        return Verdict(
            status,
            f"zero-trial success CI (t over {matrix.n_seeds} seeds) >= {ZERO_TRIAL_MARK:.0%} on "
            f"{len(marked)} of {len(PEGS14)} pegs, < {ZERO_TRIAL_MARK:.0%} on {len(excluded)} "
            f"({', '.join(excluded) or 'none'}), straddling on {len(PEGS14) - len(marked) - len(excluded)}",
            ((method, matrix.n_seeds),),
        )

    return evaluate
