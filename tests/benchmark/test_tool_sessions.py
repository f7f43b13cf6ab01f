"""The tools that set methods side by side at zero trial share the runner's session loop
(``benchmark.runner.sessions.zero_trials``) and one seed derivation (``seeds.sequence_seed``), and
still reproduce what they shipped: HE-DG's row of ``results/baselines/zero_trial.csv``."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from tools import measure_baselines

REPO = Path(__file__).resolve().parents[2]


def test_measure_baselines_reproduces_its_shipped_row():
    shipped = pd.read_csv(REPO / "results/baselines/zero_trial.csv")
    expected = shipped[(shipped["suite"] == "sim") & (shipped["method"] == "he-dg")].iloc[0].to_dict()
    (measured,) = measure_baselines.measure("sim", ["he-dg"], int(expected["trials"]), 0)
    assert measured == expected
