"""A user's methods, registered by their own module and passed with ``--import``, appear wherever their
declared roles place them: Fig. 3a and 3b, Fig. 4, the sensitivity report and the claims report.

Two toy methods run the HE-NG controller: ``toy-learner`` (role ``method``, ``trains=True``: its cell
"meta-trains" one iteration that changes nothing, so it has the periodic evaluations of a training
curve) and ``toy-ablation`` (role ``ablation`` of MRPL, nothing to train). They run with HE-DG on
``sim`` through the runner's CLI, then ``figures`` draws them, both in subprocesses, so the test
process's registry never holds them.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
MODULE = """
from agents import registry

registry.register(
    "toy-learner", "agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig",
    trains=True, display_name="Toy learner", role="method",
)
registry.register(
    "toy-ablation", "agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig",
    trains=False, display_name="Toy ablation", role="ablation", ablation_of="mrpl",
)
"""


def _cli(args: list[str], module_dir: Path) -> subprocess.CompletedProcess:
    env = {
        **os.environ,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "OMP_NUM_THREADS": "1",
        "PYTHONHASHSEED": "0",
        "PYTHONPATH": os.pathsep.join([str(module_dir), str(REPO)]),
    }
    return subprocess.run(
        [sys.executable, "-m", "benchmark", *args, "--import", "toy_user_methods"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.fixture(scope="module")
def drawn(tmp_path_factory) -> Path:
    """The figures folder of a small run of the two toy methods and HE-DG on sim (three seeds)."""
    folder = tmp_path_factory.mktemp("user_methods")
    (folder / "toy_user_methods.py").write_text(MODULE)
    results, out = folder / "results", folder / "figures"
    run = ["run", "--profile", "smoke", "--backend", "serial", "--set", "run.skip=[]"]
    run += ["--suites", "sim", "--methods", "toy-learner", "toy-ablation", "he-dg"]
    run += ["--seeds", "0", "1", "2", "--set", "run.iterations=1", "--results", str(results)]
    done = _cli(run, folder)
    if done.returncode != 0:
        pytest.fail(f"the toy run failed (exit {done.returncode}): {done.stderr.strip()[-2000:]}")
    done = _cli(["figures", "--results", str(results), "--out", str(out)], folder)
    assert done.returncode == 0, done.stderr[-2000:]
    return out


def test_a_learned_user_method_is_in_fig3_and_an_ablation_in_fig4(drawn):
    fig3 = pd.read_csv(drawn / "fig3.csv")
    assert "toy-learner" in set(fig3.loc[fig3["panel"] == "a", "method"])  # its training curve
    panel_b = set(fig3.loc[fig3["panel"] == "b", "method"])
    assert {"toy-learner", "he-dg"} <= panel_b and "toy-ablation" not in panel_b
    fig4 = pd.read_csv(drawn / "fig4.csv")
    assert set(fig4["method"]) == {"toy-ablation"}  # MRPL, the method it ablates, did not run


def test_user_methods_are_in_the_sensitivity_report(drawn):
    rows = pd.read_csv(drawn / "sensitivity.csv")
    assert {"toy-learner", "toy-ablation", "he-dg"} <= set(rows["method"])
    text = (drawn / "sensitivity.md").read_text()
    assert "| Toy learner |" in text and "| Toy ablation |" in text


def test_user_methods_are_in_the_claims_report_by_role(drawn):
    text = (drawn / "claims.md").read_text()
    section = text.split("## Every method at zero trial, by role", 1)[1]
    assert "| role | method | zero-trial success | - HE-DG |" in section
    learner = next(line for line in section.splitlines() if "| Toy learner |" in line)
    assert learner.startswith("| learned method | Toy learner | ") and "(3 seeds)" in learner
    assert learner.rstrip(" |").endswith(("(above)", "(not above)", "(unresolved)"))  # against HE-DG
    assert any(line.startswith("| ablation | Toy ablation | ") for line in section.splitlines())
    assert any(
        line.startswith("| baseline | HE-DG | ") and line.endswith("| - |") for line in section.splitlines()
    )
