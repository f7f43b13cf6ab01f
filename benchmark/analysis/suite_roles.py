"""Which suites each figure, table and claim shows, by the tags each suite declares (``tasks.suites``).

The analysis names no suite: the paper's simulated suite is the one tagged ``PAPER_TEXT``, its pegs
the one tagged ``PAPER_PEGS``, and the other readings of either are the suites tagged
``reading_of`` it, so a suite a user registers (``tasks.suites.register``, passed with ``--import``)
is in every figure, table and claim its tags place it. Each function reads the registry when it is
called, not when this module is imported: a user's suites are registered by then, and importing the
analysis imports no simulator.
"""

from __future__ import annotations


def _suites():
    from tasks import suites

    return suites


def paper_sim() -> str:
    """The paper's simulated suite as its text reads it (Fig. 3, Fig. 4, the claims about ``sim``)."""
    suites = _suites()
    return suites.the(suites.PAPER_TEXT)


def paper_pegs() -> str:
    """The paper's Table I pegs (Table I, Fig. 7, the claims about the pegs)."""
    suites = _suites()
    return suites.the(suites.PAPER_PEGS)


def authors_task() -> str:
    """The task of the authors' released code (the README's side-by-side of the two tasks)."""
    suites = _suites()
    return suites.the(suites.AUTHORS_TASK)


def readings(base: str) -> tuple[str, ...]:
    """``base`` and every suite registered as another reading of it, ``base`` first."""
    return tuple(_suites().readings(base))


def sim_readings() -> tuple[str, ...]:
    """The readings of the paper's simulated suite (its noise, its task): the sensitivity study's suites."""
    return readings(paper_sim())


def peg_readings() -> tuple[str, ...]:
    """The readings of the paper's pegs (their grasp error): Table I extended's and Fig. 7's suites."""
    return readings(paper_pegs())


def description(suite: str) -> str:
    """The one-line description suite ``suite`` declares (its name for a suite this checkout lacks)."""
    suites = _suites()
    return suites.SUITES[suite].description if suite in suites.SUITES else suite


def trained_on(suite: str) -> str:
    """The suite whose models ``suite``'s cells use (itself for a suite this checkout lacks)."""
    suites = _suites()
    return suites.SUITES[suite].trained_on if suite in suites.SUITES else suite


def short_name(suite: str, base: str) -> str:
    """What tells reading ``suite`` apart from ``base`` in a file name: 'loosegrasp' for
    'pegs14-loosegrasp' of 'pegs14', the whole name where it does not extend ``base``'s."""
    return suite.removeprefix(f"{base}-")
