"""MRPL learns zero-trial insertion on the ``sim`` suite (fixed seeds, stated budgets).

The slow check is the issue's claim: after the stated budget, MRPL's zero-trial success on the 20
held-out tasks is at least 80 % and at least 30 points above HE-NG's, and MRPL-NoDemo's first trial
(z from the prior) is below MRPL's. The fast check runs the same pipeline on a small budget in CI,
with weaker thresholds that an untrained or broken agent still fails.
"""

from __future__ import annotations

import pytest
from learning_check import FAST_MRPL, TUNED_MRPL, run

SLOW_ITERATIONS = 60
"""Budget of the slow check: 60 iterations = 15k updates of 8 tasks x 256, about 34k env steps."""
FAST_ITERATIONS = 10
"""Budget of the fast check: 10 iterations = 2.5k updates of 8 tasks x 32, about 12k env steps."""


@pytest.mark.slow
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
