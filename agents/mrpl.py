"""MRPL (Algorithms 1 and 2 of the paper) and, through three flags, its ablations and PEARL.

One implementation serves seven methods; each is declared in ``agents.catalogue`` with its variant
(``MRPLVariant``, in ``agents.variants``: residual, adaptation protocol, aim) beside its recipe and
its use of the demonstration:

============================  ========  ==================  ==========  ============
name                          residual  uses_demonstration  protocol    recipe
============================  ========  ==================  ==========  ============
``mrpl``                      yes       yes                 mrpl        mrpl
``mrpl-nodemo``               yes       no                  mrpl        mrpl
``mrpl-noresi``               no        yes                 mrpl        mrpl-noresi
``mrpl-noresi-nodemo``        no        no                  mrpl        mrpl-noresi
``pearl``                     no        no                  pearl       mrpl-noresi
``mrpl-demo-aim``             yes       yes (and pi_H aim)  mrpl        mrpl
``mrpl-authorsac``            yes       yes                 mrpl        mrpl-authorsac
============================  ========  ==================  ==========  ============

``mrpl-demo-aim`` is the authors' evaluation path of MRPL: in code4MRPL ``rlkit/envs/peg_in_hole.py``
the flag ``useDemo`` ("set true when evaluate C2 and MRPL") makes pi_H aim at the goal the
demonstration gives, and the policy's action is added to that. Here pi_H aims where HE-DG aims (the
demonstration's last ``next_obs``) during adaptation, the residual of the same trained ``mrpl``
model is added, and z still comes from the TEN on the demonstration and then the trials. The
context rows keep the convention the TEN was trained on (u = u' - pi_H(s, t) with pi_H on the
assumed goal), so the demonstration and the trials reach it exactly as for ``mrpl``; the authors'
code stores the policy's own output instead, which differs from it by pi_H's change of aim.

Training (Algorithm 1) depends only on ``residual``, so methods of one recipe share one trained
model and load each other's ``state_dict`` (``MRPLAgent`` refuses a variant whose recipe's other
methods differ in it). The flags are not config fields because changing them changes *which* method
runs, not how it is tuned; the config holds the hyper-parameters shared by all seven
(``mrpl-authorsac``'s config holds three of them at the authors' values: ``AuthorsSACConfig``).

TCRP (eq. 2) and the replay rows of its rollouts (u = u' - pi_H(s, t) if residual): ``agents.tcrp_policy``.

Adaptation (Algorithm 2, protocol ``mrpl``): the demonstration's actions are preprocessed
(u <- u' - pi_H(s, t) for residual agents), the context starts as the demonstration (or empty
without one), and every trial samples z from the posterior of all the context so far, rolls out
and appends its transitions. Protocol ``pearl`` (PEARL's evaluation): z from the prior for the
first ``num_exploration_trials`` trials, then from the posterior of the trials so far.

Choices the paper leaves open, and deviations (each a config field, defaults = the paper/PEARL):

- Critic at the executed residual (``clip_aware_critic``): the buffers hold u = u' - pi_H with u'
  the clipped, executed action, so the critics are queried at clip(pi_H + u) - pi_H for fresh
  policy samples too; otherwise they would be asked about actions they never saw whenever pi_H
  alone saturates the +-2 mm range (most of the descent, where pi_H's z step is -5 mm).
- Actions during adaptation are sampled from pi_phi (``deterministic_adaptation=False``), as
  Algorithm 2's line 9 reads, from a generator seeded by (agent seed, task).
- The entropy temperature is 1 (PEARL) unless ``target_entropy`` is set; the tuned settings of the
  learning check (``tests/agents/learning_check.py``) set it, with reward scale 300 and gamma 0.9,
  because the paper's values let the soft value prefer never finishing an episode.

Latent size: 5 (``latent_size``). The paper's text says the TEN ends in FC_10 and that TCRP takes a 13-D
input, which reads as a 10-D z; but FC_10 is exactly a mean and a variance of a 5-D z, the authors' released
configuration uses 5, and with 5 the networks here have 822k parameters, the 821k measured for the authors'
released code on a 2-core machine, up to their 7-D context. So 5 it is; 10 is one override away.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

import numpy as np
import torch

from agents import checkpoint
from agents.interface import Adapter, Agent, Sampler
from agents.mrpl_config import AuthorsSACConfig, MRPLConfig
from agents.mrpl_learner import LOSS_NAMES, MRPLLearner, NonFiniteLossError, Scales
from agents.precision import resolve_amp
from agents.replay import TaskReplay
from agents.tcrp_policy import TCRPPolicy, base_actions, transition_rows
from agents.variants import AdaptationProtocol, MRPLVariant
from tasks.controllers import ACTION_LIMIT, demonstration_goal
from tasks.policy import Policy
from tasks.trajectory import Trajectory


def _seed_generator(*entropy: int) -> torch.Generator:
    seed = int(
        np.random.SeedSequence(list(entropy)).generate_state(2, np.uint32).astype(np.uint64)
        @ np.array([1, 2**32], dtype=np.uint64)
    )
    return torch.Generator().manual_seed(seed)


_TRAIN_STREAM, _INIT_STREAM, _ADAPT_STREAM, _ADAPT_ACTION_STREAM = 1, 2, 3, 4


class MRPLAdapter(Adapter):
    """Algorithm 2 (protocol ``mrpl``) or PEARL's evaluation (protocol ``pearl``) on one task."""

    def __init__(self, agent: MRPLAgent, task_id: int, demonstration: Trajectory | None) -> None:
        self._agent = agent
        self._task_id = int(task_id)
        # Two streams, so that the z of trial n does not depend on how many actions came before.
        self._generator = _seed_generator(agent.seed, _ADAPT_STREAM, self._task_id)
        self._action_generator = _seed_generator(agent.seed, _ADAPT_ACTION_STREAM, self._task_id)
        self._context: list[torch.Tensor] = []
        self._trials = 0
        self.aim: np.ndarray | None = None
        """Where pi_H aims during this session (None: the assumed goal, the origin)."""
        if agent.uses_demonstration:
            if demonstration is None:
                raise ValueError(f"method '{agent.name}' adapts from a demonstration, but none was given")
            self._append(demonstration)
            if agent.variant.aim_at_demonstration:
                self.aim = demonstration_goal(demonstration)

    def _append(self, trajectory: Trajectory) -> None:
        rows = torch.as_tensor(transition_rows(trajectory, self._agent.variant.residual), dtype=torch.float32)
        self._context.append(self._agent.scales.context(rows))

    def context(self) -> torch.Tensor:
        """All context so far, normalised (N, 10): the (preprocessed) demonstration, then the trials."""
        return torch.cat(self._context) if self._context else torch.zeros(0, 10)

    def latent(self) -> torch.Tensor:
        """A fresh z for the next trial (prior or posterior, as the protocol says)."""
        agent = self._agent
        eps = torch.randn(agent.config.latent_size, generator=self._generator)
        use_prior = not self._context or (
            agent.variant.protocol == "pearl" and self._trials < agent.config.num_exploration_trials
        )
        if use_prior:
            return eps
        with torch.no_grad():
            mu, var = agent.learner.posterior(self.context().to(agent.device))
        return (mu.cpu() + var.sqrt().cpu() * eps).float()

    def posterior_mean(self) -> torch.Tensor:
        """The mean of q(z | all context so far), or the prior's mean (0) while the context is empty:
        the other reading of z at adaptation (``tools.latent_readings`` compares the two)."""
        agent = self._agent
        if not self._context:
            return torch.zeros(agent.config.latent_size)
        with torch.no_grad():
            mu, _ = agent.learner.posterior(self.context().to(agent.device))
        return mu.cpu().float()

    def policy(self) -> Policy:
        return self.policy_for(self.latent())

    def policy_for(self, z: torch.Tensor) -> Policy:
        """The next trial's policy with the latent ``z`` (``policy`` passes the protocol's draw)."""
        return TCRPPolicy(
            self._agent,
            {self._task_id: z},
            self._action_generator,
            deterministic=self._agent.config.deterministic_adaptation,
            aim=self.aim,
            noise_scale=self._agent.adaptation_noise_scale(),
        )

    def observe(self, trial: Trajectory) -> None:
        if trial.task_id != self._task_id:
            raise ValueError(f"adapter of task {self._task_id} got a trial of task {trial.task_id}")
        self._append(trial)
        self._trials += 1


