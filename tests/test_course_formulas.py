"""Course formulas of issue 17 against independent truths.

Truths: Yoshikawa's manipulability in closed form (2R: l1 l2 |sin θ2|; planar 3R in (x, y, φ): the
determinant l1 l2 sin θ2, independent of l3) and as the product of numpy's singular values of a
finite-difference task Jacobian; the singular configurations reasoned from the arms' geometry; the
elbow cosine of the folded and stretched poses; Siegwart & Nourbakhsh (2nd ed.) §3.3.2 / Fig. 3.14 for
the degrees of mobility and steerability; the hand construction of the ICR of a bicycle and of a
four-wheel-steered base; a 10⁵-sample Monte Carlo for the error propagation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from motionkit.planners.ik import manipulability, solve_ik_analytic, task_jacobian
from motionkit.robots import mobile as M
from motionkit.robots import uncertainty as U
from motionkit.robots.catalog import load_robot
from scipy.spatial.transform import Rotation


def _fd_task_jacobian(robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of the end-effector pose: position rows, and the rotation's
    angular velocity from log(R(q + h eᵢ) R(q − h eᵢ)ᵀ) / 2h (base axes); planar rows picked as the
    task says (x, y, then φ for three joints or more)."""
    cols = []
    for i in range(robot.dof):
        e = np.zeros(robot.dof)
        e[i] = h
        Tp, Tm = robot.fk(q + e), robot.fk(q - e)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dw = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * h)
        cols.append(np.concatenate([dp, dw]))
    J = np.array(cols).T
    if getattr(robot, "planar", False):
        return J[[0, 1]] if robot.dof < 3 else J[[0, 1, 5]]
    return J


# -- manipulability --------------------------------------------------------------------------
def test_planar2r_manipulability_is_l1_l2_abs_sin_theta2():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    rng = np.random.default_rng(17)
    Q = rng.uniform(-math.pi, math.pi, size=(100, 2))
    got = np.array([manipulability(robot, q) for q in Q])
    np.testing.assert_allclose(got, 1.0 * 0.8 * np.abs(np.sin(Q[:, 1])), rtol=1e-10, atol=1e-14)
    for t2 in (0.0, math.pi):
        assert manipulability(robot, np.array([0.7, t2])) == pytest.approx(0.0, abs=1e-12)


def test_planar3r_manipulability_is_the_task_determinant():
    robot = load_robot("planar3r", l1=1.0, l2=0.8, l3=0.5)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-math.pi, math.pi, size=(30, 3)):
        assert manipulability(robot, q) == pytest.approx(0.8 * abs(math.sin(q[1])), rel=1e-9, abs=1e-14)
        assert task_jacobian(robot, q).shape == (3, 3)
    for t2 in (0.0, math.pi):  # stretched and folded: x, y, φ lose a direction
        assert manipulability(robot, np.array([0.4, t2, -1.1])) == pytest.approx(0.0, abs=1e-12)


SINGULAR = {
    # wrist: q5 = 0 aligns axes 4 and 6; elbow stretched: q3 = −atan2(d4, a3)
    "puma560": [[0.4, 0.3, 0.2, 0.2, 0.0, 0.1], [0.4, 0.3, -math.atan2(0.4318, 0.0203), 0.2, 0.8, 0.1]],
    # wrist: q5 = 0 makes axes 4 and 6 parallel; elbow stretched: q3 = 0
    "ur5": [[0.4, -1.0, 1.2, -0.7, 0.0, 0.5], [0.4, -1.0, 0.0, -0.7, 0.6, 0.5]],
    # q2 = q4 = q6 = 0: axes 1, 3, 5 and 7 on one vertical line (four axes for the ≤ 3 DOF they give)
    "panda": [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.2, 0.0, 0.4, 0.0, 0.1]],
}


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_spatial_manipulability_vanishes_at_singularities_and_is_the_sv_product(name):
    robot = load_robot(name)
    for q in SINGULAR[name]:
        assert manipulability(robot, np.array(q)) < 1e-9
    rng = np.random.default_rng(5)
    lo, hi = robot.limits.lower, robot.limits.upper
    for q in rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3), size=(5, robot.dof)):
        J_fd = _fd_task_jacobian(robot, q)
        np.testing.assert_allclose(task_jacobian(robot, q), J_fd, atol=1e-6)  # the Jacobian itself
        sv = np.linalg.svd(J_fd, compute_uv=False)
        assert manipulability(robot, q) == pytest.approx(float(np.prod(sv)), rel=1e-5)
        assert manipulability(robot, q) > 1e-4  # generic configurations are not singular


