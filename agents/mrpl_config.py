"""The settings of the MRPL family, as frozen dataclasses that import no torch.

``MRPLConfig`` (MRPL, its ablations and PEARL: ``agents.mrpl``), ``PrivilegedConfig`` (our
privileged variant and the oracle brackets: ``agents.privileged``) and ``DemoGoalConfig``
(``agents.demogoal``) live here, apart from the agents that read them, so that resolving a profile's
settings (``benchmark.config``; ``status``, ``fields``, the grid) never imports torch. Each agent
module re-exports its config class under its old name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from tasks.controllers import ACTION_LIMIT


@dataclass(frozen=True)
class MRPLConfig:
    """Hyper-parameters of MRPL and its variants (defaults: the paper, PEARL and the authors' config)."""

    latent_size: int = 5
    """Size of the task latent z (5: the authors' configuration; the paper's text implies 10)."""
    policy_hidden: tuple[int, ...] = (300, 300, 300)
    """Hidden layers of the residual policy pi_phi (TCRP: FC300-FC300-FC300)."""
    critic_hidden: tuple[int, ...] = (300, 300, 300)
    """Hidden layers of the two Q networks and the V network (PEARL's net size 300)."""
    encoder_hidden: tuple[int, ...] = (200, 200, 200)
    """Hidden layers of the task encoder TEN (FC200-FC200-FC200)."""
    lr: float = 3e-4
    """Adam learning rate of every network."""
    gamma: float = 0.99
    """Discount factor."""
    tau: float = 0.005
    """Soft-update rate of the target V network."""
    reward_scale: float = 100.0
    """Rewards (minus a distance in metres) are multiplied by this in the Bellman target."""
    kl_weight: float = 0.1
    """beta of eq. 4: weight of KL(q(z|c) || N(0, I)), summed over the meta-batch's tasks."""
    batch_size: int = 256
    """Transitions per task drawn from B_rl for each update."""
    context_batch_size: int = 256
    """Context transitions per task drawn from B_c for each update (and for posterior rollouts)."""
    meta_batch: int = 16
    """Tasks per update (drawn with replacement from the training tasks)."""
    horizon: int = 50
    """The tasks' episode length; turns the step budgets below into episode counts."""
    num_initial_steps: int = 2000
    """Env steps per training task collected with prior z before the first update (both buffers)."""
    num_tasks_sample: int = 5
    """Training tasks (distinct) whose data are refreshed in each iteration."""
    num_steps_prior: int = 400
    """Per sampled task and iteration: env steps with z from the prior, into B_rl and B_c."""
    num_steps_posterior: int = 0
    """Per sampled task and iteration: env steps with z from the posterior of B_c, into B_rl and B_c."""
    num_extra_rl_steps_posterior: int = 400
    """Per sampled task and iteration: env steps with posterior z, into B_rl only."""
    num_train_steps_per_itr: int = 2000
    """Gradient updates per iteration."""
    replay_capacity: int = 1_000_000
    """Capacity of each task's B_rl (rows; memory is allocated as the buffer fills)."""
    policy_mean_reg: float = 1e-3
    """Weight of the policy's mean^2 regulariser (PEARL)."""
    policy_std_reg: float = 1e-3
    """Weight of the policy's log_std^2 regulariser (PEARL)."""
    obs_scale: float = 100.0
    """Positions (states, and the reward, a distance) are multiplied by this before the networks
    see them (metres -> centimetres): raw metres (~1e-3) would leave ReLU networks nearly blind."""
    clip_aware_critic: bool = True
    """Evaluate Q at the residual that acts after the executor clips u' = pi_H + u to the action
    range, i.e. at the quantity the buffers store; False evaluates Q at the raw policy output."""
    target_entropy: float | None = None
    """None: entropy temperature fixed at 1 (PEARL and the paper; the reward scale sets the
    trade-off). A number: learn the temperature so that the policy's entropy tracks it (SAC's later
    version; -3 = minus the action dimension is the usual choice)."""
    amp_bf16: bool | None = False
    """Run the networks' matrix products in bfloat16 autocast (losses and optimiser in float32).
    False (the default): float32 on every CPU and GPU, so a profile gives the same bits wherever it
    runs. True: bfloat16, asked for by a profile or ``--set``. None: bfloat16 exactly where the
    device has native bf16 units (``agents.precision``); the runner records the resolved value in
    config.json."""
    deterministic_adaptation: bool = False
    """False: adaptation trials sample their actions from pi_phi(u | s, z), as Algorithm 2 (line 9)
    reads, from a generator seeded by the agent's seed and the task, so a session is still
    reproducible. True: act with tanh of the policy's mean, as PEARL's evaluation code does."""
    num_exploration_trials: int = 1
    """Protocol ``pearl`` only: trials that use a prior z before the posterior takes over."""

    def __post_init__(self) -> None:
        positive = [
            "latent_size",
            "batch_size",
            "context_batch_size",
            "meta_batch",
            "horizon",
            "num_tasks_sample",
            "replay_capacity",
            "lr",
            "reward_scale",
            "obs_scale",
        ]
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"MRPLConfig.{name} must be positive, got {getattr(self, name)!r}")
        nonneg = [
            "num_initial_steps",
            "num_steps_prior",
            "num_steps_posterior",
            "num_extra_rl_steps_posterior",
            "num_train_steps_per_itr",
            "kl_weight",
            "policy_mean_reg",
            "policy_std_reg",
            "num_exploration_trials",
        ]
        for name in nonneg:
            if getattr(self, name) < 0:
                raise ValueError(f"MRPLConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("gamma", "tau"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"MRPLConfig.{name} must lie in [0, 1], got {getattr(self, name)!r}")
        for name in ("policy_hidden", "critic_hidden", "encoder_hidden"):
            sizes = getattr(self, name)
            if not sizes or any(int(k) <= 0 for k in sizes):
                raise ValueError(
                    f"MRPLConfig.{name} must be a non-empty tuple of positive sizes, got {sizes!r}"
                )


AUTHORS_SAC: tuple[str, ...] = ("target_entropy", "reward_scale", "gamma")
"""The SAC settings the tuned profiles override and the authors' code keeps at ``MRPLConfig``'s
defaults: the entropy temperature fixed at 1 (no target), reward scale 100, gamma 0.99."""


@dataclass(frozen=True)
class AuthorsSACConfig(MRPLConfig):
    """MRPL's settings with the three SAC values of ``AUTHORS_SAC`` held at the authors' (``MRPLConfig``'s
    defaults), so that one profile can train MRPL at its tuned SAC values and at the authors' side
    by side, every other setting shared (the `termination` profile's study reads whether the tuned
    values matter under each episode end). A profile that sets one of the three to another value is
    refused here, rather than silently training a second tuned MRPL."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in AUTHORS_SAC:
            authors = MRPLConfig.__dataclass_fields__[name].default
            if getattr(self, name) != authors:
                raise ValueError(
                    f"AuthorsSACConfig.{name} is held at the authors' {authors!r}, got "
                    f"{getattr(self, name)!r} (the tuned value belongs to MRPLConfig's methods)"
                )


@dataclass(frozen=True)
class PrivilegedConfig(MRPLConfig):
    """MRPL's settings plus those of the privileged teacher (``kl_weight`` is unused here)."""

    latent_size: int = 2
    """Size of z: the 2-D horizontal goal offset (mm); fixed by what the oracle tells."""
    blur: float | None = None
    """Half-width (m) of the uniform blur on the told z while training (recipe ``mrpl-privileged``).
    None: each task's per-reset state-noise half-width, i.e. what one demonstration cannot reveal
    (1 mm on sim, 0 on sim-tasknoise). The ``oracle`` recipe always trains on the exact truth."""
    demos_per_task: int = 10
    """Controller demonstrations recorded per training task (fresh resets) for training the TEN."""
    own_context_rows: int = 32
    """Only with ``context_trials`` = 0: at most this many random rows of B_c follow the demonstration
    in a TEN training context (a uniform number from 0 to it)."""
    context_trials: int = 0
    """Whole trials that follow the demonstration in a TEN training context: a uniform number k from
    0 to this (the default profile's adaptation trials after the zero-trial), the first k of an
    adaptation-like sequence of the training task (``trial_sequences_kept``). 0: none are collected
    and ``own_context_rows`` random B_c rows follow the demonstration instead."""
    trial_sequences_kept: int = 2
    """Adaptation-like sequences kept per training task (the newest): each iteration's sampled tasks
    get a fresh one, ``context_trials`` rollouts with z the TEN's posterior mean of the
    demonstration and the sequence's earlier trials, as Algorithm 2 rolls them out."""
    latent_at_adaptation: Literal["sample", "mean"] = "mean"
    """z for a trial: the mean of q(z | c) (of the prior, 0, while c is empty), or a sample from it
    (Algorithm 2, line 7). The mean, because the TCRP was trained on z blurred by exactly what one
    demonstration cannot reveal: a posterior sample would add that uncertainty a second time. The
    README gives zero-trial success measured both ways."""
    encoder_shift: float = 0.002
    """Half-width (m) of the horizontal shift that augments each TEN training context (see
    ``shift_rows``): the same task seen with the hole moved by U(-s, s) per axis, the target moved
    with it. Without it (0) the TEN can memorise the training tasks' offsets instead of reading the
    demonstration's geometry."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.latent_size != 2:
            raise ValueError(
                f"PrivilegedConfig.latent_size must be 2 (the 2-D goal offset), got {self.latent_size}"
            )
        if self.blur is not None and not (np.isfinite(self.blur) and self.blur >= 0):
            raise ValueError(f"PrivilegedConfig.blur must be None or a finite number >= 0, got {self.blur!r}")
        if self.demos_per_task < 1:
            raise ValueError(f"PrivilegedConfig.demos_per_task must be >= 1, got {self.demos_per_task}")
        if not (np.isfinite(self.encoder_shift) and self.encoder_shift >= 0):
            raise ValueError(
                f"PrivilegedConfig.encoder_shift must be a finite number >= 0, got {self.encoder_shift!r}"
            )
        if self.own_context_rows < 0:
            raise ValueError(f"PrivilegedConfig.own_context_rows must be >= 0, got {self.own_context_rows}")
        if self.context_trials < 0:
            raise ValueError(f"PrivilegedConfig.context_trials must be >= 0, got {self.context_trials}")
        if self.trial_sequences_kept < 1:
            raise ValueError(
                f"PrivilegedConfig.trial_sequences_kept must be >= 1, got {self.trial_sequences_kept}"
            )


@dataclass(frozen=True)
class DemoGoalConfig(PrivilegedConfig):
    """The settings of ``agents.privileged`` (MRPL's plus the TEN's); ``demos_per_task`` is also the
    pool each training task's z is drawn from. ``blur`` must stay unset: z is never blurred here,
    its spread is the demonstrations' own."""

    adaptation_noise_scale: float = 1.0
    """The spread of the adaptation trials' action noise in units of the trained pi_phi's own (the
    standard normal noise before tanh is multiplied by it; 1: sampled as Algorithm 2 reads). The
    demonstration leaves the goal uncertain by its reset noise, and the stochastic residual is
    what searches that spread at test; SAC's learned temperature narrows the policy for the
    training z it is told, so a wider search can pay. Periodic evaluations use it too (they are
    adaptations). The default profile sets it from the ``train`` tasks only
    (``tools/tune_demogoal_noise.py``, ``results/demogoal_tuning``)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        scale = self.adaptation_noise_scale
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(
                f"DemoGoalConfig.adaptation_noise_scale must be a finite number above 0, got {scale!r}"
            )
        if self.blur is not None:
            raise ValueError(
                "DemoGoalConfig.blur must be None: mrpl-demogoal's z is what a demonstration reveals, "
                "never a blurred truth"
            )


@dataclass(frozen=True)
class SpiralResidualConfig(DemoGoalConfig):
    """MRPL-Spiral (``agents.spiral_residual``): ``DemoGoalConfig``'s settings; adaptation acts with
    the policy's mean action, since the spiral underneath does the searching that sampled noise did
    for MRPL-DemoGoal."""

    deterministic_adaptation: bool = True
    approach_press_max: float = 0.0004
    """How far below the peg (or below the spiral's hover height, while above it) the residual may
    put the set-point while the spiral approaches the board (m). At the wrist's 10 kN/m a blocked
    peg then presses with at most ~4 N, under the executor's 10 N force guard, so a hastened
    descent that meets the board stops on it (the spiral's blocked test finds the surface) instead
    of being lifted 3 mm; over the hole it descends this far a step instead of the spiral's 0.25 mm.
    Chosen on the ``sim`` train tasks only by ``tools/tune_spiral_descent.py``, with a descent held
    at the bound standing in for the residual (400 episodes each; success / mean insertion step in
    ``results/spiral_residual_tuning/sim-train.csv``): 0.4 mm 0.988 / 19.6, 0.5 mm 0.973 / 18.0,
    0.6 mm 0.965 / 17.8, 0.8 mm 0.978 / 17.2, the spiral alone 0.975 / 28.1; ``tools.tune_spiral``'s
    rule (the best success, then the fewest steps within one standard error of it) keeps 0.4 mm."""
    approach_lateral: bool = False
    """Whether the residual may also move the peg sideways while approaching (False: only its
    descent). The demonstration's goal is all a state can say about where the hole is before
    contact, and pi_H already aims there. (The first version, with a sideways residual and an
    unbounded descent, lost 19 points of zero-trial success to the spiral on ``pegs14``; which of
    the two cost them was not measured apart.)"""

    def __post_init__(self) -> None:
        super().__post_init__()
        bound = self.approach_press_max
        if not (isinstance(bound, (int, float)) and math.isfinite(bound) and 0 < bound <= ACTION_LIMIT):
            raise ValueError(
                "SpiralResidualConfig.approach_press_max must be a number in "
                f"(0, {ACTION_LIMIT}] m, got {bound!r}"
            )
        if not isinstance(self.approach_lateral, bool):
            raise ValueError(
                f"SpiralResidualConfig.approach_lateral must be true or false, got {self.approach_lateral!r}"
            )
