"""MAML-TRPO as an agent on the real ``sim`` suite: determinism, resume, trust region, adaptation.

Meta-iterations here use a scaled-down config (a few tasks, a few rollouts, a small MLP) so that
each takes a second or so on one core; the algorithm is the same as at full scale.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import io

import numpy as np
import pytest
import torch

from agents.maml import MAMLAgent, MAMLConfig
from agents.maml_objective import inner_step
from agents.maml_policy import detached_params
from tasks import suites
from tasks.env import MAX_STEPS

torch.set_num_threads(1)

SMALL = MAMLConfig(meta_batch_size=3, rollouts_per_task=2, hidden_sizes=(32, 32))


def _sampler(seed: int = 0):
    return suites.load("sim", "train", seed).sampler(seed)


def _params(agent: MAMLAgent) -> list[torch.Tensor]:
    return [p.detach().clone() for p in agent.module.parameters()]


def _same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_config_fields_all_have_docstrings() -> None:
    """Every MAMLConfig field is followed by a string literal (the --help text)."""
    tree = ast.parse(inspect.getsource(MAMLConfig))
    body = tree.body[0].body
    documented = {
        stmt.target.id
        for stmt, nxt in zip(body, body[1:], strict=False)
        if isinstance(stmt, ast.AnnAssign)
        and isinstance(nxt, ast.Expr)
        and isinstance(nxt.value, ast.Constant)
        and isinstance(nxt.value.value, str)
    }
    assert documented == {f.name for f in dataclasses.fields(MAMLConfig)}


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("fast_lr", 0.0, "fast_lr must be positive"),
        ("meta_batch_size", 0, "meta_batch_size must be at least 1"),
        ("gamma", 1.5, "gamma and gae_lambda"),
        ("adapt_on", "every", "adapt_on must be one of"),
        ("ls_backtrack_ratio", 1.0, "backtrack_ratio"),
    ],
)
def test_config_rejects_bad_values(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MAMLConfig(**{field: value})


def test_meta_batch_larger_than_training_tasks_is_an_error() -> None:
    sampler = _sampler()
    agent = MAMLAgent(dataclasses.replace(SMALL, meta_batch_size=len(sampler.task_ids) + 1))
    with pytest.raises(ValueError, match="exceeds the"):
        agent.train_iteration(sampler)


def test_same_seed_same_parameters_and_a_resume_is_bit_identical() -> None:
    """Two runs of one seed agree exactly; stopping after one iteration, saving agent and sampler
    through ``torch.save``/``torch.load(weights_only=True)`` and continuing in fresh objects gives
    the same parameters and logs as running straight through; another seed differs. (The suite's
    seed fixes the tasks, so the resumed sampler comes from the same suite.)"""
    straight, s_straight = MAMLAgent(SMALL, seed=4), _sampler(4)
    logs = [straight.train_iteration(s_straight) for _ in range(2)]

    twin, s_twin = MAMLAgent(SMALL, seed=4), _sampler(4)
    twin_logs = [twin.train_iteration(s_twin) for _ in range(2)]
    assert _same(_params(straight), _params(twin)) and logs == twin_logs

    first, s_first = MAMLAgent(SMALL, seed=4), _sampler(4)
    first.train_iteration(s_first)
    buffer = io.BytesIO()
    torch.save({"agent": first.state_dict(), "sampler": s_first.state_dict()}, buffer)
    buffer.seek(0)
    state = torch.load(buffer, weights_only=True)
    resumed, s_resumed = MAMLAgent(SMALL, seed=99), _sampler(4)  # same suite; fresh RNG state
    resumed.load_state_dict(state["agent"])
    s_resumed.load_state_dict(state["sampler"])
    resumed_log = resumed.train_iteration(s_resumed)
    assert _same(_params(straight), _params(resumed))
    assert resumed_log == logs[1]
    assert resumed.iteration == straight.iteration == 2
    assert resumed.env_steps == straight.env_steps

    other = MAMLAgent(SMALL, seed=5)
    other.train_iteration(_sampler(5))
    assert not _same(_params(straight), _params(other))


@pytest.mark.parametrize(
    "config",
    [
        SMALL,
        dataclasses.replace(SMALL, num_inner_steps=2),
        dataclasses.replace(SMALL, first_order=True),
        dataclasses.replace(SMALL, dtype="float64", activation="tanh", residual=True),
    ],
    ids=["maml", "two-inner-steps", "first-order", "float64-tanh-residual"],
)
def test_each_accepted_meta_step_respects_the_kl_bound(config: MAMLConfig) -> None:
    agent, sampler = MAMLAgent(config, seed=1), _sampler(1)
    steps_before = sampler.env_steps
    for _ in range(2):
        before = _params(agent)
        log = agent.train_iteration(sampler)
        if log["accepted"]:
            assert 0.0 < log["kl"] <= config.max_kl
            assert log["surrogate_after"] < log["surrogate_before"]
            assert not _same(before, _params(agent))
        else:
            assert _same(before, _params(agent))
    # each inner step and the outer batch sample every meta-batch task rollouts_per_task times
    assert agent.env_steps == sampler.env_steps - steps_before
    episodes = 2 * (config.num_inner_steps + 1) * config.meta_batch_size * config.rollouts_per_task
    assert episodes <= agent.env_steps <= episodes * MAX_STEPS


def _expected_returns(agent: MAMLAgent, sampler, task: int, params, episodes: int) -> float:
    trajs = sampler.rollouts([task], agent.rollout_policy({None: params}), episodes)
    return float(np.mean([t.episode_return for t in trajs]))


def _inner_step_gain(seed: int, task: int, inner_rollouts: int, eval_rollouts: int) -> float:
    """Return of the adapted minus the pre-update policy on ``task``, each on fresh rollouts."""
    agent, sampler = MAMLAgent(MAMLConfig(hidden_sizes=(32, 32)), seed=seed), _sampler(seed)
    theta = detached_params(agent.module)
    batch = agent.batch(sampler.rollouts([task], agent.rollout_policy({None: theta}), inner_rollouts))
    leaf = {n: p.clone().requires_grad_(True) for n, p in theta.items()}
    adapted = {n: p.detach() for n, p in inner_step(agent.module, leaf, batch, 0.1, False).items()}
    pre = _expected_returns(agent, sampler, task, theta, eval_rollouts)
    post = _expected_returns(agent, sampler, task, adapted, eval_rollouts)
    return post - pre


def test_inner_step_improves_the_return_on_a_sim_task_fast() -> None:
    """CI variant: 4 seeds, 10 rollouts for the step, 20 to estimate each expected return."""
    task = suites.load("sim", "train", 0).task_ids[0]
    gains = [_inner_step_gain(seed, task, 10, 20) for seed in range(4)]
    assert np.mean(gains) > 0.0, f"inner-step gains {gains}"


@pytest.mark.slow
def test_inner_step_improves_the_return_on_a_sim_task() -> None:
    """10 seeds, the reference 20 rollouts for the step, 50 per expected return."""
    task = suites.load("sim", "train", 0).task_ids[0]
    gains = np.array([_inner_step_gain(seed, task, 20, 50) for seed in range(10)])
    assert gains.mean() > 0.0, f"inner-step gains {gains}"
    assert np.mean(gains > 0) >= 0.7, f"inner-step gains {gains}"


def test_adapter_starts_from_the_meta_policy_and_steps_after_each_trial() -> None:
    agent = MAMLAgent(SMALL, seed=2)
    test_suite = suites.load("sim", "test", 0)
    task = test_suite.task_ids[0]
    sampler = test_suite.sampler(0)
    rng_before = agent.generator.get_state()
    meta_params = _params(agent)
    adapter = agent.adapter(task, None)
    assert _same(list(adapter.params.values()), _params(agent))  # trial 0: the meta-learned policy
    previous = dict(adapter.params)
    for _ in range(2):
        trial = sampler.rollouts([task], adapter.policy(), 1)[0]
        adapter.observe(trial)
        assert not _same(list(adapter.params.values()), list(previous.values()))
        previous = dict(adapter.params)
    assert _same(_params(agent), meta_params), "adaptation must not move the meta-learned parameters"
    assert torch.equal(agent.generator.get_state(), rng_before), "adaptation must not draw from training RNG"
    with pytest.raises(ValueError, match="got a trial of task"):
        adapter.observe(sampler.rollouts([test_suite.task_ids[1]], adapter.policy(), 1)[0])


def test_adapt_on_all_weights_every_trial_so_far() -> None:
    """With two identical trial histories, 'all' and 'latest' agree after one trial, differ after two."""
    test_suite = suites.load("sim", "test", 0)
    task = test_suite.task_ids[0]
    agents = {
        mode: MAMLAgent(dataclasses.replace(SMALL, adapt_on=mode), seed=3) for mode in ("latest", "all")
    }
    adapters = {mode: a.adapter(task, None) for mode, a in agents.items()}
    sampler = test_suite.sampler(1)
    trials = [sampler.rollouts([task], adapters["latest"].policy(), 1)[0]]
    for adapter in adapters.values():
        adapter.observe(trials[0])
    assert _same(list(adapters["latest"].params.values()), list(adapters["all"].params.values()))
    trials.append(sampler.rollouts([task], adapters["latest"].policy(), 1)[0])
    for adapter in adapters.values():
        adapter.observe(trials[1])
    assert not _same(list(adapters["latest"].params.values()), list(adapters["all"].params.values()))


def test_residual_variant_adds_the_controller() -> None:
    """With the residual flag the policy's mean is pi_H plus the MLP's output (here: a near-zero MLP)."""
    from tasks.controllers import pi_h

    agent = MAMLAgent(dataclasses.replace(SMALL, residual=True, init_std=1e-6), seed=0)
    with torch.no_grad():
        agent.module.layers[-1].weight.zero_()
        agent.module.layers[-1].bias.zero_()
    policy = agent.rollout_policy({None: detached_params(agent.module)})
    obs = np.array([[0.001, -0.0005, 0.004], [0.0, 0.0002, 0.02]])
    policy.reset([0, 0])
    np.testing.assert_allclose(policy.act(obs, 5), np.clip(pi_h(obs, 5), -0.002, 0.002), atol=1e-8)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_runs_on_cuda() -> None:
    """On CUDA: the same initial weights as on CPU, parameters and batches on the GPU, a valid step."""
    cpu, gpu = MAMLAgent(SMALL, seed=6, device="cpu"), MAMLAgent(SMALL, seed=6, device="cuda")
    assert _same(_params(cpu), [p.cpu() for p in _params(gpu)])
    log = gpu.train_iteration(_sampler(6))
    assert all(p.device.type == "cuda" for p in gpu.module.parameters())
    assert all(np.isfinite(v) for v in log.values())
    assert log["kl"] <= SMALL.max_kl
    adapter = gpu.adapter(40, None)
    adapter.observe(suites.load("sim", "test", 0).sampler(0).rollouts([40], adapter.policy(), 1)[0])
    assert all(p.device.type == "cuda" for p in adapter.params.values())


def test_adapter_noise_is_seeded_per_session_and_survives_a_reload() -> None:
    """Two sessions of one task draw different noise; a reloaded agent's first session draws the same
    as the original agent's first session."""
    agent = MAMLAgent(SMALL, seed=7)
    obs = np.zeros((4, 3))

    def first_actions(adapter) -> np.ndarray:
        policy = adapter.policy()
        policy.reset([40] * 4)
        return policy.act(obs, 0)

    a = first_actions(agent.adapter(40, None))
    b = first_actions(agent.adapter(40, None))
    assert not np.array_equal(a, b)
    reloaded = MAMLAgent(SMALL, seed=0)
    reloaded.load_state_dict(agent.state_dict())
    np.testing.assert_array_equal(first_actions(reloaded.adapter(40, None)), a)


@pytest.mark.slow
def test_meta_training_improves_the_post_update_return() -> None:
    """25 meta-iterations at the default profile's scale (5 tasks x 5 rollouts): the adapted
    policies' return over the last 5 iterations beats that of the first 5 (measured: about -2.0
    to -1.0 on seed 0), and beats the pre-update return of the same iterations."""
    agent, sampler = MAMLAgent(MAMLConfig(meta_batch_size=5, rollouts_per_task=5), seed=0), _sampler(0)
    logs = [agent.train_iteration(sampler) for _ in range(25)]
    first = np.mean([log["post_return"] for log in logs[:5]])
    last = np.mean([log["post_return"] for log in logs[-5:]])
    last_pre = np.mean([log["pre_return"] for log in logs[-5:]])
    assert last > first + 0.3, f"post-update return {first:.3f} -> {last:.3f}"
    assert last > last_pre + 0.3, f"post-update {last:.3f} vs pre-update {last_pre:.3f}"
