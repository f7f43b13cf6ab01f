"""MAML-TRPO's settings (``agents.maml``), as a frozen dataclass that imports no torch, so that
resolving a profile's settings never imports it; ``agents.maml`` re-exports it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from agents.trpo_settings import TRPOSettings

DTYPES = ("float32", "float64")
"""The floating-point types the policy may run in (``MAMLConfig.dtype``)."""
ADAPT_MODES = ("latest", "all")
"""What each adaptation step reads (``MAMLConfig.adapt_on``)."""


@dataclass(frozen=True)
class MAMLConfig:
    """MAML-TRPO settings; defaults follow the reference MAML-RL setup (Finn et al. 2017)."""

    fast_lr: float = 0.1
    """Inner-loop (and adaptation) step size of the vanilla policy gradient."""
    num_inner_steps: int = 1
    """Inner policy-gradient steps per task during meta-training, each on fresh rollouts."""
    meta_batch_size: int = 20
    """Training tasks per meta-iteration (drawn without replacement; at most the training tasks)."""
    rollouts_per_task: int = 20
    """Episodes per task for each inner step and for the post-update (outer) batch."""
    max_kl: float = 0.01
    """TRPO's bound on the mean KL between the pre- and post-step adapted policies."""
    cg_iters: int = 10
    """Conjugate-gradient iterations for the TRPO step direction."""
    cg_damping: float = 1e-5
    """Damping added to the KL Hessian-vector product (F + damping * I)."""
    ls_backtrack_ratio: float = 0.5
    """Factor by which the line search shrinks a rejected step."""
    ls_max_steps: int = 15
    """Line-search fractions tried before the step is rejected and the parameters kept."""
    gamma: float = 0.99
    """Discount factor of returns and GAE."""
    gae_lambda: float = 1.0
    """GAE lambda (1.0: Monte-Carlo returns minus the baseline)."""
    reward_scale: float = 100.0
    """Multiplies rewards before returns are taken: -0.01..-0.05 m a step becomes -1..-5 (cm), the
    order of the reference tasks' rewards. With normalised advantages only the baseline's ridge
    term sees this scale; without them it also scales the inner step."""
    normalize_advantages: bool = True
    """Standardise advantages per task (as the reference does) before each policy-gradient loss."""
    baseline_reg: float = 1e-5
    """Initial ridge coefficient of the per-task linear feature baseline."""
    hidden_sizes: tuple[int, ...] = (100, 100)
    """Widths of the policy MLP's hidden layers (reference: 100, 100)."""
    activation: Literal["relu", "tanh"] = "relu"
    """Hidden-layer nonlinearity: relu or tanh."""
    init_std: float = 0.5
    """Initial action standard deviation, in units of the action limit (0.5: 1 mm)."""
    obs_scale: float = 500.0
    """Multiplies states (metres) at the policy's input: 1 / ACTION_LIMIT, so 2 mm reads as 1."""
    first_order: bool = False
    """Drop the second-order terms (first-order MAML); False is real MAML."""
    adapt_on: Literal["latest", "all"] = "latest"
    """Adaptation data per step on an unseen task: 'latest' trial (on-policy) or 'all' trials so
    far (importance-weighted by the policy that collected each)."""
    residual: bool = False
    """Add the hand-engineered P controller to the policy mean (an extra; the paper's MAML has none)."""
    dtype: Literal["float32", "float64"] = "float32"
    """Floating-point type of the policy and its batches: float32 or float64."""

    def __post_init__(self) -> None:
        positive = ("fast_lr", "max_kl", "init_std", "obs_scale", "reward_scale")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"MAMLConfig.{name} must be positive, got {getattr(self, name)}")
        for name in ("num_inner_steps", "meta_batch_size", "rollouts_per_task", "cg_iters", "ls_max_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"MAMLConfig.{name} must be at least 1, got {getattr(self, name)}")
        if not 0.0 <= self.gamma <= 1.0 or not 0.0 <= self.gae_lambda <= 1.0:
            raise ValueError(
                f"MAMLConfig.gamma and gae_lambda must be in [0, 1], got {self.gamma}, {self.gae_lambda}"
            )
        if self.adapt_on not in ADAPT_MODES:
            raise ValueError(f"MAMLConfig.adapt_on must be one of {ADAPT_MODES}, got {self.adapt_on!r}")
        if self.dtype not in DTYPES:
            raise ValueError(f"MAMLConfig.dtype must be one of {sorted(DTYPES)}, got {self.dtype!r}")
        if not self.hidden_sizes or any(int(h) < 1 for h in self.hidden_sizes):
            raise ValueError(f"MAMLConfig.hidden_sizes must be positive widths, got {self.hidden_sizes}")
        if self.cg_damping < 0 or self.baseline_reg < 0:
            raise ValueError("MAMLConfig.cg_damping and baseline_reg must be non-negative")
        # TRPOSettings validates the line-search knobs.
        TRPOSettings(self.max_kl, self.cg_iters, self.cg_damping, self.ls_backtrack_ratio, self.ls_max_steps)
