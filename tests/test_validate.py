"""The final validator: robot-derived resolution, continuous checks, thin-wall fixtures, limits."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import random_steps, shape_points
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import (
    ValidationInputError,
    clearance_profile,
    densify_path,
    joint_step_for,
    motion_bound,
    validate_configurations,
    validate_path,
    validate_trajectory,
)
from motionkit.robots.catalog import load_robot
from motionkit.robots.dh import DHJoint, SerialChain
from motionkit.robots.geometry import Box, Mesh, Sphere, capsule_between
from motionkit.robots.limits import JointLimits
from motionkit.robots.spatial import rotz, transform


def geometry_points(robot, q) -> np.ndarray:
    """Mesh vertices, box corners and capsule/sphere centres of every geometry at q (world)."""
    L = robot.link_poses(q)
    out = []
    for g in robot.geometries:
        T = L[g.link] @ g.offset
        s = g.shape
        if isinstance(s, Mesh):
            P = s.vertices
        elif isinstance(s, Box):
            P = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.5 * np.array(s.size)
        elif isinstance(s, Sphere):
            P = np.zeros((1, 3))
        else:
            P = np.array([[0, 0, -0.5 * s.length], [0, 0, 0.5 * s.length]])
        out.append(P @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def naive_sampled_free(scene, q0, q1, step=0.1) -> bool:
    """What a planner's usual check does: sample the edge every ``step`` rad, check each sample."""
    n = max(1, int(np.ceil(np.abs(np.asarray(q1) - q0).max() / step - 1e-9)))
    Q = np.linspace(q0, q1, n + 1)
    return not scene.in_collision_batch(Q).any()


def wall_across(angle: float, r0: float, r1: float, thickness: float) -> Obstacle:
    """A radial wall in the arm's plane at ``angle``, from radius r0 to r1, ``thickness`` m thin."""
    mid = 0.5 * (r0 + r1)
    T = transform(rotz(angle), [mid * np.cos(angle), mid * np.sin(angle), 0.0])
    return Obstacle("wall", Box((r1 - r0, thickness, 0.5)), T)


# ---- the motion bound ------------------------------------------------------------------------------


def test_planar_motion_bound_is_the_closed_form_reach():
    robot = load_robot("planar2r")  # links 1 m, capsules of radius 0.05
    np.testing.assert_allclose(motion_bound(robot).weights, [2.05, 1.05], atol=1e-9)
    assert joint_step_for(robot, 0.005) == pytest.approx(0.005 / 3.1)


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_no_geometry_point_moves_more_than_the_bound(name):
    robot = load_robot(name)
    bound = motion_bound(robot)
    rng = np.random.default_rng(7)
    Q = robot.limits.sample(rng, 60)
    worst = 0.0
    for q, dq in random_steps(rng, Q):  # every other step a single joint's: where the bound is tightest
        moved = np.linalg.norm(geometry_points(robot, q + dq) - geometry_points(robot, q), axis=1).max()
        worst = max(worst, moved / bound.displacement(dq))
    # Chord ≤ arc ≤ bound; and the bound is not loose by more than a factor of 2 on single joints.
    assert 0.5 < worst <= 1.0 + 1e-9


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_each_geometry_and_each_pair_moves_within_its_own_bound(name):
    # The clearance search's Lipschitz constants: per geometry (against the world) and per self
    # pair (one geometry's points seen from the other's frame), measured by FK on random steps.
    robot = load_robot(name)
    bound = motion_bound(robot)
    gw, moves = bound.geometry_weights, bound.geometry_moves
    assert np.all(gw <= bound.weights[None] + 1e-12) and np.all((gw > 0) == moves)
    rng = np.random.default_rng(3)

    def points(q):
        L = robot.link_poses(q)
        out = []
        for g in robot.geometries:
            T = L[g.link] @ g.offset
            P = shape_points(g.shape)
            out.append((P @ T[:3, :3].T + T[:3, 3], T, L[g.link]))
        return out

    worst_world = worst_self = 0.0
    for q, dq in random_steps(rng, robot.limits.sample(rng, 30)):
        A, B = points(q), points(q + dq)
        for i in range(len(robot.geometries)):
            moved = np.linalg.norm(B[i][0] - A[i][0], axis=1).max()
            if gw[i] @ np.abs(dq) > 0:
                worst_world = max(worst_world, moved / (gw[i] @ np.abs(dq)))
            for j in range(len(robot.geometries)):
                if robot.geometries[i].link >= robot.geometries[j].link:
                    continue
                # Points of geometry j in the link frame of geometry i, before and after.
                La, Lb = A[i][2], B[i][2]
                pa = (A[j][0] - La[:3, 3]) @ La[:3, :3]
                pb = (B[j][0] - Lb[:3, 3]) @ Lb[:3, :3]
                only = moves[j] & ~moves[i]
                limit = (gw[j] * only) @ np.abs(dq)
                rel = np.linalg.norm(pb - pa, axis=1).max()
                assert rel <= limit + 1e-9
                if limit > 0:
                    worst_self = max(worst_self, rel / limit)
    assert 0.3 < worst_world <= 1.0 + 1e-9 and 0.3 < worst_self <= 1.0 + 1e-9


