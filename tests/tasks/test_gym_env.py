"""The gymnasium wrapper: the env checker, seeding, spaces, info, and agreement with the dm_env."""

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from tasks import controllers, gym_env, suites  # noqa: E402
from tasks.env import PegInHoleEnv  # noqa: E402


def _splits(name: str) -> list[str]:
    """The splits suite ``name`` has: a suite that trains has a train split too."""
    return ["train", "test"] if suites.info(name).trains else ["test"]


SUITE_SPLITS = [(name, split) for name in suites.names() for split in _splits(name)]
SCALES = {"metres": gym_env.METRES_ENV_ID, "default-scale": gym_env.ENV_ID}


@pytest.mark.parametrize("env_id", SCALES.values(), ids=SCALES.keys())
@pytest.mark.parametrize("suite,split", SUITE_SPLITS)
def test_every_suites_envs_pass_the_gymnasium_env_checker_in_both_scales(suite, split, env_id):
    task = list(suites.load(suite, split))[0]
    env = gymnasium.make(env_id, suite=suite, split=split, task_id=task)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning of the checker fails the test
        check_env(env.unwrapped)  # render check included: the spec makes an rgb_array env too
    assert env.unwrapped.scale == (1.0 if env_id == gym_env.METRES_ENV_ID else gym_env.DEFAULT_SCALE)


def test_the_metres_id_is_the_default_scale_divided_by_it():
    metres = gymnasium.make(gym_env.METRES_ENV_ID, suite="sim", split="train", task_id=0)
    scaled = gym_env.make("sim", "train", 0)
    obs_m, _ = metres.reset(seed=3)
    obs_s, _ = scaled.reset(seed=3)
    assert obs_s.tobytes() == (obs_m * gym_env.DEFAULT_SCALE).tobytes()
    assert np.all(np.abs(obs_m) < 0.05) and np.abs(obs_s).max() > 0.5  # mm in m; order one in cm
    step_m, step_s = metres.step(np.full(3, 1e-3)), scaled.step(np.full(3, 1e-3 * gym_env.DEFAULT_SCALE))
    assert step_s[1] == pytest.approx(step_m[1] * gym_env.DEFAULT_SCALE, rel=1e-9)
    assert step_s[0] == pytest.approx(step_m[0] * gym_env.DEFAULT_SCALE, rel=1e-9)
    assert np.array_equal(step_s[-1]["action"], step_m[-1]["action"])  # info stays in metres


def test_bad_scales_are_clear_errors():
    for bad in (0, -1.0, float("inf"), float("nan"), "cm", True, None):
        with pytest.raises(ValueError, match="scale must be"):
            gym_env.make("sim", "test", 40, scale=bad)


def test_registered_id_and_module_prefixed_id_build_the_same_task():
    a = gymnasium.make(gym_env.ENV_ID, suite="sim", split="train", task_id=3)
    b = gymnasium.make(f"tasks.gym_env:{gym_env.ENV_ID}", suite="sim", split="train", task_id=3)
    assert a.unwrapped.label == b.unwrapped.label == suites.load("sim", "train").label(3)
    assert np.array_equal(a.reset(seed=1)[0], b.reset(seed=1)[0])


@pytest.mark.parametrize("scale", [1.0, gym_env.DEFAULT_SCALE, 1000.0])
def test_spaces_are_the_state_and_the_clipped_displacement_in_the_envs_scale(scale):
    env = gym_env.make("sim", "test", 41, scale=scale).unwrapped
    assert env.observation_space.shape == (3,) and env.observation_space.dtype == np.float64
    assert np.all(env.observation_space.high == gym_env.STATE_BOUND * scale)
    assert np.all(env.action_space.low == -controllers.ACTION_LIMIT * scale)
    assert np.all(env.action_space.high == controllers.ACTION_LIMIT * scale)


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
    assert np.array_equal(dm.reset().observation["state"] * gym_env.DEFAULT_SCALE, a)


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


@pytest.mark.parametrize("scale", [1.0, gym_env.DEFAULT_SCALE])
def test_an_expert_episode_terminates_with_success_and_a_blocked_one_truncates(scale):
    env = gym_env.make("sim", "test", 44, privileged_info=True, scale=scale)
    obs, info = env.reset(seed=2)
    assert obs.shape == (3,) and {"true_rel_pos", "true_goal_state", "grasp_error"} <= set(info)
    goal, k, total = info["true_goal_state"], 0, 0.0  # info is in metres in either scale
    while True:
        action = controllers.pi_h(obs / scale, k, goal) * scale
        obs, reward, terminated, truncated, info = env.step(action)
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
        _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0, controllers.ACTION_LIMIT * scale]))
        assert not terminated and truncated == (k == 49)
    assert not info["success"] and info["insertion_step"] is None


@pytest.mark.parametrize("scale", [1.0, gym_env.DEFAULT_SCALE])
def test_gym_steps_are_the_dm_env_steps_in_the_envs_scale(scale):
    """The dm_env receives the action divided by the scale; the state and reward come back times it."""
    spec = suites.load("sim", "test").spec(47)
    env = gym_env.make("sim", "test", 47, privileged_info=True, scale=scale)
    dm = PegInHoleEnv(spec, 9)
    obs, _ = env.reset(seed=9)
    ts = dm.reset()
    for k in range(8):
        a = (controllers.pi_h(obs / scale, k) + 0.003 * (k % 2)) * scale
        obs, reward, *_, info = env.step(a)
        ts = dm.step(a / scale)
        assert obs.tobytes() == (ts.observation["state"] * scale).tobytes() and reward == ts.reward * scale
        assert np.array_equal(info["action"], dm.last_info["action"])
        assert np.array_equal(info["true_rel_pos"], dm.last_info["true_rel_pos"])


def test_bad_arguments_are_clear_errors():
    with pytest.raises(KeyError, match="no task 3"):
        gym_env.make("sim", "test", 3)
    with pytest.raises(KeyError, match="unknown suite"):
        gym_env.make("nope", "test", 0)
    with pytest.raises(TypeError, match="task_id"):
        gymnasium.make(gym_env.ENV_ID, suite="sim")
