"""The interval statistics on constructed score matrices whose answers are known, and their coverage.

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


def test_resampling_keeps_every_task_of_a_seed_together():
    # two seeds whose task scores cancel: every seed scores 0.5, so resampling whole seeds gives a
    # point interval; drawing a seed per task (rliable's stratified scheme) mixes them and spreads out.
    scores = np.array([[0.0, 1.0], [1.0, 0.0]])
    whole = stats.bootstrap_interval(stats.mean, scores, reps=1000)
    assert (whole.low, whole.high) == (0.5, 0.5)
    assert stats.mean_interval(scores).low == stats.mean_interval(scores).high == 0.5
    mixed = stats.bootstrap_interval(
        stats.mean, scores, reps=1000, scheme="within-tasks", method="percentile"
    )
    assert mixed.low < 0.5 < mixed.high
    rows = stats._resample(np.arange(12.0).reshape(3, 4), 50, np.random.default_rng(0))
    assert rows.shape == (50, 3, 4)
    assert np.all(np.diff(rows, axis=2) == 1.0)  # each resampled row is one seed's row, whole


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
    trials = 400
    covered = sum(
        (i := stats.mean_interval(rng.normal(loc=2.0, scale=1.0, size=(30, 2)))).low <= 2.0 <= i.high
        for _ in range(trials)
    )
    assert 0.91 <= covered / trials <= 0.99


def _suites(rng: np.random.Generator, draws: int, models: int, tasks: int = 20):
    """Synthetic suites: score = 0.5 + model effect (SD 0.12) + task effect (SD 0.2) + noise (SD 0.05).

    The truth an interval must cover is the mean over models on the suite's own tasks (the question
    the analysis asks: what would the method score if trained again, on these tasks).
    """
    model = rng.normal(0.0, 0.12, (draws, models, 1))
    task = rng.normal(0.0, 0.2, (draws, 1, tasks))
    scores = 0.5 + model + task + rng.normal(0.0, 0.05, (draws, models, tasks))
    return scores, 0.5 + task.mean(axis=(1, 2))


def _coverage(intervals, truths) -> float:
    return float(np.mean([i.low <= t <= i.high for i, t in zip(intervals, truths, strict=True)]))


@pytest.mark.parametrize("models", [5, 3])
def test_seed_level_intervals_keep_their_coverage_with_few_models(models):
    """Nominal 95 % intervals cover the true mean on >= 90 % of 1,000 synthetic suites at 5 and 3 models;
    the stratified percentile bootstrap of before (a seed drawn anew for every task) does not, and
    neither does a percentile bootstrap over whole seeds (it cannot reach past the extreme seeds).
    Measured (these draws, 1,000 each, 1,000 replicates for the bootstraps), at 5 / 3 models: t over
    seed scores 94.8 % / 94.3 %; seed-bootstrap t 94.4 % / 94.3 %; the stratified percentile bootstrap
    of before 30.7 % / 26.6 %; a percentile bootstrap over whole seeds 82.6 % / 75.1 %."""
    rng = np.random.default_rng(29 + models)
    scores, truths = _suites(rng, 1000, models)
    t = _coverage([stats.mean_interval(s) for s in scores], truths)
    assert t >= 0.90, t
    boot_t = _coverage(
        [stats.bootstrap_interval(stats.mean, s, reps=200, seed=k) for k, s in enumerate(scores[:300])],
        truths[:300],
    )
    assert boot_t >= 0.90, boot_t  # the seed-bootstrap SE with t's quantile: the IQM's interval
    before = _coverage(
        [
            stats.bootstrap_interval(
                stats.mean, s, reps=200, seed=k, scheme="within-tasks", method="percentile"
            )
            for k, s in enumerate(scores)
        ],
        truths,
    )
    assert before < 0.6, before  # about three times too narrow: the seeds' spread averaged away
    percentile = _coverage(
        [
            stats.bootstrap_interval(stats.mean, s, reps=200, seed=k, method="percentile")
            for k, s in enumerate(scores)
        ],
        truths,
    )
    assert percentile < 0.9, percentile


def test_paired_differences_cover_and_are_narrower_when_models_are_shared():
    """Two methods evaluated on the same trained models (a shared model effect): the per-seed difference
    cancels the model effect, so the paired interval covers the true difference and is far narrower
    than Welch's, which treats the two methods' seeds as independent."""
    rng = np.random.default_rng(7)
    covered, widths = 0, []
    for _ in range(500):
        scores, _ = _suites(rng, 1, 3)
        x = scores[0] + 0.05 + rng.normal(0.0, 0.05, scores[0].shape)
        paired = stats.difference_interval(x, scores[0], paired=True)
        welch = stats.difference_interval(x, scores[0], paired=False)
        covered += paired.low <= 0.05 <= paired.high
        widths.append((paired.high - paired.low) / (welch.high - welch.low))
        assert paired.how == "paired t" and welch.how == "Welch t"
    assert covered / 500 >= 0.9
    assert np.median(widths) < 0.5


def test_t_interval_by_hand():
    scores = np.array([[0.38, 0.38], [0.57, 0.57], [0.56, 0.56]])  # MRPL-DemoAim's sim seeds, say
    interval = stats.mean_interval(scores)
    values = np.array([0.38, 0.57, 0.56])
    half = 4.302652729911275 * values.std(ddof=1) / np.sqrt(3)
    assert (interval.point, interval.low, interval.high) == pytest.approx(
        (values.mean(), values.mean() - half, values.mean() + half)
    )
    assert interval.n_runs == (3,) and interval.n_tasks == 2
    clipped = stats.mean_interval(np.array([[0.0], [1.0], [0.9]]), bounds=(0.0, 1.0))
    assert clipped.low == 0.0 and clipped.high == 1.0
    assert np.isnan(stats.mean_interval(np.array([[0.5, 0.7]])).low)  # one seed: no spread to estimate
    # a seed with no finite cell (no successful insertion to count steps of) is left out
    assert stats.mean_interval(np.array([[np.nan], [2.0], [4.0]])).n_runs == (2,)
    with pytest.raises(ValueError, match="same seeds"):
        stats.difference_interval(np.zeros((3, 2)), np.zeros((2, 2)), paired=True)


def test_interval_width_shrinks_with_more_runs():
    rng = np.random.default_rng(4)
    few = stats.mean_interval(rng.normal(size=(5, 3)))
    many = stats.mean_interval(rng.normal(size=(80, 3)))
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
    ours = stats.bootstrap_interval(stats.iqm, scores, scheme="within-tasks", method="percentile")
    spread = ours.high - ours.low
    assert abs(ours.low - theirs["m"][0, 0]) < 0.1 * spread
    assert abs(ours.high - theirs["m"][1, 0]) < 0.1 * spread
    # the reason we resample ourselves: the same random_state with another global state differs
    assert not np.array_equal(theirs_again["m"], theirs_same_state["m"])


def test_the_unit_is_the_seed_not_the_session():
    """5 sessions of each seed agree perfectly, 3 seeds disagree: the interval is the t-interval of the
    3 seed scores, wider than their range. Counted as 15 independent runs, the same numbers would give
    an interval a fraction as wide, claiming more than 3 trained models allow.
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
    interval = stats.mean_interval(matrix.values)
    assert interval.point == pytest.approx(0.5) and interval.n_runs == (3,)
    half = 4.302652729911275 * 0.3 / np.sqrt(3)
    assert (interval.low, interval.high) == pytest.approx((0.5 - half, 0.5 + half))
    as_runs = frame.groupby(["seed", "session"])["success"].mean().to_numpy()[:, None]
    pseudo = stats.mean_interval(as_runs)
    assert pseudo.n_runs == (15,) and (pseudo.high - pseudo.low) < 0.25 * (interval.high - interval.low)