def test_densified_path_moves_no_point_more_than_eps():
    robot = load_robot("ur5")
    path = robot.limits.sample(np.random.default_rng(1), 3) * 0.3
    samples, seg, frac = densify_path(robot, path, 0.02)
    np.testing.assert_allclose(samples[0], path[0])
    np.testing.assert_allclose(samples[-1], path[-1])
    assert np.all(np.diff(seg) >= 0) and np.all((frac >= 0) & (frac <= 1))
    pts = np.array([geometry_points(robot, q) for q in samples])
    assert np.linalg.norm(np.diff(pts, axis=0), axis=2).max() <= 0.02 + 1e-12


# ---- thin-wall fixtures ---------------------------------------------------------------------------


@pytest.fixture
def arm2r():
    return load_robot("planar2r")


def test_one_millimetre_wall_between_samples_0p1_rad_apart(arm2r):
    scene = Scene([wall_across(0.35, 1.5, 2.2, 0.001)], arm2r)
    q0, q1 = np.array([0.3, 0.0]), np.array([0.4, 0.0])
    # The naive sampled check at 0.1 rad sees two free samples and calls the edge free.
    assert not scene.in_collision(q0) and not scene.in_collision(q1)
    assert naive_sampled_free(scene, q0, q1, 0.1)
    for kwargs in ({}, {"continuous": False, "clearance": False}, {"discrete": False}):
        v = validate_path(scene, [q0, q1], **kwargs)
        assert not v.valid and not v.collision_free and v.within_limits, kwargs
        c = v.details["collision"]
        assert c["segment"] == 0 and ("link2_a", "wall") in c["pairs"]
        # The wall is at 0.35 rad; a capsule of radius 0.05 reaches it ~0.033 rad before.
        assert 0.3 < c["configuration"][0] < 0.35
        assert (v.min_clearance_m is None) == (kwargs.get("clearance") is False)
        assert v.min_clearance_m is None or v.min_clearance_m < 0.0


def test_discrete_stage_reports_the_first_colliding_sample(arm2r):
    # Walls at several angles: the path's colliding stretches start anywhere relative to the
    # first pass's stride; the reported sample must be the first colliding one of all samples.
    rng = np.random.default_rng(3)
    for _ in range(20):
        walls = [wall_across(float(a), 1.5, 2.2, 0.01) for a in rng.uniform(0.2, 2.8, int(rng.integers(1, 4)))]
        scene = Scene([Obstacle(f"wall{i}", w.shape, w.pose) for i, w in enumerate(walls)], arm2r)
        path = np.array([[0.0, 0.0], [float(rng.uniform(1.0, 3.0)), 0.0]])
        samples, seg, frac = densify_path(arm2r, path, 0.005)
        hits = scene.in_collision_batch(samples)
        v = validate_path(scene, path, continuous=False, clearance=False)
        if not hits.any():
            assert v.valid
            continue
        k = int(np.flatnonzero(hits)[0])
        assert v.details["collision"]["configuration"] == samples[k].tolist()
        assert v.details["collision"]["fraction"] == float(frac[k])


def test_link_tip_sweeping_through_a_small_sphere(arm2r):
    tip = 2.0 + 0.03  # inside the end cap of link 2 (reaches 2.05)
    ball = Obstacle("ball", Sphere(0.002), transform(p=[tip * np.cos(0.35), tip * np.sin(0.35), 0.0]))
    scene = Scene([ball], arm2r)
    q0, q1 = np.array([0.3, 0.0]), np.array([0.4, 0.0])
    assert naive_sampled_free(scene, q0, q1, 0.1)
    for kwargs in ({}, {"continuous": False, "clearance": False}, {"discrete": False}):
        v = validate_path(scene, [q0, q1], **kwargs)
        assert not v.valid, kwargs
        assert ("link2_a", "ball") in v.details["collision"]["pairs"]


