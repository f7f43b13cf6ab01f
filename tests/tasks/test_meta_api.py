"""The Meta-World-style task API: task sets per suite, set_task on one env, the demonstrations beside
the tasks, the privileged opt-in, and one clear error for each kind of bad input. (That its env
steps the rollouts' numbers is in test_episode_paths.py.)"""

import pickle
import warnings

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from tasks import suites  # noqa: E402
from tasks.gym_env import DEFAULT_SCALE, PRIVILEGED_KEYS  # noqa: E402
from tasks.meta_api import MetaBenchmark, Task  # noqa: E402


@pytest.mark.parametrize("name", suites.names())
def test_train_tasks_are_the_training_suites_and_test_tasks_the_suites_own(name):
    bench = MetaBenchmark(name)
    trained_on = suites.info(name).trained_on
    assert [t.task_id for t in bench.train_tasks] == list(suites.load(trained_on, "train"))
    assert [t.task_id for t in bench.test_tasks] == list(suites.load(name, "test"))
    assert {(t.suite, t.split) for t in bench.train_tasks} == {(trained_on, "train")}
    assert {(t.suite, t.split) for t in bench.test_tasks} == {(name, "test")}
    test = suites.load(name, "test")
    assert [t.label for t in bench.test_tasks] == [test.label(t) for t in test]
    assert bench.task("test", bench.test_tasks[-1].task_id) == bench.test_tasks[-1]


@pytest.mark.parametrize("scale", [1.0, DEFAULT_SCALE])
@pytest.mark.parametrize("name", suites.names())
def test_every_suites_task_set_envs_pass_the_gymnasium_env_checker(name, scale):
    bench = MetaBenchmark(name, scale=scale)
    for split in ("train", "test"):
        env = bench.make_env(split)
        env.set_task(bench.tasks(split)[0])
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            # Alternative render modes need a registered spec; the task-set env has none (its render
            # is the single-task env's, which the single-task checker test renders).
            check_env(env, skip_render_check=True)


@pytest.mark.parametrize("scale", [1.0, DEFAULT_SCALE])
def test_the_demonstration_is_the_suites_in_the_envs_scale_with_its_context_rows(scale):
    task = MetaBenchmark("pegs14", scale=scale).test_tasks[3]
    demo, raw = task.demonstration, suites.load("pegs14", "test").demonstration(3)
    assert demo.succeeded and len(demo) == len(raw)
    for key in ("obs", "actions", "rewards", "next_obs"):
        assert getattr(demo, key).tobytes() == (getattr(raw, key) * scale).tobytes(), key
    assert np.array_equal(demo.success, raw.success)
    assert task.context.shape == (len(demo), 10)
    assert task.context.tobytes() == demo.transitions().tobytes()
    assert not set(PRIVILEGED_KEYS) & set(demo.info)  # no privileged quantity without the opt-in
    assert np.array_equal(demo.info["peak_force"], raw.info["peak_force"])


def test_the_privileged_opt_in_reaches_the_env_and_the_demonstrations():
    plain, opted = MetaBenchmark("sim"), MetaBenchmark("sim", privileged_info=True)
    assert "true_rel_pos" in opted.test_tasks[0].demonstration.info
    assert "true_rel_pos" not in plain.test_tasks[0].demonstration.info
    infos = []
    for bench in (plain, opted):
        env = bench.make_env("test")
        env.set_task(bench.test_tasks[0])
        _, info = env.reset(seed=0)
        infos.append((info, env.step(np.zeros(3))[-1]))
    for info in infos[0]:
        assert not set(PRIVILEGED_KEYS) & set(info)
    for info in infos[1]:
        assert set(PRIVILEGED_KEYS) <= set(info)
    demo = opted.test_tasks[0].demonstration
    assert (
        demo.info["true_rel_pos"].tobytes()
        == suites.load("sim", "test").demonstration(40).info["true_rel_pos"].tobytes()
    )  # info stays in metres (SI) in every scale


def test_set_task_switches_the_task_at_the_next_reset_and_tasks_are_values():
    bench = MetaBenchmark("pegs14")
    env = bench.make_env("test")
    first, other = bench.test_tasks[0], bench.test_tasks[12]
    env.set_task(first)
    env.reset(seed=1)
    env.step(np.zeros(3))
    env.set_task(other)  # mid-episode: the episode ends here
    with pytest.raises(RuntimeError, match=r"takes effect at a reset: call reset\(\) before step\(\)"):
        env.step(np.zeros(3))
    obs, _ = env.reset(seed=1)
    assert env.task == other and env.label == other.label == suites.load("pegs14").label(12)
    spec = suites.load("pegs14").spec(12)
    assert (env.dm_env.spec.label, env.dm_env.spec.hole_error) == (spec.label, spec.hole_error)
    env.set_task(first)  # back to a task this env ran: the same reset as a fresh env's
    fresh = bench.make_env("test")
    fresh.set_task(first)
    assert env.reset(seed=1)[0].tobytes() == fresh.reset(seed=1)[0].tobytes()
    copy = pickle.loads(pickle.dumps(other))  # a value, as a sampler process would receive it
    assert copy == other and copy.demonstration.obs.tobytes() == other.demonstration.obs.tobytes()
    env.set_task(copy)


def test_bad_input_is_one_clear_error():
    bench = MetaBenchmark("sim")
    train_env, test_env = bench.make_env("train"), bench.make_env("test")
    with pytest.raises(KeyError, match="unknown suite 'nope'"):
        MetaBenchmark("nope")
    with pytest.raises(ValueError, match="scale must be"):
        MetaBenchmark("sim", scale=0)
    with pytest.raises(ValueError, match="suite_seed must be an int"):
        MetaBenchmark("sim", suite_seed="0")
    with pytest.raises(KeyError, match="split must be one of"):
        bench.make_env("validation")
    with pytest.raises(KeyError, match="has no test task 3; its test task ids are 40..59"):
        bench.task("test", 3)
    with pytest.raises(KeyError, match="has no train task 40"):
        bench.task("train", 40)
    with pytest.raises(RuntimeError, match=r"set_task\(task\) before reset\(\)"):
        train_env.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"set_task\(task\) and reset\(\) before step\(\)"):
        train_env.step(np.zeros(3))
    with pytest.raises(ValueError, match="sim/test/40 is a test task; this env runs the train tasks"):
        train_env.set_task(bench.test_tasks[0])
    with pytest.raises(ValueError, match="is of benchmark 'pegs14'"):
        test_env.set_task(MetaBenchmark("pegs14").test_tasks[0])
    with pytest.raises(ValueError, match="scale 1.0"):
        test_env.set_task(MetaBenchmark("sim", scale=1.0).test_tasks[0])
    with pytest.raises(TypeError, match="set_task needs a tasks.meta_api.Task"):
        test_env.set_task(40)
    forged = Task("sim", "sim", "test", 99, "sim-circle", 0, DEFAULT_SCALE, False)
    with pytest.raises(KeyError, match="have no task sim/test/99"):
        test_env.set_task(forged)
    assert test_env.task is None  # nothing was set by the failed calls
