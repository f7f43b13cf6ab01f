"""The variant settings of the built-in classes that serve several methods: small frozen dataclasses,
importing nothing heavy, so that ``agents.catalogue`` can declare each method's variant without
importing torch. Their classes re-export them (``agents.mrpl.MRPLVariant`` is this one).

``agents.make`` hands a method's factory its variant object (``variant=``); the class keeps it as
``agent.variant``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

AdaptationProtocol = Literal["mrpl", "pearl"]
"""How z is drawn at adaptation: Algorithm 2 (``mrpl``) or PEARL's evaluation (``pearl``)."""

Adaptation = Literal["encoder", "truth", "demo-estimate", "trials-estimate"]


@dataclass(frozen=True)
class MRPLVariant:
    """The flags that make the MRPL-family methods out of one implementation (fixed by the method's
    registration; whether it reads the demonstration is the registration's ``uses_demonstration``)."""

    residual: bool
    """Whether the learned policy is a residual on pi_H (TCRP, eq. 2) or acts alone."""
    protocol: AdaptationProtocol = "mrpl"
    """The adaptation protocol: how z is drawn for each trial."""
    aim_at_demonstration: bool = False
    """During adaptation, aim pi_H at the demonstration's last state (HE-DG's aim), not the origin."""

    def trained_model(self) -> dict[str, bool]:
        """What every method of one recipe must agree on to share its trained model (the registry
        checks it at registration): whether the policy is a residual on pi_H."""
        return {"residual": self.residual}


@dataclass(frozen=True)
class PrivilegedVariant(MRPLVariant):
    """What distinguishes the privileged methods: how z is told in training and where it comes from
    later (the residual SAC of MRPL underneath; recipe and demonstration use are the registration's)."""

    residual: bool = True
    blurred: bool = True
    """Whether the z told in training is blurred (recipe ``mrpl-privileged``) or exact (``oracle``)."""
    adaptation: Adaptation = "encoder"
    """Where z comes from at adaptation (see ``agents.privileged``'s module docstring's table)."""


@dataclass(frozen=True)
class DemoGoalVariant(PrivilegedVariant):
    """A method of the ``mrpl-demogoal`` recipe: where z comes from at adaptation (``demo-estimate``
    or ``encoder``); in training z is always a recorded demonstration's end (``blurred`` unused)."""

    def __post_init__(self) -> None:
        if self.adaptation not in ("demo-estimate", "encoder"):
            raise ValueError(
                f"DemoGoalVariant.adaptation must be 'demo-estimate' or 'encoder', got {self.adaptation!r}"
            )


@dataclass(frozen=True)
class SpiralResidualVariant(PrivilegedVariant):
    """A method of the ``mrpl-spiral`` recipe (``agents.spiral_residual``): z is always the
    demonstration's end (``demo-estimate``); ``trials`` says whether later trials read the earlier
    ones (a failed trial's search is made finer, successful trials' end states refine the aim)."""

    adaptation: Adaptation = "demo-estimate"
    trials: bool = False

    def __post_init__(self) -> None:
        if self.adaptation != "demo-estimate":
            raise ValueError(
                f"SpiralResidualVariant.adaptation must be 'demo-estimate', got {self.adaptation!r}"
            )


__all__ = [
    "Adaptation",
    "AdaptationProtocol",
    "DemoGoalVariant",
    "MRPLVariant",
    "PrivilegedVariant",
    "SpiralResidualVariant",
]
