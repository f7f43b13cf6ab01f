"""The cache of frames read from logs gives the frames a fresh read gives, and only for those logs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from benchmark.analysis import frames, logcache


def fresh(results: Path, monkeypatch: pytest.MonkeyPatch) -> frames.Results:
    monkeypatch.setenv(logcache.CACHE_ENV, "off")
    return frames.load_results(results)


def test_cached_frames_equal_a_fresh_read(smoke_store: Path, tmp_path: Path, monkeypatch) -> None:
    expected = fresh(smoke_store, monkeypatch)
    monkeypatch.setenv(logcache.CACHE_ENV, str(tmp_path / "cache"))
    written = frames.load_results(smoke_store)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 1
    cached = frames.load_results(smoke_store)
    for name in ("train", "adapt", "trials"):
        for got in (written, cached):
            pd.testing.assert_frame_equal(getattr(got, name), getattr(expected, name), check_exact=True)
    assert cached.cells == expected.cells


def test_a_changed_log_misses_the_cache(smoke_store: Path, tmp_path: Path, monkeypatch) -> None:
    copy = tmp_path / "results"
    shutil.copytree(smoke_store, copy)
    monkeypatch.setenv(logcache.CACHE_ENV, str(tmp_path / "cache"))
    before = frames.load_results(copy)
    adapt = sorted(copy.glob("smoke/sim/he-ng/seed=0/adapt.csv"))[0]
    lines = adapt.read_text().splitlines(keepends=True)
    fields = lines[1].split(",")
    fields[-1] = "12345.5\n"  # the first row's value
    adapt.write_text("".join([lines[0], ",".join(fields), *lines[2:]]))
    after = frames.load_results(copy)
    assert after.adapt["value"].max() == 12345.5 != before.adapt["value"].max()
    adapt.write_text("".join([lines[0], "not,a,row\n", *lines[2:]]))
    with pytest.raises(ValueError, match="corrupt results file"):
        frames.load_results(copy)
