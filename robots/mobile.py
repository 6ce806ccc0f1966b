"""Wheeled mobile bases: stacked constraints, mobility/manoeuvrability, kinematics, presets, odometry.

Frames: the world (inertial) frame {I} and the robot frame {R} at the reference point P.
A pose is ``(x, y, theta)`` (m, m, rad) in {I}; a twist ``xi_I = (x_dot, y_dot, theta_dot)`` is expressed in
{I}; ``xi_R = R(theta) xi_I`` with ``R(theta) = [[c, s, 0], [-s, c, 0], [0, 0, 1]]`` (Siegwart eq. 3.2).
Footprints are (N, 2) counter-clockwise polygons in {R} (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .uncertainty import propagate_covariance
from .wheels import (
    Wheel,
    WheelType,
    castor_wheel,
    fixed_wheel,
    steered_wheel,
    swedish_wheel,
)

_RANK_TOL = 1e-9


class KinematicConstraintError(ValueError):
    """A twist violates the base's sliding constraints, or wheel speeds are mutually inconsistent."""


def rotation_world_to_robot(theta: float) -> np.ndarray:
    """(3, 3) ``R(theta)`` mapping a world-frame twist into the robot frame."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _rank(m: np.ndarray) -> int:
    if m.size == 0:
        return 0
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > _RANK_TOL * max(1.0, s[0])))


@dataclass(frozen=True)
class Degrees:
    """Siegwart's degrees: mobility ``dm = 3 - rank C1``, steerability ``ds = rank C1s``, ``dM = dm + ds``."""

    mobility: int
    steerability: int

    @property
    def maneuverability(self) -> int:
        return self.mobility + self.steerability

    @property
    def holonomic(self) -> bool:
        """True when the differential degrees of freedom equal the workspace DOF (dm = 3)."""
        return self.mobility == 3


