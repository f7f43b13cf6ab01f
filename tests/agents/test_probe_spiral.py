"""HE-Probe (the leak detector) and HE-Spiral (the practitioner's search) on the real suites.

The leak gate of issue 28: on the default suites (reward ``estimated``, -||s||) HE-Probe must do no
better than HE-NG + 0.10, and on ``sim-authors`` (the authors' ``true-distance`` reward) it must
insert on >= 95 % of episodes: the reward leaks the goal there and nowhere else. HE-Spiral's floor
was measured on the same fixed seeds (see each test). No learning; a few tasks and episodes each.
"""

from __future__ import annotations

import numpy as np
import pytest

import agents
from agents import registry
from agents.probe_baselines import ProbeConfig, ProbePolicy, SpiralConfig, least_squares_goal, spiral_point
from benchmark.analysis import methods
from tasks import suites
from tasks.controllers import HandEngineeredPolicy, pi_h
from tasks.episode import EpisodeFrame
from tasks.policy import Policy, reward_observer
from tasks.rollout import rollouts_together, run_episodes

LEAK_MARGIN = 0.10
"""The gate: HE-Probe's zero-trial success at most HE-NG's plus this on every default suite."""


def _success(trajectories) -> float:
    return float(np.mean([t.succeeded for t in trajectories]))


def _zero_trial(method: str, suite: suites.Suite, tasks, episodes: int, seed: int) -> list:
    """Each task's zero-trial policy from the registered method's adapter (with the demonstration
    when it reads one), all stepped as one rollout, task k from ``suite.sampler(seed + k)``."""
    agent = agents.make(method)
    requests = []
    for k, task in enumerate(tasks):
        demo = suite.demonstration(task) if agent.uses_demonstration else None
        requests.append((suite.sampler(seed + k), [task], agent.adapter(task, demo).policy(), episodes))
    return [t for group in rollouts_together(requests) for t in group]


def test_registrations_learn_nothing_and_are_not_privileged() -> None:
    for name, display, demo in (("he-probe", "HE-Probe", False), ("he-spiral", "HE-Spiral", True)):
        info = registry.info(name)
        assert (info.trains, info.privileged, info.uses_demonstration) == (False, False, demo)
        assert info.builtin and methods.display_name(name) == display
        assert name in methods.STYLES and methods.marker(name) != methods.marker("no-such-method")
        agent = agents.make(name)
        assert agent.train_iteration(None) == {} and agent.state_dict() == {}
    assert methods.color("he-spiral") != methods.color("he-probe")
    assert methods.marker("he-spiral") != methods.marker("he-probe")
    assert methods.sort_methods(["he-probe", "he-spiral"]) == ["he-spiral", "he-probe"]
    with pytest.raises(ValueError, match="demonstration"):
        agents.make("he-spiral").adapter(40, None)
    probe = agents.make("he-probe").adapter(40, None).policy()
    assert isinstance(probe, Policy) and reward_observer(probe) is not None
    assert (
        reward_observer(agents.make("he-spiral").adapter(40, suites.load("sim").demonstration(40)).policy())
        is None
    )


def test_least_squares_places_a_true_distance_goal_exactly_and_an_estimated_one_at_the_origin() -> None:
    rng = np.random.default_rng(0)
    goal = rng.uniform(-0.003, 0.003, (5, 3))
    states = rng.uniform(-0.02, 0.02, (5, 6, 3))
    true_distance = -np.linalg.norm(states - goal[:, None], axis=2)
    np.testing.assert_allclose(least_squares_goal(states, true_distance), goal, atol=1e-12)
    estimated = -np.linalg.norm(states, axis=2)  # r = -||s||: the origin explains it exactly
    np.testing.assert_allclose(least_squares_goal(states, estimated), 0.0, atol=1e-12)
    # coplanar states cannot place it: refused where the moves are chosen
    with pytest.raises(ValueError, match="coplanar"):
        ProbeConfig(probe_moves=((0.001, 0, 0), (0, 0.001, 0), (-0.001, 0, 0), (0, -0.001, 0)))
    with pytest.raises(ValueError, match="within"):
        ProbeConfig(probe_moves=((0.003, 0, 0), (0, 0.001, 0), (0, 0, 0.001), (0.001, 0.001, 0)))


def test_he_probe_reads_the_true_goal_from_the_authors_reward() -> None:
    """On ``sim-authors`` the goal it aims at after the probes is the episode's true goal (privileged,
    read here only to check it), exact to float precision; it then inserts."""
    suite = suites.load("sim-authors", "test")
    assert suite.reward == "true-distance"
    sampler = suite.sampler(0)
    rows, specs, inits = sampler._draw(suite.task_ids[:4], 2)
    policy = ProbePolicy(ProbeConfig())
    trajectories = run_episodes(rows, specs, inits, policy)
    np.testing.assert_allclose(policy.goal, EpisodeFrame(specs, inits).true_goal_state(), atol=1e-9)
    assert all(t.succeeded for t in trajectories)


