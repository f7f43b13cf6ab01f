"""The authors' released code, measured on two kinds of CPU: a benchmark quotes the kind it runs on.

A speed-up over the authors only means something against their code timed on the same kind of
machine, so each constant names the CPU it came from, and ``anchor_for`` picks the one matching
the CPU under test from its /proc/cpuinfo flags (AMX: the Sapphire Rapids numbers; AVX-512
without AMX on an Intel CPU: the Ice Lake numbers). Any other CPU gets no anchor; its benchmarks
then report only the fraction of the matmul rate measured in the same run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Anchor:
    """The authors' code on one CPU kind: paper-size float32 updates/s on 2 torch threads, and env
    steps/s of their environment on one thread (random raw actions, residual on)."""

    cpu: str
    updates_per_s: float
    env_steps_per_s: float


ICE_LAKE = Anchor("Intel Ice Lake Xeon, 2 cores (AVX-512, no AMX, no AVX512-BF16)", 4.45, 143.0)
SAPPHIRE_RAPIDS = Anchor("Intel Sapphire Rapids Xeon with AMX", 5.4, 202.0)


def cpu_flags(cpuinfo: Path = Path("/proc/cpuinfo")) -> tuple[str, set[str]]:
    """(vendor id, flags) of the first CPU in ``cpuinfo``; ("", set()) where it is unreadable."""
    vendor, flags = "", set()
    try:
        lines = cpuinfo.read_text().splitlines()
    except OSError:
        return vendor, flags
    for line in lines:
        key, _, value = line.partition(":")
        if key.strip() == "vendor_id" and not vendor:
            vendor = value.strip()
        elif key.strip() == "flags" and not flags:
            flags = set(value.split())
    return vendor, flags


def anchor_for(vendor: str, flags: set[str]) -> Anchor | None:
    """The anchor measured on this kind of CPU, or None when neither kind matches."""
    if "amx_bf16" in flags:
        return SAPPHIRE_RAPIDS
    if vendor == "GenuineIntel" and "avx512f" in flags:
        return ICE_LAKE
    return None


def describe(anchor: Anchor | None) -> str:
    """One line for ``extra_info``: which anchor applies, or why there is none."""
    if anchor is None:
        return "none: this CPU is neither kind the authors' code was timed on; see the matmul fraction"
    return anchor.cpu