@dataclass(frozen=True)
class MobileBase:
    """A chassis with wheels and a footprint polygon ((N, 2), m, robot frame)."""

    name: str
    wheels: tuple[Wheel, ...]
    footprint: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        fp = np.asarray(self.footprint, dtype=float)
        if fp.ndim != 2 or fp.shape[1] != 2 or fp.shape[0] < 3:
            raise ValueError(f"footprint must be an (N>=3, 2) polygon, got shape {fp.shape}")
        object.__setattr__(self, "footprint", fp)
        object.__setattr__(self, "wheels", tuple(self.wheels))
        if not self.wheels:
            raise ValueError("a mobile base needs at least one wheel")

    # -- constraint matrices ---------------------------------------------------------------
    def _betas(self, steering: np.ndarray | None) -> list[float]:
        steered = [i for i, w in enumerate(self.wheels) if w.steerable]
        betas = [w.beta for w in self.wheels]
        if steering is not None:
            steering = np.atleast_1d(np.asarray(steering, dtype=float))
            if steering.shape != (len(steered),):
                raise ValueError(f"steering needs {len(steered)} angles (one per steered wheel), "
                                 f"got {steering.shape}")
            for i, b in zip(steered, steering, strict=True):
                betas[i] = float(b)
        return betas

    @property
    def driven_indices(self) -> tuple[int, ...]:
        """Indices of the wheels whose speeds are determined by the motion (fixed, steered, Swedish)."""
        return tuple(i for i, w in enumerate(self.wheels) if w.driven)

    @property
    def n_steered(self) -> int:
        return sum(w.steerable for w in self.wheels)

    def J1(self, steering: np.ndarray | None = None) -> np.ndarray:
        """(n_driven, 3) rolling-constraint rows of the driven wheels (``J1 xi_R = J2 phi_dot``)."""
        betas = self._betas(steering)
        rows = [self.wheels[i].rolling_row(betas[i]) for i in self.driven_indices]
        return np.array(rows).reshape(-1, 3)

    def J2(self) -> np.ndarray:
        """(n_driven,) diagonal of J2: wheel radius (``r cos gamma`` for Swedish wheels), m."""
        return np.array([self.wheels[i].rolling_gain for i in self.driven_indices])

    def C1(self, steering: np.ndarray | None = None) -> np.ndarray:
        """(k, 3) sliding-constraint rows ``[C1f; C1s(beta_s)]`` (``C1 xi_R = 0``)."""
        betas = self._betas(steering)
        rows = [w.sliding_row(b) for w, b in zip(self.wheels, betas, strict=True)]
        return np.array([r for r in rows if r is not None]).reshape(-1, 3)

    def C1s(self, steering: np.ndarray | None = None) -> np.ndarray:
        """(n_steered, 3) sliding rows of the steered standard wheels only."""
        betas = self._betas(steering)
        rows = [w.sliding_row(b) for w, b in zip(self.wheels, betas, strict=True) if w.steerable]
        return np.array(rows).reshape(-1, 3)

    def C1f(self) -> np.ndarray:
        """(k, 3) sliding rows of the wheels that are not steered (fixed standard, degenerate Swedish)."""
        rows = [w.sliding_row() for w in self.wheels if not w.steerable]
        return np.array([r for r in rows if r is not None]).reshape(-1, 3)

    def coordinated_steering(self, twist_robot: np.ndarray) -> np.ndarray:
        """Steering angles (n_steered,) rad that let every steered wheel roll without sliding under
        ``twist_robot`` (3,) = (ẋ, ẏ, θ̇) in {R}: each axle normal to its contact point's velocity, so
        all zero-motion lines pass through the twist's ICR. A wheel at the ICR keeps its ``beta``."""
        xi = np.asarray(twist_robot, dtype=float).reshape(3)
        out = []
        for w in self.wheels:
            if not w.steerable:
                continue
            v = (xi[0] - xi[2] * w.l * math.sin(w.alpha), xi[1] + xi[2] * w.l * math.cos(w.alpha))
            if math.hypot(*v) < _RANK_TOL:
                out.append(w.beta)
            else:  # the axle direction (cos(α+β), sin(α+β)) normal to the contact point's velocity
                out.append(math.atan2(v[1], v[0]) + math.pi / 2 - w.alpha)
        return np.array(out)

    def degrees(self) -> Degrees:
        """Siegwart's δm, δs (§3.3) at generic *coordinated* steering, where the base can move.

        The fixed wheels allow the twists in the null space of C1f. For a generic such twist (a fixed
        set of seeded samples, so the answer is deterministic) every steered wheel is turned to roll
        along it (``coordinated_steering``); there ``δm = 3 − rank [C1f; C1s(βs)]`` and
        ``δs = rank C1s(βs)``, the maximum ranks over the samples. Uncoordinated steering angles
        would make three or more steered wheels lock the base (rank 3), which no real controller does.
        A base whose fixed wheels already lock it (rank C1f = 3) has δm = 0 and δs from free angles.
        """
        if not self.n_steered:
            return Degrees(mobility=3 - _rank(self.C1()), steerability=0)
        c1f = self.C1f()
        rng = np.random.default_rng(12345)
        if _rank(c1f) == 3:
            samples = rng.uniform(-math.pi, math.pi, size=(16, self.n_steered))
            return Degrees(mobility=0, steerability=max(_rank(self.C1s(b)) for b in samples))
        _, sv, vt = np.linalg.svd(np.vstack([c1f, np.zeros((1, 3))]))
        null = vt[int(np.sum(sv > _RANK_TOL * max(1.0, sv[0]))):]  # (3 − rank C1f, 3) allowed twists
        rank_c1, rank_c1s = 0, 0
        for coeffs in rng.standard_normal((16, len(null))):
            betas = self.coordinated_steering(coeffs @ null)
            rank_c1 = max(rank_c1, _rank(self.C1(betas)))
            rank_c1s = max(rank_c1s, _rank(self.C1s(betas)))
        return Degrees(mobility=3 - rank_c1, steerability=rank_c1s)

    def instantaneous_centre(self, steering: np.ndarray | None = None, tol: float = 1e-9
                             ) -> np.ndarray | None:
        """ICR (2,) in {R} (m): the one point where every standard wheel's zero-motion line meets.

        A fixed or steered standard wheel at ``l (cos α, sin α)`` can only turn about points on its axle
        line (direction ``(cos(α+β), sin(α+β))``). The lines are intersected by least squares; None
        when they do not meet in one point: parallel lines (pure translation, ICR at infinity), a
        single line (differential drive: the ICR slides along the axle with the wheel speeds), or
        lines that miss each other by more than ``tol`` m (the wheels fight; no rigid motion). Castor,
        Swedish and spherical wheels do not constrain the ICR.
        """
        betas = self._betas(steering)
        rows, rhs = [], []
        for w, b in zip(self.wheels, betas, strict=True):
            if w.type not in (WheelType.FIXED, WheelType.STEERED):
                continue
            normal = np.array([-math.sin(w.alpha + b), math.cos(w.alpha + b)])  # ⟂ to the axle line
            rows.append(normal)
            rhs.append(float(normal @ (w.l * np.array([math.cos(w.alpha), math.sin(w.alpha)]))))
        if len(rows) < 2:
            return None
        A, bvec = np.array(rows), np.array(rhs)
        if _rank(A) < 2:
            return None
        p, *_ = np.linalg.lstsq(A, bvec, rcond=None)
        if float(np.max(np.abs(A @ p - bvec))) > tol * (1.0 + float(np.linalg.norm(p))):
            return None
        return p

    # -- kinematics ------------------------------------------------------------------------
    def forward_kinematics(self, wheel_speeds: np.ndarray, theta: float = 0.0,
                           steering: np.ndarray | None = None, tol: float = 1e-8) -> np.ndarray:
        """World-frame twist (3,) from the driven wheels' speeds (rad/s, ordered as ``driven_indices``).

        Solves ``[J1; C1] R(theta) xi_I = [J2 phi_dot; 0]``. Raises ``KinematicConstraintError`` when the
        speeds are inconsistent (no twist produces them) or do not determine the twist (rank < 3).
        """
        phi = np.asarray(wheel_speeds, dtype=float).reshape(-1)
        nd = len(self.driven_indices)
        if phi.shape != (nd,):
            raise ValueError(f"{self.name}: need {nd} wheel speeds (driven wheels), got {phi.shape[0]}")
        A = np.vstack([self.J1(steering), self.C1(steering)])
        b = np.concatenate([self.J2() * phi, np.zeros(A.shape[0] - nd)])
        if _rank(A) < 3:
            raise KinematicConstraintError(f"{self.name}: wheel speeds do not determine the motion "
                                           f"(stacked constraint rank {_rank(A)} < 3)")
        xi_r, *_ = np.linalg.lstsq(A, b, rcond=None)
        resid = float(np.linalg.norm(A @ xi_r - b))
        if resid > tol * (1.0 + float(np.linalg.norm(b))):
            raise KinematicConstraintError(f"{self.name}: wheel speeds are inconsistent with rigid-body "
                                           f"motion (constraint residual {resid:.3g})")
        return rotation_world_to_robot(theta).T @ xi_r

    def inverse_kinematics(self, twist_world: np.ndarray, theta: float = 0.0,
                           steering: np.ndarray | None = None, tol: float = 1e-8) -> np.ndarray:
        """Driven wheels' speeds (rad/s) for a world-frame twist; refuses twists that slide a wheel."""
        xi_r = rotation_world_to_robot(theta) @ np.asarray(twist_world, dtype=float).reshape(3)
        c1 = self.C1(steering)
        if c1.size:
            viol = c1 @ xi_r
            worst = float(np.max(np.abs(viol)))
            if worst > tol * (1.0 + float(np.linalg.norm(xi_r))):
                raise KinematicConstraintError(
                    f"{self.name}: twist {np.round(xi_r, 6).tolist()} (robot frame) violates the sliding "
                    f"constraints (max |C1 xi_R| = {worst:.3g} m/s); this base has mobility "
                    f"{self.degrees().mobility}")
        return (self.J1(steering) @ xi_r) / self.J2()


