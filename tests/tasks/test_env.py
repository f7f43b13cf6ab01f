"""dm_env semantics, determinism over every registered task, and bad input."""

import unittest

import dm_env
import numpy as np
import pytest
from dm_env import test_utils

from tasks import controllers, suites
from tasks.env import SUCCESS_DEPTH, PegInHoleEnv, TaskSpec
from tasks.episode import FIXED_HORIZON

ALL_TASKS = [("sim", split, t) for split in ("train", "test") for t in suites.load("sim", split).task_ids]
ALL_TASKS += [("pegs14", "test", t) for t in suites.load("pegs14").task_ids]


def _episode(env, steps=None):
    ts = env.reset()
    obs = [ts.observation["state"]]
    k = 0
    while not ts.last() and (steps is None or k < steps):
        ts = env.step(controllers.pi_h(ts.observation["state"], k))
        obs.append(ts.observation["state"])
        k += 1
    return np.array(obs)


@pytest.mark.parametrize("suite,split,task", ALL_TASKS)
def test_same_seed_same_observations_different_seed_differs(suite, split, task):
    s = suites.load(suite, split, seed=3)
    a, b = _episode(s.env(task, seed=1), 4), _episode(s.env(task, seed=1), 4)
    c = _episode(s.env(task, seed=2), 4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("suite,split,task", ALL_TASKS)
def test_specs_validate_and_first_step_is_first(suite, split, task):
    env = suites.load(suite, split).env(task)
    ts = env.reset()
    assert ts.step_type == dm_env.StepType.FIRST and ts.reward is None and ts.discount is None
    for key, spec in env.observation_spec().items():
        spec.validate(ts.observation[key])
    ts = env.step(env.action_spec().generate_value())
    assert ts.step_type == dm_env.StepType.MID and ts.discount == 1.0
    for key, spec in env.observation_spec().items():
        spec.validate(ts.observation[key])


def test_success_ends_the_episode_with_discount_zero_and_timeout_with_one():
    s = suites.load("sim", "test")
    env = s.env(s.task_ids[0])
    ts = env.reset()
    k = 0
    while not ts.last():
        ts = env.step(controllers.pi_h(ts.observation["state"], k, env.expert_goal()))
        k += 1
    assert env.last_info["success"] and ts.discount == 0.0 and env.last_info["insertion_step"] == k
    rel = env.last_info["true_rel_pos"]
    assert rel[2] <= SUCCESS_DEPTH and np.array_equal(rel, env.privileged_info()["true_rel_pos"])
    assert ts.reward == pytest.approx(-np.linalg.norm(ts.observation["state"]))  # sim: the estimated reading
    # The step after LAST starts a new episode.
    assert env.step(np.zeros(3)).step_type == dm_env.StepType.FIRST
    # A policy that stays away runs into the 50-step limit: LAST with discount 1.
    ts = env.reset()
    n = 0
    while not ts.last():
        ts = env.step(np.array([0.0, 0.0, 0.002]))
        n += 1
    assert n == 50 and ts.discount == 1.0 and not env.last_info["success"]


@pytest.mark.parametrize("suite,task", [("sim", 40), ("pegs14", 12)])
def test_observation_holds_no_privileged_quantity(suite, task):
    """The task (true offset, true goal, grasp error) is info, never observed: a flattening wrapper
    must not leak it. The observation is the 3-D state plus the F/T readings."""
    env = suites.load(suite).env(task)
    ts = env.reset()
    assert list(env.observation_spec()) == ["state", "wrench", "peak_force"]
    ts = env.step(np.zeros(3))
    assert set(ts.observation) == {"state", "wrench", "peak_force"}
    priv = env.privileged_info()
    flat = np.concatenate([np.ravel(v) for v in ts.observation.values()])
    # Depth is observable (the state's z is the tip's height over full depth); the horizontal task
    # offset is what must not appear.
    assert not np.isin(priv["true_rel_pos"][:2], flat).any()
    assert not np.isin(priv["true_goal_state"][:2], flat).any()
    # The privileged offset is the state's error: state - true goal == tip - inserted position.
    assert np.allclose(ts.observation["state"] - priv["true_goal_state"], priv["true_rel_pos"], atol=1e-12)
    assert np.array_equal(env.last_info["true_rel_pos"], priv["true_rel_pos"])


def test_privileged_info_needs_a_reset_and_reseed_repeats_the_draws():
    env = suites.load("pegs14").env(3)
    with pytest.raises(RuntimeError, match="reset"):
        env.privileged_info()
    env.reseed(11)
    a = env.reset().observation["state"]
    grasp = env.privileged_info()["grasp_error"]
    env.reset()
    env.reseed(np.random.default_rng(11))
    assert np.array_equal(env.reset().observation["state"], a)
    assert np.array_equal(env.privileged_info()["grasp_error"], grasp) and np.any(grasp != 0)


def test_the_fixed_horizon_episode_end_runs_every_step():
    s = suites.load("sim", "test")
    spec = s.spec(s.task_ids[0])
    env = PegInHoleEnv(TaskSpec(spec.peg, spec.label, spec.hole_error, episode_end=FIXED_HORIZON), 0)
    ts, k = env.reset(), 0
    while not ts.last():
        ts = env.step(controllers.pi_h(ts.observation["state"], k, env.expert_goal()))
        k += 1
    assert k == 50 and ts.discount == 1.0 and env.last_info["insertion_step"] < 50


def test_executed_action_is_clipped_and_bad_actions_are_refused():
    env = suites.load("sim", "test").env(40)
    env.reset()
    env.step(np.array([0.01, -0.01, 0.0]))
    assert np.array_equal(env.last_info["action"], [0.002, -0.002, 0.0])
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0, 0]))


def test_task_spec_rejects_bad_values():
    peg = suites.load("sim", "test").spec(40).peg
    with pytest.raises(ValueError, match="state_noise"):
        TaskSpec(peg, "x", state_noise=-1.0)
    with pytest.raises(ValueError, match="max_steps"):
        TaskSpec(peg, "x", max_steps=0)


class TestDmEnvConformanceSim(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return suites.load("sim", "test").env(41)


class TestDmEnvConformancePegs14(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return suites.load("pegs14").env(13)
