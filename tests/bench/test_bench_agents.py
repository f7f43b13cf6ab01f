"""Benchmarks of MRPL's update against the machine's own matmul rate, and of where a cell's time goes.

Two sizes of one update, on batches sampled from replay buffers filled by real rollouts of the
``sim`` suite:

* the default profile's (``benchmark/profiles/default.toml``: 2x256 actor and critics, 3x128 TEN,
  5-D z, meta-batch 8 x 32, context 32) on one torch thread, as every training cell runs it;
* the paper's (16 x 256, context 256; TCRP 3x300, twin Q and V 3x300, TEN 3x200: 822k parameters)
  on two threads, where the authors' released code was timed (``bench_anchors``).

Each reports in ``extra_info``: updates/s, the FLOPs of one update (``torch.utils.flop_counter``
over forward and backward), the achieved GFLOP/s and that as a fraction of a 2048x2048 matmul's
GFLOP/s measured in the same run on as many threads; bf16 runs only where the CPU has native bf16
(emulated bf16 measures the emulation). ``test_training_cell_time_split`` times the phases of a
short default-profile ``sim/mrpl`` cell through the real runner. No timed assertion anywhere.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable

import pytest
import torch
from bench_anchors import anchor_for, cpu_flags, describe
from torch.utils.flop_counter import FlopCounterMode

import agents
from agents.precision import cpu_has_native_bf16
from benchmark.config import load_profile, method_config
from tasks import suites

pytestmark = pytest.mark.bench

PAPER_THREADS = 2
"""Threads of the paper-size benchmark: those the authors' anchors were measured with."""
DEFAULT_THREADS = 1
"""Threads of the default-size benchmark: ``run.torch_threads`` of every profile's cells."""
PAPER_PARAMETERS = 822_319
DEFAULT_PARAMETERS = 311_955
FILLED_TASKS = 16


def matmul_gflops(dtype: torch.dtype, n: int = 2048, seconds: float = 0.5) -> float:
    """GFLOP/s of an n x n matmul on the current torch threads: the machine's own yardstick."""
    a, b = torch.ones(n, n, dtype=dtype), torch.ones(n, n, dtype=dtype)
    torch.mm(a, b)
    reps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds or reps < 3:
        torch.mm(a, b)
        reps += 1
    return 2 * n**3 * reps / (time.perf_counter() - start) / 1e9


def default_mrpl_config() -> dict:
    """MRPL's settings in the default profile (the network sizes and meta-batch a cell trains)."""
    return method_config(load_profile("default"), "mrpl")


@pytest.fixture(scope="module")
def filled_agent_factory():
    """Agents (any config) whose buffers hold one real ``sim`` episode of each of 16 training tasks."""
    suite = suites.load("sim", "train", 0)
    tasks = suite.task_ids[:FILLED_TASKS]
    cache = {}

    def make(amp: bool, **config):
        agent = agents.make("mrpl", seed=0, amp_bf16=amp, **config)
        if "rows" not in cache:
            agent._collect(suite.sampler(0, threads=1), tasks, 1, posterior=False, to_context=True)
            cache["rows"] = {t: agent.rl_buffer.rows(t).copy() for t in tasks}
        else:
            for t, rows in cache["rows"].items():
                agent.rl_buffer.add(t, rows)
                agent.context_buffer.add(t, rows)
        return agent, tasks[: agent.config.meta_batch]

    return make


def _skip_emulated_bf16(amp: bool) -> None:
    if amp and not cpu_has_native_bf16():
        pytest.skip("this CPU has no native bf16 (no AMX or AVX512-BF16): bf16 would be emulated")