# -- presets -------------------------------------------------------------------------------
def _rect(length: float, width: float, x_offset: float = 0.0) -> np.ndarray:
    hl, hw = length / 2, width / 2
    return np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]]) + [x_offset, 0.0]


def differential_drive(wheel_radius: float = 0.05, half_axle: float = 0.2, length: float = 0.5,
                       width: float = 0.45) -> MobileBase:
    """Two coaxial fixed wheels (left alpha=pi/2, beta=0; right alpha=-pi/2, beta=pi) + a front castor."""
    wheels = (
        fixed_wheel(-math.pi / 2, half_axle, math.pi, wheel_radius),  # right
        fixed_wheel(math.pi / 2, half_axle, 0.0, wheel_radius),  # left
        castor_wheel(0.0, 0.8 * length / 2, d=0.03),
    )
    return MobileBase("differential_drive", wheels, _rect(length, width))


def tricycle(wheel_radius: float = 0.05, wheelbase: float = 0.4, half_axle: float = 0.15,
             length: float = 0.6, width: float = 0.4) -> MobileBase:
    """Fixed rear axle (reference point at its centre) and one steered front wheel (beta = pi/2 + steer)."""
    wheels = (
        fixed_wheel(-math.pi / 2, half_axle, math.pi, wheel_radius),
        fixed_wheel(math.pi / 2, half_axle, 0.0, wheel_radius),
        steered_wheel(0.0, wheelbase, math.pi / 2, wheel_radius),
    )
    return MobileBase("tricycle", wheels, _rect(length, width, x_offset=wheelbase / 2))