@pytest.mark.parametrize("name", ["planar2r", "planar3r"])
def test_planar_manipulability_matches_fd_sv_product(name):
    robot = load_robot(name)
    for q in np.random.default_rng(1).uniform(-3, 3, size=(10, robot.dof)):
        sv = np.linalg.svd(_fd_task_jacobian(robot, q), compute_uv=False)
        assert manipulability(robot, q) == pytest.approx(float(np.prod(sv)), rel=1e-6, abs=1e-12)


# -- folded vs stretched labels ----------------------------------------------------------------
def _planar_pose(robot, q) -> np.ndarray:
    return robot.fk(np.asarray(q, float))


def test_planar3r_folded_and_stretched_labels():
    robot = load_robot("planar3r", l1=1.0, l2=0.6, l3=0.4)
    folded = solve_ik_analytic(robot, _planar_pose(robot, [0.3, math.pi, 0.5]), within_limits=False)
    assert len(folded) == 1 and folded.singular[0] == ["folded"]
    assert abs(abs(folded.configurations[0, 1]) - math.pi) < 1e-9  # cos q2 = −1
    assert any(n.startswith("folded") for n in folded.notes)
    stretched = solve_ik_analytic(robot, _planar_pose(robot, [0.3, 0.0, 0.5]), within_limits=False)
    assert len(stretched) == 1 and stretched.singular[0] == ["fully stretched"]
    assert abs(stretched.configurations[0, 1]) < 1e-9  # cos q2 = +1
    assert any(n.startswith("fully stretched") for n in stretched.notes)


def test_planar2r_folded_label():
    robot = load_robot("planar2r", l1=1.0, l2=0.6)
    sols = solve_ik_analytic(robot, _planar_pose(robot, [0.8, math.pi]), within_limits=False)
    assert sols.singular[0] == ["folded"]


def test_puma_folded_elbow_label():
    robot = load_robot("puma560")
    a3, d4 = 0.0203, 0.4318
    # k = cos(q3 + atan2(d4, a3)) = −1: the forearm folded back along the upper arm.
    q = np.array([0.4, 0.3, math.pi - math.atan2(d4, a3), 0.2, 0.8, 0.1])
    sols = solve_ik_analytic(robot, robot.fk(q), within_limits=False)
    assert len(sols) and all("folded" in s and "fully stretched" not in s for s in sols.singular)


# -- Siegwart's degrees --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "factory, expected",
    [
        # Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, 2nd ed., §3.3.2, Fig. 3.14:
        # the five basic types of three-wheel configurations, (δm, δs) = (3,0), (2,0), (2,1), (1,1), (1,2).
        (M.omni_three_swedish, (3, 0, 3)),  # omnidirectional
        (M.differential_drive, (2, 0, 2)),  # differential
        (M.omni_steer, (2, 1, 3)),  # omni-steer
        (M.tricycle, (1, 1, 2)),  # tricycle
        (M.two_steer, (1, 2, 3)),  # two-steer
        # Four independently steered wheels: all zero-motion lines through one ICR leave one DOF
        # (δm = 1); two steering angles fix the ICR, the others follow (δs = 2), so δM = 3 like two-steer.
        (M.four_wheel_steered, (1, 2, 3)),
    ],
)
def test_degrees_of_siegwart_table_and_four_wheel_steered(factory, expected):
    d = factory().degrees()
    assert (d.mobility, d.steerability, d.maneuverability) == expected


