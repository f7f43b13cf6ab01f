"""evaluate(): zero-shot scores of a plain Policy per task, seeded and deterministic."""

import numpy as np
import pytest

from tasks import controllers, suites
from tasks.evaluate import Evaluation, evaluate

TASKS = [40, 43, 52]


@pytest.fixture(scope="module")
def sim_test():
    return suites.load("sim", "test")


def test_same_seed_same_scores_and_they_are_the_sampler_rollouts(sim_test):
    a = evaluate(controllers.HandEngineeredPolicy(), sim_test, episodes=3, seed=4, task_ids=TASKS)
    b = evaluate(controllers.HandEngineeredPolicy(), sim_test, episodes=3, seed=4, task_ids=TASKS)
    assert isinstance(a, Evaluation) and a == b
    assert list(a.per_task) == TASKS and all(s.episodes == 3 for s in a.per_task.values())
    # The scores are those of the suite's sampler, whether it steps batched or serially.
    trajs = sim_test.sampler(4, batched=False).rollouts(TASKS, controllers.HandEngineeredPolicy(), 3)
    assert a == evaluate(controllers.HandEngineeredPolicy(), sim_test, 3, 4, TASKS, batched=False)
    for k, t in enumerate(TASKS):
        own = trajs[3 * k : 3 * k + 3]
        assert a.per_task[t].mean_return == pytest.approx(np.mean([tr.episode_return for tr in own]), abs=0)
        assert a.per_task[t].success_rate == np.mean([tr.succeeded for tr in own])
        assert a.per_task[t].label == sim_test.label(t)
    assert a.success_rate == np.mean([tr.succeeded for tr in trajs])
    assert a.mean_return < 0 and str(a).startswith("sim/test, 3 episodes per task, seed 4")


def test_another_seed_draws_other_resets(sim_test):
    a = evaluate(controllers.HandEngineeredPolicy(), sim_test, 2, seed=0, task_ids=TASKS)
    b = evaluate(controllers.HandEngineeredPolicy(), sim_test, 2, seed=1, task_ids=TASKS)
    assert a.mean_return != b.mean_return


def test_the_expert_succeeds_and_beats_the_hand_engineered_controller(sim_test):
    """The expert needs each episode's true goal, which only the task oracle can aim it at."""
    expert = sim_test.oracle().expert_rollouts(sim_test.sampler(0), TASKS, 2)
    he_ng = evaluate(controllers.HandEngineeredPolicy(), sim_test, episodes=2, seed=0, task_ids=TASKS)
    assert all(t.succeeded for t in expert)
    assert np.mean([t.episode_return for t in expert]) > he_ng.mean_return


def test_every_task_by_default_and_bad_arguments(sim_test):
    full = evaluate(controllers.HandEngineeredPolicy(), suites.load("pegs14"), episodes=1, seed=0)
    assert list(full.per_task) == list(range(14)) and full.suite == "pegs14"
    with pytest.raises(ValueError, match="episodes"):
        evaluate(controllers.HandEngineeredPolicy(), sim_test, episodes=0)
    with pytest.raises(ValueError, match="distinct"):
        evaluate(controllers.HandEngineeredPolicy(), sim_test, 1, task_ids=[40, 40])
    with pytest.raises(TypeError, match="Policy"):
        evaluate(object(), sim_test, 1)
    with pytest.raises(KeyError, match="unknown task ids"):
        evaluate(controllers.HandEngineeredPolicy(), sim_test, 1, task_ids=[3])
