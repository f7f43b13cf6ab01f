"""MRPL-Spiral: the residual policy of MRPL trained over the practitioner's spiral search instead of
pi_H (our extension; not privileged).

MRPL's idea is a residual pi_phi that corrects a hand-engineered controller. Its controller, pi_H,
aims at one point and stops there; when the demonstration's goal is off by more than the clearance
the residual alone must find the hole.
Here the controller is HE-Spiral (``agents.probe_baselines.SpiralPolicy``, with its shipped
settings): pi_H to the goal, a guarded descent onto the board and an Archimedean spiral around the
goal, pressed into the board. The residual learns what the spiral leaves on the table: how fast to
get to the board (the spiral moves nothing in z during pi_H's alignment steps and descends 0.25 mm
a step from 1 mm above the board's nominal surface). It acts only while the spiral approaches, only
on the descent, and never deeper than ``SpiralResidualConfig.approach_press_max`` below the peg, so
that a blocked peg presses under the force guard and the spiral's blocked test still finds the
board (``SpiralBase``).

Everything else is ``agents.demogoal`` (the recipe's training data, z and the TEN): the policy and
critics are trained with z what a recorded demonstration of the training task reveals, and the
spiral of each rollout is centred on the goal that z names (``base_policy``), so the replay stores
the residual against the base that was really added (``TCRPPolicy.row_bases``). At adaptation z is
the test demonstration's end state and actions are the policy's mean (``deterministic_adaptation``).
``mrpl-spiral-trials`` also reads its own trials (Algorithm 2's context, as trajectories): after a
failed trial the spiral searches again, finer and turned (``agents.probe_baselines.SearchPlan``:
the pass that failed slid over the hole faster than the peg drops into a tight one); after a
successful one the aim moves to the mean of the end states of the demonstration and of the
successful trials, and the same search starts again there.

Nothing privileged: no oracle is accepted (``agents.demogoal``), the spiral reads only the states
and the board's drawing (``tasks.scene.HOLE_DEPTH``), and every z comes from a demonstration or
the agent's own trials.
"""

from __future__ import annotations

import numpy as np
import torch

from agents.demogoal import DemoGoalAgent
from agents.interface import Adapter
from agents.mrpl import TCRPPolicy
from agents.mrpl_config import SpiralResidualConfig
from agents.privileged import LATENT_UNIT, PrivilegedAdapter, end_estimate
from agents.probe_baselines import SearchPlan, SpiralConfig, SpiralPolicy
from agents.variants import SpiralResidualVariant
from tasks.policy import Policy
from tasks.scene import HOLE_DEPTH
from tasks.trajectory import Trajectory

LIFT = 0.001
"""A rise (m) in one step that no approach commands: the force guard lifted the peg (it lifts 3 mm)."""
BLOCKED_TEST_MAX = 0.002
"""The largest commanded descent (m) whose shortfall tells the spiral it met the board: a faster one
meeting the board stops mid-step, and its end state is not yet where the peg rests."""
SPIRAL = SpiralConfig()
"""The base controller's settings: HE-Spiral's own (tuned on the ``sim`` train tasks)."""


def spiral_goals(z: torch.Tensor) -> np.ndarray:
    """The goals (N, 3) in the state frame that latents z (N, 2+; the goal offset in mm) name: the
    horizontal goal at minus the offset, at the assumed inserted depth (0)."""
    goals = np.zeros((len(z), 3))
    goals[:, :2] = -z[:, :2].detach().cpu().double().numpy() / LATENT_UNIT
    return goals