class MRPLAgent(Agent):
    """MRPL-family agent: Algorithm 1 in ``train_iteration``, Algorithm 2 in ``adapter``.

    ``variant`` is the method's variant object: ``agents.make`` hands it the one its method declares
    (``agents.catalogue``) and then sets the method's name, recipe and flags on the agent, so build
    agents with ``agents.make``; the class never looks itself up by name.
    """

    variant_type: type = MRPLVariant
    """The kind of ``variant`` this class takes."""

    def __init__(
        self,
        config: MRPLConfig | None = None,
        *,
        variant: MRPLVariant,
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        if type(variant) is not self.variant_type:
            raise TypeError(
                f"{type(self).__name__} takes a {self.variant_type.__name__} variant, got {variant!r}"
            )
        self.variant = variant
        self.config = config or MRPLConfig()
        self.seed = int(seed)
        self.device = torch.device(device)
        cfg = self.config
        self.scales = Scales(position=cfg.obs_scale, action_limit=ACTION_LIMIT, reward_scale=cfg.reward_scale)
        self.learner = MRPLLearner(
            latent_size=cfg.latent_size,
            policy_hidden=tuple(cfg.policy_hidden),
            critic_hidden=tuple(cfg.critic_hidden),
            encoder_hidden=tuple(cfg.encoder_hidden),
            lr=cfg.lr,
            gamma=cfg.gamma,
            tau=cfg.tau,
            kl_weight=cfg.kl_weight,
            policy_mean_reg=cfg.policy_mean_reg,
            policy_std_reg=cfg.policy_std_reg,
            clip_aware_critic=cfg.clip_aware_critic,
            amp_bf16=resolve_amp(cfg.amp_bf16, str(self.device)),
            target_entropy=cfg.target_entropy,
            scales=self.scales,
            generator=_seed_generator(self.seed, _INIT_STREAM),
            device=self.device,
        )
        self._rng = np.random.default_rng(np.random.SeedSequence([self.seed, _TRAIN_STREAM]))
        self._generator = _seed_generator(self.seed, _TRAIN_STREAM)
        self.rl_buffer = TaskReplay(cfg.replay_capacity)
        self.context_buffer = TaskReplay(cfg.replay_capacity)
        self.iteration = 0
        self.updates = 0
        self.env_steps = 0
        self._initialized = False
        self._episodes: list[tuple[bool, float]] = []

    # --- Algorithm 1 -----------------------------------------------------------------------------

    def _posterior_latents(self, task_ids: Sequence[int]) -> dict[int, torch.Tensor]:
        """z ~ q(z | c) per task, c a fresh ``context_batch_size`` sample of its B_c (prior if empty)."""
        eps = torch.randn(len(task_ids), self.config.latent_size, generator=self._generator)
        latents = {t: eps[i] for i, t in enumerate(task_ids)}
        with_context = [t for t in task_ids if self.context_buffer.size(t) > 0]
        if with_context:
            rows = self.context_buffer.sample(with_context, self.config.context_batch_size, self._rng)
            with torch.no_grad():
                mu, var = self.learner.posterior(self.scales.context(torch.from_numpy(rows).to(self.device)))
            for t, mu_t, var_t in zip(with_context, mu.cpu(), var.cpu(), strict=True):
                latents[t] = mu_t + var_t.sqrt() * latents[t]
        return latents

    def base_policy(self, z: torch.Tensor) -> Policy | None:
        """The controller a residual acts on for a batch with latents ``z`` (N, latent): None, pi_H
        (``TCRPPolicy``); ``agents.spiral_residual`` puts its spiral search here."""
        return None

    def _store(
        self, trajectories: list[Trajectory], to_context: bool, bases: list[np.ndarray] | None = None
    ) -> dict[int, int]:
        steps: dict[int, int] = {}
        for i, traj in enumerate(trajectories):
            base = None if bases is None else bases[i]
            rows = transition_rows(traj, self.variant.residual, base)
            self.rl_buffer.add(traj.task_id, rows)
            if to_context:
                self.context_buffer.add(traj.task_id, rows)
            steps[traj.task_id] = steps.get(traj.task_id, 0) + len(traj)
            self._episodes.append((traj.succeeded, traj.episode_return))
        self.env_steps += sum(steps.values())
        return steps

    def _collect(
        self, sampler: Sampler, task_ids: Sequence[int], num_steps: int, posterior: bool, to_context: bool
    ) -> None:
        """At least ``num_steps`` env steps per task (whole episodes), all tasks stepped together.

        Prior z: a fresh prior draw per episode, as many episodes at once as the budget needs.
        Posterior z: one episode per task per round, z re-inferred from a new B_c sample each round.
        """
        if num_steps <= 0:
            return
        collected = dict.fromkeys(task_ids, 0)
        while True:
            pending = [t for t in task_ids if collected[t] < num_steps]
            if not pending:
                return
            if posterior:
                latents = self._posterior_latents(pending)
                policy = TCRPPolicy(self, latents, self._generator, deterministic=False)
                episodes = 1
            else:
                policy = TCRPPolicy(self, None, self._generator, deterministic=False)
                episodes = math.ceil(max(num_steps - collected[t] for t in pending) / self.config.horizon)
            trajectories = sampler.rollouts(pending, policy, episodes)
            for t, n in self._store(trajectories, to_context, policy.row_bases(trajectories)).items():
                collected[t] += n

    def _initial_collection(self, sampler: Sampler, train_ids: list[int]) -> None:
        """Algorithm 1's first data: prior-z rollouts of every training task into both buffers."""
        self._collect(sampler, train_ids, self.config.num_initial_steps, posterior=False, to_context=True)

    def _extra_collection(self, sampler: Sampler, sampled: list[int]) -> None:
        """A subclass's own rollouts of the iteration's sampled tasks, after Algorithm 1's (none here)."""

    def _update(self, batch_tasks: list[int]) -> dict[str, torch.Tensor]:
        """One gradient step on a meta-batch of tasks: B_rl and B_c samples into the learner."""
        cfg = self.config
        rl = torch.from_numpy(self.rl_buffer.sample(batch_tasks, cfg.batch_size, self._rng))
        ctx = torch.from_numpy(self.context_buffer.sample(batch_tasks, cfg.context_batch_size, self._rng))
        return self.learner.update(rl.to(self.device), ctx.to(self.device), self._generator)

    def train_iteration(self, sampler: Sampler) -> dict[str, float]:
        cfg = self.config
        train_ids = [int(t) for t in sampler.task_ids]
        steps_before = self.env_steps
        self._episodes: list[tuple[bool, float]] = []
        if not self._initialized:
            self._initial_collection(sampler, train_ids)
            self._initialized = True
        k = min(cfg.num_tasks_sample, len(train_ids))
        sampled = [train_ids[i] for i in self._rng.choice(len(train_ids), size=k, replace=False)]
        for t in sampled:
            self.context_buffer.clear(t)
        self._collect(sampler, sampled, cfg.num_steps_prior, posterior=False, to_context=True)
        self._collect(sampler, sampled, cfg.num_steps_posterior, posterior=True, to_context=True)
        self._collect(sampler, sampled, cfg.num_extra_rl_steps_posterior, posterior=True, to_context=False)
        self._extra_collection(sampler, sampled)

        ready = [t for t in train_ids if self.rl_buffer.size(t) > 0 and self.context_buffer.size(t) > 0]
        totals: dict[str, torch.Tensor] = {}
        for _ in range(cfg.num_train_steps_per_itr):
            if not ready:
                break
            batch_tasks = [ready[i] for i in self._rng.integers(0, len(ready), size=cfg.meta_batch)]
            try:
                out = self._update(batch_tasks)
            except NonFiniteLossError as err:
                raise NonFiniteLossError(
                    f"MRPL training iteration {self.iteration} (update {self.updates}): non-finite loss {err}"
                ) from None
            self.updates += 1
            for key, value in out.items():
                totals[key] = totals[key] + value if key in totals else value
        n = max(1, cfg.num_train_steps_per_itr) if totals else 1
        stats = {key: float(value) / n for key, value in totals.items()}
        stats["env_steps"] = float(self.env_steps - steps_before)
        if self._episodes:  # how the exploration rollouts of this iteration went
            stats["rollout_success"] = float(np.mean([e[0] for e in self._episodes]))
            stats["rollout_return"] = float(np.mean([e[1] for e in self._episodes]))
        stats["updates"] = float(self.updates)
        self.iteration += 1
        return stats

    # --- Algorithm 2 -----------------------------------------------------------------------------

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        return MRPLAdapter(self, task_id, demonstration if self.uses_demonstration else None)

    def adaptation_noise_scale(self) -> float:
        """The multiplier of the adaptation trials' action noise (``TCRPPolicy``): 1, the trained
        pi_phi as Algorithm 2 samples it; ``agents.demogoal`` makes it a setting of its own."""
        return 1.0

    # --- state -----------------------------------------------------------------------------------

    CHECKPOINT: tuple[checkpoint.Part, ...] = (
        checkpoint.Part("learner", "learner", checkpoint.STATEFUL),
        checkpoint.Part("rl_buffer", "rl_buffer", checkpoint.STATEFUL),
        checkpoint.Part("context_buffer", "context_buffer", checkpoint.STATEFUL),
        checkpoint.Part("rng", "_rng", checkpoint.NUMPY_GENERATOR),
        checkpoint.Part("generator", "_generator", checkpoint.TORCH_GENERATOR),
        checkpoint.Part("iteration", "iteration", checkpoint.INT),
        checkpoint.Part("updates", "updates", checkpoint.INT),
        checkpoint.Part("env_steps", "env_steps", checkpoint.INT),
        checkpoint.Part("initialized", "_initialized", checkpoint.BOOL),
    )
    """What the agent's checkpoint holds (``agents.checkpoint``), after its recipe and config; a
    subclass extends it with its own parts."""

    def state_dict(self) -> dict[str, Any]:
        return {
            "recipe": self.recipe,
            "config": asdict(self.config),
            **checkpoint.save(self, self.CHECKPOINT),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state.get("recipe") != self.recipe:
            raise ValueError(
                f"cannot load a '{state.get('recipe')}' model into '{self.name}' (recipe '{self.recipe}')"
            )
        net_fields = ("latent_size", "policy_hidden", "critic_hidden", "encoder_hidden")
        mine = asdict(self.config)
        theirs = state["config"]
        diff = [f for f in net_fields if tuple(np.atleast_1d(mine[f])) != tuple(np.atleast_1d(theirs[f]))]
        if diff:
            raise ValueError(
                f"cannot load into '{self.name}': network shape fields differ: {', '.join(diff)}"
            )
        checkpoint.load(self, self.CHECKPOINT, state)


__all__ = [
    "LOSS_NAMES",
    "AdaptationProtocol",
    "AuthorsSACConfig",
    "MRPLAdapter",
    "MRPLAgent",
    "MRPLConfig",
    "MRPLVariant",
    "TCRPPolicy",
    "base_actions",
    "transition_rows",
]
