"""Feedback control of a differential-drive base, simulated with its wheel kinematics and odometry.

* ``PoseController``: Siegwart's polar law (§3.6.2.4). In the goal frame, ``ρ = |Δp|``,
  ``α = −θ + atan2(Δy, Δx)``, ``β = −θ − α``; ``v = k_ρ ρ``, ``ω = k_α α + k_β β``; locally exponentially
  stable iff ``k_ρ > 0, k_β < 0, k_α − k_ρ > 0`` (checked). When the goal is behind (|α| > π/2) the base
  drives backwards with α, β recomputed for the reversed heading.
* ``track_path``: pure pursuit on the polyline (look-ahead ``lookahead`` m), then the pose controller for
  the final pose.
* ``TurnMoveTurn``: the open-loop controller of the course notes: turn on the spot to face the goal,
  drive straight to it, turn to the goal heading, each phase timed from the plan alone
  (``simulate_turn_move_turn``). It reaches the goal exactly only when the wheels do what they are told.
Simulation: the commanded twist becomes wheel speeds by the base's inverse kinematics, scaled by a
``WheelDisturbance`` (what the wheels really turn); each step the encoders report those increments while
the true wheel travel is perturbed by slip noise of variance ``k |Δs|`` (Siegwart's error model). The
controller acts on the odometry estimate, whose covariance is propagated (``odometry_covariance_step``);
the true pose is integrated from the true travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...robots.mobile import MobileBase, WheelType, odometry_covariance_step, odometry_step
from .paths import wrap_angle


class ControllerGainError(ValueError):
    """Gains that violate the controller's stability conditions."""


