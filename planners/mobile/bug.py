"""Bug1 and Bug2 on polygon worlds (exact geometry with shapely), with unreachable-goal detection.

The point robot moves in the free region F (obstacles grown by the footprint radius). It heads for the
goal until it hits the boundary of F, then follows that boundary ring in a fixed direction.
*Bug2* leaves at the first point of the start–goal line (the m-line) that is closer to the goal than the
hit point and from which the goal direction is free; returning to the hit point means the goal is
unreachable. *Bug1* goes once all the way round, then leaves from the boundary point closest to the
goal; if it cannot move toward the goal from there (or got no closer), the goal is unreachable.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, MultiPolygon, Point, Polygon
from shapely.ops import substring


def _free_run(free, p: np.ndarray, g: np.ndarray, tol: float) -> np.ndarray:
    """The farthest point toward g reachable from p along the straight segment inside free."""
    seg = LineString([p, g])
    length = seg.length
    if length <= tol:
        return g.copy()
    inter = free.intersection(seg)
    parts = [q for q in getattr(inter, "geoms", [inter]) if isinstance(q, LineString) and not q.is_empty]
    iv = sorted((min(seg.project(Point(c[0])), seg.project(Point(c[-1]))),
                 max(seg.project(Point(c[0])), seg.project(Point(c[-1])))) for c in (np.asarray(q.coords)
                                                                                  for q in parts))
    reach = 0.0
    for a, b in iv:
        if a <= reach + tol:
            reach = max(reach, b)
    return np.asarray(seg.interpolate(reach).coords[0]) if reach < length - tol else g.copy()


def _rings(free) -> list[LinearRing]:
    polys = free.geoms if isinstance(free, MultiPolygon) else [free]
    return [r for p in polys for r in [p.exterior, *p.interiors]]


def _ring_at(rings: list[LinearRing], p: np.ndarray) -> LinearRing:
    d = [r.distance(Point(p)) for r in rings]
    return rings[int(np.argmin(d))]


def _walk(ring: LinearRing, s0: float, dist: float) -> np.ndarray:
    """Points along ``ring`` from arclength s0 forward by ``dist`` (wrapping), as (K, 2)."""
    L = ring.length
    line = LineString(ring.coords)
    out = []
    s, left = s0, dist
    while left > 1e-12:
        e = min(L, s + left)
        piece = substring(line, s, e)
        out.append(np.atleast_2d(np.asarray(piece.coords)))
        left -= e - s
        s = 0.0
    return np.vstack(out) if out else np.zeros((0, 2))


def _mline_points(ring: LinearRing, mline: LineString) -> np.ndarray:
    inter = ring.intersection(mline)
    return shapely.get_coordinates(inter) if not inter.is_empty else np.zeros((0, 2))


def plan_bug(free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray, variant: str,
             max_hits: int = 100) -> tuple[np.ndarray | None, dict]:
    """Bug1 (``variant='bug1'``) or Bug2 (``'bug2'``) path (K, 2), or None with ``stats['reason']``."""
    if variant not in ("bug1", "bug2"):
        raise ValueError(f"variant must be 'bug1' or 'bug2', got {variant!r}")
    s, g = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    minx, miny, maxx, maxy = free.bounds
    tol = 1e-7 * max(1.0, maxx - minx, maxy - miny)
    rings = _rings(free)
    mline = LineString([s, g])
    path = [s]
    p = s
    for hits in range(max_hits):
        q = _free_run(free, p, g, tol)
        path.append(q)
        if np.linalg.norm(q - g) <= 10 * tol:
            return np.array(path), {"hits": hits, "reached": True}
        ring = _ring_at(rings, q)
        L = ring.length
        sh = ring.project(Point(q))
        dh = np.linalg.norm(q - g)
        if variant == "bug2":
            cands = _mline_points(ring, mline)
            best = None
            for c in cands:
                if np.linalg.norm(c - g) >= dh - 10 * tol:
                    continue
                if np.linalg.norm(_free_run(free, c, g, tol) - c) <= 10 * tol:
                    continue
                w = (ring.project(Point(c)) - sh) % L
                if w > 10 * tol and (best is None or w < best[0]):
                    best = (w, c)
            if best is None:
                return None, {"hits": hits + 1, "reached": False, "unreachable": True,
                              "reason": "boundary followed back to the hit point: goal unreachable",
                              "partial_path": np.vstack([np.array(path), _walk(ring, sh, L)])}
            path.extend(_walk(ring, sh, best[0]))
            p = best[1]
        else:
            path.extend(_walk(ring, sh, L))
            sl = ring.project(Point(g))
            leave = np.asarray(ring.interpolate(sl).coords[0])
            fwd = (sl - sh) % L
            if fwd <= L - fwd:
                path.extend(_walk(ring, sh, fwd))
            else:
                back = _walk(ring, sl, L - fwd)[::-1]
                path.extend(back)
            no_progress = np.linalg.norm(leave - g) >= dh - 10 * tol and hits > 0
            if np.linalg.norm(_free_run(free, leave, g, tol) - leave) <= 10 * tol or no_progress:
                return None, {"hits": hits + 1, "reached": False, "unreachable": True,
                              "reason": "no way toward the goal from the closest boundary point: goal unreachable",
                              "partial_path": np.array(path)}
            p = leave
        path.append(p)
    return None, {"hits": max_hits, "reached": False, "reason": f"gave up after {max_hits} obstacle hits"}
