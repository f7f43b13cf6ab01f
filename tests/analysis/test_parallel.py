"""The figures drawn in worker processes are the bytes drawn in one process (``analysis.parallel``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmark.analysis import generate_all, parallel
from benchmark.cli import main


def test_two_workers_draw_the_bytes_of_one(smoke_store: Path, tmp_path: Path, monkeypatch) -> None:
    drawn = {}
    for count in ("1", "2"):
        monkeypatch.setenv(parallel.WORKERS_ENV, count)
        assert parallel.workers(8) == (1 if count == "1" or parallel.sys.platform != "linux" else 2)
        paths = generate_all(smoke_store, tmp_path / count)
        drawn[count] = [(p.relative_to(tmp_path / count), p.read_bytes()) for p in paths]
    assert drawn["1"] == drawn["2"]


@pytest.mark.parametrize("value", ["0", "two", "-1"])
def test_a_bad_worker_count_is_one_line_before_any_work(value, smoke_store, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(parallel.WORKERS_ENV, value)
    assert main(["figures", "--results", str(smoke_store), "--out", str(tmp_path / "out")]) != 0
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and parallel.WORKERS_ENV in err
    assert not (tmp_path / "out").exists()
