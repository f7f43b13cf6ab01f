"""Captions name the episode end beside the reward, on cells the runner wrote (copied shipped cells).

A shipped cell's config.json records no episode end: it was made when every episode ended at its
first success, so the analysis reads it as ``terminal``. A cell recording ``fixed-horizon`` is
captioned so, and suites whose cells differ are captioned MIXED with their counts.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from benchmark.analysis import frames
from benchmark.analysis.frames import load_results

REPO = Path(__file__).resolve().parents[2]
CELLS = {
    ("sim", "he-ng"): REPO / "results/reference/default/sim/he-ng",
    ("sim-authors", "he-ng"): REPO / "results/authors/authors/sim-authors/he-ng",
}


def _store(tmp_path: Path) -> Path:
    """A profile folder holding seed 0 of each of ``CELLS`` (a results folder of two suites)."""
    profile = tmp_path / "results" / "mixed"
    for (suite, method), source in CELLS.items():
        shutil.copytree(source / "seed=0", profile / suite / method / "seed=0")
    return profile


def _set_episode_end(cell: Path, reading: str | None) -> None:
    config = json.loads((cell / "config.json").read_text())
    config.pop("episode_end", None)
    if reading is not None:
        config["episode_end"] = reading
    (cell / "config.json").write_text(json.dumps(config))


def test_a_cell_recording_no_episode_end_is_read_and_captioned_as_terminal(tmp_path):
    profile = _store(tmp_path)
    results = load_results(profile)
    assert {c.episode_end for c in results.cells} == {frames.LEGACY_EPISODE_END} == {"terminal"}
    for suite in ("sim", "sim-authors"):
        caption = results.reward_caption([suite])
        assert caption.startswith("Reward: ")
        assert caption.endswith("Episode end: terminal, an episode ends at its first success.")


def test_the_fixed_horizon_and_a_mixed_suite_are_captioned(tmp_path):
    profile = _store(tmp_path)
    authors = profile / "sim-authors" / "he-ng" / "seed=0"
    _set_episode_end(authors, "fixed-horizon")
    _set_episode_end(profile / "sim" / "he-ng" / "seed=0", "terminal")
    results = load_results(profile)
    caption = results.reward_caption(["sim-authors"])
    assert caption.startswith("Reward: true-distance")
    assert "Episode end: fixed-horizon, every episode runs its 50 steps" in caption
    assert results.reward_caption(["sim"]).endswith(
        "Episode end: terminal, an episode ends at its first success."
    )
    assert "Episode ends MIXED: fixed-horizon (1 cells), terminal (1 cells)." in results.reward_caption()
    assert results.episode_end_caption(["pegs14"]) == ""  # no cells: the reward's caption says so
