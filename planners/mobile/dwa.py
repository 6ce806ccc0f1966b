"""Dynamic Window Approach (Fox, Burgard & Thrun 1997, IEEE RAM 4(1)) for unicycle / differential-drive bases.

Every control period ``dt`` s the base picks a velocity pair (v m/s, ω rad/s) and holds it for ``dt``:

1. **Search space.** ``V_s``: ``v_min ≤ v ≤ v_max``, ``|ω| ≤ w_max`` (and, for a differential drive with
   ``wheel_speed_max``, both wheels' speeds ``|φ̇| ≤ wheel_speed_max`` rad/s — the diamond
   ``|v| + |ω| b/2 ≤ r φ̇_max``). ``V_d`` (the dynamic window): the pairs reachable from the current
   (v, ω) in one period at the acceleration limits, ``|v' − v| ≤ acc_v dt``, ``|ω' − ω| ≤ acc_w dt``.
   The window is sampled on an ``n_v × n_w`` grid (ends included).
2. **Admissible velocities** ``V_a``. Fox's ``dist(v, ω)`` is the length of the pair's circle
   (curvature ω / v) that stays clear of obstacles (``arc_distance``); a pair is admissible when the
   arc it drives over ``horizon`` s is clear, ``dist ≥ |v| horizon``. Since ``horizon ≥ v_max /
   acc_v`` (checked by the options), braking at ``acc_v`` along the same circle stops the base on it,
   so this implies Fox's ``v ≤ √(2 dist v̇_b)``. The goal counts as a place to stop:
   ``v ≤ √(2 max(d_goal − goal_tolerance / 2, 0) acc_v)``, so the base arrives at rest inside the
   tolerance. Turning on the spot (v = 0) never moves the reference point and is admissible wherever
   the base is clear; when the window holds no admissible pair the base brakes as hard as the window
   allows.
3. **Objective** (Fox eq. 15, each term scaled to [0, 1]): ``G = w_heading · (1 − |Δ|/π) +
   w_dist · min(dist, dist_cap) / dist_cap + w_velocity · v / v_max`` (negative when reversing), with
   Δ the angle between the heading and the direction to the goal at the pose reached by one period of
   (v, ω) followed by braking (Fox §4.2; every heading counts as right within ``goal_tolerance`` of the
   goal). Ties go to the first pair in the grid order (deterministic).

Obstacles and map edges are grown by the problem's inflation (footprint circumscribed radius + margin)
with shapely (``FreeRegion``), so any heading is safe; samples along a curve 4 cm apart must lie 2 cm
inside the free region, so the whole curve lies in it. The final answer
is checked by FCL on the exact footprint (``common.finish``). The planner is deterministic: it uses no
random numbers, so the seed is not used. It stops when the goal position is within
``goal_tolerance`` m and the base can stop within one period; the final heading is not controlled.
It is a local planner: in a trap (a U facing the goal) it gives up, reporting a local minimum, after
300 control periods without coming 1 cm closer to the goal; it also stops at the time limit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import box

from ...robots.mobile import MobileBase
from .paths import wrap_angle
from .world import PolygonWorld


@dataclass(frozen=True)
class DWAParams:
    """Limits (m/s, rad/s, m/s², rad/s²), timing (s), sampling and objective weights; see the module."""

    v_max: float = 0.5
    v_min: float = 0.0
    w_max: float = 1.5
    acc_v: float = 0.5
    acc_w: float = 2.0
    wheel_speed_max: float | None = None
    dt: float = 0.1
    horizon: float = 2.0
    n_v: int = 7
    n_w: int = 15
    w_heading: float = 1.0
    w_dist: float = 0.4
    w_velocity: float = 0.3
    dist_cap: float = 2.0
    goal_tolerance: float = 0.1
    max_steps: int = 3000


@dataclass(frozen=True)
class DWATrajectory:
    """``t`` (K+1,) s, ``states`` (K+1, 3) poses at the control instants, ``controls`` (K, 2) (v, ω) held
    over [t_k, t_k+1], ``path`` (M, 3) the arcs sampled ``substeps`` times per period; ``reached`` and
    ``reason`` (empty when reached)."""

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    path: np.ndarray
    reached: bool
    reason: str


def arc_poses(pose: np.ndarray, v: np.ndarray, w: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Poses (C, T, 3) after holding each (v, ω) (C,) for ``times`` (T,) or (C, T) s from ``pose`` (3,): exact
    unicycle arcs ``x = x0 + v/ω (sin(θ0 + ωt) − sin θ0)``, ``y = y0 − v/ω (cos(θ0 + ωt) − cos θ0)``."""
    v = np.asarray(v, float)[:, None]
    w = np.asarray(w, float)[:, None]
    t = np.asarray(times, float)
    t = t[None, :] if t.ndim == 1 else t  # (T,) shared, or (C, T) per pair
    th0 = float(pose[2])
    th = th0 + w * t
    small = np.abs(w) < 1e-9
    ws = np.where(small, 1.0, w)
    x = np.where(small, v * t * math.cos(th0), v / ws * (np.sin(th) - math.sin(th0)))
    y = np.where(small, v * t * math.sin(th0), -v / ws * (np.cos(th) - math.cos(th0)))
    return np.stack([pose[0] + x, pose[1] + y, np.broadcast_to(th, x.shape)], axis=-1)


