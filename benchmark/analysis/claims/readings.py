"""Every claim under every reading: of its suite's noise or grasp error, and of the paper's MRPL.

A claim about ``sim`` is checked on each of its readings the results hold (each model trained on its
own suite), a claim about the pegs on each of theirs (the same ``sim``-trained models): the readings
are the suites tagged so (``suite_roles.readings``); a claim about MRPL also with each of
``data.METHOD_READINGS`` standing for MRPL. A profile holds its own readings (the default ``sim``
and ``pegs14``, the studies ``sim-tasknoise`` and ``pegs14-loosegrasp``, the authors' profile
``sim-authors``), so the reading columns of a report are those its results hold
(``reading_columns``), each named by its suites. A verdict that rests on fewer seeds than the
profile names, or on a training run the plateau rule flags, says so.
"""

from __future__ import annotations

import dataclasses

import pandas as pd

from agents import registry
from benchmark.analysis import budgets, suite_roles
from benchmark.analysis.claims.data import CLAIMS, METHOD_READINGS
from benchmark.analysis.claims.verdicts import (
    IN_SIMULATION,
    NO_DATA,
    NOT_RUN,
    VERDICTS,
    Claim,
    NotEnoughData,
    Verdict,
)
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name

READ_AS = next(iter(METHOD_READINGS))
"""The method the method readings stand in for (the paper's MRPL, read as its text reads it)."""


def claim_suite(claim: Claim) -> str:
    """The suite ``claim`` is about: its own, else the paper's simulated suite."""
    return claim.suite or suite_roles.paper_sim()


def uses_sim(claim: Claim) -> bool:
    """Whether ``claim`` is about the simulated suite (not the pegs)."""
    return claim_suite(claim) == suite_roles.paper_sim()


def readings_of(claim: Claim) -> tuple[str, ...]:
    """The suites that are readings of a claim's suite: the paper's reading first."""
    return suite_roles.readings(claim_suite(claim))


def held_readings(claim: Claim, present: set[str]) -> tuple[str, ...]:
    """The readings of ``claim``'s suite that ``present`` holds, in ``readings_of``'s order; the paper's
    reading alone (to be reported as not run) when it holds none."""
    readings = readings_of(claim)
    held = tuple(suite for suite in readings if suite in present)
    return held or readings[:1]


def suites_present(results: Results) -> set[str]:
    """The suites with finished adaptation rows in ``results``."""
    return set(results.trials["suite"]) if not results.trials.empty else set()


def reading_columns(by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]]) -> list[str]:
    """One label per reading slot of ``evaluate_readings``' output: the suites that fill it, e.g.
    '`sim` / `pegs14`' (slot 0 holds each claim's first reading the results hold)."""
    width = max((len(verdicts) for _, verdicts in by_claim), default=0)
    labels = []
    for slot in range(width):
        suites: list[str] = []
        for _, verdicts in by_claim:
            if slot < len(verdicts) and verdicts[slot][0] not in suites:
                suites.append(verdicts[slot][0])
        labels.append(" / ".join(f"`{suite}`" for suite in suites))
    return labels


def _swap(results: Results, column: str, base: str, other: str) -> Results:
    """``results`` with the rows whose ``column`` is ``other`` standing in for ``base``'s (dropped)."""

    def swap(frame: pd.DataFrame) -> pd.DataFrame:
        if frame.empty or column not in frame:
            return frame
        kept = frame[frame[column] != base].copy()
        kept.loc[kept[column] == other, column] = base
        return kept

    return dataclasses.replace(
        results, train=swap(results.train), adapt=swap(results.adapt), trials=swap(results.trials)
    )


