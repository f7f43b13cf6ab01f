"""The gymnasium wrapper: the env checker, seeding, spaces, info, and agreement with the dm_env."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from tasks import controllers, gym_env, suites  # noqa: E402
from tasks.env import PegInHoleEnv  # noqa: E402


@pytest.mark.parametrize("suite,split,task", [("sim", "test", 40), ("pegs14", "test", 12)])
def test_passes_the_gymnasium_env_checker(suite, split, task):
    env = gym_env.make(suite, split, task)
    check_env(env.unwrapped)  # render check included: the spec makes an rgb_array env too


def test_registered_id_and_module_prefixed_id_build_the_same_task():
    a = gymnasium.make(gym_env.ENV_ID, suite="sim", split="train", task_id=3)
    b = gymnasium.make(f"tasks.gym_env:{gym_env.ENV_ID}", suite="sim", split="train", task_id=3)
    assert a.unwrapped.label == b.unwrapped.label == suites.load("sim", "train").label(3)
    assert np.array_equal(a.reset(seed=1)[0], b.reset(seed=1)[0])


def test_spaces_are_the_state_and_the_clipped_displacement():
    env = gym_env.make("sim", "test", 41).unwrapped
    assert env.observation_space.shape == (3,) and env.observation_space.dtype == np.float64
    assert np.all(env.action_space.low == -controllers.ACTION_LIMIT)
    assert np.all(env.action_space.high == controllers.ACTION_LIMIT)


def test_reset_seed_reseeds_the_draws_and_matches_the_dm_env():
    env = gym_env.make("pegs14", "test", 5)
    a, _ = env.reset(seed=0)
    grasp_a = env.unwrapped.privileged_info()["grasp_error"]
    env.step(np.zeros(3))
    b, _ = env.reset(seed=0)
    assert np.array_equal(a, b) and np.array_equal(grasp_a, env.unwrapped.privileged_info()["grasp_error"])
    c, _ = env.reset()  # the stream continues: a new draw
    assert not np.array_equal(a, c)
    dm = PegInHoleEnv(suites.load("pegs14").spec(5), 0)
    assert np.array_equal(dm.reset().observation["state"], a)


def test_info_holds_privileged_quantities_only_with_the_opt_in():
    plain, opted = gym_env.make("sim", "test", 44), gym_env.make("sim", "test", 44, privileged_info=True)
    infos = {False: [plain.reset(seed=2)[1]], True: [opted.reset(seed=2)[1]]}
    for _ in range(3):
        infos[False].append(plain.step(np.zeros(3))[-1])
        infos[True].append(opted.step(np.zeros(3))[-1])
    for plain_info, opted_info in zip(*infos.values(), strict=True):
        assert not set(gym_env.PRIVILEGED_KEYS) & set(plain_info)
        assert set(gym_env.PRIVILEGED_KEYS) <= set(opted_info)
        assert set(opted_info) - set(plain_info) == set(gym_env.PRIVILEGED_KEYS)
    assert "success" in infos[False][-1] and "action" in infos[False][-1]


def test_an_expert_episode_terminates_with_success_and_a_blocked_one_truncates():
    env = gym_env.make("sim", "test", 44, privileged_info=True)
    obs, info = env.reset(seed=2)
    assert obs.shape == (3,) and {"true_rel_pos", "true_goal_state", "grasp_error"} <= set(info)
    goal, k, total = info["true_goal_state"], 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(controllers.pi_h(obs, k, goal))
        total += reward
        k += 1
        assert env.observation_space.contains(obs)
        assert reward == pytest.approx(-np.linalg.norm(obs))  # sim: the estimated reading
        if terminated or truncated:
            break
    assert terminated and not truncated and info["success"] and info["insertion_step"] == k < 50
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(3))
    env.reset(seed=2)
    for k in range(50):
        _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0, controllers.ACTION_LIMIT]))
        assert not terminated and truncated == (k == 49)
    assert not info["success"] and info["insertion_step"] is None


def test_gym_steps_are_the_dm_env_steps():
    spec = suites.load("sim", "test").spec(47)
    env, dm = gym_env.make("sim", "test", 47, privileged_info=True), PegInHoleEnv(spec, 9)
    obs, _ = env.reset(seed=9)
    ts = dm.reset()
    for k in range(8):
        a = controllers.pi_h(obs, k) + 0.003 * (k % 2)
        obs, reward, *_, info = env.step(a)
        ts = dm.step(a)
        assert obs.tobytes() == ts.observation["state"].tobytes() and reward == ts.reward
        assert np.array_equal(info["action"], dm.last_info["action"])
        assert np.array_equal(info["true_rel_pos"], dm.last_info["true_rel_pos"])


def test_bad_arguments_are_clear_errors():
    with pytest.raises(KeyError, match="no task 3"):
        gym_env.make("sim", "test", 3)
    with pytest.raises(KeyError, match="unknown suite"):
        gym_env.make("nope", "test", 0)
    with pytest.raises(TypeError, match="task_id"):
        gymnasium.make(gym_env.ENV_ID, suite="sim")
