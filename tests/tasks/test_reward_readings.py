"""The leak gate's reward half: every suite's reward is the one its reading declares, on every path.

On the paper's reading (``estimated``) the reward is -||s||, a function of the observed state, so it
reveals nothing the robot cannot compute; only ``sim-authors`` keeps the authors' exact distance to
the true hole (which leaks the goal). Checked on the batched and serial rollouts (training's and
evaluation's path), the dm_env, the gymnasium env and the suite's demonstrations (the TEN's
context), on a few resets of every suite.
"""

from __future__ import annotations

import numpy as np
import pytest

from tasks import controllers, episode, suites
from tasks.episode import ESTIMATED, TRUE_DISTANCE

ESTIMATED_SUITES = [name for name in suites.names() if suites.info(name).reward == ESTIMATED]


def _first_task(name: str) -> tuple[suites.Suite, int]:
    suite = suites.load(name, "test", 0)
    return suite, suite.task_ids[0]


def _expected(reading: str, next_obs: np.ndarray, true_rel: np.ndarray) -> np.ndarray:
    """What the reading says the rewards are, computed here from the logged states (not the module)."""
    rows = true_rel if reading == TRUE_DISTANCE else next_obs
    return -np.linalg.norm(rows, axis=1)


def test_the_paper_suites_use_the_estimated_reading_and_only_sim_authors_the_leaky_one():
    paper = {"sim", "sim-tasknoise", "pegs14", "pegs14-loosegrasp"}
    assert set(ESTIMATED_SUITES) == paper | {"sim-fixedhorizon"}  # sim under the authors' episode end
    assert [n for n in suites.names() if suites.info(n).reward == TRUE_DISTANCE] == ["sim-authors"]
    for name in suites.names():
        for split in ("train", "test") if suites.info(name).trains else ("test",):
            suite = suites.load(name, split, 0)
            assert suite.reward == suites.info(name).reward
            assert {suite.spec(t).reward for t in suite} == {suite.reward}


@pytest.mark.parametrize("name", suites.names())
@pytest.mark.parametrize("batched", [True, False])
def test_rollout_rewards_follow_the_suite_reading(name, batched):
    suite, task = _first_task(name)
    trajs = suite.sampler(seed=3, batched=batched).rollouts([task, task], controllers.HandEngineeredPolicy())
    for traj in trajs:
        expected = _expected(suite.reward, traj.next_obs, traj.info["true_rel_pos"])
        np.testing.assert_allclose(traj.rewards, expected, rtol=1e-12, atol=1e-15)
        if suite.reward == TRUE_DISTANCE:  # the leak: the reward is not a function of the state
            assert not np.allclose(traj.rewards, -np.linalg.norm(traj.next_obs, axis=1), atol=1e-5)


@pytest.mark.parametrize("name", suites.names())
def test_dm_env_and_gymnasium_rewards_follow_the_suite_reading(name):
    gym_env = pytest.importorskip("tasks.gym_env")
    suite, task = _first_task(name)
    env = suite.env(task, seed=1)
    ts = env.reset()
    policy = controllers.HandEngineeredPolicy()
    policy.reset([task])
    for k in range(6):
        ts = env.step(policy.act(ts.observation["state"][None], k)[0])
        expected = _expected(suite.reward, ts.observation["state"][None], env.last_info["true_rel_pos"][None])
        assert ts.reward == pytest.approx(expected[0], rel=1e-12, abs=1e-15)
        if ts.last():
            break
    gym = gym_env.make(name, "test", task, privileged_info=True)
    scale = gym.unwrapped.scale  # the state and the reward times the scale; info in metres
    obs, _ = gym.reset(seed=4)
    for _ in range(4):
        obs, reward, terminated, truncated, info = gym.step(np.zeros(3))
        expected = _expected(suite.reward, obs[None] / scale, info["true_rel_pos"][None]) * scale
        assert reward == pytest.approx(expected[0], rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", suites.names())
def test_demonstrations_carry_the_reward_of_the_suite_reading(name):
    """The demonstration is the TEN's first context: its rewards must follow the reading too."""
    suite, task = _first_task(name)
    demo = suite.demonstration(task)
    np.testing.assert_allclose(
        demo.rewards,
        _expected(suite.reward, demo.next_obs, demo.info["true_rel_pos"]),
        rtol=1e-12,
        atol=1e-15,
    )


def test_sim_authors_is_sim_with_the_authors_noise_and_reward():
    sim, authors = suites.load("sim", "train", 0), suites.load("sim-authors", "train", 0)
    assert sim.task_ids == authors.task_ids
    for t in sim:
        a, b = sim.spec(t), authors.spec(t)
        assert (a.label, a.peg.name, a.peg.clearance, a.hole_error) == (
            b.label,
            b.peg.name,
            b.peg.clearance,
            b.hole_error,
        )
        assert b.state_noise == 0.0 and b.fixed_noise == (-1e-3, -1e-3, -1e-3)
    init = episode.draw_episode(authors.spec(0), np.random.default_rng(0))
    np.testing.assert_array_equal(init.noise, [-1e-3, -1e-3, -1e-3])  # every reset: the same offset


def test_reward_function_and_unknown_readings():
    state, rel = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 2.0]]), np.array([[1.0, 0.0, 0.0], [0.0, 6.0, 8.0]])
    np.testing.assert_array_equal(episode.reward(np.array([False, True]), state, rel), [-5.0, -10.0])
    with pytest.raises(ValueError, match="unknown reward reading 'exact'"):
        episode.check_reward_reading("exact")
    with pytest.raises(ValueError, match="unknown reward reading"):
        suites.SuiteInfo("x", lambda split, seed: None, trained_on="x", reward="sparse")
