"""RolloutSampler: the Sampler interface, batched == serial bit for bit, resumable RNG."""

import numpy as np
import pytest

from agents.interface import Sampler
from tasks import controllers, suites


def _same(a, b):
    return all(
        np.array_equal(x.obs, y.obs)
        and np.array_equal(x.actions, y.actions)
        and np.array_equal(x.rewards, y.rewards)
        and np.array_equal(x.info["wrench"], y.info["wrench"])
        and x.task_id == y.task_id
        for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("name", ["sim", "pegs14"])
def test_batched_stepping_is_bit_identical_to_serial(name):
    s = suites.load(name, "test")
    tasks = s.task_ids[:6]
    serial = s.sampler(4, batched=False).rollouts(tasks, controllers.HandEngineeredPolicy(), 2)
    batched = s.sampler(4, batched=True, threads=2).rollouts(tasks, controllers.HandEngineeredPolicy(), 2)
    assert _same(serial, batched)


def test_batched_rollouts_group_pegs_whose_models_differ_only_in_bvh_size():
    """S-2 (task 0) and USB (task 12) agree on every size but ``nbvh``: one Batch would refuse them."""
    s = suites.load("pegs14", "test")
    serial = s.sampler(1, batched=False).rollouts([0, 12], controllers.HandEngineeredPolicy(), 1)
    batched = s.sampler(1, batched=True).rollouts([0, 12], controllers.HandEngineeredPolicy(), 1)
    assert _same(serial, batched)


def test_sampler_interface_task_major_order_and_env_steps():
    s = suites.load("sim", "train")
    sampler = s.sampler(0)
    assert isinstance(sampler, Sampler)
    trajs = s.oracle().expert_rollouts(sampler, [3, 1], 3)
    assert [t.task_id for t in trajs] == [3, 3, 3, 1, 1, 1]
    assert sampler.env_steps == sum(len(t) for t in trajs)
    for t in trajs:
        assert t.success[-1] and t.info["peak_force"].shape == (len(t),)
        assert t.info["true_rel_pos"].shape == (len(t), 3) and t.info["wrench"].shape == (len(t), 6)
        assert np.all(np.abs(t.actions) <= controllers.ACTION_LIMIT)
        assert np.array_equal(t.obs[1:], t.next_obs[:-1])


def test_the_oracle_draws_the_expert_rows_as_the_sampler_draws_any_rows():
    """``expert_rollouts`` takes the same resets and counts the same env steps as ``rollouts``; a
    task the oracle does not know fails before any draw."""
    s = suites.load("sim", "train")
    a, b = s.sampler(5), s.sampler(5)
    expert = s.oracle().expert_rollouts(a, [2, 6], 2)
    he = b.rollouts([2, 6], controllers.HandEngineeredPolicy(), 2)
    assert [t.obs[0].tobytes() for t in expert] == [t.obs[0].tobytes() for t in he]
    assert a.env_steps == sum(len(t) for t in expert) and a.rng.random() == b.rng.random()
    state = a.state_dict()
    with pytest.raises(KeyError, match="knows no task 2"):
        suites.load("sim", "test").oracle().expert_rollouts(a, [2], 1)
    assert a.state_dict() == state


def test_state_dict_resumes_bit_identically():
    s = suites.load("sim", "train")
    a = s.sampler(7)
    a.rollouts([0, 1], controllers.HandEngineeredPolicy(), 1)
    state = a.state_dict()
    first = a.rollouts([0, 1], controllers.HandEngineeredPolicy(), 1)
    b = s.sampler(99)
    b.load_state_dict(state)
    assert _same(first, b.rollouts([0, 1], controllers.HandEngineeredPolicy(), 1))
    assert b.env_steps == a.env_steps


def test_bad_rollout_requests_are_refused():
    sampler = suites.load("sim", "train").sampler(0)
    with pytest.raises(KeyError, match="unknown task ids"):
        sampler.rollouts([1000], controllers.HandEngineeredPolicy())
    with pytest.raises(ValueError, match="episodes"):
        sampler.rollouts([0], controllers.HandEngineeredPolicy(), 0)

    class Bad:
        def reset(self, task_ids):
            pass

        def act(self, obs, step):
            return np.zeros((len(obs), 2))

    with pytest.raises(ValueError, match="shape"):
        sampler.rollouts([0], Bad())


class _NoisyPolicy:
    """pi_H plus a residual from its own generator: its draws depend on how often it is called,
    so stepping it together with others must call it exactly as often as alone."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self, task_ids):
        self.n = len(task_ids)

    def act(self, obs, step):
        return controllers.pi_h(obs, step) + self.rng.uniform(-0.002, 0.002, size=(len(obs), 3))


@pytest.mark.parametrize("name", ["sim", "pegs14"])
def test_rollouts_together_give_each_request_its_own_rollouts_bit_for_bit(name):
    from tasks.rollout import rollouts_together

    s = suites.load(name, "test")
    plans = [([s.task_ids[0]], 1), ([s.task_ids[3], s.task_ids[5]], 2), ([s.task_ids[7]], 1)]
    alone = [s.sampler(10 + k).rollouts(ids, _NoisyPolicy(k), ep) for k, (ids, ep) in enumerate(plans)]
    samplers = [s.sampler(10 + k) for k in range(len(plans))]
    requests = [(samplers[k], ids, _NoisyPolicy(k), ep) for k, (ids, ep) in enumerate(plans)]
    together = rollouts_together(requests)
    for a, b, sm in zip(alone, together, samplers, strict=True):
        assert _same(a, b)
        assert sm.env_steps == sum(len(t) for t in a)
    # the episodes really did end at different steps, so the stop rule was exercised
    assert len({len(t) for group in together for t in group}) > 1


def test_rollouts_together_refuses_a_shared_policy_and_mixed_samplers():
    from tasks.rollout import rollouts_together

    s = suites.load("sim", "test")
    policy = controllers.HandEngineeredPolicy()
    with pytest.raises(ValueError, match="one policy object serves two requests"):
        rollouts_together([(s.sampler(0), [0], policy, 1), (s.sampler(1), [1], policy, 1)])
    with pytest.raises(ValueError, match="differ in"):
        rollouts_together(
            [
                (s.sampler(0, batched=False), [0], controllers.HandEngineeredPolicy(), 1),
                (s.sampler(1), [1], controllers.HandEngineeredPolicy(), 1),
            ]
        )
