"""MAML for reinforcement learning (Finn et al. 2017), with a TRPO outer loop, as one agent.

Meta-training (one ``train_iteration``):

1. draw a meta-batch of training tasks (without replacement) from the agent's generator;
2. roll out the shared initial policy ``theta`` ``rollouts_per_task`` times on each task;
3. per task, take ``num_inner_steps`` vanilla policy-gradient steps (linear baseline, GAE,
   normalised advantages), sampling fresh rollouts from each intermediate policy;
4. roll out each task's adapted policy ``theta'_i``;
5. update ``theta`` by TRPO on the mean over tasks of the surrogate of ``theta'_i(theta)``
   on the post-update rollouts, with the KL between the adapted policies bounded by
   ``max_kl``. The adaptation is recomputed inside the objective with ``create_graph=True``, so
   the gradient and the KL Hessian go through the inner step (second order).

Adaptation on an unseen task (``adapter``): trial 0 is the meta-learned initial policy; after
every trial the adapter takes one inner step (``fast_lr``) on the trial's trajectory
(``adapt_on="latest"``, on-policy, the default) or on all trials so far, importance-weighted
by the policies that collected them (``adapt_on="all"``). MAML reads no demonstration. Trials
are sampled from the stochastic policy (the step needs on-policy samples). One trial is a
single episode, where meta-training steps on ``rollouts_per_task`` of them: the adaptation protocol
of the paper's comparison (one trial per adaptation step), not MAML's own test protocol.

Choices the paper leaves open, and what this follows: the linear feature baseline, GAE with
the end of an episode (insertion or the 50-step limit) treated as terminal, advantages
standardised per task, and a policy of 3 -> 100 -> 100 -> 3 with a learned log-std, as in the
reference MAML-RL code; actions are censored Gaussians (see :mod:`agents.maml_policy`).

Cost: at the defaults a meta-iteration takes 2 x 20 x 20 = 800 episodes (up to 40,000 env
steps); rollouts dominate its time, the second-order TRPO step is the smaller part.

Modules: policy and units in :mod:`agents.maml_policy`, returns/baseline/GAE in
:mod:`agents.maml_returns`, the losses in :mod:`agents.maml_objective`, TRPO in :mod:`agents.trpo`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch

from agents import checkpoint
from agents.interface import Adapter, Agent, Sampler
from agents.maml_config import MAMLConfig
from agents.maml_objective import inner_step, log_probs, outer_task, outer_terms
from agents.maml_policy import GaussianMLP, Params, SampledGaussianPolicy, detached_params
from agents.maml_returns import BatchSpec, LinearFeatureBaseline, TaskBatch, task_batch
from agents.trpo import TRPOSettings, trpo_step
from tasks.controllers import ACTION_LIMIT, pi_h
from tasks.runtime import DEFAULT_RUNTIME
from tasks.trajectory import Trajectory

_OBS_DIM = 3
_ACTION_DIM = 3
_DTYPES = {"float32": torch.float32, "float64": torch.float64}


def _residual_offset_fn(action_limit: float) -> Callable[[np.ndarray, int], np.ndarray]:
    """The P controller's action in normalised units, for the residual variant."""

    def offset(obs: np.ndarray, step: int) -> np.ndarray:
        return np.asarray(pi_h(obs, step), dtype=np.float64) / action_limit

    return offset


def theta_req(theta: Params) -> Params:
    """Leaf copies of ``theta`` that require grad (the inner step differentiates with respect to them)."""
    return {n: p.detach().clone().requires_grad_(True) for n, p in theta.items()}


def _load_parameters(module: torch.nn.Module, stored: dict[str, torch.Tensor]) -> torch.nn.Module:
    own = dict(module.named_parameters())
    if set(stored) != set(own):
        raise KeyError(f"MAML state_dict parameters {sorted(stored)} do not match {sorted(own)}")
    with torch.no_grad():
        for n, p in own.items():
            if stored[n].shape != p.shape:
                raise ValueError(
                    f"MAML state_dict {n} has shape {tuple(stored[n].shape)}, expected {tuple(p.shape)}"
                )
            p.copy_(stored[n].to(device=p.device, dtype=p.dtype))
    return module


_PARAMETERS = checkpoint.Kind(
    lambda module: {n: p.detach().cpu().clone() for n, p in module.named_parameters()}, _load_parameters
)
"""The policy's parameters by name, checked against the module's names and shapes on loading."""


