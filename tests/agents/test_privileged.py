"""The privileged methods (agents/privileged.py): who gets the task oracle, what each variant is told,
the told-latent update, the new suite's noise reading, and bit-identical resume."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch

import agents
from agents.privileged import LATENT_UNIT, OracleMissingError
from benchmark.analysis import methods
from tasks import suites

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
    "demos_per_task": 2,
    "own_context_rows": 8,
    "context_trials": 2,
    "amp_bf16": False,
}


@pytest.fixture(scope="module")
def sim():
    return suites.load("sim", "train", 0), suites.load("sim", "test", 0)


def _sampler(suite, seed=0, tasks=4):
    sampler = suite.sampler(seed, threads=1)
    sampler.task_ids = list(sampler.task_ids)[:tasks]
    return sampler


def test_registry_marks_exactly_the_privileged_methods():
    privileged = {n for n in agents.names() if agents.registry.info(n).privileged}
    assert privileged == {
        "mrpl-privileged",
        "mrpl-privileged-nodemo",
        "oracle",
        "oracle-demo",
        "oracle-trials",
        "true-aim",
    }
    for name in privileged:
        assert "[privileged]" in methods.display_name(name) and methods.line_style(name) == "--"
    for name in ("oracle-demo", "oracle-trials", "mrpl-privileged-nodemo"):
        assert agents.recipe_of(name) == "mrpl-privileged"
    assert not hasattr(agents.make("mrpl"), "attach_oracle")  # an ordinary method has no way to be told


def test_without_an_oracle_training_fails_with_one_line(sim):
    agent = agents.make("mrpl-privileged", **TINY)
    with pytest.raises(OracleMissingError, match="privileged and needs a task oracle"):
        agent.train_iteration(_sampler(sim[0]))


def test_a_suite_that_cannot_supply_task_knowledge_says_so(monkeypatch):
    info = suites.SUITES["sim"]
    blind = type(info)(info.name, info.build, info.trained_on, knows_tasks=False)
    monkeypatch.setitem(suites.SUITES, "sim", blind)
    with pytest.raises(ValueError, match="cannot supply task knowledge"):
        suites.load("sim", "test", 0).oracle()


def test_oracle_tells_the_goal_offset_in_each_reading():
    plain, fixed = suites.load("sim", "test", 0), suites.load("sim-tasknoise", "test", 0)
    for task in plain.task_ids[:5]:
        assert np.array_equal(plain.spec(task).hole_error, fixed.spec(task).hole_error)  # the same draws
        assert np.array_equal(plain.oracle().goal_offset(task), plain.spec(task).hole_error)
        assert plain.oracle().reset_uncertainty(task) == pytest.approx(0.001)
        noise = np.asarray(fixed.spec(task).fixed_noise)
        assert np.all(np.abs(noise) <= 0.001) and np.any(noise != 0)
        assert np.allclose(fixed.oracle().goal_offset(task), np.asarray(fixed.spec(task).hole_error) - noise)
        assert fixed.oracle().reset_uncertainty(task) == 0.0


def test_tasknoise_demonstration_shares_the_trials_noise():
    """On sim-tasknoise a demonstration ends where the goal lies in every trial's frame; on sim it
    does not."""
    for name, exact in (("sim-tasknoise", True), ("sim", False)):
        suite = suites.load(name, "test", 0)
        errors = []
        for task in suite.task_ids[:6]:
            end = suite.demonstration(task).next_obs[-1][:2]
            errors.append(np.abs(end + suite.oracle().goal_offset(task)).max())
        # the expert's final state is the goal up to its settling (< 0.3 mm) where the noise is shared
        assert (max(errors) < 3e-4) == exact, (name, errors)


def test_each_variant_is_told_what_it_should_be(sim):
    train, test = sim
    oracle = train.oracle().merged(test.oracle())
    task = test.task_ids[0]
    demo = test.demonstration(task)
    truth = torch.tensor(test.oracle().goal_offset(task) * LATENT_UNIT, dtype=torch.float32)
    told = {}
    for name in ("oracle", "oracle-demo"):
        agent = agents.make(name, **TINY)
        agent.attach_oracle(oracle)
        told[name] = agent.adapter(task, demo if agent.uses_demonstration else None).latent()
    assert torch.allclose(told["oracle"], truth)
    assert torch.allclose(told["oracle-demo"], torch.tensor(-demo.next_obs[-1][:2] * LATENT_UNIT).float())
    assert not torch.allclose(told["oracle-demo"], truth, atol=1e-2)  # the demo's own noise is in it
    nodemo = agents.make("mrpl-privileged-nodemo", **TINY)
    assert nodemo.adapter(task, None).context().shape == (0, 10)  # the prior, then trials only


def test_oracle_trials_averages_where_the_demonstration_and_each_successful_trial_ended(sim):
    from tasks.controllers import HandEngineeredPolicy

    test = sim[1]
    task = test.task_ids[0]
    demo = test.demonstration(task)
    agent = agents.make("oracle-trials", **TINY)
    agent.attach_oracle(test.oracle())
    adapter = agent.adapter(task, demo)
    demo_end = torch.tensor(-demo.next_obs[-1][:2] * LATENT_UNIT).float()
    assert torch.allclose(adapter.latent(), demo_end)  # trial 0: what oracle-demo is told
    sampler = test.sampler(3, threads=1)
    missed = sampler.rollouts([task], HandEngineeredPolicy({task: np.array([0.01, 0.01, 0.0])}), 1)[0]
    assert not missed.succeeded
    adapter.observe(missed)
    assert torch.allclose(adapter.latent(), demo_end)  # a failed trial tells no end state
    inserted = test.oracle().expert_rollouts(sampler, [task], 1)[0]
    assert inserted.succeeded
    adapter.observe(inserted)
    trial_end = torch.tensor(-inserted.next_obs[-1][:2] * LATENT_UNIT).float()
    assert torch.allclose(adapter.latent(), (demo_end + trial_end) / 2)
    assert not torch.allclose(trial_end, demo_end, atol=1e-2)  # another reset, another noise


def test_training_tells_the_critic_and_trains_the_encoder_to_regress(sim):
    train, test = sim
    agent = agents.make("mrpl-privileged", seed=0, **TINY)
    agent.attach_oracle(train.oracle().merged(test.oracle()))
    stats = agent.train_iteration(_sampler(train))
    assert "encoder_nll" in stats and "kl_loss" not in stats and np.isfinite(stats["encoder_nll"])
    assert agent.demo_buffer.size(0) > 0 and len(agent._demo_lengths[0]) == TINY["demos_per_task"]
    # each sampled task got one adaptation-like sequence of whole trials, which TEN contexts extend
    assert len(agent._trial_sequences) == TINY["num_tasks_sample"]
    for task, (sequence,) in agent._trial_sequences.items():
        assert len(sequence.trials) == TINY["context_trials"]
        demo = agent._demo_rows(task, sequence.demo)
        lengths = {len(agent._context_of(task)) - len(demo) for _ in range(40)}
        assert lengths == {0, len(sequence.trials[0]), sum(len(t) for t in sequence.trials)}
    # blur: the z told in training stays within b = the reset noise of the truth, and varies
    truth = agent.true_latents([0, 1])
    blurred = torch.stack([agent._blurred_latents([0, 1]) for _ in range(50)])
    assert (blurred - truth).abs().max() <= 1.0 + 1e-5 and (blurred - truth).std() > 0.2
    exact = agents.make("oracle", **TINY)
    exact.attach_oracle(train.oracle())
    assert torch.equal(exact._blurred_latents([0, 1]), exact.true_latents([0, 1]))


def _roundtrip(state):
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


def test_resume_is_bit_identical(sim):
    train, test = sim
    oracle = train.oracle().merged(test.oracle())

    def make():
        agent = agents.make("mrpl-privileged", seed=1, **TINY)
        agent.attach_oracle(oracle)
        return agent

    whole, sampler = make(), _sampler(train, 1)
    for _ in range(3):
        whole.train_iteration(sampler)
    first, s1 = make(), _sampler(train, 1)
    first.train_iteration(s1)
    second, s2 = make(), _sampler(train, 1)
    second.load_state_dict(_roundtrip(first.state_dict()))
    s2.load_state_dict(_roundtrip(s1.state_dict()))
    for _ in range(2):
        second.train_iteration(s2)
    for key in ("encoder", "policy", "qf"):
        for a, b in zip(
            whole.learner.state_dict()[key].values(), second.learner.state_dict()[key].values(), strict=True
        ):
            assert torch.equal(a, b), key
    assert sampler.env_steps == s2.env_steps


def test_shifted_rows_are_the_same_physics_with_the_hole_moved(sim):
    """shift_rows moves the states, keeps the executed displacement u' and re-splits it with pi_H
    at the new states; the demonstration's final state then implies the goal offset minus the shift."""
    from agents.mrpl import transition_rows
    from agents.privileged import shift_rows
    from agents.replay import COLUMNS
    from tasks.controllers import pi_h

    demo = sim[1].demonstration(sim[1].task_ids[0])
    rows = transition_rows(demo, residual=True).astype(np.float32)
    shift = np.array([0.0015, -0.0007])
    moved = shift_rows(rows, shift)
    obs, base, action = (moved[:, COLUMNS[c]] for c in ("obs", "base", "action"))
    np.testing.assert_allclose(obs[:, :2], rows[:, COLUMNS["obs"]][:, :2] + shift, atol=1e-7)
    np.testing.assert_allclose(moved[:, COLUMNS["next_obs"]][:, :2], demo.next_obs[:, :2] + shift, atol=1e-7)
    for t in range(len(moved)):
        np.testing.assert_allclose(base[t], pi_h(obs[t], t), atol=1e-7)
    np.testing.assert_allclose(action + base, demo.actions, atol=1e-7)  # u' unchanged
    unchanged = [COLUMNS["reward"], COLUMNS["done"]]
    for column in unchanged:
        np.testing.assert_array_equal(moved[:, column], rows[:, column])
    np.testing.assert_allclose(shift_rows(moved, -shift), rows, atol=1e-7)


def test_the_mean_reading_of_z_is_the_prior_mean_then_the_posterior_mean(sim):
    task = sim[1].task_ids[0]
    twin = agents.make("mrpl-privileged-nodemo", **TINY)
    twin.attach_oracle(sim[1].oracle())
    assert torch.equal(twin.adapter(task, None).latent(), torch.zeros(2))
    agent = agents.make("mrpl-privileged", **TINY)
    agent.attach_oracle(sim[1].oracle())
    adapter = agent.adapter(task, sim[1].demonstration(task))
    first, second = adapter.latent(), adapter.latent()
    assert torch.equal(first, second) and not torch.equal(first, torch.zeros(2))
    sampling = agents.make("mrpl-privileged", **TINY, latent_at_adaptation="sample")
    sampling.attach_oracle(sim[1].oracle())
    draws = sampling.adapter(task, sim[1].demonstration(task))
    assert not torch.equal(draws.latent(), draws.latent())
