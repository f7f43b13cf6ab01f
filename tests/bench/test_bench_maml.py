"""pytest-benchmark: one MAML-TRPO meta-iteration on the ``sim`` suite, at a scaled-down setting.

Setting: 5 tasks x 5 rollouts (2,500 env steps a meta-iteration), the reference 100x100 policy,
one inner step, 10 CG iterations; on one core of the development machine this takes a few
seconds. Where the time goes is recorded in ``extra_info`` (``sample_s``: rollouts, physics and
policy calls; ``update_s``: batches, the inner step and TRPO), averaged over the measured rounds,
so ``tox -e bench`` reports the split next to the timing.
"""

from __future__ import annotations

import pytest
import torch

from agents.maml import MAMLAgent, MAMLConfig
from tasks import suites

BENCH_CONFIG = MAMLConfig(meta_batch_size=5, rollouts_per_task=5)


@pytest.mark.bench
def test_bench_maml_meta_iteration(benchmark) -> None:
    torch.set_num_threads(1)
    sampler = suites.load("sim", "train", 0).sampler(0, threads=1)
    agent = MAMLAgent(BENCH_CONFIG, seed=0)
    agent.train_iteration(sampler)  # warm-up: compiles the scenes of the tasks it touches
    splits: list[dict[str, float]] = []

    def one_iteration() -> dict[str, float]:
        log = agent.train_iteration(sampler)
        splits.append(agent.last_timings)
        return log

    log = benchmark.pedantic(one_iteration, rounds=3, iterations=1)
    for key in ("sample_s", "update_s", "total_s"):
        benchmark.extra_info[key] = sum(s[key] for s in splits) / len(splits)
    info = benchmark.extra_info
    info["sample_fraction"] = info["sample_s"] / info["total_s"]
    assert 0 < log["env_steps"] <= 2 * 5 * 5 * 50
