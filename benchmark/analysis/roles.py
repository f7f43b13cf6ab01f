"""Which methods each figure, table and report shows: chosen by the role each method declares.

Every method's registration declares its role (``agents.registry.ROLES``: a learned ``method``, an
``ablation`` of another method, a ``baseline`` controller, a privileged ``bracket``), what it
ablates, and its flags. The figures, the sensitivity study and the claims pick their methods here,
among those the results hold, by these declarations and never by name, so a user's method
(registered by a module passed with ``--import``) appears wherever its role fits. A method the
registry does not know counts as a learned ``method`` (the registry's default role). Every selector
returns its methods in listing order (``methods.sort_methods``).
"""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd

from agents import registry
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import sort_methods

DEFAULT_ROLE = "method"
"""The role of a method the registry does not know (the registry's own default)."""


def _info(method: str) -> registry.MethodInfo | None:
    return registry.info(method) if method in registry.names() else None


def role(method: str) -> str:
    """The method's declared role (``agents.registry.ROLES``)."""
    declared = _info(method)
    return declared.role if declared else DEFAULT_ROLE


def ablation_of(method: str) -> str | None:
    """The method ``method`` ablates, or None."""
    declared = _info(method)
    return declared.ablation_of if declared else None


def owns_model(method: str) -> bool:
    """Whether ``method`` is its recipe's owner (its cell trains the model its recipe names)."""
    declared = _info(method)
    return declared is None or declared.recipe == method


def with_role(methods: Iterable[str], *roles: str) -> list[str]:
    """The methods among ``methods`` whose role is one of ``roles``."""
    return sort_methods(m for m in methods if role(m) in roles)


def learned(methods: Iterable[str]) -> list[str]:
    """The learned methods (role ``method``): the paper's, ours and a user's."""
    return with_role(methods, "method")


def baselines(methods: Iterable[str]) -> list[str]:
    """The baseline controllers (role ``baseline``)."""
    return with_role(methods, "baseline")


def brackets(methods: Iterable[str], ablations: bool = False) -> list[str]:
    """The privileged brackets (role ``bracket``); without the brackets that ablate another unless
    ``ablations``."""
    return [m for m in with_role(methods, "bracket") if ablations or ablation_of(m) is None]


def untrained_brackets(methods: Iterable[str]) -> list[str]:
    """The brackets that learn nothing (registered ``trains=False``): privileged controllers, such
    as the straight insertion at the true hole, that show what the task allows without a model."""
    return [m for m in brackets(methods, ablations=True) if _info(m) is not None and not _info(m).trains]


def ablated(methods: Iterable[str]) -> list[str]:
    """The methods among ``methods`` that some registered method ablates."""
    targets = {registry.info(m).ablation_of for m in registry.names()}
    return sort_methods(m for m in methods if m in targets)


def ablations(methods: Iterable[str]) -> list[str]:
    """The methods among ``methods`` that declare they ablate another (whatever their role)."""
    return sort_methods(m for m in methods if ablation_of(m) is not None)


def same_model(target: str, methods: Iterable[str]) -> list[str]:
    """The other learned methods among ``methods`` that evaluate ``target``'s trained model (its
    recipe): other evaluation paths of one model, such as the authors' path of MRPL."""
    recipe = registry.recipe_of(target) if _info(target) else target
    return [m for m in learned(methods) if m != target and _info(m) and registry.recipe_of(m) == recipe]


def non_privileged(methods: Iterable[str]) -> list[str]:
    """The methods among ``methods`` a real robot could run (every role but ``bracket``)."""
    return with_role(methods, *(r for r in registry.ROLES if r != "bracket"))


def on_suite(results: Results, suite: str) -> list[str]:
    """Methods with adaptation rows on ``suite``."""
    return sort_methods(results.methods(suite))


def trained_on_suite(results: Results, suite: str) -> list[str]:
    """Methods with adaptation rows or meta-training evaluations on ``suite``."""
    train = results.train
    rows = train[(train["suite"] == suite) & (train["metric"] == "eval_return") & train["task"].notna()]
    evaluated = rows["method"].unique() if not rows.empty else []
    return sort_methods(set(results.methods(suite)) | set(evaluated))


def on_suites(frame: pd.DataFrame, suites: Iterable[str], least: int) -> list[str]:
    """Methods of ``frame`` (a trials frame) with rows on at least ``least`` of ``suites``."""
    rows = frame[frame["suite"].isin(list(suites))]
    held = rows.groupby("method")["suite"].nunique() if not rows.empty else pd.Series(dtype=int)
    return sort_methods(m for m, n in held.items() if n >= least)


def by_role(methods: Iterable[str]) -> list[tuple[str, list[str]]]:
    """``methods`` grouped by role, in ``agents.registry.ROLES`` order (empty roles left out)."""
    methods = list(methods)
    return [(r, with_role(methods, r)) for r in registry.ROLES if with_role(methods, r)]
