"""Shared test set-up: headless rendering (must be set before MuJoCo picks a GL backend), the one
smoke run of a test run (shared by the xdist workers) that the README flow and the results gate
both read, and the session's analysis cache.
``tox -e test`` runs the tests on two pytest-xdist workers with ``--dist loadfile``: a file's tests
stay together on one worker, in their order (a module fixture, such as a learning check's trained
model, is made once); each worker is a process of its own and every test seeds what it draws, so
the workers change no result, only which process runs a file."""

import os
import shutil
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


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
    test run: the README flow reads it as a user's checkout and the results gate compares its
    metrics (the runner's logs are the same for any backend and worker count, so one run serves
    both). Under pytest-xdist the first worker that needs it runs the smoke profile into the
    workers' shared temporary folder, under a file lock, and every worker copies that checkout
    into its own folder, so the two files that read it may run on different workers and the
    smoke profile still runs once."""
    from filelock import FileLock

    from tests.readme_commands import smoke_checkout as make

    own = tmp_path_factory.mktemp("checkout")
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return make(own)
    shared = tmp_path_factory.getbasetemp().parent / "smoke-checkout"
    made = shared / ".made"
    with FileLock(f"{shared}.lock"):
        if not made.exists():
            shutil.rmtree(shared, ignore_errors=True)
            make(shared)
            made.touch()
    shutil.copytree(shared, own, dirs_exist_ok=True, ignore=shutil.ignore_patterns(".made"))
    return own
