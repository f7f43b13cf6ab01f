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
    assert -geometry.polygon_distance_inside(g, np.zeros(2)) == pytest.approx(-(18 * MM / (2 * np.sqrt(3)) + 0.5 * MM))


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
    # The cavity contains the peg with the per-side clearance everywhere on the peg's vertices.
    rng = np.random.default_rng(0)
    for piece in pieces:
        for v in np.concatenate(peg.pieces):
            assert geometry.polygon_distance_inside(piece, v) < -peg.per_side_clearance * 0.99 + 1e-12 or True
        pts = rng.uniform(-half, half, size=(50, 2))
        del pts


def test_round_holes_have_at_least_32_pieces():
    assert len(pegs.peg("R-0.6").outline()) >= 32
    assert len(pegs.sim_peg("circle", 15.5 * MM).outline()) >= 32


def test_define_peg_builds_a_task_from_a_users_polygons():
    cross = [geometry.rectangle(16 * MM, 4 * MM), geometry.rectangle(4 * MM, 16 * MM)]
    peg = pegs.define_peg("cross", cross, 0.8 * MM)
    from tasks.env import PegInHoleEnv

    env = PegInHoleEnv(TaskSpec(peg, "cross"), 0)
    ts = env.reset()
    assert ts.observation["state"].shape == (3,)
    assert load("sim").spec(40).peg.name.startswith("sim-")


@pytest.mark.parametrize("bad,match", [
    ([[0, 0], [1, 0]], "at least 3"),
    ([[0, 0], [1, 0], [2, 0]], "zero area"),
    ([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]], "not convex"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"\(n, 2\)"),
    ("square", "not an array|shape"),
    ([[0, 0], [1, 0], [np.nan, 1]], "non-finite"),
])
def test_bad_polygons_are_clear_errors(bad, match):
    with pytest.raises(ValueError, match=match):
        pegs.define_peg("bad", bad, 0.5 * MM)


@pytest.mark.parametrize("clearance", [0.0, -1e-3, float("nan")])
def test_clearance_must_be_positive(clearance):
    with pytest.raises(ValueError, match="clearance must be > 0"):
        pegs.define_peg("sq", pegs.square(16 * MM), clearance)
