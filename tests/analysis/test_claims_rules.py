"""The claims' decision rules on constructed score matrices (the statistic, not results)."""

from __future__ import annotations

import numpy as np
import pytest

from benchmark.analysis import claims, stats
from benchmark.analysis.aggregate import Matrix


def _matrix(values) -> Matrix:
    values = np.asarray(values, dtype=float)
    return Matrix(
        values, [(i,) for i in range(values.shape[0])], list(range(values.shape[1])), values.shape[0]
    )


def test_a_comparison_holds_only_when_the_lower_bound_clears_one_half():
    rng = np.random.default_rng(0)
    better, worse = _matrix(rng.normal(1.0, 0.1, (5, 4))), _matrix(rng.normal(0.0, 0.1, (5, 4)))
    verdict = claims._pairs_hold([("mrpl", "pearl")], lambda x, y: (better, worse), "a score")
    assert (
        verdict.status == claims.HOLDS
        and "P(MRPL > PEARL) on a score = 1.00 [1.00, 1.00]" in verdict.statistic
    )
    reversed_ = claims._pairs_hold([("mrpl", "pearl")], lambda x, y: (worse, better), "a score")
    assert reversed_.status == claims.REFUTED  # the interval lies below one half: excluded
    noise = _matrix(rng.normal(0.0, 1.0, (5, 4)))
    unresolved = claims._pairs_hold(
        [("mrpl", "pearl")], lambda x, y: (noise, _matrix(noise.values[::-1])), "s"
    )
    assert unresolved.status == claims.INCONCLUSIVE  # equal in distribution: the interval straddles 0.5


def test_every_pair_must_hold():
    better, worse = _matrix(np.ones((3, 2))), _matrix(np.zeros((3, 2)))
    pairs = {("mrpl", "pearl"): (better, worse), ("mrpl", "maml"): (worse, better)}
    verdict = claims._pairs_hold(list(pairs), lambda x, y: pairs[(x, y)], "s")
    assert verdict.status == claims.REFUTED and verdict.statistic.count("P(MRPL >") == 2


def _interval(low: float, high: float) -> stats.Interval:
    return stats.Interval((low + high) / 2, low, high, (3,), 1)


def test_three_verdicts_from_where_the_interval_lies():
    # "the difference > 0": above it holds, below or touching it is refuted, across it inconclusive
    assert claims.judge(_interval(0.01, 0.04), 0.0) == claims.HOLDS
    assert claims.judge(_interval(-0.04, 0.0), 0.0) == claims.REFUTED
    assert claims.judge(_interval(-0.02, 0.04), 0.0) == claims.INCONCLUSIVE
    # ">= 50 %": a lower bound on the mark holds, an upper bound below it refutes
    assert claims.judge(_interval(0.5, 0.6), 0.5, strict=False) == claims.HOLDS
    assert claims.judge(_interval(0.3, 0.5), 0.5, strict=False) == claims.INCONCLUSIVE
    # "< 0": fewer steps
    assert claims.judge(_interval(-3.0, -1.0), 0.0, above=False) == claims.HOLDS
    assert claims.judge(_interval(0.0, 2.0), 0.0, above=False) == claims.REFUTED
    assert claims.judge(_interval(float("nan"), float("nan")), 0.0) == claims.INCONCLUSIVE


def test_a_claim_of_several_parts():
    assert claims.combine([claims.HOLDS, claims.HOLDS]) == claims.HOLDS
    assert claims.combine([claims.HOLDS, claims.INCONCLUSIVE]) == claims.INCONCLUSIVE
    assert claims.combine([claims.INCONCLUSIVE, claims.REFUTED, claims.HOLDS]) == claims.REFUTED


def test_too_few_seeds_is_not_enough_data():
    with pytest.raises(claims.NotEnoughData, match="2 seed"):
        claims._checked(_matrix(np.zeros((2, 5))), "x")
    assert claims._checked(_matrix(np.zeros((claims.MIN_SEEDS, 5))), "x").values.shape == (3, 5)


def test_comparisons_use_the_tasks_both_methods_have():
    x = Matrix(np.array([[1.0, 2.0, 3.0]] * 3), [(i,) for i in range(3)], ["a", "b", "c"], 3)
    y = Matrix(np.array([[0.0, 5.0]] * 3), [(i,) for i in range(3)], ["c", "a"], 3)
    left, right = claims._aligned(x, y)
    np.testing.assert_array_equal(left[0], [1.0, 3.0])
    np.testing.assert_array_equal(right[0], [5.0, 0.0])
    with pytest.raises(claims.NotEnoughData):
        claims._aligned(x, Matrix(np.zeros((3, 1)), [(0,), (1,), (2,)], ["z"], 3))
