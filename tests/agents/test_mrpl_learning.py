"""MRPL learns zero-trial insertion on the ``sim`` suite (fixed seeds, stated budgets).

The slow check is the issue's claim: after the stated budget, MRPL's zero-trial success on the 20
held-out tasks is at least 80 % and at least 30 points above HE-NG's, and MRPL-NoDemo's first trial
(z from the prior) is below MRPL's. It does not hold yet (issue 3: the task encoder's posterior stays
close to the prior, so the demonstration does not reach the policy), and is marked as a strict
expected failure: it reports the shortfall on every slow run and turns red the day it passes.

The fast check runs the same pipeline on a small budget in CI and holds MRPL to weaker thresholds
that an untrained or broken agent still fails. A slow one swaps the task encoder for the truth
(``OracleLatents``) and holds the residual SAC to a high zero-trial success, so that a regression in
the RL half of MRPL shows even while the encoder half falls short (the fast privileged learning
check covers that half on every CI run).
"""

from __future__ import annotations

import pytest
from learning_check import FAST_MRPL, TUNED_MRPL, run

SLOW_ITERATIONS = 60
"""Budget of the slow check: 60 iterations = 15k updates of 8 tasks x 256, about 34k env steps."""
FAST_ITERATIONS = 10
"""Budget of the fast check: 10 iterations = 2.5k updates of 8 tasks x 32, about 12k env steps."""
ORACLE_ITERATIONS = 20
"""Budget of the oracle check: 20 iterations = 5k updates of 8 tasks x 32, about 18k env steps."""


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 3: MRPL scores 0.20 zero-trial here (target 0.8)")
def test_mrpl_zero_trial_success_after_the_full_budget() -> None:
    result = run(SLOW_ITERATIONS, TUNED_MRPL, seed=0, episodes=1)
    rates = result.success
    print(f"slow learning check: {result}")
    assert rates["mrpl"] >= 0.8, rates
    assert rates["mrpl"] >= rates["he-ng"] + 0.3, rates
    assert rates["mrpl-nodemo"] < rates["mrpl"], rates


def test_mrpl_beats_he_ng_after_a_short_budget() -> None:
    result = run(FAST_ITERATIONS, FAST_MRPL, seed=0, episodes=1)
    rates = result.success
    print(f"fast learning check: {result}")
    assert rates["mrpl"] >= rates["he-ng"] + 0.2, rates
    assert rates["mrpl"] >= 0.35, rates


# Slow (92 s of the fast suite on a Zen 5): its contract, the residual SAC reaching high zero-trial
# success when z tells it the task, is still checked on every fast run by
# test_privileged_learning.py::test_mrpl_privileged_adapts_from_the_demonstration_fast, where the same
# residual SAC trains with z told by the oracle (agents.privileged.PrivilegedAgent) and must insert
# on at least 65 % of the test tasks, 20 points above its twin without the demonstration.
@pytest.mark.slow
def test_residual_sac_inserts_when_told_the_task() -> None:
    """With the true hole error as z, the residual SAC reaches high zero-trial success quickly."""
    result = run(ORACLE_ITERATIONS, FAST_MRPL, seed=0, episodes=2, oracle=True)
    rates = result.success
    print(f"oracle learning check: {result}")
    assert rates["mrpl"] >= 0.7, rates
    assert rates["mrpl"] >= rates["he-ng"] + 0.4, rates
