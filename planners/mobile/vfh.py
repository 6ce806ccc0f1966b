"""Vector Field Histogram (Borenstein & Koren 1991) with a simulated range sensor.

At each step a ring of ``n_beams`` rays (max range ``sensor_range`` m) is cast against the true
obstacle edges and the map border. Each return at distance d adds ``a − b d`` (a = b · range) to the
polar sectors it covers after enlargement by the robot radius (± asin(r / d)). The smoothed histogram is
thresholded; runs of free sectors are valleys, and the robot steers to the free direction closest to
the goal (a wide valley's near border offset by half its width limit, a narrow valley's centre), taking a
step of ``step`` m if that step stays in the grown free region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from ..budget import Deadline
from .world import PolygonWorld


@dataclass(frozen=True)
class VFHParams:
    n_beams: int = 180
    sensor_range: float = 2.0
    n_sectors: int = 72
    threshold: float = 1.0
    smoothing: int = 2
    wide_valley: int = 8
    step: float = 0.1
    max_steps: int = 2000


def world_segments(world: PolygonWorld) -> np.ndarray:
    """(S, 4) all obstacle edges and the four map edges as (x0, y0, x1, y1)."""
    segs = []
    for ob in world.obstacles:
        for ring in [ob.exterior, *ob.interiors]:
            c = np.asarray(ring.coords)
            segs.append(np.hstack([c[:-1], c[1:]]))
    x0, y0, x1, y1 = world.bounds
    c = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    segs.append(np.hstack([c[:-1], c[1:]]))
    return np.vstack(segs)


def cast_rays(p: np.ndarray, angles: np.ndarray, segs: np.ndarray, max_range: float) -> np.ndarray:
    """(B,) range (m) along each ray from p, ``max_range`` when nothing is hit."""
    d = np.column_stack([np.cos(angles), np.sin(angles)])  # (B, 2)
    a = segs[:, :2]
    e = segs[:, 2:] - a  # (S, 2)
    ap = a - p
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (B, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ap[None, :, 0] * e[None, :, 1] - ap[None, :, 1] * e[None, :, 0]) / den
        u = (ap[None, :, 0] * d[:, None, 1] - ap[None, :, 1] * d[:, None, 0]) / den
    ok = (np.abs(den) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
    t = np.where(ok, t, np.inf)
    return np.minimum(t.min(axis=1), max_range)


def polar_histogram(ranges: np.ndarray, angles: np.ndarray, prm: VFHParams, radius: float) -> np.ndarray:
    """(n_sectors,) smoothed obstacle density."""
    n = prm.n_sectors
    sec = 2 * np.pi / n
    h = np.zeros(n)
    hit = ranges < prm.sensor_range
    b = 1.0 / prm.sensor_range
    mag = 1.0 - b * ranges[hit]
    ang = angles[hit]
    widen = np.arcsin(np.clip(radius / np.maximum(ranges[hit], 1e-9), 0.0, 1.0))
    centres = (np.arange(n) + 0.5) * sec
    diff = np.abs((centres[None, :] - ang[:, None] + np.pi) % (2 * np.pi) - np.pi)
    cover = diff <= widen[:, None] + sec / 2
    h = (cover * mag[:, None]).sum(axis=0)
    k = prm.smoothing
    if k > 0:
        w = np.concatenate([np.arange(1, k + 2), np.arange(k, 0, -1)]).astype(float)
        h = np.convolve(np.concatenate([h[-k:], h, h[:k]]), w / w.sum(), mode="valid")
    return h


def choose_direction(h: np.ndarray, goal_angle: float, prm: VFHParams, previous: float | None = None
                     ) -> list[float]:
    """Candidate steering angles (rad), best first, from the valleys of the histogram.

    Ranked by VFH+'s cost ``5 |c − goal| + 2 |c − previous|`` (angular differences), which damps the
    left-right oscillation plain VFH shows at obstacle corners.
    """
    n = prm.n_sectors
    sec = 2 * np.pi / n
    free = h < prm.threshold
    if free.all():
        return [goal_angle]
    if not free.any():
        return []
    shift = int(np.argmin(free))  # start at an occupied sector so valleys don't wrap
    f = np.roll(free, -shift)
    cands = []
    k = 0
    while k < n:
        if f[k]:
            j = k
            while j < n and f[j]:
                j += 1
            lo, hi = (k + shift) % n, (j - 1 + shift) % n
            width = j - k
            if width >= prm.wide_valley:
                for border, sgn in ((lo, 1), (hi, -1)):
                    cands.append((border + 0.5 + sgn * prm.wide_valley / 2) * sec)
                goal_sec = int((goal_angle % (2 * np.pi)) // sec)
                if f[(goal_sec - shift) % n] and k <= (goal_sec - shift) % n < j:
                    cands.append(goal_angle)
            else:
                cands.append((lo + 0.5 + (width - 1) / 2) * sec)
            k = j
        else:
            k += 1
    def ang(a: float, b: float) -> float:
        return abs((a - b + np.pi) % (2 * np.pi) - np.pi)

    cost = [5 * ang(c, goal_angle) + (2 * ang(c, previous) if previous is not None else 0.0) for c in cands]
    return [cands[i] for i in np.argsort(cost)]


def plan_vfh(world: PolygonWorld, free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray,
             radius: float, prm: VFHParams, deadline: Deadline | None = None) -> tuple[np.ndarray | None, dict]:
    """Steps of VFH from start to goal: the point path (K, 2), or None with the reason in the stats.
    ``deadline`` is checked every step."""
    # Round growth (not the mitred one of the roadmap planners) matches VFH's circular enlargement;
    # with mitred corners the chosen valley border can point into a corner VFH believes is free.
    free = box(*world.bounds).buffer(-radius, join_style="mitre").difference(world.obstacle_union.buffer(radius))
    segs = world_segments(world)
    angles = np.linspace(0, 2 * np.pi, prm.n_beams, endpoint=False)
    p, g = np.asarray(start, float)[:2].copy(), np.asarray(goal, float)[:2]
    path = [p.copy()]
    shapely.prepare(free)
    previous = None
    for it in range(prm.max_steps):
        if deadline is not None:
            deadline.check("the VFH steps")
        dg = np.linalg.norm(g - p)
        if dg <= prm.step and free.covers(LineString([p, g])):
            path.append(g.copy())
            return np.array(path), {"steps": it + 1}
        r = cast_rays(p, angles, segs, prm.sensor_range)
        # Returns beyond the goal cannot block the way to it (else a goal near a wall is never entered).
        r = np.where(r > dg + radius, prm.sensor_range, r)
        h = polar_histogram(r, angles, prm, radius)
        moved = False
        for a in choose_direction(h, float(np.arctan2(g[1] - p[1], g[0] - p[0])), prm, previous):
            q = p + min(prm.step, dg) * np.array([np.cos(a), np.sin(a)])
            if free.covers(LineString([p, q])):
                p = q
                path.append(p.copy())
                previous = a
                moved = True
                break
        if not moved:
            return None, {"steps": it + 1, "reason": "no free valley leads on (blocked)"}
    return None, {"steps": prm.max_steps, "reason": f"goal not reached in {prm.max_steps} steps"}
