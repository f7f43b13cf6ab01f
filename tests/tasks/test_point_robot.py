"""The rebuilt point robot keeps oyster's rules: goals, split, dynamics, clipping, reward, bounds."""

import numpy as np
import pytest

from agents.interface import Sampler
from tasks.controllers import ACTION_LIMIT
from tasks.point_robot import (
    HORIZON,
    MAX_STEP,
    TEST_IDS,
    TRAIN_IDS,
    UNIT,
    PointRobotSampler,
    draw_goals,
    greedy_return,
    oyster_return,
    oyster_states,
)


class ConstantPolicy:
    def __init__(self, action):
        self.action = np.asarray(action, float)

    def reset(self, task_ids):
        self.n = len(task_ids)

    def act(self, obs, step):
        return np.tile(self.action, (len(obs), 1))


class GreedyPolicy:
    """Full speed per axis towards a per-task target (metres, the sampler's frame)."""

    def __init__(self, targets):
        self.targets = targets

    def reset(self, task_ids):
        self.target = np.array([[*self.targets[t], 0.0] for t in task_ids]) * UNIT

    def act(self, obs, step):
        return np.clip(self.target - obs, -ACTION_LIMIT, ACTION_LIMIT)


def test_goals_are_oysters_draw_and_split_80_20():
    legacy = np.random.RandomState(1337)  # oyster: seed 1337, then (x, y) pairs of scalar draws
    expected = np.array([[legacy.uniform(-1.0, 1.0), legacy.uniform(-1.0, 1.0)] for _ in range(100)])
    goals = draw_goals()
    np.testing.assert_array_equal(goals, expected)
    assert goals.shape == (100, 2) and np.all(np.abs(goals) <= 1.0)
    assert (len(TRAIN_IDS), len(TEST_IDS)) == (80, 20)
    assert set(TRAIN_IDS).isdisjoint(TEST_IDS) and set(TRAIN_IDS) | set(TEST_IDS) == set(range(100))
    assert UNIT * MAX_STEP == pytest.approx(ACTION_LIMIT)


def test_dynamics_clipping_and_reward():
    goals = draw_goals()
    sampler = PointRobotSampler(goals, TRAIN_IDS, np.random.default_rng(0))
    assert isinstance(sampler, Sampler)
    # A request of 5x the bound on x, -0.3x on y, 2x on the dead axis.
    traj = sampler.rollouts(
        [3, 7], ConstantPolicy([5 * ACTION_LIMIT, -0.3 * ACTION_LIMIT, 2 * ACTION_LIMIT]), 2
    )
    assert [t.task_id for t in traj] == [3, 3, 7, 7] and sampler.env_steps == 4 * HORIZON
    for t in traj:
        assert len(t) == HORIZON and not t.succeeded
        np.testing.assert_allclose(
            t.actions, np.tile([ACTION_LIMIT, -0.3 * ACTION_LIMIT, ACTION_LIMIT], (HORIZON, 1))
        )
        assert np.all(t.obs[:, 2] == 0) and np.all(t.next_obs[:, 2] == 0)
        np.testing.assert_allclose(t.next_obs[:, :2], t.obs[:, :2] + t.actions[:, :2])
        np.testing.assert_array_equal(t.obs[1:], t.next_obs[:-1])
        states = oyster_states(t)
        assert np.all(np.abs(states[0]) <= 1.0)
        np.testing.assert_allclose(
            np.diff(states, axis=0), np.tile([MAX_STEP, -0.03], (HORIZON, 1)), atol=1e-12
        )
        distance = np.linalg.norm(states[1:] - goals[t.task_id], axis=1)
        np.testing.assert_allclose(t.rewards, -distance * UNIT)
        assert oyster_return(t) == pytest.approx(-distance.sum())
    assert not np.allclose(traj[0].obs[0], traj[1].obs[0])  # a fresh start every episode


def test_sampler_is_seeded_and_resumable():
    goals = draw_goals()
    policy = ConstantPolicy([ACTION_LIMIT, 0.0, 0.0])
    a = PointRobotSampler(goals, TRAIN_IDS, np.random.default_rng(5))
    a.rollouts([0], policy)
    saved = a.state_dict()
    first = a.rollouts([1, 2], policy)
    b = PointRobotSampler(goals, TRAIN_IDS, np.random.default_rng(99))
    b.load_state_dict(saved)
    again = b.rollouts([1, 2], policy)
    for x, y in zip(first, again, strict=True):
        np.testing.assert_array_equal(x.obs, y.obs)
    assert b.env_steps == a.env_steps == 3 * HORIZON
    with pytest.raises(KeyError, match="unknown task ids"):
        a.rollouts([100], policy)
    with pytest.raises(ValueError, match="shape"):
        PointRobotSampler(goals[:, :1], TRAIN_IDS, np.random.default_rng(0))


def test_greedy_return_is_the_optimum_and_centre_the_agnostic_bound():
    # By hand: from the origin to (0.5, 0) the distances are 0.4, 0.3, 0.2, 0.1, then 0.
    assert greedy_return(np.zeros((1, 2)), np.array([[0.5, 0.0]]), np.array([[0.5, 0.0]]))[
        0
    ] == pytest.approx(-1.0)
    rng = np.random.default_rng(1)
    start = rng.uniform(-1, 1, (200, 2))
    goal = rng.uniform(-1, 1, (200, 2))
    aware = greedy_return(start, goal, goal)
    agnostic = greedy_return(start, np.zeros_like(goal), goal)
    assert np.all(aware >= agnostic - 1e-12) and aware.mean() > agnostic.mean() + 2.0
    # No other policy beats the optimum: straight-line (Euclidean) motion and random actions.
    state_line, state_rand = start.copy(), start.copy()
    line, rand = np.zeros(200), np.zeros(200)
    for _ in range(HORIZON):
        d = goal - state_line
        step = d * np.minimum(1.0, MAX_STEP / np.maximum(np.abs(d).max(1, keepdims=True), 1e-12))
        state_line = state_line + np.clip(step, -MAX_STEP, MAX_STEP)
        line -= np.linalg.norm(state_line - goal, axis=1)
        state_rand = state_rand + rng.uniform(-MAX_STEP, MAX_STEP, (200, 2))
        rand -= np.linalg.norm(state_rand - goal, axis=1)
    assert np.all(aware >= line - 1e-9) and np.all(aware >= rand)
    # The sampler, driven by the same greedy policy, reproduces the computed returns.
    goals = draw_goals()
    sampler = PointRobotSampler(goals, TRAIN_IDS, np.random.default_rng(2))
    trajs = sampler.rollouts(list(TEST_IDS), GreedyPolicy({t: goals[t] for t in TEST_IDS}))
    starts = np.array([oyster_states(t)[0] for t in trajs])
    expected = greedy_return(starts, goals[list(TEST_IDS)], goals[list(TEST_IDS)])
    np.testing.assert_allclose([oyster_return(t) for t in trajs], expected, rtol=1e-9)
