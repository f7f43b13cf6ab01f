"""The Ray cluster path of the README: a head and a second node started with ``ray start`` on this
machine (free ports, one CPU each, no dashboard, a token of their own), the runner joining them
through ``--address``, and logs byte-identical to the local backend's.

The cluster is always stopped, by a finalizer that ends the processes of the two ``ray start``
sessions this test began (by their session id), rather than by ``ray stop``, which would stop
every Ray on the machine, including clusters other users or test runs have started.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from benchmark_helpers import BACKEND_GRID, BACKEND_SETS, REPO, cli_args, run_cli, snapshot

WORKER_PORTS = 40
"""Ports reserved for the worker processes of each node (Ray's --min/max-worker-port range)."""

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _free_range(count: int) -> int:
    """The first of ``count`` consecutive free ports in an unusual range."""
    rng = secrets.SystemRandom()
    for _ in range(200):
        base = rng.randrange(42000, 60000 - count)
        try:
            for port in range(base, base + count):
                with socket.socket() as sock:
                    sock.bind(("127.0.0.1", port))
        except OSError:
            continue
        return base
    raise RuntimeError("no free port range")


def _node_ports() -> list[str]:
    base = _free_range(WORKER_PORTS)
    return [
        "--node-manager-port",
        str(_free_port()),
        "--object-manager-port",
        str(_free_port()),
        "--min-worker-port",
        str(base),
        "--max-worker-port",
        str(base + WORKER_PORTS - 1),
        "--dashboard-agent-listen-port",
        str(_free_port()),
        "--dashboard-agent-grpc-port",
        str(_free_port()),
        "--runtime-env-agent-port",
        str(_free_port()),
        "--metrics-export-port",
        str(_free_port()),
    ]


def _session_members(session: int) -> list[int]:
    """Processes whose session id is ``session`` (the ``ray start`` this test began and its children)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == session:  # fields after the command: state, ppid, pgrp, session
            members.append(int(entry.name))
    return members


def _stop(sessions: list[subprocess.Popen]) -> None:
    for process in sessions:
        for pid in _session_members(process.pid):
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.time() + 30
    while time.time() < deadline and any(_session_members(p.pid) for p in sessions):
        for process in sessions:
            process.poll()  # reap the session leader
        time.sleep(0.5)
    for process in sessions:
        for pid in _session_members(process.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass


def _cpus(address: str, env: dict[str, str]) -> float:
    code = (
        f"import ray; ray.init(address={address!r}, log_to_driver=False); "
        "print(ray.cluster_resources().get('CPU', 0))"
    )
    try:
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        return 0.0
    return float(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 and out.stdout.strip() else 0.0


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, request):
    """``(address, env)`` of a two-node Ray cluster of one CPU per node, stopped after the module."""
    ray = shutil.which("ray") or str(Path(sys.executable).with_name("ray"))
    if not Path(ray).exists():
        pytest.skip("the ray command is not installed (the 'ray' extra)")
    folder = tmp_path_factory.mktemp("ray-cluster")
    token = folder / "auth_token"
    token.write_text(secrets.token_hex(32))  # the cluster's own token: ~/.ray is left alone
    env = dict(
        os.environ,
        RAY_AUTH_TOKEN_PATH=str(token),
        RAY_USAGE_STATS_ENABLED="0",
        PYTHONPATH=str(REPO),
        MUJOCO_GL="egl",
        OMP_NUM_THREADS="1",
    )
    port = _free_port()
    address = f"127.0.0.1:{port}"
    # Ray's socket paths must stay under 108 bytes: its session folder goes to a short /tmp name
    ray_tmp = tempfile.mkdtemp(prefix="mrplray", dir="/tmp" if Path("/tmp").is_dir() else None)
    common = ["--num-cpus", "1", "--block", "--disable-usage-stats", "--temp-dir", ray_tmp]
    sessions: list[subprocess.Popen] = []

    def stop() -> None:
        _stop(sessions)
        shutil.rmtree(ray_tmp, ignore_errors=True)

    request.addfinalizer(stop)
    head = [
        ray,
        "start",
        "--head",
        "--port",
        str(port),
        "--node-ip-address",
        "127.0.0.1",
        "--include-dashboard",
        "false",
        "--dashboard-port",
        str(_free_port()),
        "--ray-client-server-port",
        str(_free_port()),
        *_node_ports(),
        *common,
    ]
    with open(folder / "head.log", "w") as log:
        sessions.append(
            subprocess.Popen(head, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        )
    deadline = time.time() + 120
    while True:  # the head's port answers
        assert sessions[0].poll() is None, (folder / "head.log").read_text()[-3000:]
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            break
        except OSError:
            assert time.time() < deadline, "the Ray head did not start"
            time.sleep(0.5)
    worker = [ray, "start", "--address", address, *_node_ports(), *common]
    with open(folder / "worker.log", "w") as log:
        sessions.append(
            subprocess.Popen(worker, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        )
    while _cpus(address, env) < 2:  # both nodes joined
        for process, name in zip(sessions, ("head", "worker"), strict=True):
            assert process.poll() is None, (folder / f"{name}.log").read_text()[-3000:]
        assert time.time() < deadline, "the second Ray node did not join"
        time.sleep(1)
    return address, env


def test_cluster_run_gives_the_local_backends_bytes(cluster, tmp_path):
    address, env = cluster
    local = run_cli(
        cli_args(tmp_path / "local", *BACKEND_GRID, "--backend", "local", "--workers", "2", sets=BACKEND_SETS)
    )
    assert local.returncode == 0, local.stderr
    remote = run_cli(
        cli_args(
            tmp_path / "cluster", *BACKEND_GRID, "--backend", "ray", "--address", address, sets=BACKEND_SETS
        ),
        env={"RAY_AUTH_TOKEN_PATH": env["RAY_AUTH_TOKEN_PATH"], "RAY_USAGE_STATS_ENABLED": "0"},
    )
    assert remote.returncode == 0, remote.stderr[-3000:]
    expected = snapshot(tmp_path / "local" / "smoke")
    logs = [name for name in expected if name.endswith(("adapt.csv", "train.csv"))]
    assert len([n for n in logs if n.endswith("adapt.csv")]) == 9
    assert any(n.endswith("train.csv") for n in logs)
    assert snapshot(tmp_path / "cluster" / "smoke") == expected
