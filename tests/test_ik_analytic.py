"""Closed-form IK: round trips against the models' own FK, exact solution counts, singular and
unreachable poses from a fixed list, 2π copies inside the limits, batch = single."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from motionkit.planners.ik import (
    IKInputError,
    NoClosedFormError,
    planar2r_geometric,
    solve_ik_analytic,
    solve_ik_analytic_batch,
    solve_ik_analytic_many,
    wrap_to_pi,
)
from motionkit.planners.ik.pose import pose_errors
from motionkit.robots import DHJoint, JointLimits, SerialChain
from motionkit.robots.catalog import load_robot
from motionkit.robots.spatial import rpy_to_matrix

N_ROUND_TRIP = 10_000
TOL = 1e-9
CONTAINS_TOL = 1e-6  # rad, see test_round_trip_contains_original_and_reproduces_pose


def _pose(p, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rpy)
    T[:3, 3] = p
    return T


def _pin_fk(robot, Q: np.ndarray) -> np.ndarray:
    """End-effector poses straight from pinocchio (the URDF model's own FK), (N, 4, 4)."""
    model, data, fid = robot.pin_model, robot.pin_model.createData(), robot.ee_frame_id
    out = np.empty((Q.shape[0], 4, 4))
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].homogeneous
    return out


@pytest.mark.parametrize("name", ["planar2r", "planar3r", "puma560", "ur5"])
def test_round_trip_contains_original_and_reproduces_pose(name):
    robot = load_robot(name)
    rng = np.random.default_rng(42)
    Q = robot.limits.sample(rng, N_ROUND_TRIP)
    T = robot.fk_batch(Q)
    out = solve_ik_analytic_batch(robot, T)
    N, S, n = out.q.shape
    assert out.valid.any(axis=1).all()
    # The set contains the original (each canonical branch is a 2π-wrapped representative). The
    # joint tolerance is CONTAINS_TOL: near a singularity a pose error of 1e-11 (the UR5 URDF's
    # 11-digit π/2) moves the solution by up to ~5e-7 rad while the pose still matches to 1e-11.
    contains = (np.abs(wrap_to_pi(out.q - Q[:, None])).max(axis=2) < CONTAINS_TOL).any(axis=1)
    assert contains.all(), f"{(~contains).sum()} originals missing"
    # Every returned solution reproduces the pose to 1e-9 m / rad.
    Qs = np.where(out.valid[..., None], out.q, 0.0).reshape(-1, n)
    Ts = robot.fk_batch(Qs).reshape(N, S, 4, 4)
    dp, dr = pose_errors(Ts, T[:, None])
    if name == "planar2r":
        dr = np.zeros_like(dr)  # a 2R arm sets position only; the heading follows the branch
    assert np.where(out.valid, dp, 0).max() < TOL
    assert np.where(out.valid, dr, 0).max() < TOL


def test_ur5_round_trip_through_pinocchio_fk():
    robot = load_robot("ur5")
    rng = np.random.default_rng(7)
    Q = robot.limits.sample(rng, 300)
    T = _pin_fk(robot, Q)
    out = solve_ik_analytic_batch(robot, T)
    N, S, n = out.q.shape
    assert out.valid.all(axis=1).sum() > 200  # most random poses have all 8 branches
    Ts = _pin_fk(robot, np.where(out.valid[..., None], out.q, 0.0).reshape(-1, n)).reshape(N, S, 4, 4)
    dp, dr = pose_errors(Ts, T[:, None])
    assert np.where(out.valid, np.maximum(dp, dr), 0).max() < TOL


@pytest.mark.parametrize("name", ["puma560", "ur5", "planar3r"])
def test_single_pose_set_contains_exact_original_with_copies(name):
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    Q = robot.limits.sample(rng, 40)
    for q in Q:
        sols = solve_ik_analytic(robot, robot.fk(q))
        assert sols.solved
        assert robot.limits.within(sols.configurations).all()
        assert np.abs(sols.configurations - q).max(axis=1).min() < CONTAINS_TOL