def measure_update(benchmark, agent, tasks, threads: int, rounds: int) -> dict:
    """Time ``learner.update`` on one fixed meta-batch; the ``extra_info`` fields shared by both sizes."""
    cfg, learner = agent.config, agent.learner
    amp = learner.amp_bf16
    rl = torch.from_numpy(agent.rl_buffer.sample(tasks, cfg.batch_size, agent._rng))
    ctx = torch.from_numpy(agent.context_buffer.sample(tasks, cfg.context_batch_size, agent._rng))
    generator = torch.Generator().manual_seed(0)

    def step() -> None:
        learner.update(rl, ctx, generator)

    with FlopCounterMode(display=False) as counter:
        step()
    flops = counter.get_total_flops()
    step()
    timed = max(3, rounds // 3) if benchmark.disabled else rounds
    start = time.perf_counter()
    for _ in range(timed):
        step()
    per_s = timed / (time.perf_counter() - start)
    peak32 = matmul_gflops(torch.float32)
    gflops = flops * per_s / 1e9
    info = {
        "threads": threads,
        "dtype": "bf16" if amp else "float32",
        "parameters": learner.parameter_count(),
        "tasks_x_batch": f"{len(tasks)}x{cfg.batch_size}",
        "context": cfg.context_batch_size,
        "updates_per_s": round(per_s, 2),
        "gflop_per_update": round(flops / 1e9, 3),
        "achieved_gflops": round(gflops, 1),
        "matmul_f32_gflops": round(peak32, 1),
        "fraction_of_f32_matmul": round(gflops / peak32, 3),
    }
    if amp:
        peak16 = matmul_gflops(torch.bfloat16)
        info["matmul_bf16_gflops"] = round(peak16, 1)
        info["fraction_of_bf16_matmul"] = round(gflops / peak16, 3)
    assert flops > 0 and per_s > 0
    benchmark.pedantic(step, rounds=rounds, iterations=1, warmup_rounds=1)
    return info


@pytest.mark.parametrize("amp", [False, True], ids=["float32", "bf16"])
def test_mrpl_update_paper_size(benchmark, filled_agent_factory, amp: bool) -> None:
    _skip_emulated_bf16(amp)
    threads = torch.get_num_threads()
    torch.set_num_threads(PAPER_THREADS)
    try:
        agent, tasks = filled_agent_factory(amp)
        info = measure_update(benchmark, agent, tasks, PAPER_THREADS, rounds=5)
        anchor = anchor_for(*cpu_flags())
        info["authors_anchor"] = describe(anchor)
        if anchor is not None and not amp:
            info["authors_updates_per_s"] = anchor.updates_per_s
            info["speedup_vs_authors"] = round(info["updates_per_s"] / anchor.updates_per_s, 2)
        benchmark.extra_info.update(info)
        print(info)
        assert info["parameters"] == PAPER_PARAMETERS
    finally:
        torch.set_num_threads(threads)


@pytest.mark.parametrize("amp", [False, True], ids=["float32", "bf16"])
def test_mrpl_update_default_size(benchmark, filled_agent_factory, amp: bool) -> None:
    _skip_emulated_bf16(amp)
    config = default_mrpl_config()
    sizes = {k: config[k] for k in ("policy_hidden", "critic_hidden", "encoder_hidden", "latent_size")}
    batch = {k: config[k] for k in ("meta_batch", "batch_size", "context_batch_size")}
    threads = torch.get_num_threads()
    torch.set_num_threads(DEFAULT_THREADS)
    try:
        agent, tasks = filled_agent_factory(amp, **sizes, **batch)
        info = measure_update(benchmark, agent, tasks, DEFAULT_THREADS, rounds=60)
        info["authors_anchor"] = "none at this size (the anchors are paper-size, 2 threads)"
        benchmark.extra_info.update(info)
        print(info)
        assert info["parameters"] == DEFAULT_PARAMETERS
        assert info["tasks_x_batch"] == "8x32" and info["context"] == 32
    finally:
        torch.set_num_threads(threads)


# --- where a training cell's time goes ------------------------------------------------------------


class PhaseClock:
    """Wall time, calls and work units of named phases, by wrapping the real functions that do them.

    Phases may nest (policy inference inside exploration); each reports its own inclusive time.
    ``units`` (optional) reads a counter of the first argument before and after each call (env
    steps, for instance), so a phase's cost per unit can be projected to other budgets.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self.units: dict[str, float] = defaultdict(float)

    def wrap(self, monkeypatch, owner, name: str, phase: str, units: Callable | None = None) -> None:
        original: Callable = getattr(owner, name)

        def timed(*args, **kwargs):
            before = units(args[0]) if units else 0
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds[phase] += time.perf_counter() - start
                self.calls[phase] += 1
                if units:
                    self.units[phase] += units(args[0]) - before

        monkeypatch.setattr(owner, name, timed)


def test_training_cell_time_split(benchmark, tmp_path, monkeypatch) -> None:
    """A shortened default-profile ``sim/mrpl/seed=0`` cell through ``CellRunner``, its phases timed.

    Phases: updates (``MRPLAgent._update``: replay sampling and the gradient step), exploration
    (``MRPLAgent._collect``: env steps with the policy acting), periodic evaluation, the cell's
    final adaptation, and logging (progress files, CSVs, checkpoints); policy inference
    (``TCRPPolicy.act``, inside the three rollout phases) is reported on its own line. From the
    per-unit costs, the ``projected_full_*`` fields give the phases of the unshortened cell (the
    default profile's budgets), which is what bounds it.
    """
    from agents.mrpl import MRPLAgent, TCRPPolicy
    from benchmark import store
    from benchmark.runner import cell as cell_module
    from benchmark.runner.grid import plan

    full = load_profile("default").run
    cfg = default_mrpl_config()
    iterations = 1 if benchmark.disabled else 2
    short = {
        "run.iterations": iterations,
        "run.eval_every": iterations,
        "run.checkpoint_every": iterations,
        "run.train_tasks": 8 if benchmark.disabled else full.train_tasks,
        "run.eval_tasks": 2 if benchmark.disabled else 5,
        "run.test_tasks": 2 if benchmark.disabled else 5,
        "run.sessions": 1,
        "run.adapt_trials": 2 if benchmark.disabled else full.adapt_trials,
    }
    profile = load_profile(
        "default", [f"{k}={v}" for k, v in short.items()], suites=["sim"], methods=["mrpl"], seeds=[0]
    )
    (spec,) = [s for s in plan(profile, tmp_path) if s.trains]
    clock = PhaseClock()
    clock.wrap(monkeypatch, MRPLAgent, "_update", "updates")
    clock.wrap(monkeypatch, MRPLAgent, "_collect", "exploration", units=lambda agent: agent.env_steps)
    clock.wrap(monkeypatch, TCRPPolicy, "act", "policy_inference")
    clock.wrap(monkeypatch, cell_module.CellRunner, "evaluate", "evaluation")
    clock.wrap(monkeypatch, cell_module.CellRunner, "adapt", "adaptation")
    for name in ("write_progress", "write_atomic", "save_checkpoint", "mark_done"):
        clock.wrap(monkeypatch, store, name, "logging")
    threads = torch.get_num_threads()
    start = time.perf_counter()
    try:
        cell_module.CellRunner(spec).execute()
    finally:
        torch.set_num_threads(threads)
    total = time.perf_counter() - start
    assert (spec.folder / "DONE").exists()
    s, n, u = clock.seconds, clock.calls, clock.units
    phases = ("updates", "exploration", "evaluation", "adaptation", "logging")

    # the unshortened cell's budgets: updates, exploration steps, evaluations, adaptation episodes
    per_iteration_steps = cfg["num_tasks_sample"] * (
        cfg["num_steps_prior"] + cfg["num_steps_posterior"] + cfg["num_extra_rl_steps_posterior"]
    )
    full_steps = cfg["num_initial_steps"] * full.train_tasks + full.iterations * per_iteration_steps
    short_evals = 1 + iterations // short["run.eval_every"]
    full_evals = 1 + full.iterations // full.eval_every
    projected = {
        "updates": s["updates"] / n["updates"] * full.iterations * cfg["num_train_steps_per_itr"],
        "exploration": s["exploration"] / u["exploration"] * full_steps,
        "evaluation": s["evaluation"]
        * (full_evals * full.eval_tasks)
        / (short_evals * short["run.eval_tasks"]),
        "adaptation": s["adaptation"]
        * (full.test_tasks * full.sessions * full.adapt_trials)
        / (short["run.test_tasks"] * short["run.sessions"] * short["run.adapt_trials"]),
    }
    info = {
        "cell": "sim/mrpl/seed=0, default profile, shortened: "
        + ", ".join(f"{k.split('.')[1]}={v}" for k, v in short.items()),
        "total_s": round(total, 2),
        **{f"{p}_s": round(s[p], 3) for p in phases},
        "other_s": round(total - sum(s[p] for p in phases), 2),
        "policy_inference_s_in_all_rollouts": round(s["policy_inference"], 2),
        "updates": n["updates"],
        "ms_per_update_incl_replay_sampling": round(1e3 * s["updates"] / n["updates"], 2),
        "exploration_env_steps": int(u["exploration"]),
        "exploration_env_steps_per_s": round(u["exploration"] / s["exploration"], 1),
        **{f"projected_full_cell_{p}_s": round(v, 1) for p, v in projected.items()},
    }
    share = sum(projected.values())
    info["projected_full_cell_update_share"] = round(projected["updates"] / share, 3)
    benchmark.extra_info.update(info)
    print(info)
    assert n["updates"] == iterations * cfg["num_train_steps_per_itr"]
    assert all(s[p] > 0 for p in ("updates", "exploration", "evaluation", "adaptation"))
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
