"""Where cells run: ``serial`` (this process), ``local`` (a spawn process pool), ``ray`` (real Ray).

One scheduler serves all three: it submits every cell whose dependencies (its recipe owner's cell)
are complete, waits for any to finish, and goes on; a failed cell fails only the cells that need
its trained model, and the run ends with the list of failures. A failure of the results disk
itself (full, read-only) fails every later cell too, so it stops the run instead: the cells that
are running finish, nothing new starts, and the finished cells stay as they are. A cell is an
idempotent task that returns its folder, so a retried or repeated task does no harm. Each cell
sets its own torch thread count (``run.torch_threads``), which is what makes the backends agree
bit for bit.
"""

from __future__ import annotations

import concurrent.futures
import errno
import multiprocessing
import os
import socket
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmark.config import ConfigError
from benchmark.runner.cell import run_cell
from benchmark.runner.cellspec import CellSpec
from benchmark.runner.display import Display
from benchmark.store import CellId

BACKENDS = ("serial", "local", "ray")
CONNECT_TIMEOUT = 60.0
"""Seconds to wait for a Ray cluster named by ``--address`` before giving up (``--connect-timeout``)."""
DISK_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO})
"""OSError numbers that mean the results disk itself fails: every further cell would fail too."""


@dataclass(frozen=True)
class Failure:
    """A cell that did not complete, and why (one line)."""

    cell: CellId
    error: str
    fatal: bool = False
    """True when the error stopped the run (the results disk failed), not only this cell."""


def _cause(err: BaseException) -> BaseException:
    cause = getattr(err, "cause", None)  # Ray wraps the task's exception
    return cause if isinstance(cause, BaseException) else err


def disk_failure(err: BaseException) -> bool:
    """Whether ``err`` (possibly wrapped by Ray) is a failure of the disk, not of the cell."""
    err = _cause(err)
    return isinstance(err, OSError) and err.errno in DISK_ERRNOS


def _report(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _one_line(err: BaseException) -> str:
    err = _cause(err)
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}".rstrip(": ")


PARENT_CHECK_S = 0.5
"""How often a pool worker checks that the run that started it is still there."""


def _watch_parent() -> None:
    """The pool's worker initializer: a worker whose parent is gone (killed, or died) stops.

    Without it, a SIGKILLed or crashed driver leaves its workers (children of init by then)
    finishing their cells and then idling for ever at hundreds of MB each, racing the rerun.
    A daemon thread polls ``os.getppid()``, which changes when the parent dies; a stopped worker
    leaves its cell unfinished (every file is written atomically), and the rerun resumes it.
    """
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _pool_cell(spec: CellSpec) -> str:
    """The task of the process pool (a module-level function, importable in spawned workers)."""
    return run_cell(spec, _report)


class SerialBackend:
    """Cells one after another in this process: the reference for the other two."""

    def __init__(self, workers: int | None = None, address: str | None = None, **_: Any):
        self.capacity = 1
        self.results: dict[int, tuple[str | None, BaseException | None]] = {}

    def submit(self, spec: CellSpec) -> int:
        try:
            self.results[id(spec)] = (run_cell(spec, _report), None)
        except Exception as err:  # noqa: BLE001 - a failed cell must not stop the others
            self.results[id(spec)] = (None, err)
        return id(spec)

    def wait(self, handles: Sequence[Any]) -> list[tuple[Any, str | None, BaseException | None]]:
        return [(h, *self.results.pop(h)) for h in handles]

    def abort(self) -> None:
        pass

    def close(self) -> None:
        pass


