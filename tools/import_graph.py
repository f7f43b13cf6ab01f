"""The import graph of the project's packages, and its cycles: ``python -m tools.import_graph``.

An edge is an ``import``/``from ... import`` anywhere in a module (inside functions too) or a
``"package.module"`` / ``"package.module:Name"`` string literal, since the registry and the
backends import such strings with ``importlib.import_module``; ``from package import module``
counts as importing that module, not the package's ``__init__``. A cycle means two modules need
each other to load, the hidden coupling the catalogue removed from ``agents``;
``tests/test_import_graph.py`` keeps the graph acyclic.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

PACKAGES = ("agents", "benchmark", "tasks", "tools")
"""The project's top-level packages: the nodes of the graph."""
_REF = re.compile(rf"(?:{'|'.join(PACKAGES)})(?:\.\w+)+(?::\w+)?")


def modules(root: Path) -> dict[str, Path]:
    """Every module of ``PACKAGES`` under ``root``, by dotted name (a package by its own name)."""
    found = {}
    for path in sorted(p for package in PACKAGES for p in (root / package).rglob("*.py")):
        rel = path.relative_to(root)
        name = ".".join(rel.with_suffix("").parts).removesuffix(".__init__")
        found[name] = path
    return found


def _targets(node: ast.AST, here: str, is_package: bool, known: dict[str, Path]) -> list[str]:
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom):
        module = node.module or ""
        if node.level:
            parts = here.split(".")
            base = parts[: len(parts) - node.level + int(is_package)]
            module = ".".join([*base, module] if module else base)
        subs = [f"{module}.{alias.name}" for alias in node.names]
        return [s for s in subs if s in known] + ([module] if any(s not in known for s in subs) else [])
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and _REF.fullmatch(node.value):
        return [node.value.split(":")[0]]
    return []


def _owner(name: str, known: dict[str, Path]) -> str | None:
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def graph(root: Path) -> dict[str, set[str]]:
    """Module -> the project modules it imports (see the module docstring for what counts)."""
    known = modules(root)
    edges: dict[str, set[str]] = {name: set() for name in known}
    for name, path in known.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            for target in _targets(node, name, path.name == "__init__.py", known):
                owner = _owner(target, known)
                if owner and owner != name:
                    edges[name].add(owner)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(edges)))
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def main() -> int:
    edges = graph(Path(__file__).resolve().parents[1])
    found = cycles(edges)
    print(f"{len(edges)} modules, {sum(map(len, edges.values()))} imports, {len(found)} cycle(s)")
    for component in found:
        print("  cycle: " + ", ".join(component))
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
