"""Figures, Table I and the claims report end to end on a real (smoke) results store."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark.analysis import claims, figures, frames, generate_all, load_results, stats, table
from benchmark.analysis.aggregate import score_matrix
from benchmark.analysis.methods import PEGS14
from tasks import suites

REPO = Path(__file__).resolve().parents[2]
EXPECTED = [
    "fig3.png",
    "fig3.pdf",
    "fig3.csv",
    "fig4.png",
    "fig4.pdf",
    "fig4.csv",
    "fig7.png",
    "fig7.pdf",
    "fig7.csv",
    "table1.csv",
    "table1.md",
    "table1.tex",
    "table1_extended.csv",
    "table1_extended.md",
    "table1_extended.tex",
    "sensitivity.csv",
    "sensitivity_by_trial.csv",
    "gains.csv",
    "sensitivity.md",
    "sensitivity.png",
    "sensitivity.pdf",
    "budgets.csv",
    "budgets.md",
    "encoder_info.png",
    "encoder_info.pdf",
    "encoder_info.csv",
    "hero.csv",
    "hero.png",
    "hero.pdf",
    "claims.md",
    "verdicts.md",
    "verdicts.csv",
    "zero_trial.csv",
    "zero_trial_against.csv",
    "index.md",
]


@pytest.fixture(scope="module")
def generated(smoke_store, tmp_path_factory) -> tuple[Path, list[Path], float]:
    out = tmp_path_factory.mktemp("figures")
    start = time.perf_counter()
    paths = generate_all(smoke_store, out)
    return out, paths, time.perf_counter() - start


def test_every_output_is_written(generated):
    out, paths, seconds = generated
    assert [p.name for p in paths] == EXPECTED
    for path in paths:
        assert path.is_file() and path.stat().st_size > 0, path
    assert (out / "fig3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "fig3.pdf").read_bytes()[:5] == b"%PDF-"
    print(f"generate_all on the cheap smoke store: {seconds:.1f} s")


def test_same_results_give_byte_identical_files(smoke_store, generated, tmp_path):
    """A second generation, in a fresh process through the CLI with another hash seed, is identical."""
    out, paths, _ = generated
    env = {k: v for k, v in os.environ.items() if k != "PYTHONHASHSEED"}
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "figures", "--results", str(smoke_store), "--out", str(tmp_path)],
        cwd=REPO, env={**env, "PYTHONHASHSEED": "12345"}, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    for first in paths:
        second = tmp_path / first.name
        assert first.read_bytes() == second.read_bytes(), f"{first.name} differs between two runs"


def test_no_timestamps_or_versions_in_the_files(generated):
    out, _, _ = generated
    pdf = (out / "fig3.pdf").read_bytes()
    assert b"/CreationDate" not in pdf and b"/Producer" not in pdf and b"Matplotlib" not in pdf
    assert b"Software" not in (out / "fig3.png").read_bytes()


def test_figures_show_what_exists_and_say_what_is_missing(generated):
    out, _, _ = generated
    fig3 = pd.read_csv(out / "fig3.csv")
    assert set(fig3.loc[fig3["panel"] == "a", "method"]) == {"maml"}
    assert set(fig3.loc[fig3["panel"] == "b", "method"]) == {"maml", "he-ng", "he-dg", "random-search"}
    assert (fig3["low"] <= fig3["point"] + 1e-12).all() and (fig3["point"] <= fig3["high"] + 1e-12).all()
    # Fig. 3b shifts HE-DG by its one demonstration, and nothing else
    mean = fig3[fig3["statistic"] == "mean"]
    assert (
        mean.loc[mean["method"] == "he-dg", "x"] - mean.loc[mean["method"] == "he-dg", "trial"] == 1
    ).all()
    assert (mean.loc[mean["method"] == "he-ng", "x"] == mean.loc[mean["method"] == "he-ng", "trial"]).all()
    index = (out / "index.md").read_text()
    assert "Missing (no finished cells): MRPL, PEARL." in index
    assert "3 seeds (1 session each, averaged) x 3 tasks" in index
    assert "2 seeds (1 session each, averaged) x 14 tasks" in index
    fig7 = pd.read_csv(out / "fig7.csv")
    assert set(fig7["label"]) == {"all", *PEGS14}


def test_curve_points_are_the_bootstrap_of_the_logged_trials(smoke_store, generated):
    """A Fig. 3b point recomputed from adapt.csv with plain pandas, seeds x tasks."""
    out, _, _ = generated
    raw = pd.concat(
        [
            pd.read_csv(p).assign(seed=int(p.parent.name.split("=")[1]))
            for p in sorted((smoke_store / "smoke" / "sim" / "he-ng").glob("seed=*/adapt.csv"))
        ]
    )
    zero = raw[(raw["metric"] == "return") & (raw["trial"] == 0)]
    matrix = zero.pivot(index="seed", columns="task", values="value").to_numpy()
    expected = stats.mean_interval(matrix)  # the t-interval over the seeds' means over tasks
    fig3 = pd.read_csv(out / "fig3.csv")
    row = fig3[(fig3["method"] == "he-ng") & (fig3["trial"] == 0) & (fig3["statistic"] == "mean")].iloc[0]
    assert row["point"] == pytest.approx(zero["value"].mean(), rel=1e-5)
    assert (row["low"], row["high"]) == pytest.approx((expected.low, expected.high), rel=1e-5)


def test_success_by_trial_is_the_seed_bootstrap_of_each_trial(smoke_store, generated):
    """The sensitivity report's per-trial success: at each trial, sessions averaged per seed, each seed
    scored by its mean over the tasks, the t-interval over the seeds clipped to [0, 1] (recomputed here
    from adapt.csv with plain pandas)."""
    out, _, _ = generated
    raw = pd.concat(
        [
            pd.read_csv(p).assign(seed=int(p.parent.name.split("=")[1]))
            for p in sorted((smoke_store / "smoke" / "sim" / "he-dg").glob("seed=*/adapt.csv"))
        ]
    )
    success = raw[raw["metric"] == "success"]
    by_trial = pd.read_csv(out / "sensitivity_by_trial.csv")
    mine = by_trial[(by_trial["suite"] == "sim") & (by_trial["method"] == "he-dg")]
    assert sorted(mine["trial"]) == sorted(success["trial"].unique())
    for trial, at in success.groupby("trial"):
        matrix = at.groupby(["seed", "task"])["value"].mean().unstack("task").to_numpy()
        seed_scores = matrix.mean(axis=1)  # each seed scored by its mean over the tasks
        half = 4.302652729911275 * seed_scores.std(ddof=1) / np.sqrt(3)  # t_{2, 0.975}
        expected = stats.Interval(
            seed_scores.mean(),
            max(0.0, seed_scores.mean() - half),
            min(1.0, seed_scores.mean() + half),
            (3,),
            3,
        )
        row = mine[mine["trial"] == trial].iloc[0]
        assert (row["point"], row["low"], row["high"]) == pytest.approx(
            (expected.point, expected.low, expected.high), rel=1e-5
        )
    assert "## Success by adaptation trial" in (out / "sensitivity.md").read_text()


def test_training_curve_is_the_logged_evaluation(smoke_store, generated):
    """Fig. 3a's MAML points are the mean eval return over seeds x eval tasks of train.csv."""
    out, _, _ = generated
    raw = pd.concat(
        [pd.read_csv(p) for p in sorted((smoke_store / "smoke" / "sim" / "maml").glob("seed=*/train.csv"))]
    )
    evals = raw[raw["metric"] == "eval_return"]
    fig3 = pd.read_csv(out / "fig3.csv")
    curve = fig3[(fig3["panel"] == "a") & (fig3["statistic"] == "mean")].sort_values("iteration")
    assert list(curve["iteration"]) == sorted(evals["iteration"].unique())
    for _, point in curve.iterrows():
        at = evals[evals["iteration"] == point["iteration"]]
        assert point["point"] == pytest.approx(at["value"].mean(), rel=1e-5)
        assert point["x"] == at["env_steps"].iloc[0]
        assert point["n_seeds"] == 3 and point["n_tasks"] == at["task"].nunique()


