"""The built-in methods, one row each: what every one of them is, as data.

This table is the one declaration of a built-in method: its name, its factory and config class (as
``"module:Name"`` strings, imported the first time the method is made or its config is asked for),
its recipe, its flags (``trains``, ``uses_demonstration``, ``privileged``), its ``role`` and what it
is an ``ablation_of`` (``agents.registry.ROLES``), and its variant (``agents.variants``). The
registry reads it when it is imported; the method modules register nothing and never ask the
registry about themselves. The rows are in listing order: legends and tables list the built-in
methods in this order. How figures show a method (display name, colour, marker, line style) is the
analysis's own (``benchmark.analysis.methods``), not declared here.

Importing this module imports no method module (nor torch): only ``agents.variants``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents.variants import DemoGoalVariant, MRPLVariant, PrivilegedVariant, SpiralResidualVariant


@dataclass(frozen=True)
class Row:
    """One built-in method."""

    name: str
    factory: str
    """``"module:Name"`` of its factory (its class), imported on first use."""
    config: str
    """``"module:Name"`` of its frozen config dataclass, imported on first use: a module that imports
    no torch (``agents.mrpl_config``), so that resolving a profile's settings never imports it."""
    recipe: str | None = None
    """The trained model it uses (default: its name); methods of one recipe share one training run."""
    trains: bool = True
    uses_demonstration: bool = False
    privileged: bool = False
    role: str = "method"
    ablation_of: str | None = None
    variant: Any = None
    """Its variant object (``agents.variants``), handed to the factory as ``variant=``; None for a
    class that is one method."""


_MRPL = ("agents.mrpl:MRPLAgent", "agents.mrpl_config:MRPLConfig")
_AUTHORS_SAC = ("agents.mrpl:MRPLAgent", "agents.mrpl_config:AuthorsSACConfig")
_PRIVILEGED = ("agents.privileged:PrivilegedAgent", "agents.mrpl_config:PrivilegedConfig")
_DEMOGOAL = ("agents.demogoal:DemoGoalAgent", "agents.mrpl_config:DemoGoalConfig")
_SPIRAL_RESIDUAL = ("agents.spiral_residual:SpiralResidualAgent", "agents.mrpl_config:SpiralResidualConfig")
HAND_ENGINEERED = "agents.baselines:HandEngineeredConfig"
"""The config of the baselines that aim pi_H at a goal (HE-NG, HE-DG) and of the bracket told the true one."""

