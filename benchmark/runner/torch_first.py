"""Load torch's compiler stack before MuJoCo's EGL: the fix for a segfault with torch builds that ship triton.

With ``MUJOCO_GL=egl``, importing ``dm_control.mujoco`` loads the EGL library at once; importing
``torch._dynamo`` afterwards (``torch.optim.Adam`` does, when an agent is built) loads triton, and
with both the process dies with a segmentation fault (measured with torch 2.14.1 from the package
index: ``python -m benchmark run --profile smoke`` died at its first MRPL cell). In the other order
both load fine. So every process that builds agents and simulates (the ``run``, ``reproduce``,
``render`` and ``evaluate`` commands, and every pool or Ray worker before its cell) calls
:func:`load_torch_before_mujoco` before anything imports ``tasks``. Without triton (the CPU build
this project pins) there is nothing to protect against, and it imports nothing.
"""

from __future__ import annotations

import importlib.util


def triton_installed() -> bool:
    return importlib.util.find_spec("triton") is not None


def load_torch_before_mujoco() -> None:
    """Import ``torch._dynamo`` (and so triton) now, where triton is installed; else do nothing."""
    if triton_installed():
        import torch._dynamo  # noqa: F401 - the import itself is the point
