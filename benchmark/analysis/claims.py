"""The paper's claims, each with a precise test on the results, a verdict and the statistic behind it.

Verdicts: ``holds`` (the test passes), ``does not hold`` (the data are there and the test fails:
the claim is not supported at 95 % confidence, whether reversed or merely unresolved; the statistic
says which), ``not enough data`` (a method, a suite or enough runs are missing). Comparisons use
rliable's probability of improvement P(X > Y) over tasks with its 95 % stratified-bootstrap CI; a
comparison claim holds when the CI's lower bound exceeds 0.5. Intervals resample runs (seed x
session for adaptation, seeds for meta-training) within each task, so at least ``MIN_RUNS`` runs per
method are needed: with fewer, an interval is (nearly) a point and claims more than the data can.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from agents.registry import PRIVILEGED_MARK
from benchmark.analysis import stats
from benchmark.analysis.aggregate import TRAIN_RUN, Matrix, score_matrix
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import PEGS14, PEGS_06MM, PEGS_2MM, demonstrations_used, display_name
from benchmark.analysis.table import ZERO_TRIAL_MARK

HOLDS, FAILS, NO_DATA = "holds", "does not hold", "not enough data"
MIN_RUNS = 3
"""Fewest runs per method for an interval: with two, a bootstrap sees at most three distinct
resamples per task and reports intervals far narrower than the data justify."""
ALMOST_ALL_PEGS = 12
"""'Almost all' of the 14 pegs, for MRPL's zero-trial claim: at least this many."""


@dataclass(frozen=True)
class Verdict:
    status: str
    statistic: str


@dataclass(frozen=True)
class Claim:
    key: str
    text: str
    test: str
    figure: str
    evaluate: Callable[[Results], Verdict]


class NotEnoughData(Exception):
    """Raised inside a test when a method, suite or run it needs is missing."""


# ---------------------------------------------------------------- score matrices per claim


def _trials(results: Results, suite: str, method: str) -> pd.DataFrame:
    rows = results.trials[(results.trials["suite"] == suite) & (results.trials["method"] == method)]
    if rows.empty:
        raise NotEnoughData(f"no finished {suite} cells of {display_name(method)}")
    return rows


def _checked(matrix: Matrix, what: str) -> Matrix:
    if matrix.values.shape[0] < MIN_RUNS:
        raise NotEnoughData(f"{what}: {matrix.values.shape[0]} run(s), a CI needs at least {MIN_RUNS}")
    return matrix


def at_trial(
    results: Results, suite: str, method: str, which: str, metric: str = "return", task: str = "task"
) -> Matrix:
    """(runs, tasks) of ``metric`` at the zero-trial (``which="first"``), the last trial, or averaged."""
    rows = _trials(results, suite, method)
    if which == "first":
        rows = rows[rows["trial"] == 0]
    elif which == "last":
        rows = rows[rows["trial"] == rows["trial"].max()]
    elif which != "all":
        raise ValueError(f"unknown trial selection {which!r}")
    return _checked(score_matrix(rows, metric, task=task), f"{display_name(method)} on {suite}")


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
    """(seeds, tasks) of the final eval return, or of its mean over [0, horizon] env steps (``"auc"``)."""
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


def poi(x: Matrix, y: Matrix) -> stats.Interval:
    return stats.bootstrap_interval(stats.probability_of_improvement, *_aligned(x, y))


def _poi_text(name_x: str, name_y: str, interval: stats.Interval, what: str) -> str:
    return f"P({name_x} > {name_y}) on {what} = {interval.format()} ({_pool(interval)})"


def _pool(interval: stats.Interval) -> str:
    runs = " and ".join(str(n) for n in interval.n_runs)
    return f"{runs} runs x {interval.n_tasks} tasks"


