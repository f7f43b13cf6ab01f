"""MRPL-DemoGoal (agents/demogoal.py): not privileged, z read from demonstrations only.

The gate: built as the runner builds it, the method gets no task oracle, trains and adapts with every
door to one raising, reads nothing of a trajectory but its states, actions and rewards (stripping
``info`` changes nothing), and at adaptation its z is what the demonstration reveals
(``tasks.controllers.demonstration_goal``). The sampler's demonstrations are the expert's episodes,
the same as the oracle's ``expert_rollouts``, without the goal.
"""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest
import torch

import agents
from agents.demogoal import DemoGoalConfig, DemoGoalVariant, NotPrivilegedError, revealed_latent
from agents.privileged import LATENT_UNIT
from agents.replay import COLUMNS
from benchmark.analysis import methods
from benchmark.runner.sessions import make_agent
from tasks import controllers, suites
from tasks.suites import Suite, TaskOracle
from tasks.trajectory import Trajectory

TINY = {
    "policy_hidden": (32, 32),
    "critic_hidden": (32, 32),
    "encoder_hidden": (32,),
    "meta_batch": 4,
    "batch_size": 16,
    "context_batch_size": 16,
    "num_initial_steps": 50,
    "num_tasks_sample": 2,
    "num_steps_prior": 50,
    "num_extra_rl_steps_posterior": 50,
    "num_train_steps_per_itr": 3,
    "demos_per_task": 3,
    "own_context_rows": 8,
    "amp_bf16": False,
}


@pytest.fixture(scope="module")
def sim():
    return suites.load("sim", "train", 0), suites.load("sim", "test", 0)


def _sampler(suite, seed=0, tasks=4):
    sampler = suite.sampler(seed, threads=1)
    sampler.task_ids = list(sampler.task_ids)[:tasks]
    return sampler


@pytest.fixture()
def no_oracle(monkeypatch):
    """Every door to privileged task knowledge raises: the suite's oracle and each of its readings."""

    def refuse(*args, **kwargs):
        raise AssertionError("the task oracle was consulted")

    monkeypatch.setattr(Suite, "oracle", refuse)
    for name in ("goal_offset", "reset_uncertainty", "expert_rollouts", "merged"):
        monkeypatch.setattr(TaskOracle, name, refuse)


def _stripped(trajectory: Trajectory) -> Trajectory:
    """The trajectory without its analysis info (true relative position, wrench, peak force)."""
    return dataclasses.replace(trajectory, info={})


class _StrippingSampler:
    """A sampler whose rollouts and demonstrations carry states, actions and rewards only."""

    def __init__(self, sampler):
        self._sampler = sampler
        self.task_ids = sampler.task_ids

    @property
    def env_steps(self):
        return self._sampler.env_steps

    def rollouts(self, task_ids, policy, episodes=1):
        return [_stripped(t) for t in self._sampler.rollouts(task_ids, policy, episodes)]

    def demonstrations(self, task_ids, episodes=1):
        return [_stripped(t) for t in self._sampler.demonstrations(task_ids, episodes)]

    def state_dict(self):
        return self._sampler.state_dict()

    def load_state_dict(self, state):
        self._sampler.load_state_dict(state)


def _flat(state, prefix=""):
    """A nested state dict as {path: tensor or value}."""
    out = {}
    items = state.items() if isinstance(state, dict) else enumerate(state)
    for key, value in items:
        path = f"{prefix}/{key}"
        if isinstance(value, dict | list | tuple):
            out.update(_flat(value, path))
        else:
            out[path] = value
    return out


def _equal_states(a, b) -> bool:
    fa, fb = _flat(a), _flat(b)
    if fa.keys() != fb.keys():
        return False
    for key in fa:
        x, y = fa[key], fb[key]
        if isinstance(x, torch.Tensor):
            if not torch.equal(x, y):
                return False
        elif isinstance(x, np.ndarray):
            if not np.array_equal(x, y):
                return False
        elif x != y:
            return False
    return True


def test_registration_is_not_privileged_with_a_recipe_of_its_own():
    for name in ("mrpl-demogoal", "mrpl-demogoal-ten"):
        info = agents.registry.info(name)
        assert not info.privileged and "[privileged]" not in methods.display_name(name)
        assert info.recipe == "mrpl-demogoal" and info.uses_demonstration and info.trains
    assert agents.registry.info("mrpl-demogoal").builtin
    recipes = {agents.recipe_of(n) for n in agents.names() if n not in ("mrpl-demogoal", "mrpl-demogoal-ten")}
    assert "mrpl-demogoal" not in recipes


