"""Wheel constraints, degrees of mobility/steerability, forward and inverse kinematics of mobile bases.

Truths: Siegwart & Nourbakhsh Fig. 3.14 (δm/δs/δM of the five basic configurations), degrees of
hand-built wheel lists reasoned from the instantaneous centre of rotation, and the differential-drive
closed form ẋ = r(φ̇r + φ̇l)/2, θ̇ = r(φ̇r − φ̇l)/(2l).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from motionkit.robots import mobile as M
from motionkit.robots import wheels as W


@pytest.mark.parametrize(
    "base, expected",
    [
        (M.omni_three_swedish(), (3, 0, 3)),   # omnidirectional
        (M.differential_drive(), (2, 0, 2)),   # differential
        (M.omni_steer(), (2, 1, 3)),           # omni-steer
        (M.tricycle(), (1, 1, 2)),             # tricycle
        (M.two_steer(), (1, 2, 3)),            # two-steer
        (M.mecanum(), (3, 0, 3)),
        (M.car(), (1, 1, 2)),
        (M.four_wheel_steered(), (1, 2, 3)),
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_degrees_of_siegwart_configurations(base, expected):
    d = base.degrees()
    assert (d.mobility, d.steerability, d.maneuverability) == expected
    assert d.holonomic == (expected[0] == 3)


def test_degrees_of_hand_built_wheel_lists():
    # Two fixed wheels whose axles cross at one point: the ICR is pinned there, so the base can only
    # spin about it (one DOF).
    crossed = M.MobileBase("crossed", (W.fixed_wheel(0.0, 0.3, math.pi / 2), W.fixed_wheel(math.pi / 2, 0.3, 0.0)),
                           np.eye(3)[:, :2] - 0.3)
    d = crossed.degrees()
    assert (d.mobility, d.steerability) == (1, 0)
    # Three fixed wheels whose axles do not share a point: no motion at all.
    locked = M.MobileBase("locked", (W.fixed_wheel(0.0, 0.3, math.pi / 2), W.fixed_wheel(math.pi / 2, 0.3, 0.0),
                                     W.fixed_wheel(math.pi, 0.3, 0.3)), np.eye(3)[:, :2] - 0.3)
    assert locked.degrees().mobility == 0
    # Only castors and spherical wheels: no constraint at all.
    free = M.MobileBase("castors", (W.castor_wheel(0.0, 0.2, 0.03), W.spherical_wheel(math.pi, 0.2)),
                        np.eye(3)[:, :2] - 0.3)
    assert free.degrees().mobility == 3
    # Swedish wheel with gamma = 90°: rollers spin about the main axle, so it slides like a fixed wheel.
    degenerate = M.MobileBase("swedish90", (W.swedish_wheel(0.0, 0.2, 0.0, math.pi / 2),), np.eye(3)[:, :2] - 0.3)
    assert degenerate.degrees().mobility == 2
    assert degenerate.driven_indices == ()
    # Three independently steered wheels, steered in coordination (all zero-motion lines through one ICR,
    # Siegwart §3.3.2): two angles place the ICR and the third follows, so δs = rank C1s = 2 and δm = 1,
    # like the two-steer type of Fig. 3.14 (uncoordinated angles would lock the base: rank 3).
    three = M.MobileBase("three_steer", tuple(W.steered_wheel(a, 0.3) for a in (0.0, 2.1, 4.2)), np.eye(3)[:, :2] - 1)
    d = three.degrees()
    assert (d.mobility, d.steerability) == (1, 2)


@pytest.mark.parametrize("r, l", [(0.05, 0.2), (0.1, 0.35)])
def test_differential_drive_forward_kinematics_closed_form(r, l):
    base = M.differential_drive(wheel_radius=r, half_axle=l)
    rng = np.random.default_rng(0)
    for _ in range(20):
        wr, wl, th = rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)
        v = r * (wr + wl) / 2
        expected = np.array([v * math.cos(th), v * math.sin(th), r * (wr - wl) / (2 * l)])
        np.testing.assert_allclose(base.forward_kinematics([wr, wl], theta=th), expected, atol=1e-12)


@pytest.mark.parametrize("factory", [M.mecanum, M.omni_three_swedish, M.differential_drive, M.tricycle])
def test_inverse_then_forward_kinematics_round_trip(factory):
    base = factory()
    rng = np.random.default_rng(1)
    dm = base.degrees().mobility
    for _ in range(10):
        th = rng.uniform(-math.pi, math.pi)
        xi_r = rng.normal(size=3)
        if dm < 3:
            # project onto the null space of C1: an admissible robot-frame twist
            c1 = base.C1()
            _, s, vt = np.linalg.svd(c1)
            null = vt[np.sum(s > 1e-9):]
            xi_r = null.T @ rng.normal(size=len(null))
        twist = M.rotation_world_to_robot(th).T @ xi_r
        speeds = base.inverse_kinematics(twist, theta=th)
        np.testing.assert_allclose(base.forward_kinematics(speeds, theta=th), twist, atol=1e-10)


def test_tricycle_turns_about_the_icr_its_steering_sets():
    # steer the front wheel by δ: the ICR lies on the rear axle at R = L / tan δ, so θ̇ = v / R
    L, delta = 0.4, 0.3
    base = M.tricycle(wheelbase=L)
    beta = np.array([math.pi / 2 + delta])
    v = 0.5
    twist = np.array([v, 0.0, v * math.tan(delta) / L])
    speeds = base.inverse_kinematics(twist, steering=beta)
    np.testing.assert_allclose(base.forward_kinematics(speeds, steering=beta), twist, atol=1e-12)
    with pytest.raises(M.KinematicConstraintError):
        base.inverse_kinematics([v, 0.0, 0.0], steering=beta)  # straight ahead is not possible when steered


def test_mecanum_wheel_speeds_match_the_textbook_formula():
    # Lynch & Park eq. 13.10 for a mecanum base with rollers at ±45°: u = 1/r [[1, -1, -(a+b)], ...] v_b
    r, a, b = 0.05, 0.2, 0.15
    base = M.mecanum(wheel_radius=r, half_length=a, half_width=b)
    vx, vy, w = 0.3, -0.2, 0.4
    speeds = base.inverse_kinematics([vx, vy, w])
    # With the wheel planes along x, each Swedish wheel at 45° drives vx ± vy ± (a+b) w.
    expected = sorted(np.abs(np.array([vx - vy - (a + b) * w, vx + vy + (a + b) * w, vx + vy - (a + b) * w,
                                       vx - vy + (a + b) * w]) / r))
    np.testing.assert_allclose(sorted(np.abs(speeds)), expected, rtol=1e-9)


def test_inverse_kinematics_refuses_sideways_twist_of_a_differential_drive():
    base = M.differential_drive()
    with pytest.raises(M.KinematicConstraintError, match="sliding constraints"):
        base.inverse_kinematics([0.0, 0.5, 0.0], theta=0.0)
    # the same world twist is admissible when the robot faces along it
    speeds = base.inverse_kinematics([0.0, 0.5, 0.0], theta=math.pi / 2)
    assert speeds[0] == pytest.approx(speeds[1]) and speeds[0] == pytest.approx(0.5 / 0.05)


def test_forward_kinematics_refuses_inconsistent_mecanum_speeds():
    base = M.mecanum()
    with pytest.raises(M.KinematicConstraintError, match="inconsistent"):
        base.forward_kinematics([1.0, 0.0, 0.0, 0.0])


def test_bad_wheels_and_presets_raise():
    with pytest.raises(ValueError, match="radius"):
        W.fixed_wheel(0.0, 0.2, 0.0, r=0.0)
    with pytest.raises(ValueError, match="offset"):
        W.Wheel(W.WheelType.CASTOR, 0.0, 0.2)
    with pytest.raises(KeyError, match="differential_drive"):
        M.load_base("hovercraft")
    with pytest.raises(ValueError, match="steering needs 1"):
        M.tricycle().C1([0.1, 0.2])
