"""Modules under 400 lines and functions under 60 (issue 45): measured over ``agents/``, ``tasks/``,
``benchmark/`` and ``tools/``, a function from its ``def`` line to its last line (docstring
included, decorators not), nested functions and methods each on their own.

What is not yet under the limits is listed below with its size today: the test fails when one of
them grows, when a new one appears, and when one has shrunk (lower its size here, or drop it once it
is under the limit), so the lists only shrink.
"""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MEASURED = ("agents", "tasks", "benchmark", "tools")
MODULE_LINES = 400
FUNCTION_LINES = 60

LONG_MODULES: dict[str, int] = {}
"""The modules still over ``MODULE_LINES``, with their line counts."""
LONG_FUNCTIONS: dict[str, int] = {}
"""The functions still over ``FUNCTION_LINES``, with their line counts."""


def _python_files() -> list[Path]:
    return [p for root in MEASURED for p in sorted((REPO / root).rglob("*.py"))]


def _functions(tree: ast.AST, prefix: str = ""):
    """(qualified name, lines) of every function and method of ``tree``, nested ones included."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield f"{prefix}{node.name}", node.end_lineno - node.lineno + 1
            yield from _functions(node, f"{prefix}{node.name}.")
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, f"{prefix}{node.name}.")


def measure() -> tuple[dict[str, int], dict[str, int]]:
    """The modules over ``MODULE_LINES`` and the functions over ``FUNCTION_LINES``, with their sizes."""
    modules, functions = {}, {}
    for path in _python_files():
        where = path.relative_to(REPO).as_posix()
        text = path.read_text(encoding="utf-8")
        lines = len(text.splitlines())
        if lines > MODULE_LINES:
            modules[where] = lines
        for name, length in _functions(ast.parse(text)):
            if length > FUNCTION_LINES:
                functions[f"{where}::{name}"] = length
    return modules, functions


def test_no_module_grows_past_its_listed_size_and_no_new_one_passes_the_limit():
    modules, _ = measure()
    assert modules == LONG_MODULES


def test_no_function_grows_past_its_listed_size_and_no_new_one_passes_the_limit():
    _, functions = measure()
    assert functions == LONG_FUNCTIONS


def test_the_measure_counts_a_method_and_a_nested_function():
    tree = ast.parse("class A:\n    def f(self):\n        def g():\n            pass\n        return g\n")
    assert dict(_functions(tree)) == {"A.f": 4, "A.f.g": 2}
