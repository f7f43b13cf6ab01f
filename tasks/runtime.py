"""Runtime settings: where and on how many threads a run computes, with one default each.

MuJoCo's threads for batched stepping change only the speed (the same trajectories on any thread
count); torch's intra-op threads are pinned so that results are bit-identical; the torch device
picks the kernels (a CUDA run may differ from a CPU one in the last bits, so each cell's manifest
records it). A run takes them from its ``RunConfig``; every other caller (a sampler, a session,
an agent built directly, a tool) takes them from :data:`DEFAULT_RUNTIME`, so no two places
disagree on a default. It lives in ``tasks``, the bottom layer, so that tasks, agents and
benchmark can all import it.

Precision is not here: bfloat16 changes the numbers, so it is a method setting
(``MRPLConfig.amp_bf16``, float32 unless a profile asks, recorded in each cell's config).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Runtime:
    """The runtime settings and their defaults (see the module docstring)."""

    device: str = "cpu"
    """Torch device of the agents: cpu or cuda (cuda:N)."""
    torch_threads: int = 1
    """Torch intra-op threads, pinned in every cell so that results do not depend on the backend."""
    sim_threads: int = 1
    """MuJoCo threads of a batched rollout (results do not depend on it)."""


DEFAULT_RUNTIME = Runtime()
"""The one default of every runtime setting."""
