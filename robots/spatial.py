"""Rotations and rigid transforms: plain numpy (3, 3) / (4, 4) arrays in and out.

Conventions (angles in rad, lengths in m):

- ``rotx/roty/rotz(θ)``: active rotation by θ about the fixed x/y/z axis.
- Roll-pitch-yaw ``(r, p, y)``: ``R = Rz(y) · Ry(p) · Rx(r)`` (rotations about the fixed x,
  then y, then z axes; the URDF/ROS ``rpy``). The same matrix as Z-Y-X Euler angles
  ``(y, p, r)``.
- Z-Y-X Euler ``(a, b, c)``: ``R = Rz(a) · Ry(b) · Rx(c)`` (intrinsic z, y', x'');
  recovered with b ∈ [−π/2, π/2]. Z-Y-Z Euler ``(a, b, c)``: ``R = Rz(a) · Ry(b) · Rz(c)``;
  recovered with b ∈ [0, π].
- Gimbal lock (|b| = π/2 for Z-Y-X, b ∈ {0, π} for Z-Y-Z): only a sum or difference of the
  outer angles is defined; the convention here sets the **first angle a to 0** (for rpy:
  yaw = 0) and puts the whole rotation into the last one. The returned angles always
  reproduce the matrix.
- Axis-angle: unit axis (3,) and angle θ ∈ [0, π]; at θ = 0 the axis is undefined and
  ``(0, 0, 1)`` is returned. A rotation vector is ``θ · axis`` (pinocchio ``exp3``/``log3``).
- Quaternions are **(x, y, z, w)** arrays (scalar last, as in ROS and pinocchio's
  ``coeffs()``); returned with w ≥ 0.

pinocchio does the quaternion and exp/log work; it is imported on first use.
"""

from __future__ import annotations

import numpy as np

# Below this |cos b| (Z-Y-X) or |sin b| (Z-Y-Z) the outer angles are treated as coupled.
_GIMBAL_EPS = 1e-12


def _pin():
    import pinocchio

    return pinocchio


def _rotation(R, what: str = "R") -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"{what}: expected a (3, 3) rotation matrix, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError(f"{what}: rotation matrix has non-finite entries")
    return R


def _transform(T, what: str = "T") -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"{what}: expected a (4, 4) homogeneous transform, got shape {T.shape}")
    return T


