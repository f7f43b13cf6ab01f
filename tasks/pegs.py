"""Peg cross-sections, the 14 pegs of the paper's Table I, and ``define_peg`` for users' own pegs.

The paper (§V-C, Fig. 5) names the pegs and their nominal clearances but not their sizes. The
sizes chosen here are realistic for 3-D printed pegs of that kind (15-20 mm across):

=====  ==========================================================  ================
label  cross-section                                               total clearance
=====  ==========================================================  ================
S-*    square, 16 mm side                                          2 mm / 0.6 mm
R-*    round, 16 mm diameter (a cylinder; 16-/24-gon hole)         2 mm / 0.6 mm
SC-*   semicircle, 20 mm diameter (flat side 20 mm, 10 mm deep)    2 mm / 0.6 mm
       (an 8- or 14-segment arc)
T-*    equilateral triangle, 18 mm side                            2 mm / 0.6 mm
H-*    regular hexagon, 16 mm across flats                         2 mm / 0.6 mm
G-*    gear: 14 mm root disk (16-gon), 8 teeth 3 x 2 mm, 18 mm tip  2 mm / 0.6 mm
USB    USB-A plug shell, 12.0 x 4.5 mm                             0.4 mm
RJ45   RJ45 plug body 11.68 x 6.0 mm with a 4 x 1.5 mm latch        0.3 mm
=====  ==========================================================  ================

Connector clearances: a USB-A receptacle opening is about 12.5 x 5.1 mm around the 12.0 x 4.5 mm
shell, but its spring tabs take most of that play, so 0.4 mm total (0.2 mm a side) is modelled;
an RJ45 jack is about 11.9-12.0 mm wide for the 11.68 mm plug, so 0.3 mm total (0.15 mm a side).

A hole is the peg profile grown by half the nominal clearance on every side (mitred corners, so
every flank has exactly that per-side clearance). ``define_peg`` builds a ``PegSpec`` from any
convex polygon or union of convex polygons (star-shaped about the origin) and a clearance.
Round shapes are polygons, since MuJoCo collides convex pieces and a hole of an n-gon is n of
them. Every piece near the peg costs a convex narrow phase per substep (about 1 us each, whether
or not it touches), so the side count is the least that keeps the polygon within
``ARC_DEVIATION`` (a quarter) of the per-side clearance of the true arc (``arc_sides``): a round
hole is the n-gon circumscribed about the true hole circle, so its flats have exactly the nominal
clearance and its corners at most a quarter more (R-0.6: 24 sides, corners 72 um out at 0.3 mm
clearance; R-2: 16 sides; a ``sim`` circle 16 or 20); a semicircle's arc is inscribed in the
true arc and its hole is the grown polygon, so its clearance is exact and only its roundness is
off, by at most the same bound (SC-0.6: 14 segments, SC-2: 8). The former 32-gons (32-segment
arcs) cost twice the square pegs' time per step. The gear's root disk is a 16-gon (the teeth,
not the root, decide that fit). Lengths are metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tasks import geometry

MM = 1e-3
MAX_CHAMFER = 2 * MM
"""A chamfer must leave the rim ring (4 mm wide) and the hole wall (15 mm deep) a solid part."""


@dataclass(frozen=True, eq=False)
class PegSpec:
    """A peg: its convex pieces, the total nominal clearance of its hole, and an optional chamfer.

    ``pieces`` are convex CCW polygons (metres) whose union is the peg cross-section, centred on
    the peg axis. ``hole_pieces`` override the cavity (for pegs tried in a hole of another shape);
    by default the cavity is ``pieces`` grown by ``clearance / 2``.
    """

    name: str
    pieces: tuple[np.ndarray, ...]
    clearance: float
    chamfer: float = 0.0
    cavity_pieces: tuple[np.ndarray, ...] | None = None
    round_radius: float = 0.0
    """When > 0 the peg collides as a cylinder of this radius (inscribed in its single polygon);
    MuJoCo's analytic cylinder is cheaper than a 32-gon mesh. The hole is still built from the
    polygon, so its flats keep exactly the per-side clearance."""

    @property
    def per_side_clearance(self) -> float:
        return self.clearance / 2

    def cavity(self) -> tuple[np.ndarray, ...]:
        """The convex pieces of the hole's cavity (grown pieces, or the override)."""
        if self.cavity_pieces is not None:
            return self.cavity_pieces
        return tuple(geometry.offset_polygon(p, self.clearance / 2) for p in self.pieces)

    def outline(self) -> np.ndarray:
        """The cavity outline (CCW), the boundary of the union of the cavity pieces."""
        return geometry.union_outline(self.cavity())

    @property
    def radius(self) -> float:
        """Largest distance of a peg vertex from the axis."""
        return float(max(np.max(np.linalg.norm(p, axis=1)) for p in self.pieces))

    def key(self) -> tuple:
        """A hashable identity of the geometry (for caching compiled models)."""
        cav = None if self.cavity_pieces is None else tuple(p.round(12).tobytes() for p in self.cavity_pieces)
        return (
            tuple(p.round(12).tobytes() for p in self.pieces),
            round(self.clearance, 12),
            round(self.chamfer, 12),
            cav,
            round(self.round_radius, 12),
        )


