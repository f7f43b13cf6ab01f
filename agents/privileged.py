"""MRPL with a privileged teacher (our extension, not the paper's method), and the oracle brackets.

The paper's MRPL trains its task encoder (TEN) only through the critic loss (eq. 4); on the ``sim``
suite that signal is too weak to carry the hole position, so MRPL never uses the demonstration
(see the README). This module keeps everything of MRPL that works (the residual SAC on pi_H, the
TEN's product-of-Gaussians posterior, Algorithm 2 at adaptation) and replaces the one part that does
not with privileged supervision from the simulator, as rapid motor adaptation does:

1. The TCRP and its critics are trained with z told: the task's true goal offset (the hole-position
   error, minus the fixed state noise on ``sim-tasknoise``; ``tasks.suites.TaskOracle``), in mm,
   blurred by U(-b, b) per axis with b what one demonstration cannot reveal (the per-reset state
   noise: 1 mm on ``sim``, 0 on ``sim-tasknoise``), so the policy learns to act on an estimate as
   good as a demonstration gives, and to search for the rest.
2. The TEN is trained, beside it, to regress the true goal offset from contexts: one controller
   demonstration of the training task (``demos_per_task`` of them are recorded per training task,
   each from a fresh reset) followed by a random number of the agent's own transitions, so that
   trials appended during adaptation do not derail it. Its loss is the Gaussian negative
   log-likelihood of the target under the product posterior; it never sees the critic. Each
   context is shifted with its target (``shift_rows``, ``encoder_shift``): with only 40 training
   offsets the TEN could otherwise fit them instead of reading a new task's demonstration.
   ``context_trials`` > 0 makes the contexts as adaptation makes them instead: the demonstration
   and the first k (uniform 0..context_trials) whole trials of an adaptation-like sequence, rolled
   out each iteration for the sampled tasks with z the TEN's posterior mean of what came before.
   It is off by default: measured on ``sim`` (default profile, seed 0) its success by trial did
   not rise (0.70 at trial 0, 0.68 over trials 3-7) at 1.3 times the training time, because a
   successful trial ends wherever the hole's clearance lets the peg sit (up to 1.8 mm per axis off
   the goal offset), so its end state says less than the demonstration's; ``oracle-trials``, told
   the mean of those end states, falls with the trials too (README).
3. Adaptation is Algorithm 2: demonstration -> TEN -> z -> TCRP, every trial appended to the
   context, with z the posterior's mean rather than a sample (``latent_at_adaptation``).

Meta-training uses what only a simulator knows (task parameters, controller demonstrations of
the training tasks); no human takes part, and at test time the method gets exactly what MRPL
gets: one demonstration. Every method here is declared privileged, and figures and tables
mark it so.

Methods (one class, the variant (``agents.variants.PrivilegedVariant``) fixed by the method; each
is declared in ``agents.catalogue``, privileged, with its recipe and variant):

==========================  ================  ==================  ===================================
name                        recipe            z in training       z at adaptation
==========================  ================  ==================  ===================================
``mrpl-privileged``         mrpl-privileged   blurred truth       TEN posterior of demo + trials
``mrpl-privileged-nodemo``  mrpl-privileged   blurred truth       prior, then TEN posterior of trials
``oracle-demo``             mrpl-privileged   blurred truth       the demonstration's final state
``oracle-trials``           mrpl-privileged   blurred truth       mean of the final states of the
                                                                  demo and each successful trial
``oracle``                  oracle            exact truth         exact truth (a privileged bracket)
==========================  ================  ==================  ===================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from agents import checkpoint
from agents.interface import Adapter, Sampler
from agents.mrpl import MRPLAdapter, MRPLAgent, TCRPPolicy, transition_rows
from agents.mrpl_config import PrivilegedConfig
from agents.mrpl_learner import ToldLatents
from agents.replay import COLUMNS, ROW_DIM, TaskReplay
from agents.variants import PrivilegedVariant
from tasks.controllers import KP_ALIGN, KP_INSERT
from tasks.trajectory import Trajectory

LATENT_UNIT = 1000.0
"""z is the goal offset in millimetres (metres x 1000): order one, like the prior's scale."""


_HORIZONTAL_GAIN = KP_INSERT[:2]
"""pi_H's gain in x and y, the same in both of its phases (checked here, once): what ``shift_rows``
needs to re-split u' at shifted states."""
if not np.array_equal(KP_ALIGN[:2], _HORIZONTAL_GAIN):
    raise ImportError("shift_rows assumes pi_H's horizontal gain does not depend on the step")


