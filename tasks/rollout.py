"""Rollouts of a ``tasks.policy.Policy`` on many episodes at once (implements ``agents.interface.Sampler``).

All episodes of one ``rollouts`` call start together: row i belongs to task ``task_ids[i //
episodes]`` (task-major order). Every step the policy maps the (N, 3) states to displacements,
which are clipped and executed by Algorithm 3 on every still-running episode in one call of the
executor. Episodes that ended (success, or 50 steps) stop stepping; their rows are still passed
to the policy, and their actions are ignored.

Stepping is serial (``mj_step`` per simulation) or batched (``mujoco.batch.Batch`` on several
threads, one batch per group of tasks whose models share a data layout). Both run the same
executor on the same numbers in the same order, and give bit-identical trajectories.

Randomness: the sampler owns one ``numpy.random.Generator``; each ``rollouts`` call draws the
resets of its rows from it in row order. ``state_dict`` saves the generator's state and the
env-step counter, so a resumed run continues bit-identically.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from tasks import executor
from tasks.controllers import ACTION_LIMIT
from tasks.env import EpisodeBatch, TaskSpec, apply_episode, draw_episode, reset_data
from tasks.policy import Policy
from tasks.scene import compile_scene
from tasks.trajectory import Trajectory


class RolloutSampler:
    """Rollouts on a fixed set of tasks, with its own seeded generator and an env-step counter."""

    def __init__(self, tasks: dict[int, TaskSpec], task_ids: Sequence[int], rng: np.random.Generator,
                 batched: bool = True, threads: int = 2) -> None:
        unknown = [t for t in task_ids if t not in tasks]
        if unknown:
            raise KeyError(f"RolloutSampler: unknown task ids {unknown}")
        if threads < 1:
            raise ValueError(f"RolloutSampler: threads must be >= 1, got {threads}")
        self.tasks = tasks
        self.task_ids = list(task_ids)
        self.rng = rng
        self.batched = batched
        self.threads = threads
        self.env_steps = 0

    # --- Sampler protocol ------------------------------------------------------------------
    def rollouts(self, task_ids: Sequence[int], policy: Policy, episodes: int = 1) -> list[Trajectory]:
        if episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {episodes}")
        task_ids = [int(t) for t in task_ids]
        unknown = [t for t in task_ids if t not in self.tasks]
        if unknown:
            raise KeyError(f"unknown task ids {unknown}")
        rows = [t for t in task_ids for _ in range(episodes)]
        specs_ = [self.tasks[t] for t in rows]
        inits = [draw_episode(s, self.rng) for s in specs_]
        trajs = run_episodes(rows, specs_, inits, policy, batched=self.batched, threads=self.threads)
        self.env_steps += sum(len(t) for t in trajs)
        return trajs

    def state_dict(self) -> dict[str, Any]:
        return {"rng": copy.deepcopy(self.rng.bit_generator.state), "env_steps": self.env_steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = copy.deepcopy(state["rng"])
        self.env_steps = int(state["env_steps"])


def _layout_key(model: mujoco.MjModel) -> tuple:
    """Models with equal sizes give MjData the same layout and can share one Batch."""
    return (model.nq, model.nv, model.nu, model.na, model.nbody, model.njnt, model.ngeom, model.nsite,
            model.nsensor, model.nsensordata, model.nmesh)


class _Sims:
    """The physics of n episode rows: per-row models, a stepper, and each row's tare."""

    def __init__(self, specs_: list[TaskSpec], inits, batched: bool, threads: int) -> None:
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


def run_episodes(rows: list[int], specs_: list[TaskSpec], inits, policy: Policy, batched: bool = True,
                 threads: int = 2) -> list[Trajectory]:
    """Roll ``policy`` out on one episode per row (task ``rows[i]``, reset ``inits[i]``)."""
    n = len(rows)
    sims = _Sims(specs_, inits, batched, threads)
    ep = EpisodeBatch(specs_, inits)
    max_steps = max(s.max_steps for s in specs_)
    limit = np.array([s.max_steps for s in specs_])
    stop_on_success = np.array([s.terminate_on_success for s in specs_])
    policy.reset(rows)
    if getattr(policy, "privileged", False):
        policy.set_true_goals(ep.true_goal_state())

    ee = _gather(sims, n)
    obs = np.zeros((max_steps + 1, n, 3))
    act = np.zeros((max_steps, n, 3))
    rew = np.zeros((max_steps, n))
    suc = np.zeros((max_steps, n), dtype=bool)
    rel = np.zeros((max_steps, n, 3))
    wrench = np.zeros((max_steps, n, 6))
    peak = np.zeros((max_steps, n))
    filt = np.zeros((n, 6))
    length = np.zeros(n, dtype=np.int64)
    alive = np.ones(n, dtype=bool)
    obs[0] = ep.state(ee)
    for t in range(max_steps):
        a = np.asarray(policy.act(obs[t].copy(), t), dtype=float)
        if a.shape != (n, 3):
            raise ValueError(f"policy.act returned shape {a.shape}, expected {(n, 3)}")
        if not np.all(np.isfinite(a[alive])):
            raise ValueError("policy.act returned non-finite actions")
        a = np.clip(a, -ACTION_LIMIT, ACTION_LIMIT)
        live = np.flatnonzero(alive)
        for group_rows, stepper in sims.steppers:
            mask = alive[group_rows]
            if not mask.any():
                continue
            ids = np.flatnonzero(mask)
            r = group_rows[ids]
            f = filt[r]
            rep = executor.execute(stepper, ids, a[r], f, sims.tare[r])
            filt[r] = f
            wrench[t, r] = rep.wrench
            peak[t, r] = rep.peak_force
        ee_new = _gather(sims, n)
        ee = np.where(alive[:, None], ee_new, ee)
        obs[t + 1] = ep.state(ee)
        act[t, live] = a[live]
        rew[t, live] = ep.reward(ee)[live]
        s = ep.success(ee)
        suc[t, live] = s[live]
        rel[t, live] = ep.true_rel(ee)[live]
        length[live] += 1
        alive &= ~(s & stop_on_success) & (length < limit)
        if not alive.any():
            break
    trajs = []
    for i in range(n):
        T = length[i]
        trajs.append(Trajectory(
            task_id=rows[i], obs=obs[:T, i].copy(), actions=act[:T, i].copy(), rewards=rew[:T, i].copy(),
            next_obs=obs[1:T + 1, i].copy(), success=suc[:T, i].copy(),
            info={"peak_force": peak[:T, i].copy(), "true_rel_pos": rel[:T, i].copy(),
                  "wrench": wrench[:T, i].copy()},
        ))
    return trajs


def _gather(sims: _Sims, n: int) -> np.ndarray:
    ee = np.zeros((n, 3))
    for rows, stepper in sims.steppers:
        ee[rows] = stepper.qpos3(np.arange(len(rows)))
    return ee
