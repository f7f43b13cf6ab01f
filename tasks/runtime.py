"""Runtime settings: how a computation runs, never what it computes, with one default each.

The torch device, torch's intra-op threads and MuJoCo's threads for batched stepping change the
speed of a run, not its numbers (batched stepping gives the same trajectories on any thread
count, and the runner pins torch's threads so results are bit-identical). A run takes them from
its ``RunConfig``; every other caller (a sampler, a session, a tool) that is not handed one takes
it from :data:`DEFAULT_RUNTIME`, so no two places disagree on a default. It lives in ``tasks``,
the bottom layer, so that tasks, agents and benchmark can all import it.

Precision is not here: bfloat16 changes the numbers, so it is a method setting
(``MRPLConfig.amp_bf16``, resolved by ``agents.precision`` and recorded in each cell's config).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Runtime:
    """The runtime settings and their defaults (see the module docstring)."""

    device: str = "cpu"
    """Torch device of the agents: cpu or cuda (cuda:N)."""
    torch_threads: int = 1
    """Torch intra-op threads (one: the cores are shared and results stay bit-identical)."""
    sim_threads: int = 1
    """MuJoCo threads of a batched rollout (results do not depend on it)."""


DEFAULT_RUNTIME = Runtime()
"""The one default of every runtime setting."""
