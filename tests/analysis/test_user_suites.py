"""A user's suites, registered by their own module and passed with ``--import``, appear wherever their
declared tags place them: the sensitivity study and the claims for a reading of ``sim``, Table I
extended, a Fig. 7 of its own and the claims for a reading of ``pegs14``.

Two toy suites re-serve the built-in tasks under their own names: ``sim-toy`` (tagged a reading of
``sim``, trained on itself) and ``pegs14-toy`` (tagged a reading of ``pegs14``, evaluating the
models of ``sim``). The controllers HE-DG and HE-NG run on them and on the paper's two suites through
the runner's CLI, then ``figures`` draws them, both in subprocesses, so the test process's suite
registry never holds them.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from tasks import suites

REPO = Path(__file__).resolve().parents[2]
MODULE = """
from tasks import suites


def _renamed(name, base):
    def build(split, seed):
        return suites.Suite(name, split, seed, suites.load(base, split, seed).tasks)

    return build


suites.register(
    suites.SuiteInfo(
        "sim-toy", _renamed("sim-toy", "sim"), trained_on="sim-toy",
        description="the sim tasks under a toy name", tags=(suites.reading_of("sim"),),
    )
)
suites.register(
    suites.SuiteInfo(
        "pegs14-toy", _renamed("pegs14-toy", "pegs14"), trained_on="sim",
        grasp=suites.GRASP_WITHIN_CLEARANCE, description="the pegs under a toy name",
        tags=(suites.reading_of("pegs14"),),
    )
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
        [sys.executable, "-m", "benchmark", *args, "--import", "toy_user_suites"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.fixture(scope="module")
def drawn(tmp_path_factory) -> Path:
    """The figures folder of a small run of HE-DG and HE-NG on the two toy suites and the paper's two."""
    folder = tmp_path_factory.mktemp("user_suites")
    (folder / "toy_user_suites.py").write_text(MODULE)
    results, out = folder / "results", folder / "figures"
    run = ["run", "--profile", "smoke", "--backend", "serial", "--set", "run.skip=[]"]
    run += ["--suites", "sim", "sim-toy", "pegs14", "pegs14-toy", "--methods", "he-dg", "he-ng"]
    run += ["--seeds", "0", "1", "--results", str(results)]
    done = _cli(run, folder)
    if done.returncode != 0:
        pytest.fail(f"the toy run failed (exit {done.returncode}): {done.stderr.strip()[-2000:]}")
    done = _cli(["figures", "--results", str(results), "--out", str(out)], folder)
    assert done.returncode == 0, done.stderr[-2000:]
    return out


def test_a_reading_of_sim_is_in_the_sensitivity_study_with_its_description(drawn):
    rows = pd.read_csv(drawn / "sensitivity.csv")
    assert {"sim", "sim-toy"} <= set(rows["suite"])
    assert {"he-dg", "he-ng"} <= set(rows.loc[rows["suite"] == "sim-toy", "method"])
    assert "`sim-toy`: the sim tasks under a toy name" in (drawn / "sensitivity.md").read_text()


def test_a_reading_of_the_pegs_has_its_fig7_and_its_table_i_extended(drawn):
    curves = pd.read_csv(drawn / "fig7-toy.csv")
    assert {"he-dg", "he-ng"} <= set(curves["method"])
    assert "## Fig. 7 (pegs14-toy)" in (drawn / "index.md").read_text()
    extended = pd.read_csv(drawn / "table1_extended.csv")
    assert {"pegs14", "pegs14-toy"} <= set(extended["suite"])
    assert (
        "Table I extended (pegs14-toy, simulated: the pegs under a toy name)"
        in (drawn / "table1_extended.md").read_text()
    )


def test_every_claim_is_checked_on_the_toy_reading_of_its_suite(drawn):
    verdicts = pd.read_csv(drawn / "verdicts.csv")
    by_suite = verdicts.groupby("suite")["claim"].nunique()
    assert by_suite["sim-toy"] == by_suite["sim"] > 0
    assert by_suite["pegs14-toy"] == by_suite["pegs14"] > 0


def test_the_builtin_suites_are_chosen_by_their_tags():
    assert suites.the(suites.PAPER_TEXT) == "sim" and suites.the(suites.PAPER_PEGS) == "pegs14"
    assert suites.readings("sim") == ["sim", "sim-tasknoise", "sim-authors", "sim-fixedhorizon"]
    assert suites.readings("pegs14") == ["pegs14", "pegs14-loosegrasp"]
    assert all(suites.info(name).description for name in suites.names())


def test_a_suite_registers_once_under_a_folder_name():
    entry = suites.info("sim")
    with pytest.raises(ValueError, match="already registered"):
        suites.register(entry)
    with pytest.raises(ValueError, match="must match"):
        suites.register(suites.SuiteInfo("Sim/2", entry.build, trained_on="sim"))
    with pytest.raises(ValueError, match="unknown suite 'nowhere'"):
        suites.register(suites.SuiteInfo("toy", entry.build, trained_on="nowhere"))
    assert "toy" not in suites.names()
