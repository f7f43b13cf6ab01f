"""The physics in force holds the behaviour fingerprinted from the physics before issue 30.

``tests/expected/physics_fingerprint.json`` was measured by ``tools/physics_fingerprint.py`` on
main's physics (0.5 ms, ``solref 0.001``; the commit is in the file). The comparison and its
tolerances are ``tools.physics_fingerprint.compare``: the expert's successes per peg within one
episode of the recorded count; HE-NG and HE-DG success within 3 points (>= 200 episodes on
``sim`` and ``pegs14``; runs of fewer episodes allow 2 episodes); the mean insertion step within 1;
every quantile of the touched steps' peak force within 15 % or 1.5 N and the KS distance of the
episodes' largest peak forces at most 0.15; the deepest contact of every probe and episode at most
10 um over the recorded one and under a tenth of the per-side clearance; a rim press sinking at
most 10 um more than recorded (no tunnelling); the aligned peg's end depth within 5 um.

The fast test runs the quick subset (about 20 s); the full fingerprint (every suite, >= 200
episodes of HE-NG and HE-DG on ``sim`` and ``pegs14``; about 10 minutes on one thread) is slow.
"""

import copy
import json
from pathlib import Path

import pytest

from tools import physics_fingerprint as fp

EXPECTED = json.loads(
    (Path(__file__).parents[1] / "expected" / "physics_fingerprint.json").read_text(encoding="utf-8")
)


def test_the_recorded_fingerprint_covers_what_the_issue_asks():
    full = EXPECTED["full"]
    for suite in ("sim", "pegs14"):
        for policy in ("he-ng", "he-dg"):
            assert full["rollouts"][f"{suite}/{policy}"]["episodes"] >= 200
    for suite in fp.suites.names():
        assert f"{suite}/expert" in full["rollouts"]
    assert set(fp.pegs.PEGS14_LABELS) <= set(full["probes"])
    assert set(full["episode_penetration"]) == set(fp.PEGS_06)


def test_compare_flags_each_kind_of_departure():
    full = EXPECTED["full"]
    assert fp.compare(full, full) == []
    cases = {
        "success": lambda m: m["rollouts"]["sim/he-ng"].update(
            success=full["rollouts"]["sim/he-ng"]["success"] + 0.04
        ),
        "expert": lambda m: m["rollouts"]["pegs14/expert"]["success_per_label"]["USB"].__setitem__(0, 13),
        "insertion": lambda m: m["rollouts"]["pegs14/he-dg"].update(
            mean_insertion_step=full["rollouts"]["pegs14/he-dg"]["mean_insertion_step"] + 1.5
        ),
        "force": lambda m: m["rollouts"]["sim/he-ng"].update(
            episode_peaks=[x * 1.5 for x in full["rollouts"]["sim/he-ng"]["episode_peaks"]]
        ),
        "tunnel": lambda m: m["probes"]["RJ45"]["rim_80"].update(below_rim_um=2000.0),
        "penetration": lambda m: m["episode_penetration"]["USB"].update(deepest_um=25.0),
    }
    for name, perturb in cases.items():
        measured = copy.deepcopy(full)
        perturb(measured)
        assert fp.compare(full, measured), f"a {name} departure went unflagged"


def test_physics_holds_the_quick_fingerprint():
    measured = fp.fingerprint(quick=True, log=lambda line: None)
    problems = fp.compare(EXPECTED["quick"], measured)
    assert not problems, "\n".join(problems)


@pytest.mark.slow
def test_physics_holds_the_full_fingerprint():
    measured = fp.fingerprint(quick=False, log=lambda line: None)
    problems = fp.compare(EXPECTED["full"], measured)
    assert not problems, "\n".join(problems)
