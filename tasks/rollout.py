"""Rollouts of a ``tasks.policy.Policy`` on many episodes at once (implements ``agents.interface.Sampler``).

All episodes of one ``rollouts`` call start together: row i belongs to task ``task_ids[i //
episodes]`` (task-major order). Every step the policy maps the (N, 3) states to displacements,
which are clipped and executed by Algorithm 3 on every still-running episode in one call of the
executor. Episodes that ended (success on a ``terminal`` task, or 50 steps) stop stepping; their rows
are still passed to the policy, and their actions are ignored.

The episode rules (state, reward, success, termination, time limit) are those of
``tasks.episode.Episodes``, which the dm_env steps too; this module builds the simulations and
records the trajectories.

Stepping is serial (``mj_step`` per simulation) or batched (``mujoco.batch.Batch`` on several
threads, one batch per group of tasks whose models share a data layout). Both run the same
executor on the same numbers in the same order, and give bit-identical trajectories.

Randomness: the sampler owns one ``numpy.random.Generator``; each ``rollouts`` call draws the
resets of its rows from it in row order. ``state_dict`` saves the generator's state and the
env-step counter, so a resumed run continues bit-identically.

Rewards: a policy with the optional ``observe_reward(reward, step)`` (``tasks.policy``) is told
the (N,) rewards of every step it acted on, right after the step (its ended rows as with ``act``);
the rewards are those the trajectories record, so serial, batched and ``rollouts_together``
stepping tell it the same numbers.

Privileged knowledge: a rollout hands a policy its states (and, if it asks, the rewards the
trajectories record) and nothing else. The one way to roll
out on an episode's true goal is ``tasks.suites.TaskOracle.expert_rollouts``, which the runner
hands only to methods registered as privileged; it draws its rows through this sampler's
``_draw`` and steps them with ``_run``, exactly as ``rollouts`` does.
``RolloutSampler.demonstrations`` rolls the same expert out for any method, as the paper's setup
gives a demonstration of every task: it returns the trajectories only, never the goals the
expert was aimed with (``agents.demogoal`` trains on them without being privileged).
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Sequence
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from tasks import executor
from tasks.controllers import ExpertPolicy
from tasks.episode import (
    EpisodeFrame,
    EpisodeInit,
    Episodes,
    TaskSpec,
    apply_episode,
    draw_episode,
    reset_data,
)
from tasks.policy import Policy, reward_observer
from tasks.runtime import DEFAULT_RUNTIME
from tasks.scene import compile_scene
from tasks.trajectory import Trajectory


class RolloutSampler:
    """Rollouts on a fixed set of tasks, with its own seeded generator and an env-step counter.

    The task specs are private (``_tasks``): they hold each task's hole-position error, which an
    agent must not read; agents see the task ids only."""

    def __init__(
        self,
        tasks: dict[int, TaskSpec],
        task_ids: Sequence[int],
        rng: np.random.Generator,
        batched: bool = True,
        threads: int = DEFAULT_RUNTIME.sim_threads,
    ) -> None:
        unknown = [t for t in task_ids if t not in tasks]
        if unknown:
            raise KeyError(f"RolloutSampler: unknown task ids {unknown}")
        if threads < 1:
            raise ValueError(f"RolloutSampler: threads must be >= 1, got {threads}")
        self._tasks = tasks
        self.task_ids = list(task_ids)
        self.rng = rng
        self.batched = batched
        self.threads = threads
        self.env_steps = 0

    # --- Sampler interface ------------------------------------------------------------------
    def rollouts(self, task_ids: Sequence[int], policy: Policy, episodes: int = 1) -> list[Trajectory]:
        return self._run(*self._draw(task_ids, episodes), policy)

    def demonstrations(self, task_ids: Sequence[int], episodes: int = 1) -> list[Trajectory]:
        """``episodes`` demonstrations of each task, each from a fresh reset drawn from this sampler's
        generator (task-major, env steps counted, as ``rollouts``): the controller with accurate
        goal positions, pi_H aimed at each episode's true goal, which the paper's setup uses to give
        a demonstration for every task, training tasks included. Only the trajectories come back,
        as from the suite's own ``demonstration``; the goals the expert was aimed with never leave
        this call, so a method that is not privileged may ask for them (``agents.demogoal``). The
        same trajectories as ``TaskOracle.expert_rollouts`` on a sampler in the same state."""
        rows, specs_, inits = self._draw(task_ids, episodes)
        goals = EpisodeFrame(specs_, inits).true_goal_state()
        return self._run(rows, specs_, inits, ExpertPolicy(goals))

    def _draw(
        self, task_ids: Sequence[int], episodes: int
    ) -> tuple[list[int], list[TaskSpec], list[EpisodeInit]]:
        """The rows of a ``rollouts`` call (task-major) and their resets, drawn from the generator.

        Private: a reset holds privileged draws (state noise, grasp error); only the task oracle
        reads them, to aim the expert."""
        if episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {episodes}")
        task_ids = [int(t) for t in task_ids]
        unknown = [t for t in task_ids if t not in self._tasks]
        if unknown:
            raise KeyError(f"unknown task ids {unknown}")
        rows = [t for t in task_ids for _ in range(episodes)]
        specs_ = [self._tasks[t] for t in rows]
        return rows, specs_, [draw_episode(s, self.rng) for s in specs_]

    def _run(
        self, rows: list[int], specs_: list[TaskSpec], inits: list[EpisodeInit], policy: Policy
    ) -> list[Trajectory]:
        """Roll ``policy`` out on rows drawn by ``_draw``, counting their env steps."""
        trajs = run_episodes(rows, specs_, inits, policy, batched=self.batched, threads=self.threads)
        self.env_steps += sum(len(t) for t in trajs)
        return trajs

    def state_dict(self) -> dict[str, Any]:
        return {"rng": copy.deepcopy(self.rng.bit_generator.state), "env_steps": self.env_steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = copy.deepcopy(state["rng"])
        self.env_steps = int(state["env_steps"])


def _layout_key(model: mujoco.MjModel) -> tuple:
    """Models with equal sizes give MjData the same layout and can share one Batch.

    Every size of the model counts (``nbvh`` differs between pegs whose other sizes agree, and
    MjData holds BVH state), which never merges two models a Batch would refuse; it splits none
    of the ``sim`` groups (equal shapes have equal sizes). Grouping never changes the numbers.
    """
    return tuple(getattr(model, name) for name in _size_fields())


@functools.cache
def _size_fields() -> tuple[str, ...]:
    """The names of MjModel's integer sizes (``nq``, ``nbvh``, ``nmeshvert``, ...)."""
    m = mujoco.MjModel.from_xml_string("<mujoco/>")
    return tuple(name for name in dir(m) if name.startswith("n") and isinstance(getattr(m, name), int))


