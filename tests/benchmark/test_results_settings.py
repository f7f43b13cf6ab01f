"""What invalidates a finished cell comes from the schema: each ``RunConfig`` field says what it shapes
(``benchmark.config.run_setting``), config.json records the fields that shape the cell's results, and
a finished cell whose config.json differs is refused (``store.check_config``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from benchmark import store
from benchmark.config import (
    ADAPTATION,
    TRAINING,
    RunConfig,
    load_profile,
    results_settings,
    run_setting,
)
from benchmark.runner.grid import plan


@dataclass(frozen=True)
class ShapingRun(RunConfig):
    """A RunConfig with one more field that shapes every cell's adaptation."""

    grasp_wobble: int = run_setting(0, shapes=(ADAPTATION,))
    "A made-up setting that changes what every cell computes."


@dataclass(frozen=True)
class QuietRun(RunConfig):
    """A RunConfig with one more field that shapes nothing."""

    log_colour: str = run_setting("blue", shapes=())
    "A made-up setting that changes no result."


def _profile():
    return load_profile("smoke", suites=("sim",), methods=("he-ng", "mrpl-nodemo"), seeds=(0,))


def _with_run(profile, cls, **values):
    run = {f.name: getattr(profile.run, f.name) for f in dataclasses.fields(RunConfig)}
    return dataclasses.replace(profile, run=cls(**{**run, **values}))


def _finish(spec):
    """Make ``spec``'s cell look finished: its config.json, vouched for by a completion marker."""
    store.write_atomic(spec.folder / "config.json", store.canonical_json(spec.config))
    store.mark_done(spec.folder, ["config.json"])


def test_recorded_run_settings_are_those_the_fields_declare():
    adaptation = ["adapt_trials", "device", "sessions", "task_seed", "test_tasks", "torch_threads"]
    training = ["eval_every", "eval_tasks", "eval_trials", "iterations", "task_seed", "train_tasks"]
    assert results_settings(RunConfig, uses_model=False) == adaptation
    assert results_settings(RunConfig, uses_model=True) == sorted(set(adaptation) | set(training))
    for item in dataclasses.fields(RunConfig):
        assert set(item.metadata["shapes_results"]) <= {ADAPTATION, TRAINING}, item.name
    specs = {spec.cell.method: spec for spec in plan(_profile(), "unused-results", check_disk=False)}
    assert list(specs["he-ng"].config["run"]) == adaptation
    assert list(specs["mrpl-nodemo"].config["run"]) == results_settings(RunConfig, uses_model=True)


def test_a_new_results_shaping_field_makes_a_finished_cell_stale(tmp_path):
    profile = _profile()
    specs = plan(profile, tmp_path)
    for spec in specs:
        _finish(spec)
    assert plan(profile, tmp_path)  # the same config: the finished cells are accepted
    shaped = _with_run(profile, ShapingRun)
    for spec in plan(shaped, tmp_path, check_disk=False):
        assert spec.config["run"]["grasp_wobble"] == 0
    with pytest.raises(
        store.StoreError, match=r"computed with another config \(run\.grasp_wobble: '<absent>'"
    ):
        plan(shaped, tmp_path)
    for spec in plan(shaped, tmp_path / "other", check_disk=False):
        _finish(spec)
    with pytest.raises(store.StoreError, match=r"run\.grasp_wobble: 0 on disk, 1 requested"):
        plan(_with_run(profile, ShapingRun, grasp_wobble=1), tmp_path / "other")


def test_a_field_that_shapes_nothing_leaves_finished_cells_valid(tmp_path):
    profile = _profile()
    specs = plan(profile, tmp_path)
    for spec in specs:
        _finish(spec)
    for changed in (
        _with_run(profile, QuietRun, log_colour="red"),
        _with_run(profile, RunConfig, sim_threads=2, checkpoint_every=7),
    ):
        replanned = plan(changed, tmp_path)  # no StoreError: nothing recorded differs
        assert [s.config for s in replanned] == [s.config for s in specs]


def test_a_field_that_does_not_say_what_it_shapes_is_refused():
    unsaid = dataclasses.make_dataclass("UnsaidRun", [("extra", int, 0)], bases=(RunConfig,), frozen=True)
    with pytest.raises(TypeError, match="run setting extra does not say what it shapes"):
        results_settings(unsaid, uses_model=False)
    with pytest.raises(ValueError, match="unknown results"):
        run_setting(0, shapes=("everything",))
