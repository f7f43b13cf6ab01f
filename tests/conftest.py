"""Shared test set-up: headless rendering (must be set before MuJoCo picks a GL backend), the one
smoke run that the README flow and the results gate both read, and the grouping of tests for
parallel workers (``tox -e test`` runs ``pytest -n 2 --dist loadgroup``)."""

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

SHARED_RUNS = ("smoke_checkout", "smoke_store")
"""Session fixtures that make an expensive run (the README's smoke run, the analysis tests' store):
every test file that reads one runs on one worker, so each is made once per session."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group the tests for pytest-xdist's ``--dist loadgroup``: a test file's tests stay together on
    one worker, in their order (a module fixture, such as a learning check's trained model, is made
    once), and the files that read a ``SHARED_RUNS`` fixture form one group. Each worker is a process
    of its own and every test seeds what it draws, so the grouping changes no result, only which
    process runs a file. Without pytest-xdist the marks do nothing."""
    shared_files = {item.path for item in items if set(SHARED_RUNS) & set(item.fixturenames)}
    for item in items:
        group = "shared-runs" if item.path in shared_files else item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture(scope="session", autouse=True)
def analysis_cache(tmp_path_factory) -> Path:
    """The session's own cache of frames read from logs (``benchmark.analysis.logcache``), for this
    process and the commands it starts: the checkout's ``.cache/`` is left alone, and the logs a
    test reads twice are read from the logs once."""
    folder = tmp_path_factory.mktemp("analysis-cache")
    os.environ["MRPL_ANALYSIS_CACHE"] = str(folder)
    return folder


@pytest.fixture(scope="session")
def smoke_checkout(tmp_path_factory) -> Path:
    """A scratch checkout after the README's smoke run (``tests/readme_commands.py``), made once per
    session: the README flow reads it as a user's checkout and the results gate compares its
    metrics (the runner's logs are the same for any backend and worker count, so one run serves
    both)."""
    from tests.readme_commands import smoke_checkout as make

    return make(tmp_path_factory.mktemp("checkout"))