def shift_rows(rows: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Rows (..., ROW_DIM) of a task seen as if its hole lay ``shift`` (..., 2) m further in x, y.

    Contact, reward (a distance to the hole), success and the state noise (an additive constant)
    are all unchanged when the peg's states and the hole move together, and the executed
    displacement u' = u + pi_H(s) stays the same, so only the states and the split of u' into
    pi_H's part and the residual move. pi_H's horizontal gain is the same in both of its phases.
    The goal offset of the shifted task is the original minus ``shift``."""
    gain = _HORIZONTAL_GAIN
    out = rows.copy()
    move = np.asarray(shift, dtype=rows.dtype)[..., None, :]
    for column in ("obs", "next_obs"):
        out[..., COLUMNS[column].start : COLUMNS[column].start + 2] += move
    base = COLUMNS["base"].start
    action = COLUMNS["action"].start
    out[..., base : base + 2] -= gain * move  # pi_H(s + shift) = pi_H(s) - gain * shift
    out[..., action : action + 2] += gain * move  # u = u' - pi_H(s) with u' unchanged
    return out


@dataclass(frozen=True)
class TrialSequence:
    """One adaptation-like sequence of a training task: which recorded demonstration it started from,
    and the rows of its trials in order (each a whole episode)."""

    demo: int
    trials: list[np.ndarray]


_LENGTHS_BY_TASK = checkpoint.Kind(
    lambda value: {int(t): list(v) for t, v in value.items()},
    lambda current, stored: {int(t): [int(n) for n in v] for t, v in stored.items()},
)
"""The lengths of each task's recorded demonstrations."""
_SEQUENCES_BY_TASK = checkpoint.Kind(
    lambda value: {
        int(t): [{"demo": s.demo, "trials": [torch.from_numpy(r.copy()) for r in s.trials]} for s in v]
        for t, v in value.items()
    },
    lambda current, stored: {
        int(t): [TrialSequence(int(s["demo"]), [r.numpy().copy() for r in s["trials"]]) for s in v]
        for t, v in stored.items()
    },
)
"""Each task's kept trial sequences (``TrialSequence``), their rows as tensors."""


class OracleMissingError(RuntimeError):
    """A privileged agent was asked for task knowledge before ``attach_oracle``."""


def end_estimate(trajectory: Trajectory) -> torch.Tensor:
    """The goal offset (mm) that an episode ending inserted reveals: minus its final state, in x, y
    (up to that episode's own reset noise on ``sim``)."""
    return torch.tensor(-trajectory.next_obs[-1][:2] * LATENT_UNIT, dtype=torch.float32)


class PrivilegedAdapter(MRPLAdapter):
    """Algorithm 2 with the TEN (``encoder``), or z told outright (``truth``, ``demo-estimate``,
    ``trials-estimate``)."""

    def __init__(self, agent: PrivilegedAgent, task_id: int, demonstration: Trajectory | None) -> None:
        super().__init__(agent, task_id, demonstration)
        self._told: torch.Tensor | None = None
        self._ends: list[torch.Tensor] = []
        self._mode = agent.privileged_variant.adaptation
        if self._mode == "truth":
            self._told = agent.true_latents([task_id])[0]
        elif self._mode in ("demo-estimate", "trials-estimate"):
            # What the demonstration reveals: the state in which it ended is (minus) the goal offset.
            self._ends.append(end_estimate(demonstration))
            self._told = self._ends[0]

    def observe(self, trial: Trajectory) -> None:
        super().observe(trial)
        if self._mode == "trials-estimate" and trial.succeeded:
            # A successful trial ended in the hole too: the mean of the end states so far averages
            # the per-reset noise of the demonstration and of these trials.
            self._ends.append(end_estimate(trial))
            self._told = torch.stack(self._ends).mean(0)

    def latent(self) -> torch.Tensor:
        if self._told is not None:
            return self._told.clone()
        agent = self._agent
        if agent.config.latent_at_adaptation == "sample":
            return super().latent()
        return self.posterior_mean()


class PrivilegedAgent(MRPLAgent):
    """The residual SAC trained with z told by a ``tasks.suites.TaskOracle``; see the module docstring.

    Privileged: the runner hands it an oracle (``attach_oracle``) over the training and test tasks,
    its only source of privileged knowledge (the told z and the expert's demonstrations in
    training); without one, training and the ``truth`` adaptation fail with a one-line error.
    """

    variant_type = PrivilegedVariant

    def __init__(
        self,
        config: PrivilegedConfig | None = None,
        *,
        variant: PrivilegedVariant,
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(config or PrivilegedConfig(), seed=seed, device=device, variant=variant)
        self.privileged_variant: PrivilegedVariant = self.variant
        self.demo_buffer = TaskReplay(self.config.replay_capacity)
        self._demo_lengths: dict[int, list[int]] = {}
        self._trial_sequences: dict[int, list[TrialSequence]] = {}
        self._oracle = None

    # --- privileged knowledge ----------------------------------------------------------------------

    def attach_oracle(self, oracle: Any) -> None:
        """Give the agent the simulator's task knowledge (a ``tasks.suites.TaskOracle``)."""
        self._oracle = oracle

    def _need_oracle(self):
        if self._oracle is None:
            raise OracleMissingError(
                f"method '{self.name}' is privileged and needs a task oracle "
                f"(attach_oracle), which this caller did not provide"
            )
        return self._oracle

    def true_latents(self, task_ids: list[int]) -> torch.Tensor:
        """The exact told z of each task (mm), (T, 2)."""
        oracle = self._need_oracle()
        return torch.tensor(
            np.array([oracle.goal_offset(t) for t in task_ids]) * LATENT_UNIT, dtype=torch.float32
        )

    def _blurred_latents(self, task_ids: list[int]) -> torch.Tensor:
        """The z the policy and critics are told in training: the truth plus U(-b, b) per axis."""
        truth = self.true_latents(task_ids)
        if not self.privileged_variant.blurred:
            return truth
        oracle = self._need_oracle()
        widths = np.array(
            [
                self.config.blur if self.config.blur is not None else oracle.reset_uncertainty(t)
                for t in task_ids
            ],
            dtype=float,
        )
        blur = self._rng.uniform(-1.0, 1.0, size=(len(task_ids), 2)) * widths[:, None] * LATENT_UNIT
        return truth + torch.as_tensor(blur, dtype=torch.float32)

    # --- Algorithm 1 with z told ---------------------------------------------------------------------

    def _posterior_latents(self, task_ids) -> dict[int, torch.Tensor]:
        ids = [int(t) for t in task_ids]
        return dict(zip(ids, self._blurred_latents(ids), strict=True))

    def _initial_collection(self, sampler: Sampler, train_ids: list[int]) -> None:
        super()._initial_collection(sampler, train_ids)
        # the expert's episodes aim at each episode's true goal: only the oracle can roll them out
        demos = self._need_oracle().expert_rollouts(sampler, train_ids, self.config.demos_per_task)
        for demo in demos:
            self.demo_buffer.add(demo.task_id, transition_rows(demo, residual=True))
            self._demo_lengths.setdefault(demo.task_id, []).append(len(demo))
        self.env_steps += sum(len(d) for d in demos)

    def _demo_rows(self, task: int, k: int) -> np.ndarray:
        """The rows of recorded demonstration ``k`` of a training task."""
        lengths = self._demo_lengths[task]
        start = sum(lengths[:k])
        return self.demo_buffer.rows(task)[start : start + lengths[k]]

    def _posterior_mean(self, rows: np.ndarray) -> torch.Tensor:
        """The TEN's posterior mean (mm) of one context of stored rows (metres), on the CPU."""
        context = self.scales.context(torch.from_numpy(np.ascontiguousarray(rows)).to(self.device))
        with torch.no_grad():
            mu, _ = self.learner.posterior(context)
        return mu.cpu().float()

    def _extra_collection(self, sampler: Sampler, sampled: list[int]) -> None:
        """One adaptation-like sequence per sampled task, all tasks stepped together: a recorded
        demonstration, then ``context_trials`` trials, each with z the TEN's posterior mean of the
        demonstration and the trials before it (Algorithm 2). The trials go into B_rl too."""
        cfg = self.config
        if cfg.context_trials == 0:
            return
        demos = {t: int(self._rng.integers(len(self._demo_lengths[t]))) for t in sampled}
        contexts = {t: [self._demo_rows(t, demos[t])] for t in sampled}
        trials: dict[int, list[np.ndarray]] = {t: [] for t in sampled}
        for _ in range(cfg.context_trials):
            latents = {t: self._posterior_mean(np.concatenate(contexts[t])) for t in sampled}
            policy = TCRPPolicy(self, latents, self._generator, deterministic=cfg.deterministic_adaptation)
            episodes = sampler.rollouts(sampled, policy, 1)
            bases = policy.row_bases(episodes)
            self._store(episodes, to_context=False, bases=bases)
            for i, episode in enumerate(episodes):
                base = None if bases is None else bases[i]
                rows = transition_rows(episode, residual=True, base=base).astype(np.float32)
                contexts[episode.task_id].append(rows)
                trials[episode.task_id].append(rows)
        for t in sampled:
            kept = self._trial_sequences.setdefault(t, [])
            kept.append(TrialSequence(demos[t], trials[t]))
            del kept[: -cfg.trial_sequences_kept]

    def _context_of(self, task: int) -> np.ndarray:
        """A TEN training context of a task as adaptation builds it: the demonstration of one of its
        kept sequences, then the first k (uniform 0..context_trials) of that sequence's trials; the
        demonstration alone (any recorded one) before the task has a sequence."""
        kept = self._trial_sequences.get(task)
        if not kept:
            return self._demo_rows(task, int(self._rng.integers(len(self._demo_lengths[task]))))
        sequence = kept[int(self._rng.integers(len(kept)))]
        k = int(self._rng.integers(self.config.context_trials + 1))
        return np.concatenate([self._demo_rows(task, sequence.demo), *sequence.trials[:k]])

    def _encoder_context(self, batch_tasks: list[int]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Per task one context (``_context_of``, or with ``context_trials`` = 0 a recorded demonstration
        and 0..own_context_rows of its own B_c rows), padded, all shifted by U(-encoder_shift,
        encoder_shift) per axis; returns (rows, mask, target z)."""
        cfg = self.config
        if cfg.context_trials > 0:
            contexts = [self._context_of(t) for t in batch_tasks]
            width = max(len(c) for c in contexts)
            rows = np.zeros((len(batch_tasks), width, ROW_DIM), dtype=np.float32)
            mask = np.zeros((len(batch_tasks), width), dtype=np.float32)
            for i, context in enumerate(contexts):
                rows[i, : len(context)] = context
                mask[i, : len(context)] = 1.0
            return self._shifted(batch_tasks, rows, mask)
        horizon = max(max(lengths) for lengths in self._demo_lengths.values())
        width = horizon + cfg.own_context_rows
        rows = np.zeros((len(batch_tasks), width, ROW_DIM), dtype=np.float32)
        mask = np.zeros((len(batch_tasks), width), dtype=np.float32)
        own = self.context_buffer.sample(batch_tasks, max(1, cfg.own_context_rows), self._rng)
        for i, task in enumerate(batch_tasks):
            demo = self._demo_rows(task, int(self._rng.integers(len(self._demo_lengths[task]))))
            rows[i, : len(demo)] = demo
            mask[i, : len(demo)] = 1.0
            n_own = int(self._rng.integers(cfg.own_context_rows + 1))
            rows[i, len(demo) : len(demo) + n_own] = own[i, :n_own]
            mask[i, len(demo) : len(demo) + n_own] = 1.0
        return self._shifted(batch_tasks, rows, mask)

    def _shifted(
        self, batch_tasks: list[int], rows: np.ndarray, mask: np.ndarray
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The contexts seen with each task's hole moved by U(-encoder_shift, encoder_shift) per axis,
        and the targets moved with them (``shift_rows``)."""
        cfg = self.config
        shift = self._rng.uniform(-1.0, 1.0, size=(len(batch_tasks), 2)) * cfg.encoder_shift
        rows = shift_rows(rows, shift)
        targets = self.true_latents(batch_tasks) - torch.as_tensor(shift * LATENT_UNIT, dtype=torch.float32)
        return torch.from_numpy(rows), torch.from_numpy(mask), targets

    def _update(self, batch_tasks: list[int]) -> dict[str, torch.Tensor]:
        cfg = self.config
        rl = torch.from_numpy(self.rl_buffer.sample(batch_tasks, cfg.batch_size, self._rng))
        context, mask, targets = self._encoder_context(batch_tasks)
        told = ToldLatents(
            latents=self._blurred_latents(batch_tasks).to(self.device),
            targets=targets.to(self.device),
            mask=mask.to(self.device),
        )
        return self.learner.update(rl.to(self.device), context.to(self.device), self._generator, told)

    # --- Algorithm 2 ---------------------------------------------------------------------------------

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        return PrivilegedAdapter(self, task_id, demonstration if self.uses_demonstration else None)

    # --- state ---------------------------------------------------------------------------------------

    CHECKPOINT = (
        *MRPLAgent.CHECKPOINT,
        checkpoint.Part("demo_buffer", "demo_buffer", checkpoint.STATEFUL),
        checkpoint.Part("demo_lengths", "_demo_lengths", _LENGTHS_BY_TASK),
        checkpoint.Part("trial_sequences", "_trial_sequences", _SEQUENCES_BY_TASK, missing={}),
    )
    """MRPL's checkpoint, the recorded demonstrations and the kept trial sequences."""


__all__ = [
    "LATENT_UNIT",
    "PrivilegedAdapter",
    "PrivilegedAgent",
    "PrivilegedConfig",
    "PrivilegedVariant",
    "shift_rows",
]