class SpiralBase(SpiralPolicy):
    """The spiral over explicit per-row goals (from z), each row's search laid out by ``plan``, and
    what it lets a residual do (``TCRPPolicy``): act while the spiral approaches the board
    (``gate``), hastening its descent down to ``press_max`` below the peg (or below the hover
    height while above it) but never holding the peg up, and sideways only when ``lateral``
    (``limit``); the spiral's blocked test counts only a descent of at most ``BLOCKED_TEST_MAX``
    (``executed``)."""

    def __init__(
        self,
        goals: np.ndarray,
        plan: SearchPlan | None = None,
        *,
        press_max: float = SpiralResidualConfig.approach_press_max,
        lateral: bool = SpiralResidualConfig.approach_lateral,
    ) -> None:
        super().__init__(SPIRAL, {})
        self._rows = np.asarray(goals, float)
        self._plan = plan
        self._press_max = float(press_max)
        self._lateral = bool(lateral)
        self._z = np.zeros(len(self._rows))
        self._out = np.zeros((len(self._rows), 3))

    def reset(self, task_ids) -> None:
        if len(task_ids) != len(self._rows):
            raise ValueError(f"spiral base made for {len(self._rows)} rows, reset with {len(task_ids)}")
        self.start(self._rows, self._plan)

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        # A residual may press harder than the guarded descent; the executor's force guard then lifts
        # the peg (3 mm). A lift is contact: the board is where the peg was before it (lower than
        # any surface found so far, which a peg pushed into the board from there has disproved).
        z = np.asarray(obs, dtype=float)[:, 2]
        lifted = z - self._last_z > LIFT
        self.surface = np.where(lifted, np.fmin(self.surface, self._last_z), self.surface)
        self._z = z
        self._out = super().act(obs, step)
        return self._out

    def limit(self, u: np.ndarray) -> np.ndarray:
        """The residual as it may act on the approaching rows: a descent no deeper than ``press_max``
        below the peg (below the hover height while above it), never a rise (a mean action could
        hover above the board for the whole episode), and no sideways move unless ``lateral``."""
        u = np.array(u, dtype=float)
        rows = self.approaching
        hover = HOLE_DEPTH + self.config.surface_uncertainty
        deepest = np.minimum(self._z, hover) - self._press_max - self._z - self._out[:, 2]
        u[rows, 2] = np.minimum(np.maximum(u[rows, 2], deepest[rows]), 0.0)
        if not self._lateral:
            u[rows, :2] = 0.0
        return u

    def executed(self, action: np.ndarray) -> None:
        super().executed(action)
        self._guarded &= self._descent >= -BLOCKED_TEST_MAX

    @property
    def gate(self) -> np.ndarray:
        """The rows the residual acts on: those approaching the board."""
        return self.approaching


class SpiralResidualAdapter(PrivilegedAdapter):
    """One adaptation session: z the demonstration's end state; with ``trials``, the search made finer
    after a failure and the aim refined by each success (see the module docstring)."""

    def __init__(self, agent: SpiralResidualAgent, task_id: int, demonstration: Trajectory | None) -> None:
        super().__init__(agent, task_id, demonstration)
        self._plan = SearchPlan()

    def policy_for(self, z: torch.Tensor) -> Policy:
        plan = self._plan
        return self._tcrp(z, base=lambda rows: self._agent.base_policy(rows, plan))

    def _tcrp(self, z: torch.Tensor, base) -> Policy:
        agent = self._agent
        return TCRPPolicy(
            agent,
            {self._task_id: z},
            self._action_generator,
            deterministic=agent.config.deterministic_adaptation,
            noise_scale=agent.adaptation_noise_scale(),
            base=base,
        )

    def observe(self, trial: Trajectory) -> None:
        super().observe(trial)
        if not self._agent.variant.trials:
            return
        self._plan = self._plan.after(trial)
        if trial.succeeded:
            self._ends.append(end_estimate(trial))
            self._told = torch.stack(self._ends).mean(0)


class SpiralResidualAgent(DemoGoalAgent):
    """MRPL-DemoGoal's residual SAC on HE-Spiral's search instead of pi_H; see the module docstring."""

    variant_type = SpiralResidualVariant

    def __init__(
        self,
        config: SpiralResidualConfig | None = None,
        *,
        variant: SpiralResidualVariant,
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(config or SpiralResidualConfig(), variant=variant, seed=seed, device=device)

    def base_policy(self, z: torch.Tensor, plan: SearchPlan | None = None) -> Policy:
        cfg = self.config
        return SpiralBase(
            spiral_goals(z), plan, press_max=cfg.approach_press_max, lateral=cfg.approach_lateral
        )

    def adapter(self, task_id: int, demonstration: Trajectory | None) -> Adapter:
        return SpiralResidualAdapter(self, task_id, demonstration)


__all__ = [
    "SpiralResidualAdapter",
    "SpiralResidualAgent",
    "SpiralBase",
    "SpiralResidualConfig",
    "spiral_goals",
]
