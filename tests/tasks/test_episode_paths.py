"""One episode path: the dm_env and the batched rollouts (training's path) step the same numbers.

A reset is stepped once through ``suite.env(...)`` and once through the sampler or
``run_episodes`` with the same actions; every array of the episode must agree bit for bit.
"""

import copy
import dataclasses

import numpy as np
import pytest

from tasks import controllers, executor, suites
from tasks.env import PegInHoleEnv
from tasks.episode import EpisodeFrame
from tasks.rollout import run_episodes


class _Jittered:
    """pi_H plus a fixed sequence of large perturbations (clipped actions, wall contacts, lifts).

    With ``goal`` (1, 3) it aims at that goal (the true one, which the test reads from the env).
    """

    def __init__(self, seed: int, goal=None, scale: float = 4e-3) -> None:
        self.kicks = np.random.default_rng(seed).uniform(-scale, scale, size=(60, 3))
        self.goal = goal

    def reset(self, task_ids):
        pass

    def act(self, obs, step):
        return controllers.pi_h(obs, step, self.goal) + self.kicks[step] * (step % 3 == 1)


def _expert(spec, init):
    """The expert aimed at the true goal of the reset ``init`` of ``spec``."""
    return controllers.ExpertPolicy(EpisodeFrame([spec], [init]).true_goal_state())


def _env_episode(env: PegInHoleEnv, make_policy) -> dict:
    """One episode of the env; ``make_policy(env)`` builds the policy after the reset."""
    ts = env.reset()
    policy = make_policy(env)
    policy.reset([0])
    obs, act, rew, suc, rel, wrench, peak = [ts.observation["state"]], [], [], [], [], [], []
    k = guards = 0
    while not ts.last():
        ts = env.step(policy.act(ts.observation["state"][None], k)[0])
        obs.append(ts.observation["state"])
        act.append(env.last_info["action"])
        rew.append(ts.reward)
        suc.append(env.last_info["success"])
        rel.append(env.last_info["true_rel_pos"])
        wrench.append(ts.observation["wrench"])
        peak.append(ts.observation["peak_force"])
        guards += env.last_info["guard"]
        k += 1
    obs = np.array(obs)
    return dict(
        obs=obs[:-1],
        next_obs=obs[1:],
        actions=np.array(act),
        rewards=np.array(rew),
        success=np.array(suc),
        true_rel_pos=np.array(rel),
        wrench=np.array(wrench),
        peak_force=np.array(peak),
        guards=guards,
    )


def _assert_same(env_ep: dict, traj) -> None:
    assert len(traj) == len(env_ep["rewards"]) > 0
    for key in ("obs", "next_obs", "actions", "rewards", "success"):
        a, b = env_ep[key], getattr(traj, key)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), key
    for key in ("true_rel_pos", "wrench", "peak_force"):
        assert env_ep[key].tobytes() == traj.info[key].tobytes(), key


CASES = [("sim", "test", 40), ("sim", "train", 7), ("pegs14", "test", 4), ("pegs14", "test", 12)]


@pytest.mark.parametrize("name,split,task", CASES)
@pytest.mark.parametrize("privileged", [False, True], ids=["assumed-goal", "true-goal"])
def test_env_and_batched_sampler_give_identical_episodes(name, split, task, privileged):
    suite = suites.load(name, split, seed=1)
    sampler = suite.sampler(3, batched=True, threads=2)
    env = suite.env(task)
    env.reseed(copy.deepcopy(sampler.rng))  # the env's next reset draws what the sampler's next row draws
    goals = []  # the true goal of the env's reset, which is the sampler's next reset too

    def jittered(env):
        goals.append(env.expert_goal()[None] if privileged else None)
        return _Jittered(task, goals[0])

    env_ep = _env_episode(env, jittered)
    traj = sampler.rollouts([task], _Jittered(task, goals[0]), 1)[0]
    _assert_same(env_ep, traj)
    assert traj.succeeded == env.last_info["success"]
    # The jitter reaches the clip and pushes into walls (Algorithm 3's force guard fires).
    assert np.any(np.abs(traj.actions) == controllers.ACTION_LIMIT) and env_ep["guards"] > 0


@pytest.mark.parametrize("name,task", [("sim", 41), ("pegs14", 7)])
def test_env_and_expert_demonstration_path_agree(name, task):
    """The expert as ``Suite.demonstration`` runs it (serial ``run_episodes``) and as the env runs it."""
    suite = suites.load(name, "test")
    env = suite.env(task, seed=2)
    env_ep = _env_episode(env, lambda env: controllers.ExpertPolicy(env.expert_goal()[None]))
    spec, init = suite.spec(task), env.task.init
    traj = run_episodes([task], [spec], [init], _expert(spec, init), batched=False)[0]
    _assert_same(env_ep, traj)
    assert traj.succeeded and env.last_info["insertion_step"] == traj.insertion_step == len(traj)


@pytest.mark.parametrize("name,task", [("sim", 41), ("pegs14", 7)])
def test_env_and_the_oracles_expert_rollouts_agree(name, task):
    """The expert as privileged training rolls it out (``TaskOracle.expert_rollouts``, batched)."""
    suite = suites.load(name, "test")
    sampler = suite.sampler(6, batched=True, threads=2)
    env = suite.env(task)
    env.reseed(copy.deepcopy(sampler.rng))
    env_ep = _env_episode(env, lambda env: controllers.ExpertPolicy(env.expert_goal()[None]))
    _assert_same(env_ep, suite.oracle().expert_rollouts(sampler, [task], 1)[0])


@pytest.mark.parametrize("name,task", [("sim", 41), ("pegs14", 6)])  # T-2: T-0.6's grasp yaw may jam
def test_env_and_serial_run_episodes_agree_without_termination_at_success(name, task):
    """The time-limit rule too: with ``terminate_on_success`` off both paths run all 50 steps."""
    spec = dataclasses.replace(suites.load(name, "test").spec(task), terminate_on_success=False)
    env = PegInHoleEnv(spec, 5)
    env_ep = _env_episode(env, lambda env: _Jittered(1, env.expert_goal()[None], scale=1e-3))
    goal = EpisodeFrame([spec], [env.task.init]).true_goal_state()
    traj = run_episodes([task], [spec], [env.task.init], _Jittered(1, goal, scale=1e-3), batched=False)[0]
    _assert_same(env_ep, traj)
    assert len(traj) == spec.max_steps and traj.succeeded
    assert env.last_info["insertion_step"] == traj.insertion_step < spec.max_steps


def test_a_recording_stepper_sees_every_substep_of_the_env():
    """The executor reaches physics only through the Stepper interface: a subclass that counts
    ``step`` calls sees all the substeps Algorithm 3 reports."""

    class Counting(executor.SerialStepper):
        substeps = 0

        def step(self, ids, nstep):
            Counting.substeps += nstep * len(ids)
            super().step(ids, nstep)

    env = suites.load("sim", "test").env(42)
    env._stepper = Counting([env.physics.model.ptr], [env.physics.data.ptr])
    assert isinstance(env._stepper, executor.SeparateSims)
    ts, total, k = env.reset(), 0, 0
    while not ts.last():
        ts = env.step(controllers.pi_h(ts.observation["state"], k))
        total += env.last_info["substeps"]
        k += 1
    assert Counting.substeps == total > 0
