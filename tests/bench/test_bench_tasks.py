"""Benchmarks of the tasks: env steps/s, an env step's cost over raw ``mj_step``, batched speed-up.

Reported in ``extra_info`` (and printed), measured in the same run, in alternating rounds whose
fastest is kept, so that the ratios hold on a shared, noisy machine:

* ``env_steps_per_s`` of one env;
* ``per suite`` (``test_env_steps_per_second_of_every_suite``): every default suite's env steps/s
  of a batched rollout under pi_H plus a random residual; with ``BENCH_BASE`` the gate prints each
  rate, and each peg's below, over the base commit's (the physics ratio of issue 30);
* ``cost per peg`` (``test_env_steps_per_second_of_every_peg``): every ``pegs14`` peg and the
  ``sim`` circle, under pi_H plus a random residual on one thread, and each one's rate over the
  square peg's (S-0.6) in the same run; goal >= 2/3;
* ``overhead`` = CPU time of the env's steps / CPU time of a raw ``mj_step(m, d, n)`` loop that
  replays the same chunks (same set-points and substeps from the same resets: the same
  trajectory bit for bit); goal <= 1.2;
* ``speedup`` = wall time of serial rollouts / of batched rollouts on 2 threads, with 20 to 160
  episodes in flight (20 tasks x 1, 2, 4, 8 episodes); goal >= 1.7;
* what bounds that speed-up (``test_what_bounds_the_batched_speedup``): the share of the batched
  wall time spent in Python between chunks (one core, the batch's threads idle), how much the
  batch's own calls gain from a second thread, and how much two independent processes gain on
  this machine (its ceiling for this physics); from them, the speed-up Amdahl's law allows.

No timed assertion: only that the numbers were measured.
"""

from __future__ import annotations

import multiprocessing
import time

import mujoco
import mujoco.batch
import numpy as np
import pytest

from tasks import controllers, executor, pegs, suites
from tasks.controllers import ACTION_LIMIT
from tasks.env import PegInHoleEnv
from tasks.episode import draw_episode
from tasks.scene import compile_scene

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


PEG_EPISODES = 4


def _peg_envs() -> dict[str, PegInHoleEnv]:
    """One env per ``pegs14`` peg (by label) and one of the ``sim`` circle pegs."""
    suite = suites.load("pegs14", "test", 0)
    envs = {suite.tasks[t].label: suite.env(t, seed=0) for t in suite.task_ids}
    sim = suites.load("sim", "test", 0)
    circle = next(t for t in sim.task_ids if sim.tasks[t].label == "sim-circle")
    envs["sim-circle"] = sim.env(circle, seed=0)
    return envs


def _residual_episodes(env: PegInHoleEnv, episodes: int) -> tuple[int, float]:
    """(env steps, CPU seconds) of ``episodes`` of pi_H plus a uniform random residual of +-2 mm.

    The residual is what an untrained MRPL policy adds; the same draws for every peg and round.
    """
    rng = np.random.default_rng(0)
    env.reseed(0)
    steps, start = 0, time.process_time()
    for _ in range(episodes):
        ts, k = env.reset(), 0
        while not ts.last():
            residual = rng.uniform(-ACTION_LIMIT, ACTION_LIMIT, 3)
            ts = env.step(controllers.pi_h(ts.observation["state"], k) + residual)
            k += 1
        steps += k
    return steps, time.process_time() - start


def test_env_steps_per_second_of_every_peg(benchmark):
    """Each peg's env steps/s and its ratio to the square peg's, measured in the same rounds.

    The rounds alternate over the pegs and keep each one's fastest (the machine is shared); the
    same residual draws give each peg the same episodes in every round.
    """
    envs = _peg_envs()
    benchmark.pedantic(_residual_episodes, args=(envs["R-0.6"], 1), rounds=1, iterations=1)
    fastest = dict.fromkeys(envs, 0.0)
    for _ in range(_rounds(benchmark)):
        for label, env in envs.items():
            steps, seconds = _residual_episodes(env, PEG_EPISODES)
            fastest[label] = max(fastest[label], steps / seconds)
    square = fastest["S-0.6"]
    per_peg = {
        label: dict(env_steps_per_s=rate, over_square=rate / square, us_per_step=1e6 / rate)
        for label, rate in fastest.items()
    }
    benchmark.extra_info.update(per_peg=per_peg, slowest_over_square=min(fastest.values()) / square)
    print(
        "\nenv steps/s (ratio to S-0.6): "
        + ", ".join(f"{k} {v:.0f} ({v / square:.2f})" for k, v in fastest.items())
    )
    assert set(fastest) == {*pegs.PEGS14_LABELS, "sim-circle"}
    assert all(np.isfinite(v) and v > 0 for v in fastest.values())


SUITE_NAMES = ("sim", "sim-tasknoise", "pegs14", "pegs14-loosegrasp", "sim-authors")


class _ResidualPolicy:
    """pi_H plus a uniform residual of +-2 mm per axis, the same draws at every reset."""

    def reset(self, task_ids) -> None:
        self.rng = np.random.default_rng(0)

    def act(self, obs, step):
        return controllers.pi_h(obs, step) + self.rng.uniform(-ACTION_LIMIT, ACTION_LIMIT, obs.shape)