class LocalBackend:
    """A pool of ``workers`` processes started with ``spawn`` (no state forked from the driver)."""

    def __init__(self, workers: int | None = None, address: str | None = None, **_: Any):
        self.capacity = workers or os.cpu_count() or 1
        self.pool = self._new_pool()

    def _new_pool(self) -> concurrent.futures.ProcessPoolExecutor:
        return concurrent.futures.ProcessPoolExecutor(
            max_workers=self.capacity,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_watch_parent,
        )

    def submit(self, spec: CellSpec) -> concurrent.futures.Future:
        try:
            return self.pool.submit(_pool_cell, spec)
        except concurrent.futures.process.BrokenProcessPool:
            # a worker died (killed, out of memory): its cells fail, the others go on in a new pool
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = self._new_pool()
            return self.pool.submit(_pool_cell, spec)

    def wait(self, handles: Sequence[Any]):
        done, _ = concurrent.futures.wait(handles, return_when=concurrent.futures.FIRST_COMPLETED)
        out = []
        for future in done:
            err = future.exception()
            out.append((future, None if err else future.result(), err))
        return out

    def abort(self) -> None:
        """Stop now (the run was signalled): terminate the workers, then wait for them to be gone.

        Their cells stay unfinished, to be resumed from their last checkpoint by the rerun. The
        pool's own ``shutdown`` cannot do this: it lets running cells finish, which may take hours.
        """
        workers = list((self.pool._processes or {}).values())  # no public handle on the workers
        for worker in workers:
            worker.terminate()
        for worker in workers:
            worker.join(timeout=10)
            if worker.is_alive():
                worker.kill()
                worker.join()
        self.pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class RayBackend:
    """Real Ray: joins the cluster at ``address``, or starts a local one on loopback without dashboard.

    Every cell is a task of one CPU; the results folder must be shared by the nodes (it is on one
    machine; on a cluster, a shared filesystem).
    """

    def __init__(
        self, workers: int | None = None, address: str | None = None, connect_timeout: float = CONNECT_TIMEOUT
    ):
        try:
            import ray
        except ImportError:
            raise ConfigError("--backend ray needs Ray: install the 'ray' extra") from None
        self.ray = ray
        repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout
        runtime_env = {
            "env_vars": {
                "PYTHONPATH": os.pathsep.join(
                    p for p in (repo, os.getcwd(), os.environ.get("PYTHONPATH")) if p
                )
            }
        }
        if address:
            join_cluster(ray, address, connect_timeout, runtime_env=runtime_env, log_to_driver=True)
        else:
            ray.init(
                num_cpus=workers or os.cpu_count() or 1,
                include_dashboard=False,
                _node_ip_address="127.0.0.1",
                runtime_env=runtime_env,
                log_to_driver=True,
                configure_logging=False,
            )
        self.task = ray.remote(num_cpus=1, max_retries=1)(_pool_cell)
        self.running: set[Any] = set()
        self.capacity = max(1, int(ray.cluster_resources().get("CPU", 1)))

    def submit(self, spec: CellSpec):
        # a CUDA cell gets a GPU of its own, so that cells never share one unknowingly
        gpus = 1 if spec.run.device.startswith("cuda") else 0
        ref = self.task.options(num_gpus=gpus).remote(spec)
        self.running.add(ref)
        return ref

    def wait(self, handles: Sequence[Any]):
        ready, _ = self.ray.wait(list(handles), num_returns=1)
        out = []
        for ref in ready:
            self.running.discard(ref)
            try:
                out.append((ref, self.ray.get(ref), None))
            except Exception as err:  # noqa: BLE001 - reported with the cell
                out.append((ref, None, err))
        return out

    def abort(self) -> None:
        """Stop now: cancel every task (forcefully), then leave the cluster (a local Ray, started
        by this run, goes down with its workers)."""
        for ref in self.running:
            try:
                self.ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - a task that already ended cannot be cancelled
                pass
        self.ray.shutdown()

    def close(self) -> None:
        self.ray.shutdown()


def _split_address(address: str) -> tuple[str, int] | None:
    """(host, port) of a ``HOST:PORT`` or ``ray://HOST:PORT`` address; None for ``auto`` and the like."""
    text = address.removeprefix("ray://")
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def join_cluster(ray, address: str, timeout: float, **init_args: Any) -> None:
    """``ray.init(address=...)``, giving up with one line and exit status 2 after ``timeout`` seconds.

    Ray retries an unreachable cluster for ever without a word. So the port is probed first (a
    refused or unroutable address is a ConfigError within the timeout), and while ``ray.init``
    runs (on the main thread, where Ray installs its signal handlers) a watchdog thread waits: if
    the join has not returned by the deadline (a port that answers but is no Ray head), it prints
    the error and ends the process with ``os._exit(2)``, the one way to abandon a ``ray.init``
    that never returns. Nothing has been written by then (the CLI joins before its first write).
    """
    hint = f"is a Ray head (ray start --head) listening there? (--connect-timeout: {timeout:g} s)"
    deadline = time.monotonic() + timeout
    target = _split_address(address)
    if target is not None:
        try:
            socket.create_connection(target, timeout=timeout).close()
        except OSError as err:
            reason = "timed out" if isinstance(err, TimeoutError) else (err.strerror or str(err))
            raise ConfigError(f"cannot reach the Ray cluster at {address}: {reason}; {hint}") from None
    joined = threading.Event()

    def watchdog() -> None:
        if not joined.wait(max(1.0, deadline - time.monotonic())):
            print(
                f"error: could not join the Ray cluster at {address} within {timeout:g} s; {hint}",
                file=sys.stderr,
                flush=True,
            )
            os._exit(2)

    threading.Thread(target=watchdog, name="ray-join-watchdog", daemon=True).start()
    try:
        ray.init(address=address, **init_args)
    except Exception as err:  # noqa: BLE001 - e.g. Ray's AuthenticationError, ConnectionError
        raise ConfigError(f"cannot join the Ray cluster at {address}: {_one_line(err)}") from None
    finally:
        joined.set()