def as_reading(results: Results, suite: str, base: str | None = None) -> Results:
    """``results`` with the cells of ``suite`` standing in for ``base`` (the paper's simulated suite by
    default, or its pegs), so that every claim about ``base`` can be checked under another reading of
    its noise (or grasp error)."""
    base = base or suite_roles.paper_sim()
    if suite == base:
        return results
    if _swapped["of"] is not results:  # one swap per reading, shared by every claim checked on it
        _swapped["of"], _swapped["by"] = results, {}
    if (suite, base) not in _swapped["by"]:
        _swapped["by"][(suite, base)] = _swap(results, "suite", base, suite)
    return _swapped["by"][(suite, base)]


_swapped: dict = {"of": None, "by": {}}
"""``as_reading``'s results of the last results it read, by (suite, base)."""


def as_method_reading(results: Results, method: str) -> Results:
    """``results`` with the rows of ``method`` standing in for MRPL's (train.csv evaluation rows and
    adaptation rows), so that every claim about MRPL can be checked under the authors' evaluation path."""
    return results if method == READ_AS else _swap(results, "method", READ_AS, method)


def about_mrpl(claim: Claim) -> bool:
    """Whether a claim of the paper is about MRPL (checked under both readings of the method)."""
    return claim.about == READ_AS


def on_real_robot(claim: Claim) -> bool:
    """Whether the paper makes ``claim`` on its real robot (the pegs of Table I and Fig. 7)."""
    return claim in CLAIMS and not uses_sim(claim)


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


def _trained_recipes(methods_used) -> list[str]:
    recipes: list[str] = []
    for method in methods_used:
        if method in registry.names() and registry.info(method).trains:
            recipe = registry.recipe_of(method)
            if recipe not in recipes:
                recipes.append(recipe)
    return recipes


def qualified(verdict: Verdict, claim: Claim, suite: str, plateau: pd.DataFrame, expected: int) -> Verdict:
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
    for recipe in _trained_recipes(seeds):
        flags += [
            f"{display_name(recipe)}'s training {text}"
            for text in budgets.flags(plateau, suite_roles.trained_on(suite), recipe)
        ]
    statistic = verdict.statistic + (f" [**{'; '.join(flags)}**]" if flags else "")
    return dataclasses.replace(verdict, status=status, statistic=statistic, flags=tuple(flags))


def evaluate_readings(
    results: Results, claims: tuple[Claim, ...], plateau: pd.DataFrame | None = None
) -> list[tuple[Claim, list[tuple[str, Verdict]]]]:
    """Per claim, its verdict on each reading of its suite the results hold (the paper's reading, ``not
    run``, where they hold none), in simulation's words for a claim on the paper's real robot, flagged
    where it rests on fewer seeds than the profile names or on a training run off its plateau
    (``plateau``: the plateau rule's table of the results as trained, when ``results`` stand one
    method's rows in for another's)."""
    present = suites_present(results)
    if plateau is None:
        plateau = budgets.verdicts(budgets.curves(results))
    expected = results.profile_seeds()
    out = []
    for claim in claims:
        base = readings_of(claim)[0]
        verdicts = []
        for suite in held_readings(claim, present):
            if suite not in present:
                verdicts.append((suite, Verdict(NOT_RUN, f"no finished `{suite}` cells in these results")))
                continue
            verdict = evaluate(as_reading(results, suite, base), (claim,))[0][1]
            verdicts.append((suite, qualified(verdict, claim, suite, plateau, expected)))
        out.append((claim, verdicts))
    return out


def counts(by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]], slot: int) -> str:
    """'3 holds, 5 refuted, 4 inconclusive' over the claims' verdicts on reading ``slot`` (0: each
    claim's first reading the results hold)."""
    statuses = [verdicts[slot][1].status for _, verdicts in by_claim if slot < len(verdicts)]
    return ", ".join(f"{statuses.count(v)} {v}" for v in VERDICTS if statuses.count(v))


def counts_by_column(by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]]) -> str:
    """'on `sim` / `pegs14`: 3 holds, ...; on `sim-tasknoise`: ...', one clause per reading column."""
    return "; ".join(
        f"on {label}: {counts(by_claim, slot)}" for slot, label in enumerate(reading_columns(by_claim))
    )