def test_self_collision_only_in_the_middle_of_a_segment():
    robot = load_robot("planar3r", lower=-2 * np.pi, upper=2 * np.pi)
    scene = Scene((), robot)
    # Link 2 folds back (q2 = 2); link 3 swings from pointing right-down to left-down, straight
    # through link 1 at q2 + q3 = -π/2.
    qa, qb = np.array([0.0, 2.0, -2.8]), np.array([0.0, 2.0, -4.3])
    assert not scene.in_collision(qa) and not scene.in_collision(qb)
    assert scene.in_collision([0.0, 2.0, -np.pi / 2 - 2.0])
    for kwargs in ({}, {"continuous": False, "clearance": False}, {"discrete": False}):
        v = validate_path(scene, [qa, qb], **kwargs)
        assert not v.valid, kwargs
        c = v.details["collision"]
        assert ("link1_a", "link3_a") in c["pairs"] and 0.0 < c["fraction"] < 1.0
    # The robot alone (no scene) is validated the same way.
    assert not validate_path(robot, [qa, qb]).valid


def test_continuous_check_catches_what_discrete_sampling_at_eps_misses():
    # A 1 mm thin link crossing a 1 mm wall: 2 mm of overlap in the motion direction, less
    # than the 5 mm that a point may move between two discrete samples.
    thin = SerialChain(
        name="thin2r",
        joints=(DHJoint(a=1.0), DHJoint(a=1.0)),
        limits=JointLimits.make([-np.pi, -np.pi], [np.pi, np.pi]),
        home=[0.0, 0.0],
        geometries=(
            capsule_between("l1", 1, [-1.0, 0, 0], [0, 0, 0], 0.0005),
            capsule_between("l2", 2, [-1.0, 0, 0], [0, 0, 0], 0.0005),
        ),
    )
    # Samples fall every 0.1/41 rad; the wall sits halfway between samples 20 and 21.
    scene = Scene([wall_across(0.35, 1.9, 2.2, 0.001)], thin)
    path = [[0.3, 0.0], [0.4, 0.0]]
    discrete = validate_path(scene, path, continuous=False, clearance=False)
    both = validate_path(scene, path)
    assert discrete.valid  # a real limitation of sampling, shown here on purpose
    assert not both.valid and both.details["collision"]["stage"] == "continuous"
    assert both.details["collision"]["pairs"] == [("l2", "wall")]


def test_panda_sweep_through_a_thin_wall_is_caught_by_each_check():
    panda = load_robot("panda")
    q0 = panda.home.copy()
    q1 = q0.copy()
    q1[0] += 0.8
    probe = Scene((), panda)
    g = probe.geometry_names.index("panda_hand_0")
    V = panda.geometries[g].shape.vertices
    centre = 0.5 * (V.min(axis=0) + V.max(axis=0))
    hand0, hand1 = (probe.geometry_poses(q)[g] @ np.append(centre, 1.0) for q in (q0, q1))
    hand0, hand1 = hand0[:3], hand1[:3]
    mid = 0.5 * (hand0 + hand1)
    # A 1 mm wall through the middle of the hand's sweep, normal to the chord of the motion.
    n = (hand1 - hand0) / np.linalg.norm(hand1 - hand0)
    R = np.column_stack([n, np.cross([0, 0, 1.0], n), [0, 0, 1.0]])
    scene = Scene([Obstacle("wall", Box((0.001, 0.06, 0.06)), transform(R, mid))], panda)
    assert not scene.in_collision(q0) and not scene.in_collision(q1)
    for kwargs in ({"continuous": False, "clearance": False}, {"discrete": False}):
        v = validate_path(scene, [q0, q1], **kwargs)
        assert not v.valid, kwargs
        assert all(b == "wall" for _, b in v.details["collision"]["pairs"])


# ---- valid paths, limits, trajectories ---------------------------------------------------------


def test_free_path_is_valid_and_clearance_matches_the_closed_form(arm2r):
    # A ball just beyond the tip's reach, passed between two waypoints far from it.
    c = 2.25 * np.array([np.cos(0.675), np.sin(0.675)])
    scene = Scene([Obstacle("ball", Sphere(0.1), transform(p=[c[0], c[1], 0.0]))], arm2r)
    path = np.column_stack([np.linspace(-0.3, 1.3, 3), np.zeros(3)])
    v = validate_path(scene, path)
    assert v.valid and v.collision_free and v.within_limits
    assert "discrete(eps=0.005 m)" in v.checked_at and "continuous" in v.checked_at
    d, pairs = clearance_profile(scene, path)

    def closed_form(q):
        # The straight arm is a capsule along (cos q, sin q) from 0 to 2 m, radius 0.05.
        u = np.column_stack([np.cos(q), np.sin(q)])
        return np.linalg.norm(c - np.clip(u @ c, 0.0, 2.0)[:, None] * u, axis=1) - 0.05 - 0.1

    np.testing.assert_allclose(d, closed_form(path[:, 0]), atol=2e-4)  # FCL capsule distance: GJK, ~1e-4 m
    assert all(p[1] == "ball" for p in pairs)
    # Along the motion (not only at the waypoints): the closed form on a dense grid.
    along = closed_form(np.linspace(-0.3, 1.3, 16001))
    assert along.min() < d.min() - 0.05  # the motion passes much closer than any waypoint
    assert v.min_clearance_m == pytest.approx(along.min(), abs=2e-4)
    assert v.min_clearance_pair == ["link2_a", "ball"] and v.min_clearance_segment == 1
    assert v.min_clearance_bound_m <= v.min_clearance_m <= v.min_clearance_bound_m + 1e-4