def test_four_wheel_steered_preset_by_name_and_coordinated_steering():
    base = M.load_base("four_wheel_steered")
    assert base.n_steered == 4 and base.name == "four_wheel_steered"
    # Coordinated angles for a twist make every sliding row vanish on it (the ICR is shared).
    xi = np.array([0.3, 0.1, 0.5])
    betas = base.coordinated_steering(xi)
    np.testing.assert_allclose(base.C1(betas) @ xi, 0.0, atol=1e-12)


# -- instantaneous centre of rotation ------------------------------------------------------------------
@pytest.mark.parametrize("delta", [0.3, -0.5, 1.2])
def test_icr_of_a_bicycle_is_on_the_rear_axle_at_L_over_tan_delta(delta):
    L = 0.4
    base = M.tricycle(wheelbase=L)
    icr = base.instantaneous_centre([math.pi / 2 + delta])  # front wheel steered by δ
    np.testing.assert_allclose(icr, [0.0, L / math.tan(delta)], atol=1e-12)


def test_icr_of_a_four_wheel_steered_base_by_hand_construction():
    a, b = 0.25, 0.2  # half length, half width
    base = M.four_wheel_steered(half_length=a, half_width=b)
    c = np.array([0.1, 1.5])  # chosen ICR
    # Hand construction: each wheel's axle must point at c, so its plane is ⟂ to (c − p):
    # α + β = atan2(c − p) (the axle direction (cos(α+β), sin(α+β))).
    betas = []
    for w in base.wheels:
        p = w.l * np.array([math.cos(w.alpha), math.sin(w.alpha)])
        betas.append(math.atan2(c[1] - p[1], c[0] - p[0]) - w.alpha)
    np.testing.assert_allclose(base.instantaneous_centre(betas), c, atol=1e-12)
    # Straight ahead: all lines parallel, the ICR is at infinity.
    assert base.instantaneous_centre() is None
    # One wheel turned off the common point: the lines no longer meet in one point.
    betas[0] += 0.2
    assert base.instantaneous_centre(betas) is None


def test_icr_of_a_differential_drive_is_not_one_point():
    assert M.differential_drive().instantaneous_centre() is None  # both axles on one line


# -- error propagation -----------------------------------------------------------------------------
def test_polar_to_cartesian_propagation_matches_monte_carlo():
    z = np.array([4.0, 0.6])  # r m, θ rad
    cov = np.array([[0.02**2, 0.0], [0.0, 0.03**2]])
    out = U.propagate(U.polar_to_cartesian, z, cov)  # Jacobian by casadi
    rng = np.random.default_rng(11)
    samples = U.polar_to_cartesian(rng.multivariate_normal(z, cov, size=100_000))
    mc = np.cov(samples.T)
    np.testing.assert_allclose(np.diag(out.cov), np.diag(mc), rtol=0.05)
    assert np.linalg.norm(out.cov - mc) <= 0.05 * np.linalg.norm(mc)
    # The casadi Jacobian equals the textbook one, [[cos θ, −r sin θ], [sin θ, r cos θ]].
    r, t = z
    np.testing.assert_allclose(out.jacobian, [[math.cos(t), -r * math.sin(t)], [math.sin(t), r * math.cos(t)]],
                               atol=1e-14)
    np.testing.assert_allclose(out.mean, [r * math.cos(t), r * math.sin(t)], atol=1e-14)


