"""The smallest distance along a joint-space motion, found by Lipschitz branch and bound on FCL distances.

The motion is a path ``P`` (M, dof) of straight joint-space segments ``q_s(t) = P[s] + t ΔP_s``,
``t ∈ [0, 1]``. For every candidate pair c (a robot geometry against an obstacle, or two robot
geometries the allowed-collision matrix does not exempt), ``d_c(t)`` is FCL's signed distance at
``q_s(t)`` on the scene's own geometry (meshes as BVH models, no hulls): the exact distance when the
two are apart, minus the penetration depth when they touch (``scene._signed_distance``).

**Why the bound holds.** ``validate.motion_bound`` gives, per geometry g, weights such that a joint
step Δq moves no point of g more than ``gw[g] · |Δq|`` metres: the constant the validator already
uses for its discrete resolution. A distance between two bodies changes no faster than their
points move relative to each other, and joints that move both bodies move them rigidly together
(the distance does not change), so on segment s

    |d_c(t) − d_c(t')| ≤ L_c |t − t'|,   L_c = gw[a] · |ΔP_s|            (obstacle pair)
                                          L_c = |gw[a] − gw[b]| · |ΔP_s|  (self pair: the joints
                                                                         moving exactly one of them)

and on an interval [t0, t1] with end values d0, d1 the two cones give the Piyavskii–Shubert bound
``d_c(t) ≥ (d0 + d1 − L_c (t1 − t0)) / 2``. Before any evaluation a pair has the bound of the
scene's compiled broad phase: the gap between its bounding volumes, each robot geometry's grown
by its motion over the segment, at either end of the segment (every position of the moving body
lies inside both grown volumes).

**The search.** A priority queue holds (pair, segment, interval) nodes keyed by their lower
bound. The lowest is taken; if it could still hold a distance below ``best − tol`` (``best`` the
smallest distance evaluated so far), or, while ``best > 0``, a contact (bound ≤ 0), its ends are
evaluated, its bound tightened, and it is split at its middle. The search stops when no node can
do either. Then ``distance_m`` is an exact FCL distance at an instant of the motion and no
instant is closer than ``lower_bound_m ≥ distance_m − tol``, which is ``> 0`` whenever
``distance_m > 0``: the motion is certified free between the evaluated instants, and every
reported contact is an instant where FCL's exact check itself finds a collision. (Penetration
depths are FCL's: exact for primitive pairs, estimates for meshes, so below zero the minimum is
the deepest found, not a certified bound.) ``stop_at_contact`` ends the search at the first
contact found (a yes/no continuous check). Intervals are not split below ``_MIN_SPLIT_M`` of
motion: a pair that stays within that of touching over it is a graze FCL cannot decide, and
raises ``CollisionUndecidedError`` rather than calling it free.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from .scene import CollisionUndecidedError, Scene, _signed_distance

# Intervals over which the pair moves less than this (m) are not split further.
_MIN_SPLIT_M = 1e-9
# An earlier contact than the one reported may exist only within this much pair motion (m) before it.
_CONTACT_RESOLUTION_M = 1e-4
# Default tolerance (m) on the minimum: the true minimum lies within it below the reported one.
CLEARANCE_TOLERANCE_M = 1e-4
# Evaluations allowed per search (each one FCL distance query); enough for a 10 m slide at the tolerance.
MAX_EVALUATIONS = 400_000


@dataclass(frozen=True)
class MotionClearance:
    """The smallest signed distance along a motion, where it occurs, and the first contact found.

    ``distance_m``: the smallest signed distance evaluated (m; negative = penetration depth;
    ``inf`` when no pair exists). ``lower_bound_m``: no instant of the motion is closer than this
    (m; see the module docstring; ``-inf`` once a contact is found and the search stopped there).
    ``segment``/``fraction``/``pair``/``configuration`` (dof,): where ``distance_m`` occurs.
    ``contact``: the earliest contact found (``segment``, ``fraction``, ``pair``, ``configuration``)
    or None. ``evaluations``: FCL distance queries made.
    """

    distance_m: float
    lower_bound_m: float
    segment: int | None
    fraction: float | None
    pair: tuple[str, str]
    configuration: np.ndarray | None
    contact: dict | None
    evaluations: int


def motion_clearance(
    scene: Scene,
    path,
    weights: np.ndarray,
    *,
    tol_m: float = CLEARANCE_TOLERANCE_M,
    stop_at_contact: bool = False,
    max_evaluations: int = MAX_EVALUATIONS,
) -> MotionClearance:
    """The smallest signed distance over the motion along ``path`` (M >= 2, dof) in ``scene``.

    ``weights`` (G, dof): per robot geometry, the motion bound of ``validate.motion_bound``
    (``geometry_weights``). ``tol_m`` (m): the minimum is found to within it. See the module
    docstring for the search and why it finds the minimum.
    """
    search = _Search(scene, np.asarray(path, dtype=float), np.asarray(weights, dtype=float))
    return search.run(tol_m, stop_at_contact, max_evaluations)


class _Search:
    """The branch-and-bound state of one motion (see the module docstring)."""

    def __init__(self, scene: Scene, P: np.ndarray, gw: np.ndarray) -> None:
        bp = scene._broad
        self.scene, self.P, self.bp = scene, P, bp
        self.dq = np.diff(P, axis=0)
        adq = np.abs(self.dq)
        first = np.asarray(bp.first, dtype=int)
        second = np.asarray(bp.second, dtype=int)
        other_w = np.where((second >= 0)[:, None], gw[np.maximum(second, 0)], 0.0)
        # (S, C): the Lipschitz constant of each pair's distance on each segment (m per unit t).
        self.lipschitz = adq @ np.abs(gw[first] - other_w).T
        grow = adq @ gw.T  # (S, G): how far any point of each geometry moves on each segment
        GR0, Gp0, gap0 = bp.place_gaps(P[:-1], grow)
        _, _, gap1 = bp.place_gaps(P[1:], grow)
        gap = np.maximum(gap0, gap1)
        # Only a positive gap bounds the distance (overlapping volumes say nothing).
        self.initial = np.where(gap > 0, gap, -np.inf)
        # Poses at the waypoints (the kernel's, from the first call; the last waypoint added).
        GRl, Gpl, _ = bp.place_gaps(P[-1:], np.zeros((1, gw.shape[0])))
        self.poses: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}
        for s in range(len(self.dq)):
            self.poses[(s, 0.0)] = (GR0[s], Gp0[s])
        self.poses[(len(self.dq) - 1, 1.0)] = (GRl[0], Gpl[0])
        self.values: dict[tuple[int, float, int], float] = {}
        self.best = np.inf
        self.best_at: tuple[int, float, int] | None = None
        self.contact_at: tuple[int, float, int] | None = None

    def _key(self, s: int, t: float) -> tuple[int, float]:
        # The end of segment s is the start of segment s + 1: one pose, one distance.
        return (s + 1, 0.0) if t == 1.0 and s + 1 < len(self.dq) else (s, t)

    def _pose(self, key: tuple[int, float]) -> tuple[np.ndarray, np.ndarray]:
        hit = self.poses.get(key)
        if hit is None:
            s, t = key
            GR, Gp, _ = self.bp.place(self.P[s][None] + t * self.dq[s][None])
            hit = self.poses[key] = (GR[0], Gp[0])
        return hit

    def distance(self, s: int, t: float, c: int) -> float:
        """Signed distance (m) of pair c at fraction t of segment s (cached)."""
        key = self._key(s, t)
        vkey = (key[0], key[1], c)
        d = self.values.get(vkey)
        if d is not None:
            return d
        GR, Gp = self._pose(key)
        bp, objects = self.bp, self.scene._robot.objects
        a, b = bp.first[c], bp.second[c]
        for g in (a, b) if b >= 0 else (a,):
            objects[g].setRotation(GR[g])
            objects[g].setTranslation(Gp[g])
        d = _signed_distance(objects[a], bp.other[c], bp.pair_names[c])
        self.values[vkey] = d
        if d < self.best:
            self.best, self.best_at = d, vkey
        if d <= 0 and (self.contact_at is None or vkey < self.contact_at):
            self.contact_at = vkey
        return d

    def _needed(self, bound: float, s: int, t0: float, width: float, tol: float) -> bool:
        """Whether a node with this lower bound (m) starting at fraction t0 of segment s must be refined."""
        if bound < self.best - tol:
            return True  # it may hold a smaller distance than the best so far (never, with tol = inf)
        if bound > 0:
            return False
        if self.contact_at is None:
            return True  # a contact is possible and none is known: the sign is undecided
        # An earlier contact than the earliest known may hide in it (down to _CONTACT_RESOLUTION_M).
        return (s, t0) < self.contact_at[:2] and width > _CONTACT_RESOLUTION_M

    def run(self, tol: float, stop_at_contact: bool, max_evaluations: int) -> MotionClearance:
        S, C = self.initial.shape
        if stop_at_contact:
            tol = np.inf
        heap = [(float(self.initial[s, c]), s, c, 0.0, 1.0) for s in range(S) for c in range(C)]
        heapq.heapify(heap)
        lower = np.inf  # the smallest bound of every node settled without splitting
        while heap:
            if len(self.values) > max_evaluations:
                break
            bound, s, c, t0, t1 = heapq.heappop(heap)
            L = self.lipschitz[s, c]
            if not self._needed(bound, s, t0, L * (t1 - t0), tol):
                lower = min(lower, bound)
                continue
            d0, d1 = self.distance(s, t0, c), self.distance(s, t1, c)
            bound = max(bound, 0.5 * (d0 + d1 - L * (t1 - t0)))
            if not self._needed(bound, s, t0, L * (t1 - t0), tol):
                lower = min(lower, bound)
                continue
            if L * (t1 - t0) <= _MIN_SPLIT_M:
                if self.contact_at is None and bound <= 0:
                    raise CollisionUndecidedError(
                        f"{self.bp.pair_names[c]} stay within {_MIN_SPLIT_M:g} m of touching on segment {s} "
                        f"near fraction {t0:.9f}: FCL cannot decide contact", self.bp.pair_names[c])
                lower = min(lower, bound)
                continue
            tm = 0.5 * (t0 + t1)
            dm = self.distance(s, tm, c)
            for a, b, da, db in ((t0, tm, d0, dm), (tm, t1, dm, d1)):
                heapq.heappush(heap, (max(bound, 0.5 * (da + db - L * (b - a))), s, c, a, b))
        if heap:
            lower = min(lower, min(node[0] for node in heap))
        if self.contact_at is None and lower <= 0:
            raise CollisionUndecidedError(
                f"no contact found and none excluded after {len(self.values)} FCL distance queries "
                f"(budget {max_evaluations}): the motion's clearance is undecided")
        return self._result(lower if self.contact_at is None else -np.inf)

    def _result(self, lower: float) -> MotionClearance:
        def where(vkey):
            if vkey is None:
                return None, None, ("", ""), None
            s, t, c = vkey
            return int(s), float(t), self.bp.pair_names[c], self.P[s] + t * self.dq[s]

        s, t, pair, q = where(self.best_at)
        contact = None
        if self.contact_at is not None:
            cs, ct, cpair, cq = where(self.contact_at)
            contact = {"segment": cs, "fraction": ct, "pair": cpair, "configuration": cq}
        return MotionClearance(
            distance_m=float(self.best), lower_bound_m=float(min(lower, self.best)), segment=s, fraction=t,
            pair=pair, configuration=q, contact=contact, evaluations=len(self.values),
        )
