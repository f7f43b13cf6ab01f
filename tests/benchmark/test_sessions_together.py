"""Adaptation sessions stepped together give each session the trials it gets alone, bit for bit.

The cell runs all of its sessions' trial k as one rollout (``benchmark.runner.sessions.run_together``);
that is a speed choice only, so every method's trials must equal those of its sessions run one
after another: same resets, same actions, same adapter updates (MAML's inner steps, MRPL's
posterior, random search's points), same env-step counts.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmark.config import load_profile, method_config
from benchmark.runner.sessions import Session, make_agent, run_together
from tasks import suites

METHODS = ["mrpl", "mrpl-demo-aim", "maml", "random-search", "mrpl-privileged", "he-dg"]


def _sessions(method: str, suite) -> list[Session]:
    config = method_config(load_profile("smoke"), method)
    agents = [make_agent(method, 7 + k, "cpu", config, None, (suite,)) for k in range(2)]
    return [
        Session(agent, suite, task_id, 100 * k + task_id, suite.demonstration(task_id), 1)
        for task_id in suite.task_ids[:3]
        for k, agent in enumerate(agents)
    ]


@pytest.mark.parametrize("method", METHODS)
def test_sessions_run_together_equal_sessions_run_alone(method):
    suite = suites.load("sim", "test")
    alone = [s.run(3) for s in _sessions(method, suite)]
    together = run_together(_sessions(method, suite), 3)
    assert len(alone) == len(together) == 6
    for a, b in zip(alone, together, strict=True):
        for (ta, steps_a), (tb, steps_b) in zip(a, b, strict=True):
            assert steps_a == steps_b
            assert np.array_equal(ta.obs, tb.obs) and np.array_equal(ta.actions, tb.actions)
            assert np.array_equal(ta.rewards, tb.rewards) and ta.succeeded == tb.succeeded