def test_config_and_variant_refuse_what_would_make_it_privileged():
    with pytest.raises(ValueError, match="blur must be None"):
        DemoGoalConfig(blur=0.001)
    with pytest.raises(ValueError, match="adaptation"):
        DemoGoalVariant(adaptation="truth")
    agent = agents.make("mrpl-demogoal", **TINY)
    with pytest.raises(NotPrivilegedError, match="not privileged and takes no task oracle"):
        agent.attach_oracle(object())
    with pytest.raises(NotPrivilegedError, match="reads z from demonstrations"):
        agent.true_latents([0])


def test_sampler_demonstrations_are_the_experts_episodes_and_only_trajectories(sim):
    train = sim[0]
    ids = train.task_ids[:3]
    mine, theirs = _sampler(train, 5), _sampler(train, 5)
    demos = mine.demonstrations(ids, 2)
    expert = train.oracle().expert_rollouts(theirs, ids, 2)
    assert [d.task_id for d in demos] == [t for t in ids for _ in range(2)]  # task-major
    assert all(isinstance(d, Trajectory) for d in demos)
    for a, b in zip(demos, expert, strict=True):
        for field in ("obs", "actions", "rewards", "next_obs", "success"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert mine.env_steps == theirs.env_steps == sum(len(d) for d in demos)
    assert all(d.succeeded for d in demos)  # accurate goals: the expert inserts
    # fresh resets: two demonstrations of one task end apart (their state noise differs) ...
    ends = [controllers.demonstration_goal(d)[:2] for d in demos[:2]]
    assert np.abs(ends[0] - ends[1]).max() > 1e-4
    # ... and each ends where the goal lies up to that reset's noise (1 mm) and the settling
    for d in demos:
        offset = train.oracle().goal_offset(d.task_id)
        assert np.abs(controllers.demonstration_goal(d)[:2] + offset).max() < 1.0e-3 + 3e-4


def test_built_as_the_runner_builds_it_it_gets_no_oracle_and_trains_without_one(sim, no_oracle):
    train, test = sim
    agent = make_agent("mrpl-demogoal", 0, "cpu", TINY, None, (train, test))  # the runner's door
    assert agent._oracle is None
    stats = agent.train_iteration(_sampler(train))
    assert np.isfinite(stats["encoder_nll"]) and stats["env_steps"] > 0
    for task in train.task_ids[:4]:
        assert len(agent._demo_lengths[task]) == TINY["demos_per_task"]
        pool = agent._demo_latents[task]
        # what each recorded demonstration revealed: minus where it ended, in mm (float32 rows)
        lengths = agent._demo_lengths[task]
        ends = [agent._demo_rows(task, k)[-1, COLUMNS["next_obs"]][:2] for k in range(len(lengths))]
        np.testing.assert_allclose(pool, -np.array(ends) * LATENT_UNIT, atol=1e-3)
        # the z told in training is always one of them
        told = torch.stack([agent._blurred_latents([task])[0] for _ in range(30)]).numpy()
        assert all(np.abs(pool - z).max(axis=1).min() < 1e-4 for z in told)
    # at adaptation z is the test demonstration's end state, however the demonstration is dressed
    task = test.task_ids[0]
    demo = _stripped(test.demonstration(task))
    adapter = agent.adapter(task, demo)
    expected = torch.tensor(-controllers.demonstration_goal(demo)[:2] * LATENT_UNIT, dtype=torch.float32)
    assert torch.equal(adapter.latent(), expected)
    assert np.allclose(revealed_latent(demo), expected.numpy(), atol=1e-4)
    trial = test.sampler(3, threads=1).rollouts([task], adapter.policy(), 1)[0]
    adapter.observe(trial)
    assert torch.equal(adapter.latent(), expected)  # every trial keeps the demonstration's z


def test_the_z_it_trains_on_is_measured_not_told(sim):
    """The training z differs from the true offset by the demonstrations' own reset noise: within
    1 mm + settling of it, and not equal to it (the oracle is read here by the test only)."""
    train = sim[0]
    agent = agents.make("mrpl-demogoal", seed=2, **TINY)
    agent.train_iteration(_sampler(train, 2))
    errors = np.concatenate(
        [agent._demo_latents[t] - train.oracle().goal_offset(t) * LATENT_UNIT for t in train.task_ids[:4]]
    )
    assert np.abs(errors).max() < 1.3 and np.abs(errors).mean() > 0.1


def test_training_reads_no_trajectory_info(sim):
    """Trained on rollouts and demonstrations stripped of ``info``, the agent ends bit-identical."""
    train = sim[0]
    plain, bare = agents.make("mrpl-demogoal", seed=3, **TINY), agents.make("mrpl-demogoal", seed=3, **TINY)
    plain.train_iteration(_sampler(train, 3))
    bare.train_iteration(_StrippingSampler(_sampler(train, 3)))
    assert _equal_states(plain.state_dict(), bare.state_dict())


def test_the_ten_variant_reads_the_encoder_not_the_end_state(sim):
    train, test = sim
    trained = agents.make("mrpl-demogoal", seed=4, **TINY)
    trained.train_iteration(_sampler(train, 4))
    ten = agents.make("mrpl-demogoal-ten", seed=4, **TINY)
    ten.load_state_dict(trained.state_dict())
    task = test.task_ids[0]
    demo = test.demonstration(task)
    adapter = ten.adapter(task, demo)
    assert torch.equal(adapter.latent(), adapter.posterior_mean())
    assert not torch.allclose(adapter.latent(), torch.as_tensor(revealed_latent(demo)).float(), atol=1e-3)


def test_a_sampler_without_demonstrations_is_refused_in_one_line(sim):
    class Bare:
        def __init__(self, sampler):
            self.task_ids, self.env_steps, self._s = sampler.task_ids, 0, sampler

        def rollouts(self, task_ids, policy, episodes=1):
            return self._s.rollouts(task_ids, policy, episodes)

    agent = agents.make("mrpl-demogoal", **TINY)
    with pytest.raises(TypeError, match="needs a sampler that records demonstrations"):
        agent.train_iteration(Bare(_sampler(sim[0])))


def _roundtrip(state):
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


def test_resume_is_bit_identical(sim):
    train = sim[0]
    whole, sampler = agents.make("mrpl-demogoal", seed=1, **TINY), _sampler(train, 1)
    for _ in range(2):
        whole.train_iteration(sampler)
    first, s1 = agents.make("mrpl-demogoal", seed=1, **TINY), _sampler(train, 1)
    first.train_iteration(s1)
    second, s2 = agents.make("mrpl-demogoal", seed=1, **TINY), _sampler(train, 1)
    second.load_state_dict(_roundtrip(first.state_dict()))
    s2.load_state_dict(_roundtrip(s1.state_dict()))
    second.train_iteration(s2)
    assert _equal_states(whole.state_dict(), second.state_dict())
    assert sampler.env_steps == s2.env_steps


def test_adaptation_noise_scale_widens_only_the_adaptation_noise(sim):
    """The scale is checked, reaches the adaptation trials' policy, and multiplies only the noise:
    scale 1 acts as MRPL's sampling does, bit for bit, and deterministic actions ignore it."""
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="adaptation_noise_scale must be a finite number above 0"):
            DemoGoalConfig(adaptation_noise_scale=bad)
    train, test = sim
    task = test.task_ids[0]
    demo = test.demonstration(task)
    obs = np.tile(demo.obs[:1], (4, 1))
    base = agents.make("mrpl-demogoal", seed=2, **TINY)
    actions = {}
    for scale in (1.0, 2.0):
        agent = agents.make("mrpl-demogoal", seed=2, adaptation_noise_scale=scale, **TINY)
        agent.load_state_dict(base.state_dict())
        assert agent.adaptation_noise_scale() == scale
        policy = agent.adapter(task, demo).policy()
        policy.reset([task] * len(obs))
        actions[scale] = policy.act(obs, 0)
    plain = base.adapter(task, demo).policy()
    plain.reset([task] * len(obs))
    assert np.array_equal(plain.act(obs, 0), actions[1.0])
    assert not np.allclose(actions[1.0], actions[2.0])
    for scale in (1.0, 3.0):
        agent = agents.make(
            "mrpl-demogoal", seed=2, adaptation_noise_scale=scale, deterministic_adaptation=True, **TINY
        )
        agent.load_state_dict(base.state_dict())
        policy = agent.adapter(task, demo).policy()
        policy.reset([task] * len(obs))
        actions[("det", scale)] = policy.act(obs, 0)
    assert np.array_equal(actions[("det", 1.0)], actions[("det", 3.0)])
