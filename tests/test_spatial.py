"""Spatial maths against scipy's Rotation (an independent implementation) and round trips."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.robots import spatial as sp
from scipy.spatial.transform import Rotation

N_RANDOM = 1000
TOL = 1e-9


@pytest.fixture(scope="module")
def rotations() -> np.ndarray:
    """1000 uniform random rotations plus near-singular ones for every Euler convention."""
    rng = np.random.default_rng(7)
    R = list(Rotation.random(N_RANDOM, random_state=11).as_matrix())
    eps = [0.0, 1e-15, 1e-13, 1e-11, 1e-9, 1e-7, 1e-5, 1e-3]
    for e in eps:
        for sign in (-1.0, 1.0):
            a, c = rng.uniform(-np.pi, np.pi, 2)
            R.append(sp.rotz(a) @ sp.roty(sign * (np.pi / 2 - e)) @ sp.rotx(c))  # Z-Y-X lock
            R.append(sp.rotz(a) @ sp.roty(sign * e) @ sp.rotz(c))  # Z-Y-Z, b ≈ 0
            R.append(sp.rotz(a) @ sp.roty(np.pi - e) @ sp.rotz(c))  # Z-Y-Z, b ≈ π
            axis = rng.normal(size=3)
            R.append(Rotation.from_rotvec(axis / np.linalg.norm(axis) * (np.pi - e)).as_matrix())  # θ ≈ π
            R.append(Rotation.from_rotvec(axis / np.linalg.norm(axis) * e).as_matrix())  # θ ≈ 0
    return np.array(R)


def test_elementary_rotations_match_scipy():
    for angle in np.linspace(-4, 4, 17):
        assert np.allclose(sp.rotx(angle), Rotation.from_euler("x", angle).as_matrix(), atol=1e-15)
        assert np.allclose(sp.roty(angle), Rotation.from_euler("y", angle).as_matrix(), atol=1e-15)
        assert np.allclose(sp.rotz(angle), Rotation.from_euler("z", angle).as_matrix(), atol=1e-15)


def test_euler_forward_maps_match_scipy():
    rng = np.random.default_rng(1)
    for a, b, c in rng.uniform(-np.pi, np.pi, (50, 3)):
        zyx = Rotation.from_euler("ZYX", [a, b, c]).as_matrix()
        zyz = Rotation.from_euler("ZYZ", [a, b, c]).as_matrix()
        assert np.allclose(sp.euler_zyx_to_matrix([a, b, c]), zyx)
        assert np.allclose(sp.euler_zyz_to_matrix([a, b, c]), zyz)
        # rpy = rotations about the fixed x, y, z axes (scipy's extrinsic "xyz").
        assert np.allclose(sp.rpy_to_matrix([a, b, c]), Rotation.from_euler("xyz", [a, b, c]).as_matrix())


@pytest.mark.parametrize(
    ("to_angles", "to_matrix"),
    [
        (sp.matrix_to_euler_zyx, sp.euler_zyx_to_matrix),
        (sp.matrix_to_euler_zyz, sp.euler_zyz_to_matrix),
        (sp.matrix_to_rpy, sp.rpy_to_matrix),
    ],
)
def test_euler_round_trip_reproduces_matrix(rotations, to_angles, to_matrix):
    worst = max(np.abs(to_matrix(to_angles(R)) - R).max() for R in rotations)
    assert worst < TOL


def test_euler_angles_in_documented_ranges_and_match_scipy_off_singularity(rotations):
    for R in rotations[:N_RANDOM]:
        a, b, c = sp.matrix_to_euler_zyx(R)
        assert -np.pi / 2 <= b <= np.pi / 2
        if np.cos(b) > 1e-3:
            assert np.allclose([a, b, c], Rotation.from_matrix(R).as_euler("ZYX"), atol=1e-9)
        a, b, c = sp.matrix_to_euler_zyz(R)
        assert 0.0 <= b <= np.pi


def test_gimbal_lock_convention_first_angle_zero():
    R = sp.rotz(0.3) @ sp.roty(np.pi / 2) @ sp.rotx(0.5)  # only c - a = 0.2 is defined
    assert np.allclose(sp.matrix_to_euler_zyx(R), [0.0, np.pi / 2, 0.2], atol=1e-12)
    R = sp.rotz(0.3) @ sp.roty(-np.pi / 2) @ sp.rotx(0.5)  # only a + c = 0.8 is defined
    assert np.allclose(sp.matrix_to_euler_zyx(R), [0.0, -np.pi / 2, 0.8], atol=1e-12)
    R = sp.rotz(0.3) @ sp.rotz(0.5)  # ZYZ with b = 0: a + c = 0.8
    assert np.allclose(sp.matrix_to_euler_zyz(R), [0.0, 0.0, 0.8], atol=1e-12)
    R = sp.rotz(0.3) @ sp.roty(np.pi) @ sp.rotz(0.5)  # b = π: a - c = -0.2
    assert np.allclose(sp.matrix_to_euler_zyz(R), [0.0, np.pi, 0.2], atol=1e-12)
    assert np.allclose(sp.matrix_to_rpy(sp.rpy_to_matrix([0.5, np.pi / 2, 0.3])), [0.2, np.pi / 2, 0.0])


def test_axis_angle_and_rotvec_round_trip(rotations):
    for R in rotations:
        axis, angle = sp.matrix_to_axis_angle(R)
        assert 0.0 <= angle <= np.pi + 1e-12
        assert abs(np.linalg.norm(axis) - 1.0) < 1e-12
        assert np.abs(sp.axis_angle_to_matrix(axis, angle) - R).max() < TOL
        w = sp.matrix_to_rotvec(R)
        assert np.abs(sp.rotvec_to_matrix(w) - R).max() < TOL
        # scipy's rotation vector is the same up to the sign ambiguity at θ = π.
        ws = Rotation.from_matrix(R).as_rotvec()
        assert np.allclose(w, ws, atol=1e-7) or np.allclose(w, -ws, atol=1e-7)


def test_axis_angle_special_cases():
    axis, angle = sp.matrix_to_axis_angle(np.eye(3))
    assert angle == 0.0 and np.allclose(axis, [0, 0, 1])
    axis, angle = sp.matrix_to_axis_angle(sp.rotx(np.pi))
    assert np.isclose(angle, np.pi) and np.allclose(np.abs(axis), [1, 0, 0])
    assert np.allclose(sp.axis_angle_to_matrix([0, 0, 2.0], 0.4), sp.rotz(0.4))  # axis normalised
    with pytest.raises(ValueError, match="non-zero"):
        sp.axis_angle_to_matrix([0, 0, 0], 1.0)


def test_quaternion_xyzw_matches_scipy_and_round_trips(rotations):
    for R in rotations:
        q = sp.matrix_to_quat(R)
        assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        qs = Rotation.from_matrix(R).as_quat()  # scipy is (x, y, z, w) too
        assert np.allclose(q, qs, atol=1e-9) or np.allclose(q, -qs, atol=1e-9)
        assert np.abs(sp.quat_to_matrix(q) - R).max() < TOL
    assert np.allclose(sp.quat_to_matrix([0, 0, np.sin(0.2), np.cos(0.2)]), sp.rotz(0.4))
    assert np.allclose(sp.quat_to_matrix([0, 0, 0, 5.0]), np.eye(3))  # normalised
    with pytest.raises(ValueError, match="norm"):
        sp.quat_to_matrix([0, 0, 0, 0])
    with pytest.raises(ValueError, match="4 numbers"):
        sp.quat_to_matrix([0, 0, 1])


def test_transforms_inverse_and_pose_error():
    rng = np.random.default_rng(3)
    for R in Rotation.random(20, random_state=4).as_matrix():
        p = rng.normal(size=3)
        T = sp.transform(R, p)
        assert np.allclose(sp.inverse_transform(T) @ T, np.eye(4), atol=1e-14)
        assert np.allclose(sp.inverse_transform(T), np.linalg.inv(T), atol=1e-12)
        assert np.allclose(sp.pose_error(T, T), 0.0, atol=1e-14)
        d, theta = rng.normal(size=3), 0.7
        target = sp.transform(sp.rotz(theta) @ R, p + d)
        # Rotating the current frame by θ about base z reaches the target: error [d; θ·z].
        assert np.allclose(sp.pose_error(T, target), np.r_[d, 0, 0, theta], atol=1e-12)
    M = sp.matrix_to_se3(T)
    assert np.allclose(sp.se3_to_matrix(M), T)


def test_bad_shapes_raise_value_error():
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        sp.matrix_to_rpy(np.eye(4))
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        sp.inverse_transform(np.eye(3))
    with pytest.raises(ValueError, match="3 numbers"):
        sp.rpy_to_matrix([1.0, 2.0])
