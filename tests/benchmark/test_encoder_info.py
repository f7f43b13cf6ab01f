"""The encoder-information measures (benchmark.runner.encoder_info) on the real sim suite and a real TEN."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import agents
from benchmark.runner import encoder_info
from tasks import suites

TINY = {
    "policy_hidden": (32, 32),
    "critic_hidden": (32, 32),
    "encoder_hidden": (32,),
    "latent_size": 3,
}


@pytest.fixture(scope="module")
def splits() -> tuple[suites.Suite, suites.Suite]:
    return suites.load("sim", "train", 0), suites.load("sim", "test", 0)


def test_read_out_of_the_truth_itself_is_perfect_and_of_noise_is_not(splits) -> None:
    train, test = splits
    truth_train = np.array([train.oracle().goal_offset(t) for t in train.task_ids[:12]])
    truth_test = np.array([test.oracle().goal_offset(t) for t in test.task_ids[:8]])
    weights = encoder_info.linear_readout(truth_train * 3.0 + 1.0, truth_train)
    predicted = encoder_info.predict(weights, truth_test * 3.0 + 1.0)
    assert encoder_info.r_squared(truth_test, predicted) == pytest.approx(1.0, abs=1e-9)
    noise = np.random.default_rng(0)
    weights = encoder_info.linear_readout(noise.normal(size=(12, 3)), truth_train)
    assert encoder_info.r_squared(truth_test, encoder_info.predict(weights, noise.normal(size=(8, 3)))) < 0.5


def test_measures_of_a_ten_and_no_oracle_reaches_the_agent(splits) -> None:
    torch.manual_seed(0)
    train, test = splits
    agent = agents.make("mrpl", seed=0, **TINY)
    train_ids, test_ids = train.task_ids[:5], test.task_ids[:3]
    measured = encoder_info.encoder_information(agent, train, train_ids, test, test_ids)
    assert set(measured) == set(encoder_info.METRICS)
    assert measured["encoder_kl"] > 0 and measured["encoder_std"] > 0
    assert np.isfinite(measured["encoder_r2"]) and measured["encoder_error_mm"] > 0
    revealed = [-test.demonstration(t).next_obs[-1][:2] for t in test_ids]
    truth = [test.oracle().goal_offset(t) for t in test_ids]
    expected = np.mean([np.linalg.norm(r - g) for r, g in zip(revealed, truth, strict=True)]) * 1000
    assert measured["demo_error_mm"] == pytest.approx(expected)
    assert 0.2 < measured["demo_error_mm"] < 2.0  # per-reset noise of up to 1 mm per axis on sim
    # the adapter's own posterior of the demonstration is the one measured
    mu, _ = encoder_info.posteriors(agent, test, test_ids[:1])
    context = agent.adapter(test_ids[0], test.demonstration(test_ids[0])).context()
    with torch.no_grad():
        adapter_mu, _ = agent.learner.posterior(context)
    np.testing.assert_allclose(mu[0], adapter_mu.numpy(), rtol=1e-6)
    assert getattr(agent, "_oracle", None) is None
    rows = encoder_info.encoder_rows(agent, "mrpl", 3, 100, train, train_ids, test, test_ids)
    assert [r[4] for r in rows] == list(encoder_info.METRICS) and all(r[3] is None for r in rows)
    assert (
        encoder_info.encoder_rows(agents.make("he-dg"), "he-dg", 3, 100, train, train_ids, test, test_ids)
        == []
    )
