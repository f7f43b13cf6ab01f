"""The front-door figure's numbers are the analysis's own, read from the shipped reference logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark.analysis import hero, load_results
from benchmark.analysis.methods import is_privileged

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    return hero.compute(load_results(REPO / "results" / "reference"))


def test_zero_trial_success_is_the_sensitivity_studys(frame: pd.DataFrame) -> None:
    """On `sim` the figure's success and interval are the sensitivity study's, method by method."""
    study = pd.read_csv(REPO / "paper_figures" / "sensitivity.csv")
    sim = frame[frame["suite"] == "sim"].set_index("method")
    for row in study[study["suite"] == "sim"].itertuples():
        shown = sim.loc[row.method]
        assert np.isclose(shown.success, row.zero_trial_success, atol=1e-6), row.method
        assert np.isclose(shown.success_low, row.low, atol=1e-6), row.method
        assert int(shown.seeds) == row.n_seeds


def test_both_suites_privileged_marks_and_steps_of_successes_only(frame: pd.DataFrame) -> None:
    assert set(frame["suite"]) == set(hero.hero_suites())
    assert all(frame["privileged"] == [is_privileged(m) for m in frame["method"]])
    assert all(frame.loc[frame["privileged"], "display_name"].str.endswith("[privileged]"))
    never = frame[frame["success"] == 0]
    assert never["steps"].isna().all() and (never["steps_seeds"] == 0).all()
    inserted = frame[frame["success"] > 0]
    steps = inserted["steps"]
    assert ((inserted["steps_low"] <= steps) & (steps <= inserted["steps_high"])).all()
    assert ((inserted["steps"] >= 1) & (inserted["steps"] <= 50)).all()  # a step of a 50-step episode


def test_the_shipped_csv_is_what_the_logs_give(frame: pd.DataFrame) -> None:
    shipped = pd.read_csv(REPO / "paper_figures" / "hero.csv")
    assert list(shipped["method"]) == list(frame["method"])
    assert np.allclose(shipped["success"], frame["success"], atol=1e-6)
    assert np.allclose(shipped["steps"], frame["steps"], atol=1e-4, equal_nan=True)
