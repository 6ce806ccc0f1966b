"""Configuration-space obstacles of a planar polygonal robot by Minkowski sums (shapely).

A robot ``A`` (polygon in its own frame, reference point at the origin) translated to ``p`` overlaps an
obstacle ``O`` iff ``p`` lies in ``O ⊕ (−A)`` (the C-obstacle). Convex pieces are summed exactly by the
linear-time edge merge; non-convex polygons are cut into convex pieces first and the sums united.
For a robot that rotates, ``theta_slices`` stacks one C-obstacle per heading into a 3-D C-space.
Polygons are shapely ``Polygon``/``MultiPolygon`` or (N, 2) vertex arrays; lengths in m, angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union

_AREA_TOL = 1e-9


class PolygonError(ValueError):
    """A polygon is empty, degenerate or self-intersecting."""


def as_polygon(poly: Polygon | np.ndarray | list) -> Polygon:
    """A valid shapely Polygon from a Polygon or an (N, 2) vertex array; raises ``PolygonError``."""
    if isinstance(poly, Polygon):
        p = poly
    else:
        pts = np.asarray(poly, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise PolygonError(f"a polygon needs an (N>=3, 2) vertex array, got shape {pts.shape}")
        p = Polygon(pts)
    if p.is_empty or p.area <= _AREA_TOL:
        raise PolygonError("polygon is empty or has zero area")
    if not p.is_valid:
        raise PolygonError(f"polygon is not valid: {shapely.is_valid_reason(p)}")
    return p


def _ccw_vertices(p: Polygon) -> np.ndarray:
    ring = shapely.geometry.polygon.orient(p, 1.0).exterior
    return np.asarray(ring.coords)[:-1]


def is_convex(poly: Polygon, tol: float = 1e-9) -> bool:
    """True when the polygon (no holes) equals its convex hull up to ``tol`` relative area."""
    return not poly.interiors and poly.convex_hull.area - poly.area <= tol * max(poly.area, 1.0)


def minkowski_sum_convex(a: Polygon | np.ndarray, b: Polygon | np.ndarray) -> Polygon:
    """Exact Minkowski sum of two convex polygons by merging their edge sequences by angle, O(n + m)."""
    pa, pb = as_polygon(a), as_polygon(b)
    for name, p in (("first", pa), ("second", pb)):
        if not is_convex(p):
            raise PolygonError(f"{name} polygon is not convex; use minkowski_sum for non-convex input")
    va, vb = _ccw_vertices(pa), _ccw_vertices(pb)
    # Start both at their lowest (then leftmost) vertex, where the edge angles begin at >= 0.
    ia = np.lexsort((va[:, 0], va[:, 1]))[0]
    ib = np.lexsort((vb[:, 0], vb[:, 1]))[0]
    va, vb = np.roll(va, -ia, axis=0), np.roll(vb, -ib, axis=0)
    ea = np.roll(va, -1, axis=0) - va
    eb = np.roll(vb, -1, axis=0) - vb
    edges = np.vstack([ea, eb])
    ang = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), 2 * math.pi)
    order = np.argsort(ang, kind="stable")
    pts = va[0] + vb[0] + np.vstack([np.zeros(2), np.cumsum(edges[order], axis=0)[:-1]])
    return Polygon(pts).buffer(0)


def convex_decomposition(poly: Polygon | np.ndarray) -> list[Polygon]:
    """Convex pieces whose union is ``poly`` (holes allowed).

    Constrained Delaunay triangulation, then greedy merging of neighbouring pieces while the union
    stays convex (Hertel–Mehlhorn style; not the minimum number of pieces).
    """
    p = as_polygon(poly)
    if is_convex(p):
        return [p]
    tris = list(shapely.constrained_delaunay_triangles(p).geoms)
    pieces = [t for t in tris if t.area > _AREA_TOL]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                shared = pieces[i].intersection(pieces[j])
                if shared.length <= 1e-12:
                    continue
                u = pieces[i].union(pieces[j])
                if isinstance(u, Polygon) and is_convex(u):
                    pieces[i] = shapely.normalize(u.simplify(0.0))
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces


def _polygons(geom: Polygon | MultiPolygon | np.ndarray) -> list[Polygon]:
    if isinstance(geom, MultiPolygon):
        return [as_polygon(g) for g in geom.geoms]
    return [as_polygon(geom)]


def minkowski_sum(a: Polygon | MultiPolygon | np.ndarray, b: Polygon | MultiPolygon | np.ndarray
                  ) -> Polygon | MultiPolygon:
    """Minkowski sum of two (possibly non-convex) polygons: the union of the sums of convex pieces."""
    pieces_a = [q for p in _polygons(a) for q in convex_decomposition(p)]
    pieces_b = [q for p in _polygons(b) for q in convex_decomposition(p)]
    return unary_union([minkowski_sum_convex(x, y) for x in pieces_a for y in pieces_b])


def reflect(poly: Polygon | np.ndarray) -> Polygon:
    """``−A``: the polygon mirrored through the origin."""
    return shapely.affinity.scale(as_polygon(poly), -1.0, -1.0, origin=(0.0, 0.0))


def rotate(poly: Polygon | np.ndarray, theta: float) -> Polygon:
    """The polygon rotated by ``theta`` (rad) about the origin (the robot's reference point)."""
    return shapely.affinity.rotate(as_polygon(poly), theta, origin=(0.0, 0.0), use_radians=True)


def c_obstacle(obstacle: Polygon | MultiPolygon | np.ndarray, robot: Polygon | np.ndarray,
               theta: float = 0.0) -> Polygon | MultiPolygon:
    """C-obstacle ``O ⊕ (−R(theta) A)`` of a robot ``A`` (reference point at its origin) at heading theta."""
    return minkowski_sum(obstacle, reflect(rotate(robot, theta)))


def theta_slices(obstacles: list, robot: Polygon | np.ndarray, n_theta: int = 36
                 ) -> tuple[np.ndarray, list[Polygon | MultiPolygon]]:
    """Headings (n_theta,) in [-pi, pi) and the united C-obstacle of all ``obstacles`` at each heading."""
    if n_theta < 1:
        raise ValueError(f"n_theta must be >= 1, got {n_theta}")
    thetas = -math.pi + 2 * math.pi * np.arange(n_theta) / n_theta
    slices = [unary_union([c_obstacle(o, robot, float(t)) for o in obstacles]) for t in thetas]
    return thetas, slices


def stack_slices(slices: list, bounds: tuple[float, float, float, float], resolution: float) -> np.ndarray:
    """3-D C-space array (n_theta, H, W) bool from ``theta_slices``: True where the cell centre lies in the
    slice's C-obstacle (closed). Cell (i, j) has its centre at (xmin + (j + ½) res, ymin + (i + ½) res)."""
    if resolution <= 0:
        raise ValueError(f"resolution must be > 0 m, got {resolution}")
    x0, y0, x1, y1 = bounds
    xs = np.arange(x0, x1 - 1e-12, resolution) + resolution / 2
    ys = np.arange(y0, y1 - 1e-12, resolution) + resolution / 2
    X, Y = np.meshgrid(xs, ys)
    out = np.zeros((len(slices), len(ys), len(xs)), bool)
    for k, sl in enumerate(slices):
        if not sl.is_empty:
            shapely.prepare(sl)
            out[k] = shapely.intersects_xy(sl, X, Y)
    return out


def inflate(obstacle: Polygon | MultiPolygon | np.ndarray, radius: float,
            quad_segs: int = 16) -> Polygon | MultiPolygon:
    """C-obstacle of a disc robot of ``radius`` m: the obstacle offset outward by the radius."""
    if radius < 0:
        raise ValueError(f"radius must be >= 0 m, got {radius}")
    geom = obstacle if isinstance(obstacle, Polygon | MultiPolygon) else as_polygon(obstacle)
    return geom.buffer(radius, quad_segs=quad_segs)


__all__ = [
    "PolygonError",
    "as_polygon",
    "c_obstacle",
    "convex_decomposition",
    "inflate",
    "is_convex",
    "minkowski_sum",
    "minkowski_sum_convex",
    "reflect",
    "rotate",
    "stack_slices",
    "theta_slices",
]
