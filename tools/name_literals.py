"""Count the string constants that equal a registered suite's or method's name, per file.

``python -m tools.name_literals [PATH ...]`` (default: ``CHECKED``, the analysis and the tools) walks
each Python file's syntax tree and counts every string constant, docstrings left out, equal to a name of
``tasks.suites.names()`` or ``agents.registry.names()``; names inside longer strings (captions,
f-strings) are not counted. It prints one line per file that holds any, then the totals. The
analysis keeps such names in its declared data modules only (``DATA_MODULES``), and the tools hold
none (they pick suites by tag and methods by role from ``agents.catalogue``);
``tests/analysis/test_name_literals.py`` holds both to that.
"""

from __future__ import annotations

import argparse
import ast
from collections import Counter
from pathlib import Path

DATA_MODULES = (
    "benchmark/analysis/claims/data.py",
    "benchmark/analysis/methods.py",
    "benchmark/analysis/paper.py",
    "benchmark/analysis/lineups.py",
)
"""The analysis's declared data modules: the claims' named comparisons, the built-ins' styles, the
paper's own lists and the analysis's named lineups."""
CHECKED = ("benchmark/analysis", "tools")
"""What holds no suite or method name outside ``DATA_MODULES``: the analysis and the tools (the
names' own declarations are ``tasks/suites.py`` and ``agents/catalogue.py``)."""


def _docstrings(tree: ast.AST) -> set[int]:
    """The ids of the docstring nodes of ``tree`` (a module's, class's or function's first string, and
    the attribute docstrings after an assignment)."""
    found = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        for statement in body:
            if isinstance(statement, ast.Expr) and isinstance(statement.value, ast.Constant):
                if isinstance(statement.value.value, str):
                    found.add(id(statement.value))
    return found


def count(path: Path, names: dict[str, set[str]]) -> Counter:
    """How many string constants of the file at ``path`` equal a name of each kind of ``names``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _docstrings(tree)
    found: Counter = Counter()
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip:
            for kind, known in names.items():
                found[kind] += node.value in known
    return +found


def registered_names() -> dict[str, set[str]]:
    """Every suite and every method this checkout registers, by kind."""
    from agents import registry
    from tasks import suites

    return {"suite": set(suites.names()), "method": set(registry.names())}


def files(paths: list[Path]) -> list[Path]:
    """The Python files of ``paths`` (folders walked), in sorted order."""
    out: list[Path] = []
    for path in paths:
        out += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[Path(c) for c in CHECKED])
    args = parser.parse_args(argv)
    names = registered_names()
    total: Counter = Counter()
    for path in files(args.paths):
        found = count(path, names)
        if found:
            print(f"{path}: {dict(found)}")
        total += found
    print(f"total: {dict(total)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
