"""The analysis names no suite and no method outside its declared data modules, the tools none at all:
figures, tables, claims and tools pick suites by their tags and methods by their roles
(``tools/name_literals.py`` counts)."""

from __future__ import annotations

from pathlib import Path

from tools import name_literals

REPO = Path(__file__).resolve().parents[2]


def test_the_analysis_and_the_tools_hold_no_suite_or_method_name_outside_the_data_modules():
    names = name_literals.registered_names()
    found = {}
    for path in name_literals.files([REPO / checked for checked in name_literals.CHECKED]):
        where = path.relative_to(REPO).as_posix()
        if where not in name_literals.DATA_MODULES:
            counted = dict(name_literals.count(path, names))
            if counted:
                found[where] = counted
    assert found == {}


def test_the_count_sees_a_name_but_not_a_docstring(tmp_path):
    source = tmp_path / "x.py"
    source.write_text(
        '"""sim and mrpl."""\nSUITE = "sim"\n"""its docstring: mrpl"""\nMETHOD = ("mrpl", "x")\n'
    )
    assert dict(name_literals.count(source, name_literals.registered_names())) == {"suite": 1, "method": 1}


def test_the_legacy_reading_of_the_pegs_is_found_by_tag_and_grasp():
    """``frames.LEGACY_READINGS``, read from the suites' tags and grasps, is what it always named."""
    from benchmark.analysis import frames

    assert dict(frames.LEGACY_READINGS) == {"pegs14": "pegs14-loosegrasp"}
    assert "sim" not in frames.LEGACY_READINGS