def test_training_matrices_for_the_claims(smoke_store):
    results = load_results(smoke_store)
    final = claims.training_matrix(results, "maml", "final")
    horizon = claims.last_env_steps(results, "maml")
    area = claims.training_matrix(results, "maml", "auc", horizon)
    evals = results.train[(results.train["method"] == "maml") & (results.train["metric"] == "eval_return")]
    first = score_matrix(evals[evals["iteration"] == 0], "value", run=("seed",))
    assert final.values.shape == area.values.shape == first.values.shape == (3, evals["task"].nunique())
    # two evaluations, at 0 and at the horizon: the mean of the linear interpolation is their average
    np.testing.assert_allclose(area.values, (first.values + final.values) / 2)
    with pytest.raises(claims.NotEnoughData, match="no meta-training evaluations of MRPL"):
        claims.last_env_steps(results, "mrpl")


def test_table_numbers_match_the_logs(smoke_store, generated):
    out, _, _ = generated
    rows = pd.read_csv(out / "table1_extended.csv")
    assert set(rows["peg"]) == set(PEGS14) and len(rows) == 3 * 14
    raw = pd.concat(
        [
            pd.read_csv(p).assign(seed=int(p.parent.name.removeprefix("seed=")))
            for p in sorted((smoke_store / "smoke" / "pegs14" / "he-dg").glob("seed=*/adapt.csv"))
        ]
    )
    for peg in ("S-2", "USB"):
        own = raw[raw["label"] == peg]
        success = own[own["metric"] == "success"]
        row = rows[(rows["method"] == "he-dg") & (rows["peg"] == peg)].iloc[0]
        assert row["suite"] == "pegs14"
        # all trials: balanced seeds, so the mean over seeds of their means is the pooled mean
        assert row["success_rate_all"] == pytest.approx(100 * success["value"].mean(), rel=1e-5)
        # the paper's rule, recomputed here: per session, the trials after its first success (all of
        # them, as failures, when it has none), pooled per seed, then averaged over seeds
        kept, never = [], 0
        for _, session in success.sort_values("trial").groupby(["seed", "session"]):
            hits = session.loc[session["value"] == 1, "trial"]
            kept.append(session[session["trial"] > hits.min()] if not hits.empty else session)
            never += hits.empty
        after = pd.concat(kept)
        assert row["n_trials_after"] == len(after)
        assert row["n_sessions_no_insertion"] == never
        expected_rate = after.groupby("seed")["value"].mean().mean() if not after.empty else np.nan
        assert row["success_rate"] == pytest.approx(100 * expected_rate, rel=1e-5, nan_ok=True)
        assert row["n_trials"] == len(success) == 2 * 1 * 2  # seeds x sessions x trials
        zero = success[success["trial"] == 0]["value"].mean()
        assert row["zero_trial_rate"] == pytest.approx(100 * zero, rel=1e-5)
        assert bool(row["zero_trial"]) == (zero >= table.ZERO_TRIAL_MARK)
        steps = own[own["metric"] == "insertion_step"].dropna(subset=["value"])
        if steps.empty:
            assert np.isnan(row["insertion_steps_all"])
        else:  # a mean over seeds of each seed's mean; the CSV holds 6 significant digits
            expected = steps.groupby("seed")["value"].mean().mean()
            assert row["insertion_steps_all"] == pytest.approx(expected, rel=1e-5)
    main = (out / "table1.md").read_text()
    assert "MRPL (paper)" in main and "| 100 | 100 | 100 | 100 | 83 | 70 | 97 |" in main  # the paper's row
    tex = (out / "table1.tex").read_text()
    assert r"\begin{tabular}" in tex and r"\checkmark" in tex