def test_supplied_jacobian_gives_the_same_covariance_and_bad_input_is_refused():
    z = np.array([2.0, -1.0])
    cov = np.diag([1e-3, 4e-4])
    J = np.array([[math.cos(z[1]), -z[0] * math.sin(z[1])], [math.sin(z[1]), z[0] * math.cos(z[1])]])
    a = U.propagate(U.polar_to_cartesian, z, cov)
    b = U.propagate(U.polar_to_cartesian, z, cov, jacobian=J)
    np.testing.assert_allclose(a.cov, b.cov, rtol=1e-12)
    with pytest.raises(U.PropagationInputError, match="symmetric"):
        U.propagate_covariance(J, np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(U.PropagationInputError, match="positive semi-definite"):
        U.propagate_covariance(J, np.diag([1.0, -1.0]))
    with pytest.raises(U.PropagationInputError, match=r"\(2, 3\)"):
        U.propagate(U.polar_to_cartesian, z, cov, jacobian=np.ones((2, 3)))


def test_odometry_step_covariance_is_the_general_law_with_a_casadi_jacobian():
    # One odometry increment through the general law, Jacobian by casadi on the same update formula.
    import casadi as ca

    axle, kr, kl = 0.4, 2e-4, 3e-4
    pose, dsr, dsl = np.array([0.3, -0.2, 0.7]), 0.05, 0.03
    cov = np.diag([1e-4, 2e-4, 5e-5])

    def step(x):
        ds, dth = (x[3] + x[4]) / 2, (x[3] - x[4]) / axle
        return ca.vertcat(x[0] + ds * ca.cos(x[2] + dth / 2), x[1] + ds * ca.sin(x[2] + dth / 2), x[2] + dth)

    cx = np.zeros((5, 5))
    cx[:3, :3] = cov
    cx[3, 3], cx[4, 4] = kr * dsr, kl * dsl
    ref = U.propagate(step, np.r_[pose, dsr, dsl], cx)
    np.testing.assert_allclose(M.odometry_covariance_step(pose, cov, dsr, dsl, axle, kr, kl), ref.cov, rtol=1e-12)
    np.testing.assert_allclose(M.odometry_step(pose, dsr, dsl, axle), ref.mean, atol=1e-15)


# -- open-loop turn–move–turn vs the ρ/α/β feedback law -----------------------------------------------
def _arc(pose: np.ndarray, dsr: float, dsl: float, axle: float) -> np.ndarray:
    """Exact end pose of constant wheel travel (a circular arc or a line), from the arc's geometry."""
    ds, dth = (dsr + dsl) / 2, (dsr - dsl) / axle
    chord = ds if abs(dth) < 1e-15 else 2 * (ds / dth) * math.sin(dth / 2)
    mid = pose[2] + dth / 2
    return np.array([pose[0] + chord * math.cos(mid), pose[1] + chord * math.sin(mid), pose[2] + dth])


def test_turn_move_turn_reaches_the_goal_open_loop_and_misses_under_wheel_loss():
    from motionkit.planners.mobile.control import (
        PoseController,
        TurnMoveTurn,
        WheelDisturbance,
        simulate_pose_control,
        simulate_turn_move_turn,
    )

    base = M.differential_drive()  # half axle 0.2 m
    axle = 0.4
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, math.pi / 2])
    clean = simulate_turn_move_turn(base, start, goal)
    assert clean.reached
    np.testing.assert_allclose(clean.true[-1], goal, atol=1e-9)
    # The disturbance: the right wheel travels 3 % less than commanded (its encoder sees it).
    slip = WheelDisturbance(right=0.97)
    off = simulate_turn_move_turn(base, start, goal, disturbance=slip)
    # Truth: each phase is constant wheel travel, so the pose follows three exact arcs.
    plan = TurnMoveTurn.plan(start, goal)
    p = start.copy()
    for dsr, dsl in ((0.2 * plan.turn1, -0.2 * plan.turn1), (plan.distance, plan.distance),
                     (0.2 * plan.turn2, -0.2 * plan.turn2)):
        p = _arc(p, 0.97 * dsr, dsl, axle)
    np.testing.assert_allclose(off.true[-1], p, atol=1e-4)
    miss = float(np.hypot(*(off.true[-1][:2] - goal[:2])))
    assert not off.reached and miss > 0.15  # measured: 0.206 m and −0.19 rad
    # The polar feedback law on the (correct) odometry still converges under the same disturbance.
    fb = simulate_pose_control(base, start, goal, PoseController(), disturbance=slip)
    assert fb.reached
    assert float(np.hypot(*(fb.true[-1][:2] - goal[:2]))) < 0.01
    assert abs(fb.true[-1][2] - goal[2]) < 0.02
