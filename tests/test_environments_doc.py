"""docs/environments.md is true of the shipped files: its task-API snippet runs as written, its
measurement table is the shipped record's, and the ids, scale and extra it names exist."""

from __future__ import annotations

import contextlib
import io
import json
import re
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGE = REPO / "docs" / "environments.md"
RECORD = REPO / "examples" / "measured" / "sb3_sac_sim_train0.json"


def _section(title: str) -> str:
    text = PAGE.read_text()
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end != -1 else None]


def test_the_task_api_snippet_runs_as_written_in_ten_lines():
    pytest.importorskip("gymnasium")
    blocks = re.findall(r"```python\n(.*?)```", _section("The task API"), re.S)
    assert len(blocks) == 1
    snippet = blocks[0]
    assert len(snippet.strip().splitlines()) <= 10
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(snippet, str(PAGE), "exec"), {})
    lines = out.getvalue().splitlines()
    assert [line.split()[0] for line in lines] == ["sim/train/0", "sim/train/1", "sim/train/2"]
    assert all(re.fullmatch(r"sim/train/\d sim-(circle|square) \(\d+, 10\) True", line) for line in lines)


def test_the_measurement_table_is_the_shipped_record():
    records = {r["scale"]: r for r in json.loads(RECORD.read_text())}
    text = PAGE.read_text()
    table = text[text.index("<!-- sb3-measurement -->") : text.index("<!-- /sb3-measurement -->")]
    rows = re.findall(r"^\| ([\d.]+) \(.*?\) \| (\d+) of (\d+) \| ([\d.]+) s \| ([\d.]+) s \|$", table, re.M)
    assert [float(scale) for scale, *_ in rows] == [1.0, 100.0] == sorted(records)
    for scale, inserted, episodes, cpu, wall in rows:
        r = records[float(scale)]
        assert (int(inserted), int(episodes)) == (sum(r["inserted"]), r["episodes"])
        assert (float(cpu), float(wall)) == (r["train_cpu_seconds"], r["train_seconds"])
        assert (r["steps"], r["learning_starts"], r["seed"], r["threads"]) == (6000, 500, 0, 1)
        assert (r["suite"], r["split"], r["task_id"]) == ("sim", "train", 0)
        assert r["stable_baselines3"] in text and r["cpu"] in text


def test_the_meta_loop_table_is_the_shipped_record():
    record = json.loads((REPO / "examples" / "measured" / "meta_loop_sim-tasknoise_test40.json").read_text())
    text = PAGE.read_text()
    table = text[text.index("<!-- meta-loop-measurement -->") : text.index("<!-- /meta-loop-measurement -->")]
    shown = [int(n) for n in re.findall(r"\| (\d+) of 10", table)]
    keys = ("success_on_the_first_train_task", "success_before_adaptation", "success_after_adaptation")
    assert shown == [round(record[k] * record["episodes"]) for k in keys] and record["episodes"] == 10
    assert (record["suite"], record["train_tasks"], record["test_task"]) == ("sim-tasknoise", 40, 40)
    assert (record["meta_train_steps"], record["adapt_steps"]) == (6000, 1000)
    assert f"test task {record['test_task']}, after adaptation" in table


def test_the_ids_scale_and_extra_it_names_exist():
    gym_env = pytest.importorskip("tasks.gym_env")
    text = PAGE.read_text()
    assert f'"{gym_env.ENV_ID}"' in text and f'"{gym_env.METRES_ENV_ID}"' in text
    assert f"`scale={gym_env.DEFAULT_SCALE:g}`" in text and gym_env.DEFAULT_SCALE == 100.0
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert '".[sb3]"' in text and any(r.startswith("stable-baselines3") for r in extras["sb3"])
    assert any(r.startswith("stable-baselines3") for r in extras["test"])  # the examples' tests run in CI
    for path in re.findall(r"`((?:tests|examples|docs)/[\w/.]+\.(?:py|json|md))", text):
        assert (REPO / path).exists(), path
