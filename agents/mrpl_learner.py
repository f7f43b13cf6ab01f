"""MRPL's networks and its gradient step: SAC (eqs. 5-9) with the task encoder (eqs. 3-4), batched.

One call of ``MRPLLearner.update`` is one training step of Algorithm 1 (lines 17-27) for a whole
meta-batch: the rows of every task are flattened into one (tasks x batch) batch that goes through
each shared network once; only z differs per task. All losses are formed from one set of forward
passes and summed into one backward pass:

- J_q (eq. 4) + J_Q (eq. 5): the critics see z *with* its gradient, so the encoder is trained
  through the Bellman error plus beta * KL(q(z|c) || N(0, I)).
- J_V (eqs. 7-8) and J_pi (eq. 9) share one policy sample (no second policy pass), with z detached.
  They need Q at the fresh actions; that pass uses the critics' weights cut from the graph, so the
  actor's loss moves the actions and never the critics. Because every loss is formed before any
  optimiser step, J_V and J_pi see Q before this step's update (SAC's simultaneous form), where
  PEARL's reference code evaluates them after the critic step: one pass instead of two.

The per-parameter Adam state makes one Adam over all networks identical to one Adam per network
with the same hyper-parameters. Entropy temperature is 1 (the reward scale sets the trade-off), as
in PEARL.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
import torch

from agents import checkpoint
from agents.networks import (
    MLP,
    ContextEncoder,
    EnsembleMLP,
    TanhGaussianPolicy,
    kl_to_standard_normal,
    product_of_gaussians,
)
from agents.replay import COLUMNS, CONTEXT

OBS_DIM = 3
"""State: end-effector position relative to the assumed goal (m)."""
ACTION_DIM = 3
"""Action: displacement (m), +-ACTION_LIMIT per axis."""
CONTEXT_DIM = 10
"""A context transition (s, u, r, s')."""
LOSS_NAMES = ("qf_loss", "vf_loss", "policy_loss", "kl_loss", "alpha_loss")
"""The losses an update forms, in the order the NaN guard reports them."""
TOLD_LOSS_NAMES = ("qf_loss", "vf_loss", "policy_loss", "encoder_nll", "alpha_loss")
"""The same when the task latents are told (privileged training): the encoder regresses them instead
of being trained through the critic, so its loss takes the KL term's place."""


@dataclass(frozen=True)
class ToldLatents:
    """Privileged training: each task's z given outright, and what the encoder should infer.

    ``latents`` (T, L): the z the actor and critics see (the true task latent, perhaps blurred);
    ``targets`` (T, L): what the encoder regresses from the context (Gaussian likelihood of the
    product posterior); ``mask`` (T, C): which context rows are real (contexts have varying length).
    """

    latents: torch.Tensor
    targets: torch.Tensor
    mask: torch.Tensor


class NonFiniteLossError(FloatingPointError):
    """A loss became NaN or infinite; the update stopped before any parameter changed."""


@dataclass(frozen=True)
class Scales:
    """How metres become network inputs: positions (and the reward, a distance) times ``position``,
    actions divided by the action limit (so the policy's tanh range is exactly the action range)."""

    position: float
    action_limit: float
    reward_scale: float

    def context(self, rows: torch.Tensor) -> torch.Tensor:
        """Stored rows (..., >=10) in metres -> normalised (s, u, r, s') context (..., 10)."""
        c = rows[..., CONTEXT]
        scale = torch.tensor(
            [self.position] * 3 + [1.0 / self.action_limit] * 3 + [self.position] * 4,
            dtype=c.dtype,
            device=c.device,
        )
        return c * scale


class MRPLLearner:
    """The five networks (encoder, policy, twin Q, V, target V), one Adam, and the batched update."""

    def __init__(
        self,
        *,
        latent_size: int,
        policy_hidden: tuple[int, ...],
        critic_hidden: tuple[int, ...],
        encoder_hidden: tuple[int, ...],
        lr: float,
        gamma: float,
        tau: float,
        kl_weight: float,
        policy_mean_reg: float,
        policy_std_reg: float,
        clip_aware_critic: bool,
        amp_bf16: bool,
        scales: Scales,
        generator: torch.Generator,
        device: torch.device,
        target_entropy: float | None = None,
    ) -> None:
        self.device = device
        self.latent_size = latent_size
        self.gamma, self.tau, self.kl_weight = gamma, tau, kl_weight
        self.policy_mean_reg, self.policy_std_reg = policy_mean_reg, policy_std_reg
        self.clip_aware_critic = clip_aware_critic
        self.amp_bf16 = amp_bf16
        self.scales = scales
        g, d = generator, device
        self.encoder = ContextEncoder(CONTEXT_DIM, encoder_hidden, latent_size, generator=g, device=d)
        self.policy = TanhGaussianPolicy(
            OBS_DIM + latent_size, policy_hidden, ACTION_DIM, generator=g, device=d
        )
        self.qf = EnsembleMLP(2, OBS_DIM + ACTION_DIM + latent_size, critic_hidden, 1, generator=g, device=d)
        self.vf = MLP(OBS_DIM + latent_size, critic_hidden, 1, generator=g, device=d)
        self.target_vf = MLP(OBS_DIM + latent_size, critic_hidden, 1, generator=g, device=d)
        self.target_vf.load_state_dict(self.vf.state_dict())
        self.target_vf.requires_grad_(False)
        # Entropy temperature: fixed at 1 (PEARL, the paper) unless a target entropy is given, in
        # which case log(alpha) is learned as in SAC's later version.
        self.target_entropy = target_entropy
        self.log_alpha = torch.nn.Parameter(
            torch.zeros((), device=device), requires_grad=target_entropy is not None
        )
        groups = [
            {"params": self.encoder.parameters()},
            {"params": self.policy.parameters()},
            {"params": self.qf.parameters()},
            {"params": self.vf.parameters()},
        ]
        if target_entropy is not None:
            groups.append({"params": [self.log_alpha]})
        self.optimizer = torch.optim.Adam(
            groups,
            lr=lr,
            # One fused kernel over all parameters instead of a dozen elementwise passes per tensor
            # (CPU and CUDA): the update's element-wise work is a visible share at these sizes.
            fused=True,
        )

    # --- inference -----------------------------------------------------------------------------

    def autocast(self) -> contextlib.AbstractContextManager:
        """bfloat16 autocast around the matrix products when ``amp_bf16`` (losses stay float32)."""
        if not self.amp_bf16:
            return contextlib.nullcontext()
        return torch.autocast(device_type=self.device.type, dtype=torch.bfloat16)

    def posterior(
        self, context: torch.Tensor, mask: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """q(z | c) for (..., N, 10) normalised context rows: (mu, var), each (..., latent).

        ``mask`` (..., N), 1 for real rows and 0 for padding, drops rows from the product; only the
        real rows go through the encoder (contexts of whole trials are mostly padding)."""
        if mask is None:
            with self.autocast():
                mu_n, var_n = self.encoder(context)
            return product_of_gaussians(mu_n, var_n)
        real = mask > 0
        with self.autocast():
            mu_real, var_real = self.encoder(context[real])
        mu_n = context.new_zeros(*mask.shape, self.latent_size)
        precision = context.new_zeros(*mask.shape, self.latent_size)  # padding rows: zero precision
        mu_n[real] = mu_real
        precision[real] = var_real.reciprocal()
        post_var = precision.sum(-2).reciprocal()
        return post_var * (mu_n * precision).sum(-2), post_var

    @torch.no_grad()
    def act(self, obs: torch.Tensor, z: torch.Tensor, noise: torch.Tensor | None) -> torch.Tensor:
        """The policy's action in (-1, 1) units for normalised states (N, 3) and latents (N, L)."""
        with self.autocast():
            action, _, _, _ = self.policy(torch.cat([obs, z], dim=-1), noise)
        return action.float()

    def parameter_count(self) -> int:
        """Trainable parameters (the target V network excluded)."""
        nets = (self.encoder, self.policy, self.qf, self.vf)
        return sum(p.numel() for net in nets for p in net.parameters())

    # --- the training step -----------------------------------------------------------------------

    def update(
        self,
        rl_rows: torch.Tensor,
        context_rows: torch.Tensor,
        generator: torch.Generator,
        told: ToldLatents | None = None,
    ) -> dict[str, torch.Tensor]:
        """One gradient step on a meta-batch.

        ``rl_rows`` (T, B, ROW_DIM) from each task's B_rl, ``context_rows`` (T, C, ROW_DIM) from its
        B_c, both in metres on ``self.device``. Noise (z and the policy sample) comes from the CPU
        ``generator``, so CPU and CUDA runs draw the same numbers. Returns the losses (detached
        scalars); raises ``NonFiniteLossError`` before touching any parameter if one is not finite.
        With ``told`` (privileged training) z is given and the encoder regresses it instead.
        """
        tasks, batch, _ = rl_rows.shape
        z_noise = torch.randn(tasks, self.latent_size, generator=generator).to(self.device)
        a_noise = torch.randn(tasks * batch, ACTION_DIM, generator=generator).to(self.device)
        losses, extras = self.losses(rl_rows, context_rows, z_noise, a_noise, told)
        names = LOSS_NAMES if told is None else TOLD_LOSS_NAMES
        if not bool(torch.isfinite(losses).all()):
            values = zip(names, losses.tolist(), strict=True)
            bad = [f"{n}={v:.4g}" for n, v in values if not np.isfinite(v)]
            raise NonFiniteLossError(", ".join(bad))
        self.optimizer.zero_grad(set_to_none=True)
        losses.sum().backward()
        self.optimizer.step()
        with torch.no_grad():
            target = list(self.target_vf.parameters())
            torch._foreach_lerp_(target, [p.detach() for p in self.vf.parameters()], self.tau)
        out = dict(zip(names, losses.detach(), strict=True))
        out.update(extras)
        return out

    def losses(
        self,
        rl_rows: torch.Tensor,
        context_rows: torch.Tensor,
        z_noise: torch.Tensor,
        a_noise: torch.Tensor,
        told: ToldLatents | None = None,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The four losses of one step (stacked in ``LOSS_NAMES`` order) from one set of forward passes.

        ``z_noise`` (T, latent) and ``a_noise`` (T*B, 3) are the standard-normal draws of the
        reparameterised z and policy samples. Summing the four and calling backward once gives each
        network exactly the gradient of its own objective (see the module docstring).
        """
        tasks, batch, _ = rl_rows.shape
        rows = self._scaled_rows(rl_rows.reshape(tasks * batch, -1))
        z_task, kl, encoder_term = self._task_latents(context_rows, z_noise, told)
        z = z_task.repeat_interleave(batch, dim=0)
        passes = self._forward(rows, z, a_noise)
        min_q_new = passes["q_new"].min(dim=0).values  # (TB, 1)
        log_pi = passes["log_pi"].unsqueeze(-1)
        alpha = self.log_alpha.detach().exp()

        q_pred = passes["q_pred"]
        q_target = (rows["reward"] + rows["not_done"] * self.gamma * passes["v_next"]).detach()
        qf_loss = (q_pred - q_target).pow(2).mean(dim=(1, 2)).sum()  # J_Q1 + J_Q2
        vf_loss = (passes["v_pred"] - (min_q_new - alpha * log_pi).detach()).pow(2).mean()  # eqs. 7-8
        policy_loss = (alpha * log_pi - min_q_new).mean()  # eq. 9
        policy_loss = (
            policy_loss
            + self.policy_mean_reg * passes["pre_mean"].pow(2).mean()
            + self.policy_std_reg * passes["log_std"].pow(2).mean()
        )
        kl_loss = encoder_term
        if self.target_entropy is None:
            alpha_loss = torch.zeros((), device=kl.device)
        else:
            alpha_loss = -(self.log_alpha * (log_pi.detach() + self.target_entropy)).mean()
        losses = torch.stack([qf_loss, vf_loss, policy_loss, kl_loss, alpha_loss])
        extras = {
            "kl": kl.detach(),
            "q_mean": q_pred.detach().mean(),
            "log_pi_mean": log_pi.detach().mean(),
            "alpha": alpha,
        }
        return losses, extras

    def _scaled_rows(self, flat: torch.Tensor) -> dict[str, torch.Tensor]:
        """The replay rows' columns in the networks' units (positions, actions, scaled reward)."""
        s = self.scales
        return {
            "obs": flat[:, COLUMNS["obs"]] * s.position,
            "action": flat[:, COLUMNS["action"]] / s.action_limit,
            "reward": flat[:, COLUMNS["reward"]] * s.reward_scale,
            "next_obs": flat[:, COLUMNS["next_obs"]] * s.position,
            "not_done": 1.0 - flat[:, COLUMNS["done"]],
            "base": flat[:, COLUMNS["base"]] / s.action_limit,
        }

    def _task_latents(
        self, context_rows: torch.Tensor, z_noise: torch.Tensor, told: ToldLatents | None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Each task's z, the KL to the prior and the encoder's loss term."""
        s = self.scales
        if told is None:
            # Eq. 3 and the reparameterised z ~ q(z|c) of each task; the KL term of eq. 4.
            mu, var = self.posterior(s.context(context_rows))
            z_task = mu + var.sqrt() * z_noise
            kl = kl_to_standard_normal(mu, var).sum()
            return z_task, kl, self.kl_weight * kl
        # Privileged: z is told; the encoder learns to infer it (Gaussian negative log-likelihood
        # of the target under the product posterior of the task's real context rows).
        mu, var = self.posterior(s.context(context_rows), told.mask)
        kl = kl_to_standard_normal(mu, var).sum().detach()
        nll = 0.5 * (var.log() + (told.targets - mu).pow(2) / var + np.log(2 * np.pi)).sum(-1)
        return told.latents, kl, nll.mean()

    def _forward(self, rows: dict[str, torch.Tensor], z: torch.Tensor, a_noise: torch.Tensor) -> dict:
        """The forward passes of one step: the policy's sample, both critics, the value and its target."""
        obs, z_free = rows["obs"], z.detach()
        with self.autocast():
            new_action, log_pi, pre_mean, log_std = self.policy(torch.cat([obs, z_free], -1), a_noise)
            q_pred = self.qf(torch.cat([obs, rows["action"], z], -1)).float()  # (2, TB, 1)
            v_pred = self.vf(torch.cat([obs, z_free], -1)).float()
            with torch.no_grad():
                v_next = self.target_vf(torch.cat([rows["next_obs"], z_free], -1)).float()
            if self.clip_aware_critic:
                # The residual that actually acts once the executor clips u' = pi_H + u: the same
                # quantity the buffers hold (u' - pi_H), so the critic is asked about what it saw.
                base = rows["base"]
                new_action_q = (base + new_action).clamp(-1.0, 1.0) - base
            else:
                new_action_q = new_action
            q_new = self.qf(torch.cat([obs, new_action_q, z_free], -1), self.qf.detached_params()).float()
        return {
            "log_pi": log_pi,
            "pre_mean": pre_mean,
            "log_std": log_std,
            "q_pred": q_pred,
            "v_pred": v_pred,
            "v_next": v_next,
            "q_new": q_new,
        }

    # --- state -----------------------------------------------------------------------------------

    CHECKPOINT = (
        *(
            checkpoint.Part(name, name, checkpoint.STATEFUL)
            for name in ("encoder", "policy", "qf", "vf", "target_vf")
        ),
        checkpoint.Part("log_alpha", "log_alpha", checkpoint.TENSOR),
        checkpoint.Part("optimizer", "optimizer", checkpoint.STATEFUL),
    )
    """The networks, the entropy temperature and the optimiser (``agents.checkpoint``)."""

    def state_dict(self) -> dict:
        return checkpoint.save(self, self.CHECKPOINT)

    def load_state_dict(self, state: dict) -> None:
        checkpoint.load(self, self.CHECKPOINT, state)
