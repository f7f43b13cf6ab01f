"""tools.trial_information on a real smoke run: its ``mean`` policy is the Oracle-Trials bracket itself.

The tool re-runs the ``oracle-trials`` cell's sessions with its own choice of z; told the mean of
the end states (what the bracket is told) it must reproduce the cell's logged successes exactly,
and before the first trial every estimate from end states is the demonstration's own.
"""

from __future__ import annotations

import csv

import pandas as pd

from tools import trial_information


def test_the_mean_policy_reproduces_the_oracle_trials_cell(tmp_path, grid_runner):
    results = tmp_path / "results"
    grid = ["--suites", "sim", "--methods", "mrpl-privileged", "oracle-trials", "--seeds", "0"]
    done = grid_runner(results, grid + ["--set", "run.iterations=1"])
    assert done.returncode == 0, done.stderr[-2000:]
    out = tmp_path / "trials.csv"
    code = trial_information.main(
        [str(results / "smoke"), "--seeds", "0", "--sessions", "1", "--trials", "3", "--out", str(out)]
    )
    assert code == 0
    with open(out) as handle:
        rows = list(csv.DictReader(handle))
    assert {r["policy"] for r in rows} == set(trial_information.POLICIES)
    logged = pd.read_csv(results / "smoke" / "sim" / "oracle-trials" / "seed=0" / "adapt.csv")
    logged = logged[(logged.metric == "success") & (logged.session == 0)]
    expected = {(int(r.task), int(r.trial)): float(r.value) for r in logged.itertuples()}
    mine = {(int(r["task"]), int(r["trial"])): float(r["success"]) for r in rows if r["policy"] == "mean"}
    assert mine == expected
    first = [r for r in rows if r["trial"] == "0"]
    assert all(r["error_mean_mm"] == r["error_midrange_mm"] for r in first)


def test_it_refuses_a_missing_cell_in_one_line(tmp_path, capsys):
    (tmp_path / "sim").mkdir()
    assert trial_information.main([str(tmp_path), "--seeds", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: no cell of sim for oracle-trials seed 0") and "\n" not in err
