"""MRPL through the agent interface on the real ``sim`` suite: residual, demo preprocessing,
adaptation protocols, recipe sharing, bit-identical resume and the NaN guard."""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest
import torch

import agents
from agents.mrpl import MRPLAgent, NonFiniteLossError, TCRPPolicy, base_actions
from tasks import suites
from tasks.controllers import ACTION_LIMIT, pi_h

torch.set_num_threads(1)

TINY = {
    "policy_hidden": (32, 32),
    "critic_hidden": (32, 32),
    "encoder_hidden": (32,),
    "latent_size": 3,
    "meta_batch": 3,
    "batch_size": 16,
    "context_batch_size": 16,
    "num_initial_steps": 10,
    "horizon": 12,
    "num_tasks_sample": 2,
    "num_steps_prior": 10,
    "num_steps_posterior": 10,
    "num_extra_rl_steps_posterior": 10,
    "num_train_steps_per_itr": 3,
}
"""Small networks and budgets: these tests check the machinery, not learning."""


def _short(suite: suites.Suite, tasks: int | None = None) -> suites.Suite:
    """The same tasks with 12-step episodes (and optionally only the first few): quick rollouts."""
    suite.tasks = {t: dataclasses.replace(spec, max_steps=12) for t, spec in suite.tasks.items()}
    if tasks is not None:
        suite.task_ids = suite.task_ids[:tasks]
        suite.tasks = {t: suite.tasks[t] for t in suite.task_ids}
    return suite


@pytest.fixture(scope="module")
def train_suite() -> suites.Suite:
    return _short(suites.load("sim", "train", 0), tasks=3)


@pytest.fixture(scope="module")
def test_suite() -> suites.Suite:
    return _short(suites.load("sim", "test", 0))


@pytest.fixture(scope="module")
def full_test_suite() -> suites.Suite:
    return suites.load("sim", "test", 0)


def _sampler(suite: suites.Suite, seed: int = 0):
    sampler = suite.sampler(seed, threads=1)
    sampler.task_ids = list(suite.task_ids)
    return sampler


def _save_load(state: dict) -> dict:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


def test_residual_policy_adds_pi_h(test_suite: suites.Suite) -> None:
    obs = np.random.default_rng(0).uniform(-0.01, 0.03, size=(6, 3))
    z = {7: torch.ones(3)}
    for name, residual in (("mrpl", True), ("mrpl-noresi", False)):
        agent = agents.make(name, seed=0, **TINY)
        policy = TCRPPolicy(agent, z, torch.Generator().manual_seed(0), deterministic=True)
        policy.reset([7] * len(obs))
        for step in (0, 5):  # k_p differs between the align steps and the insert steps
            net = (
                agent.learner.act(
                    torch.as_tensor(obs, dtype=torch.float32) * agent.scales.position,
                    torch.ones(len(obs), 3),
                    None,
                )
                .double()
                .numpy()
                * ACTION_LIMIT
            )
            expected = net + (pi_h(obs, step) if residual else 0.0)
            np.testing.assert_allclose(policy.act(obs, step), expected, rtol=1e-6, atol=1e-12)
        assert np.abs(net).max() < ACTION_LIMIT


def test_demonstration_preprocessing_subtracts_pi_h(full_test_suite: suites.Suite) -> None:
    task = full_test_suite.task_ids[0]
    demo = full_test_suite.demonstration(task)
    base = base_actions(demo)
    assert np.all(base[:3, 2] == 0) and np.any(base[3:, 2] != 0)  # pi_H aligns first, then inserts
    for name, expected in (("mrpl", demo.actions - base), ("mrpl-noresi", demo.actions)):
        adapter = agents.make(name, seed=0, **TINY).adapter(task, demo)
        context = adapter.context().double().numpy()
        assert context.shape == (len(demo), 10)
        np.testing.assert_allclose(context[:, 3:6] * ACTION_LIMIT, expected, rtol=1e-5, atol=1e-9)
        np.testing.assert_allclose(context[:, :3] / 100.0, demo.obs, rtol=1e-5, atol=1e-9)