class FreeRegion:
    """Where the reference point may be: the map shrunk and the obstacles grown by ``inflation`` + ``pad`` m.

    Obstacles are grown with round joins of 32 segments per quarter circle (inscribed in the true
    offset by at most r (1 − cos(π/128)) ≈ 3e-4 r, covered by the extra 1 mm), so a point inside the
    region has true clearance ≥ ``pad`` from every grown obstacle and the map edge.
    """

    def __init__(self, world: PolygonWorld, inflation: float, pad: float) -> None:
        grow = float(inflation) + float(pad)
        self.region = box(*world.bounds).buffer(-grow, join_style="mitre").difference(
            world.obstacle_union.buffer(grow + 1e-3, quad_segs=32))
        shapely.prepare(self.region)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool for points (N, 2) m: True inside the region."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        return shapely.intersects_xy(self.region, xy[:, 0], xy[:, 1])


def velocity_window(v: float, w: float, prm: DWAParams) -> tuple[np.ndarray, np.ndarray]:
    """Grid of the dynamic window ∩ V_s: (C,) v and (C,) ω samples (ends included)."""
    v_lo, v_hi = max(prm.v_min, v - prm.acc_v * prm.dt), min(prm.v_max, v + prm.acc_v * prm.dt)
    w_lo, w_hi = max(-prm.w_max, w - prm.acc_w * prm.dt), min(prm.w_max, w + prm.acc_w * prm.dt)
    vs = np.linspace(v_lo, v_hi, prm.n_v) if v_hi > v_lo else np.array([v_lo])
    ws = np.linspace(w_lo, w_hi, prm.n_w) if w_hi > w_lo else np.array([w_lo])
    V, W = np.meshgrid(vs, ws, indexing="ij")
    return V.ravel(), W.ravel()


def _wheel_ok(base: MobileBase | None, V: np.ndarray, W: np.ndarray, limit: float | None) -> np.ndarray:
    """(C,) True where both wheels' speeds stay within ``limit`` rad/s (all True without a limit)."""
    if limit is None or base is None:
        return np.ones(V.shape, bool)
    twists = np.column_stack([V, np.zeros_like(V), W])  # robot-frame twists (ẋ, ẏ, θ̇)
    phi = twists @ base.J1().T / base.J2()  # the inverse kinematics J1 ξ_R = J2 φ̇, all pairs at once
    return np.all(np.abs(phi) <= limit * (1 + 1e-12), axis=1)


_ARC_SPACING = 0.04  # m between clearance samples along a candidate's curve
_STUCK_PERIODS = 300  # control periods without getting closer to the goal before giving up


def arc_distance(pose: np.ndarray, V: np.ndarray, W: np.ndarray, free: FreeRegion, length: float) -> np.ndarray:
    """Fox's dist(v, ω) (C,): the arc length (m) along each pair's circle (curvature ω / v, driven in the
    sign of v) that stays clear, ``inf`` when ``length`` m of it is clear. ``free`` is padded by half
    of ``_ARC_SPACING``, the spacing of the samples, so the curve between free samples is clear too.
    A pair with v = 0 turns on the spot: ``inf`` when the base is clear where it stands, else 0."""
    n = max(2, math.ceil(length / _ARC_SPACING))
    s = np.linspace(length / n, length, n)
    moving = V != 0
    sign = np.where(V < 0, -1.0, 1.0)
    kappa = np.where(moving, W / np.where(moving, np.abs(V), 1.0), 0.0)
    pts = arc_poses(pose, sign, kappa, s)[..., :2]  # unit-speed arcs: "time" = arc length
    ok = free(pts.reshape(-1, 2)).reshape(len(V), n)
    first = np.where(ok.all(axis=1), n, ok.argmin(axis=1))
    dist = np.where(first < n, np.concatenate([[0.0], s])[first], np.inf)
    here = bool(free(np.asarray(pose[:2], float)[None])[0])
    return np.where(moving, dist, np.inf if here else 0.0)