class MAMLAgent(Agent):
    """MAML-TRPO behind the project's agent interface (see the module docstring)."""

    def __init__(
        self,
        config: MAMLConfig | None = None,
        seed: int = 0,
        device: str = DEFAULT_RUNTIME.device,
    ) -> None:
        self.config = config if config is not None else MAMLConfig()
        self.seed = int(seed)
        self.device = torch.device(device)
        self.dtype = _DTYPES[self.config.dtype]
        self.action_limit = float(ACTION_LIMIT)
        self.generator = torch.Generator()  # on CPU on every device: the same draws everywhere
        self.generator.manual_seed(self.seed)
        cfg = self.config
        self.module = GaussianMLP(
            _OBS_DIM,
            _ACTION_DIM,
            tuple(int(h) for h in cfg.hidden_sizes),
            cfg.activation,
            cfg.init_std,
            self.generator,
            self.dtype,
            self.device,
        )
        offset_fn = _residual_offset_fn(self.action_limit) if cfg.residual else None
        self.spec = BatchSpec(
            obs_scale=cfg.obs_scale,
            action_limit=self.action_limit,
            reward_scale=cfg.reward_scale,
            gamma=cfg.gamma,
            gae_lambda=cfg.gae_lambda,
            normalize_advantages=cfg.normalize_advantages,
            baseline=LinearFeatureBaseline(cfg.baseline_reg),
            dtype=self.dtype,
            device=self.device,
            mean_offset_fn=offset_fn,
        )
        self.trpo = TRPOSettings(
            cfg.max_kl, cfg.cg_iters, cfg.cg_damping, cfg.ls_backtrack_ratio, cfg.ls_max_steps
        )
        self.iteration = 0
        self.env_steps = 0
        self.last_timings: dict[str, float] = {}
        """Wall-clock split of the last iteration (sample_s, update_s); kept out of the diagnostics
        so that logs of equal runs stay byte-identical."""
        self._adapters_made: dict[tuple[int, int], int] = {}

    # -- policies -------------------------------------------------------------------------------

    def params(self) -> Params:
        """The live (leaf) parameters of the initial policy, by name."""
        return dict(self.module.named_parameters())

    def rollout_policy(
        self, params_by_task: dict[int | None, Params], generator: torch.Generator | None = None
    ) -> SampledGaussianPolicy:
        """A rollout policy acting with the given parameter sets (noise from ``generator``)."""
        return SampledGaussianPolicy(
            self.module,
            params_by_task,
            generator if generator is not None else self.generator,
            self.config.obs_scale,
            self.action_limit,
            self.spec.mean_offset_fn,
        )

    def batch(self, trajectories: Sequence[Trajectory]) -> TaskBatch:
        """One task's policy-gradient batch under this agent's units and return settings."""
        return task_batch(trajectories, self.spec)

    # -- meta-training --------------------------------------------------------------------------

    def _meta_batch(self, sampler: Sampler) -> list[int]:
        ids = list(sampler.task_ids)
        if self.config.meta_batch_size > len(ids):
            raise ValueError(
                f"meta_batch_size {self.config.meta_batch_size} exceeds the {len(ids)} training tasks"
            )
        order = torch.randperm(len(ids), generator=self.generator).tolist()
        return [int(ids[i]) for i in order[: self.config.meta_batch_size]]

    def _sample(
        self, sampler: Sampler, tasks: list[int], params_by_task: dict[int | None, Params]
    ) -> list[list[Trajectory]]:
        k = self.config.rollouts_per_task
        trajectories = sampler.rollouts(tasks, self.rollout_policy(params_by_task), k)
        if len(trajectories) != len(tasks) * k:
            raise ValueError(f"sampler returned {len(trajectories)} trajectories, expected {len(tasks) * k}")
        self.env_steps += sum(len(t) for t in trajectories)
        return [trajectories[i * k : (i + 1) * k] for i in range(len(tasks))]

    def _inner_step(
        self,
        tasks: list,
        per_task: list,
        current: dict[int | None, Params],
        theta: Params,
        inner_batches: list[list[TaskBatch]],
    ) -> dict[int | None, Params]:
        """One inner gradient step per task from its current parameters (``theta`` for a task not yet
        adapted) on the trajectories just sampled, each task's batch appended to ``inner_batches``."""
        new_current: dict[int | None, Params] = {}
        for i, (task, trajs) in enumerate(zip(tasks, per_task, strict=True)):
            batch = self.batch(trajs)
            inner_batches[i].append(batch)
            params = current.get(task, theta)
            with torch.enable_grad():
                leaf = {n: p.detach().requires_grad_(True) for n, p in params.items()}
                adapted = inner_step(self.module, leaf, batch, self.config.fast_lr, create_graph=False)
            new_current[task] = {n: p.detach() for n, p in adapted.items()}
        return new_current

    def train_iteration(self, sampler: Sampler) -> dict[str, float]:
        """One meta-iteration: sample, adapt per task, sample again, one TRPO step on ``theta``."""
        cfg = self.config
        steps_before = self.env_steps
        sample_s = 0.0
        start = time.perf_counter()
        tasks = self._meta_batch(sampler)
        theta = detached_params(self.module)
        current: dict[int | None, Params] = {None: theta}
        inner_batches: list[list[TaskBatch]] = [[] for _ in tasks]
        pre_returns: list[float] = []
        pre_success: list[bool] = []
        for step in range(cfg.num_inner_steps):
            t0 = time.perf_counter()
            per_task = self._sample(sampler, tasks, current)
            sample_s += time.perf_counter() - t0
            if step == 0:
                pre_returns = [t.episode_return for trajs in per_task for t in trajs]
                pre_success = [t.succeeded for trajs in per_task for t in trajs]
            current = self._inner_step(tasks, per_task, current, theta, inner_batches)
        t0 = time.perf_counter()
        post = self._sample(sampler, tasks, current)
        sample_s += time.perf_counter() - t0
        outer_data = [
            outer_task(self.module, theta_req(theta), inner_batches[i], self.batch(post[i]), cfg.fast_lr)
            for i in range(len(tasks))
        ]
        params = self.params()
        names = list(params)

        def objective(create_graph: bool):
            return outer_terms(
                self.module, params, outer_data, cfg.fast_lr, create_graph and not cfg.first_order
            )

        result = trpo_step([params[n] for n in names], objective, self.trpo)
        self.iteration += 1
        total = time.perf_counter() - start
        self.last_timings = {"sample_s": sample_s, "update_s": total - sample_s, "total_s": total}
        post_trajs = [t for trajs in post for t in trajs]
        return {
            "pre_return": float(np.mean(pre_returns)),
            "pre_success": float(np.mean(pre_success)),
            "post_return": float(np.mean([t.episode_return for t in post_trajs])),
            "post_success": float(np.mean([t.succeeded for t in post_trajs])),
            "surrogate_before": result.loss_before,
            "surrogate_after": result.loss_after,
            "kl": result.kl,
            "step_fraction": result.step_fraction,
            "accepted": float(result.accepted),
            "grad_norm": result.grad_norm,
            "env_steps": float(self.env_steps - steps_before),
        }

    # -- adaptation -----------------------------------------------------------------------------

    def adapter(self, task_id: int, demonstration: Trajectory | None = None) -> MAMLAdapter:
        """A fresh adaptation session on ``task_id``; the demonstration is ignored (MAML uses none).

        The session's action noise comes from its own generator, seeded from (agent seed,
        iteration, task, how many sessions of this task this agent has opened at this iteration),
        so that evaluation never consumes the training generator, repeated sessions differ, and an
        evaluation after a resume draws what it would have drawn without one.
        """
        key = (self.iteration, int(task_id))
        self._adapters_made = {k: v for k, v in self._adapters_made.items() if k[0] == self.iteration}
        count = self._adapters_made.get(key, 0)
        self._adapters_made[key] = count + 1
        entropy = [self.seed, self.iteration, int(task_id), count]
        seed = int(np.random.SeedSequence(entropy).generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
        generator = torch.Generator()
        generator.manual_seed(seed)
        return MAMLAdapter(self, int(task_id), generator)

    # -- checkpoints ----------------------------------------------------------------------------

    CHECKPOINT = (
        checkpoint.Part("policy", "module", _PARAMETERS),
        checkpoint.Part("rng", "generator", checkpoint.TORCH_GENERATOR),
        checkpoint.Part("iteration", "iteration", checkpoint.INT),
        checkpoint.Part("env_steps", "env_steps", checkpoint.INT),
    )
    """Parameters, RNG state and counters (``agents.checkpoint``; the baseline is refit per batch and
    has no state), then the seed the adaptation sessions are seeded from and the config."""

    def state_dict(self) -> dict[str, Any]:
        return {**checkpoint.save(self, self.CHECKPOINT), "seed": self.seed, "config": asdict(self.config)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        checkpoint.load(self, self.CHECKPOINT, state)
        self.seed = int(state.get("seed", self.seed))  # adaptation sessions are seeded from it
        self._adapters_made = {}


@dataclass(frozen=True)
class _Trial:
    """A trial and the log-likelihood of its actions under the policy that collected it."""

    trajectory: Trajectory
    behaviour_log_probs: torch.Tensor


class MAMLAdapter(Adapter):
    """Gradient steps on one unseen task, trial after trial (see ``MAMLConfig.adapt_on``)."""

    def __init__(self, agent: MAMLAgent, task_id: int, generator: torch.Generator) -> None:
        self._agent = agent
        self.task_id = task_id
        self._generator = generator
        self.params: Params = detached_params(agent.module)
        self._trials: list[_Trial] = []

    def policy(self) -> SampledGaussianPolicy:
        """The current adapted policy (the meta-learned initial policy before any trial)."""
        return self._agent.rollout_policy({None: self.params}, self._generator)

    def observe(self, trial: Trajectory) -> None:
        """One inner step on the latest trial, or on all trials so far (importance-weighted)."""
        if trial.task_id != self.task_id:
            raise ValueError(f"adapter of task {self.task_id} got a trial of task {trial.task_id}")
        agent = self._agent
        batch = agent.batch([trial])
        weights = None
        if agent.config.adapt_on == "all":
            with torch.no_grad():
                behaviour = log_probs(agent.module, self.params, batch)
            self._trials.append(_Trial(trial, behaviour))
            batch = agent.batch([t.trajectory for t in self._trials])  # one baseline fit over all trials
            weights = torch.cat([t.behaviour_log_probs for t in self._trials])
        with torch.enable_grad():
            leaf = theta_req(self.params)
            new = inner_step(agent.module, leaf, batch, agent.config.fast_lr, False, weights)
        self.params = {n: p.detach() for n, p in new.items()}
