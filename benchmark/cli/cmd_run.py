"""``run``, ``reproduce`` and ``status``: compute a profile's grid of cells, or say where it stands.

A run checks everything (settings, backend options, the results folder, its lock) before it writes
anything. SIGTERM and SIGINT stop the workers (none outlives the run) and end the run with one
line: the finished cells are intact and the rerun resumes the others from their checkpoints.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from benchmark import store
from benchmark.cli.common import plan_cells, profile_of, profile_source, report
from benchmark.config import ConfigError, Profile


class RunStopped(BaseException):
    """A signal (SIGTERM: ``kill``, a scheduler's timeout) asked the run to stop.

    A ``BaseException``, like ``KeyboardInterrupt`` (SIGINT), so that no ``except Exception``
    on the way (a cell's failure handling in the serial backend) mistakes it for a failed cell.
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _stop_on_sigterm() -> Iterator[None]:
    """Turn SIGTERM into :class:`RunStopped` in the main thread while a run executes (left alone
    elsewhere: signal handlers can only be set there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: Any) -> None:
        raise RunStopped(signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _check_device(profile: Profile, address: str | None) -> None:
    """A CUDA run on this machine needs a CUDA device here (a cluster's nodes are not checked)."""
    if profile.run.device.startswith("cuda") and not address:
        import torch

        if not torch.cuda.is_available():
            raise ConfigError(f"run.device={profile.run.device}, but torch finds no CUDA device here")


def _done(specs: list) -> int:
    return sum(store.inspect_cell(spec.folder).state == "done" for spec in specs)


def _stopped(stop: BaseException, backend: Any, specs: list, profile_dir: Path) -> int:
    """A run stopped by a signal: its workers stopped, one line, exit status 128 + the signal."""
    signum = stop.signum if isinstance(stop, RunStopped) else signal.SIGINT
    backend.abort()  # before the lock is released: no worker races the rerun
    print(
        f"error: run stopped by {signal.Signals(signum).name}: its workers are stopped, "
        f"the {_done(specs)} finished cell(s) of {len(specs)} in {profile_dir} are intact; rerun "
        f"the same command to resume",
        file=sys.stderr,
    )
    return 128 + signum


def _summary(specs: list, failures: list, profile_dir: Path, started: float) -> int:
    """The run's last lines: cells complete, each failed cell, a run stopped by a full disk."""
    done = _done(specs)
    print(
        f"{done} of {len(specs)} cells complete in {profile_dir} ({time.time() - started:.1f} s)",
        file=sys.stderr,
    )
    stopped = next((f for f in failures if f.fatal), None)
    others = [f for f in failures if not f.fatal]
    if others:
        print(f"{len(others)} cell(s) failed:", file=sys.stderr)
        for failure in others:
            print(f"  {failure.cell}: {failure.error}", file=sys.stderr)
    if stopped is not None:
        print(
            f"error: run stopped: cell {stopped.cell} could not write its results ({stopped.error}); "
            f"the {done} finished cell(s) are intact: free the disk and rerun the same command to resume",
            file=sys.stderr,
        )
    return 1 if failures else 0


def cmd_run(args: argparse.Namespace) -> int:
    """Check everything (settings, backend options, the results folder, its lock), then run the grid."""
    from benchmark.runner.backends import check_options, execute, make_backend
    from benchmark.runner.display import Display

    check_options(args.backend, args.workers, args.address, args.connect_timeout)
    profile = profile_of(args)
    specs = plan_cells(profile, args.results)
    _check_device(profile, args.address)
    profile_dir = args.results / profile.name
    store.check_writable(profile_dir)
    # the backend first: joining a Ray cluster may fail, and then nothing (no lock) is written
    backend = make_backend(args.backend, args.workers, args.address, args.connect_timeout)
    try:
        with store.run_lock(profile_dir, report):
            started = time.time()
            try:
                with _stop_on_sigterm():
                    store.record_last_run(args.results, profile.name, profile_source(args))
                    with Display(specs) as display:
                        failures = execute(specs, backend, display)
            except (KeyboardInterrupt, RunStopped) as stop:
                return _stopped(stop, backend, specs, profile_dir)
    finally:
        backend.close()
    return _summary(specs, failures, profile_dir, started)


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``run``, then every figure, table and the claims from what it computed."""
    from benchmark.cli.cmd_figures import generate

    profile = profile_of(args)  # checked before the (long) run starts
    out = args.out
    if out is not None:
        store.check_writable(out, "figures")
    code = cmd_run(args)
    if code:
        return code
    return generate(args.results / profile.name, None, out)


def cmd_status(args: argparse.Namespace) -> int:
    """The state of every cell of the grid ``run`` would compute; a finished cell of another config
    (which ``run`` refuses) says so. A folder that holds no results is an error, not "0 done"."""
    from benchmark.runner.display import print_status

    profile = profile_of(args)
    profile_dir = args.results / profile.name
    specs = plan_cells(profile, args.results, check_disk=False)
    if not store.holds_cells(profile_dir):
        raise store.StoreError(
            f"no results in {profile_dir}: nothing has been run into it (check --results and "
            f"--profile, or start it with python -m benchmark run)"
        )
    return print_status(specs, profile_dir)
