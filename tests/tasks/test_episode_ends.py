"""The episode-end readings: every suite's episodes end as its reading declares, on every path.

``terminal`` (every suite but ``sim-authors`` and ``sim-fixedhorizon``): an episode ends at its first
success, a terminal state. ``fixed-horizon`` (``sim-authors``, the authors' code, whose ``done`` is
always False, and ``sim-fixedhorizon``, ``sim`` under that episode end alone): every episode runs its
50 steps, never in a terminal state; success is the last step's, the insertion step the first
success. Checked with the expert (pi_H aimed at the true goal, which succeeds) and a controller that
never inserts, on the rollouts, the dm_env, the gymnasium env, the demonstrations and the replay rows
training learns from; no physics is mocked.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tasks import controllers, episode, suites
from tasks.env import PegInHoleEnv
from tasks.episode import FIXED_HORIZON, MAX_STEPS, TERMINAL, EpisodeFrame, draw_episode
from tasks.rollout import run_episodes

TASK = 40
"""The first test task of the ``sim`` suites."""


class _Hover:
    """A controller that never inserts: it holds the peg above the hole (a zero displacement)."""

    def reset(self, task_ids):
        pass

    def act(self, obs, step):
        return np.zeros_like(obs)


class _ExpertThenLift:
    """The expert until step ``lift_at``, then straight up: inserted once, out again at the end."""

    def __init__(self, goal: np.ndarray, lift_at: int) -> None:
        self.expert, self.lift_at = controllers.ExpertPolicy(goal), lift_at

    def reset(self, task_ids):
        self.expert.reset(task_ids)

    def act(self, obs, step):
        if step < self.lift_at:
            return self.expert.act(obs, step)
        return np.tile([0.0, 0.0, controllers.ACTION_LIMIT], (len(obs), 1))


def _expert_episode(name: str, seed: int = 3):
    """The expert's rollout (serial ``run_episodes``, the demonstrations' path) on one reset of TASK."""
    suite = suites.load(name, "test")
    spec = suite.spec(TASK)
    init = draw_episode(spec, np.random.default_rng(seed))
    goal = EpisodeFrame([spec], [init]).true_goal_state()
    traj = run_episodes([TASK], [spec], [init], controllers.ExpertPolicy(goal), batched=False)[0]
    return spec, init, goal, traj


def test_only_sim_authors_and_its_twin_run_the_fixed_horizon_and_every_task_carries_its_suites_reading():
    fixed = [n for n in suites.names() if suites.info(n).episode_end == FIXED_HORIZON]
    assert fixed == ["sim-authors", "sim-fixedhorizon"]
    for name in suites.names():
        for split in ("train", "test") if suites.info(name).trains else ("test",):
            suite = suites.load(name, split, 0)
            assert suite.episode_end == suites.info(name).episode_end
            assert {suite.spec(t).episode_end for t in suite} == {suite.episode_end}
            assert {suite.spec(t).terminate_on_success for t in suite} == {suite.episode_end == TERMINAL}


def test_the_one_decision_and_its_errors():
    assert episode.ends_at_success(TERMINAL) and not episode.ends_at_success(FIXED_HORIZON)
    assert set(episode.EPISODE_ENDS) == {TERMINAL, FIXED_HORIZON}
    with pytest.raises(ValueError, match="unknown episode-end reading 'never'"):
        episode.ends_at_success("never")
    with pytest.raises(ValueError, match="unknown episode-end reading"):
        suites.SuiteInfo("x", suites.SUITES["sim"].build, trained_on="x", episode_end="sometimes")


def test_a_successful_sim_authors_episode_runs_to_step_50_and_a_sim_one_ends_at_its_success():
    _, _, _, sim = _expert_episode("sim")
    assert sim.succeeded and sim.terminal and len(sim) == sim.insertion_step < MAX_STEPS
    assert sim.terminals().tolist() == [0.0] * (len(sim) - 1) + [1.0]
    _, _, _, authors = _expert_episode("sim-authors")
    assert len(authors) == MAX_STEPS and not authors.terminal and not authors.terminals().any()
    assert authors.succeeded and authors.success[-1] and authors.insertion_step < MAX_STEPS
    # The same task and reset under the terminal reading: the same episode, cut at its first success.
    spec, init, goal, _ = _expert_episode("sim-authors")
    cut = dataclasses.replace(spec, episode_end=TERMINAL)
    short = run_episodes([TASK], [cut], [init], controllers.ExpertPolicy(goal), batched=False)[0]
    assert len(short) == authors.insertion_step and short.terminal
    np.testing.assert_array_equal(short.obs, authors.obs[: len(short)])
    np.testing.assert_array_equal(short.rewards, authors.rewards[: len(short)])


@pytest.mark.parametrize("batched", [True, False])
def test_sim_authors_runs_50_steps_whatever_happens(batched):
    suite = suites.load("sim-authors", "test")
    trajs = suite.sampler(seed=1, batched=batched).rollouts([TASK, TASK + 1], _Hover())
    assert [len(t) for t in trajs] == [MAX_STEPS] * 2 and not any(t.terminal for t in trajs)
    assert not any(t.succeeded for t in trajs) and all(t.insertion_step is None for t in trajs)
    spec, init, goal, _ = _expert_episode("sim-authors")
    expert = run_episodes([TASK], [spec], [init], controllers.ExpertPolicy(goal), batched=False)[0]
    lifted = run_episodes(
        [TASK], [spec], [init], _ExpertThenLift(goal, expert.insertion_step), batched=batched
    )
    (out,) = lifted
    # Inserted once and pulled out again: the insertion step is the first success, the score the last step's.
    assert len(out) == MAX_STEPS and out.insertion_step == expert.insertion_step
    assert out.success.any() and not out.success[-1] and not out.succeeded and not out.terminal


def test_the_dm_env_the_gymnasium_env_and_the_rollouts_agree_on_the_fixed_horizon():
    gym_env = pytest.importorskip("tasks.gym_env")
    suite = suites.load("sim-authors", "test")
    spec = suite.spec(TASK)
    env = PegInHoleEnv(spec, 7)
    ts = env.reset()
    goal = env.expert_goal()[None]
    init = env.task.init
    policy = controllers.ExpertPolicy(goal)
    policy.reset([TASK])
    states, discounts, k = [ts.observation["state"]], [], 0
    while not ts.last():
        ts = env.step(policy.act(ts.observation["state"][None], k)[0])
        states.append(ts.observation["state"])
        discounts.append(ts.discount)
        k += 1
    assert k == MAX_STEPS and discounts == [1.0] * MAX_STEPS and env.last_info["success"]
    insertion = env.last_info["insertion_step"]
    traj = run_episodes([TASK], [spec], [init], controllers.ExpertPolicy(goal), batched=True)[0]
    np.testing.assert_array_equal(np.array(states), np.concatenate([traj.obs, traj.next_obs[-1:]]))
    assert traj.insertion_step == insertion < MAX_STEPS and traj.succeeded and not traj.terminal
    gym = gym_env.make("sim-authors", "test", TASK, privileged_info=True, scale=1.0)
    obs, info = gym.reset(seed=7)
    policy = controllers.ExpertPolicy(info["true_goal_state"][None])
    policy.reset([TASK])
    seen, ends = [obs], []
    for k in range(MAX_STEPS):
        obs, _, terminated, truncated, info = gym.step(policy.act(obs[None], k)[0])
        seen.append(obs)
        ends.append((terminated, truncated))
    assert ends == [(False, False)] * (MAX_STEPS - 1) + [(False, True)]
    assert info["success"] and info["insertion_step"] == insertion
    np.testing.assert_array_equal(np.array(seen), np.array(states))


def test_a_sim_env_episode_ends_at_its_success_in_both_envs():
    gym_env = pytest.importorskip("tasks.gym_env")
    gym = gym_env.make("sim", "test", TASK, privileged_info=True, scale=1.0)
    obs, info = gym.reset(seed=7)
    policy = controllers.ExpertPolicy(info["true_goal_state"][None])
    policy.reset([TASK])
    for k in range(MAX_STEPS):
        obs, _, terminated, truncated, info = gym.step(policy.act(obs[None], k)[0])
        if terminated or truncated:
            break
    assert terminated and not truncated and info["insertion_step"] == k + 1 < MAX_STEPS


@pytest.mark.parametrize("name", ["sim", "sim-authors", "sim-fixedhorizon"])
def test_demonstrations_and_replay_rows_follow_the_suite_reading(name):
    """The demonstration (the TEN's first context, a demo buffer's rows) ends as the reading says, and
    the replay's done column is set only at a terminal state: never on ``fixed-horizon`` steps."""
    from agents.mrpl import transition_rows
    from agents.replay import COLUMNS

    suite = suites.load(name, "test")
    demo = suite.demonstration(TASK)
    assert demo.succeeded
    done = transition_rows(demo, residual=True)[:, COLUMNS["done"]][:, 0]
    if suite.episode_end == FIXED_HORIZON:
        assert len(demo) == MAX_STEPS and not demo.terminal and not done.any()
    else:
        assert len(demo) == demo.insertion_step and demo.terminal
        assert done.tolist() == [0.0] * (len(demo) - 1) + [1.0]
        np.testing.assert_array_equal(done, demo.success.astype(float))  # as before the readings