def test_claims_need_the_methods_they_compare(generated):
    out, _, _ = generated
    text = (out / "claims.md").read_text()
    gain_rows = ("| suite ", "| sim ", "| sim-tasknoise ")  # the gain-over-start table
    claims_part, by_role = text.split("## Every method at zero trial, by role", 1)
    lines = [
        line
        for line in claims_part.splitlines()
        if line.startswith("| ") and "verdict" not in line and not line.startswith(gain_rows)
    ]
    about_mrpl = [c for c in claims.CLAIMS if claims.about_mrpl(c)]  # again under the code's reading
    assert len(lines) == len(claims.CLAIMS) + len(claims.EXTENSION_CLAIMS) + len(about_mrpl)
    # no MRPL, PEARL or MAML in this store; claims on the pegs are n/a in the method-readings section
    assert all("**not enough data**" in line or "n/a (a claim on the pegs" in line for line in lines)
    assert "`mrpl-demo-aim` on `sim`" in text
    assert "no finished sim cells of MRPL" in text
    # every method of the store is listed by its declared role, set against the baselines it holds
    assert "| role | method | zero-trial success | - Random search | - HE-DG |" in by_role
    assert "| learned method | MAML | " in by_role and "| baseline | HE-NG | " in by_role


def test_claim_statistics_on_real_matrices(smoke_store):
    results = load_results(smoke_store)
    x, y = claims.same_data(results, "sim", "he-dg", "he-ng")
    assert x.values.shape == y.values.shape == (3, 3)  # rows = 3 seeds (1 session each), 3 tasks
    interval = claims.difference(x, y, "he-dg", "he-ng")
    assert interval.how == "Welch t" and interval.low <= interval.point <= interval.high
    same = claims.difference(x, x, "he-dg", "he-dg")
    assert same.point == 0.0
    with pytest.raises(claims.NotEnoughData, match="2 seed"):  # two seeds on pegs14: too few for a CI
        claims.at_trial(results, "pegs14", "he-ng", "first", metric="success", task="label")
    pegs = results.trials[(results.trials["suite"] == "pegs14") & (results.trials["method"] == "he-ng")]
    first = score_matrix(pegs[pegs["trial"] == 0], "success", task="label")
    assert first.values.shape == (2, 14) and set(first.tasks) == set(PEGS14)


