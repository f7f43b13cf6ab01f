"""Suites: registry, splits, labels, demonstrations, controller success rates, bad input."""

import numpy as np
import pytest

from tasks import controllers, pegs, suites
from tasks import env as tasks_env

PEGS14 = [
    "S-2",
    "S-0.6",
    "R-2",
    "R-0.6",
    "SC-2",
    "SC-0.6",
    "T-2",
    "T-0.6",
    "H-2",
    "H-0.6",
    "G-2",
    "G-0.6",
    "USB",
    "RJ45",
]


def test_pegs14_has_one_task_per_peg_in_table_order():
    s = suites.load("pegs14", "test", seed=0)
    assert s.task_ids == list(range(14))
    assert [s.label(t) for t in s.task_ids] == PEGS14


def test_pegs14_grasp_error_lies_within_the_boards_clearance():
    tight, loose = suites.load("pegs14", seed=3), suites.load("pegs14-loosegrasp", seed=3)
    assert suites.info("pegs14-loosegrasp").trained_on == suites.info("pegs14").trained_on == "sim"
    for t in tight:
        spec, other = tight.spec(t), loose.spec(t)
        assert spec.hole_error == other.hole_error and spec.label == other.label  # the same tasks
        gap = spec.peg.clearance / 2
        assert spec.grasp_error == pytest.approx(gap)
        # the yaw at which a corner at the half-width takes up the per-side gap
        assert spec.grasp_yaw * suites.half_width(spec.peg) == pytest.approx(gap)
        assert (other.grasp_error, other.grasp_yaw) == pytest.approx((1e-3, np.deg2rad(1.0)))
        for seed in range(20):  # every draw of a reset stays inside the bounds
            init = tasks_env.draw_episode(spec, np.random.default_rng(seed))
            assert np.all(np.abs(init.grasp[:2]) <= gap) and abs(init.grasp[2]) <= spec.grasp_yaw
    usb = tight.spec(PEGS14.index("USB"))
    assert usb.grasp_error == pytest.approx(0.2e-3) and suites.half_width(usb.peg) == pytest.approx(6e-3)


def test_sim_splits_are_disjoint_draws_of_the_paper_distribution():
    train, test = suites.load("sim", "train", 5), suites.load("sim", "test", 5)
    assert len(train.task_ids) == 40 and len(test.task_ids) == 20
    assert not set(train.task_ids) & set(test.task_ids)
    labels = {train.label(t) for t in train.task_ids} | {test.label(t) for t in test.task_ids}
    assert labels == {"sim-circle", "sim-square"}
    for s in (train, test):
        for t in s.task_ids:
            spec = s.spec(t)
            assert 1e-3 - 1e-12 <= spec.peg.clearance <= 2e-3 + 1e-12  # 17 mm hole, 15-16 mm peg
            assert np.all(np.abs(spec.hole_error) <= 2e-3)
    assert suites.load("sim", "train", 6).spec(0).hole_error != train.spec(0).hole_error


def test_suite_len_and_iteration_are_over_its_task_ids():
    train, test, p14 = suites.load("sim", "train"), suites.load("sim", "test"), suites.load("pegs14")
    assert (len(train), len(test), len(p14)) == (40, 20, 14)
    assert list(test) == test.task_ids == list(range(40, 60))
    assert [p14.label(t) for t in p14] == PEGS14
    assert list(iter(train)) == list(iter(train))  # a fresh iterator each time


def test_demonstration_is_the_same_every_call_and_succeeds():
    s = suites.load("sim", "test", 2)
    a = s.demonstration(45)
    b = suites.load("sim", "test", 2).demonstration(45)
    assert np.array_equal(a.obs, b.obs) and np.array_equal(a.actions, b.actions)
    assert a.succeeded and a.success[-1] and not a.success[:-1].any()


