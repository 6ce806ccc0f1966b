"""Joint torques of a timed trajectory through pinocchio's inverse dynamics (RNEA), for URDF arms.

Used by the TOPP-RA wrapper (torque limits as a third constraint) and by the verifier.
Torques are evaluated on samples (1 kHz by default), not bounded analytically: they are not
polynomials in time. Units: N·m (revolute), N (prismatic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError


@dataclass(frozen=True)
class TorqueModel:
    """Inverse dynamics of an arm and its torque bounds ``limits`` (dof,)."""

    robot: object
    limits: np.ndarray

    @staticmethod
    def for_robot(robot, limits=None) -> TorqueModel:
        """From a URDF arm (``robot.pin_model``); ``limits`` default to the model's effort limits."""
        model = getattr(robot, "pin_model", None)
        if model is None:
            raise TrajectoryError(
                f"{getattr(robot, 'name', robot)!r} has no dynamic model: torque limits need a URDF arm"
            )
        lim = np.asarray(model.effortLimit if limits is None else limits, dtype=float).reshape(-1)
        if lim.shape != (model.nv,) or np.any(~(lim > 0)):
            raise TrajectoryError(f"torque limits must be {model.nv} positive numbers, got {lim}")
        return TorqueModel(robot=robot, limits=lim)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """τ (dof,) = M(q) q̈ + C(q, q̇) q̇ + g(q) for one state."""
        import pinocchio as pin

        model = self.robot.pin_model
        data = self.robot.pin_data
        return np.array(
            pin.rnea(model, data, np.asarray(q, float), np.asarray(qd, float), np.asarray(qdd, float))
        )

    def torques(self, Q: np.ndarray, QD: np.ndarray, QDD: np.ndarray) -> np.ndarray:
        """τ (N, dof) for N states."""
        return np.array([self.inverse_dynamics(q, v, a) for q, v, a in zip(Q, QD, QDD, strict=True)])

    def gravity(self, Q: np.ndarray) -> np.ndarray:
        z = np.zeros(Q.shape[1])
        return np.array([self.inverse_dynamics(q, z, z) for q in Q])


def torque_profile(model: TorqueModel, traj: PiecewisePolynomial, hz: float = 1000.0):
    """Times (N,), torques (N, dof) and gravity torques (N, dof) sampled at ``hz``."""
    t = np.linspace(traj.t_start, traj.t_end, max(2, int(np.ceil(traj.duration * hz)) + 1))
    Q, QD, QDD = traj.evaluate_many(t, (0, 1, 2))
    return t, model.torques(Q, QD, QDD), model.gravity(Q)


def time_scale_for_torque(model: TorqueModel, traj: PiecewisePolynomial, hz: float = 1000.0) -> float:
    """A small uniform time stretch λ >= 1 bringing the sampled torques within the limits.

    Stretching time by λ divides the inertial and Coriolis part d = τ - g by λ² and leaves the
    gravity part g. λ² >= |d| / (τmax - |g|) always suffices (|d/λ² + g| <= |d|/λ² + |g|);
    below that bound, bisection finds a smaller λ that passes the exact test
    |d/λ² + g| <= τmax on every sample. Raises ``TrajectoryError`` when gravity alone
    exceeds a limit somewhere.
    """
    _, tau, g = torque_profile(model, traj, hz)
    room = model.limits[None, :] - np.abs(g)
    if np.any(room <= 0):
        raise TrajectoryError("gravity torque alone exceeds a torque limit on the path")
    d = tau - g

    def ok(lam: float) -> bool:
        return bool(np.all(np.abs(d / lam**2 + g) <= model.limits[None, :]))

    if ok(1.0):
        return 1.0
    hi = float(max(1.0, np.sqrt(np.max(np.abs(d) / room)))) * (1.0 + 1e-12)
    # The triangle-inequality bound is conservative; bisect below it on the exact sampled test.
    lo = 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi
