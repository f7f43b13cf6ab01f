"""Intervals whose unit is the trained model: t-intervals over seed scores, paired where models are shared.

Scores are matrices ``(runs, tasks)``: a *run* (row) is one trained model (a seed, its sessions
averaged, ``benchmark.analysis.aggregate``), a *task* a column. One trained model serves every task
of a suite, so the rows are the independent units and the columns are not: a model that is good on
one task tends to be good on all of them. Every interval here therefore treats a row as one draw.

The interval method, and why
----------------------------
A seed is scored by its mean over the suite's tasks (``seed_scores``: the row mean, NaN skipped),
and the interval of a method's aggregate is the **Student t-interval over its seed scores**
(``mean_interval``): mean +- t_{n-1, 0.975} s / sqrt(n). Where two methods share a trained model
(the same recipe and training seed: MRPL, MRPL-NoDemo and MRPL-DemoAim, say), the difference is
taken per seed and the t-interval is that of the differences (**paired**, ``difference_interval``);
otherwise Welch's t-interval of the two methods' seed scores (**unpaired**; their seeds are
different models). The point estimate of a balanced matrix is rliable's ``aggregate_mean``.

Why t and not a bootstrap percentile interval: with n seeds a percentile bootstrap can never reach
beyond the lowest and highest seed score, and the plug-in spread it resamples is s sqrt((n-1)/n),
too small by the factor that t_{n-1} corrects. With 3 seeds the range of 3 normal draws holds their
mean only 75 % of the time, so no percentile bootstrap over 3 seeds can reach 95 %; the t-interval
does, exactly for normal seed scores and closely for a mean over 20 tasks (the central limit
theorem acts within each seed). ``tests/analysis/test_stats.py`` draws synthetic suites (a model
effect of SD 0.12, a task effect of SD 0.2 and noise of SD 0.05 over 20 tasks) and checks that these
intervals cover the true mean on at least 90 % of 1,000 draws at 5 and at 3 models, and that the
stratified percentile bootstrap this module used before (a fresh seed drawn for every task, rliable's
scheme, right only when each task has runs of its own) does not.

Statistics that are not a mean of seed scores (the IQM of the figures' CSVs, P(X > Y)) get a
**t-interval with a seed-bootstrap standard error** (``bootstrap_interval``): whole seeds resampled
with replacement (every task of a seed kept together; the same seeds for every matrix when they are
paired), the standard error the replicates' SD times sqrt(n/(n-1)), and point +- t_{df} SE with df
n-1 (paired, or one matrix) or the smaller n-1 (unpaired). For a mean this is the t-interval above
up to bootstrap noise. The resampling draws from a ``numpy.random.Generator`` seeded with
``BOOTSTRAP_SEED`` afresh for every interval, so an interval does not depend on the order in which
intervals are computed. (rliable's own ``get_interval_estimates`` is not called: in rliable 1.2.0
its bootstrap draws from the global NumPy generator, ignoring the ``random_state`` it is given, and
in this environment it does not import: arch 7.2 fails under pandas 3.) Point estimates of the IQM
and P(X > Y) are ``rliable.metrics``' own, checked in the tests.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import rliable.metrics as rliable_metrics
from scipy import stats as scipy_stats

BOOTSTRAP_SEED = 20230101
"""The published bootstrap seed: every bootstrapped interval in every figure, table and claim uses it."""

REPS = 5000
"""Bootstrap replicates per interval (the standard error they estimate moves by about 1 % between seeds)."""

CONFIDENCE = 0.95

METHOD = "Student t over seed scores"
"""The interval method's name, for captions: paired over shared models, Welch's otherwise."""

Statistic = Callable[..., np.ndarray]
"""Maps arrays of shape ``(reps, runs, tasks)`` (one per method) to shape ``(reps,)``."""


@dataclass(frozen=True)
class Interval:
    """A point estimate with its confidence interval and what it pooled."""

    point: float
    low: float
    high: float
    n_runs: tuple[int, ...]
    """Rows (seeds, trained models) behind each side: one entry, or two for a difference."""
    n_tasks: int
    how: str = "t"
    """``t`` (one method), ``paired t`` (per-seed differences of shared models), ``Welch t`` (two
    methods' own seeds), ``bootstrap t`` (a seed-bootstrap standard error)."""

    def format(self, digits: int = 2, percent: bool = False) -> str:
        scale, unit = (100.0, " %") if percent else (1.0, "")
        d = max(0, digits - 2) if percent else digits
        return f"{self.point * scale:.{d}f}{unit} [{self.low * scale:.{d}f}, {self.high * scale:.{d}f}]"


def seed_scores(scores: np.ndarray) -> np.ndarray:
    """A seed's score: its mean over the tasks (NaN cells skipped; NaN when it has none)."""
    matrix = _as_matrix(scores)
    finite = np.isfinite(matrix)
    count = finite.sum(axis=1)
    total = np.where(finite, matrix, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def t_bounds(values: np.ndarray, confidence: float = CONFIDENCE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and Student t bounds over the last axis of ``values`` (vectorised over the leading axes).

    With one value the bounds are NaN (no spread to estimate); with equal values they are the point.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[-1]
    point = values.mean(axis=-1)
    if n < 2:
        nan = np.full_like(point, np.nan)
        return point, nan, nan
    half = _t_quantile(n - 1, confidence) * values.std(axis=-1, ddof=1) / np.sqrt(n)
    return point, point - half, point + half


def mean_interval(
    scores: np.ndarray, confidence: float = CONFIDENCE, bounds: tuple[float, float] | None = None
) -> Interval:
    """The t-interval of the mean seed score of one ``(runs, tasks)`` matrix (a seed with no finite
    cell is left out). ``bounds``: the metric's range (a success rate's [0, 1]), to clip the interval to."""
    matrix = _as_matrix(scores)
    values = seed_scores(matrix)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return Interval(np.nan, np.nan, np.nan, (0,), matrix.shape[1])
    point, low, high = (float(v) for v in t_bounds(values, confidence))
    return _clipped(Interval(point, low, high, (values.size,), matrix.shape[1], "t"), bounds)


def difference_interval(
    x: np.ndarray,
    y: np.ndarray,
    paired: bool,
    confidence: float = CONFIDENCE,
    bounds: tuple[float, float] | None = None,
) -> Interval:
    """Mean seed score of ``x`` minus that of ``y``, with its t-interval.

    ``paired``: row i of ``x`` and of ``y`` are the same trained model (the caller aligns them), so
    the interval is the t-interval of the per-seed differences; otherwise Welch's t-interval of two
    independent samples of seeds. ``bounds`` clips the interval (a difference of rates: [-1, 1]).
    """
    a, b = seed_scores(x), seed_scores(y)
    tasks = _as_matrix(x).shape[1]
    if paired:
        if a.shape != b.shape:
            raise ValueError(f"paired scores need the same seeds, got {a.shape[0]} and {b.shape[0]} rows")
        d = a - b
        d = d[np.isfinite(d)]
        if d.size == 0:
            return Interval(np.nan, np.nan, np.nan, (0, 0), tasks, "paired t")
        point, low, high = (float(v) for v in t_bounds(d, confidence))
        return _clipped(Interval(point, low, high, (d.size, d.size), tasks, "paired t"), bounds)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size == 0 or b.size == 0:
        return Interval(np.nan, np.nan, np.nan, (a.size, b.size), tasks, "Welch t")
    point = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return Interval(point, np.nan, np.nan, (a.size, b.size), tasks, "Welch t")
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = float(np.sqrt(va + vb))
    if se == 0.0:
        return _clipped(Interval(point, point, point, (a.size, b.size), tasks, "Welch t"), bounds)
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    half = _t_quantile(df, confidence) * se
    return _clipped(Interval(point, point - half, point + half, (a.size, b.size), tasks, "Welch t"), bounds)


def iqm(scores: np.ndarray) -> np.ndarray:
    """Interquartile mean over all runs and tasks (rliable's ``aggregate_iqm``), per replicate.

    The same cut as ``scipy.stats.trim_mean(x, 0.25)`` (drop ``int(n / 4)`` values at each end),
    computed with one sort per replicate, which is several times faster here than trim_mean.
    """
    flat = np.sort(scores.reshape(scores.shape[0], -1), axis=1)
    cut = int(0.25 * flat.shape[1])
    return flat[:, cut : flat.shape[1] - cut].mean(axis=1)


def mean(scores: np.ndarray) -> np.ndarray:
    """Mean over tasks of the per-task mean over runs (rliable's ``aggregate_mean``), per replicate."""
    return scores.mean(axis=1).mean(axis=1)


def nanmean(scores: np.ndarray) -> np.ndarray:
    """Mean over all finite values (insertion steps exist only for successful trials)."""
    flat = scores.reshape(scores.shape[0], -1)
    count = np.isfinite(flat).sum(axis=1)
    total = np.where(np.isfinite(flat), flat, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) averaged over tasks (rliable's definition: the Mann-Whitney U / (n_x n_y), ties 1/2).

    ``x`` is ``(reps, runs_x, tasks)``, ``y`` is ``(reps, runs_y, tasks)``.
    """
    total = np.zeros(x.shape[0])
    for task in range(x.shape[2]):
        a = x[:, :, None, task]
        b = y[:, None, :, task]
        total += (a > b).mean(axis=(1, 2)) + 0.5 * (a == b).mean(axis=(1, 2))
    return total / x.shape[2]


def difference_of(statistic: Statistic) -> Statistic:
    """``statistic(x) - statistic(y)``: e.g. the difference of two methods' IQMs."""

    def difference(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return statistic(x) - statistic(y)

    return difference


def columns_of(statistic: Statistic, columns: Sequence[int]) -> Statistic:
    """``statistic`` on a subset of the tasks (e.g. the 0.6 mm pegs of a pegs14 matrix)."""
    index = np.asarray(columns, dtype=int)

    def restricted(*arrays: np.ndarray) -> np.ndarray:
        return statistic(*(a[:, :, index] for a in arrays))

    return restricted


SCHEMES = ("seeds", "within-tasks")
"""Bootstrap resampling schemes: ``seeds`` (whole rows, the trained model as the unit: the one the
analysis uses) and ``within-tasks`` (a fresh row drawn for every task: rliable's stratified
bootstrap, this module's scheme before; kept so that the coverage test can show why it is wrong here)."""


def bootstrap_interval(
    statistic: Statistic,
    *scores: np.ndarray,
    seed: int = BOOTSTRAP_SEED,
    reps: int = REPS,
    confidence: float = CONFIDENCE,
    paired: bool = False,
    scheme: str = "seeds",
    method: str = "t",
    bounds: tuple[float, float] | None = None,
) -> Interval:
    """Interval of ``statistic(*scores)`` from a bootstrap over seeds.

    Each matrix ``(runs, tasks)`` has its rows resampled whole (``scheme="seeds"``), independently of
    the others unless ``paired`` (then every matrix gets the same rows, which must be the same
    seeds). ``method="t"``: point +- t_{df} SE, SE the replicates' SD times sqrt(n/(n-1)) (the
    module's docstring says why); ``"percentile"``: the replicates' 2.5 % and 97.5 % quantiles. All
    matrices must have the same tasks, in the same column order.
    """
    arrays = [_as_matrix(s) for s in scores]
    if not arrays:
        raise ValueError("bootstrap_interval needs at least one score matrix")
    if scheme not in SCHEMES:
        raise ValueError(f"unknown resampling scheme {scheme!r}: one of {SCHEMES}")
    if method not in ("t", "percentile"):
        raise ValueError(f"unknown interval method {method!r}: 't' or 'percentile'")
    n_tasks = arrays[0].shape[1]
    if any(a.shape[1] != n_tasks for a in arrays):
        raise ValueError(f"score matrices cover different numbers of tasks: {[a.shape for a in arrays]}")
    if paired and any(a.shape[0] != arrays[0].shape[0] for a in arrays):
        raise ValueError(f"paired score matrices need the same seeds: {[a.shape for a in arrays]}")
    rng = np.random.default_rng(seed)
    reference = _RLIABLE.get(statistic)
    point = float(reference(*arrays) if reference else statistic(*(a[None] for a in arrays))[0])
    replicates = np.empty(reps)
    chunk = max(1, 2_000_000 // max(1, max(a.size for a in arrays)))
    for start in range(0, reps, chunk):
        n = min(chunk, reps - start)
        if paired:
            rows = _draw_rows(arrays[0].shape, n, rng, scheme)
            resampled = [_take(a, rows) for a in arrays]
        else:
            resampled = [_take(a, _draw_rows(a.shape, n, rng, scheme)) for a in arrays]
        replicates[start : start + n] = statistic(*resampled)
    finite = replicates[np.isfinite(replicates)]
    runs = tuple(a.shape[0] for a in arrays)
    how = "bootstrap t" if method == "t" else "bootstrap percentile"
    if finite.size == 0 or not np.isfinite(point):
        return Interval(point, np.nan, np.nan, runs, n_tasks, how)
    if method == "percentile":
        alpha = (1.0 - confidence) / 2.0
        low, high = (float(v) for v in np.quantile(finite, [alpha, 1.0 - alpha]))
        return _clipped(Interval(point, low, high, runs, n_tasks, how), bounds)
    n = min(runs)
    if n < 2:
        return Interval(point, np.nan, np.nan, runs, n_tasks, how)
    se = float(finite.std()) * np.sqrt(n / (n - 1))
    half = _t_quantile(n - 1, confidence) * se
    return _clipped(Interval(point, point - half, point + half, runs, n_tasks, how), bounds)


_RLIABLE: dict[Statistic, Callable[..., float]] = {
    mean: rliable_metrics.aggregate_mean,
    iqm: rliable_metrics.aggregate_iqm,
    probability_of_improvement: rliable_metrics.probability_of_improvement,
}
"""Our vectorised statistics whose point estimate rliable.metrics computes directly."""


def _draw_rows(shape: tuple[int, int], n: int, rng: np.random.Generator, scheme: str) -> np.ndarray:
    """Row indices ``(n, runs)`` (whole seeds) or ``(n, runs, tasks)`` (a row drawn per task)."""
    runs, tasks = shape
    if scheme == "seeds":
        return rng.integers(0, runs, size=(n, runs))
    return rng.integers(0, runs, size=(n, runs, tasks))


def _take(scores: np.ndarray, rows: np.ndarray) -> np.ndarray:
    if rows.ndim == 2:
        return scores[rows]  # (n, runs, tasks): every task of a drawn seed kept together
    return scores[rows, np.arange(scores.shape[1])[None, None, :]]


def _resample(scores: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` resamples of whole seeds: ``(n, runs, tasks)``, row i of a resample one drawn seed's row."""
    return _take(scores, _draw_rows(scores.shape, n, rng, "seeds"))


def _t_quantile(df: float, confidence: float) -> float:
    return float(scipy_stats.t.ppf(0.5 + confidence / 2.0, df))


def _clipped(interval: Interval, bounds: tuple[float, float] | None) -> Interval:
    if bounds is None:
        return interval
    lo, hi = bounds
    return Interval(
        interval.point,
        float(np.clip(interval.low, lo, hi)) if np.isfinite(interval.low) else interval.low,
        float(np.clip(interval.high, lo, hi)) if np.isfinite(interval.high) else interval.high,
        interval.n_runs,
        interval.n_tasks,
        interval.how,
    )


def _as_matrix(scores: np.ndarray) -> np.ndarray:
    array = np.asarray(scores, dtype=float)
    if array.ndim != 2 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(
            f"a score matrix must be (runs, tasks) with at least one of each, got shape {array.shape}"
        )
    return array
