"""The results store: atomic files and exact CSV (``store.files``), completion markers that catch
damage (``store.cells``), safe checkpoints (``store.checkpoints``), progress files and the last-run
record (``store.progress_files``, ``store.runs``). The layout, the validator and the profile resolver,
which the analysis, the CLI and the tools share, are tested in test_results_contract.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from benchmark import store
from benchmark.runner.seeds import cell_seed
from benchmark.store import CellId

CELL = CellId("sim", "he-ng", 0)
IDENTITY = {"suite": "sim", "method": "he-ng", "seed": 0, "cell_seed": cell_seed(0, "sim", "he-ng")}


def _finished_cell(folder):
    """A finished cell in ``folder`` (which must be the place of :data:`CELL`)."""
    store.write_atomic(folder / "config.json", store.canonical_json({**IDENTITY, "a": 1}))
    store.write_atomic(
        folder / "adapt.csv",
        store.csv_bytes(
            store.ADAPT_COLUMNS,
            [(3, "S-0.6", 0, 0, 50, "return", -0.1), (3, "S-0.6", 0, 0, 50, "insertion_step", None)],
        ),
    )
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
    folder = store.cell_dir(tmp_path, CELL)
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


def test_config_mismatch_of_a_finished_cell_names_the_cell_and_keeps_it(tmp_path):
    folder = store.cell_dir(tmp_path, CELL)
    store.write_atomic(folder / "config.json", store.canonical_json({"run": {"iterations": 2}}))
    store.mark_done(folder, ["config.json"])
    assert store.check_config(folder, {"run": {"iterations": 2}}, CellId("sim", "mrpl", 0)) is False
    notices = []
    with pytest.raises(store.StoreError, match=r"sim/mrpl/seed=0 .*run.iterations: 2 on disk, 3 requested"):
        store.check_config(
            folder, {"run": {"iterations": 3}}, CellId("sim", "mrpl", 0), replace=notices.append
        )
    assert notices == [] and (folder / "config.json").exists() and (folder / store.DONE).exists()


def test_a_finished_cell_of_another_reward_reading_is_refused_as_stale(tmp_path):
    folder = store.cell_dir(tmp_path, CELL)
    store.write_atomic(folder / "config.json", store.canonical_json({"run": {"iterations": 2}}))
    store.mark_done(folder, ["config.json"])
    wanted = {"run": {"iterations": 2}, "reward": "estimated"}
    with pytest.raises(
        store.StoreError, match=r"stale: .*reading 'true-distance' \(it records none.*uses 'estimated'"
    ):
        store.check_config(folder, wanted, CELL, replace=[].append)
    assert (folder / store.DONE).exists()
    assert store.reward_reading(json.loads((folder / "config.json").read_text())) == "true-distance"


def test_a_finished_cell_of_another_episode_end_is_refused_as_stale(tmp_path):
    """A cell recording no episode end ran ``terminal`` (the only behaviour before the readings): it
    stays valid for a ``terminal`` run and is refused, in one line, by a ``fixed-horizon`` one; a
    recorded ``fixed-horizon`` cell is refused by a ``terminal`` run."""
    folder = store.cell_dir(tmp_path, CELL)
    store.write_atomic(folder / "config.json", store.canonical_json({"run": {}, "reward": "true-distance"}))
    store.mark_done(folder, ["config.json"])
    terminal = {"run": {}, "reward": "true-distance", "episode_end": "terminal"}
    assert store.check_config(folder, terminal, CELL, replace=[].append) is False
    assert store.finished_under_other_config(folder, terminal) is None
    fixed = {**terminal, "episode_end": "fixed-horizon"}
    with pytest.raises(store.StoreError) as error:
        store.check_config(folder, fixed, CELL, replace=[].append)
    message = str(error.value)
    assert "\n" not in message and "is stale" in message
    assert "episode-end reading 'terminal' (it records none" in message and "uses 'fixed-horizon'" in message
    assert (folder / store.DONE).exists()
    other = store.cell_dir(tmp_path / "other", CELL)
    store.write_atomic(other / "config.json", store.canonical_json(fixed))
    store.mark_done(other, ["config.json"])
    assert store.check_config(other, fixed, CELL) is False
    refused = r"stale: .*episode-end reading 'fixed-horizon', .*uses 'terminal'"
    with pytest.raises(store.StoreError, match=refused):
        store.check_config(other, terminal, CELL)
    assert store.episode_end_reading({}) == "terminal"


def test_unfinished_cell_with_another_config_is_replaced_with_a_notice(tmp_path):
    """A cell that never finished (e.g. it failed on a bad setting) must not block the corrected rerun,
    and its checkpoints, trained under the other config, must not be resumed from."""
    folder = store.cell_dir(tmp_path, CELL)
    cell = CellId("sim", "mrpl", 0)
    store.write_atomic(folder / "config.json", store.canonical_json({"method_config": {"lr": 1e30}}))
    store.save_checkpoint(folder, 1, {"iteration": 1})
    wanted = {"method_config": {"lr": 3e-4}}
    # planning (no replace) writes nothing and accepts the cell
    assert store.check_config(folder, wanted, cell) is False
    assert store.latest_checkpoint_iteration(folder) == 1
    notices = []
    assert store.check_config(folder, wanted, cell, replace=notices.append) is True
    assert not folder.exists()
    assert len(notices) == 1 and "\n" not in notices[0]
    assert notices[0].startswith("cell sim/mrpl/seed=0: never finished, under another config")
    assert notices[0].endswith("; starting it afresh")
    assert "method_config.lr: 1e+30 on disk, 0.0003 requested" in notices[0]


def test_garbage_config_of_a_finished_cell_is_replaced_not_trusted(tmp_path):
    folder = store.cell_dir(tmp_path, CELL)
    _finished_cell(folder)
    (folder / "config.json").write_text("{garbage")
    assert store.inspect_cell(folder).reason == "config.json differs from what was written"
    notices = []
    assert store.check_config(folder, {"a": 1}, CellId("sim", "he-ng", 0), replace=notices.append)
    assert notices[0].startswith("cell sim/he-ng/seed=0: config.json differs from what was written")
    assert "config.json is unreadable" in notices[0] and not folder.exists()


def test_logs_are_verified_without_the_checkpoint(tmp_path):
    """What figures and status read: the logs' hashes, with a checkpoint the marker records but that
    is not shipped (the reference run ships none)."""
    folder = store.cell_dir(tmp_path, CELL)
    _finished_cell(folder)
    store.save_checkpoint(folder, 2, {"iteration": 2})
    store.mark_done(folder, ["config.json", "adapt.csv", "checkpoints/iter_000002.pt"])
    assert store.inspect_cell(folder).state == "done" and store.unshipped_checkpoints(folder) == []
    store.checkpoint_path(folder, 2).unlink()
    assert store.inspect_cell(folder).reason == "checkpoints/iter_000002.pt is missing"
    assert store.inspect_logs(folder).state == "done"
    assert store.unshipped_checkpoints(folder) == ["checkpoints/iter_000002.pt"]
    adapt = folder / "adapt.csv"
    lines = adapt.read_bytes().splitlines(keepends=True)
    adapt.write_bytes(b"".join(lines[:-1]))  # cut at a line boundary: parses, but fails its hash
    assert store.check_csv(adapt, store.ADAPT_COLUMNS) is None
    assert store.inspect_logs(folder).reason == "adapt.csv differs from what was written"
    assert store.finished_cell_folders(tmp_path) == [folder]
    assert store.finished_cell_folders(folder.parent) == []  # not a <suite>/<method>/seed=<n> layout


def test_failed_atomic_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    import errno
    import os

    path = tmp_path / "adapt.csv"
    store.write_atomic(path, b"old\n")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError):
        store.write_atomic(path, b"new\n")
    assert path.read_bytes() == b"old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adapt.csv"]


def test_check_writable_refuses_impossible_folders_and_leaves_nothing(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    proc = Path("/proc/mrpl-bench-test/x")
    for folder, words in (
        (a_file, "is a file"),
        (a_file / "sub", "Not a directory"),
        (proc, f"cannot write results to {proc}"),
    ):
        with pytest.raises(store.StoreError, match=words):
            store.check_writable(folder)
    store.check_writable(tmp_path / "new" / "deeper")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_last_run_record(tmp_path):
    assert store.last_run(tmp_path) is None
    store.record_last_run(tmp_path, "smoke", "smoke")
    assert store.last_run(tmp_path) is None  # its folder is not there
    (tmp_path / "smoke").mkdir()
    assert store.last_run(tmp_path) == {"profile": "smoke", "source": "smoke"}
    (tmp_path / store.LAST_RUN).write_text("garbage")
    assert store.last_run(tmp_path) is None


def test_checkpoint_round_trip_of_numpy_and_torch_state(tmp_path):
    rng = np.random.default_rng(3)
    state = {
        "w": torch.randn(3, 2),
        "buffer": rng.normal(size=(4, 3)).astype(np.float32),
        "flags": np.array([True, False]),
        "count": np.int64(5),
        "lr": 3e-4,
        "steps": [1, 2],
        "rng": rng.bit_generator.state,
        "torch_rng": torch.Generator().manual_seed(1).get_state(),
        "nested": {"t": (1, np.float64(2.5))},
    }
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
