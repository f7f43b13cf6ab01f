"""The EGL + triton segfault: with ``MUJOCO_GL=egl`` and a torch build that ships triton, loading
dm_control (EGL) before ``torch._dynamo`` (triton) killed the smoke profile's first MRPL cell."""

from __future__ import annotations

import pytest
from benchmark_helpers import cli_args, run_cli

from benchmark.runner.torch_first import triton_installed


@pytest.mark.skipif(
    not triton_installed(),
    reason="triton is not installed (this torch is the CPU build without it), so the EGL + triton "
    "crash cannot happen here; it runs wherever a torch build with triton is installed",
)
def test_the_smoke_profiles_first_mrpl_cell_runs_with_egl_and_triton(tmp_path):
    grid = ["--methods", "mrpl", "--suites", "sim", "--seeds", "0", "--backend", "serial"]
    out = run_cli(cli_args(tmp_path, *grid, sets=[]))  # with MUJOCO_GL=egl
    assert out.returncode == 0, f"exit status {out.returncode} (-11: segfault): {out.stderr[-2000:]}"
