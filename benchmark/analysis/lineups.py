"""The analysis's own named lineups: the few methods a table shows by name, declared as data here.

Every figure and report places methods by their declared roles (``benchmark.analysis.roles``); a
handful of tables instead compare a chosen few, and those choices are made here, in one place:
Table I's rows beside the paper's published numbers, the baseline every learned method's gain is
set against, and the rows of the README's verdict table of the two tasks. The paper's own lists
are in ``benchmark.analysis.paper``, the claims' named comparisons in
``benchmark.analysis.claims.data``.
"""

from __future__ import annotations

TABLE_I: tuple[str, ...] = ("mrpl", "mrpl-privileged", "pearl")
"""Table I's rows, shown even where not run: the paper's two methods (those whose published
numbers ``benchmark/data/paper_table1.csv`` holds) and our privileged variant beside MRPL."""
TABLE_I_WHERE_RUN: tuple[str, ...] = (
    "mrpl-demogoal",
    "mrpl-spiral",
    "mrpl-spiral-trials",
    "he-spiral",
    "he-spiral-trials",
)
"""Table I's further rows where their cells exist: our non-privileged extensions (z the
demonstration's end state; the residual over the spiral search, alone and reading its trials) and
the practitioner's spiral search around the demonstration's goal, alone and continued across trials."""
SEARCH_BASELINE = "random-search"
"""The search that learns nothing, against which every learned method's zero-trial is set (gains)."""
FINDINGS: tuple[str, ...] = ("mrpl", "mrpl-demogoal", "mrpl-demogoal-ten", "mrpl-spiral")
"""The learned methods whose zero-trial success the README's verdict table sets against each
baseline: the paper's MRPL and our extension that fuses one demonstration without simulator
knowledge (reading the demonstration's end state, or its TEN's reading of the demonstration)."""
FINDINGS_NOTES: tuple[tuple[str, str], ...] = (
    ("mrpl", " (the paper's)"),
    ("mrpl-demogoal", " (our extension, no simulator knowledge)"),
    ("mrpl-demogoal-ten", " (the same model, z from its TEN)"),
    ("mrpl-spiral", " (our extension, the residual over the spiral search)"),
)
"""What the verdict table says after each of ``FINDINGS``' names."""
PROBE = "he-probe"
"""The probe that learns nothing and reads the goal off the reward where the reward carries it."""