def test_unfinished_cells_are_skipped_with_a_warning(smoke_store, tmp_path):
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    unfinished = copy / "smoke" / "sim" / "he-ng" / "seed=1"
    (unfinished / "DONE").unlink()
    with pytest.warns(frames.IncompleteCellWarning, match=r"he-ng.seed=1"):
        results = load_results(copy)
    assert results.incomplete == [unfinished]
    assert results.seeds("sim", "he-ng") == [0, 2]
    _, report = claims.write(results, tmp_path / "out")
    assert "1 unfinished cell(s) skipped: `sim/he-ng/seed=1`" in report.read_text()


def test_pegs14_cells_without_a_grasp_record_are_the_loose_reading(smoke_store, tmp_path):
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    cell = copy / "smoke" / "pegs14" / "he-dg" / "seed=0"
    config = json.loads((cell / "config.json").read_text())
    assert config["grasp"] == suites.info("pegs14").grasp  # the runner records the reading
    del config["grasp"]  # as a cell made before the record (the shipped reference logs) reads
    (cell / "config.json").write_text(json.dumps(config))
    results = load_results(copy)
    assert results.relabelled == [cell]
    assert results.seeds("pegs14-loosegrasp", "he-dg") == [0] and results.seeds("pegs14", "he-dg") == [1]
    # Fig. 7 is drawn for the loose grasp once the results hold it; the smoke profile runs none
    assert figures.fig7_readings(results) == ["pegs14", "pegs14-loosegrasp"]
    assert figures.fig7_readings(load_results(smoke_store)) == ["pegs14"]
    out = tmp_path / "out"
    _, report = claims.write(results, out)
    assert "1 `pegs14` cell(s) record no grasp reading" in report.read_text()
    table.write(results, out)
    assert "1 cells of `pegs14/` record no grasp reading" in (out / "table1_extended.md").read_text()
    twin = copy / "smoke" / "pegs14-loosegrasp" / "he-dg" / "seed=0"
    shutil.copytree(cell, twin)
    with pytest.raises(ValueError, match="exists too: move or remove one of them"):
        load_results(copy)


