"""The knobs of one TRPO update (``agents.trpo``), apart from it so that MAML's settings
(``agents.maml_config``) import no torch; ``agents.trpo`` re-exports it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TRPOSettings:
    """The knobs of one update."""

    max_kl: float = 0.01
    cg_iters: int = 10
    damping: float = 1e-5
    backtrack_ratio: float = 0.5
    max_backtracks: int = 15

    def __post_init__(self) -> None:
        if self.max_kl <= 0:
            raise ValueError(f"max_kl must be positive, got {self.max_kl}")
        if self.cg_iters < 1:
            raise ValueError(f"cg_iters must be at least 1, got {self.cg_iters}")
        if self.damping < 0:
            raise ValueError(f"damping must be non-negative, got {self.damping}")
        if not 0 < self.backtrack_ratio < 1:
            raise ValueError(f"backtrack_ratio must be in (0, 1), got {self.backtrack_ratio}")
        if self.max_backtracks < 1:
            raise ValueError(f"max_backtracks must be at least 1, got {self.max_backtracks}")