def test_demo_aim_aims_pi_h_where_he_dg_aims_and_still_feeds_the_demo_to_the_ten(
    full_test_suite: suites.Suite,
) -> None:
    """mrpl-demo-aim (the authors' evaluation path): pi_H aims exactly at HE-DG's goal, the residual
    is added to it, z comes from the same demonstration context as mrpl's, and the trained mrpl
    model loads into it (evaluation only)."""
    task = full_test_suite.task_ids[2]
    demo = full_test_suite.demonstration(task)
    mrpl = agents.make("mrpl", seed=4, **TINY)
    aimed = agents.make("mrpl-demo-aim", seed=4, **TINY)
    assert aimed.recipe == mrpl.recipe == "mrpl" and aimed.uses_demonstration
    aimed.load_state_dict(mrpl.state_dict())
    he_dg = agents.make("he-dg").adapter(task, demo).policy()
    he_dg.reset([task])
    plain, adapter = mrpl.adapter(task, demo), aimed.adapter(task, demo)
    torch.testing.assert_close(adapter.context(), plain.context(), rtol=0, atol=0)
    assert len(adapter.context()) == len(demo)
    torch.testing.assert_close(adapter.latent(), plain.latent(), rtol=0, atol=0)  # same z draw
    assert plain.aim is None
    obs = np.random.default_rng(1).uniform(-0.01, 0.03, size=(1, 3))
    z = {task: torch.ones(3)}
    for step in (0, 5):
        aimed_act = TCRPPolicy(aimed, z, torch.Generator(), deterministic=True, aim=adapter.aim)
        plain_act = TCRPPolicy(mrpl, z, torch.Generator(), deterministic=True)
        aimed_act.reset([task])
        plain_act.reset([task])
        residual = plain_act.act(obs, step) - pi_h(obs, step)
        np.testing.assert_allclose(aimed_act.act(obs, step), residual + he_dg.act(obs, step), atol=1e-12)
        assert not np.allclose(he_dg.act(obs, step), pi_h(obs, step))  # the aim moved
    assert adapter.policy()._aim is not None
    np.testing.assert_array_equal(adapter.policy()._aim, demo.next_obs[-1])


def test_demo_methods_need_a_demonstration_and_nodemo_methods_ignore_it(test_suite: suites.Suite) -> None:
    task = test_suite.task_ids[0]
    with pytest.raises(ValueError, match="demonstration"):
        agents.make("mrpl", **TINY).adapter(task, None)
    nodemo = agents.make("mrpl-nodemo", **TINY).adapter(task, test_suite.demonstration(task))
    assert len(nodemo.context()) == 0


def test_adaptation_protocols(test_suite: suites.Suite) -> None:
    """Algorithm 2 conditions the first trial on the demo; PEARL and NoDemo start from the prior,
    then use the posterior; adapters are deterministic given the agent seed and the task."""
    task = test_suite.task_ids[1]
    demo = test_suite.demonstration(task)
    sampler = test_suite.sampler(0, threads=1)

    def prior_draw(agent: MRPLAgent) -> torch.Tensor:  # the adapter's first draw, used raw
        from agents.mrpl import _ADAPT_STREAM, _seed_generator

        return torch.randn(3, generator=_seed_generator(agent.seed, _ADAPT_STREAM, task))

    mrpl = agents.make("mrpl", seed=3, **TINY)
    first = mrpl.adapter(task, demo).latent()
    assert torch.equal(first, mrpl.adapter(task, demo).latent())
    assert not torch.equal(
        first, mrpl.adapter(test_suite.task_ids[2], test_suite.demonstration(test_suite.task_ids[2])).latent()
    )
    assert not torch.allclose(first, prior_draw(mrpl))

    for name in ("pearl", "mrpl-nodemo"):
        agent = agents.make(name, seed=3, **TINY)
        adapter = agent.adapter(task, demo)
        policy = adapter.policy()
        assert torch.equal(policy._z_by_task[task], prior_draw(agent))
        adapter.observe(sampler.rollouts([task], policy, 1)[0])
        assert len(adapter.context()) > 0
        second = adapter.latent()
        assert second.shape == (3,) and torch.all(torch.isfinite(second))


