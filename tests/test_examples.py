"""The examples/ scripts: a few steps of each (fast), bad input refused before any work, and the
measured bound of the first one (slow: Stable-Baselines3's SAC learns sim train task 0 in the
gymnasium env's default scale)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("gymnasium")
pytest.importorskip(
    "stable_baselines3", reason='the examples need Stable-Baselines3 (pip install -e ".[sb3]")'
)

from examples import meta_loop, sb3_sac  # noqa: E402
from tasks.gym_env import DEFAULT_SCALE  # noqa: E402

FEW = ["--steps", "40", "--learning-starts", "20", "--episodes", "1"]
"""A few steps: 20 of random actions, 20 with a SAC update after each."""


def _record(capsys) -> list[dict]:
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_the_sac_example_trains_and_evaluates_in_each_scale_asked(capsys, tmp_path):
    out = tmp_path / "sac.json"
    assert sb3_sac.main([*FEW, "--scale", "1", str(DEFAULT_SCALE), "--out", str(out)]) == 0
    records = _record(capsys)
    assert [r["scale"] for r in records] == [1.0, DEFAULT_SCALE]
    assert json.loads(out.read_text()) == records
    for r in records:
        assert (r["suite"], r["split"], r["task_id"], r["steps"], r["episodes"]) == ("sim", "train", 0, 40, 1)
        assert r["success_rate"] == float(sum(r["inserted"])) and len(r["inserted"]) == 1
        assert r["train_seconds"] > 0 and r["threads"] == 1


def test_the_meta_loop_example_meta_trains_and_adapts_from_the_demonstration(capsys, tmp_path):
    argv = [*FEW, "--adapt-steps", "10", "--train-tasks", "3", "--suite", "pegs14", "--test-task", "12"]
    assert meta_loop.main([*argv, "--out", str(tmp_path / "loop.json")]) == 0
    (record,) = _record(capsys)
    assert json.loads((tmp_path / "loop.json").read_text()) == record
    assert (record["suite"], record["train_suite"], record["train_tasks"]) == ("pegs14", "sim", 3)
    assert record["test_task"] == 12 and record["demonstration_rows"] > 0
    assert 0.0 <= record["success_on_the_first_train_task"] <= 1.0
    assert 0.0 <= record["success_before_adaptation"] <= 1.0
    assert 0.0 <= record["success_after_adaptation"] <= 1.0


@pytest.mark.parametrize(
    "script,argv,message",
    [
        (sb3_sac, ["--scale", "0"], "scale must be finite and > 0"),
        (sb3_sac, ["--task", "50"], "has no task 50"),
        (sb3_sac, ["--steps", "0"], "--steps must be >= 1"),
        (meta_loop, ["--test-task", "3"], "has no test task 3"),
        (meta_loop, ["--suite", "nope"], "unknown suite 'nope'"),
        (meta_loop, ["--adapt-steps", "-1"], "--adapt-steps must be >= 0"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_before_any_work(script, argv, message, capsys):
    assert script.main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and message in captured.err and len(captured.err.strip().splitlines()) == 1


@pytest.mark.slow
def test_sac_with_its_defaults_learns_sim_train_task_0_in_the_default_scale():
    """At least 8 of 10 evaluation episodes insert after 6,000 steps (the measured record is in
    examples/measured/sb3_sac_sim_train0.json, which docs/environments.md quotes)."""
    record = sb3_sac.train_and_evaluate()
    assert (record["scale"], record["steps"], record["episodes"]) == (DEFAULT_SCALE, 6000, 10)
    assert record["success_rate"] >= 0.8, record