def test_sim_fixedhorizon_is_sim_under_the_fixed_horizon_alone():
    """The termination study's suite: ``sim``'s tasks, reward and per-reset noise, trained on itself,
    a reading of ``sim``; only the episode end differs, which every task carries."""
    entry = suites.info("sim-fixedhorizon")
    assert entry.trains and entry.reward == episode.ESTIMATED and entry.knows_tasks
    assert entry.tags == (suites.reading_of("sim"),) and "sim-fixedhorizon" in suites.readings("sim")
    for split in ("train", "test"):
        sim, twin = suites.load("sim", split, 0), suites.load("sim-fixedhorizon", split, 0)
        assert sim.task_ids == twin.task_ids and twin.episode_end == FIXED_HORIZON
        for t in sim:
            assert _fields(twin.spec(t)) == {**_fields(sim.spec(t)), "episode_end": FIXED_HORIZON}


def _fields(spec) -> dict:
    """A task's fields as comparable values (specs and pegs compare by identity): the peg by its
    name, clearance and cross-section."""
    out = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec) if f.name != "peg"}
    pieces = tuple(np.asarray(piece).tobytes() for piece in spec.peg.pieces)
    return {**out, "peg": (spec.peg.name, spec.peg.clearance, pieces)}


@pytest.mark.parametrize("batched", [True, False])
def test_sim_fixedhorizon_runs_50_steps_and_reads_success_at_the_last_while_sim_ends_at_its_first(batched):
    """The expert inserts and then lifts the peg out: on ``sim`` the episode ends at the insertion (a
    success); on ``sim-fixedhorizon`` the same task and reset run on to step 50 and fail (the peg is out
    at the last step), with the insertion step still the first success."""
    spec, init, goal, _ = _expert_episode("sim-fixedhorizon")
    sim_spec = suites.load("sim", "test").spec(TASK)
    expert = run_episodes([TASK], [sim_spec], [init], controllers.ExpertPolicy(goal), batched=False)[0]
    lift = expert.insertion_step
    (cut,) = run_episodes([TASK], [sim_spec], [init], _ExpertThenLift(goal, lift), batched=batched)
    assert len(cut) == lift < MAX_STEPS and cut.succeeded and cut.terminal
    (out,) = run_episodes([TASK], [spec], [init], _ExpertThenLift(goal, lift), batched=batched)
    assert len(out) == MAX_STEPS and not out.terminal and not out.terminals().any()
    assert out.insertion_step == lift and out.success.any() and not out.success[-1] and not out.succeeded
    np.testing.assert_array_equal(out.obs[:lift], cut.obs)
    twin = suites.load("sim-fixedhorizon", "test")
    trajs = twin.sampler(seed=1, batched=batched).rollouts([TASK], _Hover())
    assert [len(t) for t in trajs] == [MAX_STEPS] and not trajs[0].succeeded
