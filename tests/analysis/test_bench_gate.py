"""The pytest-benchmark regression gate on small benchmark files constructed for it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tools import bench_gate

MACHINE = {"node": "box", "processor": "x86_64", "machine": "x86_64", "cpu": {"brand_raw": "Some CPU"}}


def _write(path: Path, medians: dict[str, float], machine: dict | None = None) -> Path:
    benchmarks = [
        {
            "name": name.split("::")[-1],
            "fullname": name,
            "stats": {"median": median, "mean": median, "min": median, "ops": 1.0 / median},
        }
        for name, median in medians.items()
    ]
    path.write_text(json.dumps({"machine_info": machine or MACHINE, "benchmarks": benchmarks}))
    return path


def test_no_baseline_skips_with_a_message(tmp_path, capsys):
    current = _write(tmp_path / "current.json", {"t::a": 1.0})
    assert bench_gate.main([str(current)]) == 0
    assert "no baseline" in capsys.readouterr().out


def test_regression_past_the_threshold_fails_one_line_each(tmp_path, capsys):
    _write(tmp_path / "baseline.json", {"t::a": 1.0, "t::b": 1.0, "t::c": 1.0})
    current = _write(tmp_path / "current.json", {"t::a": 1.2, "t::b": 1.3, "t::c": 2.0})
    assert bench_gate.main([str(current), "--threshold", "0.25"]) == 1
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("REGRESSION")]
    assert len(lines) == 2 and "t::b" in lines[0] and "t::c" in lines[1]
    assert bench_gate.main([str(current), "--threshold", "1.5"]) == 0


def test_ops_and_faster_runs(tmp_path):
    base = _write(tmp_path / "base.json", {"t::a": 1.0})
    faster = _write(tmp_path / "current.json", {"t::a": 0.5})
    assert bench_gate.main([str(faster), "--baseline", str(base)]) == 0
    slower = _write(tmp_path / "slow.json", {"t::a": 1.5})
    assert bench_gate.main([str(slower), "--baseline", str(base), "--stat", "ops"]) == 1
    comparisons, _, _ = bench_gate.compare(
        json.loads(base.read_text()), json.loads(slower.read_text()), "ops"
    )
    assert comparisons[0].slowdown == pytest.approx(1.5)


def test_added_and_dropped_benchmarks_are_notes_not_failures(tmp_path, capsys):
    _write(tmp_path / "baseline.json", {"t::old": 1.0, "t::kept": 1.0})
    current = _write(tmp_path / "current.json", {"t::new": 9.0, "t::kept": 1.0})
    assert bench_gate.main([str(current)]) == 0
    out = capsys.readouterr().out
    assert "t::old is in the baseline but not in this run" in out and "t::new is new" in out


def test_other_machine_skips(tmp_path, capsys):
    _write(tmp_path / "baseline.json", {"t::a": 1.0}, machine={**MACHINE, "node": "elsewhere"})
    current = _write(tmp_path / "current.json", {"t::a": 5.0})
    assert bench_gate.main([str(current)]) == 0
    assert "another machine" in capsys.readouterr().out


def test_bad_input_is_a_one_line_error(tmp_path, capsys):
    broken = tmp_path / "current.json"
    broken.write_text("{not json")
    assert bench_gate.main([str(broken)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert bench_gate.main([str(tmp_path / "missing.json")]) == 2
    (tmp_path / "other.json").write_text(json.dumps({"results": []}))
    assert bench_gate.main([str(tmp_path / "other.json")]) == 2
    assert "not pytest-benchmark JSON" in capsys.readouterr().err


def test_write_baseline_then_compare(tmp_path):
    current = _write(tmp_path / "current.json", {"t::a": 1.0})
    assert bench_gate.main([str(current), "--write-baseline"]) == 0
    assert (tmp_path / "baseline.json").read_text() == current.read_text()
    assert bench_gate.main([str(current)]) == 0


def test_reads_a_real_pytest_benchmark_file(tmp_path):
    """The gate reads what pytest-benchmark itself writes (a tiny benchmark run in a subprocess)."""
    (tmp_path / "test_tiny.py").write_text("def test_tiny(benchmark):\n    benchmark(sum, range(100))\n")
    out = tmp_path / "current.json"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            str(tmp_path / "test_tiny.py"),
            "--benchmark-enable",
            f"--benchmark-json={out}",
            "--benchmark-max-time=0.05",
        ],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        # not an xdist worker's environment: pytest-benchmark switches itself off under xdist
        env={k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")},
    )
    data = bench_gate.load(out)
    assert list(bench_gate.values(data, "median")) == ["test_tiny.py::test_tiny"]
    assert bench_gate.machine_difference(data, data) is None
    assert bench_gate.main([str(out), "--baseline", str(out)]) == 0
