"""Geometry: polygon validation, growing by the clearance, convex hole pieces, define_peg."""

import numpy as np
import pytest

from tasks import geometry, pegs
from tasks.env import TaskSpec
from tasks.suites import load

MM = 1e-3


def test_offset_moves_every_edge_by_the_distance():
    sq = geometry.rectangle(10 * MM, 10 * MM)
    grown = geometry.offset_polygon(sq, 0.3 * MM)
    assert np.allclose(np.abs(grown), 5.3 * MM)
    tri = pegs.triangle(18 * MM)[0]
    g = geometry.offset_polygon(tri, 0.5 * MM)
    # Inradius of an equilateral triangle is side / (2 sqrt 3); it grows by the distance.
    inradius = 18 * MM / (2 * np.sqrt(3))
    assert geometry.polygon_distance_inside(g, np.zeros(2)) == pytest.approx(inradius + 0.5 * MM)


@pytest.mark.parametrize("label", pegs.PEGS14_LABELS)
def test_hole_pieces_are_convex_and_tile_the_ring(label):
    peg = pegs.peg(label)
    outline = peg.outline()
    half = float(np.max(np.abs(outline))) + 4 * MM
    pieces = geometry.hole_pieces(outline, half)
    area = sum(geometry.signed_area(p) for p in pieces)
    assert area == pytest.approx((2 * half) ** 2 - geometry.signed_area(outline), rel=1e-9)
    for p in pieces:
        geometry.as_convex_polygon(p)  # raises if not convex
    # The peg grown by 90 % of its per-side clearance still touches no piece of the block.
    grown = np.concatenate([geometry.offset_polygon(p, 0.9 * peg.per_side_clearance) for p in peg.pieces])
    for piece in pieces:
        assert max(geometry.polygon_distance_inside(piece, v) for v in grown) <= 1e-12
    # Grown by 110 %, a convex peg reaches into the block on every side.
    if len(peg.pieces) == 1:
        over = geometry.offset_polygon(peg.pieces[0], 1.1 * peg.per_side_clearance)
        mids = 0.5 * (over + np.roll(over, -1, axis=0))
        assert all(max(geometry.polygon_distance_inside(p, m) for p in pieces) > 0 for m in mids)


ROUND_PEGS = {
    "R-2": pegs.peg("R-2"),
    "R-0.6": pegs.peg("R-0.6"),
    "sim 15 mm": pegs.sim_peg("circle", 15 * MM),
    "sim 16 mm": pegs.sim_peg("circle", 16 * MM),
}


@pytest.mark.parametrize("label", sorted(ROUND_PEGS))
def test_a_round_hole_is_the_true_hole_within_a_quarter_of_the_clearance(label):
    """Every point of the cavity outline lies between the true hole circle and that circle grown by
    ARC_DEVIATION (a quarter) of the per-side clearance; its flats touch the true circle."""
    peg = ROUND_PEGS[label]
    true_radius = peg.round_radius + peg.per_side_clearance
    outline = peg.outline()
    dense = np.concatenate(
        [
            a + np.linspace(0, 1, 51)[:, None] * (b - a)
            for a, b in zip(outline, np.roll(outline, -1, 0), strict=True)
        ]
    )
    radii = np.linalg.norm(dense, axis=1)
    assert radii.min() == pytest.approx(true_radius, abs=1e-12)
    assert radii.max() - true_radius <= pegs.ARC_DEVIATION * peg.per_side_clearance
    assert pegs.ARC_DEVIATION <= 0.25
    # The least such polygon: one more step of sides would be needed for a tighter bound.
    fewer = len(outline) - 4
    assert pegs.arc_deviation(true_radius, fewer) > pegs.ARC_DEVIATION * peg.per_side_clearance


@pytest.mark.parametrize("label", ["SC-2", "SC-0.6"])
def test_a_semicircle_arc_is_the_true_arc_within_a_quarter_of_the_clearance(label):
    peg = pegs.peg(label)
    (poly,) = peg.pieces
    centre = np.array([0.0, -4 * 10 * MM / (3 * np.pi)])  # the arc's centre (the flat side's midpoint)
    mids = 0.5 * (poly[:-1] + poly[1:])  # the arc's chords (the last edge is the flat side)
    assert np.allclose(np.linalg.norm(poly - centre, axis=1), 10 * MM)
    sag = 10 * MM - np.linalg.norm(mids - centre, axis=1).min()
    assert sag <= pegs.ARC_DEVIATION * peg.per_side_clearance


def test_arc_sides_is_checked():
    with pytest.raises(ValueError, match="radius > 0 and clearance > 0"):
        pegs.arc_sides(8 * MM, 0.0)


def test_define_peg_builds_a_task_from_a_users_polygons():
    cross = [geometry.rectangle(16 * MM, 4 * MM), geometry.rectangle(4 * MM, 16 * MM)]
    peg = pegs.define_peg("cross", cross, 0.8 * MM)
    from tasks.env import PegInHoleEnv

    env = PegInHoleEnv(TaskSpec(peg, "cross"), 0)
    ts = env.reset()
    assert ts.observation["state"].shape == (3,)
    assert load("sim").spec(40).peg.name.startswith("sim-")


@pytest.mark.parametrize(
    "bad,match",
    [
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 0], [2, 0]], "zero area"),
        ([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]], "not convex"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"\(n, 2\)"),
        ("square", "not an array|shape"),
        ([[0, 0], [1, 0], [np.nan, 1]], "non-finite"),
    ],
)
def test_bad_polygons_are_clear_errors(bad, match):
    with pytest.raises(ValueError, match=match):
        pegs.define_peg("bad", bad, 0.5 * MM)


def test_chamfer_is_checked():
    with pytest.raises(ValueError, match="chamfer must be in"):
        pegs.peg("S-2", chamfer=-1e-3)
    with pytest.raises(ValueError, match="convex hole outline"):
        pegs.peg("G-2", chamfer=0.5 * MM)


@pytest.mark.parametrize("clearance", [0.0, -1e-3, float("nan")])
def test_clearance_must_be_positive(clearance):
    with pytest.raises(ValueError, match="clearance must be > 0"):
        pegs.define_peg("sq", pegs.square(16 * MM), clearance)