def test_generic_puma_pose_has_exactly_eight_distinct_solutions():
    robot = load_robot("puma560")
    q = np.array([0.3, 0.5, -0.8, 0.4, 0.7, -0.2])
    sols = solve_ik_analytic(robot, robot.fk(q), within_limits=False)
    assert len(sols) == 8
    Q = sols.configurations
    dist = np.abs(wrap_to_pi(Q[:, None] - Q[None])).max(axis=2)
    assert (dist[~np.eye(8, dtype=bool)] > 1e-3).all()
    assert len(set(sols.branches)) == 8
    dp, dr = pose_errors(robot.fk_batch(Q), robot.fk(q))
    assert max(dp.max(), dr.max()) < TOL


def test_ur5_every_2pi_copy_inside_limits_is_returned():
    robot = load_robot("ur5")
    q = np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2])
    canonical = solve_ik_analytic(robot, robot.fk(q), within_limits=False).configurations
    sols = solve_ik_analytic(robot, robot.fk(q)).configurations
    lo, hi = robot.limits.lower, robot.limits.upper
    expected = 0
    for c in canonical:
        per_joint = [sum(1 for k in range(-2, 3) if lo[j] - 1e-9 <= c[j] + 2 * np.pi * k <= hi[j] + 1e-9)
                     for j in range(6)]
        expected += int(np.prod(per_joint))
    assert sols.shape[0] == expected
    # Joint 1 spans ±2π: a solution and its 2π shift both appear.
    shifted = q.copy()
    shifted[0] -= 2 * np.pi
    assert np.abs(sols - shifted).max(axis=1).min() < 1e-7
    assert len({tuple(np.round(s, 9)) for s in sols}) == sols.shape[0]


def test_planar2r_notes_geometric_form_matches_algebraic():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    rng = np.random.default_rng(0)
    r = rng.uniform(0.25, 1.75, 500)
    a = rng.uniform(-np.pi, np.pi, 500)
    x, y = r * np.cos(a), r * np.sin(a)
    T = np.broadcast_to(np.eye(4), (500, 4, 4)).copy()
    T[:, 0, 3], T[:, 1, 3] = x, y
    alg = solve_ik_analytic_batch(robot, T).q
    geo = planar2r_geometric(x, y, 1.0, 0.8)
    assert np.abs(wrap_to_pi(alg - geo)).max() < 1e-9
    # Branch 0 is elbow down (θ2 ≥ 0), as labelled.
    assert (geo[:, 0, 1] >= 0).all() and (geo[:, 1, 1] <= 0).all()


# ---- singular poses (fixed list) ---------------------------------------------------------------


def test_puma_wrist_aligned_fixes_q4_at_nominal_and_reproduces_pose():
    robot = load_robot("puma560")
    q = np.array([0.2, 0.6, -0.9, 0.5, 0.0, 0.3])
    T = robot.fk(q)
    nominal = np.array([0.0, 0.0, 0.0, 0.25, 0.0, 0.0])
    sols = solve_ik_analytic(robot, T, nominal=nominal, within_limits=False)
    assert sols.solved
    aligned = [i for i, s in enumerate(sols.singular) if "wrist aligned" in s]
    # Only the branch of the original shoulder and elbow has q5 = 0; its two wrist flips coincide.
    assert len(aligned) == 1 and len(sols) == 7
    assert any("q4 fixed at 0.25" in n for n in sols.notes)
    qa = sols.configurations[aligned[0]]
    assert qa[3] == pytest.approx(0.25)
    assert wrap_to_pi(qa[3] + qa[5]) == pytest.approx(0.8)  # what the pose fixes: 0.5 + 0.3
    dp, dr = pose_errors(robot.fk_batch(sols.configurations), T)
    assert max(dp.max(), dr.max()) < TOL


def test_puma_fully_stretched_elbow_branches_coincide():
    robot = load_robot("puma560")
    a3, d4 = 0.0203, 0.4318
    q = np.array([0.4, 0.3, -np.arctan2(d4, a3), 0.2, 0.8, 0.1])
    T = robot.fk(q)
    sols = solve_ik_analytic(robot, T, within_limits=False)
    assert all("fully stretched" in s for s in sols.singular)
    assert len(sols) == 4  # shoulder x wrist; the two elbow branches are one
    dp, dr = pose_errors(robot.fk_batch(sols.configurations), T)
    assert max(dp.max(), dr.max()) < TOL