def test_pearl_explores_with_the_prior_for_the_configured_trials(test_suite: suites.Suite) -> None:
    from agents.mrpl import _ADAPT_STREAM, _seed_generator

    task = test_suite.task_ids[0]
    sampler = test_suite.sampler(0, threads=1)
    agent = agents.make("pearl", seed=0, num_exploration_trials=2, **TINY)
    adapter = agent.adapter(task, test_suite.demonstration(task))
    raw = _seed_generator(0, _ADAPT_STREAM, task)
    draws = [torch.randn(3, generator=raw) for _ in range(3)]
    trials = []
    for trial in range(3):
        policy = adapter.policy()
        z = policy._z_by_task[task]
        if trial < 2:  # exploration trials: the raw prior draw, whatever the context holds
            assert torch.equal(z, draws[trial])
        else:  # then the posterior of both trials
            assert len(adapter.context()) == sum(len(t) for t in trials)
            mu, var = agent.learner.posterior(adapter.context())
            assert torch.allclose(z, mu + var.sqrt() * draws[2])
        trials.append(sampler.rollouts([task], policy, 1)[0])
        adapter.observe(trials[-1])


def test_every_registered_method_trains_and_adapts_through_the_interface(train_suite, test_suite) -> None:
    maml_tiny = {}
    names = agents.names()
    if "maml" in names:
        try:
            fields = {f for f in agents.config_class("maml").__dataclass_fields__}
        except ImportError:
            names = [n for n in names if n != "maml"]
        else:
            maml_tiny = {
                k: v
                for k, v in {
                    "meta_batch_size": 2,
                    "rollouts_per_task": 2,
                    "hidden_sizes": (16,),
                    "num_inner_steps": 1,
                    "cg_iters": 2,
                    "ls_max_steps": 3,
                }.items()
                if k in fields
            }
    for name in names:
        overrides = maml_tiny if name == "maml" else {}
        if agents.recipe_of(name).startswith("mrpl"):
            overrides = TINY
        privileged = agents.registry.info(name).privileged
        # The recipes whose z is a 2-D goal offset (the privileged ones and mrpl-demogoal, which share
        # their config); true-aim is privileged with nothing to train.
        goal_z = (
            agents.registry.info(name).trains
            and "demos_per_task" in agents.config_class(name).__dataclass_fields__
        )
        if goal_z:
            overrides = {**TINY, "latent_size": 2, "demos_per_task": 2}
        agent = agents.make(name, seed=0, **overrides)
        if privileged:
            agent.attach_oracle(train_suite.oracle().merged(test_suite.oracle()))
        assert agent.recipe == agents.recipe_of(name)
        sampler = _sampler(train_suite)
        stats = agent.train_iteration(sampler)
        if agent.trains:
            assert stats and all(np.isfinite(v) for v in stats.values()), name
            assert sampler.env_steps > 0
        else:
            assert stats == {} and sampler.env_steps == 0
        state = _save_load(agent.state_dict())
        twin = agents.make(name, seed=0, **overrides)
        if privileged:
            twin.attach_oracle(test_suite.oracle())
        twin.load_state_dict(state)
        task = test_suite.task_ids[0]
        demo = test_suite.demonstration(task) if agent.uses_demonstration else None
        runs = []
        for who in (agent, twin):
            adapter = who.adapter(task, demo)
            eval_sampler = test_suite.sampler(5, threads=1)
            trials = []
            for _ in range(2):
                trial = eval_sampler.rollouts([task], adapter.policy(), 1)[0]
                adapter.observe(trial)
                trials.append(trial)
            runs.append(trials)
        for a, b in zip(*runs, strict=True):
            assert np.array_equal(a.actions, b.actions), name
            assert np.abs(a.actions).max() <= ACTION_LIMIT + 1e-12
            assert 1 <= len(a) <= 50 and np.isfinite(a.episode_return)


