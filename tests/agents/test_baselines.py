"""HE-NG, HE-DG and random search behind the agent interface, on the real ``sim`` suite."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import agents
from agents import registry
from agents.baselines import RandomSearchConfig, RandomSearchPolicy
from benchmark.analysis import methods
from tasks import episode, suites
from tasks.controllers import ACTION_LIMIT, pi_h


@pytest.fixture(scope="module")
def suite() -> suites.Suite:
    return suites.load("sim", "test", 0)


def test_he_ng_is_pi_h_on_the_assumed_goal(suite) -> None:
    obs = np.random.default_rng(0).uniform(-0.02, 0.02, (5, 3))
    policy = agents.make("he-ng").adapter(suite.task_ids[0], None).policy()
    policy.reset([suite.task_ids[0]] * 5)
    for step in (0, 2, 3, 30):
        np.testing.assert_array_equal(policy.act(obs, step), pi_h(obs, step))


def test_he_dg_aims_at_where_the_demonstration_ended(suite) -> None:
    task = suite.task_ids[0]
    demo = suite.demonstration(task)
    assert demo.succeeded
    policy = agents.make("he-dg").adapter(task, demo).policy()
    policy.reset([task])
    obs = np.array([[0.001, -0.002, 0.02]])
    np.testing.assert_allclose(policy.act(obs, 10), pi_h(obs, 10, demo.next_obs[-1]))
    with pytest.raises(ValueError, match="demonstration"):
        agents.make("he-dg").adapter(task, None)


def test_true_aim_aims_at_the_true_hole_without_the_grasp_error() -> None:
    pegs = suites.load("pegs14")
    agent = agents.make("true-aim")
    declared = registry.info("true-aim")
    assert declared.privileged and not declared.trains and "[privileged]" in methods.display_name("true-aim")
    with pytest.raises(RuntimeError, match="task oracle"):
        agent.adapter(0, None)
    agent.attach_oracle(pegs.oracle())
    task = pegs.task_ids[12]  # USB
    policy = agent.adapter(task, None).policy()
    policy.reset([task])
    obs = np.array([[0.001, -0.002, 0.02]])
    goal = np.array([-pegs.spec(task).hole_error[0], -pegs.spec(task).hole_error[1], 0.0])
    np.testing.assert_allclose(policy.act(obs, 10), pi_h(obs, 10, goal))
    # where the episode rules put the true inserted position: exactly the aim when the grasp is
    # perfect, off by the grasp error otherwise (which it is not told)
    spec = pegs.spec(task)
    for grasp in (0.0, spec.grasp_error):
        drawn = dataclasses.replace(spec, grasp_error=grasp)
        init = episode.draw_episode(drawn, np.random.default_rng(1))
        true_goal = episode.EpisodeFrame([drawn], [init]).true_goal_state()[0]
        np.testing.assert_allclose(true_goal[:2] - goal[:2], -init.grasp[:2], atol=1e-12)
        assert (grasp == 0.0) == bool(np.allclose(true_goal, goal))


def test_baselines_train_nothing_and_keep_no_state() -> None:
    for name in ("he-ng", "he-dg", "random-search", "true-aim"):
        agent = agents.make(name)
        assert not agent.trains and agent.train_iteration(None) == {} and agent.state_dict() == {}
        with pytest.raises(ValueError, match="no trained state"):
            agent.load_state_dict({"weights": 1})


def test_random_search_tries_points_in_the_square_and_stops_at_ten(suite) -> None:
    sampler = suite.sampler(0, threads=1)
    policy = RandomSearchPolicy(RandomSearchConfig(), np.random.default_rng(0))
    trajectories = sampler.rollouts(suite.task_ids, policy, 2)
    points = policy._points
    assert np.all(np.abs(points) <= 0.0015) and points.shape[1] == 10
    attempts = policy.attempts()
    assert np.all((attempts >= 1) & (attempts <= 10))
    failed = np.array([not t.succeeded for t in trajectories])
    assert np.all(attempts[failed] >= 5)  # a failed episode kept searching
    assert np.any(attempts[~failed] > 1)  # some insertions succeeded only after a retry
    for traj, k in zip(trajectories, attempts, strict=True):
        assert np.abs(traj.actions).max() <= ACTION_LIMIT + 1e-12
        if k > 1:  # it moved between points: horizontal travel beyond the first point
            assert np.ptp(traj.obs[:, :2], axis=0).max() > 1e-4


def test_random_search_is_seeded_per_agent_seed_and_task(suite) -> None:
    task = suite.task_ids[3]

    def run(seed: int) -> np.ndarray:
        adapter = agents.make("random-search", seed=seed).adapter(task, None)
        return suite.sampler(0, threads=1).rollouts([task], adapter.policy(), 1)[0].actions

    np.testing.assert_array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))


def test_random_search_beats_pi_h_on_the_noisy_goal(suite) -> None:
    """Physical sanity: searching around the assumed goal inserts more often than pressing at it."""
    sampler_a, sampler_b = suite.sampler(7, threads=1), suite.sampler(7, threads=1)
    search = agents.make("random-search", seed=0)
    rs = np.mean(
        [sampler_a.rollouts([t], search.adapter(t, None).policy(), 1)[0].succeeded for t in suite.task_ids]
    )
    he_ng = agents.make("he-ng").adapter(0, None).policy()
    ng = np.mean([t.succeeded for t in sampler_b.rollouts(suite.task_ids, he_ng, 1)])
    assert rs > ng
