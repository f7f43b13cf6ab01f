"""One gate for privileged knowledge: only the task oracle, handed to registered privileged methods.

An ordinary method whose policy claims ``privileged = True`` and asks for the true goals gets
none; the registered privileged methods, built the way the runner builds them, get their oracle
and roll the expert out through it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from test_privileged import TINY

import agents
from agents.interface import Agent
from benchmark.runner.sessions import make_agent
from tasks import controllers, suites


class _PeekingPolicy:
    """pi_H aimed at the true goals, if anything hands them over (the old side door)."""

    privileged = True

    def __init__(self) -> None:
        self.goals = None

    def reset(self, task_ids):
        self.goals = None

    def set_true_goals(self, goals):
        self.goals = goals

    def act(self, obs, step):
        if self.goals is None:
            raise RuntimeError("no true goals were handed to this policy")
        return controllers.pi_h(obs, step, self.goals)


@dataclass(frozen=True)
class _PeekerConfig:
    pass


class _Peeker(Agent):
    """An ordinary method that tries every way to the answer an agent has."""

    def __init__(self, config=None, *, seed=0, device="cpu"):
        self.oracle = None

    def attach_oracle(self, oracle):
        self.oracle = oracle

    def train_iteration(self, sampler):
        sampler.rollouts(list(sampler.task_ids)[:1], _PeekingPolicy(), 1)
        return {}

    def adapter(self, task_id, demonstration):
        raise NotImplementedError

    def state_dict(self):
        return {}

    def load_state_dict(self, state):
        pass


@pytest.fixture()
def peeker(monkeypatch):
    monkeypatch.setattr(agents.registry, "_REGISTRY", dict(agents.registry._REGISTRY))
    agents.register("peeker", _Peeker, _PeekerConfig, trains=True)
    return "peeker"


@pytest.fixture(scope="module")
def sim():
    return suites.load("sim", "train", 0), suites.load("sim", "test", 0)


def test_an_ordinary_method_that_claims_privilege_gets_no_goals(peeker, sim):
    train, test = sim
    assert not agents.registry.info(peeker).privileged
    agent = make_agent(peeker, 0, "cpu", {}, None, (train, test))  # as the runner builds it
    assert agent.oracle is None  # the runner hands no oracle to an ordinary method
    with pytest.raises(RuntimeError, match="no true goals were handed"):
        agent.train_iteration(train.sampler(0))
    with pytest.raises(TypeError, match="goals"):
        controllers.ExpertPolicy()  # the expert cannot be built without the truth


def test_a_registered_privileged_method_gets_its_oracle_and_rolls_the_expert_out(sim):
    train, test = sim
    agent = make_agent("oracle", 0, "cpu", TINY, None, (train, test))
    sampler = train.sampler(0)
    sampler.task_ids = list(sampler.task_ids)[:4]
    agent.train_iteration(sampler)
    rows = agent.demo_buffer.rows(0)
    assert len(agent._demo_lengths[0]) == TINY["demos_per_task"] and len(rows) > 0
    # the expert reached the goal: every recorded demonstration of task 0 ended in success
    assert np.all(np.array(agent._demo_lengths[0]) < 50)
