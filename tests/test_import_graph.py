"""The project's import graph has no cycle, counting ``import_module`` string sites as imports."""

from __future__ import annotations

from pathlib import Path

from tools.import_graph import cycles, graph

ROOT = Path(__file__).resolve().parents[1]


def test_the_import_graph_has_no_cycle() -> None:
    edges = graph(ROOT)
    assert "agents.mrpl" in edges["agents.catalogue"], "the catalogue's 'module:Name' strings count"
    assert cycles(edges) == []


def test_a_cycle_through_a_string_reference_is_found() -> None:
    edges = {"agents.a": {"agents.b"}, "agents.b": {"agents.c"}, "agents.c": {"agents.a"}, "agents.d": set()}
    assert cycles(edges) == [["agents.a", "agents.b", "agents.c"]]
