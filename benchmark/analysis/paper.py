"""What the paper's figures show: the methods each draws, which a figure's caption names when missing.

These lists choose nothing that is drawn: each figure draws the methods the results hold by their
declared roles (``benchmark.analysis.roles``). They only say which of the paper's own methods a
figure expected, so that its caption can say which are missing. The paper's named comparisons live
with the claims (``benchmark.analysis.claims.data``), its Table I numbers in
``benchmark/data/paper_table1.csv``.
"""

from __future__ import annotations

FIG3A: tuple[str, ...] = ("mrpl", "pearl", "maml")
"""The paper's Fig. 3a: meta-training curves."""
FIG3B: tuple[str, ...] = ("mrpl", "pearl", "maml", "random-search", "he-ng", "he-dg")
"""The paper's Fig. 3b: adaptation curves, its methods and its baselines."""
FIG4: tuple[str, ...] = ("mrpl", "mrpl-nodemo", "mrpl-noresi", "mrpl-noresi-nodemo")
"""The paper's Fig. 4: MRPL and its three ablations."""
FIG7: tuple[str, ...] = FIG3B + FIG4[1:]
"""The paper's Fig. 7: every method of Fig. 3b and Fig. 4 on the pegs."""