def define_peg(
    name: str,
    polygons: object,
    clearance: float,
    chamfer: float = 0.0,
    cavity: object = None,
    round_radius: float = 0.0,
) -> PegSpec:
    """Build a peg from a convex polygon or a list of convex polygons (metres) and a total clearance.

    The union must be star-shaped about the origin (the peg axis). ``chamfer`` (m, 45 degrees,
    at most MAX_CHAMFER) is cut into the hole's rim and needs a convex hole outline; ``cavity``
    replaces the grown peg by other convex pieces (a peg tried in a hole of another shape).
    Raises ValueError naming the problem for a clearance of zero or below, a bad chamfer, or a
    polygon that is not one. ``PegInHoleEnv(TaskSpec(define_peg(...), label))`` is its task.
    """
    if not isinstance(name, str) or not name:
        raise ValueError("peg name must be a non-empty string")
    if not np.isfinite(clearance) or clearance <= 0:
        raise ValueError(f"peg {name!r}: clearance must be > 0 m, got {clearance!r}")
    if not np.isfinite(chamfer) or not 0 <= chamfer <= MAX_CHAMFER:
        raise ValueError(f"peg {name!r}: chamfer must be in [0, {MAX_CHAMFER}] m, got {chamfer!r}")
    pieces = _as_pieces(name, polygons)
    cav = None if cavity is None else _as_pieces(name + " cavity", cavity)
    if round_radius:
        inradius = geometry.polygon_distance_inside(pieces[0], np.zeros(2)) if len(pieces) == 1 else -1.0
        if not round_radius > 0 or inradius < round_radius * (1 - 1e-9):
            raise ValueError(f"peg {name!r}: round_radius needs one polygon with inradius >= it")
    spec = PegSpec(
        name=name,
        pieces=pieces,
        clearance=float(clearance),
        chamfer=float(chamfer),
        cavity_pieces=cav,
        round_radius=float(round_radius),
    )
    outline = geometry.union_outline(spec.cavity())  # raises if the hole cannot be built
    if chamfer > 0:
        try:
            geometry.as_convex_polygon(outline)
        except ValueError:
            raise ValueError(f"peg {name!r}: a chamfer needs a convex hole outline") from None
    return spec