def test_methods_of_one_recipe_share_a_model_and_others_refuse_it(train_suite) -> None:
    trained = agents.make("mrpl", seed=0, **TINY)
    trained.train_iteration(_sampler(train_suite))
    nodemo = agents.make("mrpl-nodemo", seed=9, **TINY)
    nodemo.load_state_dict(_save_load(trained.state_dict()))
    for p, q in zip(trained.learner.policy.parameters(), nodemo.learner.policy.parameters(), strict=True):
        assert torch.equal(p, q)
    with pytest.raises(ValueError, match="recipe"):
        agents.make("pearl", **TINY).load_state_dict(trained.state_dict())
    with pytest.raises(ValueError, match="latent_size"):
        agents.make("mrpl", **{**TINY, "latent_size": 4}).load_state_dict(trained.state_dict())


def _fingerprint(agent: MRPLAgent) -> list:
    state = agent.state_dict()
    flat = []

    def walk(x):
        if isinstance(x, torch.Tensor):
            flat.append(x.detach().clone())
        elif isinstance(x, dict):
            for k in sorted(x, key=str):
                walk(x[k])
        elif isinstance(x, (list, tuple)):
            for v in x:
                walk(v)
        else:
            flat.append(x)

    walk(state)
    return flat


def _equal(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        torch.equal(x, y) if isinstance(x, torch.Tensor) else x == y for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("name", ["mrpl", "pearl"])
def test_resume_is_bit_identical(train_suite, name: str) -> None:
    """N iterations in one go == N/2, save, load into fresh objects, N/2 (parameters, buffers, RNG)."""
    whole, sampler = agents.make(name, seed=1, **TINY), _sampler(train_suite, 1)
    for _ in range(3):
        whole.train_iteration(sampler)

    first, s1 = agents.make(name, seed=1, **TINY), _sampler(train_suite, 1)
    first.train_iteration(s1)
    agent_state, sampler_state = _save_load(first.state_dict()), _save_load(s1.state_dict())
    second, s2 = agents.make(name, seed=1, **TINY), _sampler(train_suite, 1)
    second.load_state_dict(agent_state)
    s2.load_state_dict(sampler_state)
    for _ in range(2):
        second.train_iteration(s2)

    assert _equal(_fingerprint(whole), _fingerprint(second))
    assert sampler.env_steps == s2.env_steps
    other = agents.make(name, seed=2, **TINY)
    other.train_iteration(_sampler(train_suite, 1))
    assert not _equal(_fingerprint(whole), _fingerprint(other))


def test_nan_loss_stops_training_naming_iteration_and_loss(train_suite) -> None:
    agent = agents.make("mrpl", seed=0, **TINY)
    sampler = _sampler(train_suite)
    agent.train_iteration(sampler)
    good = agent.state_dict()
    with torch.no_grad():
        agent.learner.vf.weights[0].fill_(float("nan"))
    with pytest.raises(NonFiniteLossError, match=r"iteration 1 .*vf_loss=nan"):
        agent.train_iteration(sampler)
    # The failed update changed no parameter: the last good checkpoint stays the one to keep.
    for p, q in zip(
        good["learner"]["policy"].values(), agent.state_dict()["learner"]["policy"].values(), strict=True
    ):
        assert torch.equal(p, q)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_cpu(train_suite) -> None:
    cpu, gpu = agents.make("mrpl", seed=0, **TINY), agents.make("mrpl", seed=0, device="cuda", **TINY)
    s_cpu, s_gpu = _sampler(train_suite), _sampler(train_suite)
    a, b = cpu.train_iteration(s_cpu), gpu.train_iteration(s_gpu)
    assert a.keys() == b.keys()
    for p, q in zip(cpu.learner.policy.parameters(), gpu.learner.policy.parameters(), strict=True):
        assert torch.allclose(p, q.cpu(), atol=1e-3)
