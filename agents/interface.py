"""The one interface every method implements, and the sampler through which it meets the tasks.

The runner owns the loop (iterations, checkpoints, evaluation, logging); an agent owns only its
learning. An agent never builds an environment or touches a file: it asks the sampler for
rollouts of given tasks with a given policy, and it hands out adapters for unseen tasks.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from tasks.policy import Policy
from tasks.trajectory import Trajectory


@runtime_checkable
class Sampler(Protocol):
    """Rollouts on a fixed list of tasks (the training tasks during meta-training).

    ``rollouts(task_ids, policy, episodes)`` returns ``len(task_ids) * episodes`` trajectories,
    task-major (all episodes of ``task_ids[0]`` first). ``env_steps`` counts every env step taken
    so far. Its randomness (reset noise) comes from its own seeded generator, saved with
    ``state_dict``.
    """

    task_ids: Sequence[int]
    env_steps: int

    def rollouts(self, task_ids: Sequence[int], policy: Policy, episodes: int = 1) -> list[Trajectory]: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class Adapter(ABC):
    """One adaptation session on one unseen task (Algorithm 2 and its counterparts).

    The runner calls ``policy()`` for the next trial, rolls it out once, and passes the trajectory
    to ``observe``. The first trial is the zero-trial: only the demonstration (if any) precedes it.
    """

    @abstractmethod
    def policy(self) -> Policy: ...

    @abstractmethod
    def observe(self, trial: Trajectory) -> None: ...


class Agent(ABC):
    """A training recipe plus an adaptation protocol.

    What the method is -- its ``name``, ``recipe`` (methods of one recipe share one trained model:
    the runner trains it once and loads its ``state_dict`` into each of them), ``trains`` (False
    for methods with nothing to learn, whose ``train_iteration`` returns an empty dict),
    ``uses_demonstration`` (whether the adapter reads the demonstration; Fig. 3b shifts the curve
    by one trial when it does) and ``privileged`` -- is declared once, by its registration
    (``agents.registry.register``), and ``agents.make`` sets it on the agent; a class declares none
    of it.
    """

    name: str
    recipe: str
    trains: bool
    uses_demonstration: bool
    privileged: bool

    @abstractmethod
    def train_iteration(self, sampler: Sampler) -> dict[str, float]:
        """One iteration of meta-training; returns scalar diagnostics (losses, env steps taken)."""

    @abstractmethod
    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        """A fresh adaptation session on ``task_id`` (the demonstration is None when unused)."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically: networks, optimizers, buffers, RNG."""

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None: ...