def test_limit_checks_are_inclusive_and_name_the_joint(arm2r):
    scene = Scene((), arm2r)
    on_limit = validate_path(scene, [[0.0, 0.0], [np.pi, 0.0]])
    assert on_limit.within_limits and on_limit.valid
    beyond = validate_path(scene, [[0.0, 0.0], [0.0, -np.pi - 1e-6]])
    assert not beyond.within_limits and not beyond.valid
    d = beyond.details
    assert d["stage"] == "limits" and d["waypoint"] == 1 and d["joint"] == "joint2"
    assert d["lower"] == pytest.approx(-np.pi)


def test_trajectory_rates_are_checked_against_the_limits(arm2r):
    scene = Scene((), arm2r)  # planar2r: 2 rad/s, 5 rad/s², 50 rad/s³
    t = np.linspace(0.0, 1.0, 101)
    q = np.column_stack([1.5 * t, np.zeros_like(t)])
    qd = np.column_stack([np.full_like(t, 1.5), np.zeros_like(t)])
    ok = validate_trajectory(scene, t, q, qd)
    assert ok.valid and ok.within_limits
    fast = validate_trajectory(scene, t, 2.0 * q)  # 3 rad/s by finite differences
    assert not fast.valid and not fast.within_limits
    r = fast.details["rate_violation"]
    assert r["stage"] == "velocity" and r["joint"] == "joint1" and r["value"] == pytest.approx(3.0)
    qdd = np.zeros_like(q)
    qdd[50, 1] = -5.5
    acc = validate_trajectory(scene, t, q, qd, qdd)
    assert not acc.valid and acc.details["rate_violation"]["joint"] == "joint2"
    assert acc.details["rate_violation"]["time"] == pytest.approx(0.5)


def test_validate_configurations_names_colliding_indices(arm2r):
    scene = Scene([Obstacle("ball", Sphere(0.1), transform(p=[1.0, 0.0, 0.0]))], arm2r)
    Q = np.array([[np.pi / 2, 0.0], [0.0, 0.0], [np.pi, 0.0]])
    v = validate_configurations(scene, Q)
    assert not v.valid and v.within_limits and v.details["colliding"] == [1]
    assert set(v.details["first_colliding"]["pairs"]) == {("link1_a", "ball"), ("link2_a", "ball")}
    assert v.min_clearance_m < 0
    robot_only = validate_configurations(arm2r, Q[[0, 2]])
    assert robot_only.valid and robot_only.collision_free


def test_bad_input_raises_typed_errors(arm2r):
    scene = Scene((), arm2r)
    with pytest.raises(ValidationInputError, match="shape"):
        validate_path(scene, [[0.0, 0.0, 0.0]])
    with pytest.raises(ValidationInputError, match="non-finite"):
        validate_path(scene, [[0.0, np.inf]])
    with pytest.raises(ValidationInputError, match="increase"):
        validate_trajectory(scene, [0.0, 0.0], [[0.0, 0.0], [0.1, 0.0]])
    with pytest.raises(ValidationInputError, match="Scene"):
        validate_path("not a scene", [[0.0, 0.0]])
    with pytest.raises(ValidationInputError, match="positive"):
        joint_step_for(arm2r, 0.0)


def test_zero_thickness_mesh_wall_is_caught_by_each_check(arm2r):
    # A flat rectangle (two triangles) standing in the arm's sweep: no volume, no 3-D hull.
    a = 0.35
    u = np.array([np.cos(a), np.sin(a), 0.0])
    V = np.array([1.5 * u + [0, 0, -0.2], 2.2 * u + [0, 0, -0.2], 2.2 * u + [0, 0, 0.2], 1.5 * u + [0, 0, 0.2]])
    sheet = Obstacle("sheet", Mesh(vertices=V, faces=np.array([[0, 1, 2], [0, 2, 3]]), source="sheet"))
    scene = Scene([sheet], arm2r)
    assert naive_sampled_free(scene, [0.3, 0.0], [0.4, 0.0], 0.1)
    for kwargs in ({"continuous": False, "clearance": False}, {"discrete": False}):
        v = validate_path(scene, [[0.3, 0.0], [0.4, 0.0]], **kwargs)
        assert not v.valid and ("link2_a", "sheet") in v.details["collision"]["pairs"], kwargs


