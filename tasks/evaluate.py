"""Zero-shot scores of a plain ``tasks.policy.Policy`` on every task of a suite (no Agent needed).

For quick comparisons outside the benchmark's runner (which also adapts, logs and bootstraps):
``evaluate(HandEngineeredPolicy(), suites.load("sim", "test"), episodes=10, seed=0)`` runs
``episodes`` episodes of every task with the suite's own sampler in one batched call and
returns per-task success rates and mean returns. A policy with the optional ``observe_reward``
(``tasks.policy``) is told each step's rewards, as in every rollout. The result is a function of
(policy, suite, episodes, seed) only: the resets come from ``suite.sampler(seed)``, and batched
stepping equals serial stepping bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from tasks.policy import Policy

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from tasks.suites import Suite


@dataclass(frozen=True)
class TaskScore:
    """One task's zero-shot score: the fraction of its episodes that inserted the peg, their mean return."""

    task_id: int
    label: str
    success_rate: float
    mean_return: float
    episodes: int


@dataclass(frozen=True)
class Evaluation:
    """The scores of one policy on one suite split; ``success_rate`` is over every episode of every task."""

    suite: str
    split: str
    episodes: int
    seed: int
    per_task: Mapping[int, TaskScore]
    success_rate: float
    mean_return: float

    def __str__(self) -> str:
        rows = [
            f"{s.task_id:>4} {s.label:>10}  success {s.success_rate:.2f}  return {s.mean_return:.4f}"
            for s in self.per_task.values()
        ]
        head = (
            f"{self.suite}/{self.split}, {self.episodes} episodes per task, seed {self.seed}: "
            f"success {self.success_rate:.3f}, return {self.mean_return:.4f}"
        )
        return "\n".join([head, *rows])


def evaluate(
    policy: Policy,
    suite: Suite,
    episodes: int = 10,
    seed: int = 0,
    task_ids: Sequence[int] | None = None,
    batched: bool = True,
) -> Evaluation:
    """Run ``episodes`` episodes of ``policy`` on every task of ``suite`` (or its ``task_ids``); score them.

    See the module docstring; ``batched`` only picks the stepping (the numbers are the same).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int | np.integer) or episodes < 1:
        raise ValueError(f"episodes must be a positive int, got {episodes!r}")
    if not isinstance(policy, Policy):
        raise TypeError(
            f"policy must implement tasks.policy.Policy (reset, act), got {type(policy).__name__}"
        )
    ids = list(suite.task_ids if task_ids is None else [int(t) for t in task_ids])
    if not ids or len(set(ids)) != len(ids):
        raise ValueError(f"task_ids must be distinct and not empty, got {ids}")
    trajs = suite.sampler(seed, batched=batched).rollouts(ids, policy, int(episodes))
    per_task = {}
    for k, task_id in enumerate(ids):
        own = trajs[k * episodes : (k + 1) * episodes]  # task-major order
        per_task[task_id] = TaskScore(
            task_id=task_id,
            label=suite.label(task_id),
            success_rate=float(np.mean([t.succeeded for t in own])),
            mean_return=float(np.mean([t.episode_return for t in own])),
            episodes=int(episodes),
        )
    return Evaluation(
        suite=suite.name,
        split=suite.split,
        episodes=int(episodes),
        seed=int(seed),
        per_task=MappingProxyType(per_task),
        success_rate=float(np.mean([t.succeeded for t in trajs])),
        mean_return=float(np.mean([t.episode_return for t in trajs])),
    )
