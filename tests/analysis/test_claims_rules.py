"""The claims' decision rules on constructed score matrices (the statistic, not results)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmark.analysis import budgets, claims, stats
from benchmark.analysis.aggregate import Matrix


def _matrix(values) -> Matrix:
    values = np.asarray(values, dtype=float)
    return Matrix(
        values, [(i,) for i in range(values.shape[0])], list(range(values.shape[1])), values.shape[0]
    )


def test_a_comparison_holds_only_when_the_lower_bound_clears_zero():
    rng = np.random.default_rng(0)
    better, worse = _matrix(rng.normal(1.0, 0.1, (5, 4))), _matrix(rng.normal(0.0, 0.1, (5, 4)))
    verdict = claims.pairs_hold([("mrpl", "pearl")], lambda x, y: (better, worse), "a score")
    assert (
        verdict.status == claims.HOLDS
        and "MRPL - PEARL on a score = 0.975 [0.892, 1.059]" in verdict.statistic
    )
    assert "Welch" in verdict.statistic  # different recipes: different models
    reversed_ = claims.pairs_hold([("mrpl", "pearl")], lambda x, y: (worse, better), "a score")
    assert reversed_.status == claims.REFUTED  # the interval lies below one half: excluded
    noise = _matrix(rng.normal(0.0, 1.0, (5, 4)))
    unresolved = claims.pairs_hold(
        [("mrpl", "pearl")], lambda x, y: (noise, _matrix(noise.values[::-1])), "s"
    )
    assert unresolved.status == claims.INCONCLUSIVE  # equal in distribution: the interval straddles 0


def test_every_pair_must_hold():
    better, worse = _matrix(np.ones((3, 2))), _matrix(np.zeros((3, 2)))
    pairs = {("mrpl", "pearl"): (better, worse), ("mrpl", "maml"): (worse, better)}
    verdict = claims.pairs_hold(list(pairs), lambda x, y: pairs[(x, y)], "s")
    assert verdict.status == claims.REFUTED and verdict.statistic.count("MRPL - ") == 2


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
        claims.checked(_matrix(np.zeros((2, 5))), "x")
    assert claims.checked(_matrix(np.zeros((claims.MIN_SEEDS, 5))), "x").values.shape == (3, 5)


def test_comparisons_use_the_tasks_both_methods_have():
    x = Matrix(np.array([[1.0, 2.0, 3.0]] * 3), [(i,) for i in range(3)], ["a", "b", "c"], 3)
    y = Matrix(np.array([[0.0, 5.0]] * 3), [(i,) for i in range(3)], ["c", "a"], 3)
    left, right = claims.aligned(x, y)
    np.testing.assert_array_equal(left[0], [1.0, 3.0])
    np.testing.assert_array_equal(right[0], [5.0, 0.0])
    with pytest.raises(claims.NotEnoughData):
        claims.aligned(x, Matrix(np.zeros((3, 1)), [(0,), (1,), (2,)], ["z"], 3))


def test_methods_of_one_recipe_are_compared_per_seed():
    """MRPL and MRPL-NoDemo are one trained model per seed: the difference is paired, and a model effect
    shared by both cancels; Welch's interval of the same numbers straddles zero."""
    rng = np.random.default_rng(1)
    model = rng.normal(0.0, 0.3, (3, 1))
    base = model + rng.normal(0.0, 0.01, (3, 5))
    with_demo = _matrix(base + 0.05)
    without = _matrix(base)
    paired = claims.difference(with_demo, without, "mrpl", "mrpl-nodemo")
    assert paired.how == "paired t" and paired.low > 0
    apart = claims.difference(with_demo, without, "mrpl", "pearl")
    assert apart.how == "Welch t" and apart.low < 0 < apart.high


def _claim(key: str) -> claims.Claim:
    return next(c for c in claims.CLAIMS + claims.EXTENSION_CLAIMS if c.key == key)


def test_real_robot_claims_are_judged_in_simulations_words():
    plateau = pd.DataFrame(columns=budgets.VERDICT_COLUMNS)
    held = claims.Verdict(claims.HOLDS, "s", (("pearl", 3),))
    pegs = claims.qualified(held, _claim("pearl-0.6mm"), "pegs14", plateau, 3)
    assert pegs.status == claims.REPRODUCED and pegs.flags == ()
    lost = claims.qualified(claims.Verdict(claims.REFUTED, "s"), _claim("pegs-curves"), "pegs14", plateau, 3)
    assert lost.status == claims.NOT_REPRODUCED
    sim = claims.qualified(held, _claim("zero-trial"), "sim", plateau, 3)
    assert sim.status == claims.HOLDS  # a claim the paper makes in simulation keeps its words


def test_a_verdict_says_what_weakens_it():
    """Fewer seeds than the profile names, and a training run the plateau rule flags (off its plateau,
    ending below its start), are said in the verdict's own line."""
    plateau = pd.DataFrame(
        [["sim-tasknoise", "mrpl", 9, 40, 0.34, 0.54, False, 0.5, True]], columns=budgets.VERDICT_COLUMNS
    )
    verdict = claims.Verdict(claims.INCONCLUSIVE, "MRPL zero-trial", (("mrpl", 2), ("he-dg", 3)))
    out = claims.qualified(verdict, _claim("zero-trial"), "sim-tasknoise", plateau, 3)
    assert "MRPL rests on 2 of the profile's 3 seeds" in out.flags
    assert any("off its plateau on sim-tasknoise" in f for f in out.flags)
    assert any("ends below its start on sim-tasknoise" in f for f in out.flags)
    assert out.statistic.startswith("MRPL zero-trial [**") and "HE-DG" not in out.statistic
    # the pegs' models are trained on sim: its plateau speaks for them, sim-tasknoise's does not
    pegs = claims.qualified(verdict, _claim("pegs-success"), "pegs14", plateau, 3)
    assert not any("plateau" in f for f in pegs.flags)


def test_the_plateau_rule_flags_an_end_below_the_start():
    curve = pd.DataFrame(
        {
            "suite": "sim",
            "recipe": "mrpl",
            "iteration": range(0, 45, 5),
            "env_steps": range(9),
            "eval_success": [0.55, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
            "n": 60,
        }
    )
    row = budgets.verdicts(curve).iloc[0]
    assert row.plateau and row.below_start and row.start == 0.55
    assert any("ends below its start" in f for f in budgets.flags(budgets.verdicts(curve), "sim", "mrpl"))
