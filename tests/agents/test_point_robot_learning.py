"""The project's PEARL learner on oyster's point robot (``tools/point_robot_check.py``, issue 22).

The fast tests hold the evaluation's pieces to what they must be (the read-out R^2, the bounds, an
untrained agent failing the bar, determinism). The slow one reruns the shipped check (the run is
deterministic, so it reproduces the shipped curve) and asserts the issue's bar. At the budget this
CPU allowed the bar is not met (see results/point_robot/), so it is a strict expected failure: it
reports the shortfall on every slow run and turns red the day it passes.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tools.point_robot_check import (
    CheckConfig,
    ToldGoalAgent,
    agent_config,
    evaluate,
    passes,
    readout_r2,
    train_and_evaluate,
)

SLOW_ITERATIONS = CheckConfig().iterations
"""Budget of the slow check: the shipped run's (its defaults)."""


def test_readout_r2_tells_a_linear_code_from_noise() -> None:
    rng = np.random.default_rng(0)
    goals = rng.uniform(-1, 1, (100, 2))
    code = np.column_stack([goals @ np.array([[2.0, -1.0], [0.5, 3.0]]) + 0.3, rng.normal(size=(100, 3))])
    assert readout_r2(code[:80], goals[:80], code[80:], goals[80:]) == pytest.approx(1.0)
    noise = rng.normal(size=(100, 5))
    assert readout_r2(noise[:80], goals[:80], noise[80:], goals[80:]) < 0.3


def test_an_untrained_agent_fails_the_bar() -> None:
    from agents import registry
    from tasks.point_robot import draw_goals

    torch.set_num_threads(1)
    agent = registry.make("pearl", seed=0, settings=agent_config(CheckConfig()))
    row = evaluate(agent, draw_goals(), seed=0)
    assert row["goal_aware"] > row["goal_agnostic"] + 5.0  # oyster units, 20 steps
    assert row["last_return"] < row["goal_agnostic"] and row["progress"] < 0.0
    assert not passes(row)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True, reason="issue 22: progress 0.05 of the way to the optimum, R^2 -0.12 (bar 0.5, 0.8)"
)
def test_pearl_learns_the_point_robot() -> None:
    torch.set_num_threads(1)
    rows = train_and_evaluate(CheckConfig(iterations=SLOW_ITERATIONS))
    final = rows[-1]
    print(f"point robot check: {final}")
    assert final["progress"] >= 0.5, final
    assert final["r2"] >= 0.8, final


def test_the_check_is_deterministic_and_evaluation_leaves_training_alone() -> None:
    """Same seed, same rows; evaluating every iteration gives the same final row as evaluating once
    (so a shorter run reproduces the first rows of a longer one)."""
    torch.set_num_threads(1)
    often = train_and_evaluate(CheckConfig(iterations=2, updates=2, batch=8, eval_every=1))
    once = train_and_evaluate(CheckConfig(iterations=2, updates=2, batch=8, eval_every=2))
    drop = ("wall_s",)
    assert [k for k in often[-1] if k not in drop] == [k for k in once[-1] if k not in drop]
    assert {k: v for k, v in often[-1].items() if k not in drop} == {
        k: v for k, v in once[-1].items() if k not in drop
    }
    assert [r["iteration"] for r in often] == [0, 1, 2] and [r["iteration"] for r in once] == [0, 2]
    assert often[0]["r2"] != often[-1]["r2"]  # training moved the encoder


def test_the_told_goal_control_acts_and_learns_with_z_the_goal() -> None:
    """The control's z is each task's goal in collection, updates and evaluation, and its encoder
    is trained to regress that goal (so its read-out moves)."""
    from tasks.point_robot import draw_goals

    torch.set_num_threads(1)
    check = CheckConfig(iterations=1, updates=2, batch=8, eval_every=1, told_goal=True)
    goals = draw_goals()
    agent = ToldGoalAgent(agent_config(check), goals, seed=0)
    latents = agent._posterior_latents([3, 81])
    assert torch.equal(latents[3], torch.tensor(goals[3], dtype=torch.float32))
    assert torch.equal(latents[81], torch.tensor(goals[81], dtype=torch.float32))
    assert agent.told_policy(81)._z_by_task[81].tolist() == pytest.approx(goals[81].tolist())
    rows = train_and_evaluate(check)
    assert [r["iteration"] for r in rows] == [0, 1] and rows[0]["r2"] != rows[1]["r2"]
    assert all(np.isfinite(r["last_return"]) for r in rows)
