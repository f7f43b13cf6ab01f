"""MRPL-Privileged (our extension) adapts from one demonstration: fixed seeds, stated budgets.

The settings are the ``default`` profile's for the ``mrpl-privileged`` recipe, in float32 (pinned, so
the thresholds, measured in float32, hold on every CPU whether or not it has bfloat16 units). Each
check trains one model, then measures on the 20 held-out test tasks, the same episodes for every
method: the zero-trial success of MRPL-Privileged (z from the task encoder's posterior of the
demonstration), of its no-demo twin (z from the prior) and of HE-DG.

The fast check (CI) uses ``sim-tasknoise``, where the demonstration reveals the task exactly and
learning is quick, and also follows one adaptation session per test task over the default
profile's trials (success by trial); the slow check is the issue's claim on both suites.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pytest
import torch

import agents
import agents.precision
from benchmark.config import load_profile, method_config
from benchmark.runner.sessions import Session
from tasks import suites

FAST_ITERATIONS = 20
"""Fast check: 20 iterations = 5k updates of 8 tasks x 32 (about 24k env steps) on sim-tasknoise."""
SLOW_ITERATIONS = 40
"""Slow check: the default profile's 40 iterations on each suite."""


ADAPT_TRIALS = int(load_profile("default").run.adapt_trials)
"""Trials per adaptation session in the per-trial check: the default profile's (trial 0 = zero-trial)."""


@dataclass(frozen=True)
class Measured:
    suite: str
    iterations: int
    wall_s: float
    success: dict[str, float]
    by_trial: tuple[float, ...]
    """MRPL-Privileged's success at each trial of one adaptation session per test task (Algorithm 2)."""


def privileged_config(amp_bf16: bool = False) -> dict:
    """The default profile's settings of the ``mrpl-privileged`` recipe, float32 unless ``amp_bf16``."""
    return {**method_config(load_profile("default"), "mrpl-privileged"), "amp_bf16": amp_bf16}


def zero_trials(agent, suite: suites.Suite, episodes: int, seed: int) -> float:
    """Mean zero-trial success over every task of ``suite`` (``episodes`` fresh resets each)."""
    sampler = suite.sampler(seed, threads=1)
    wins = []
    for task in suite.task_ids:
        demo = suite.demonstration(task) if agent.uses_demonstration else None
        wins += [t.succeeded for t in sampler.rollouts([task], agent.adapter(task, demo).policy(), episodes)]
    return float(np.mean(wins))


def success_by_trial(agent, suite: suites.Suite, trials: int, seed: int) -> tuple[float, ...]:
    """Success at each trial of one adaptation session per task of ``suite``, every trial appended to
    the context before the next (``benchmark.runner.sessions.Session``, as the cells adapt)."""
    wins = np.array(
        [
            [
                trajectory.succeeded
                for trajectory, _ in Session(agent, suite, task, seed + task, demo).run(trials)
            ]
            for task in suite.task_ids
            for demo in [suite.demonstration(task)]
        ]
    )
    return tuple(float(rate) for rate in wins.mean(axis=0))


def train_and_measure(
    suite_name: str, iterations: int, episodes: int, seed: int = 0, amp_bf16: bool = False
) -> Measured:
    torch.set_num_threads(1)
    train, test = suites.load(suite_name, "train", 0), suites.load(suite_name, "test", 0)
    oracle = train.oracle().merged(test.oracle())
    config = privileged_config(amp_bf16)
    agent = agents.make("mrpl-privileged", seed=seed, **config)
    agent.attach_oracle(oracle)
    sampler = train.sampler(seed, threads=1)
    start = time.perf_counter()
    for _ in range(iterations):
        agent.train_iteration(sampler)
    wall = time.perf_counter() - start
    success = {}
    for name in ("mrpl-privileged", "mrpl-privileged-nodemo"):
        evaluator = agents.make(name, seed=seed + 1, **config)
        evaluator.attach_oracle(oracle)
        evaluator.load_state_dict(agent.state_dict())
        success[name] = zero_trials(evaluator, test, episodes, seed=1000)
        if name == "mrpl-privileged":
            by_trial = success_by_trial(evaluator, test, ADAPT_TRIALS, seed=2000)
    success["he-dg"] = zero_trials(agents.make("he-dg"), test, episodes, seed=1000)
    return Measured(suite_name, iterations, wall, success, by_trial)


@pytest.fixture(scope="module")
def fast_measured() -> Measured:
    """The fast check's one trained model and its measurements, shared by the fast tests."""
    measured = train_and_measure("sim-tasknoise", FAST_ITERATIONS, episodes=2)
    print(f"fast privileged learning check: {measured}")
    return measured


def test_mrpl_privileged_adapts_from_the_demonstration_fast(fast_measured: Measured) -> None:
    rates = fast_measured.success
    assert rates["mrpl-privileged"] >= 0.65, rates
    assert rates["mrpl-privileged"] >= rates["mrpl-privileged-nodemo"] + 0.2, rates


def test_trials_do_not_lower_the_success_below_the_zero_trials_fast(fast_measured: Measured) -> None:
    """Trials appended to the context must not derail the TEN: on sim-tasknoise the demonstration
    already tells the task, so the last trial should do at least as well as the zero-trial. Measured
    (one session per test task, float32): 0.95, 0.95, 0.75, 0.85, 0.85, 0.75, 0.75, 0.80 by trial;
    with ``context_trials = 7`` 1.00, 0.95, 0.95, 0.95, 0.90, 0.80, 0.95, 0.85 (on the adapt
    branch). On the merged code (the privileged gate's expert rollouts included) it passes on this
    CI's AMD EPYC, so it is a plain check, not an expected failure."""
    by_trial = fast_measured.by_trial
    assert by_trial[-1] >= by_trial[0], by_trial


@pytest.mark.slow
def test_mrpl_privileged_meets_the_claim_on_both_readings() -> None:
    sim = train_and_measure("sim", SLOW_ITERATIONS, episodes=5)
    print(f"slow privileged learning check: {sim}")
    rates = sim.success
    assert rates["mrpl-privileged"] >= 0.70, rates
    assert rates["mrpl-privileged"] >= rates["he-dg"], rates
    assert rates["mrpl-privileged"] >= rates["mrpl-privileged-nodemo"] + 0.2, rates
    fixed = train_and_measure("sim-tasknoise", SLOW_ITERATIONS, episodes=5)
    print(f"slow privileged learning check: {fixed}")
    assert fixed.success["mrpl-privileged"] >= 0.85, fixed.success


@pytest.mark.slow
def test_bf16_and_float32_learn_alike() -> None:
    """The default precision on bf16 CPUs (autocast) learns what float32 learns: same seed and budget.

    Compared at the plateau (the default profile's 40 iterations): at 20 iterations one seed is still
    mid-curve: there float32 measured 0.68 and bf16 0.95 on the same seed, a gap that one seed on a
    moving curve cannot attribute to the precision."""
    if not agents.precision.cpu_has_native_bf16():
        pytest.skip("this CPU has no native bfloat16 units")
    runs = {
        amp: train_and_measure("sim-tasknoise", SLOW_ITERATIONS, episodes=5, amp_bf16=amp)
        for amp in (False, True)
    }
    print(f"bf16 vs float32: {runs}")
    f32, b16 = (runs[a].success["mrpl-privileged"] for a in (False, True))
    assert abs(f32 - b16) <= 0.15, (f32, b16)
    assert min(f32, b16) >= 0.6, (f32, b16)
