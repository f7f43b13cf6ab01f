"""MRPL-DemoGoal: the residual policy meta-trained on what a demonstration reveals, with no
simulator knowledge (our extension; not privileged).

The paper's setup gives a demonstration for every task, the training tasks included ("We use
controllers with accurate goal positions to collect a demonstration for each task"). This method
uses exactly that and nothing else a real robot would lack:

1. Before the first update it records ``demos_per_task`` demonstrations of every training task,
   each from a fresh reset (``tasks.rollout.RolloutSampler.demonstrations``: the controller with
   accurate goals, as the suite's own demonstrations; only the trajectories come back, never the
   goal it was aimed with), so a demonstration's state noise is independent of the trials', as it
   is at test.
2. The TCRP and its critics are meta-trained with z told: what one of the task's recorded
   demonstrations reveals, its end state in the state frame as HE-DG reads it
   (``tasks.controllers.demonstration_goal``), as the horizontal goal offset in mm (minus its x, y;
   the convention of ``agents.privileged``). Each update (and each posterior-z exploration rollout)
   draws one of the task's recorded demonstrations at random.
3. At adaptation (``mrpl-demogoal``) z is the test demonstration's end state, read the same way;
   every trial is rolled out with it (the TCRP searches for what the demonstration cannot tell),
   its action noise widened by ``adaptation_noise_scale`` (set on the ``train`` tasks).

No true goal, no task parameter and no blur derived from them enters training or test: the agent
is never handed a ``tasks.suites.TaskOracle`` (it is declared not privileged, so the runner
hands it none, ``benchmark.runner.sessions.make_agent``), refuses one if offered, and every path of the
privileged machinery it reuses that would read one raises instead (``_need_oracle``).

Against Oracle-Demo (``agents.privileged``): the same residual SAC, networks, schedule, the same z
at adaptation (the demonstration's end state); only where the training z comes from differs.
Oracle-Demo's recipe (``mrpl-privileged``) is told the task's true goal offset blurred by U(-b, b)
per axis, with b what the oracle says one demonstration cannot reveal (the per-reset noise
half-width). Here z is a recorded demonstration's end, i.e. the hole-position error minus that
demonstration's own state noise (plus the expert's settling error, under 0.3 mm): on ``sim``, with
the noise U(-1, 1) mm per axis at every reset, this has the same spread about the task's goal
offset as the privileged blur, but is measured, not told; on ``sim-tasknoise`` it is the goal
offset up to the settling error where the privileged recipe is told it exactly. Two differences
remain: each task has a finite pool of ``demos_per_task`` values of z rather than a fresh blur per
update, and the blur is whatever the demonstrations' noise is, known to no one.

The TEN is trained as in ``agents.privileged`` (contexts of a recorded demonstration followed by
the agent's own transitions, shifted with their target by ``encoder_shift``), but its target is
what the task's demonstrations reveal: the mean of its recorded demonstrations' end estimates, not
the true offset. Only ``mrpl-demogoal-ten`` reads it at adaptation (z the TEN's posterior mean of
the demonstration, then of the trials too): it tells whether learning the extractor costs anything
against reading it. Both methods share the recipe ``mrpl-demogoal``.

==========================  ===============  =============================  =======================
name                        recipe           z in training                  z at adaptation
==========================  ===============  =============================  =======================
``mrpl-demogoal``           mrpl-demogoal    a recorded demo's end state    the demo's end state
``mrpl-demogoal-ten``       mrpl-demogoal    a recorded demo's end state    TEN posterior mean of
                                                                            demo + trials
==========================  ===============  =============================  =======================
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from agents import checkpoint
from agents.interface import Sampler
from agents.mrpl import MRPLAgent, transition_rows
from agents.mrpl_config import DemoGoalConfig
from agents.privileged import LATENT_UNIT, PrivilegedAgent, shift_rows
from agents.variants import DemoGoalVariant
from tasks.controllers import demonstration_goal
from tasks.trajectory import Trajectory


class NotPrivilegedError(RuntimeError):
    """Something asked mrpl-demogoal for task knowledge that only a task oracle has."""


def revealed_latent(demonstration: Trajectory) -> np.ndarray:
    """What a demonstration reveals as z (mm, (2,)): minus the x, y of the state it ended in
    (``demonstration_goal``), the goal offset up to the demonstration's own reset noise."""
    return -demonstration_goal(demonstration)[:2] * LATENT_UNIT


