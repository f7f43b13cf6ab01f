"""The analysis names no suite and no method outside its declared data modules: figures, tables and
claims pick suites by their tags and methods by their roles (``tools/name_literals.py`` counts)."""

from __future__ import annotations

from pathlib import Path

from tools import name_literals

REPO = Path(__file__).resolve().parents[2]
LEGACY = {"benchmark/analysis/frames.py": {"suite": 2}}
"""``frames.LEGACY_READINGS``: the reading that cells of the shipped reference made before config.json
recorded their grasp error stand for (a record of old logs, not a choice of what to show)."""


def test_the_analysis_holds_no_suite_or_method_name_outside_its_data_modules():
    names = name_literals.registered_names()
    found = {}
    for path in name_literals.files([REPO / "benchmark/analysis"]):
        where = path.relative_to(REPO).as_posix()
        if where not in name_literals.DATA_MODULES:
            counted = dict(name_literals.count(path, names))
            if counted:
                found[where] = counted
    assert found == LEGACY


def test_the_count_sees_a_name_but_not_a_docstring(tmp_path):
    source = tmp_path / "x.py"
    source.write_text(
        '"""sim and mrpl."""\nSUITE = "sim"\n"""its docstring: mrpl"""\nMETHOD = ("mrpl", "x")\n'
    )
    assert dict(name_literals.count(source, name_literals.registered_names())) == {"suite": 1, "method": 1}