def _suite_rate(suite) -> float:
    """Env steps per CPU second of one batched rollout (1 thread) of every test task of ``suite``."""
    sampler = suite.sampler(7, batched=True, threads=1)
    start = time.process_time()
    trajs = sampler.rollouts(suite.task_ids, _ResidualPolicy(), 1)
    return sum(len(t) for t in trajs) / (time.process_time() - start)


def test_env_steps_per_second_of_every_suite(benchmark):
    """Each default suite's env steps/s: pi_H plus a random residual, every test task once, batched
    on one thread (training's rollouts), the fastest of the rounds. With ``BENCH_BASE`` the gate
    prints each suite's rate over the base commit's (``per_suite.<name>.env_steps_per_s``)."""
    loaded = {name: suites.load(name, "test", 0) for name in SUITE_NAMES}
    benchmark.pedantic(_suite_rate, args=(loaded["sim"],), rounds=1, iterations=1)
    fastest = dict.fromkeys(loaded, 0.0)
    for _ in range(_rounds(benchmark)):
        for name, suite in loaded.items():
            fastest[name] = max(fastest[name], _suite_rate(suite))
    benchmark.extra_info.update(per_suite={k: dict(env_steps_per_s=v) for k, v in fastest.items()})
    print("\nenv steps/s per suite: " + ", ".join(f"{k} {v:.0f}" for k, v in fastest.items()))
    assert all(np.isfinite(v) and v > 0 for v in fastest.values())


@pytest.mark.parametrize("episodes", [1, 2, 4, 8])
def test_batched_rollouts_speedup_on_two_threads(benchmark, episodes):
    """The speed-up on the 20 test tasks of ``sim`` with ``episodes`` episodes of each in flight.

    It grows with the episodes stepped at once: each Algorithm 3 step ends with a tail of Batch
    calls on the few simulations still moving, which a second thread helps little.
    """
    suite = suites.load("sim", "test", 0)
    tasks = suite.task_ids
    policy = controllers.HandEngineeredPolicy()

    def batched():
        return suite.sampler(0, batched=True, threads=2).rollouts(tasks, policy, episodes)

    trajs = benchmark(batched)
    t_serial, t_batched = [], []
    for _ in range(_rounds(benchmark)):  # alternate, keep the fastest of each: the machine is shared
        start = time.perf_counter()
        serial = suite.sampler(0, batched=False).rollouts(tasks, policy, episodes)
        t_serial.append(time.perf_counter() - start)
        start = time.perf_counter()
        again = batched()
        t_batched.append(time.perf_counter() - start)
    t_serial, t_batched = min(t_serial), min(t_batched)
    steps = sum(len(t) for t in serial)
    benchmark.extra_info.update(
        episodes_in_flight=len(serial),
        speedup=t_serial / t_batched,
        serial_steps_per_s=steps / t_serial,
        batched_steps_per_s=steps / t_batched,
    )
    print(
        f"\nbatched on 2 threads, {len(serial)} episodes in flight: {steps / t_batched:.0f} env steps/s, "
        f"serial {steps / t_serial:.0f}, speed-up {t_serial / t_batched:.2f}x"
    )
    assert len(trajs) == len(again) == episodes * len(tasks)


def _timed_batched(suite, threads: int) -> tuple[float, list[tuple[int, float]]]:
    """Wall time of one batched rollout of the bench, and (sims, seconds) of every Batch call in it."""
    calls: list[tuple[int, float]] = []
    step = executor.BatchStepper.step

    def timed(self, ids, nstep):
        start = time.perf_counter()
        step(self, ids, nstep)
        calls.append((len(ids), time.perf_counter() - start))

    executor.BatchStepper.step = timed
    try:
        start = time.perf_counter()
        policy = controllers.HandEngineeredPolicy()
        suite.sampler(0, batched=True, threads=threads).rollouts(suite.task_ids, policy, 2)
        return time.perf_counter() - start, calls
    finally:
        executor.BatchStepper.step = step


def _one_thread_copy(barrier, out) -> None:
    """A process that runs the bench's batched rollouts on one thread, timed from a common start."""
    suite = suites.load("sim", "test", 0)
    policy = controllers.HandEngineeredPolicy()
    suite.sampler(0, batched=True, threads=1).rollouts(suite.task_ids, policy, 2)  # scenes compiled
    barrier.wait()
    start = time.perf_counter()
    suite.sampler(0, batched=True, threads=1).rollouts(suite.task_ids, policy, 2)
    out.put(time.perf_counter() - start)


def _two_copies_scaling(rounds: int) -> float:
    """Throughput of two concurrent one-thread copies over one copy alone: the machine's 2-core ceiling.

    The fastest of ``rounds`` runs of each, as for the other ratios.
    """
    ctx = multiprocessing.get_context("fork")  # the children use only MuJoCo and numpy
    fastest = {1: np.inf, 2: np.inf}
    for _ in range(rounds):
        for copies in (1, 2):
            barrier, out = ctx.Barrier(copies), ctx.Queue()
            procs = [ctx.Process(target=_one_thread_copy, args=(barrier, out)) for _ in range(copies)]
            for proc in procs:
                proc.start()
            fastest[copies] = min(fastest[copies], max(out.get(timeout=120) for _ in procs))
            for proc in procs:
                proc.join()
    return 2 * fastest[1] / fastest[2]


