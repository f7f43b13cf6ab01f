"""The sections of the claims report beside the verdict table: the paper's MRPL under both readings
of the method, every method at zero trial by its role, MRPL between the privileged brackets."""

from __future__ import annotations

from benchmark.analysis import budgets, frames, roles, sensitivity, stats, suite_roles
from benchmark.analysis.claims.data import CLAIMS, METHOD_READINGS, ZERO_TRIAL_REFERENCES
from benchmark.analysis.claims.prose import prose
from benchmark.analysis.claims.readings import (
    about_mrpl,
    as_method_reading,
    evaluate_readings,
    suites_present,
    uses_sim,
)
from benchmark.analysis.claims.selectors import at_trial, zero_trial_difference
from benchmark.analysis.claims.verdicts import HOLDS, NO_DATA, NOT_RUN, Claim, NotEnoughData, Verdict, judge
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import display_name

ROLE_WORDS = {
    "method": "learned method",
    "ablation": "ablation",
    "baseline": "baseline",
    "bracket": "bracket [privileged]",
}
"""How the by-role section names each role of ``agents.registry.ROLES``."""
ABOVE = {HOLDS: "above", "refuted": "not above", "inconclusive": "unresolved"}
"""The by-role section's words for the verdict on "the method's zero-trial success exceeds the baseline's"."""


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


def method_readings(results: Results) -> list[str]:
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
    readings = suite_roles.sim_readings()
    noise = [r for r in readings if r in suites_present(results)] or list(readings[:1])
    first = noise[0]
    columns = [(m, r) for r in noise for m in METHOD_READINGS]
    not_run = Verdict(NOT_RUN, "no finished cells of this reading in these results")
    lines = [
        *prose(
            "claims_method_readings.md",
            first=first,
            readings=" ".join(f"`{m}`: {text}." for m, text in METHOD_READINGS.items()),
        ),
        "",
        "| claim | " + "".join(f"`{m}` on `{r}` | " for m, r in columns) + f"the `{first}` verdict needs |",
        "|---|" + "---|" * len(columns) + "---|",
    ]
    for index, claim in enumerate(claims):
        cells = []
        for method, reading in columns:
            if not uses_sim(claim):
                cells.append("n/a (a claim on the pegs: see above) | ")
                continue
            verdict = by_method[method][index].get(reading, not_run)
            cells.append(f"**{verdict.status}**: {verdict.statistic} | ")
        if uses_sim(claim):
            text, code = (by_method[m][index].get(first, not_run) for m in METHOD_READINGS)
            needs = _needs(text, code)
        else:
            needs = "n/a (checked on the pegs above)"
        lines.append(f"| {claim.text} | {''.join(cells)}{needs} |")
    return lines


def brackets(results: Results) -> list[str]:
    """Generated sentences placing the paper's MRPL between the privileged brackets, per reading: the
    zero-trial success of every method of the sensitivity study a real robot could run, then of the
    brackets (``roles``)."""
    table = sensitivity.compute(results)
    lines = []
    for suite in suite_roles.sim_readings():
        methods = roles.non_privileged(table.methods) + roles.brackets(table.methods)
        shown = [(m, table.rate(suite, m)) for m in methods]
        shown = [(m, i) for m, i in shown if i is not None]
        if not shown:
            continue
        parts = ", ".join(f"{display_name(m)} {i.format(percent=True)}" for m, i in shown)
        lines.append(f"- `{suite}` ({suite_roles.description(suite)}), zero-trial success: {parts}.")
    return lines


def zero_trial(results: Results, suite: str, method: str) -> tuple[stats.Interval, int] | None:
    """``method``'s zero-trial success on ``suite``: its t-interval over seeds and the seed count (None
    without enough data)."""
    try:
        matrix = at_trial(results, suite, method, "first", metric="success")
    except NotEnoughData:
        return None
    return stats.mean_interval(matrix.values, bounds=(0.0, 1.0)), matrix.n_seeds


def _zero_trial_cell(results: Results, suite: str, method: str) -> str:
    found = zero_trial(results, suite, method)
    if found is None:
        return NO_DATA
    interval, seeds = found
    return f"{interval.format(percent=True)} ({seeds} seeds)"


ZERO_TRIAL_COLUMNS = ("suite", "reward", "role", "method", "display_name", "success", "low", "high", "seeds")
"""The columns of ``zero_trial.csv`` (success and bounds as fractions; ``reward``: the reading(s) the
suite's cells ran, ``+``-joined)."""


def suite_reward(results: Results, suite: str) -> str:
    """The reward reading(s) ``suite``'s cells ran ('estimated', or 'estimated+true-distance' when mixed)."""
    return "+".join(results.rewards([suite]))


