"""Planar geometry of peg cross-sections and of the holes cut for them.

MuJoCo collides a mesh as its convex hull, so every solid here is a union of *convex* prisms: a
non-convex peg (gear, RJ45) is a union of convex polygons, and a hole block is the region between
the cavity outline and an outer square, cut into convex pieces.

The pieces of a hole are a *fan* around the cavity centre, cut by rays from the centre through the
outline's convex corners: each piece is the part of the angular wedge between two such rays that
lies beyond the run of outline edges between them and inside the outer square. Within a run every
corner is reflex for the cavity, i.e. convex for the material (the gear's flank-root-flank
between two tooth slots, the RJ45 latch's base), so the piece is convex; a convex cavity has one
piece per edge. The pieces tile the block without gaps or overlaps. Fewer pieces is what makes
contact cheap: MuJoCo runs one convex narrow phase per piece near the peg, so the gear's 16
pieces cost half its former 32, for exactly the same solid. This needs a cavity that is
star-shaped about its centre (every peg of the paper is: the gear's teeth and the RJ45 latch are
visible from the centre); ``hole_pieces`` checks it and refuses other outlines.

All lengths are metres; polygons are (n, 2) float arrays, counter-clockwise.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

_EPS = 1e-12


def as_convex_polygon(points: object, name: str = "polygon") -> np.ndarray:
    """Validate ``points`` as a convex polygon and return it as a CCW (n, 2) float array.

    Raises ValueError naming the problem: not (n, 2), fewer than 3 vertices, non-finite, zero
    area, or not convex. Collinear vertices are kept (a subdivided edge is still convex).
    """
    try:
        poly = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} is not an array of 2-D points: {exc}") from None
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise ValueError(f"{name} must be an (n, 2) array of vertices, got shape {poly.shape}")
    if len(poly) < 3:
        raise ValueError(f"{name} needs at least 3 vertices, got {len(poly)}")
    if not np.all(np.isfinite(poly)):
        raise ValueError(f"{name} has non-finite vertices")
    area = signed_area(poly)
    if abs(area) < _EPS:
        raise ValueError(f"{name} has zero area (degenerate polygon)")
    if area < 0:
        poly = poly[::-1].copy()
    edges = np.roll(poly, -1, axis=0) - poly
    if np.any(np.linalg.norm(edges, axis=1) < 1e-9):
        raise ValueError(f"{name} has repeated consecutive vertices")
    nxt = np.roll(edges, -1, axis=0)
    cross = edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0]
    scale = np.max(np.abs(poly)) ** 2
    if np.any(cross < -1e-9 * scale):
        raise ValueError(f"{name} is not convex (split it into convex pieces)")
    # A convex polygon turns once: the edge angles must sum to 2*pi, not a multiple of it.
    turns = np.arctan2(cross, np.sum(edges * nxt, axis=1)).sum()
    if abs(turns - 2 * np.pi) > 1e-6:
        raise ValueError(f"{name} is self-intersecting")
    return poly


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area, positive for counter-clockwise vertices."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def regular_polygon(n: int, circumradius: float, phase: float = 0.0) -> np.ndarray:
    """A regular n-gon centred at the origin, first vertex at angle ``phase``."""
    a = phase + 2 * np.pi * np.arange(n) / n
    return np.stack([circumradius * np.cos(a), circumradius * np.sin(a)], axis=1)


def rectangle(width: float, height: float, center: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """Axis-aligned rectangle, CCW."""
    cx, cy = center
    w, h = width / 2, height / 2
    return np.array([[cx - w, cy - h], [cx + w, cy - h], [cx + w, cy + h], [cx - w, cy + h]])


def offset_polygon(poly: np.ndarray, distance: float) -> np.ndarray:
    """Grow a convex polygon by moving every edge outward by ``distance`` (mitred corners).

    Every side of the grown polygon is exactly ``distance`` from the matching side of the
    original, so a peg in the grown hole has that per-side clearance; acute corners get more room.
    """
    poly = as_convex_polygon(poly)
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # Offset line i: n_i . x = n_i . p_i + d. Vertex i of the result joins lines i-1 and i.
    prev_n = np.roll(normals, 1, axis=0)
    prev_c = np.sum(prev_n * np.roll(poly, 1, axis=0), axis=1) + distance
    cur_c = np.sum(normals * poly, axis=1) + distance
    out = np.empty_like(poly)
    for i in range(len(poly)):
        a = np.array([prev_n[i], normals[i]])
        det = np.linalg.det(a)
        if abs(det) < 1e-12:  # collinear edges: the vertex just moves along the normal
            out[i] = poly[i] + normals[i] * distance
        else:
            out[i] = np.linalg.solve(a, [prev_c[i], cur_c[i]])
    return out


def _inside_any(point: np.ndarray, polys: Sequence[np.ndarray], tol: float) -> bool:
    """True when ``point`` is strictly inside one of the convex polygons (by more than tol)."""
    for poly in polys:
        edges = np.roll(poly, -1, axis=0) - poly
        rel = point - poly
        cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
        lengths = np.linalg.norm(edges, axis=1)
        if np.all(cross > tol * lengths):
            return True
    return False


def union_outline(polys: Sequence[np.ndarray], center: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """Outline of a union of convex polygons that is star-shaped about ``center``, CCW.

    Its vertices are the polygon vertices and the pairwise edge crossings that no polygon covers,
    sorted by angle about the centre. Raises ValueError when the union is not star-shaped there.
    """
    polys = [as_convex_polygon(p, f"piece {i}") for i, p in enumerate(polys)]
    c = np.asarray(center, dtype=float)
    if len(polys) == 1:
        return polys[0]
    size = max(np.max(np.abs(p - c)) for p in polys)
    tol = 1e-9 * size
    candidates = [v for p in polys for v in p]
    segments = [(p[i], p[(i + 1) % len(p)]) for p in polys for i in range(len(p))]
    for i, (a, b) in enumerate(segments):
        for c2, d in segments[i + 1 :]:
            r, s = b - a, d - c2
            den = r[0] * s[1] - r[1] * s[0]
            if abs(den) < _EPS:
                continue
            q = c2 - a
            t = (q[0] * s[1] - q[1] * s[0]) / den
            u = (q[0] * r[1] - q[1] * r[0]) / den
            if -1e-12 <= t <= 1 + 1e-12 and -1e-12 <= u <= 1 + 1e-12:
                candidates.append(a + t * r)
    boundary = [v for v in candidates if not _inside_any(v, polys, tol)]
    pts = np.unique(np.round(np.array(boundary) / tol).astype(np.int64), axis=0) * tol
    rel = pts - c
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    order = np.argsort(ang, kind="stable")
    pts, ang = pts[order], ang[order]
    if np.any(np.diff(ang) < 1e-9):
        raise ValueError("the peg outline is not strictly star-shaped about its centre")
    # Every outline edge must lie on the union's boundary: its midpoint on some polygon's edge.
    outline = pts
    mids = 0.5 * (outline + np.roll(outline, -1, axis=0))
    for m in mids:
        if _inside_any(m, polys, tol) or not _inside_any(m + (c - m) * 1e-6, polys, -tol):
            raise ValueError("the peg outline is not star-shaped about its centre")
    return outline


def hole_pieces(
    outline: np.ndarray, half_extent: float, center: Sequence[float] = (0.0, 0.0)
) -> list[np.ndarray]:
    """Convex pieces of the square block [-half_extent, half_extent]^2 minus the cavity ``outline``.

    One piece per run of edges between two convex corners of the outline (see the module
    docstring); a run whose piece would not be convex (it spans half a turn or more) is split
    into one piece per edge. ``outline`` must be CCW and star-shaped about ``center``, and must
    fit inside the square.
    """
    c = np.asarray(center, dtype=float)
    outline = np.asarray(outline, dtype=float)
    if np.max(np.abs(outline)) >= half_extent:
        raise ValueError("the hole does not fit inside its block")
    n = len(outline)
    edges = np.roll(outline, -1, axis=0) - outline
    prev = np.roll(edges, 1, axis=0)
    turn = prev[:, 0] * edges[:, 1] - prev[:, 1] * edges[:, 0]
    convex = np.flatnonzero(turn > 1e-9 * np.max(np.abs(outline - c)) ** 2)
    pieces = []
    for k, start in enumerate(convex):
        stop = convex[(k + 1) % len(convex)]
        run = [(start + j) % n for j in range((stop - start) % n or n)]
        try:
            pieces.append(_fan_piece(outline, run, half_extent, c))
        except ValueError:  # not convex as one piece: one piece per edge
            pieces.extend(_fan_piece(outline, [i], half_extent, c) for i in run)
    return pieces


def _fan_piece(outline: np.ndarray, run: list[int], half_extent: float, c: np.ndarray) -> np.ndarray:
    """The part of the block beyond the outline edges ``run`` (consecutive indices), between the
    rays from ``c`` through the run's first and last vertices; raises ValueError if not convex."""
    n = len(outline)
    chain = outline[[*run, (run[-1] + 1) % n]]
    rel = chain - c
    a0 = np.arctan2(rel[0, 1], rel[0, 0])
    sweep = (np.arctan2(rel[-1, 1], rel[-1, 0]) - a0) % (2 * np.pi)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * half_extent
    corner_sweep = (np.arctan2(corners[:, 1] - c[1], corners[:, 0] - c[0]) - a0) % (2 * np.pi)
    inner = [corners[k] for k in np.argsort(corner_sweep) if 0 < corner_sweep[k] < sweep]

    def on_square(direction: np.ndarray) -> np.ndarray:
        # The point where the ray from c along ``direction`` leaves the square.
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.min(np.where(direction != 0, (np.sign(direction) * half_extent - c) / direction, np.inf))
        return c + t * direction

    piece = np.array([*chain, on_square(rel[-1]), *reversed(inner), on_square(rel[0])])
    # A ray through a square corner repeats that corner: keep one.
    keep = np.linalg.norm(piece - np.roll(piece, 1, axis=0), axis=1) > 1e-9 * half_extent
    return as_convex_polygon(piece[keep], f"hole piece at outline vertex {run[0]}")


def clip_halfplane(poly: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The part of a convex polygon where ``normal . (x - point) >= 0`` (Sutherland-Hodgman)."""
    out = []
    side = (poly - point) @ normal
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        if side[i] >= 0:
            out.append(poly[i])
        if (side[i] >= 0) != (side[j] >= 0):
            t = side[i] / (side[i] - side[j])
            out.append(poly[i] + t * (poly[j] - poly[i]))
    return np.array(out)


def polygon_distance_inside(poly: np.ndarray, point: np.ndarray) -> float:
    """Signed distance from ``point`` to the nearest edge line of a convex polygon (positive inside)."""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return float(np.min(np.sum((point - poly) * normals, axis=1)))