def test_leak_gate_he_probe_is_no_better_than_he_ng_on_the_default_suites() -> None:
    """Measured with the paper's reward (``estimated``) on these resets: HE-Probe and HE-NG 0.27 /
    0.27 on the sim tasks below, 0.11 / 0.11 on pegs14 (the probes only delay pi_H at the assumed
    goal). On the authors' reward the same probes insert on every episode (the next test)."""
    for name, tasks, episodes in (("sim", slice(0, 10), 3), ("pegs14", slice(0, 14), 2)):
        suite = suites.load(name, "test")
        assert suite.reward == "estimated"
        ids = suite.task_ids[tasks]
        probe = _success(_zero_trial("he-probe", suite, ids, episodes, 100))
        he_ng = _success(_zero_trial("he-ng", suite, ids, episodes, 100))
        assert probe <= he_ng + LEAK_MARGIN, f"{name}: he-probe {probe:.2f} vs he-ng {he_ng:.2f}"


def test_leak_gate_he_probe_inserts_on_the_authors_task() -> None:
    """Measured on these resets: HE-Probe 1.00, HE-NG 0.13 (0.15 on all 20 test tasks)."""
    suite = suites.load("sim-authors", "test")
    ids = suite.task_ids[:10]
    trajectories = _zero_trial("he-probe", suite, ids, 3, 100)
    assert _success(trajectories) >= 0.95
    # pi_H at the assumed goal does not, on the same resets: the insertions are the leak's
    he_ng = _zero_trial("he-ng", suite, ids, 3, 100)
    assert _success(he_ng) <= _success(trajectories) - 0.5


def test_he_spiral_beats_he_dg_and_meets_its_floor_on_sim() -> None:
    """Measured on these resets (first 10 sim test tasks, 3 episodes each): HE-Spiral 1.00, HE-DG 0.57."""
    suite = suites.load("sim", "test")
    ids = suite.task_ids[:10]
    spiral = _zero_trial("he-spiral", suite, ids, 3, 200)
    he_dg = _zero_trial("he-dg", suite, ids, 3, 200)
    assert _success(spiral) >= 0.85
    assert _success(spiral) >= _success(he_dg) + 0.2


def test_he_spiral_searches_on_the_board_where_the_demonstration_misleads_it() -> None:
    """Rows whose demonstration is off the episode's goal by more than the clearance only insert
    after finding the board and searching: they rest on it first, and move sideways on it."""
    suite = suites.load("sim", "test")
    ids = suite.task_ids[:10]
    sampler = suite.sampler(300)
    rows, specs, inits = sampler._draw(ids, 2)
    goals = {t: agents.make("he-spiral").adapter(t, suite.demonstration(t)).policy().goals[t] for t in ids}
    from agents.probe_baselines import SpiralPolicy

    policy = SpiralPolicy(SpiralConfig(), goals)
    trajectories = run_episodes(rows, specs, inits, policy)
    true = EpisodeFrame(specs, inits).true_goal_state()
    off = np.array([np.hypot(*(true[i] - goals[r])[:2]) for i, r in enumerate(rows)])
    clearance = np.array([s.peg.clearance / 2 for s in specs])
    misled = off > clearance
    assert misled.sum() >= 3
    found = ~np.isnan(policy.surface)
    assert np.all(found[misled])
    np.testing.assert_allclose(policy.surface[misled], 0.015, atol=2e-4)  # the board, found by contact
    inserted = np.array([t.succeeded for t in trajectories])
    assert inserted[misled].mean() >= 0.7


def test_spiral_points_are_an_archimedean_spiral_by_arc_length() -> None:
    pitch = 0.0005
    arc = np.arange(0, 0.04, 0.0001)
    points = spiral_point(arc, pitch)
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert np.all(chords <= 0.0001 * (1 + 1e-9))  # a chord is never longer than its arc
    np.testing.assert_allclose(
        chords[5:], 0.0001, rtol=0.02
    )  # equal arc steps, equal chords (off the centre)
    fine = spiral_point(np.linspace(0, 0.01, 100_001), pitch)  # the arc length is the curve's length
    np.testing.assert_allclose(np.linalg.norm(np.diff(fine, axis=0), axis=1).sum(), 0.01, rtol=1e-6)
    theta = np.unwrap(np.arctan2(points[1:, 1], points[1:, 0]))
    np.testing.assert_allclose(np.linalg.norm(points[1:], axis=1), pitch * theta / (2 * np.pi), atol=1e-9)
    with pytest.raises(ValueError, match="drop_depth"):
        SpiralConfig(press=0.0002, drop_depth=0.0003)


def test_he_probe_waits_for_four_rewards_before_estimating() -> None:
    """Without rewards (a loop that does not tell them) it is pi_H at the assumed goal after its probes."""
    policy = ProbePolicy(ProbeConfig())
    policy.reset([40, 41])
    obs = np.array([[0.001, 0.002, 0.02], [-0.001, 0.0, 0.021]])
    for step, move in enumerate(ProbeConfig().probe_moves):
        np.testing.assert_array_equal(policy.act(obs, step), np.broadcast_to(move, obs.shape))
    np.testing.assert_array_equal(policy.act(obs, 4), pi_h(obs, 4))
    assert isinstance(HandEngineeredPolicy(), Policy)
