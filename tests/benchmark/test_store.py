"""The results store: atomic files, exact CSV, completion markers that catch damage, safe checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from benchmark import store
from benchmark.store import CellId


def _finished_cell(folder):
    store.write_atomic(folder / "config.json", store.canonical_json({"a": 1}))
    store.write_atomic(folder / "adapt.csv", store.csv_bytes(store.ADAPT_COLUMNS, [
        (3, "S-0.6", 0, 0, 50, "return", -0.1), (3, "S-0.6", 0, 0, 50, "insertion_step", None)]))
    store.write_atomic(folder / store.MANIFEST, store.canonical_json({"wall_s": 1.0}))
    store.mark_done(folder, ["config.json", "adapt.csv"])


def test_csv_floats_round_trip_exactly():
    values = [0.1, 1 / 3, -2.5e-300, 1e22, 7.0]
    data = store.csv_bytes(("task", "value"), [(i, v) for i, v in enumerate(values)]).decode()
    parsed = [float(line.split(",")[1]) for line in data.splitlines()[1:]]
    assert parsed == values
    assert data.splitlines()[1] == "0,0.1"
    assert store.format_field(None) == "" and store.format_field(np.float32(0.5)) == "0.5"
    with pytest.raises(store.StoreError, match="separator"):
        store.format_field("a,b")


def test_done_cell_and_each_kind_of_damage(tmp_path):
    folder = tmp_path / "cell"
    assert store.inspect_cell(folder).state == "missing"
    _finished_cell(folder)
    assert store.inspect_cell(folder).state == "done"

    adapt = folder / "adapt.csv"
    good = adapt.read_bytes()
    adapt.write_bytes(good[:-7])  # cut off mid-row
    state = store.inspect_cell(folder)
    assert state.state == "corrupt" and "adapt.csv" in state.reason

    adapt.write_bytes(good.replace(b"-0.1", b"-0.2"))  # same shape, other numbers
    assert store.inspect_cell(folder).reason == "adapt.csv differs from what was written"

    adapt.write_bytes(good)
    (folder / store.DONE).unlink()
    assert store.inspect_cell(folder).state == "partial"
    (folder / store.DONE).write_text("{not json")
    assert store.inspect_cell(folder).state == "corrupt"

    store.clear_results(folder)
    assert sorted(p.name for p in folder.iterdir()) == ["config.json"]


def test_config_mismatch_names_the_cell(tmp_path):
    folder = tmp_path / "cell"
    store.write_atomic(folder / "config.json", store.canonical_json({"run": {"iterations": 2}}))
    store.check_config(folder, {"run": {"iterations": 2}}, CellId("sim", "mrpl", 0))
    with pytest.raises(store.StoreError, match=r"sim/mrpl/seed=0 .*run.iterations: 2 on disk, 3 requested"):
        store.check_config(folder, {"run": {"iterations": 3}}, CellId("sim", "mrpl", 0))


def test_checkpoint_round_trip_of_numpy_and_torch_state(tmp_path):
    rng = np.random.default_rng(3)
    state = {"w": torch.randn(3, 2), "buffer": rng.normal(size=(4, 3)).astype(np.float32),
             "flags": np.array([True, False]), "count": np.int64(5), "lr": 3e-4, "steps": [1, 2],
             "rng": rng.bit_generator.state, "torch_rng": torch.Generator().manual_seed(1).get_state(),
             "nested": {"t": (1, np.float64(2.5))}}
    store.save_checkpoint(tmp_path, 3, {"agent": state})
    loaded = store.load_checkpoint(store.checkpoint_path(tmp_path, 3), ["agent"])["agent"]
    assert torch.equal(loaded["w"], state["w"]) and torch.equal(loaded["torch_rng"], state["torch_rng"])
    assert loaded["buffer"].dtype == np.float32 and np.array_equal(loaded["buffer"], state["buffer"])
    assert loaded["flags"].dtype == bool and type(loaded["count"]) is np.int64 and loaded["count"] == 5
    assert loaded["rng"] == state["rng"] and loaded["nested"]["t"] == (1, 2.5)
    assert type(loaded["nested"]["t"][1]) is np.float64


def test_only_the_newest_checkpoints_are_kept_and_a_bad_one_is_skipped(tmp_path):
    for iteration in (1, 2, 3):
        store.save_checkpoint(tmp_path, iteration, {"iteration": iteration})
    assert store.checkpoint_iterations(tmp_path) == [3, 2]
    store.checkpoint_path(tmp_path, 3).write_bytes(b"garbage")
    notes = []
    payload = store.load_latest_checkpoint(tmp_path, ["iteration"], notes.append)
    assert payload["iteration"] == 2
    assert "unreadable" in notes[0] and store.checkpoint_iterations(tmp_path) == [2]


def test_progress_files(tmp_path):
    cell = CellId("pegs14", "he-ng", 1)
    store.write_progress(tmp_path, cell, state="running", iteration=2)
    assert store.read_progress(tmp_path, cell)["iteration"] == 2
    store.clear_progress(tmp_path, cell)
    assert store.read_progress(tmp_path, cell) is None
    assert json.loads(store.canonical_json({"b": 1, "a": 2}))["a"] == 2
