"""What the tasks need to know of a policy: a batched, step-aware map from states to displacements.

Everything that acts on a task -- the hand-engineered controller, the expert, random search, MRPL's
residual policy, MAML's Gaussian policy -- implements this interface (a ``typing.Protocol``), so
one rollout loop serves them all and can step many episodes at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """A policy over a batch of episodes that start together.

    ``reset(task_ids)`` starts a batch: row i of every later ``act`` call belongs to an episode of
    task ``task_ids[i]`` (the same task may appear on several rows). ``act(obs, step)`` maps the
    (N, 3) states at episode step ``step`` (0-based) to (N, 3) displacements in metres; rows whose
    episode has already ended are still passed and their actions are ignored.
    """

    def reset(self, task_ids: Sequence[int]) -> None: ...

    def act(self, obs: np.ndarray, step: int) -> np.ndarray: ...