def test_planar2r_target_at_base_fixes_q1():
    robot = load_robot("planar2r", l1=0.7, l2=0.7)
    sols = solve_ik_analytic(robot, _pose([0.0, 0.0, 0.0]), nominal=np.array([0.4, 0.0]))
    assert sols.solved
    assert all("shoulder over base" in s for s in sols.singular)
    assert np.allclose(sols.configurations[:, 0], 0.4)
    assert np.allclose(np.abs(sols.configurations[:, 1]), np.pi)


def test_planar2r_fully_stretched_single_solution():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    sols = solve_ik_analytic(robot, _pose([0.0, 1.8, 0.0]))
    assert len(sols) == 1
    assert sols.singular[0] == ["fully stretched"]
    assert np.allclose(sols.configurations[0], [np.pi / 2, 0.0])


def test_ur5_wrist_aligned_fixes_q6_at_nominal():
    robot = load_robot("ur5")
    q = np.array([0.4, -1.0, 1.2, -0.7, 0.0, 0.5])
    T = robot.fk(q)
    nominal = robot.home.copy()
    nominal[5] = -0.3
    sols = solve_ik_analytic(robot, T, nominal=nominal, within_limits=False)
    aligned = [i for i, s in enumerate(sols.singular) if "wrist aligned" in s]
    assert aligned
    assert np.allclose(sols.configurations[aligned, 5], -0.3)
    dp, dr = pose_errors(robot.fk_batch(sols.configurations), T)
    assert max(dp.max(), dr.max()) < TOL


# ---- unreachable poses (fixed list) -------------------------------------------------------------

UNREACHABLE = [
    ("puma560", _pose([1.5, 0.0, 0.2]), "out of reach"),
    ("puma560", _pose([0.05, 0.02, 0.3]), "out of reach"),  # wrist centre inside the d3 cylinder
    ("ur5", _pose([1.2, 0.3, 0.4]), "out of reach"),
    ("planar2r", _pose([2.5, 0.0, 0.0]), "out of reach"),
    ("planar3r", _pose([3.2, 0.0, 0.0]), "out of reach"),
    ("planar3r", _pose([1.0, 0.5, 0.0], (0.4, 0.0, 0.0)), "orientation not attainable"),
    ("planar3r", _pose([1.0, 0.5, 0.3]), "out of reach: target is not in the arm's plane"),
]


@pytest.mark.parametrize("name, T, reason", UNREACHABLE)
def test_unreachable_pose_is_infeasible_with_reason(name, T, reason):
    sols = solve_ik_analytic(load_robot(name), T)
    assert sols.status == "infeasible"
    assert sols.reason == reason
    assert len(sols) == 0


def test_pose_reachable_only_outside_limits_is_infeasible_and_lists_rejections():
    robot = load_robot("puma560")
    q = np.array([0.3, 0.5, -0.8, 0.4, 0.7, -0.2])
    tight = SerialChain(name="puma_tight", joints=robot.joints,
                        limits=JointLimits.make([-0.1] * 6, [0.1] * 6), home=np.zeros(6))
    sols = solve_ik_analytic(tight, robot.fk(q))
    assert sols.status == "infeasible" and sols.reason == "no solution within the joint limits"
    assert len(sols.rejected) == 8
    assert all("no 2π copy inside" in r["reason"] for r in sols.rejected)


# ---- structure, batch, errors -----------------------------------------------------------------


def test_batch_matches_single_pose_solutions():
    robot = load_robot("puma560")
    rng = np.random.default_rng(11)
    Q = robot.limits.sample(rng, 20)
    T = robot.fk_batch(Q)
    batch = solve_ik_analytic_batch(robot, T)
    many = solve_ik_analytic_many(robot, T, within_limits=False)
    for k in range(20):
        single = solve_ik_analytic(robot, T[k], within_limits=False).configurations
        assert np.array_equal(many[k].configurations, single)
        B = batch.q[k, batch.valid[k]]
        d = np.abs(wrap_to_pi(single[:, None] - B[None])).max(axis=2)
        assert (d.min(axis=1) < 1e-12).all()


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_scalar_one_pose_path_equals_vectorized_path(name):
    """One pose goes through the scalar solver, a stack through numpy: same branches and flags."""
    robot = load_robot(name)
    rng = np.random.default_rng(12)
    Q = robot.limits.sample(rng, 200)
    Q[:20, 4] = 0.0  # wrist aligned
    T = np.concatenate([robot.fk_batch(Q), [t for n, t, _ in UNREACHABLE if n == name]])
    batch = solve_ik_analytic_batch(robot, T)
    for k in range(T.shape[0]):
        one = solve_ik_analytic_batch(robot, T[k])
        assert np.array_equal(one.valid[0], batch.valid[k])
        assert np.array_equal(one.reason[0], batch.reason[k])
        v = batch.valid[k]
        assert np.array_equal(one.singular[0, v], batch.singular[k, v])
        assert np.abs(wrap_to_pi(one.q[0, v] - batch.q[k, v])).max(initial=0.0) < 1e-12


