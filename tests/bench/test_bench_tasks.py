"""Benchmarks of the tasks: env steps/s, an env step's cost over raw ``mj_step``, batched speed-up.

Reported in ``extra_info`` (and printed), measured in the same run, in alternating rounds whose
fastest is kept, so that the ratios hold on a shared, noisy machine:

* ``env_steps_per_s`` of one env;
* ``overhead`` = CPU time of the env's steps / CPU time of a raw ``mj_step(m, d, n)`` loop that
  replays the same chunks (same set-points and substeps from the same resets: the same
  trajectory bit for bit); goal <= 1.2;
* ``speedup`` = wall time of serial rollouts / of batched rollouts on 2 threads; goal >= 1.6.

No timed assertion: only that the numbers were measured.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pytest

from tasks import controllers, executor, suites
from tasks.env import PegInHoleEnv

pytestmark = pytest.mark.bench

EPISODES = 3
ROUNDS = 3
CASES = {"sim": ("sim", "test", 41), "R-0.6": ("pegs14", "test", 3), "G-0.6": ("pegs14", "test", 11)}


class _Recorder(executor.SerialStepper):
    """A serial stepper that records every (set-point, nstep) call, per episode, for a raw replay."""

    def __init__(self, model, data):
        super().__init__([model], [data])
        self.episodes: list[list] = []

    def step(self, ids, nstep):
        self.episodes[-1].append((self.datas[0].ctrl.copy(), nstep))
        super().step(ids, nstep)


def _rounds(benchmark) -> int:
    """One round when pytest runs with --benchmark-disable (the normal suite), else ROUNDS."""
    return 1 if getattr(benchmark, "disabled", False) else ROUNDS


def _episodes(env: PegInHoleEnv, episodes: int, expert: bool, recorder: _Recorder | None = None) -> int:
    steps = 0
    for _ in range(episodes):
        if recorder is not None:
            recorder.episodes.append([])
        ts, k = env.reset(), 0
        while not ts.last():
            goal = env.expert_goal() if expert else None
            ts = env.step(controllers.pi_h(ts.observation["state"], k, goal))
            k += 1
        steps += k
    return steps


@pytest.mark.parametrize("case", sorted(CASES))
def test_env_steps_per_second_and_overhead_over_raw_mj_step(benchmark, case):
    name, split, task = CASES[case]
    suite = suites.load(name, split, 0)
    env = suite.env(task, seed=0)
    steps = benchmark(_episodes, env, 2, False)
    # Same run: time the env, then the bare physics of exactly the substeps it took.
    env = suite.env(task, seed=1)
    rec = _Recorder(env.physics.model.ptr, env.physics.data.ptr)
    env._stepper = rec
    _episodes(env, EPISODES, False, rec)
    t_env, t_raw = [], []
    for _ in range(_rounds(benchmark)):  # alternate, keep the fastest of each: the machine is shared
        env = suite.env(task, seed=1)
        start = time.process_time()
        n = _episodes(env, EPISODES, False)
        t_env.append(time.process_time() - start)
        # Replay the same chunks (same set-points and substeps, from the same resets) on bare mj_step.
        env2 = suite.env(task, seed=1)
        m2, d2 = env2.physics.model.ptr, env2.physics.data.ptr
        total = 0.0
        for calls in rec.episodes:
            env2.reset()
            start = time.process_time()
            for ctrl, nstep in calls:
                d2.ctrl[:] = ctrl
                mujoco.mj_step(m2, d2, nstep)
            total += time.process_time() - start
        t_raw.append(total)
    t_env, t_raw = min(t_env), min(t_raw)
    substeps = sum(c[1] for calls in rec.episodes for c in calls)
    benchmark.extra_info.update(
        env_steps_per_s=n / t_env, substeps_per_step=substeps / n, overhead=t_env / t_raw
    )
    print(
        f"\n{case}: {n / t_env:.0f} env steps/s, {substeps / n:.0f} substeps/step, "
        f"env / raw mj_step = {t_env / t_raw:.3f}"
    )
    assert steps > 0 and np.isfinite(t_env / t_raw)


def test_batched_rollouts_speedup_on_two_threads(benchmark):
    suite = suites.load("sim", "test", 0)
    tasks = suite.task_ids
    policy = controllers.HandEngineeredPolicy()

    def batched():
        return suite.sampler(0, batched=True, threads=2).rollouts(tasks, policy, 2)

    trajs = benchmark(batched)
    t_serial, t_batched = [], []
    for _ in range(_rounds(benchmark)):  # alternate, keep the fastest of each: the machine is shared
        start = time.perf_counter()
        serial = suite.sampler(0, batched=False).rollouts(tasks, policy, 2)
        t_serial.append(time.perf_counter() - start)
        start = time.perf_counter()
        again = batched()
        t_batched.append(time.perf_counter() - start)
    t_serial, t_batched = min(t_serial), min(t_batched)
    steps = sum(len(t) for t in serial)
    benchmark.extra_info.update(
        speedup=t_serial / t_batched,
        serial_steps_per_s=steps / t_serial,
        batched_steps_per_s=steps / t_batched,
    )
    print(
        f"\nbatched on 2 threads: {steps / t_batched:.0f} env steps/s, serial {steps / t_serial:.0f}, "
        f"speed-up {t_serial / t_batched:.2f}x"
    )
    assert len(trajs) == len(again) == 2 * len(tasks)
