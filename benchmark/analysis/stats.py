"""Aggregates with 95 % stratified-bootstrap confidence intervals, always from a fixed bootstrap seed.

Scores are matrices ``(runs, tasks)``: a *run* (row) is one independent unit, a *task* is a
stratum. The analysis fills the rows with trained models, one seed each, its sessions averaged
(``benchmark.analysis.aggregate``): sessions of one seed share the model, so counting them as runs
would make intervals claim more than the number of models trained allows. The bootstrap resamples
rows with replacement within each task (rliable's stratified bootstrap over runs,
``task_bootstrap=False``), so the interval says how much the aggregate would move if the methods
were trained again with other seeds and evaluated on the same tasks. Several matrices (two
methods) are resampled independently of each other: their seeds are different models.

Why not call ``rliable.library.get_interval_estimates``: in rliable 1.2.0 its
``StratifiedBootstrap.update_indices`` draws the resampling indices with ``np.random.choice``, the
*global* NumPy generator, and ignores the ``random_state`` it is given (which only reaches arch's
parent class), so its intervals depend on whatever else touched the global RNG before. (In this
project's environment it does not even import: arch 7.2 fails under pandas 3, and arch 8 no longer
accepts the ``random_state`` keyword rliable passes.) The same resampling scheme is implemented
here, driven by a ``numpy.random.Generator`` seeded with ``BOOTSTRAP_SEED`` afresh for every
interval (so an interval does not depend on the order in which intervals are computed). Point
estimates come from ``rliable.metrics`` itself (``aggregate_iqm``, ``aggregate_mean``,
``probability_of_improvement``, which need no arch); the bootstrap replicates use the same
definitions vectorised over replicates, checked against rliable's in ``tests/analysis/test_stats.py``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import rliable.metrics as rliable_metrics

BOOTSTRAP_SEED = 20230101
"""The published bootstrap seed: every interval in every figure, table and claim uses it."""

REPS = 5000
"""Bootstrap replicates per interval (rliable defaults to 50 000; 5000 keep the figures under a
minute and move a 95 % percentile bound by well under 1 % of the spread)."""

CONFIDENCE = 0.95

Statistic = Callable[..., np.ndarray]
"""Maps arrays of shape ``(reps, runs, tasks)`` (one per method) to shape ``(reps,)``."""


@dataclass(frozen=True)
class Interval:
    """A point estimate with its bootstrap confidence interval and what it pooled."""

    point: float
    low: float
    high: float
    n_runs: tuple[int, ...]
    """Rows resampled per matrix: in the analysis, the seeds (trained models) of each method."""
    n_tasks: int

    def format(self, digits: int = 2, percent: bool = False) -> str:
        scale, unit = (100.0, " %") if percent else (1.0, "")
        d = max(0, digits - 2) if percent else digits
        return f"{self.point * scale:.{d}f}{unit} [{self.low * scale:.{d}f}, {self.high * scale:.{d}f}]"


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
    """``statistic(x) - statistic(y)``: e.g. the difference of two methods' means."""

    def difference(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return statistic(x) - statistic(y)

    return difference


def columns_of(statistic: Statistic, columns: Sequence[int]) -> Statistic:
    """``statistic`` on a subset of the tasks (e.g. the 0.6 mm pegs of a pegs14 matrix)."""
    index = np.asarray(columns, dtype=int)

    def restricted(*arrays: np.ndarray) -> np.ndarray:
        return statistic(*(a[:, :, index] for a in arrays))

    return restricted


def bootstrap_interval(
    statistic: Statistic,
    *scores: np.ndarray,
    seed: int = BOOTSTRAP_SEED,
    reps: int = REPS,
    confidence: float = CONFIDENCE,
) -> Interval:
    """Percentile stratified-bootstrap interval of ``statistic(*scores)``.

    Each score matrix ``(runs, tasks)`` is resampled independently (rliable's
    ``StratifiedIndependentBootstrap`` when there are several), runs within each task column. All
    matrices must have the same tasks, in the same column order.
    """
    arrays = [_as_matrix(s) for s in scores]
    if not arrays:
        raise ValueError("bootstrap_interval needs at least one score matrix")
    n_tasks = arrays[0].shape[1]
    if any(a.shape[1] != n_tasks for a in arrays):
        raise ValueError(f"score matrices cover different numbers of tasks: {[a.shape for a in arrays]}")
    rng = np.random.default_rng(seed)
    reference = _RLIABLE.get(statistic)
    point = float(reference(*arrays) if reference else statistic(*(a[None] for a in arrays))[0])
    replicates = np.empty(reps)
    chunk = max(1, 2_000_000 // max(1, max(a.size for a in arrays)))
    for start in range(0, reps, chunk):
        n = min(chunk, reps - start)
        resampled = [_resample(a, n, rng) for a in arrays]
        replicates[start : start + n] = statistic(*resampled)
    alpha = (1.0 - confidence) / 2.0
    finite = replicates[np.isfinite(replicates)]
    if finite.size == 0:
        low = high = float("nan")
    else:
        low, high = (float(v) for v in np.quantile(finite, [alpha, 1.0 - alpha]))
    return Interval(point, low, high, tuple(a.shape[0] for a in arrays), n_tasks)


_RLIABLE: dict[Statistic, Callable[..., float]] = {
    mean: rliable_metrics.aggregate_mean,
    iqm: rliable_metrics.aggregate_iqm,
    probability_of_improvement: rliable_metrics.probability_of_improvement,
}
"""Our vectorised statistics whose point estimate rliable.metrics computes directly."""


def _resample(scores: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    runs, tasks = scores.shape
    rows = rng.integers(0, runs, size=(n, runs, tasks))
    return scores[rows, np.arange(tasks)[None, None, :]]


def _as_matrix(scores: np.ndarray) -> np.ndarray:
    array = np.asarray(scores, dtype=float)
    if array.ndim != 2 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(
            f"a score matrix must be (runs, tasks) with at least one of each, got shape {array.shape}"
        )
    return array