def check_options(
    name: str,
    workers: int | None = None,
    address: str | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> None:
    """Check the backend options without starting anything (the CLI does this before any write)."""
    if name not in BACKENDS:
        raise ConfigError(f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")
    if workers is not None and workers <= 0:
        raise ConfigError(f"--workers must be a positive integer, got {workers}")
    if workers is not None and name == "serial":
        raise ConfigError("--workers does not apply to --backend serial, which runs one cell at a time")
    if address and name != "ray":
        raise ConfigError("--address is only for --backend ray")
    if address and workers is not None:
        raise ConfigError(
            "--workers does not apply to a Ray cluster (--address): it runs as many cells "
            "at once as it has CPUs"
        )
    if not connect_timeout > 0:
        raise ConfigError(f"--connect-timeout must be a positive number of seconds, got {connect_timeout}")


def make_backend(
    name: str,
    workers: int | None = None,
    address: str | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
):
    """The backend called ``name``; ``workers`` defaults to the number of cores."""
    check_options(name, workers, address, connect_timeout)
    backend = {"serial": SerialBackend, "local": LocalBackend, "ray": RayBackend}[name]
    return backend(workers, address, connect_timeout=connect_timeout)


def execute(specs: Sequence[CellSpec], backend, display: Display) -> list[Failure]:
    """Run ``specs`` (owners before the cells that need them) on ``backend``; return the failures."""
    from benchmark import store

    pending = []
    stopped: Failure | None = None
    complete: set[CellId] = set()
    for spec in specs:
        if store.inspect_cell(spec.folder).state == "done":
            complete.add(spec.cell)
        else:
            pending.append(spec)
    display.skipped(len(complete))
    failed: dict[CellId, str] = {}
    running: dict[Any, tuple[CellSpec, float]] = {}
    while pending or running:
        if stopped is not None:
            pending = []  # the disk failed: let the running cells end, start nothing new
        for spec in list(pending):
            blocked = [d for d in spec.deps if d in failed]
            if blocked:
                pending.remove(spec)
                failed[spec.cell] = f"needs the trained model of {blocked[0]}, which failed"
                store.write_progress(
                    Path(spec.profile_dir), spec.cell, state="failed", error=failed[spec.cell]
                )
                display.finished(spec, 0.0, failed[spec.cell])
            elif all(d in complete for d in spec.deps) and len(running) < backend.capacity:
                pending.remove(spec)
                started = time.time()  # before submit: the serial backend runs the cell inside it
                try:
                    running[backend.submit(spec)] = (spec, started)
                except Exception as err:  # noqa: BLE001 - e.g. a cluster that refuses the task
                    failed[spec.cell] = _one_line(err)
                    display.finished(spec, 0.0, failed[spec.cell])
        if not running:
            for spec in pending:  # only when an owner is missing from the grid
                failed[spec.cell] = f"needs {spec.deps[0]}, which is not in the grid"
                display.finished(spec, 0.0, failed[spec.cell])
            break
        for handle, _folder, err in backend.wait(list(running)):
            spec, started = running.pop(handle)
            if err is None:
                complete.add(spec.cell)
                display.finished(spec, time.time() - started)
            else:
                failed[spec.cell] = _one_line(err)
                if stopped is None and disk_failure(err):
                    stopped = Failure(spec.cell, failed[spec.cell], fatal=True)
                # recorded here too: a worker that died could not say so itself
                store.write_progress(
                    Path(spec.profile_dir), spec.cell, state="failed", error=failed[spec.cell]
                )
                display.finished(spec, time.time() - started, failed[spec.cell])
    return [
        stopped if stopped is not None and cell == stopped.cell else Failure(cell, error)
        for cell, error in failed.items()
    ]
