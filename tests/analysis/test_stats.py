"""The bootstrap statistics on constructed score matrices whose answers are known.

The legacy global-RNG calls (NPY002) are deliberate: they show that our intervals ignore the global
state, and they are the only way to make rliable's own bootstrap repeatable for the comparison.
"""

# ruff: noqa: NPY002

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import rliable.metrics as rl_metrics

from benchmark.analysis import stats
from benchmark.analysis.aggregate import score_matrix


def test_constant_scores_give_a_point_interval():
    scores = np.full((4, 3), 0.7)
    for statistic in (stats.mean, stats.iqm):
        interval = stats.bootstrap_interval(statistic, scores, reps=500)
        assert interval.point == pytest.approx(0.7)
        assert interval.low == pytest.approx(0.7) and interval.high == pytest.approx(0.7)
        assert interval.n_runs == (4,) and interval.n_tasks == 3


def test_point_estimates_are_rliables_definitions():
    rng = np.random.default_rng(1)
    scores = rng.normal(size=(7, 5))
    other = rng.normal(size=(6, 5)) + 0.3
    assert stats.mean(scores[None])[0] == pytest.approx(rl_metrics.aggregate_mean(scores))
    assert stats.iqm(scores[None])[0] == pytest.approx(rl_metrics.aggregate_iqm(scores))
    ties = np.round(scores, 0), np.round(other, 0)  # ties must count one half, as Mann-Whitney's U does
    for x, y in ((scores, other), ties):
        ours = stats.probability_of_improvement(x[None], y[None])[0]
        assert ours == pytest.approx(rl_metrics.probability_of_improvement(x, y))


def test_iqm_cuts_like_rliable_for_every_size():
    rng = np.random.default_rng(6)
    for runs in range(1, 6):
        for tasks in range(1, 5):
            scores = rng.exponential(size=(runs, tasks))
            assert stats.iqm(scores[None])[0] == pytest.approx(rl_metrics.aggregate_iqm(scores)), (
                runs,
                tasks,
            )


def test_probability_of_improvement_known_values():
    low = np.zeros((3, 4))
    high = np.ones((5, 4))
    assert stats.bootstrap_interval(stats.probability_of_improvement, high, low, reps=200).low == 1.0
    assert stats.bootstrap_interval(stats.probability_of_improvement, low, high, reps=200).high == 0.0
    same = stats.bootstrap_interval(stats.probability_of_improvement, low, low.copy(), reps=200)
    assert (same.point, same.low, same.high) == (0.5, 0.5, 0.5)


def test_resampling_is_stratified_by_task():
    # one run per task: resampling within a task cannot change anything, so the interval is a point;
    # a bootstrap that mixed tasks would draw 0s and 1s in other proportions and spread out.
    scores = np.array([[0.0, 1.0]])
    interval = stats.bootstrap_interval(stats.mean, scores, reps=1000)
    assert (interval.low, interval.high) == (0.5, 0.5)
    two_runs = np.array([[0.0, 1.0], [0.0, 1.0]])
    assert stats.bootstrap_interval(stats.mean, two_runs, reps=1000).high == 0.5


def test_fixed_seed_and_no_global_rng():
    rng = np.random.default_rng(2)
    scores = rng.normal(size=(6, 4))
    state = np.random.get_state()
    first = stats.bootstrap_interval(stats.iqm, scores, reps=800)
    np.random.seed(123)  # whatever the global RNG holds must not matter
    second = stats.bootstrap_interval(stats.iqm, scores, reps=800)
    np.random.set_state(state)
    assert first == second
    other_seed = stats.bootstrap_interval(stats.iqm, scores, reps=800, seed=stats.BOOTSTRAP_SEED + 1)
    assert (other_seed.low, other_seed.high) != (first.low, first.high)
    assert first.low < first.point < first.high


def test_mean_interval_covers_the_true_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(3)
    covered = 0
    trials = 200
    for _ in range(trials):
        scores = rng.normal(loc=2.0, scale=1.0, size=(30, 2))
        interval = stats.bootstrap_interval(stats.mean, scores, reps=400, seed=int(rng.integers(1 << 31)))
        covered += interval.low <= 2.0 <= interval.high
    # percentile bootstrap with 30 runs per task under-covers slightly: expect about 0.93-0.95
    assert 0.88 <= covered / trials <= 0.99


