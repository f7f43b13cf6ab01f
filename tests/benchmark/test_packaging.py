"""Packaging facts that reproducibility rests on: the license, the citation metadata, the exact pins
of constraints.txt (used by tox) beside the ranges of pyproject.toml, and the part of rliable the
analysis may import."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import pytest
from benchmark_helpers import REPO

PINNED = {"numpy", "scipy", "pandas", "matplotlib", "seaborn", "rliable", "torch", "mujoco", "dm-control"}
EXACT = {"torch": "2.13.0", "mujoco": "4.0.1", "dm-control": "1.0.52"}


def _name(requirement: str) -> str:
    return re.split(r"[\s\[<>=!~;]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def _constraints() -> dict[str, str]:
    pins = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        name, sep, version = line.partition("==")
        assert sep and version and " " not in line, f"not an exact pin: {line!r}"
        pins[_name(name)] = version
    return pins


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text())


def test_constraints_pin_every_dependency_exactly_and_name_no_host():
    pins = _constraints()
    assert "mrpl-bench" not in pins
    for name, version in EXACT.items():
        assert pins[name] == version, name
    project = _pyproject()["project"]
    requirements = project["dependencies"] + [
        r for extra in project["optional-dependencies"].values() for r in extra
    ]
    missing = sorted({_name(r) for r in requirements} - set(pins))
    assert not missing, f"dependencies without an exact pin in constraints.txt: {missing}"
    assert PINNED <= set(pins)
    for path in ("constraints.txt", "tox.ini"):
        assert "://" not in (REPO / path).read_text(), f"{path} names a host"
    assert "pypi" not in (REPO / "pyproject.toml").read_text().lower()


def test_pyproject_ranges_let_a_users_torch_be_and_tox_uses_the_constraints():
    project = _pyproject()["project"]
    torch = [r for r in project["dependencies"] if _name(r) == "torch"]
    assert torch and "==" not in torch[0], torch
    assert project["license"] == "MIT"
    assert all(url.startswith("https://github.com/") for url in project["urls"].values())
    assert any(c.startswith("Programming Language :: Python :: 3.11") for c in project["classifiers"])
    tox = (REPO / "tox.ini").read_text()
    assert re.search(r"install_command = .*-c \{toxinidir\}\{/\}constraints\.txt", tox)
    assert "reproduce {posargs:--out paper_figures}" in tox


def test_license_and_citation():
    assert (REPO / "LICENSE").read_text().startswith("MIT License")
    yaml = pytest.importorskip("yaml")
    citation = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0" and citation["type"] == "software"
    assert citation["version"] == _pyproject()["project"]["version"] == "0.1.0"
    assert citation["license"] == "MIT" and citation["authors"]
    paper = citation["references"][0]
    assert paper["title"] == (
        "Meta-Residual Policy Learning: Zero-Trial Robot Skill Adaptation via Knowledge Fusion"
    )
    assert paper["authors"] and paper["type"] == "article"
    assert "/work" not in (REPO / "CITATION.cff").read_text()


def test_the_analysis_imports_only_the_working_part_of_rliable():
    """rliable.library needs arch, which fails to import under pandas 3; the statistics use only
    rliable.metrics (point estimates), and their own seeded bootstrap."""
    code = (
        "import sys, benchmark.analysis.stats; print('rliable.library' in sys.modules, "
        "'arch' in sys.modules, 'rliable.metrics' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False", "True"]