def choose_velocity(pose: np.ndarray, v: float, w: float, goal_xy: np.ndarray, free: FreeRegion,
                    prm: DWAParams, base: MobileBase | None) -> tuple[float, float]:
    """The admissible (v, ω) of the window with the best objective G (see the module docstring)."""
    V, W = velocity_window(v, w, prm)
    dist = arc_distance(pose, V, W, free, max(prm.dist_cap, prm.v_max * prm.horizon))
    d_goal = float(np.hypot(*(goal_xy - pose[:2])))
    d_stop = max(d_goal - 0.5 * prm.goal_tolerance, 0.0)  # come to rest well inside the tolerance
    ok = (dist >= np.abs(V) * prm.horizon) & (np.abs(V) <= math.sqrt(2 * d_stop * prm.acc_v) + 1e-12)
    ok &= _wheel_ok(base, V, W, prm.wheel_speed_max)
    if not ok.any():  # brake as hard as the window allows (toward rest)
        k = int(np.argmin(np.abs(V) / prm.acc_v + np.abs(W) / prm.acc_w))
        return float(V[k]), float(W[k])
    # Fox's heading: at the pose reached by one period of (v, ω) and then braking along the same arc
    # (both speeds ramped down together in T_stop, covering half of what T_stop at full speed would).
    t_stop = np.maximum(np.abs(V) / prm.acc_v, np.abs(W) / prm.acc_w)
    end = arc_poses(pose, V, W, (prm.dt + 0.5 * t_stop)[:, None])[:, 0]
    to_goal = np.arctan2(goal_xy[1] - end[:, 1], goal_xy[0] - end[:, 0])
    heading = 1.0 - np.abs(wrap_angle(to_goal - end[:, 2])) / math.pi
    near = np.hypot(goal_xy[0] - end[:, 0], goal_xy[1] - end[:, 1]) < prm.goal_tolerance
    heading = np.where(near, 1.0, heading)  # at the goal every heading is right
    g = (prm.w_heading * heading + prm.w_dist * np.minimum(dist, prm.dist_cap) / prm.dist_cap
         + prm.w_velocity * V / prm.v_max)  # reversing scores below standing still
    k = int(np.argmax(np.where(ok, g, -np.inf)))
    return float(V[k]), float(W[k])


def plan_dwa(world: PolygonWorld, inflation: float, start: np.ndarray, goal: np.ndarray, prm: DWAParams,
             base: MobileBase | None = None, time_limit: float = math.inf, substeps: int = 4) -> DWATrajectory:
    """Drive from ``start`` (3,) toward ``goal`` (x, y[, yaw]) from rest, one window per period."""
    deadline = time.perf_counter() + time_limit
    free = FreeRegion(world, inflation, 0.5 * _ARC_SPACING)
    goal_xy = np.asarray(goal, float)[:2]
    states = [np.asarray(start, float).reshape(3).copy()]
    controls: list[tuple[float, float]] = []
    v = w = 0.0
    reason = f"goal not reached in {prm.max_steps} control periods"
    reached = False
    if not free(states[0][None, :2])[0]:
        reason = (f"start is within {inflation + 0.5 * _ARC_SPACING:.3f} m of an obstacle or the map edge "
                  "(inflation + half the arc sample spacing)")
    best, best_k = math.inf, 0
    for k in range(prm.max_steps if not reason.startswith("start") else 0):
        pose = states[-1]
        at_goal = float(np.hypot(*(goal_xy - pose[:2]))) <= prm.goal_tolerance
        if at_goal and abs(v) <= prm.acc_v * prm.dt and abs(w) <= prm.acc_w * prm.dt:
            if v or w:  # one last period to stand still: reachable within the window
                controls.append((0.0, 0.0))
                states.append(pose.copy())
            reached, reason = True, ""
            break
        if time.perf_counter() > deadline:
            reason = f"time limit {time_limit:g} s reached after {len(controls)} control periods"
            break
        d_goal = float(np.hypot(*(goal_xy - pose[:2])))
        if d_goal < best - 0.01:
            best, best_k = d_goal, k
        if k - best_k >= _STUCK_PERIODS:
            reason = (f"stuck in a local minimum: {_STUCK_PERIODS} control periods without coming 1 cm closer "
                      f"to the goal (closest {best:.3f} m)")
            break
        v, w = choose_velocity(pose, v, w, goal_xy, free, prm, base)
        controls.append((v, w))
        nxt = arc_poses(pose, np.array([v]), np.array([w]), np.array([prm.dt]))[0, 0]
        nxt[2] = wrap_angle(nxt[2])
        states.append(nxt)
    S = np.array(states)
    U = np.array(controls).reshape(-1, 2)
    return DWATrajectory(t=np.arange(len(S)) * prm.dt, states=S, controls=U, path=_dense(S, U, prm.dt, substeps),
                         reached=reached, reason=reason)


def _dense(states: np.ndarray, controls: np.ndarray, dt: float, substeps: int) -> np.ndarray:
    """The arcs between control instants at ``substeps`` samples per period, (K·substeps + 1, 3)."""
    if not len(controls):
        return states[:1].copy()
    times = np.arange(1, substeps + 1) * dt / substeps
    pieces = [states[:1]]
    for s, (v, w) in zip(states[:-1], controls, strict=True):
        pieces.append(arc_poses(s, np.array([v]), np.array([w]), times)[0])
    out = np.vstack(pieces)
    out[:, 2] = wrap_angle(out[:, 2])
    return out
