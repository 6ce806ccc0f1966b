"""SerialChain (standard DH) against hand-derived transforms, closed forms and finite differences."""

from __future__ import annotations

from math import pi

import numpy as np
import pytest
from helpers import numeric_jacobian
from motionkit.robots import DHJoint, JointLimits, SerialChain, load_robot
from motionkit.robots.spatial import rotz

# PUMA 560 (Corke's standard DH table), multiplied out by hand from
# A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i) with right-angle joint values (see test names).
PUMA_HAND = [
    # q = 0: A1 A2 A3 give R = I, p = (a2 + a3, -d3, 0); A4 adds d4 along z; A5 A6 rotate back to I.
    ((0, 0, 0, 0, 0, 0), [[1, 0, 0, 0.4521], [0, 1, 0, -0.15005], [0, 0, 1, 0.4318]]),
    # Corke's "ready" pose qr: upper arm vertical, forearm vertical: p = (a3, -d3, a2 + d4).
    ((0, pi / 2, -pi / 2, 0, 0, 0), [[1, 0, 0, 0.0203], [0, 1, 0, -0.15005], [0, 0, 1, 0.8636]]),
    # Wrist only: R4 R5 R6 = [[-1,0,0],[0,0,-1],[0,-1,0]], position as at q = 0.
    ((0, 0, 0, pi / 2, pi / 2, pi / 2), [[-1, 0, 0, 0.4521], [0, 0, -1, -0.15005], [0, -1, 0, 0.4318]]),
    # qr with the waist turned by π/2: Rz(π/2) · T(qr), (x, y, z) -> (-y, x, z).
    ((pi / 2, pi / 2, -pi / 2, 0, 0, 0), [[0, -1, 0, 0.15005], [1, 0, 0, 0.0203], [0, 0, 1, 0.8636]]),
]


@pytest.fixture(scope="module")
def puma():
    return load_robot("puma560")


@pytest.mark.parametrize(("q", "expected"), PUMA_HAND)
def test_puma_fk_equals_hand_derived(puma, q, expected):
    T = puma.fk(np.array(q, dtype=float))
    assert np.abs(T[:3, :] - np.array(expected)).max() < 1e-12
    assert np.array_equal(T[3], [0, 0, 0, 1])


def test_planar3r_closed_form():
    l1, l2, l3 = 1.0, 0.8, 0.5
    arm = load_robot("planar3r", l1=l1, l2=l2, l3=l3)
    rng = np.random.default_rng(0)
    for q1, q2, q3 in rng.uniform(-pi, pi, (50, 3)):
        T = arm.fk([q1, q2, q3])
        x = l1 * np.cos(q1) + l2 * np.cos(q1 + q2) + l3 * np.cos(q1 + q2 + q3)
        y = l1 * np.sin(q1) + l2 * np.sin(q1 + q2) + l3 * np.sin(q1 + q2 + q3)
        phi = q1 + q2 + q3
        assert np.allclose(T[:3, 3], [x, y, 0.0], atol=1e-12)
        assert np.allclose(T[:3, :3], rotz(phi), atol=1e-12)


def test_planar2r_closed_form_and_params():
    arm = load_robot("planar2r", l1=1.0, l2=0.8)
    q = np.array([0.3, -1.1])
    x = np.cos(0.3) + 0.8 * np.cos(0.3 - 1.1)
    y = np.sin(0.3) + 0.8 * np.sin(0.3 - 1.1)
    assert np.allclose(arm.fk(q)[:2, 3], [x, y], atol=1e-12)
    assert arm.planar


def _rp_chain() -> SerialChain:
    """A revolute joint then a prismatic one along the rotated x axis (α = π/2 twists z2 onto -y1)."""
    joints = (
        DHJoint(a=0.0, alpha=pi / 2, d=0.3),
        DHJoint(a=0.0, alpha=0.0, theta=pi / 2, offset=0.1, prismatic=True),
    )
    return SerialChain("rp", joints, JointLimits.make([-pi, 0.0], [pi, 1.0]), home=np.zeros(2))


