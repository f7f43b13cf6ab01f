"""Runs of a results folder: the lock that lets one ``run`` write into a profile folder at a time,
and the record of the profile last run into a results root (what ``figures``, ``status`` and
``render`` read by default; ``profiles`` resolves it).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from benchmark.store.files import canonical_json, write_atomic
from benchmark.store.layout import LAST_RUN, RUN_LOCK, StoreError


@contextlib.contextmanager
def run_lock(profile_dir: Path, report: Callable[[str], None]) -> Iterator[None]:
    """Hold the lock of ``profile_dir`` while a run writes into it; a second run is refused.

    Two runs on one folder would each recompute the other's unfinished cells (twice the work and
    a race on every file). The lock is a POSIX record lock (``fcntl.lockf``, which NFS and other
    shared filesystems honour, so the nodes of a Ray cluster see it too) on a file that names its
    holder (pid, host, start time). The kernel drops the lock when its process dies however it
    dies, so a lock file whose holder is gone is taken over, with a notice naming the old holder.
    The file is read and written only through the one descriptor that holds the lock: closing any
    other descriptor of it would drop a POSIX lock.
    """
    import fcntl

    profile_dir = Path(profile_dir)
    profile_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(profile_dir / RUN_LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise StoreError(
                f"{profile_dir} is in use by another run ({_holder(fd)}); wait for it to end, "
                f"or run into another --results folder"
            ) from None
        if os.fstat(fd).st_size:
            report(f"taking over the lock of {profile_dir} from a run that is gone ({_holder(fd)})")
        record = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(record).encode(), 0)
        try:
            yield
        finally:
            os.ftruncate(fd, 0)  # a clean exit leaves no holder behind
    finally:
        os.close(fd)  # drops the lock


def _holder(fd: int) -> str:
    """Who a lock file names: ``pid N on HOST since TIME``."""
    try:
        record = json.loads(os.pread(fd, 4096, 0) or b"{}")
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(record["started"])))
        return f"pid {int(record['pid'])} on {record['host']} since {since}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown"


def record_last_run(root: Path, name: str, source: str) -> None:
    """Note that profile ``name`` (loaded from ``source``, a name or a .toml path) runs into ``root``."""
    write_atomic(Path(root) / LAST_RUN, canonical_json({"profile": name, "source": source}))


def last_run(root: Path) -> dict[str, str] | None:
    """The profile last run into ``root`` (keys ``profile`` and ``source``), if its folder is there."""
    try:
        record = json.loads((Path(root) / LAST_RUN).read_text())
        name, source = str(record["profile"]), str(record["source"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not name or "/" in name or not (Path(root) / name).is_dir():
        return None
    return {"profile": name, "source": source}
