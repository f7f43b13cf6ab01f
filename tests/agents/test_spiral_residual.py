"""MRPL-Spiral and the spiral continued across trials (agents/spiral_residual.py, agents/probe_baselines.py).

What can fail here: the residual acts only while the spiral approaches the board and the replay
stores, on the other rows, the residual that was drawn; the stored base is the one the rollout
added; after a failed trial the next search is finer and turned, after a success it is the same
search again; the trials variant aims at the successful trials' mean end state; and the method is
not privileged (the gate tests of MRPL-DemoGoal run on it too, in test_demogoal.py).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_demogoal import TINY, _sampler

import agents
from agents.mrpl import TCRPPolicy, transition_rows
from agents.privileged import LATENT_UNIT, end_estimate
from agents.probe_baselines import FINE_SEARCH, GOLDEN_ANGLE, SearchPlan, SpiralConfig, SpiralPolicy
from agents.replay import COLUMNS
from agents.spiral_residual import SpiralBase, spiral_goals
from tasks import controllers, suites
from tasks.scene import HOLE_DEPTH


@pytest.fixture(scope="module")
def sim():
    return suites.load("sim", "train", 0), suites.load("sim", "test", 0)


def test_registration():
    for name in ("mrpl-spiral", "mrpl-spiral-trials"):
        info = agents.registry.info(name)
        assert not info.privileged and info.uses_demonstration and info.trains
        assert agents.recipe_of(name) == "mrpl-spiral"
    info = agents.registry.info("he-spiral-trials")
    assert not info.privileged and not info.trains and info.uses_demonstration


def test_the_residual_acts_only_while_the_spiral_approaches(sim):
    """The executed action is the spiral's alone on the rows where the spiral is not approaching;
    where it approaches, the residual only hastens the descent (the spiral's sideways move, a z no
    higher than the spiral's and no deeper than ``approach_press_max`` below the peg or the hover
    height). Every replay row stores the residual that was drawn: u = executed - base."""
    train = sim[0]
    agent = agents.make("mrpl-spiral", seed=0, **TINY)
    press_max = agent.config.approach_press_max
    sampler = _sampler(train, 0, tasks=2)
    z = {t: torch.tensor([0.5, -0.3]) for t in sampler.task_ids}
    policy = TCRPPolicy(agent, z, torch.Generator().manual_seed(0), deterministic=False)
    trajectories = sampler.rollouts(sampler.task_ids, policy, 1)
    bases = policy.row_bases(trajectories)
    replay = SpiralBase(spiral_goals(torch.stack([z[t] for t in sampler.task_ids])))
    replay.reset(sampler.task_ids)
    hover = HOLE_DEPTH + replay.config.surface_uncertainty
    limit = controllers.ACTION_LIMIT
    opened = closed = hastened = 0
    for step in range(max(len(t) for t in trajectories)):
        obs = np.stack([t.obs[min(step, len(t) - 1)] for t in trajectories])
        spiral = np.clip(replay.act(obs, step), -limit, limit)
        replay.executed(np.stack([t.actions[min(step, len(t) - 1)] for t in trajectories]))
        for i, t in enumerate(trajectories):
            if step >= len(t):
                continue
            sent = t.actions[step]
            if replay.gate[i]:
                opened += 1
                np.testing.assert_allclose(sent[:2], spiral[i, :2], atol=1e-12)
                deepest = max(min(obs[i, 2], hover) - press_max - obs[i, 2], -limit)
                assert deepest - 1e-12 <= sent[2] <= spiral[i, 2] + 1e-12
                hastened += sent[2] < spiral[i, 2] - 1e-6
            else:
                closed += 1
                np.testing.assert_allclose(sent, spiral[i], atol=1e-9)
    assert opened > 0 and closed > 0 and hastened > 0
    rows = transition_rows(trajectories[0], residual=True, base=bases[0])
    np.testing.assert_allclose(rows[:, COLUMNS["base"]], bases[0])
    np.testing.assert_allclose(rows[:, COLUMNS["action"]], trajectories[0].actions - bases[0])


def test_a_failed_trial_makes_the_next_search_finer_and_turned(sim):
    test = sim[1]
    task = test.task_ids[0]
    goal = controllers.demonstration_goal(test.demonstration(task))
    trial = test.sampler(0, threads=1).rollouts([task], SpiralPolicy(SpiralConfig(), {task: goal}), 1)[0]
    failed = type(trial)(
        trial.task_id, trial.obs, trial.actions, trial.rewards, trial.next_obs, np.zeros_like(trial.success)
    )
    succeeded = type(trial)(
        trial.task_id, trial.obs, trial.actions, trial.rewards, trial.next_obs, np.ones_like(trial.success)
    )
    assert SearchPlan().after(failed) == SearchPlan(GOLDEN_ANGLE, FINE_SEARCH)
    assert SearchPlan(GOLDEN_ANGLE, FINE_SEARCH).after(failed) == SearchPlan(2 * GOLDEN_ANGLE, FINE_SEARCH)
    assert SearchPlan(1.0, FINE_SEARCH).after(succeeded) == SearchPlan(1.0, FINE_SEARCH)
    for bad in (dict(scale=0.0), dict(scale=1.5), dict(rotation=float("nan"))):
        with pytest.raises(ValueError, match="SearchPlan"):
            SearchPlan(**bad)
    # the finer spiral lays out points FINE_SEARCH as far apart along a pitch FINE_SEARCH as wide
    coarse, fine = SpiralPolicy(SpiralConfig(), {}), SpiralPolicy(SpiralConfig(), {})
    coarse.start(goal[None], SearchPlan())
    fine.start(goal[None], SearchPlan(0.0, FINE_SEARCH))
    assert fine._pitch == pytest.approx(FINE_SEARCH * coarse._pitch)
    assert fine._arc_step == pytest.approx(FINE_SEARCH * coarse._arc_step)


def test_the_trials_baseline_starts_as_the_spiral_and_searches_finer_after_a_failure(sim):
    test = sim[1]
    spiral, trials = agents.make("he-spiral"), agents.make("he-spiral-trials")
    elsewhere = 0
    for task in test.task_ids:
        demo = test.demonstration(task)
        a = test.sampler(4, threads=1).rollouts([task], spiral.adapter(task, demo).policy(), 1)[0]
        adapter = trials.adapter(task, demo)
        b = test.sampler(4, threads=1).rollouts([task], adapter.policy(), 1)[0]
        np.testing.assert_array_equal(a.actions, b.actions)  # trial 0 is HE-Spiral's
        failed = type(b)(b.task_id, b.obs, b.actions, b.rewards, b.next_obs, np.zeros_like(b.success))
        adapter.observe(failed)
        assert adapter._plan == SearchPlan(GOLDEN_ANGLE, FINE_SEARCH)
        c = test.sampler(4, threads=1).rollouts([task], adapter.policy(), 1)[0]
        n = min(len(a), len(c))
        elsewhere += not np.array_equal(a.actions[:n], c.actions[:n])  # the same reset, searched finer
        if elsewhere:
            break
    assert elsewhere > 0


def test_the_trials_variant_aims_at_the_mean_end_of_its_successes(sim):
    train, test = sim
    agent = agents.make("mrpl-spiral-trials", seed=0, **TINY)
    agent.train_iteration(_sampler(train, 0, tasks=2))
    task = test.task_ids[0]
    demo = test.demonstration(task)
    adapter = agent.adapter(task, demo)
    first = adapter.latent()
    np.testing.assert_allclose(
        first.numpy(), -controllers.demonstration_goal(demo)[:2] * LATENT_UNIT, atol=1e-3
    )
    trial = test.sampler(1, threads=1).rollouts([task], adapter.policy(), 1)[0]
    adapter.observe(trial)
    if trial.succeeded:
        expected = torch.stack([first, end_estimate(trial)]).mean(0)
        assert torch.allclose(adapter.latent(), expected)
    else:
        assert torch.equal(adapter.latent(), first) and adapter._plan.rotation == GOLDEN_ANGLE
    plain = agents.make("mrpl-spiral", seed=0, **TINY)
    plain.load_state_dict(agent.state_dict())
    still = plain.adapter(task, demo)
    still.observe(trial)
    assert torch.equal(still.latent(), first) and still._plan == SearchPlan()


def test_the_shipped_bound_is_the_one_its_sweep_chose():
    """``approach_press_max`` is the row ``tools/tune_spiral_descent.py`` marked chosen."""
    import csv
    from pathlib import Path

    from agents.mrpl_config import SpiralResidualConfig

    sweep = Path(__file__).resolve().parents[2] / "results" / "spiral_residual_tuning" / "sim-train.csv"
    chosen = [row for row in csv.DictReader(sweep.open()) if row["chosen"] == "1"]
    assert len(chosen) == 1
    assert float(chosen[0]["press_max_mm"]) * 1e-3 == pytest.approx(SpiralResidualConfig.approach_press_max)