def test_prismatic_chain_hand_derived():
    arm = _rp_chain()
    q1, q2 = 0.4, 0.25
    # Frame 1: Rz(q1) Tz(0.3) Rx(π/2): z1 = (sin q1, -cos q1, 0). Joint 2 slides by q2 + 0.1 along z1.
    z1 = np.array([np.sin(q1), -np.cos(q1), 0.0])
    p = np.array([0.0, 0.0, 0.3]) + (q2 + 0.1) * z1
    assert np.allclose(arm.fk([q1, q2])[:3, 3], p, atol=1e-12)


def _mounted_puma() -> SerialChain:
    """The PUMA on a raised, turned base with a 0.1 m tool offset (base and tool not identity)."""
    puma = load_robot("puma560")
    base = np.eye(4)
    base[:3, :3] = rotz(0.4)
    base[:3, 3] = [0.2, -0.1, 0.6]
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.02, 0.1]
    return SerialChain("puma_mounted", puma.joints, puma.limits, puma.home, base=base, tool=tool)


def _all_chains():
    return [load_robot("planar2r"), load_robot("planar3r", l1=0.7, l2=0.4, l3=0.2), load_robot("puma560"),
            _rp_chain(), _mounted_puma()]


@pytest.mark.parametrize("arm", _all_chains(), ids=lambda a: a.name)
def test_batch_equals_loop(arm):
    Q = arm.limits.sample(np.random.default_rng(5), 40)
    F = arm.fk_batch(Q)
    L = arm.link_poses_batch(Q)
    assert L.shape == (40, arm.dof + 1, 4, 4)
    for k, q in enumerate(Q):
        assert np.abs(F[k] - arm.fk(q)).max() < 1e-13
        assert np.abs(L[k] - arm.link_poses(q)).max() < 1e-13
        assert np.abs(L[k, -1] @ arm.tool - F[k]).max() < 1e-13


@pytest.mark.parametrize("arm", _all_chains(), ids=lambda a: a.name)
def test_jacobian_equals_central_differences(arm):
    for q in arm.limits.sample(np.random.default_rng(9), 10):
        assert np.abs(arm.jacobian(q) - numeric_jacobian(arm, q)).max() < 1e-6


@pytest.mark.parametrize("arm", _all_chains(), ids=lambda a: a.name)
def test_casadi_fk_equals_numpy(arm):
    f = arm.casadi_fk
    Q = arm.limits.sample(np.random.default_rng(2), 100)
    worst = max(np.abs(np.array(f(q)) - arm.fk(q)).max() for q in Q)
    assert worst < 1e-12


def test_base_and_tool_transforms_apply():
    arm = load_robot("planar2r")
    base = np.eye(4)
    base[:3, 3] = [0.5, -0.2, 1.0]
    tool = np.eye(4)
    tool[0, 3] = 0.1
    moved = SerialChain("moved", arm.joints, arm.limits, arm.home, base=base, tool=tool)
    q = np.array([0.2, 0.5])
    assert np.allclose(moved.fk(q), base @ arm.fk(q) @ tool)
    assert np.allclose(moved.fk_batch(q[None])[0], base @ arm.fk(q) @ tool)


def test_dh_capsules_join_the_frame_origins():
    """Each link's capsule chain starts at the origin of frame i-1 and ends at the origin of frame i."""
    puma = load_robot("puma560")
    q = puma.limits.sample(np.random.default_rng(1), 1)[0]
    frames = puma.link_poses(q)
    for i in range(1, puma.dof + 1):
        caps = [g for g in puma.geometries if g.link == i and g.name.endswith(("_d", "_a"))]
        if not caps:
            continue
        ends = []
        for g in caps:
            W = frames[i] @ g.offset
            half = 0.5 * g.shape.length * W[:3, 2]
            ends += [W[:3, 3] - half, W[:3, 3] + half]
        starts = [frames[i - 1][:3, 3], frames[i][:3, 3]]
        for s in starts:
            assert min(np.linalg.norm(e - s) for e in ends) < 1e-12


def test_bad_configuration_shape_raises():
    puma = load_robot("puma560")
    with pytest.raises(ValueError, match="6 joints"):
        puma.fk(np.zeros(5))
    with pytest.raises(ValueError, match=r"\(N, 6\)"):
        puma.fk_batch(np.zeros((3, 5)))
