"""The shipped figures are a complete set drawn from the shipped logs, cell for cell.

``paper_figures/`` is drawn from ``results/reference`` and ``paper_figures/authors/`` from
``results/authors``; each folder's record (``drawn-from.json``) lists every finished cell's
completion-marker hash (which covers its logs) and every file's hash. A log changed, added or
removed without redrawing, or a figure edited by hand, fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmark import store
from benchmark.runner import outputs

REPO = Path(__file__).resolve().parents[2]
SHIPPED = {"paper_figures": "results/reference", "paper_figures/authors": "results/authors"}


@pytest.mark.parametrize("figures", sorted(SHIPPED))
def test_shipped_figures_are_drawn_from_the_shipped_logs(figures: str) -> None:
    out = REPO / figures
    assert outputs.check_set(out) is None
    record = json.loads((out / outputs.RECORD).read_text())
    profile_dir = store.profile_to_read(REPO / SHIPPED[figures], None, lambda *_: None)
    drawn = outputs.sources(profile_dir)
    assert record["profile"] == drawn["profile"]
    assert record["cells"] == drawn["cells"], (
        f"redraw: python -m benchmark figures --results {SHIPPED[figures]}"
    )
