"""Cell seeds come from the cell's identity through stable hashes, never from Python's salted hash()."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from benchmark.runner.seeds import (
    PUBLISHED_SEEDS,
    cell_seed,
    derive_seed,
    session_seed,
    stable_hash,
    training_seed,
)


def test_seeds_are_fixed_numbers():
    # zlib.crc32 of b"sim"; a change here would silently change every published result
    assert stable_hash("sim") == 0x2ECAC210
    assert cell_seed(0, "sim", "mrpl") == 2057027874
    assert len(PUBLISHED_SEEDS) == 10 and len(set(PUBLISHED_SEEDS)) == 10
    assert cell_seed(0, "sim", "mrpl") == training_seed(0, "mrpl")


def test_seeds_differ_by_identity():
    seeds = {
        cell_seed(s, suite, m)
        for s in range(3)
        for suite in ("sim", "pegs14")
        for m in ("mrpl", "pearl", "he-ng")
    }
    assert len(seeds) == 18
    assert derive_seed(1, "3") != derive_seed(1, 3)
    assert len({session_seed(123, task, session) for task in range(20) for session in range(3)}) == 60


def test_seeds_are_the_same_in_another_process_with_another_hash_salt():
    code = "from benchmark.runner.seeds import cell_seed; print(cell_seed(7, 'pegs14', 'mrpl-nodemo'))"
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert int(out.stdout) == cell_seed(7, "pegs14", "mrpl-nodemo")


def test_bad_seed():
    with pytest.raises(ValueError, match="non-negative integer"):
        derive_seed(-1, "x")


def test_cell_seeds_are_the_tree_below_the_cell_and_training_seeds():
    from benchmark.runner.seeds import CellSeeds

    seeds = CellSeeds.of(2, "sim-tasknoise", "mrpl-nodemo", "mrpl")
    assert seeds.cell == cell_seed(2, "sim-tasknoise", "mrpl-nodemo")
    assert seeds.training == training_seed(2, "mrpl") == cell_seed(2, "sim", "mrpl")
    assert seeds.training_sampler() == derive_seed(seeds.training, "train-sampler")
    assert seeds.adaptation_rollout(41, 3) == session_seed(seeds.cell, 41, 3)
    assert seeds.adaptation_agent(3) == derive_seed(seeds.cell, "agent", 3)
    assert seeds.evaluation_rollout("mrpl", 5, 41) == derive_seed(seeds.training, "eval", "mrpl", 5, 41)
    draws = {seeds.adaptation_agent(s) for s in range(5)}
    draws |= {seeds.evaluation_agent(m) for m in ("mrpl", "pearl")}
    assert len(draws) == 7
    baseline = CellSeeds.of(0, "sim", "he-dg", None)
    assert baseline.training is None
    with pytest.raises(ValueError, match="trains nothing"):
        baseline.training_sampler()


def test_each_planned_cell_hands_out_the_seeds_of_its_identity(tmp_path):
    from benchmark.config import load_profile
    from benchmark.runner.grid import plan
    from benchmark.runner.seeds import CellSeeds

    for spec in plan(load_profile("smoke"), tmp_path):
        assert spec.seeds == CellSeeds.of(spec.cell.seed, spec.cell.suite, spec.cell.method, spec.recipe)
        assert spec.config["cell_seed"] == spec.seeds.cell
        assert spec.config.get("training_seed") == spec.seeds.training
