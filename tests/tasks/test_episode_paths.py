"""One episode path: the dm_env and the batched rollouts (training's path) step the same numbers.

A reset is stepped once through ``suite.env(...)`` (or the task API's gymnasium env, ``tasks.meta_api``)
and once through the sampler or ``run_episodes`` with the same actions; every array of the episode
must agree bit for bit.
"""

import copy
import dataclasses

import numpy as np
import pytest

from tasks import controllers, executor, suites
from tasks.env import PegInHoleEnv
from tasks.episode import FIXED_HORIZON, EpisodeFrame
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
    """The time-limit rule too: under the ``fixed-horizon`` episode end both paths run all 50 steps."""
    spec = dataclasses.replace(suites.load(name, "test").spec(task), episode_end=FIXED_HORIZON)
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


def _in_env_units(policy, obs_env: np.ndarray, step: int, scale: float) -> np.ndarray:
    """``policy`` (of metres) acting in a gymnasium env's units: on ``obs_env``, times ``scale``."""
    return policy.act(obs_env / scale, step) * scale


class _AsTheGymEnvPassesIt:
    """``policy`` in env units as a rollout of metres calls it: the state times ``scale`` in, the
    action divided by ``scale`` out, the very operations of the gymnasium env, so the dm_env under
    it and the rollout receive the same displacement bits."""

    def __init__(self, policy, scale: float) -> None:
        self.policy, self.scale = policy, scale

    def reset(self, task_ids):
        self.policy.reset(task_ids)

    def act(self, obs, step):
        return _in_env_units(self.policy, obs * self.scale, step, self.scale) / self.scale


def _gym_episode(env, obs, policy) -> dict:
    """One episode of a gymnasium env just reset to ``obs``, under ``policy`` (of metres) in env units."""
    policy.reset([0])
    obs_, act, rew, suc, rel, wrench, peak = [obs], [], [], [], [], [], []
    k, done = 0, False
    while not done:
        action = _in_env_units(policy, obs[None], k, env.scale)[0]
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        obs_.append(obs)
        act.append(info["action"])
        rew.append(reward)
        suc.append(info["success"])
        rel.append(info["true_rel_pos"])
        wrench.append(info["wrench"])
        peak.append(info["peak_force"])
        k += 1
    obs_ = np.array(obs_)
    return dict(
        obs=obs_[:-1],
        next_obs=obs_[1:],
        actions=np.array(act),
        rewards=np.array(rew),
        success=np.array(suc),
        true_rel_pos=np.array(rel),
        wrench=np.array(wrench),
        peak_force=np.array(peak),
    )


def _task_set_env(name: str, split: str, task: int, scale: float, suite_seed: int):
    """The task API's env (``tasks.meta_api``, privileged info on) after ``set_task(task)``."""
    from tasks.meta_api import MetaBenchmark

    bench = MetaBenchmark(name, suite_seed=suite_seed, scale=scale, privileged_info=True)
    env = bench.make_env(split)
    env.set_task(bench.task(split, task))
    return env


SCALES = [1.0, 100.0]
TASK_API_CASES = [("sim", "train", 7), ("pegs14", "train", 3), ("pegs14", "test", 12)]


@pytest.mark.parametrize("scale", SCALES, ids=["metres", "centimetres"])
@pytest.mark.parametrize("name,split,task", TASK_API_CASES)
def test_task_api_env_and_batched_sampler_give_identical_episodes(name, split, task, scale):
    """The Meta-World-style env (``tasks.meta_api``) after ``set_task`` steps the rollouts' episode:
    in metres bit for bit, in another scale bit for bit once the rollout's arrays are scaled.
    (``pegs14``'s train tasks are those of ``sim``, the suite its models train on.)"""
    pytest.importorskip("gymnasium")
    from tasks.gym_env import scaled_trajectory

    source = suites.info(name).trained_on if split == "train" else name
    sampler = suites.load(source, split, seed=1).sampler(3, batched=True, threads=2)
    env = _task_set_env(name, split, task, scale, suite_seed=1)
    env.np_random = copy.deepcopy(sampler.rng)  # the env's reset draws what the sampler's next row draws
    obs, _ = env.reset()
    goal = env.dm_env.expert_goal()[None]
    env_ep = _gym_episode(env, obs, _Jittered(task, goal))
    traj = sampler.rollouts([task], _AsTheGymEnvPassesIt(_Jittered(task, goal), scale), 1)[0]
    scaled = scaled_trajectory(traj, scale)
    for key in ("obs", "next_obs", "rewards", "success"):
        assert env_ep[key].tobytes() == getattr(scaled, key).tobytes(), key
    assert env_ep["actions"].tobytes() == traj.actions.tobytes()  # info["action"]: the executed u' (m)
    for key in ("true_rel_pos", "wrench", "peak_force"):
        assert env_ep[key].tobytes() == traj.info[key].tobytes(), key
    assert np.any(np.abs(traj.actions) == controllers.ACTION_LIMIT)


@pytest.mark.parametrize("scale", SCALES, ids=["metres", "centimetres"])
def test_task_api_env_and_its_demonstrations_path_agree(scale):
    """The expert through the task API's env and through the demonstrations' path (serial
    ``run_episodes``); and the task's demonstration is the suite's, scaled."""
    pytest.importorskip("gymnasium")
    from tasks.gym_env import scaled_trajectory
    from tasks.meta_api import MetaBenchmark

    env = _task_set_env("sim", "test", 41, scale, suite_seed=0)
    obs, _ = env.reset(seed=2)
    env_ep = _gym_episode(env, obs, controllers.ExpertPolicy(env.dm_env.expert_goal()[None]))
    spec, init = suites.load("sim", "test").spec(41), env.dm_env.task.init
    traj = run_episodes([41], [spec], [init], _AsTheGymEnvPassesIt(_expert(spec, init), scale), False)[0]
    scaled = scaled_trajectory(traj, scale)
    for key in ("obs", "next_obs", "rewards", "success"):
        assert env_ep[key].tobytes() == getattr(scaled, key).tobytes(), key
    assert traj.succeeded
    demo = MetaBenchmark("sim", scale=scale).task("test", 41).demonstration
    raw = suites.load("sim", "test").demonstration(41)
    assert demo.obs.tobytes() == scaled_trajectory(raw, scale).obs.tobytes() and demo.succeeded
