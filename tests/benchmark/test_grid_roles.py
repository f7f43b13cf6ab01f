"""The grid reads each suite's role and each method's registration: who trains, whose model a cell loads,
which cells a profile leaves out, and where privileged methods may run."""

from __future__ import annotations

import pytest

from benchmark.config import ConfigError, load_profile
from benchmark.runner.grid import plan
from benchmark.store import CellId
from tasks import suites


def _plan(tmp_path, *overrides: str, **run):
    return {str(s.cell): s for s in plan(load_profile("smoke", list(overrides), **run), tmp_path)}


def test_each_suite_trains_its_own_models_and_pegs14_loads_sims(tmp_path):
    cells = _plan(tmp_path)
    assert cells["sim-tasknoise/mrpl-privileged/seed=0"].trains
    assert cells["sim-tasknoise/oracle-demo/seed=0"].owner == CellId("sim-tasknoise", "mrpl-privileged", 0)
    assert cells["pegs14/mrpl-privileged/seed=0"].owner == CellId("sim", "mrpl-privileged", 0)
    assert not cells["pegs14/mrpl/seed=0"].trains and cells["sim/mrpl/seed=0"].trains
    assert "sim-tasknoise/maml/seed=0" not in cells  # the smoke profile's skip list
    assert set(cells["sim/mrpl-privileged/seed=0"].evaluated) == {
        "mrpl-privileged",
        "mrpl-privileged-nodemo",
        "oracle-demo",
        "oracle-trials",
    }


def test_skip_entries_are_checked_and_narrowed_grids_ignore_the_rest(tmp_path):
    narrowed = _plan(tmp_path, suites=("sim",), methods=("he-ng",))
    assert list(narrowed) == ["sim/he-ng/seed=0"]
    for bad in ("sim/no-such-method", "nowhere/mrpl", "mrpl"):
        with pytest.raises(ConfigError, match="run.skip entry"):
            _plan(tmp_path, f'run.skip=["{bad}"]')


def test_privileged_methods_need_a_suite_that_knows_its_tasks(tmp_path, monkeypatch):
    info = suites.SUITES["pegs14"]
    monkeypatch.setitem(
        suites.SUITES, "pegs14", type(info)(info.name, info.build, info.trained_on, knows_tasks=False)
    )
    with pytest.raises(ConfigError, match="privileged.*cannot supply"):
        _plan(tmp_path)
    assert _plan(tmp_path, "run.skip=[]", methods=("mrpl", "he-dg"))  # ordinary methods still run there


def test_the_plan_carries_each_methods_config_object_built_once(tmp_path):
    """Settings go down typed: the spec holds the method's config object (the agent gets that very
    object), and config.json's dict is derived from it."""
    import dataclasses

    import pytest

    from agents import registry
    from benchmark.config import load_profile, settings_dict
    from benchmark.runner.grid import plan
    from benchmark.runner.sessions import make_agent

    for spec in plan(load_profile("smoke"), tmp_path):
        cls = registry.config_class(spec.cell.method)
        if cls is None:
            assert spec.settings is None
            continue
        assert isinstance(spec.settings, cls)
        assert settings_dict(spec.settings) == spec.config["method_config"]
        for method, settings in spec.evaluated.items():
            assert isinstance(settings, registry.config_class(method))
    mrpl = next(s for s in plan(load_profile("smoke"), tmp_path) if s.cell.method == "mrpl")
    assert make_agent("mrpl", 0, "cpu", mrpl.settings, None).config is mrpl.settings
    wrong = dataclasses.replace(mrpl.settings)
    with pytest.raises(TypeError, match="not both"):
        registry.make("mrpl", settings=wrong, lr=1e-3)
    with pytest.raises(TypeError, match="not a"):
        registry.make("maml", settings=wrong)