def car(wheelbase: float = 0.4, half_track: float = 0.15, length: float = 0.6, width: float = 0.35,
        wheel_radius: float = 0.05) -> MobileBase:
    """Ackermann car as its bicycle model (one virtual steered front wheel); car-shaped footprint."""
    base = tricycle(wheel_radius, wheelbase, half_track, length, width)
    return MobileBase("car", base.wheels, base.footprint)


def omni_three_swedish(wheel_radius: float = 0.05, radius: float = 0.2) -> MobileBase:
    """Three 90° Swedish wheels (gamma = 0) at 120° spacing, wheel planes tangent to the chassis circle."""
    wheels = tuple(swedish_wheel(a, radius, 0.0, 0.0, wheel_radius) for a in (0.0, 2 * math.pi / 3,
                                                                               4 * math.pi / 3))
    ang = np.linspace(0, 2 * math.pi, 7)[:-1] + math.pi / 6
    fp = (radius + 0.05) / math.cos(math.pi / 6) * np.column_stack([np.cos(ang), np.sin(ang)])
    return MobileBase("omni_three_swedish", wheels, fp)


def mecanum(wheel_radius: float = 0.05, half_length: float = 0.2, half_width: float = 0.15) -> MobileBase:
    """Four 45° Swedish (mecanum) wheels at the corners, wheel planes along x, X roller pattern."""
    wheels = []
    for sx, sy, g in ((1, 1, -math.pi / 4), (1, -1, math.pi / 4), (-1, 1, math.pi / 4), (-1, -1, -math.pi / 4)):
        x, y = sx * half_length, sy * half_width
        a = math.atan2(y, x)
        wheels.append(swedish_wheel(a, math.hypot(x, y), math.pi / 2 - a, g, wheel_radius))
    return MobileBase("mecanum", tuple(wheels), _rect(2 * half_length + 0.1, 2 * half_width + 0.1))


def two_steer(wheel_radius: float = 0.05, half_length: float = 0.25, width: float = 0.4) -> MobileBase:
    """Two steered standard wheels front and rear on the x axis, plus a side castor for support."""
    wheels = (
        steered_wheel(0.0, half_length, math.pi / 2, wheel_radius),
        steered_wheel(math.pi, half_length, math.pi / 2, wheel_radius),
        castor_wheel(math.pi / 2, width / 3, d=0.03),
    )
    return MobileBase("two_steer", wheels, _rect(2 * half_length + 0.1, width))


def omni_steer(wheel_radius: float = 0.05, radius: float = 0.2) -> MobileBase:
    """One steered standard wheel and two castors (Siegwart's omni-steer: dm = 2, ds = 1)."""
    wheels = (
        steered_wheel(0.0, radius, math.pi / 2, wheel_radius),
        castor_wheel(2 * math.pi / 3, radius, d=0.03),
        castor_wheel(4 * math.pi / 3, radius, d=0.03),
    )
    return MobileBase("omni_steer", wheels, _rect(2 * radius + 0.1, 2 * radius + 0.1))


def four_wheel_steered(wheel_radius: float = 0.05, half_length: float = 0.25, half_width: float = 0.2
                       ) -> MobileBase:
    """Four independently steered standard wheels at the corners (δm, δs, δM) = (1, 2, 3).

    Straight ahead every wheel plane is along x: ``beta = pi/2 - alpha``, so ``alpha + beta = pi/2``.
    """
    wheels = []
    for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
        x, y = sx * half_length, sy * half_width
        a = math.atan2(y, x)
        wheels.append(steered_wheel(a, math.hypot(x, y), math.pi / 2 - a, wheel_radius))
    return MobileBase("four_wheel_steered", tuple(wheels), _rect(2 * half_length + 0.1, 2 * half_width + 0.1))


PRESETS = {
    "differential_drive": differential_drive,
    "tricycle": tricycle,
    "car": car,
    "omni_three_swedish": omni_three_swedish,
    "mecanum": mecanum,
    "two_steer": two_steer,
    "omni_steer": omni_steer,
    "four_wheel_steered": four_wheel_steered,
}


def load_base(name: str, **params: float) -> MobileBase:
    """A preset base by name (see ``PRESETS``); unknown names raise KeyError listing the known ones."""
    try:
        factory = PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown mobile base {name!r}; known: {', '.join(sorted(PRESETS))}") from None
    return factory(**params)


def circumscribed_radius(footprint: np.ndarray) -> float:
    """Radius (m) of the smallest origin-centred disc containing the footprint (any heading)."""
    return float(np.max(np.linalg.norm(np.asarray(footprint, dtype=float), axis=1)))


