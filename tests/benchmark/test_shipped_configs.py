"""Every shipped cell's config.json is what its profile resolves to today, byte for byte.

The grid plans each shipped profile's cells as ``run`` would and writes each planned config as
config.json is written (``canonical_json``); every cell folder the shipped results hold must
have exactly those bytes. A profile rewritten to state its shared settings once, or any change
to how settings resolve, that moved one value of one cell fails here, before a run would refuse
the cell as stale. The shipped cells were made on CPUs without native bfloat16, so the precision
a profile leaves unset resolves to float32 here, as it did there; the `long` runs were made before
config.json recorded the suite's reward reading, so their cells are compared without it. Every
shipped cell predates the episode-end record: one of a ``terminal`` suite ran exactly that and is
compared without it (the store reads its absence as ``terminal``); one of a ``fixed-horizon``
suite (``sim-authors`` in ``results/authors``) ran ``terminal`` episodes and is stale until
regenerated (issue 44, item 2): the store must refuse it, in one line, as stale.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmark import store
from benchmark.config import load_profile
from benchmark.runner.grid import plan
from benchmark.store import CONFIG, cell_dir
from benchmark.store.files import canonical_json

REPO = Path(__file__).resolve().parents[2]
SHIPPED = {
    "default": REPO / "results/reference",
    "authors": REPO / "results/authors",
    "studies": REPO / "results/studies",
    "termination": REPO / "results/studies",
    "long": REPO / "results/long",
    "long-authors": REPO / "results/long",
}
"""Each shipped profile and the results folder holding its cells (``<folder>/<profile>/...``)."""


@pytest.mark.parametrize("profile", sorted(SHIPPED))
def test_every_shipped_config_json_is_what_its_profile_resolves_to(profile, monkeypatch, tmp_path):
    monkeypatch.setattr("agents.precision.cpu_has_native_bf16", lambda *args: False)
    root = SHIPPED[profile]
    compared = stale = 0
    for spec in plan(load_profile(profile), tmp_path, check_disk=False):
        shipped = cell_dir(root / profile, spec.cell) / CONFIG
        if not shipped.is_file():
            continue
        expected = dict(spec.config)
        recorded = json.loads(shipped.read_text())
        if "reward" not in recorded:
            expected.pop("reward")  # made before config.json recorded the reading
        if "episode_end" not in recorded:  # made before config.json recorded the episode end
            if expected.pop("episode_end") != store.episode_end_reading(recorded):
                with pytest.raises(store.StoreError, match=r"is stale: .*episode-end reading 'terminal'"):
                    store.check_config(shipped.parent, spec.config, spec.cell)
                stale += 1
                continue
        assert canonical_json(expected) == shipped.read_bytes(), f"{profile}: {spec.cell}"
        compared += 1
    assert compared + stale > 0, f"no shipped cell of profile {profile} under {root}"