def test_bad_names_and_splits_are_clear_errors():
    with pytest.raises(KeyError, match="unknown suite 'nope'"):
        suites.load("nope")
    with pytest.raises(KeyError, match="only split 'test'"):
        suites.load("pegs14", "train")
    with pytest.raises(KeyError, match="splits 'train' and 'test'"):
        suites.load("sim", "val")
    with pytest.raises(KeyError, match="no task 99"):
        suites.load("pegs14").env(99)
    with pytest.raises(KeyError, match="unknown peg 'Q-1'"):
        pegs.peg("Q-1")
    with pytest.raises(ValueError, match="seed"):
        suites.load("sim", "test", seed="x")


def _rates(suite, task_ids, policy_for, episodes, seed=0):
    """Success rate per task; ``policy_for(t)`` is a policy, or None for the oracle's expert."""
    sampler, oracle = suite.sampler(seed), suite.oracle()

    def rollouts(t):
        policy = policy_for(t)
        if policy is None:
            return oracle.expert_rollouts(sampler, [t], episodes)
        return sampler.rollouts([t], policy, episodes)

    return {t: np.mean([tr.succeeded for tr in rollouts(t)]) for t in task_ids}


def _report(suite, episodes, he_episodes):
    expert = _rates(suite, suite.task_ids, lambda t: None, episodes)
    ng = _rates(suite, suite.task_ids, lambda t: controllers.HandEngineeredPolicy(), he_episodes)
    dg = _rates(
        suite,
        suite.task_ids,
        lambda t: controllers.HandEngineeredPolicy({t: suite.demonstration(t).next_obs[-1]}),
        he_episodes,
    )
    for t in suite.task_ids:
        print(f"{suite.label(t):>10} expert {expert[t]:.2f}  HE-NG {ng[t]:.2f}  HE-DG {dg[t]:.2f}")
    return expert, ng, dg


@pytest.mark.parametrize(
    "episodes,he_episodes",
    [pytest.param(20, 4, id="fast"), pytest.param(100, 40, id="full", marks=pytest.mark.slow)],
)
def test_expert_solves_every_peg_and_hand_engineered_controllers_are_poor(episodes, he_episodes):
    s = suites.load("pegs14")
    expert, ng, dg = _report(s, episodes, he_episodes)
    # Within the board's clearance the grasp yaw can reach the gap itself, where even the expert jams
    # now and then: measured 0.92 on G-0.6 (100 episodes), 0.98-1.00 elsewhere.
    assert np.mean(list(expert.values())) >= 0.95 and min(expert.values()) >= 0.9, expert
    tight = [t for t in s.task_ids if s.label(t).endswith("-0.6") or s.label(t) in ("USB", "RJ45")]
    # Aimed at the noisy assumed goal, pi_H is poor on the small clearances. Aimed at where the
    # demonstration ended (HE-DG), it is poor only when the grasp error exceeds the clearance
    # (pegs14-loosegrasp: 6-15 % per peg in the shipped reference logs); within the clearance (pegs14) the
    # demonstration's goal stays informative (measured 0.62 with 4 episodes per peg).
    assert np.mean([ng[t] for t in tight]) < 0.5
    loose = suites.load("pegs14-loosegrasp")
    dg_loose = _rates(
        loose,
        tight,
        lambda t: controllers.HandEngineeredPolicy({t: loose.demonstration(t).next_obs[-1]}),
        he_episodes,
    )
    assert np.mean([dg_loose[t] for t in tight]) < 0.5 < np.mean([dg[t] for t in tight]), dg_loose


@pytest.mark.parametrize(
    "episodes", [pytest.param(2, id="fast"), pytest.param(10, id="full", marks=pytest.mark.slow)]
)
def test_expert_solves_the_sim_suite(episodes):
    s = suites.load("sim", "test")
    sampler = s.sampler(0)
    trajs = s.oracle().expert_rollouts(sampler, s.task_ids, episodes)
    assert np.mean([t.succeeded for t in trajs]) >= 0.95
    he = sampler.rollouts(s.task_ids, controllers.HandEngineeredPolicy(), episodes)
    print("sim HE-NG success", np.mean([t.succeeded for t in he]))
    assert np.mean([t.succeeded for t in he]) < 0.6