def test_puma_with_base_and_tool_transforms():
    robot = load_robot("puma560")
    base = _pose([0.1, -0.2, 0.6718], (0.0, 0.0, 0.3))
    tool = _pose([0.0, 0.0, 0.1])
    moved = SerialChain(name="puma_tool", joints=robot.joints, limits=robot.limits, home=robot.home,
                        base=base, tool=tool)
    rng = np.random.default_rng(5)
    Q = moved.limits.sample(rng, 500)
    T = moved.fk_batch(Q)
    out = solve_ik_analytic_batch(moved, T)
    assert (np.abs(wrap_to_pi(out.q - Q[:, None])).max(axis=2) < 1e-7).any(axis=1).all()


def test_arm_without_closed_form_raises_typed_error():
    with pytest.raises(NoClosedFormError, match="panda"):
        solve_ik_analytic(load_robot("panda"), np.eye(4))
    odd = SerialChain(name="odd", joints=(DHJoint(a=1.0, alpha=0.3), DHJoint(a=1.0)),
                      limits=JointLimits.make([-3, -3], [3, 3]), home=np.zeros(2))
    with pytest.raises(NoClosedFormError):
        solve_ik_analytic(odd, np.eye(4))


def test_bad_pose_raises_input_error():
    robot = load_robot("puma560")
    with pytest.raises(IKInputError, match="4x4"):
        solve_ik_analytic(robot, np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(IKInputError, match="rotation"):
        solve_ik_analytic(robot, bad)


def test_bad_pose_reflection_shear_and_last_row_are_rejected():
    robot = load_robot("puma560")
    cases = {"reflection": np.diag([1.0, 1.0, -1.0, 1.0]), "shear": np.eye(4), "last row": np.eye(4),
             "nan": np.eye(4)}
    cases["shear"][0, 1] = 1e-3
    cases["last row"][3, 0] = 0.5
    cases["nan"][0, 3] = np.nan
    match = {"reflection": "rotation", "shear": "rotation", "last row": "last row", "nan": "non-finite"}
    for name, T in cases.items():
        with pytest.raises(IKInputError, match=match[name]):
            solve_ik_analytic(robot, T)
    # A rotation off by rounding only (1e-9) is accepted and solved.
    T = robot.fk(np.array([0.3, -0.4, 0.5, 0.2, 0.7, -0.1]))
    T[:3, :3] *= 1.0 + 1e-9
    assert solve_ik_analytic(robot, T, within_limits=False).solved


def test_cheap_wraps_equal_modulo_wrap():
    from motionkit.planners.ik.closed_form_common import wrap1, wrap_near, wrap_near1

    a = np.concatenate([np.linspace(-3 * np.pi + 1e-9, 3 * np.pi, 2001), [np.pi, -np.pi, 3 * np.pi, 0.0]])
    ref = wrap_to_pi(a)
    assert np.abs(wrap_near(a) - ref).max() < 1e-12
    assert np.all((wrap_near(a) > -np.pi) & (wrap_near(a) <= np.pi))
    # The scalar one also handles angles beyond ±3π (falls back to the modulo).
    b = np.concatenate([a, [10.0, -10.0, 25.0, -7 * np.pi]])
    got = np.array([wrap_near1(float(x)) for x in b])
    assert np.abs(got - wrap_to_pi(b)).max() < 1e-12
    assert wrap_near1(-np.pi) == np.pi and wrap1(-np.pi) == np.pi
