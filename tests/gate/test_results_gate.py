"""Results gate: the smoke profile, run end to end with fixed seeds, reproduces committed metrics.

This is the fast end-to-end path of CI: every method of the smoke profile meta-trains (tiny
budgets), adapts on both suites and writes its logs through the real runner; the per-cell
aggregates below are compared with ``tests/expected/smoke_metrics.csv``, which a real run of the
same command wrote.

Exactness: the runner is bit-deterministic on one machine (one torch thread per cell, seeded
everything), so on a platform known to reproduce the file the comparison is exact.
``tests/expected/smoke_platform.json`` lists those platforms: the one that wrote the file and any
other that has since reproduced every metric of it exactly. On another platform floating-point
kernels may differ; then the physics-only methods (he-ng, he-dg, random-search, he-probe,
he-spiral, he-spiral-trials) must still agree within 1e-9 and the learners, whose training
amplifies any last-bit difference, are reported but not compared.

After an intended change of results, rewrite the expected files with
``MRPL_UPDATE_EXPECTED=1 pytest tests/gate`` and commit them with the change that caused them. On
a new platform, ``MRPL_ADD_PLATFORM=1 pytest tests/gate`` compares every metric exactly and, only
if all agree, adds the platform to the list.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest
import torch

from agents.precision import cpu_has_native_bf16
from benchmark.runner.manifest import cpu_fields, cpu_model

REPO = Path(__file__).resolve().parents[2]
EXPECTED = REPO / "tests" / "expected" / "smoke_metrics.csv"
PLATFORM = REPO / "tests" / "expected" / "smoke_platform.json"
PHYSICS_ONLY = {"he-ng", "he-dg", "random-search", "he-probe", "he-spiral", "he-spiral-trials"}


def platform_fingerprint() -> dict[str, str]:
    """What decides whether two machines give bit-identical floating point here.

    The model name alone does not: "AMD EPYC" names Zen 2 (AVX2) and Zen 4 (AVX-512) alike, and
    torch and oneDNN pick different kernels on them. So the CPU's family and model numbers and the
    kernel set torch dispatches to are part of it, and whether the CPU computes bf16 natively
    (the kernels torch picks may follow it; the smoke profile's precision does not: float32)."""
    cpu = cpu_fields()
    return {
        "cpu": cpu_model(),
        "cpu_family_model": f"{cpu.get('cpu family', '?')}/{cpu.get('model', '?')}",
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "native_bf16": str(cpu_has_native_bf16()),
        "machine": platform.machine(),
        "torch": torch.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
    }


def read_platforms() -> list[dict[str, str]]:
    """The platforms known to reproduce the expected metrics bit for bit."""
    return json.loads(PLATFORM.read_text())


def write_platforms(platforms: list[dict[str, str]]) -> None:
    PLATFORM.write_text(json.dumps(platforms, indent=1, sort_keys=True) + "\n")


def cell_metrics(results: Path) -> pd.DataFrame:
    """One row per (suite, method, seed, metric): aggregates of the cell's adapt.csv and train.csv."""
    rows = []
    for cell in sorted((results / "smoke").glob("*/*/seed=*")):
        if not (cell / "DONE").exists():
            raise AssertionError(f"{cell} has no DONE marker")
        suite, method, seed = cell.parts[-3], cell.parts[-2], cell.name.split("=", 1)[1]
        adapt = pd.read_csv(cell / "adapt.csv")
        for metric in ("return", "success"):
            values = adapt.loc[adapt.metric == metric, "value"]
            rows.append((suite, method, int(seed), f"adapt_mean_{metric}", float(values.mean())))
        if (cell / "train.csv").exists():
            train = pd.read_csv(cell / "train.csv")
            evals = train[train.metric == "eval_return"]
            last = evals[evals.iteration == evals.iteration.max()]
            for protocol, group in last.groupby("method"):
                rows.append(
                    (suite, method, int(seed), f"final_eval_return[{protocol}]", float(group.value.mean()))
                )
    return pd.DataFrame(rows, columns=["suite", "method", "seed", "metric", "value"])


@pytest.fixture(scope="module")
def smoke_results(smoke_checkout: Path) -> Path:
    """The results folder of the session's one smoke run (``tests/conftest.py``: the README's
    command, local backend, ``PYTHONHASHSEED=0``)."""
    return smoke_checkout / "results"


def test_smoke_profile_reproduces_committed_metrics(smoke_results: Path) -> None:
    measured = cell_metrics(smoke_results)
    assert len(measured) > 0
    assert set(measured.method) >= {"mrpl", "pearl", "maml", "he-ng"}, "smoke profile lost methods"
    if os.environ.get("MRPL_UPDATE_EXPECTED") == "1":
        EXPECTED.parent.mkdir(parents=True, exist_ok=True)
        measured.to_csv(EXPECTED, index=False, float_format="%.17g")
        write_platforms([platform_fingerprint()])
        pytest.skip("expected metrics rewritten; commit tests/expected/")
    expected = pd.read_csv(EXPECTED)
    key = ["suite", "method", "seed", "metric"]
    merged = expected.merge(
        measured, on=key, how="outer", suffixes=("_expected", "_measured"), indicator=True
    )
    missing = merged[merged._merge != "both"]
    assert missing.empty, f"cells or metrics differ from the expected set:\n{missing[key + ['_merge']]}"
    adding = os.environ.get("MRPL_ADD_PLATFORM") == "1"
    same_platform = adding or platform_fingerprint() in read_platforms()
    compared = merged if same_platform else merged[merged.method.isin(PHYSICS_ONLY)]
    tol = 0.0 if same_platform else 1e-9
    diff = (compared.value_expected - compared.value_measured).abs()
    both_nan = compared.value_expected.isna() & compared.value_measured.isna()
    bad = compared[~both_nan & ~(diff <= tol)]
    assert bad.empty, (
        f"{len(bad)} smoke metrics moved (tolerance {tol}, same platform: {same_platform}):\n"
        f"{bad[key + ['value_expected', 'value_measured']].to_string()}"
    )
    if adding and platform_fingerprint() not in read_platforms():
        write_platforms([*read_platforms(), platform_fingerprint()])
        pytest.skip("every smoke metric matched exactly; platform added, commit tests/expected/")
