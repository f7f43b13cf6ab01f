"""What a physics fingerprint (``tools.physics_fingerprint``) holds in common with the one it is
compared with, and the tolerances of that comparison: :func:`compare` lists every way a measured
fingerprint departs from a recorded one (the behaviour a faster physics must hold)."""

from __future__ import annotations

import numpy as np

from tasks import pegs

MM = 1e-3
QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9, 0.99)
"""The quantiles of the touched steps' peak contact force a fingerprint records."""
EXPERT = "expert"
"""pi_H on each episode's true goal (``TaskOracle.expert_rollouts``)."""


# The tolerances of :func:`compare` (the behaviour a faster physics must hold).
SUCCESS_POINTS = 0.03
"""HE-NG / HE-DG success within 3 points (on >= 200 episodes; a run of fewer allows 2 episodes)."""
EXPERT_EPISODES_PER_PEG = 1
"""The expert's successes per peg label within one episode of the recorded count."""
INSERTION_STEPS = 1.0
FORCE_QUANTILE_REL, FORCE_QUANTILE_ABS = 0.15, 1.5
"""Each quantile of the touched steps' peak force within 15 % or 1.5 N (whichever is larger)."""
KS_MAX = 0.15
"""The two-sample Kolmogorov-Smirnov distance of the episodes' largest peak forces."""
NEW_PENETRATION_UM = 10.0
"""The deepest contact of a probe or of the episodes at most 10 um over the recorded one, and under a
tenth of the peg's per-side clearance (the bound of ``tests/tasks/test_physics.py``) wherever the
recorded one is. (Main's physics breaks that bound once: HE-NG episodes on R-0.6 reach a 312 um deep
contact, the cylinder on the rim's mesh pieces; no probe reaches it.)"""
RIM_SINK_UM = 10.0
"""A rim press sinks (tilt and contact) at most 10 um more than recorded; a tunnel would be millimetres."""
END_DEPTH_UM = 5.0


def ks_distance(a, b) -> float:
    """The two-sample Kolmogorov-Smirnov statistic: the largest gap between the empirical CDFs."""
    a, b = np.sort(np.asarray(a, float)), np.sort(np.asarray(b, float))
    grid = np.concatenate([a, b])
    return float(
        np.max(
            np.abs(np.searchsorted(a, grid, "right") / len(a) - np.searchsorted(b, grid, "right") / len(b))
        )
    )


def _per_side_um(label: str) -> float:
    if label.startswith("sim-"):
        shape, size = label.split("-")[1], 16 * MM
        return pegs.sim_peg(shape, size).per_side_clearance * 1e6
    return pegs.peg(label).per_side_clearance * 1e6


def compare(expected: dict, measured: dict) -> list[str]:
    """Every way ``measured`` (a full or quick fingerprint) departs from ``expected`` beyond the
    tolerances above, one line each; empty when the behaviour holds."""
    problems = []
    for key, e in expected["rollouts"].items():
        m = measured["rollouts"].get(key)
        problems += [f"{key}: not measured"] if m is None else _rollout_problems(key, e, m)
    for label, e in expected["probes"].items():
        problems += _probe_problems(label, e, measured["probes"][label])
    for label, e in expected.get("episode_penetration", {}).items():
        m = measured["episode_penetration"][label]
        bound = 0.1 * _per_side_um(label)
        if m["deepest_um"] > e["deepest_um"] + NEW_PENETRATION_UM or (
            m["deepest_um"] >= bound > e["deepest_um"]
        ):
            problems.append(
                f"episodes {label}: deepest contact {m['deepest_um']} um "
                f"(recorded {e['deepest_um']}, bound {bound:.0f})"
            )
    return problems


def _rollout_problems(key: str, e: dict, m: dict) -> list[str]:
    """How the rollouts ``m`` of ``key`` (suite/policy) depart from the recorded ``e``."""
    problems = []
    policy = key.split("/")[1]
    if policy == EXPERT:
        for label, (won, n) in e["success_per_label"].items():
            got = m["success_per_label"][label][0]
            if abs(got - won) > EXPERT_EPISODES_PER_PEG:
                problems.append(f"{key} {label}: expert succeeded {got}/{n}, recorded {won}/{n}")
    else:
        allowed = SUCCESS_POINTS if e["episodes"] >= 200 else max(SUCCESS_POINTS, 2.0 / e["episodes"])
        if abs(m["success"] - e["success"]) > allowed + 1e-9:
            problems.append(
                f"{key}: success {m['success']:.3f}, recorded {e['success']:.3f} (+-{allowed:.3f})"
            )
    if (e["mean_insertion_step"] is None) != (m["mean_insertion_step"] is None) or (
        e["mean_insertion_step"] is not None
        and abs(m["mean_insertion_step"] - e["mean_insertion_step"]) > INSERTION_STEPS
    ):
        problems.append(
            f"{key}: mean insertion step {m['mean_insertion_step']}, recorded {e['mean_insertion_step']}"
        )
    if e["step_peak_quantiles"] is not None:
        for q, x, y in zip(QUANTILES, e["step_peak_quantiles"], m["step_peak_quantiles"], strict=True):
            if abs(y - x) > max(FORCE_QUANTILE_REL * x, FORCE_QUANTILE_ABS):
                problems.append(f"{key}: peak-force quantile {q}: {y:.2f} N, recorded {x:.2f} N")
    ks = ks_distance(e["episode_peaks"], m["episode_peaks"])
    if ks > KS_MAX:
        problems.append(f"{key}: KS distance of the episodes' peak forces {ks:.3f} > {KS_MAX}")
    return problems


def _probe_problems(label: str, e: dict, m: dict) -> list[str]:
    """How the probes ``m`` of peg ``label`` depart from the recorded ``e``."""
    problems = []
    bound = 0.1 * _per_side_um(label)
    for press in e:
        deep, base = m[press]["deepest_um"], e[press]["deepest_um"]
        if deep > base + NEW_PENETRATION_UM or (deep >= bound > base):
            problems.append(
                f"probe {label} {press}: deepest contact {deep} um (recorded {base}, bound {bound:.0f})"
            )
    if abs(m["aligned"]["end_depth_um"] - e["aligned"]["end_depth_um"]) > END_DEPTH_UM:
        problems.append(
            f"probe {label}: aligned end depth {m['aligned']['end_depth_um']} um, "
            f"recorded {e['aligned']['end_depth_um']}"
        )
    for press in ("rim_40", "rim_80"):
        sink, base = m[press]["below_rim_um"], e[press]["below_rim_um"]
        if sink > base + RIM_SINK_UM:
            problems.append(f"probe {label} {press}: {sink} um below the rim, recorded {base} (tunnelling?)")
    return problems
