"""The grid reads each suite's role and each method's registration: who trains, whose model a cell loads,
which cells a profile leaves out, and where privileged methods may run."""

from __future__ import annotations

import pytest

from benchmark.config import ConfigError, load_profile
from benchmark.grid import plan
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