@dataclass(frozen=True)
class PoseController:
    k_rho: float = 3.0
    k_alpha: float = 8.0
    k_beta: float = -1.5

    def __post_init__(self) -> None:
        if not (self.k_rho > 0 and self.k_beta < 0 and self.k_alpha - self.k_rho > 0):
            raise ControllerGainError(
                f"unstable gains k_rho={self.k_rho}, k_alpha={self.k_alpha}, k_beta={self.k_beta}: need "
                "k_rho > 0, k_beta < 0 and k_alpha - k_rho > 0")

    @property
    def strongly_stable(self) -> bool:
        """Siegwart's strong-stability condition ``k_α + 5/3 k_β − 2/π k_ρ > 0`` (no heading reversal)."""
        return self.k_alpha + 5.0 / 3.0 * self.k_beta - 2.0 / math.pi * self.k_rho > 0

    def polar(self, pose: np.ndarray, goal: np.ndarray) -> tuple[float, float, float, int]:
        """(ρ m, α rad, β rad, direction ±1) of ``pose`` relative to ``goal`` (both (x, y, θ) world)."""
        c, s = math.cos(goal[2]), math.sin(goal[2])
        dx_w, dy_w = goal[0] - pose[0], goal[1] - pose[1]
        dx, dy = c * dx_w + s * dy_w, -s * dx_w + c * dy_w
        th = wrap_angle(pose[2] - goal[2])
        rho = math.hypot(dx, dy)
        alpha = wrap_angle(-th + math.atan2(dy, dx))
        direction = 1
        if abs(alpha) > math.pi / 2:
            direction = -1
            alpha = wrap_angle(-th + math.atan2(-dy, -dx))
        beta = wrap_angle(-th - alpha)
        return rho, alpha, beta, direction

    def command(self, pose: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
        """(v m/s, ω rad/s) driving ``pose`` toward ``goal``."""
        rho, alpha, beta, direction = self.polar(pose, goal)
        return direction * self.k_rho * rho, self.k_alpha * alpha + self.k_beta * beta


@dataclass
class Simulation:
    """Time (K,) s, true poses (K, 3), odometry estimates (K, 3), covariances (K, 3, 3), wheel speeds (K-1, 2)."""

    t: np.ndarray
    true: np.ndarray
    estimate: np.ndarray
    cov: np.ndarray
    wheel_speeds: np.ndarray
    reached: bool


def _diff_drive_geometry(base: MobileBase) -> tuple[float, float]:
    fixed = [w for w in base.wheels if w.type == WheelType.FIXED]
    if len(fixed) != 2 or len(base.wheels[:]) < 2 or abs(fixed[0].l - fixed[1].l) > 1e-12:
        raise ValueError(f"odometry needs a differential-drive base (two coaxial fixed wheels); {base.name} "
                         "is not one")
    return fixed[0].r, fixed[0].l + fixed[1].l


@dataclass(frozen=True)
class WheelDisturbance:
    """A systematic wheel error: each wheel turns ``right`` / ``left`` × its commanded angle.

    ``right=0.97``: the right wheel travels 3 % less than commanded (a motor under load, a low gain).
    The encoders count the actual rotation, so the odometry sees the error; a plan executed open loop
    does not look at the odometry and cannot correct it, a feedback law on the odometry does.
    """

    right: float = 1.0
    left: float = 1.0

    def __post_init__(self) -> None:
        for label, f in (("right", self.right), ("left", self.left)):
            if not (math.isfinite(f) and f >= 0):
                raise ValueError(f"WheelDisturbance.{label} must be a finite factor >= 0, got {f}")


class _Sim:
    def __init__(self, base: MobileBase, pose0: np.ndarray, dt: float, kr: float, kl: float, seed: int,
                 v_max: float, w_max: float, disturbance: WheelDisturbance | None = None) -> None:
        self.base, self.dt, self.kr, self.kl = base, dt, kr, kl
        self.disturbance = disturbance or WheelDisturbance()
        self.r, self.axle = _diff_drive_geometry(base)
        self.rng = np.random.default_rng(seed)
        self.v_max, self.w_max = v_max, w_max
        p = np.asarray(pose0, float)
        self.true, self.est, self.cov = [p.copy()], [p.copy()], [np.zeros((3, 3))]
        self.speeds: list[np.ndarray] = []

    def step(self, v: float, w: float) -> None:
        scale = max(1.0, abs(v) / self.v_max, abs(w) / self.w_max)  # keeps the curvature v/ω
        v, w = v / scale, w / scale
        th = float(self.est[-1][2])
        phi = self.base.inverse_kinematics([v * math.cos(th), v * math.sin(th), w], theta=th)
        phi = phi * np.array([self.disturbance.right, self.disturbance.left])  # what the wheels really do
        self.speeds.append(phi)
        dsr, dsl = self.r * phi[0] * self.dt, self.r * phi[1] * self.dt
        self.cov.append(odometry_covariance_step(self.est[-1], self.cov[-1], dsr, dsl, self.axle, self.kr, self.kl))
        self.est.append(odometry_step(self.est[-1], dsr, dsl, self.axle))
        nr, nl = self.rng.standard_normal(2)
        tr = dsr + nr * math.sqrt(self.kr * abs(dsr))
        tl = dsl + nl * math.sqrt(self.kl * abs(dsl))
        self.true.append(odometry_step(self.true[-1], tr, tl, self.axle))

    def result(self, reached: bool) -> Simulation:
        k = len(self.true)
        return Simulation(np.arange(k) * self.dt, np.array(self.true), np.array(self.est), np.array(self.cov),
                          np.array(self.speeds).reshape(-1, 2), reached)


def simulate_pose_control(base: MobileBase, start: np.ndarray, goal: np.ndarray, controller: PoseController,
                          *, dt: float = 0.02, t_max: float = 30.0, v_max: float = 0.5, w_max: float = 2.0,
                          kr: float = 0.0, kl: float = 0.0, seed: int = 0, tol_m: float = 0.01,
                          tol_rad: float = 0.02, disturbance: WheelDisturbance | None = None) -> Simulation:
    """Drive from ``start`` to ``goal`` with the polar controller acting on the odometry estimate."""
    sim = _Sim(base, start, dt, kr, kl, seed, v_max, w_max, disturbance)
    goal = np.asarray(goal, float)
    for _ in range(int(t_max / dt)):
        rho, alpha, beta, _d = controller.polar(sim.est[-1], goal)
        if rho < tol_m and abs(wrap_angle(sim.est[-1][2] - goal[2])) < tol_rad:
            return sim.result(True)
        sim.step(*controller.command(sim.est[-1], goal))
    return sim.result(False)


@dataclass(frozen=True)
class TurnMoveTurn:
    """An open-loop plan from a start pose to a goal pose (world frame): turn ``turn1`` rad on the spot,
    drive ``distance`` m straight ahead, turn ``turn2`` rad. Turns are the shortest way (|turn| ≤ π)."""

    turn1: float
    distance: float
    turn2: float

    @classmethod
    def plan(cls, start: np.ndarray, goal: np.ndarray) -> TurnMoveTurn:
        """The plan between two (x m, y m, θ rad) poses; with coincident positions only one turn."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        d = float(np.hypot(*(goal[:2] - start[:2])))
        if d < 1e-12:
            return cls(wrap_angle(goal[2] - start[2]), 0.0, 0.0)
        heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
        return cls(wrap_angle(heading - start[2]), d, wrap_angle(goal[2] - heading))

    def commands(self, v: float, w: float, dt: float) -> np.ndarray:
        """(K, 2) per-step (v m/s, ω rad/s): each phase at the given speed, its last step shortened
        in speed (not in time) so the phase integrates exactly to its angle or length."""
        if not (v > 0 and w > 0 and dt > 0):
            raise ValueError(f"v, w and dt must be > 0, got {v}, {w}, {dt}")
        out = []
        for amount, speed, col in ((self.turn1, w, 1), (self.distance, v, 0), (self.turn2, w, 1)):
            if abs(amount) < 1e-15:
                continue
            n = math.ceil(abs(amount) / (speed * dt) - 1e-9)
            rate = amount / (n * dt)  # |rate| ≤ speed
            block = np.zeros((n, 2))
            block[:, col] = rate
            out.append(block)
        return np.vstack(out) if out else np.zeros((0, 2))


def simulate_turn_move_turn(base: MobileBase, start: np.ndarray, goal: np.ndarray, *, v: float = 0.3,
                            w: float = 1.0, dt: float = 0.02, kr: float = 0.0, kl: float = 0.0, seed: int = 0,
                            disturbance: WheelDisturbance | None = None, tol_m: float = 0.01,
                            tol_rad: float = 0.02) -> Simulation:
    """Execute ``TurnMoveTurn.plan(start, goal)`` open loop (no feedback) on a differential drive.

    ``reached`` compares the *true* final pose with the goal (``tol_m`` m, ``tol_rad`` rad): open loop,
    nothing else could tell whether the plan worked.
    """
    sim = _Sim(base, start, dt, kr, kl, seed, v, w, disturbance)
    for cmd_v, cmd_w in TurnMoveTurn.plan(start, goal).commands(v, w, dt):
        sim.step(float(cmd_v), float(cmd_w))
    end = sim.true[-1]
    goal = np.asarray(goal, float)
    ok = float(np.hypot(*(end[:2] - goal[:2]))) < tol_m and abs(wrap_angle(end[2] - goal[2])) < tol_rad
    return sim.result(ok)


def _lookahead_point(path: np.ndarray, p: np.ndarray, s_prev: float, lookahead: float
                     ) -> tuple[np.ndarray, float, float]:
    seg = np.diff(path, axis=0)
    seglen = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seglen)])
    # projection of p on every segment, then the closest one not behind the previous progress
    t = np.clip(np.einsum("ij,ij->i", p - path[:-1], seg) / np.maximum(seglen**2, 1e-12), 0, 1)
    proj = path[:-1] + t[:, None] * seg
    s_proj = cum[:-1] + t * seglen
    d = np.linalg.norm(proj - p, axis=1) + 1e3 * (s_proj < s_prev - 1e-9)
    s = float(s_proj[np.argmin(d)])
    target = min(s + lookahead, cum[-1])
    k = int(np.clip(np.searchsorted(cum, target) - 1, 0, len(seg) - 1))
    u = (target - cum[k]) / max(seglen[k], 1e-12)
    return path[k] + u * seg[k], s, float(cum[-1])


def track_path(base: MobileBase, path_xy: np.ndarray, start: np.ndarray, goal: np.ndarray, *,
               lookahead: float = 0.3, v_nominal: float = 0.4, controller: PoseController | None = None,
               dt: float = 0.02, t_max: float = 120.0, v_max: float = 0.5, w_max: float = 2.0, kr: float = 0.0,
               kl: float = 0.0, seed: int = 0, switch_m: float = 0.3) -> Simulation:
    """Pure pursuit along ``path_xy`` (M, 2), then the pose controller within ``switch_m`` of the goal."""
    controller = controller or PoseController()
    path = np.asarray(path_xy, float)[:, :2]
    goal = np.asarray(goal, float)
    sim = _Sim(base, start, dt, kr, kl, seed, v_max, w_max)
    s = 0.0
    for _ in range(int(t_max / dt)):
        p = sim.est[-1]
        target, s, total = _lookahead_point(path, p[:2], s, lookahead)
        if total - s < switch_m:
            rho, _a, _b, _d = controller.polar(p, goal)
            if rho < 0.01 and abs(wrap_angle(p[2] - goal[2])) < 0.02:
                return sim.result(True)
            sim.step(*controller.command(p, goal))
            continue
        dx, dy = target - p[:2]
        alpha = wrap_angle(math.atan2(dy, dx) - p[2])
        v = v_nominal * max(0.2, math.cos(alpha))
        w = 2 * v * math.sin(alpha) / max(math.hypot(dx, dy), 1e-6)
        sim.step(v, w)
    return sim.result(False)
