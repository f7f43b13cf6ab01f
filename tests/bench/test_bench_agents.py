"""Benchmark: one MRPL update at the paper's sizes, against the machine's own matmul rate.

The paper's meta-batch (16 tasks x 256 transitions, context 256) through the paper's networks
(TCRP 3x300, twin Q and V 3x300, TEN 3x200, 5-D z: 822k parameters), on batches sampled from
replay buffers filled by real rollouts of the ``sim`` suite. Reported in ``extra_info``:
updates/s, the FLOPs of one update (counted by ``torch.utils.flop_counter`` over forward and
backward), the achieved GFLOP/s, and that as a fraction of a 2048x2048 float32 matmul's GFLOP/s
measured in the same run (and, for bf16, of a bf16 matmul too). The authors' released code does
5.4 updates/s on 2 threads at these sizes (measured on this machine kind); the goal is twice that.
"""

from __future__ import annotations

import time

import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode

import agents
from tasks import suites

THREADS = 2
AUTHORS_UPDATES_PER_S = 5.4
"""The authors' released implementation on this machine kind, 2 threads (measured)."""


def matmul_gflops(dtype: torch.dtype, n: int = 2048, seconds: float = 0.5) -> float:
    a, b = torch.ones(n, n, dtype=dtype), torch.ones(n, n, dtype=dtype)
    torch.mm(a, b)
    reps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds or reps < 3:
        torch.mm(a, b)
        reps += 1
    return 2 * n**3 * reps / (time.perf_counter() - start) / 1e9


@pytest.fixture(scope="module")
def filled_agent_factory():
    """Paper-size agents whose buffers hold one real episode of each of 16 training tasks."""
    suite = suites.load("sim", "train", 0)
    tasks = suite.task_ids[:16]
    cache = {}

    def make(amp: bool):
        agent = agents.make("mrpl", seed=0, amp_bf16=amp)
        if "rows" not in cache:
            agent._collect(suite.sampler(0, threads=1), tasks, 1, posterior=False, to_context=True)
            cache["rows"] = {t: agent.rl_buffer.rows(t).copy() for t in tasks}
        else:
            for t, rows in cache["rows"].items():
                agent.rl_buffer.add(t, rows)
                agent.context_buffer.add(t, rows)
        return agent, tasks

    return make


@pytest.mark.bench
@pytest.mark.parametrize("amp", [False, True], ids=["float32", "bf16"])
def test_mrpl_update_paper_size(benchmark, filled_agent_factory, amp: bool) -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(THREADS)
    try:
        agent, tasks = filled_agent_factory(amp)
        cfg, learner = agent.config, agent.learner
        rng = agent._rng
        rl = torch.from_numpy(agent.rl_buffer.sample(tasks, cfg.batch_size, rng))
        ctx = torch.from_numpy(agent.context_buffer.sample(tasks, cfg.context_batch_size, rng))
        generator = torch.Generator().manual_seed(0)

        def step() -> None:
            learner.update(rl, ctx, generator)

        with FlopCounterMode(display=False) as counter:
            step()
        flops = counter.get_total_flops()
        step()
        timed = 3 if benchmark.disabled else 10
        start = time.perf_counter()
        for _ in range(timed):
            step()
        per_s = timed / (time.perf_counter() - start)
        peak32 = matmul_gflops(torch.float32)
        gflops = flops * per_s / 1e9
        info = {
            "threads": THREADS,
            "dtype": "bf16" if amp else "float32",
            "parameters": learner.parameter_count(),
            "tasks_x_batch": f"{len(tasks)}x{cfg.batch_size}",
            "context": cfg.context_batch_size,
            "updates_per_s": round(per_s, 2),
            "gflop_per_update": round(flops / 1e9, 2),
            "achieved_gflops": round(gflops, 1),
            "matmul_f32_gflops": round(peak32, 1),
            "fraction_of_f32_matmul": round(gflops / peak32, 3),
            "speedup_vs_authors": round(per_s / AUTHORS_UPDATES_PER_S, 2),
        }
        if amp:
            peak16 = matmul_gflops(torch.bfloat16)
            info["matmul_bf16_gflops"] = round(peak16, 1)
            info["fraction_of_bf16_matmul"] = round(gflops / peak16, 3)
        benchmark.extra_info.update(info)
        print(info)
        assert learner.parameter_count() == 822_319
        assert flops > 0 and per_s > 0
        benchmark.pedantic(step, rounds=5, iterations=1, warmup_rounds=1)
    finally:
        torch.set_num_threads(threads)