# -- differential-drive odometry -----------------------------------------------------------
def odometry_step(poses: np.ndarray, dsr: np.ndarray, dsl: np.ndarray, axle: float) -> np.ndarray:
    """Dead-reckoning update (Siegwart eq. 5.7), vectorized: poses (..., 3), dsr/dsl (...) m, axle b in m."""
    poses = np.asarray(poses, dtype=float)
    ds = 0.5 * (dsr + dsl)
    dth = (dsr - dsl) / axle
    mid = poses[..., 2] + 0.5 * dth
    out = np.empty(np.broadcast_shapes(poses.shape, np.shape(mid) + (3,)))
    out[..., 0] = poses[..., 0] + ds * np.cos(mid)
    out[..., 1] = poses[..., 1] + ds * np.sin(mid)
    out[..., 2] = poses[..., 2] + dth
    return out


def odometry_jacobians(pose: np.ndarray, dsr: float, dsl: float, axle: float) -> tuple[np.ndarray, np.ndarray]:
    """(F_p (3, 3), F_rl (3, 2)) of the odometry update with respect to the pose and (dsr, dsl)."""
    ds = 0.5 * (dsr + dsl)
    mid = pose[2] + 0.5 * (dsr - dsl) / axle
    c, s = math.cos(mid), math.sin(mid)
    fp = np.array([[1.0, 0.0, -ds * s], [0.0, 1.0, ds * c], [0.0, 0.0, 1.0]])
    k = ds / (2 * axle)
    frl = np.array([[0.5 * c - k * s, 0.5 * c + k * s],
                    [0.5 * s + k * c, 0.5 * s - k * c],
                    [1.0 / axle, -1.0 / axle]])
    return fp, frl


def odometry_covariance_step(pose: np.ndarray, cov: np.ndarray, dsr: float, dsl: float, axle: float,
                             kr: float, kl: float) -> np.ndarray:
    """(3, 3) pose covariance after one increment: ``C_Y = F_X C_X F_X^T`` with X = (pose, dsr, dsl),
    ``F_X = [F_p | F_rl]`` and ``C_X = blockdiag(cov, diag(kr |dsr|, kl |dsl|))`` (the pose estimate and
    the new increments are independent)."""
    fp, frl = odometry_jacobians(pose, dsr, dsl, axle)
    cov_x = np.zeros((5, 5))
    cov_x[:3, :3] = cov
    cov_x[3, 3], cov_x[4, 4] = kr * abs(dsr), kl * abs(dsl)
    return propagate_covariance(np.hstack([fp, frl]), cov_x)


def propagate_odometry(pose0: np.ndarray, cov0: np.ndarray, dsr: np.ndarray, dsl: np.ndarray, axle: float,
                       kr: float, kl: float) -> tuple[np.ndarray, np.ndarray]:
    """Poses (K+1, 3) and covariances (K+1, 3, 3) along K wheel increments (m).

    ``Sigma' = F_p Sigma F_p^T + F_rl diag(kr |dsr|, kl |dsl|) F_rl^T`` (Siegwart eq. 5.8-5.9): the general
    law ``C_Y = F_X C_X F_X^T`` (``uncertainty.propagate_covariance``) with X = (pose, dsr, dsl),
    ``F_X = [F_p | F_rl]`` and ``C_X = blockdiag(Sigma, Q)``;
    ``kr``, ``kl`` in m (variance per metre travelled).
    """
    dsr = np.asarray(dsr, dtype=float).reshape(-1)
    dsl = np.asarray(dsl, dtype=float).reshape(-1)
    if dsr.shape != dsl.shape:
        raise ValueError(f"dsr and dsl need the same length, got {dsr.shape} and {dsl.shape}")
    poses = np.empty((len(dsr) + 1, 3))
    covs = np.empty((len(dsr) + 1, 3, 3))
    poses[0] = np.asarray(pose0, dtype=float)
    covs[0] = np.asarray(cov0, dtype=float)
    for k in range(len(dsr)):
        covs[k + 1] = odometry_covariance_step(poses[k], covs[k], dsr[k], dsl[k], axle, kr, kl)
        poses[k + 1] = odometry_step(poses[k], dsr[k], dsl[k], axle)
    return poses, covs


__all__ = [
    "PRESETS",
    "Degrees",
    "KinematicConstraintError",
    "MobileBase",
    "WheelType",
    "car",
    "circumscribed_radius",
    "differential_drive",
    "four_wheel_steered",
    "load_base",
    "mecanum",
    "odometry_covariance_step",
    "odometry_jacobians",
    "odometry_step",
    "omni_steer",
    "omni_three_swedish",
    "propagate_odometry",
    "rotation_world_to_robot",
    "tricycle",
    "two_steer",
]
