"""The task-conditioned (residual) policy of the MRPL family as a rollout ``Policy``, and the replay
rows its rollouts give: ``TCRPPolicy`` (u' = pi_H(s, t) + pi_phi(u | s, z), eq. 2, pi_phi a
tanh-Gaussian MLP scaled to +-ACTION_LIMIT, or another base controller's action plus the residual),
``base_actions`` (pi_H along a trajectory) and ``transition_rows`` (a trajectory as replay/context
rows: residual agents store u = u' - pi_H(s, t), u' the executed action from the trajectory, so that
clipping by the executor is accounted for; non-residual agents store u'). They
live apart from ``agents.mrpl`` so that the agent's module holds Algorithms 1 and 2 alone; the
policy reaches its agent only through the argument it is built with (an ``MRPLAgent`` or a
subclass, never imported here, which would make an import cycle), and ``agents.mrpl`` re-exports
all three names.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from agents.interface import Agent
from agents.replay import ROW_DIM
from tasks.controllers import ACTION_LIMIT, pi_h
from tasks.policy import Policy
from tasks.trajectory import Trajectory


def base_actions(trajectory: Trajectory) -> np.ndarray:
    """pi_H(s_t, t) for every row t of a trajectory (t is the row index: episodes start at step 0)."""
    return (
        np.stack([pi_h(obs, t) for t, obs in enumerate(trajectory.obs)])
        if len(trajectory)
        else np.zeros((0, 3))
    )


def transition_rows(trajectory: Trajectory, residual: bool, base: np.ndarray | None = None) -> np.ndarray:
    """Replay rows (obs, u, r, s', done, base) in metres; u = u' - base when residual, the base being
    pi_H(s, t) unless the rollout's own base actions (T, 3) are given (a residual on another
    controller, ``TCRPPolicy.row_bases``)."""
    if not residual:
        base = np.zeros_like(trajectory.actions)
    elif base is None:
        base = base_actions(trajectory)
    done = trajectory.terminals()[:, None]  # the episode-end reading's terminal state only
    rows = np.concatenate(
        [
            trajectory.obs,
            trajectory.actions - base,
            trajectory.rewards[:, None],
            trajectory.next_obs,
            done,
            base,
        ],
        axis=1,
    )
    assert rows.shape[1] == ROW_DIM
    return rows


class TCRPPolicy:
    """The task-conditioned (residual) policy as a ``tasks.policy.Policy`` for rollouts.

    Each row's z is fixed for its episode: either given per task (``z_by_task``), or drawn from
    the prior for every row at ``reset`` (``z_by_task=None``). Actions are sampled with
    ``generator``, or the mean action when ``deterministic``; ``noise_scale`` multiplies the standard
    normal noise of a sampled action (1: pi_phi as trained; a method that widens its search at test
    sets it, ``agents.demogoal``). ``aim`` (3,) moves pi_H's goal from the origin of the state frame
    to that point (``mrpl-demo-aim``'s adaptation). A residual acts on pi_H unless ``base`` (the
    batch's z rows -> a ``Policy``), or else the agent's ``base_policy``, gives another controller;
    then the base actions are kept per step, so that ``row_bases`` hands each trajectory its own. A
    base with a ``gate`` (N,) bool attribute, set by each ``act``, opens only those rows to the
    residual, one with a ``limit(u)`` method bounds the residual it lets through, and one with an
    ``executed(action)`` method is told the action sent.
    """

    def __init__(
        self,
        agent: Agent,
        z_by_task: dict[int, torch.Tensor] | None,
        generator: torch.Generator,
        deterministic: bool,
        aim: np.ndarray | None = None,
        noise_scale: float = 1.0,
        base: Callable[[torch.Tensor], Policy] | None = None,
    ) -> None:
        self._agent = agent
        self._base_factory = base
        self._base: Policy | None = None
        self._bases: list[np.ndarray] = []
        self._noise_scale = float(noise_scale)
        self._aim = None if aim is None else np.asarray(aim, dtype=float).reshape(3)
        self._z_by_task = z_by_task
        self._generator = generator
        self._deterministic = deterministic
        self._z: torch.Tensor | None = None

    def reset(self, task_ids: Sequence[int]) -> None:
        latent = self._agent.config.latent_size
        if self._z_by_task is None:
            z = torch.randn(len(task_ids), latent, generator=self._generator)
        else:
            missing = [t for t in task_ids if int(t) not in self._z_by_task]
            if missing:
                raise KeyError(f"TCRPPolicy has no latent for tasks {missing}")
            z = torch.stack([self._z_by_task[int(t)].cpu() for t in task_ids])
        self._z = z.to(self._agent.device)
        factory = self._base_factory or self._agent.base_policy
        self._base = factory(z) if self._agent.variant.residual else None
        self._bases = []
        if self._base is not None:
            self._base.reset(task_ids)

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        if self._z is None:
            raise RuntimeError("TCRPPolicy.act called before reset")
        agent = self._agent
        obs = np.asarray(obs, dtype=np.float64)
        x = torch.as_tensor(obs, dtype=torch.float32).to(agent.device) * agent.scales.position
        noise = (
            None
            if self._deterministic
            else torch.randn(len(obs), 3, generator=self._generator).to(agent.device)
        )
        if noise is not None and self._noise_scale != 1.0:
            noise = noise * self._noise_scale
        with torch.no_grad():
            u = agent.learner.act(x, self._z, noise).cpu().double().numpy() * ACTION_LIMIT
        if not agent.variant.residual:
            return u
        if self._base is None:
            return u + pi_h(obs, step, self._aim)
        base = np.asarray(self._base.act(obs, step), dtype=np.float64)
        gate = getattr(self._base, "gate", None)
        if gate is None:
            self._bases.append(base)
            return u + base
        # The residual acts only on the rows the base opens to it, as far as its ``limit`` lets it; on
        # the others the base acts alone. Every row is stored with the residual that was drawn (base
        # column: the action sent minus it), so that the critic learns what the drawn residual did,
        # nothing where the gate was closed or the limit held it.
        acts = np.asarray(gate, dtype=bool)[:, None]
        limit = getattr(self._base, "limit", None)
        sent = u if limit is None else limit(u)
        action = base + np.where(acts, sent, 0.0)
        self._bases.append(action - u)
        told = getattr(self._base, "executed", None)
        if told is not None:
            told(action)
        return action

    def row_bases(self, trajectories: Sequence[Trajectory]) -> list[np.ndarray] | None:
        """Each trajectory's base actions (T, 3), row i of the last batch being ``trajectories[i]``;
        None when the base is pi_H (``transition_rows`` recomputes it)."""
        if self._base is None:
            return None
        bases = np.stack(self._bases) if self._bases else np.zeros((0, len(trajectories), 3))
        return [bases[: len(t), i].copy() for i, t in enumerate(trajectories)]


__all__ = ["TCRPPolicy", "base_actions", "transition_rows"]