def zero_trial_rows(results: Results) -> list[dict[str, object]]:
    """``zero_trial.csv``: the by-role section's zero-trial success of every method on every reading of
    ``sim``, with its seed-level interval, for the README's side-by-side of two profiles."""
    rows: list[dict[str, object]] = []
    for suite in suite_roles.sim_readings():
        for role, methods in roles.by_role(roles.on_suite(results, suite)):
            for method in methods:
                found = zero_trial(results, suite, method)
                if found is None:
                    continue
                interval, seeds = found
                rows.append(
                    {
                        "suite": suite,
                        "reward": suite_reward(results, suite),
                        "role": role,
                        "method": method,
                        "display_name": display_name(method),
                        "success": interval.point,
                        "low": interval.low,
                        "high": interval.high,
                        "seeds": seeds,
                    }
                )
    return rows


AGAINST_COLUMNS = ("suite", "reward", "method", "reference", "difference", "low", "high", "how", "reading")
"""The columns of ``zero_trial_against.csv``: each method's zero-trial success minus each baseline of
``ZERO_TRIAL_REFERENCES`` on every reading of ``sim`` (fractions; ``how``: paired or Welch's t;
``reading``: the by-role section's word, ``ABOVE``)."""


def against_rows(results: Results) -> list[dict[str, object]]:
    """``zero_trial_against.csv``: the by-role section's differences, for the README's verdict table."""
    rows: list[dict[str, object]] = []
    for suite in suite_roles.sim_readings():
        present = roles.on_suite(results, suite)
        references = [r for r in ZERO_TRIAL_REFERENCES if r in present]
        for _, methods in roles.by_role(present):
            for method in methods:
                for reference in references:
                    interval = against(results, suite, method, reference)
                    if interval is None:
                        continue
                    rows.append(
                        {
                            "suite": suite,
                            "reward": suite_reward(results, suite),
                            "method": method,
                            "reference": reference,
                            "difference": interval.point,
                            "low": interval.low,
                            "high": interval.high,
                            "how": interval.how,
                            "reading": ABOVE[judge(interval, 0.0)],
                        }
                    )
    return rows


def against(results: Results, suite: str, method: str, reference: str) -> stats.Interval | None:
    """``method``'s zero-trial success minus ``reference``'s on ``suite`` (paired or Welch's), or None
    for a method against itself or without enough data: the by-role section's and the CSV's one source."""
    if method == reference:
        return None
    try:
        interval, _ = zero_trial_difference(results, method, reference, suite)
    except NotEnoughData:
        return None
    return interval


def _against_cell(results: Results, suite: str, method: str, reference: str) -> str:
    if method == reference:
        return "-"
    interval = against(results, suite, method, reference)
    if interval is None:
        return NO_DATA
    return f"{interval.format(percent=True)} ({ABOVE[judge(interval, 0.0)]})"


def by_role(results: Results) -> list[str]:
    """claims.md's section: every method the results hold on each reading of ``sim``, by its declared
    role (a user's method included), its zero-trial success, and its difference from each baseline
    of ``ZERO_TRIAL_REFERENCES`` the results hold there."""
    lines = [
        *prose("claims_by_role.md"),
    ]
    for suite in suite_roles.sim_readings():
        present = roles.on_suite(results, suite)
        if not present:
            continue
        references = [r for r in ZERO_TRIAL_REFERENCES if r in present]
        lines += [
            "",
            f"`{suite}` ({suite_roles.description(suite)}):",
            "",
            "| "
            + " | ".join(
                ["role", "method", "zero-trial success"] + [f"- {display_name(r)}" for r in references]
            )
            + " |",
            "|---|---|---|" + "---|" * len(references),
        ]
        for role, methods in roles.by_role(present):
            for method in methods:
                cells = [
                    ROLE_WORDS.get(role, role),
                    display_name(method),
                    _zero_trial_cell(results, suite, method),
                ]
                cells += [_against_cell(results, suite, method, r) for r in references]
                lines.append("| " + " | ".join(cells) + " |")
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


def verdict_table(
    columns: list[str], by_claim: list[tuple[Claim, list[tuple[str, Verdict]]]], figure: bool
) -> list[str]:
    """The claims as Markdown rows: the claim, a verdict and statistic per reading, the test (and figure)."""
    header = ["claim", *columns, "test"] + (["figure"] if figure else [])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for claim, verdicts in by_claim:
        shown = [_cell(suite, verdict) for suite, verdict in verdicts]
        cells = [claim.text, *shown, *["-"] * (len(columns) - len(shown)), claim.test]
        cells += [f"[{claim.figure}]({claim.figure})"] if figure else []
        lines.append("| " + " | ".join(cells) + " |")
    return lines