def _three(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.shape != (3,):
        raise ValueError(f"{what}: expected 3 numbers, got {v.shape[0]}")
    return v


# ---- elementary rotations ------------------------------------------------------------
def rotx(angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` rad about x."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def roty(angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` rad about y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotz(angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` rad about z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ---- Euler angles --------------------------------------------------------------------
def euler_zyx_to_matrix(angles) -> np.ndarray:
    """``Rz(a) · Ry(b) · Rx(c)`` (3, 3) for ``angles = (a, b, c)`` in rad."""
    a, b, c = _three(angles, "euler_zyx")
    return rotz(a) @ roty(b) @ rotx(c)


def matrix_to_euler_zyx(R) -> np.ndarray:
    """Z-Y-X Euler angles (a, b, c), b ∈ [−π/2, π/2], with ``euler_zyx_to_matrix`` inverse.

    Gimbal lock (cos b ≈ 0): a = 0 and c carries the rotation. The last angle is always
    solved from the residual ``Ry(b)ᵀ Rz(a)ᵀ R`` so that the angles reproduce R to rounding
    error even just beside the singularity.
    """
    R = _rotation(R)
    cb = np.hypot(R[0, 0], R[1, 0])
    b = np.arctan2(-R[2, 0], cb)
    a = 0.0 if cb < _GIMBAL_EPS else np.arctan2(R[1, 0], R[0, 0])
    M = roty(b).T @ rotz(a).T @ R
    c = np.arctan2(M[2, 1], M[1, 1])
    return np.array([a, b, c])


def euler_zyz_to_matrix(angles) -> np.ndarray:
    """``Rz(a) · Ry(b) · Rz(c)`` (3, 3) for ``angles = (a, b, c)`` in rad."""
    a, b, c = _three(angles, "euler_zyz")
    return rotz(a) @ roty(b) @ rotz(c)


def matrix_to_euler_zyz(R) -> np.ndarray:
    """Z-Y-Z Euler angles (a, b, c), b ∈ [0, π], with ``euler_zyz_to_matrix`` inverse.

    Gimbal lock (sin b ≈ 0, b = 0 or π): a = 0 and c carries the rotation.
    """
    R = _rotation(R)
    sb = np.hypot(R[0, 2], R[1, 2])
    b = np.arctan2(sb, R[2, 2])
    a = 0.0 if sb < _GIMBAL_EPS else np.arctan2(R[1, 2], R[0, 2])
    M = roty(b).T @ rotz(a).T @ R
    c = np.arctan2(M[1, 0], M[0, 0])
    return np.array([a, b, c])


def rpy_to_matrix(rpy) -> np.ndarray:
    """``Rz(yaw) · Ry(pitch) · Rx(roll)`` (3, 3) for ``rpy = (roll, pitch, yaw)`` in rad."""
    r, p, y = _three(rpy, "rpy")
    return rotz(y) @ roty(p) @ rotx(r)


def matrix_to_rpy(R) -> np.ndarray:
    """(roll, pitch, yaw), pitch ∈ [−π/2, π/2]; in gimbal lock yaw = 0 (see module docs)."""
    a, b, c = matrix_to_euler_zyx(R)
    return np.array([c, b, a])


# ---- axis-angle, rotation vectors ----------------------------------------------------
def rotvec_to_matrix(rotvec) -> np.ndarray:
    """Rotation (3, 3) for the rotation vector θ·axis (3,) (pinocchio ``exp3``)."""
    return np.array(_pin().exp3(_three(rotvec, "rotation vector")))


def matrix_to_rotvec(R) -> np.ndarray:
    """Rotation vector θ·axis (3,), θ ∈ [0, π] (pinocchio ``log3``; handles θ ≈ 0 and θ ≈ π)."""
    return np.array(_pin().log3(_rotation(R)))


def axis_angle_to_matrix(axis, angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` rad about ``axis`` (3,, normalised here; must be non-zero)."""
    axis = _three(axis, "axis")
    n = np.linalg.norm(axis)
    if not n > 1e-12:
        raise ValueError("axis: a rotation axis must have non-zero length")
    return rotvec_to_matrix(axis / n * float(angle))


def matrix_to_axis_angle(R) -> tuple[np.ndarray, float]:
    """(unit axis (3,), angle θ ∈ [0, π]) of R; axis (0, 0, 1) when θ = 0."""
    w = matrix_to_rotvec(R)
    theta = float(np.linalg.norm(w))
    if theta < 1e-15:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return w / theta, theta


# ---- quaternions (x, y, z, w) --------------------------------------------------------
def quat_to_matrix(q_xyzw) -> np.ndarray:
    """Rotation (3, 3) of the quaternion (x, y, z, w); normalised here, zero norm is an error."""
    q = np.asarray(q_xyzw, dtype=float).reshape(-1)
    if q.shape != (4,):
        raise ValueError(f"quaternion: expected 4 numbers (x, y, z, w), got {q.shape[0]}")
    n = np.linalg.norm(q)
    if not (np.isfinite(n) and n > 1e-12):
        raise ValueError(f"quaternion: norm must be finite and non-zero, got {n}")
    return np.array(_pin().Quaternion(q / n).toRotationMatrix())


def matrix_to_quat(R) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of R, with w ≥ 0."""
    q = np.array(_pin().Quaternion(_rotation(R)).normalized().coeffs())
    return -q if q[3] < 0 else q


# ---- homogeneous transforms ----------------------------------------------------------
def transform(R=None, p=None) -> np.ndarray:
    """Homogeneous transform (4, 4) from rotation R (3, 3; identity if None) and position p (3,; m)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = _rotation(R)
    if p is not None:
        T[:3, 3] = _three(p, "p")
    return T


def inverse_transform(T) -> np.ndarray:
    """Inverse (4, 4) of a rigid transform: ``[Rᵀ, −Rᵀp]``."""
    T = _transform(T)
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def pose_error(T_current, T_target) -> np.ndarray:
    """Error (6,) from the current to the target pose, both in the base frame.

    ``[p_target − p_current (m); log3(R_target · R_currentᵀ) (rad)]``: the translation that
    moves the current origin onto the target origin and the rotation vector, in base-frame
    axes, that turns the current orientation into the target one. It matches the geometric
    Jacobian rows [v; ω], so ``dq = J⁺ · pose_error(fk(q), T_target)`` steps towards the target.
    """
    Tc = _transform(T_current, "T_current")
    Tt = _transform(T_target, "T_target")
    e = np.empty(6)
    e[:3] = Tt[:3, 3] - Tc[:3, 3]
    e[3:] = matrix_to_rotvec(Tt[:3, :3] @ Tc[:3, :3].T)
    return e


def se3_to_matrix(M) -> np.ndarray:
    """A pinocchio ``SE3`` as a (4, 4) array."""
    return np.array(M.homogeneous)


def matrix_to_se3(T):
    """A (4, 4) rigid transform as a pinocchio ``SE3``."""
    T = _transform(T)
    return _pin().SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