class _Sims:
    """The physics of n episode rows: per-row models, a stepper, and each row's tare."""

    def __init__(self, specs_: list[TaskSpec], inits: list[EpisodeInit], batched: bool, threads: int) -> None:
        n = len(specs_)
        scenes = [compile_scene(s.peg) for s in specs_]
        self.tare = np.array([sc.tare for sc in scenes])
        models = []
        for sc, init in zip(scenes, inits, strict=True):
            m = sc.new_model() if np.any(init.grasp != 0) else sc.model
            if m is not sc.model:
                apply_episode(m, sc.peg_body, init)
            models.append(m)
        self.models = models
        if not batched:
            datas = [mujoco.MjData(m) for m in models]
            for m, d, init in zip(models, datas, inits, strict=True):
                reset_data(m, d, init)
            self.steppers = [(np.arange(n), executor.SerialStepper(models, datas))]
            return
        groups: dict[tuple, list[int]] = {}
        for i, m in enumerate(models):
            groups.setdefault(_layout_key(m), []).append(i)
        self.steppers = []
        for rows in groups.values():
            nthread = max(1, min(threads, len(rows)))
            batch = mujoco.batch.Batch(models[rows[0]], len(rows), nthread=nthread, persistent=True)
            batch.set_models([models[i] for i in rows])
            batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
            qpos, ctrl = batch.bind("qpos"), batch.bind("ctrl")
            for k, i in enumerate(rows):
                qpos[k, :3] = inits[i].start
                ctrl[k, :3] = inits[i].start
            batch.forward()
            self.steppers.append((np.array(rows), executor.BatchStepper(batch)))


def run_episodes(
    rows: list[int],
    specs_: list[TaskSpec],
    inits: list[EpisodeInit],
    policy: Policy,
    batched: bool = True,
    threads: int = DEFAULT_RUNTIME.sim_threads,
) -> list[Trajectory]:
    """Roll ``policy`` out on one episode per row (task ``rows[i]``, reset ``inits[i]``)."""
    return _run_groups(rows, specs_, inits, [(policy, 0, len(rows))], batched, threads)


def rollouts_together(
    requests: Sequence[tuple[RolloutSampler, Sequence[int], Policy, int]],
) -> list[list[Trajectory]]:
    """Several independent ``sampler.rollouts(task_ids, policy, episodes)`` calls, stepped as one.

    Each request draws its resets from its own sampler and its policy sees exactly the rows, states,
    steps (and, through ``observe_reward``, rewards) it would see alone (it is called only while one
    of its rows still runs, as alone the loop would stop), so each request gets the trajectories its
    own call would return, bit for bit.
    What is shared is the physics: every row goes through one executor call per step, so the Python
    between physics chunks is paid once per step instead of once per request (a cell's evaluation
    and adaptation sessions are one row each). The samplers must agree on ``batched`` and
    ``threads``; a policy object may appear in one request only (its ``reset`` holds its rows).
    """
    if not requests:
        return []
    first = requests[0][0]
    settings = {(s.batched, s.threads) for s, _, _, _ in requests}
    if len(settings) > 1:
        raise ValueError(f"rollouts_together: the samplers differ in (batched, threads): {sorted(settings)}")
    if len({id(policy) for _, _, policy, _ in requests}) < len(requests):
        raise ValueError("rollouts_together: one policy object serves two requests; give each its own")
    rows: list[int] = []
    specs_: list[TaskSpec] = []
    inits: list[EpisodeInit] = []
    groups = []
    for sampler, task_ids, policy, episodes in requests:
        r, sp, it = sampler._draw(task_ids, episodes)
        groups.append((policy, len(rows), len(rows) + len(r)))
        rows += r
        specs_ += sp
        inits += it
    trajs = _run_groups(rows, specs_, inits, groups, first.batched, first.threads)
    out = []
    for (sampler, _, _, _), (_, start, stop) in zip(requests, groups, strict=True):
        mine = trajs[start:stop]
        sampler.env_steps += sum(len(t) for t in mine)
        out.append(mine)
    return out


def _run_groups(
    rows: list[int],
    specs_: list[TaskSpec],
    inits: list[EpisodeInit],
    groups: list[tuple[Policy, int, int]],
    batched: bool,
    threads: int,
) -> list[Trajectory]:
    """Episodes of several policies, each owning the rows ``start:stop``, stepped together.

    A policy is reset on its own rows and called on them at every step while any of them runs,
    which for a single policy is the plain rollout loop; after each step it acted on, a policy with
    ``observe_reward`` is told that step's rewards of its rows."""
    n = len(rows)
    sims = _Sims(specs_, inits, batched, threads)
    eps = Episodes(specs_, inits, sims.steppers, sims.tare)
    for policy, start, stop in groups:
        policy.reset(rows[start:stop])

    T_max = eps.max_steps
    obs = np.zeros((T_max + 1, n, 3))
    act = np.zeros((T_max, n, 3))
    rew = np.zeros((T_max, n))
    suc = np.zeros((T_max, n), dtype=bool)
    rel = np.zeros((T_max, n, 3))
    wrench = np.zeros((T_max, n, 6))
    peak = np.zeros((T_max, n))
    obs[0] = eps.state()
    a = np.zeros((n, 3))
    observers = [reward_observer(policy) for policy, _, _ in groups]
    for t in range(T_max):
        acted = _act(groups, eps.alive, obs[t], t, a)
        out = eps.step(a)
        for k in acted:  # the policies that acted on this step read its rewards, if they want them
            if observers[k] is not None:
                _, start, stop = groups[k]
                observers[k](out.reward[start:stop].copy(), t)
        live = out.live
        obs[t + 1] = out.state
        act[t, live] = out.actions[live]
        rew[t, live] = out.reward[live]
        suc[t, live] = out.success[live]
        rel[t, live] = out.true_rel[live]
        wrench[t, live] = out.wrench[live]
        peak[t, live] = out.peak_force[live]
        if eps.done:
            break
    return [
        _trajectory(rows[i], eps.length[i], i, obs, act, rew, suc, rel, wrench, peak, bool(eps.terminal[i]))
        for i in range(n)
    ]


def _act(
    groups: list[tuple[Policy, int, int]], alive: np.ndarray, obs_t: np.ndarray, t: int, a: np.ndarray
) -> list[int]:
    """Step ``t``'s actions into ``a``: each policy of ``groups`` with a live row acts on its rows'
    states ``obs_t``; the indices of the policies that acted."""
    acted = []
    for k, (policy, start, stop) in enumerate(groups):
        if not alive[start:stop].any():
            continue
        part = np.asarray(policy.act(obs_t[start:stop].copy(), t), dtype=float)
        if part.shape != (stop - start, 3):
            raise ValueError(f"policy.act returned shape {part.shape}, expected {(stop - start, 3)}")
        a[start:stop] = part
        acted.append(k)
    return acted


def _trajectory(
    task_id: int, T: int, i: int, obs, act, rew, suc, rel, wrench, peak, terminal: bool
) -> Trajectory:
    """Row ``i``'s first ``T`` steps of the rollout's buffers as a trajectory of task ``task_id``
    (``terminal``: whether it ended in a terminal state, ``tasks.episode.ends_at_success``)."""
    return Trajectory(
        task_id=task_id,
        obs=obs[:T, i].copy(),
        actions=act[:T, i].copy(),
        rewards=rew[:T, i].copy(),
        next_obs=obs[1 : T + 1, i].copy(),
        success=suc[:T, i].copy(),
        info={
            "peak_force": peak[:T, i].copy(),
            "true_rel_pos": rel[:T, i].copy(),
            "wrench": wrench[:T, i].copy(),
        },
        terminal=terminal,
    )