@pytest.mark.parametrize("damage", ["truncate", "lines", "text", "header"])
def test_a_corrupt_csv_is_one_error_naming_the_file(smoke_store, tmp_path, damage):
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    target = copy / "smoke" / "pegs14" / "he-dg" / "seed=0" / "adapt.csv"
    text = target.read_text()
    if damage == "truncate":
        target.write_text(text[: len(text) // 2].rsplit(",", 2)[0])
    elif damage == "lines":  # cut at a line end: the newline is there, the last row lost a field
        target.write_text(text[: len(text) // 2].rsplit(",", 1)[0] + "\n")
    elif damage == "text":
        target.write_text(text.replace(",return,", ",return,abc", 1))
    else:
        target.write_text(text.replace("session", "sesion", 1))
    with pytest.raises(ValueError, match=r"corrupt results file .*pegs14/he-dg/seed=0/adapt.csv") as error:
        load_results(copy)
    assert "\n" not in str(error.value)


def test_the_reward_reading_is_read_and_captioned(smoke_store, generated, tmp_path):
    """Cells record their reward reading in config.json; one that records none predates the readings and
    ran the true distance. Every figure and table caption says which the cells ran."""
    out, _, _ = generated
    results = load_results(smoke_store)
    recorded = {c.reward_recorded for c in results.cells}
    index = (out / "index.md").read_text()
    assert index.count("Reward: ") >= 4 and "Reward: " in (out / "table1.md").read_text()
    assert (
        "Reward: " in (out / "claims.md").read_text() and "Reward: " in (out / "sensitivity.md").read_text()
    )
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    cell = copy / "smoke" / "sim" / "he-ng" / "seed=0"
    config = json.loads((cell / "config.json").read_text())
    config.pop("reward", None)
    (cell / "config.json").write_text(json.dumps(config))
    other = copy / "smoke" / "sim" / "he-ng" / "seed=1"
    config = json.loads((other / "config.json").read_text())
    config["reward"] = "estimated" if config.get("reward") != "estimated" else "true-distance"
    (other / "config.json").write_text(json.dumps(config))
    mixed = load_results(copy)
    by_path = {c.path: c for c in mixed.cells}
    assert by_path[cell].reward == frames.LEGACY_REWARD and not by_path[cell].reward_recorded
    assert by_path[other].reward_recorded
    caption = mixed.reward_caption(["sim"])
    assert caption.startswith("Rewards MIXED") and "record none" in caption
    assert recorded <= {True, False}


def test_the_episode_end_is_recorded_read_and_captioned_beside_the_reward(smoke_store, generated, tmp_path):
    """Cells record their episode-end reading in config.json and manifest.json; one that records none
    predates the readings and ran ``terminal``. Every caption that names the reward names it."""
    out, _, _ = generated
    results = load_results(smoke_store)
    for cell in results.cells:
        assert json.loads((cell.path / "config.json").read_text())["episode_end"] == "terminal"
        assert json.loads((cell.path / "manifest.json").read_text())["episode_end"] == "terminal"
    index = (out / "index.md").read_text()
    assert index.count("Episode end: terminal") == index.count("Reward: estimated") >= 4
    for name in ("table1.md", "claims.md", "sensitivity.md"):
        assert "Reward: " in (text := (out / name).read_text()) and "Episode end: terminal" in text
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    cell = copy / "smoke" / "sim" / "he-ng" / "seed=0"
    config = json.loads((cell / "config.json").read_text())
    config.pop("episode_end")
    (cell / "config.json").write_text(json.dumps(config))
    assert {c.episode_end for c in load_results(copy).cells} == {"terminal"}  # absent: terminal
    config["episode_end"] = "fixed-horizon"
    (cell / "config.json").write_text(json.dumps(config))
    mixed = load_results(copy)
    caption = mixed.reward_caption(["sim"])
    assert "Episode ends MIXED: fixed-horizon (1 cells), terminal (" in caption
    assert mixed.reward_caption(["pegs14"]).endswith(
        "Episode end: terminal, an episode ends at its first success."
    )


def test_gains_are_the_seed_differences_of_the_logged_evaluations(smoke_store):
    """MAML's gain over its start, recomputed from train.csv: per seed, the mean eval success over the
    last two evaluations minus iteration 0's, its t-interval over the 3 seeds."""
    from benchmark.analysis import gains

    results = load_results(smoke_store)
    table = gains.compute(results)
    row = table[(table["suite"] == "sim") & (table["method"] == "maml")].iloc[0]
    evals = results.train[(results.train["method"] == "maml") & (results.train["metric"] == "eval_success")]
    per_seed = evals.groupby(["seed", "iteration"])["value"].mean().unstack("iteration")
    last = per_seed.columns.sort_values()[-gains.LAST_EVALUATIONS :]
    gain = per_seed[last].mean(axis=1) - per_seed[0]
    expected = stats.t_bounds(gain.to_numpy())
    assert (row["gain"], row["n_seeds"]) == (pytest.approx(float(expected[0])), 3)
    assert row["ends_below_start"] == bool(gain.mean() < 0)
    assert row["random_search"] == pytest.approx(
        results.trials.query("suite == 'sim' and method == 'random-search' and trial == 0")
        .groupby("seed")["success"]
        .mean()
        .mean()
    )
    assert "he-ng" not in set(table["method"])  # a controller learns nothing: no gain row