BUILTINS: tuple[Row, ...] = (
    Row("mrpl", *_MRPL, recipe="mrpl", uses_demonstration=True, variant=MRPLVariant(residual=True)),
    Row(
        "mrpl-noresi",
        *_MRPL,
        recipe="mrpl-noresi",
        uses_demonstration=True,
        variant=MRPLVariant(residual=False),
        role="ablation",
        ablation_of="mrpl",
    ),
    Row(
        "mrpl-nodemo",
        *_MRPL,
        recipe="mrpl",
        uses_demonstration=False,
        variant=MRPLVariant(residual=True),
        role="ablation",
        ablation_of="mrpl",
    ),
    Row(
        "mrpl-demo-aim",
        *_MRPL,
        recipe="mrpl",
        uses_demonstration=True,
        variant=MRPLVariant(residual=True, aim_at_demonstration=True),
    ),
    Row(
        "mrpl-noresi-nodemo",
        *_MRPL,
        recipe="mrpl-noresi",
        uses_demonstration=False,
        variant=MRPLVariant(residual=False),
        role="ablation",
        ablation_of="mrpl",
    ),
    # MRPL at the authors' SAC settings (agents.mrpl_config.AUTHORS_SAC: the entropy temperature fixed
    # at 1, reward scale 100, gamma 0.99), every other setting the MRPL family's: its own recipe, a
    # second model trained beside MRPL's in one profile, so that the termination study (profile
    # `termination`) reads what the tuned SAC values do under each episode end. It changes one part
    # of MRPL: an ablation of it, not privileged.
    Row(
        "mrpl-authorsac",
        *_AUTHORS_SAC,
        recipe="mrpl-authorsac",
        uses_demonstration=True,
        variant=MRPLVariant(residual=True),
        role="ablation",
        ablation_of="mrpl",
    ),
    Row(
        "pearl",
        *_MRPL,
        recipe="mrpl-noresi",
        uses_demonstration=False,
        variant=MRPLVariant(residual=False, protocol="pearl"),
    ),
    Row(
        "mrpl-demogoal",
        *_DEMOGOAL,
        recipe="mrpl-demogoal",
        uses_demonstration=True,
        variant=DemoGoalVariant(adaptation="demo-estimate"),
    ),
    Row(
        "mrpl-demogoal-ten",
        *_DEMOGOAL,
        recipe="mrpl-demogoal",
        uses_demonstration=True,
        variant=DemoGoalVariant(adaptation="encoder"),
    ),
    Row(
        "mrpl-spiral",
        *_SPIRAL_RESIDUAL,
        recipe="mrpl-spiral",
        uses_demonstration=True,
        variant=SpiralResidualVariant(),
    ),
    Row(
        "mrpl-spiral-trials",
        *_SPIRAL_RESIDUAL,
        recipe="mrpl-spiral",
        uses_demonstration=True,
        variant=SpiralResidualVariant(trials=True),
    ),
    Row(
        "mrpl-privileged",
        *_PRIVILEGED,
        recipe="mrpl-privileged",
        uses_demonstration=True,
        privileged=True,
        variant=PrivilegedVariant(blurred=True, adaptation="encoder"),
        role="bracket",
    ),
    Row(
        "mrpl-privileged-nodemo",
        *_PRIVILEGED,
        recipe="mrpl-privileged",
        uses_demonstration=False,
        privileged=True,
        variant=PrivilegedVariant(blurred=True, adaptation="encoder"),
        role="bracket",
        ablation_of="mrpl-privileged",
    ),
    Row(
        "oracle",
        *_PRIVILEGED,
        recipe="oracle",
        uses_demonstration=False,
        privileged=True,
        variant=PrivilegedVariant(blurred=False, adaptation="truth"),
        role="bracket",
    ),
    Row(
        "oracle-demo",
        *_PRIVILEGED,
        recipe="mrpl-privileged",
        uses_demonstration=True,
        privileged=True,
        variant=PrivilegedVariant(blurred=True, adaptation="demo-estimate"),
        role="bracket",
    ),
    Row(
        "oracle-trials",
        *_PRIVILEGED,
        recipe="mrpl-privileged",
        uses_demonstration=True,
        privileged=True,
        variant=PrivilegedVariant(blurred=True, adaptation="trials-estimate"),
        role="bracket",
    ),
    Row("maml", "agents.maml:MAMLAgent", "agents.maml_config:MAMLConfig", recipe="maml"),
    Row(
        "random-search",
        "agents.baselines:RandomSearchAgent",
        "agents.baselines:RandomSearchConfig",
        trains=False,
        role="baseline",
    ),
    Row("he-ng", "agents.baselines:HENGAgent", HAND_ENGINEERED, trains=False, role="baseline"),
    Row(
        "he-dg",
        "agents.baselines:HEDGAgent",
        HAND_ENGINEERED,
        trains=False,
        uses_demonstration=True,
        role="baseline",
    ),
    Row(
        "he-spiral",
        "agents.probe_baselines:SpiralAgent",
        "agents.probe_baselines:SpiralConfig",
        trains=False,
        uses_demonstration=True,
        role="baseline",
    ),
    Row(
        "he-spiral-trials",
        "agents.probe_baselines:SpiralTrialsAgent",
        "agents.probe_baselines:SpiralConfig",
        trains=False,
        uses_demonstration=True,
        role="baseline",
    ),
    Row(
        "true-aim",
        "agents.baselines:TrueAimAgent",
        HAND_ENGINEERED,
        trains=False,
        privileged=True,
        role="bracket",
    ),
    Row(
        "he-probe",
        "agents.probe_baselines:ProbeAgent",
        "agents.probe_baselines:ProbeConfig",
        trains=False,
        role="baseline",
    ),
)
"""Every built-in method, in listing order."""


def row(name: str) -> Row:
    """The row of the built-in method ``name`` (a KeyError naming the built-ins if there is none)."""
    for r in BUILTINS:
        if r.name == name:
            return r
    raise KeyError(f"unknown method '{name}' (built-in methods: {', '.join(r.name for r in BUILTINS)})")


ZERO_TRIAL_BASELINES: tuple[str, ...] = ("he-probe", "he-spiral", "he-ng", "he-dg")
"""The baselines whose zero-trial is all they do (no search across trials), in the order
``tools/measure_baselines.py`` measures them and ``results/baselines/zero_trial.csv`` lists them."""


def matching(test: Callable[[Row], bool]) -> list[str]:
    """The built-in methods whose row passes ``test``, in listing order: how a tool picks the
    methods it works on by their roles, flags and variants rather than by name."""
    return [r.name for r in BUILTINS if test(r)]


def only(test: Callable[[Row], bool]) -> str:
    """The one built-in method whose row passes ``test`` (a LookupError when none or several do)."""
    found = matching(test)
    if len(found) != 1:
        passed = ", ".join(found) or "none"
        raise LookupError(f"{len(found)} built-in methods pass the test ({passed}); one must")
    return found[0]


__all__ = ["BUILTINS", "HAND_ENGINEERED", "ZERO_TRIAL_BASELINES", "Row", "matching", "only", "row"]
