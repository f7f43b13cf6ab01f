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


# --- the optional observe_reward(reward, step) of tasks.policy ------------------------------------


class _RewardRecorder:
    """pi_H that records what ``observe_reward`` tells it: per call, the step and a copy of the rewards."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, np.ndarray]] = []
        self.acted: list[int] = []

    def reset(self, task_ids):
        self.calls, self.acted = [], []

    def act(self, obs, step):
        self.acted.append(step)
        return controllers.pi_h(obs, step)

    def observe_reward(self, reward, step):
        self.calls.append((step, np.array(reward, copy=True)))


def _check_told(recorder, trajectories):
    """Every step acted on is followed by one call with that step and each live row's recorded reward."""
    assert [step for step, _ in recorder.calls] == recorder.acted == list(range(len(recorder.acted)))
    assert len(recorder.acted) == max(len(t) for t in trajectories)
    for step, reward in recorder.calls:
        assert reward.shape == (len(trajectories),)
        for row, traj in enumerate(trajectories):
            if step < len(traj):  # a row still running at this step: the reward its trajectory records
                assert reward[row] == traj.rewards[step]


@pytest.mark.parametrize("name", ["sim", "pegs14"])
def test_observe_reward_is_told_each_steps_rewards_bit_identically_serial_and_batched(name):
    from tasks.policy import Policy, reward_observer

    s = suites.load(name, "test")
    tasks = s.task_ids[:6]
    told = []
    for batched in (False, True):
        recorder = _RewardRecorder()
        assert isinstance(recorder, Policy) and reward_observer(recorder) is not None
        trajectories = s.sampler(0, batched=batched).rollouts(tasks, recorder, 2)
        _check_told(recorder, trajectories)
        told.append((recorder.calls, trajectories))
    (serial_calls, serial), (batched_calls, batched) = told
    assert _same(serial, batched)
    assert len({len(t) for t in serial}) > 1  # rows ended at different steps: the ended rows were passed
    for (step_a, a), (step_b, b) in zip(serial_calls, batched_calls, strict=True):
        assert step_a == step_b and a.tobytes() == b.tobytes()
    # a policy that reads the rewards and one that does not act alike: the same trajectories
    assert _same(serial, s.sampler(0, batched=False).rollouts(tasks, controllers.HandEngineeredPolicy(), 2))


def test_observe_reward_in_rollouts_together_is_told_what_it_is_told_alone():
    from tasks.rollout import rollouts_together

    s = suites.load("sim", "test")
    alone = _RewardRecorder()
    s.sampler(21).rollouts([s.task_ids[2]], alone, 1)
    together = _RewardRecorder()
    rollouts_together(
        [
            (s.sampler(20), [s.task_ids[0], s.task_ids[1]], controllers.HandEngineeredPolicy(), 2),
            (s.sampler(21), [s.task_ids[2]], together, 1),
        ]
    )
    assert [k for k, _ in alone.calls] == [k for k, _ in together.calls]
    assert all(a.tobytes() == b.tobytes() for (_, a), (_, b) in zip(alone.calls, together.calls, strict=True))


def test_policies_without_observe_reward_are_not_observers():
    from tasks.policy import reward_observer

    assert reward_observer(controllers.HandEngineeredPolicy()) is None
    assert reward_observer(controllers.ExpertPolicy(np.zeros((1, 3)))) is None
    assert reward_observer(_NoisyPolicy(0)) is None