class DemoGoalAgent(PrivilegedAgent):
    """The residual SAC of ``agents.privileged`` with z read from recorded demonstrations of the
    training tasks instead of told by an oracle; see the module docstring."""

    variant_type = DemoGoalVariant

    def __init__(
        self,
        config: DemoGoalConfig | None = None,
        *,
        variant: DemoGoalVariant,
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(config or DemoGoalConfig(), variant=variant, seed=seed, device=device)
        self._demo_latents: dict[int, np.ndarray] = {}
        """Per training task, (K, 2) float64: what each recorded demonstration reveals (mm)."""

    # --- no oracle, ever ---------------------------------------------------------------------------

    def attach_oracle(self, oracle: Any) -> None:
        raise NotPrivilegedError(
            f"method '{self.name}' is not privileged and takes no task oracle (z comes from demonstrations)"
        )

    def _need_oracle(self):
        raise NotPrivilegedError(
            f"method '{self.name}' reads z from demonstrations; nothing of it may ask a task oracle"
        )

    def adaptation_noise_scale(self) -> float:
        return float(self.config.adaptation_noise_scale)

    # --- z from the recorded demonstrations ---------------------------------------------------------

    def _blurred_latents(self, task_ids: list[int]) -> torch.Tensor:
        """The z the policy and critics are told in training (T, 2): for each task, what one of its
        recorded demonstrations (drawn at random) reveals."""
        rows = []
        for t in task_ids:
            pool = self._demo_latents[int(t)]
            rows.append(pool[int(self._rng.integers(len(pool)))])
        return torch.as_tensor(np.array(rows), dtype=torch.float32)

    def _task_targets(self, task_ids: list[int]) -> torch.Tensor:
        """The TEN's target per task (T, 2): the mean of what its recorded demonstrations reveal."""
        return torch.as_tensor(
            np.array([self._demo_latents[int(t)].mean(0) for t in task_ids]), dtype=torch.float32
        )

    def _shifted(
        self, batch_tasks: list[int], rows: np.ndarray, mask: np.ndarray
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """As ``PrivilegedAgent._shifted``, with the demonstrations' target in place of the truth."""
        shift = self._rng.uniform(-1.0, 1.0, size=(len(batch_tasks), 2)) * self.config.encoder_shift
        rows = shift_rows(rows, shift)
        targets = self._task_targets(batch_tasks) - torch.as_tensor(shift * LATENT_UNIT, dtype=torch.float32)
        return torch.from_numpy(rows), torch.from_numpy(mask), targets

    def _initial_collection(self, sampler: Sampler, train_ids: list[int]) -> None:
        MRPLAgent._initial_collection(self, sampler, train_ids)  # prior-z rollouts into both buffers
        record = getattr(sampler, "demonstrations", None)
        if not callable(record):
            raise TypeError(
                f"method '{self.name}' needs a sampler that records demonstrations of its tasks "
                f"(tasks.rollout.RolloutSampler.demonstrations), got {type(sampler).__name__}"
            )
        demos = record(train_ids, self.config.demos_per_task)
        latents: dict[int, list[np.ndarray]] = {}
        for demo in demos:
            self.demo_buffer.add(demo.task_id, transition_rows(demo, residual=True))
            self._demo_lengths.setdefault(demo.task_id, []).append(len(demo))
            latents.setdefault(demo.task_id, []).append(revealed_latent(demo))
        self._demo_latents = {t: np.array(v, dtype=float) for t, v in latents.items()}
        self.env_steps += sum(len(d) for d in demos)

    # --- state ---------------------------------------------------------------------------------------

    CHECKPOINT = (
        *PrivilegedAgent.CHECKPOINT,
        checkpoint.Part("demo_latents", "_demo_latents", checkpoint.ARRAYS_BY_TASK),
    )
    """The privileged recipes' checkpoint and what each recorded demonstration revealed as z."""


__all__ = ["DemoGoalAgent", "DemoGoalConfig", "DemoGoalVariant", "NotPrivilegedError", "revealed_latent"]