def _pairs_hold(
    pairs: list[tuple[str, str]], matrices: Callable[[str, str], tuple[Matrix, Matrix]], what: str
) -> Verdict:
    texts, ok = [], True
    for x, y in pairs:
        interval = poi(*matrices(x, y))
        texts.append(_poi_text(display_name(x), display_name(y), interval, what))
        ok &= interval.low > 0.5
    return Verdict(HOLDS if ok else FAILS, "; ".join(texts))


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
        return training_matrix(results, x, "auc", horizon), training_matrix(results, y, "auc", horizon)

    return _pairs_hold(
        [("mrpl", "pearl"), ("mrpl", "maml")], matrices, "mean eval return over the common env-step range"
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
        interval = stats.bootstrap_interval(stats.mean, matrix.values)
        status = HOLDS if interval.low >= ZERO_TRIAL_MARK else FAILS
        return Verdict(
            status,
            f"{display_name(method).removesuffix(PRIVILEGED_MARK)} zero-trial success rate = "
            f"{interval.format(percent=True)} ({_pool(interval)})",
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


def _zero_trial_difference(results: Results, x: str, y: str) -> stats.Interval:
    """Zero-trial success of ``x`` minus ``y`` on sim, with its 95 % CI (independent resampling)."""
    a = at_trial(results, "sim", x, "first", metric="success")
    b = at_trial(results, "sim", y, "first", metric="success")
    return stats.bootstrap_interval(stats.difference_of(stats.mean), *_aligned(a, b))


def _starts_above(x: str, y: str) -> Callable[[Results], Verdict]:
    """``x``'s sim zero-trial success exceeds ``y``'s: the lower CI bound of the difference > 0."""

    def evaluate(results: Results) -> Verdict:
        interval = _zero_trial_difference(results, x, y)
        names = " - ".join(display_name(m).removesuffix(PRIVILEGED_MARK) for m in (x, y))
        return Verdict(
            HOLDS if interval.low > 0 else FAILS,
            f"zero-trial success {names} = {interval.format(percent=True)} ({_pool(interval)})",
        )

    return evaluate


PEG_BASELINES = ("pearl", "maml", "random-search", "he-ng", "he-dg")


def _pegs_curves(results: Results) -> Verdict:
    def matrices(which: str):
        def pair(x: str, y: str):
            return tuple(at_trial(results, "pegs14", m, which, task="label") for m in (x, y))

        return pair

    first = _pairs_hold([("mrpl", b) for b in PEG_BASELINES], matrices("first"), "zero-trial return")
    last = _pairs_hold([("mrpl", b) for b in PEG_BASELINES], matrices("last"), "last-trial return")
    status = HOLDS if first.status == last.status == HOLDS else FAILS
    return Verdict(status, f"{first.statistic}; {last.statistic}")


def _pegs_success(results: Results) -> Verdict:
    x = at_trial(results, "pegs14", "mrpl", "all", metric="success", task="label")
    y = at_trial(results, "pegs14", "pearl", "all", metric="success", task="label")
    interval = stats.bootstrap_interval(stats.difference_of(stats.mean), *_aligned(x, y))
    status = HOLDS if interval.low >= 0.0 else FAILS
    return Verdict(
        status,
        f"success rate MRPL - PEARL, pegs pooled = {interval.format(percent=True)} ({_pool(interval)})",
    )


def _pegs_steps(results: Results) -> Verdict:
    x = at_trial(results, "pegs14", "mrpl", "all", metric="insertion_step", task="label")
    y = at_trial(results, "pegs14", "pearl", "all", metric="insertion_step", task="label")
    interval = stats.bootstrap_interval(stats.difference_of(stats.nanmean), *_aligned(x, y))
    if not np.isfinite(interval.point):
        raise NotEnoughData("no successful insertions to count steps of")
    status = HOLDS if interval.high < 0.0 else FAILS
    return Verdict(
        status,
        f"insertion steps MRPL - PEARL (successful trials, pegs pooled) = {interval.format(1)} "
        f"({_pool(interval)})",
    )


def _pearl_loses_zero_trial(results: Results) -> Verdict:
    matrix = at_trial(results, "pegs14", "pearl", "first", metric="success", task="label")
    fine = [matrix.tasks.index(p) for p in PEGS_06MM if p in matrix.tasks]
    coarse = [matrix.tasks.index(p) for p in PEGS_2MM if p in matrix.tasks]
    if not fine or not coarse:
        raise NotEnoughData("needs PEARL on both 2 mm and 0.6 mm pegs")
    at_fine = stats.bootstrap_interval(stats.columns_of(stats.mean, fine), matrix.values)

    def gap(scores: np.ndarray) -> np.ndarray:
        return stats.columns_of(stats.mean, coarse)(scores) - stats.columns_of(stats.mean, fine)(scores)

    drop = stats.bootstrap_interval(gap, matrix.values)
    status = HOLDS if at_fine.high < ZERO_TRIAL_MARK and drop.low > 0.0 else FAILS
    return Verdict(
        status,
        f"PEARL zero-trial success at 0.6 mm = {at_fine.format(percent=True)}, "
        f"2 mm minus 0.6 mm = {drop.format(percent=True)} ({_pool(at_fine)})",
    )


def _mrpl_zero_trial_pegs(results: Results) -> Verdict:
    rows = _trials(results, "pegs14", "mrpl")
    zero = rows[rows["trial"] == 0].groupby("label")["success"].mean()
    marked = [p for p in zero.index if zero[p] >= ZERO_TRIAL_MARK]
    if len(zero) < len(PEGS14):
        raise NotEnoughData(f"MRPL has results on {len(zero)} of {len(PEGS14)} pegs")
    ok = len(marked) >= ALMOST_ALL_PEGS and "USB" in marked
    failing = [p for p in PEGS14 if p not in marked]
    return Verdict(
        HOLDS if ok else FAILS,
        f"zero-trial rate >= {ZERO_TRIAL_MARK:.0%} on {len(marked)} of "
        f"{len(zero)} pegs (not on: {', '.join(failing) or 'none'})",
    )


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "trains-faster",
        "MRPL meta-trains faster than PEARL and MAML (sim).",
        "lower CI bound of P(MRPL > X) > 0.5 for X in PEARL, MAML, on the mean eval return over the env-step "
        "range both reach (each seed's curve interpolated at 51 points)",
        "fig3.png",
        _trains_faster,
    ),
    Claim(
        "converges-higher",
        "MRPL converges to a higher return than PEARL and MAML (sim).",
        "lower CI bound of P(MRPL > X) > 0.5 for X in PEARL, MAML, on the final eval return",
        "fig3.png",
        _converges_higher,
    ),
    Claim(
        "adapts-better",
        "MRPL adapts better than every baseline with the same amount of data (sim).",
        "lower CI bound of P(MRPL > X) > 0.5 for every baseline X, on the mean return over the "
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
        "lower CI bound of P(with demo > without) > 0.5 on the zero-trial return, for MRPL vs MRPL-NoDemo "
        "and, when present, MRPL-NoResi vs MRPL-NoResi-NoDemo",
        "fig4.png",
        _demo_raises_beginning,
    ),
    Claim(
        "residual-convergence",
        "The residual raises the converged value of adaptation (sim).",
        "lower CI bound of P(residual > none) > 0.5 on the last-trial return, for MRPL vs MRPL-NoResi and, "
        "when present, MRPL-NoDemo vs MRPL-NoResi-NoDemo",
        "fig4.png",
        _residual_raises_convergence,
    ),
    Claim(
        "hand-engineered-poor",
        "Hand-engineered controllers (HE-NG, HE-DG) do poorly (sim).",
        "lower CI bound of P(MRPL > X) > 0.5 for X in HE-NG, HE-DG, on the return averaged over all trials",
        "fig3.png",
        _hand_engineered_poor,
    ),
    Claim(
        "pegs-curves",
        "On the 14 pegs MRPL has higher beginning and converged values than the baselines.",
        "lower CI bound of P(MRPL > X) > 0.5 on both the zero-trial and the last-trial return, for X in "
        "PEARL, MAML, random search, HE-NG, HE-DG (tasks = pegs)",
        "fig7.png",
        _pegs_curves,
    ),
    Claim(
        "pegs-success",
        "On the 14 pegs MRPL's success rate is at least PEARL's.",
        "lower CI bound of mean-over-pegs success rate MRPL - PEARL >= 0",
        "table1.md",
        _pegs_success,
    ),
    Claim(
        "pegs-steps",
        "On the 14 pegs MRPL needs fewer insertion steps than PEARL.",
        "upper CI bound of mean insertion steps (successful trials) MRPL - PEARL < 0",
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
        f"zero-trial success rate >= {ZERO_TRIAL_MARK:.0%} on at least {ALMOST_ALL_PEGS} of 14 pegs, "
        "USB among them (a count, no interval)",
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
)
"""Claims about our privileged extension (not the paper's), reported apart from the paper's."""

SIM_READINGS = ("sim", "sim-tasknoise")
"""Suites that are readings of the paper's simulated suite: every sim claim is checked on each."""


def as_reading(results: Results, suite: str) -> Results:
    """``results`` with the cells of ``suite`` standing in for ``sim`` (each model trained on its own suite),
    so that every claim about ``sim`` can be checked under another reading of the state noise."""
    if suite == "sim":
        return results

    def swap(frame: pd.DataFrame) -> pd.DataFrame:
        if frame.empty or "suite" not in frame:
            return frame
        kept = frame[frame["suite"] != "sim"].copy()
        kept.loc[kept["suite"] == suite, "suite"] = "sim"
        return kept

    return dataclasses.replace(
        results, train=swap(results.train), adapt=swap(results.adapt), trials=swap(results.trials)
    )


def _uses_sim(claim: Claim) -> bool:
    return not claim.key.startswith(("pegs-", "pearl-0.6", "mrpl-zero-trial-pegs"))


def evaluate(results: Results, claims: tuple[Claim, ...] | None = None) -> list[tuple[Claim, Verdict]]:
    """Every claim's verdict; a missing method or run gives 'not enough data' with the reason."""
    out = []
    for claim in CLAIMS if claims is None else claims:
        try:
            verdict = claim.evaluate(results)
        except NotEnoughData as reason:
            verdict = Verdict(NO_DATA, str(reason))
        out.append((claim, verdict))
    return out


def evaluate_readings(results: Results, claims: tuple[Claim, ...]) -> dict[str, list[tuple[Claim, Verdict]]]:
    """The verdicts under each reading of the state noise that the results hold (``sim`` always)."""
    present = set(results.trials["suite"]) if not results.trials.empty else set()
    readings = [s for s in SIM_READINGS if s == "sim" or s in present]
    return {reading: evaluate(as_reading(results, reading), claims) for reading in readings}


METHOD_READINGS: dict[str, str] = {
    "mrpl": "the text's (pi_H on the assumed goal; the demonstration reaches MRPL only through the TEN)",
    "mrpl-demo-aim": "the authors' code's (useDemo: pi_H aimed at the demonstration's goal, as HE-DG)",
}
"""The two readings of the paper's MRPL at adaptation: the method whose rows stand for MRPL in each."""


def as_method_reading(results: Results, method: str) -> Results:
    """``results`` with the rows of ``method`` standing in for MRPL's (train.csv protocol rows and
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
    if NO_DATA in (text.status, code.status):
        return "not enough data under " + " and ".join(
            name for name, v in (("the text's", text), ("the code's", code)) if v.status == NO_DATA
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
    by_method = {m: evaluate_readings(as_method_reading(results, m), claims) for m in METHOD_READINGS}
    noise = list(by_method["mrpl"])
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
            if reading != "sim" and not _uses_sim(claim):
                cells.append("n/a (sim-trained models) | ")
                continue
            verdict = by_method[method][reading][index][1]
            cells.append(f"**{verdict.status}**: {verdict.statistic} | ")
        needs = _needs(by_method["mrpl"]["sim"][index][1], by_method["mrpl-demo-aim"]["sim"][index][1])
        lines.append(f"| {claim.text} | {''.join(cells)}{needs} |")
    return lines


def _brackets(results: Results) -> list[str]:
    """Generated sentences placing the paper's MRPL between the privileged brackets, per reading."""
    from benchmark.analysis import sensitivity

    table = sensitivity.compute(results)
    lines = []
    for suite in SIM_READINGS:
        methods = ("mrpl", "mrpl-demo-aim", "mrpl-nodemo", "he-dg", "mrpl-privileged", "oracle-demo")
        methods += ("oracle",)
        shown = [(m, table.rate(suite, m)) for m in methods]
        shown = [(m, i) for m, i in shown if i is not None]
        if not shown:
            continue
        parts = ", ".join(f"{display_name(m)} {i.format(percent=True)}" for m, i in shown)
        lines.append(f"- `{suite}` ({sensitivity.READINGS[suite]}), zero-trial success: {parts}.")
    return lines


def write(results: Results, out_dir: Path) -> tuple[list[tuple[Claim, Verdict]], Path]:
    """``claims.md``: one line per claim with its verdict, statistic, test and figure."""
    by_reading = evaluate_readings(results, CLAIMS)
    verdicts = by_reading["sim"]
    others = [r for r in by_reading if r != "sim"]
    lines = [
        f"# Claims of the paper, checked on the results (profile `{results.profile}`)",
        "",
        "Generated by `benchmark.analysis` from the results store; do not edit by hand. Intervals: 95 % "
        f"stratified-bootstrap CIs (runs resampled within each task; {stats.REPS} replicates, seed "
        f"{stats.BOOTSTRAP_SEED}); a run is one seed x session for adaptation, one seed for meta-training. "
        "P(X > Y) is rliable's probability of improvement averaged over tasks. `pegs14` is a simulated "
        "version of the paper's real-world pegs.",
        "",
        "Each claim about `sim` is also checked under the other reading of the paper's state noise "
        "(`sim-tasknoise`: the noise fixed per task, as in the authors' code; each model trained on its own "
        "suite) where the results hold it; see [sensitivity.md](sensitivity.md). The `pegs14` claims use the "
        "`sim`-trained models only.",
        "",
        "| claim | verdict | statistic | "
        + "".join(f"verdict on `{r}` | " for r in others)
        + "test | figure |",
        "|---|---|---|" + "---|" * len(others) + "---|---|",
    ]

    def other_cells(index: int, claim: Claim) -> str:
        cells = []
        for reading in others:
            if not _uses_sim(claim):
                cells.append("n/a (sim-trained models) | ")
                continue
            status, statistic = by_reading[reading][index][1].status, by_reading[reading][index][1].statistic
            cells.append(f"**{status}**: {statistic} | ")
        return "".join(cells)

    for index, (claim, verdict) in enumerate(verdicts):
        lines.append(
            f"| {claim.text} | **{verdict.status}** | {verdict.statistic} | {other_cells(index, claim)}"
            f"{claim.test} | [{claim.figure}]({claim.figure}) |"
        )
    extension = evaluate_readings(results, EXTENSION_CLAIMS)
    lines += [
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
        "## Claims about our extension (not the paper's)",
        "",
        "| claim | " + "".join(f"verdict on `{r}` | " for r in extension) + "test |",
        "|---|" + "---|" * len(extension) + "---|",
    ]
    for index, claim in enumerate(EXTENSION_CLAIMS):
        cells = "".join(
            f"**{extension[r][index][1].status}**: {extension[r][index][1].statistic} | " for r in extension
        )
        lines.append(f"| {claim.text} | {cells}{claim.test} |")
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
    return verdicts, path