def _contact_over_free_cost(rounds: int) -> float:
    """Cost of a chunk on a peg pressed onto the plate over one in free space (one thread).

    16 simulations of one ``sim`` task, either all pressed onto the plate 6 mm beside the hole, 1 mm
    below the rim (in contact), or all at the start pose in free space. How uneven the simulations
    of one Batch call can be, which is what leaves a thread waiting when a call has only a few.
    """
    suite = suites.load("sim", "test", 0)
    spec = suite.tasks[suite.task_ids[0]]
    init = draw_episode(spec, np.random.default_rng(0))
    model = compile_scene(spec.peg).model

    def call_time(pose: np.ndarray) -> float:
        batch = mujoco.batch.Batch(model, 16, nthread=1, persistent=True)
        batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        batch.bind("qpos")[:, :3] = batch.bind("ctrl")[:, :3] = pose
        batch.forward()
        batch.step(nstep=200)  # settle
        start = time.perf_counter()
        for _ in range(100):
            batch.step(nstep=executor.CHUNK)
        return time.perf_counter() - start

    pressed = init.start + np.array([0.006, 0.0, -0.011])
    return min(call_time(pressed) for _ in range(rounds)) / min(call_time(init.start) for _ in range(rounds))


CALL_SIZES = ((1, 1), (2, 3), (4, 7), (8, 15), (16, 10**6))


def test_what_bounds_the_batched_speedup(benchmark):
    """Split the batched rollout's wall time (40 episodes in flight) into physics and Python.

    Both thread counts give bit-identical trajectories, hence the same sequence of Batch calls, so
    their physics times compare call for call: ``scaling_by_call_size`` is the second thread's gain
    on calls of 1, 2-3, 4-7, 8-15 and 16 or more simulations. ``amdahl_bound`` is the speed-up the
    sampler would reach if its Batch calls scaled like two independent processes, with its Python
    unchanged; ``bound_without_python`` drops the Python too. ``contact_over_free_cost``
    says how uneven the simulations of one call can be.
    """
    suite = suites.load("sim", "test", 0)
    benchmark.pedantic(_timed_batched, args=(suite, 2), rounds=1, iterations=1)
    serial, one, two = [], [], []
    for _ in range(_rounds(benchmark)):  # alternate, keep the fastest of each: the machine is shared
        start = time.perf_counter()
        suite.sampler(0, batched=False).rollouts(suite.task_ids, controllers.HandEngineeredPolicy(), 2)
        serial.append(time.perf_counter() - start)
        one.append(_timed_batched(suite, 1))
        two.append(_timed_batched(suite, 2))
    sizes = np.array([k for k, _ in one[0][1]])
    for _, calls in one + two:
        assert np.array_equal([k for k, _ in calls], sizes), "1 and 2 threads made different Batch calls"
    t_serial = min(serial)
    t_two, calls_two = min(two, key=lambda run: run[0])
    python_two = t_two - sum(t for _, t in calls_two)  # the fastest round's own split
    # Each call's fastest time over the rounds, for each thread count: the physics alone.
    call_one = np.min([[t for _, t in calls] for _, calls in one], axis=0)
    call_two = np.min([[t for _, t in calls] for _, calls in two], axis=0)
    ceiling = _two_copies_scaling(_rounds(benchmark))
    contact_cost = _contact_over_free_cost(_rounds(benchmark))
    by_size = {}
    for lo, hi in CALL_SIZES:
        sel = (sizes >= lo) & (sizes <= hi)
        name = f"{lo}+" if hi > sizes.max() else (f"{lo}" if lo == hi else f"{lo}-{hi}")
        by_size[name] = dict(
            calls=int(sel.sum()),
            physics_share=float(call_one[sel].sum() / call_one.sum()),
            scaling=float(call_one[sel].sum() / call_two[sel].sum()),
        )
    info = dict(
        speedup=t_serial / t_two,
        python_share=python_two / t_two,
        batch_physics_scaling=call_one.sum() / call_two.sum(),
        two_process_scaling=ceiling,
        amdahl_bound=t_serial / (python_two + call_one.sum() / ceiling),
        bound_without_python=t_serial / (call_one.sum() / ceiling),
        batch_calls=len(sizes),
        contact_over_free_cost=contact_cost,
    )
    benchmark.extra_info.update(info, scaling_by_call_size=by_size)
    print("\n" + ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in info.items()))
    parts = [f"{k} sims {v['scaling']:.2f} ({v['physics_share']:.0%} of physics)" for k, v in by_size.items()]
    print("2-thread scaling by call size: " + ", ".join(parts))
    assert all(np.isfinite(v) and v > 0 for v in info.values())
    assert sum(v["calls"] for v in by_size.values()) == len(sizes)