def _as_pieces(name: str, polygons: object) -> tuple[np.ndarray, ...]:
    arr = None
    try:
        arr = np.asarray(polygons, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.ndim == 2:
        polygons = [arr]
    if not isinstance(polygons, Sequence | np.ndarray) or len(polygons) == 0:
        raise ValueError(f"peg {name!r}: expected a polygon or a non-empty list of polygons")
    return tuple(geometry.as_convex_polygon(p, f"peg {name!r} piece {i}") for i, p in enumerate(polygons))


# --- cross-sections ---------------------------------------------------------------------------

ARC_DEVIATION = 0.25
"""The most a polygonal arc may stray from the true arc, as a fraction of the per-side clearance."""


def arc_sides(radius: float, clearance: float, full_turn: bool = True) -> int:
    """The fewest sides (a multiple of 4 for a full turn, of 2 for a half turn) whose polygon stays
    within ``ARC_DEVIATION`` of the per-side clearance (``clearance / 2``) of a circle of ``radius``.

    A full turn is circumscribed (its corners stand out ``radius * (1 / cos(pi / n) - 1)``), a half
    turn inscribed (its chords sag ``radius * (1 - cos(pi / 2n))``, n sides over half a turn).
    """
    if not (radius > 0 and clearance > 0):
        raise ValueError(f"arc_sides needs radius > 0 and clearance > 0, got {radius!r}, {clearance!r}")
    bound = ARC_DEVIATION * clearance / 2
    step = 4 if full_turn else 2
    n = step
    while arc_deviation(radius, n, full_turn) > bound:
        n += step
    return n


def arc_deviation(radius: float, sides: int, full_turn: bool = True) -> float:
    """How far the polygon of ``arc_sides`` strays from the true arc of ``radius`` (m)."""
    if full_turn:
        return radius * (1 / np.cos(np.pi / sides) - 1)
    return radius * (1 - np.cos(np.pi / (2 * sides)))


def square(side: float) -> list[np.ndarray]:
    return [geometry.rectangle(side, side)]


def round_(diameter: float, clearance: float) -> list[np.ndarray]:
    """A round peg's polygon, for a hole of total ``clearance``; the peg itself collides as a cylinder.

    Circumscribed about the circle: its flats touch the round peg, so the hole grown from it has
    exactly the nominal clearance at its flats and at most ``ARC_DEVIATION`` of it more at corners.
    """
    sides = arc_sides((diameter + clearance) / 2, clearance)
    return [geometry.regular_polygon(sides, diameter / 2 / np.cos(np.pi / sides), phase=np.pi / sides)]


def triangle(side: float) -> list[np.ndarray]:
    # Centroid at the origin, one vertex pointing along +y.
    return [geometry.regular_polygon(3, side / np.sqrt(3), phase=np.pi / 2)]


def semicircle(diameter: float, clearance: float) -> list[np.ndarray]:
    """A half disk whose arc is inscribed in the true one, for a hole of total ``clearance``.

    Centred on the centroid of the half disk (4r / 3pi above the flat side).
    """
    r = diameter / 2
    a = np.linspace(0, np.pi, arc_sides(r, clearance, full_turn=False) + 1)
    arc = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    return [arc - [0.0, 4 * r / (3 * np.pi)]]


def hexagon(across_flats: float) -> list[np.ndarray]:
    return [geometry.regular_polygon(6, across_flats / np.sqrt(3))]


def gear(root_diameter: float, teeth: int, tooth_width: float, tooth_height: float) -> list[np.ndarray]:
    r = root_diameter / 2
    core = geometry.regular_polygon(16, r / np.cos(np.pi / 16), phase=np.pi / 16)
    out = [core]
    for k in range(teeth):
        a = 2 * np.pi * k / teeth
        # A tooth from well inside the root circle out to the tip radius.
        tooth = geometry.rectangle(
            tooth_height + r * 0.3, tooth_width, center=(r + tooth_height / 2 - r * 0.15, 0)
        )
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        out.append(tooth @ rot.T)
    return out


def usb_a() -> list[np.ndarray]:
    return [geometry.rectangle(12.0 * MM, 4.5 * MM)]


def rj45() -> list[np.ndarray]:
    body = geometry.rectangle(11.68 * MM, 6.0 * MM)
    latch = geometry.rectangle(4.0 * MM, 1.5 * MM + 1.0 * MM, center=(0.0, 3.0 * MM + 0.25 * MM))
    return [body, latch]


_SHAPES = {  # cross-section from the total clearance (round shapes pick their side count from it)
    "S": lambda clr: square(16 * MM),
    "R": lambda clr: round_(16 * MM, clr),
    "SC": lambda clr: semicircle(20 * MM, clr),
    "T": lambda clr: triangle(18 * MM),
    "H": lambda clr: hexagon(16 * MM),
    "G": lambda clr: gear(14 * MM, 8, 3 * MM, 2 * MM),
}

PEGS14_LABELS = (
    "S-2",
    "S-0.6",
    "R-2",
    "R-0.6",
    "SC-2",
    "SC-0.6",
    "T-2",
    "T-0.6",
    "H-2",
    "H-0.6",
    "G-2",
    "G-0.6",
    "USB",
    "RJ45",
)


def peg(label: str, chamfer: float = 0.0) -> PegSpec:
    """One of the 14 pegs of Table I by its label (``"S-0.6"``, ``"USB"``, ...), optionally chamfered.

    The suites use no chamfer (the paper's printed holes and the connectors' receptacles have
    sharp edges at this scale); ``chamfer`` (m, 45 degrees) is for users' variants.
    """
    if label == "USB":
        return define_peg("USB", usb_a(), 0.4 * MM, chamfer)
    if label == "RJ45":
        return define_peg("RJ45", rj45(), 0.3 * MM, chamfer)
    shape, _, clr = label.partition("-")
    if shape not in _SHAPES or clr not in ("2", "0.6"):
        raise KeyError(f"unknown peg {label!r}; known: {', '.join(PEGS14_LABELS)}")
    clearance = float(clr) * MM
    return define_peg(
        label, _SHAPES[shape](clearance), clearance, chamfer, round_radius=8 * MM if shape == "R" else 0.0
    )


def sim_peg(shape: str, size: float, hole_size: float = 17 * MM) -> PegSpec:
    """A peg of the simulated suite (§V-B): circle or square of ``size``, in a hole of ``hole_size``.

    The hole has the same shape as the peg; its clearance is ``hole_size - size`` in total.
    """
    if shape not in ("circle", "square"):
        raise KeyError(f"unknown sim peg shape {shape!r}; known: circle, square")
    if hole_size <= size:
        raise ValueError(f"sim peg: hole size {hole_size} must exceed peg size {size}")
    pieces = round_(size, hole_size - size) if shape == "circle" else square(size)
    return define_peg(
        f"sim-{shape}", pieces, hole_size - size, round_radius=size / 2 if shape == "circle" else 0.0
    )
