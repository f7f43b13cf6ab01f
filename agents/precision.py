"""Which float precision the MRPL family's networks run in: float32 unless bfloat16 is asked for.

bfloat16 autocast runs the matrix products about 3x faster than float32 on CPUs with native
bfloat16 units (AMX or AVX512-BF16) and on CUDA devices that support it, but it changes the
numbers, so it is never chosen for the user: ``MRPLConfig.amp_bf16`` is False by default and a
profile gives the same bits on every CPU. True forces bfloat16; None asks for it exactly where it is
native (elsewhere it would be emulated and slower). The runner resolves the choice before a cell
starts and records it in the cell's ``config.json`` and manifest, so a result always says which
precision produced it.
"""

from __future__ import annotations

from pathlib import Path

BF16_CPU_FLAGS = ("amx_bf16", "avx512_bf16")
"""/proc/cpuinfo flags of native bfloat16 matrix units on x86 CPUs."""


def cpu_has_native_bf16(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """True when the CPU advertises AMX or AVX512-BF16 (read from /proc/cpuinfo; False if unreadable)."""
    try:
        flags = set()
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("flags"):
                flags.update(line.split(":", 1)[1].split())
    except OSError:
        return False
    return any(flag in flags for flag in BF16_CPU_FLAGS)


def native_bf16(device: str) -> bool:
    """Whether ``device`` ("cpu", "cuda", "cuda:N") runs bfloat16 matrix products natively."""
    if device.startswith("cuda"):
        import torch

        return bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    return cpu_has_native_bf16()


def resolve_amp(amp_bf16: bool | None, device: str) -> bool:
    """The precision to use: ``amp_bf16`` when forced, else bfloat16 exactly where it is native."""
    return native_bf16(device) if amp_bf16 is None else bool(amp_bf16)


__all__ = ["cpu_has_native_bf16", "native_bf16", "resolve_amp"]
