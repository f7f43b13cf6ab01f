"""What the tasks need to know of a policy: a batched, step-aware map from states to displacements.

Everything that acts on a task -- the hand-engineered controller, the expert, random search, MRPL's
residual policy, MAML's Gaussian policy -- implements this interface (a ``typing.Protocol``), so
one rollout loop serves them all and can step many episodes at once.

A policy may also read the reward inside the episode: a policy object with an
``observe_reward(reward, step)`` method is told, after every step it acted on, the (N,) rewards
of that step (``reward[i]`` is row i's reward for the transition out of the state it was handed at
``act(obs, step)``, i.e. the reward of the state it is handed at ``step + 1``). Rows whose episode
had already ended are passed as with ``act`` (their value is the reward of their last state) and
are to be ignored. The method is optional and found with ``getattr`` (:func:`reward_observer`),
so a policy without it works unchanged; it is not part of the ``Policy`` protocol, which
``isinstance`` checks. It is called ``observe_reward``, not ``observe``, because an adaptation
session's ``agents.interface.Adapter.observe(trial)`` takes whole trials, and one object may be
both. Every loop that steps a policy over episodes calls it: ``tasks.rollout`` (batched and
serial, and ``rollouts_together``), hence every sampler, ``tasks.evaluate`` and the sessions; the
dm_env and gymnasium environments hand the reward to their caller anyway.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """A policy over a batch of episodes that start together.

    ``reset(task_ids)`` starts a batch: row i of every later ``act`` call belongs to an episode of
    task ``task_ids[i]`` (the same task may appear on several rows). ``act(obs, step)`` maps the
    (N, 3) states at episode step ``step`` (0-based) to (N, 3) displacements in metres; rows whose
    episode has already ended are still passed and their actions are ignored. The optional
    ``observe_reward(reward, step)`` is described in the module docstring.
    """

    def reset(self, task_ids: Sequence[int]) -> None: ...

    def act(self, obs: np.ndarray, step: int) -> np.ndarray: ...


def reward_observer(policy: object) -> Callable[[np.ndarray, int], None] | None:
    """``policy.observe_reward`` if the policy reads rewards inside the episode, else None."""
    method = getattr(policy, "observe_reward", None)
    return method if callable(method) else None