def test_interval_width_shrinks_with_more_runs():
    rng = np.random.default_rng(4)
    few = stats.bootstrap_interval(stats.mean, rng.normal(size=(5, 3)), reps=1000)
    many = stats.bootstrap_interval(stats.mean, rng.normal(size=(80, 3)), reps=1000)
    assert many.high - many.low < 0.5 * (few.high - few.low)


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="different numbers of tasks"):
        stats.bootstrap_interval(stats.probability_of_improvement, np.zeros((2, 3)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="score matrix"):
        stats.bootstrap_interval(stats.mean, np.zeros((0, 3)))


def test_column_subsets_and_differences():
    scores = np.array([[1.0, 3.0, 10.0], [1.0, 3.0, 10.0]])
    first_two = stats.bootstrap_interval(stats.columns_of(stats.mean, [0, 1]), scores, reps=100)
    assert first_two.point == 2.0
    diff = stats.bootstrap_interval(stats.difference_of(stats.mean), scores, scores - 1.0, reps=100)
    assert (diff.point, diff.low, diff.high) == pytest.approx((1.0, 1.0, 1.0))


def test_nanmean_ignores_missing_insertion_steps():
    scores = np.array([[10.0, np.nan], [20.0, 30.0]])
    assert stats.nanmean(scores[None])[0] == 20.0


def test_agrees_with_rliables_own_bootstrap():
    """Our intervals match rliable's get_interval_estimates up to bootstrap noise.

    rliable draws its resampling indices from the global NumPy RNG (see stats' docstring), so the
    only way to make its call repeatable is to seed that global state; the test saves and restores it.
    """
    try:
        import rliable.library as library
    except Exception as error:  # noqa: BLE001 - arch 7.2 fails to import under pandas 3
        pytest.skip(f"rliable.library does not import here ({type(error).__name__}: {error})")
    rng = np.random.default_rng(5)
    scores = rng.gamma(2.0, size=(10, 6))
    state = np.random.get_state()
    try:
        np.random.seed(0)
        try:
            library.get_interval_estimates({"m": scores[:2, :2]}, rl_metrics.aggregate_mean, reps=10)
        except TypeError as error:  # arch 8 dropped the random_state keyword rliable passes
            pytest.skip(f"rliable.library is incompatible with the installed arch ({error})")
        _, theirs = library.get_interval_estimates(
            {"m": scores}, lambda x: np.array([rl_metrics.aggregate_iqm(x)]), reps=5000
        )
        np.random.seed(1)
        _, theirs_again = library.get_interval_estimates(
            {"m": scores},
            lambda x: np.array([rl_metrics.aggregate_iqm(x)]),
            reps=5000,
            random_state=np.random.RandomState(7),
        )
        np.random.seed(2)
        _, theirs_same_state = library.get_interval_estimates(
            {"m": scores},
            lambda x: np.array([rl_metrics.aggregate_iqm(x)]),
            reps=5000,
            random_state=np.random.RandomState(7),
        )
    finally:
        np.random.set_state(state)
    ours = stats.bootstrap_interval(stats.iqm, scores)
    spread = ours.high - ours.low
    assert abs(ours.low - theirs["m"][0, 0]) < 0.1 * spread
    assert abs(ours.high - theirs["m"][1, 0]) < 0.1 * spread
    # the reason we resample ourselves: the same random_state with another global state differs
    assert not np.array_equal(theirs_again["m"], theirs_same_state["m"])


def test_the_unit_is_the_seed_not_the_session():
    """5 sessions of each seed agree perfectly, 3 seeds disagree: the interval spans the seeds' spread.

    A resample of 3 seeds is all one seed with probability 1/27 > 2.5 %, so the 95 % interval reaches
    the lowest and the highest seed. Counted as 15 independent runs, the same numbers would give an
    interval less than half as wide, claiming more than 3 trained models allow.
    """
    by_seed = {0: 0.2, 1: 0.5, 2: 0.8}
    frame = pd.DataFrame(
        [
            {"seed": seed, "session": session, "task": 0, "trial": trial, "success": value}
            for seed, value in by_seed.items()
            for session in range(5)
            for trial in range(2)
        ]
    )
    matrix = score_matrix(frame, "success")
    assert matrix.values.shape == (3, 1) and matrix.n_seeds == 3 and matrix.n_sessions == 5
    interval = stats.bootstrap_interval(stats.mean, matrix.values)
    assert interval.point == pytest.approx(0.5) and interval.n_runs == (3,)
    assert (interval.low, interval.high) == pytest.approx((0.2, 0.8))
    as_runs = frame.groupby(["seed", "session"])["success"].mean().to_numpy()[:, None]
    pseudo = stats.bootstrap_interval(stats.mean, as_runs)
    assert pseudo.n_runs == (15,) and (pseudo.high - pseudo.low) < 0.5 * (interval.high - interval.low)
