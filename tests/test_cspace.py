"""Arm C-space maps against brute-force FCL checks, a hand-solved case, and the planner contract."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners import get_planner
from motionkit.planners.cspace import CSpaceProblem, compute_cspace_map, unpack_map_bits
from motionkit.planners.cspace.distances import (
    point_box_distance,
    segment_box_distance,
    segment_point_distance,
    segment_segment_distance,
)
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import validate_path
from motionkit.robots import Box, Capsule, DHJoint, JointLimits, SerialChain, Sphere, capsule_between


def planar_arm(lengths, radius=0.05):
    """A planar arm with one capsule per link, lying along the link's DH x axis."""
    n = len(lengths)
    geoms = tuple(capsule_between(f"link{i + 1}", i + 1, [-a, 0, 0], [0, 0, 0], radius) for i, a in enumerate(lengths))
    return SerialChain(f"planar{n}r", [DHJoint(a=a) for a in lengths],
                       JointLimits.make([-np.pi] * n, [np.pi] * n), np.zeros(n), geometries=geoms)


def at(x, y, z=0.0):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def rotz(a):
    T = np.eye(4)
    T[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return T


def brute_force(robot, obstacles, cmap):
    scene = Scene(obstacles, robot=robot)
    idx = np.indices(cmap.shape).reshape(cmap.colliding.ndim, -1).T
    Q = cmap.configurations(idx)
    return np.array([scene.in_collision(q) for q in Q]).reshape(cmap.shape)


# ---- distance kernels --------------------------------------------------------------------


def test_distance_kernels_match_dense_sampling():
    rng = np.random.default_rng(3)
    ts = np.linspace(0.0, 1.0, 1001)
    half = np.array([0.3, 0.2, 0.5])
    for _ in range(40):
        p1, q1, p2, q2, p = rng.normal(size=(5, 3))
        A = p1 + ts[:, None] * (q1 - p1)
        B = p2 + ts[:, None] * (q2 - p2)
        # Dense sampling over-estimates the true minimum by at most the sample spacing.
        spacing = (np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2)) / 1000
        brute_ss = np.min(np.linalg.norm(A[:, None] - B[None], axis=-1))
        d_ss = segment_segment_distance(p1, q1, p2, q2)
        assert d_ss <= brute_ss + 1e-12 and brute_ss - d_ss <= spacing
        assert segment_point_distance(p1, q1, p) == pytest.approx(np.min(np.linalg.norm(A - p, axis=1)), abs=1e-3)
        brute_sb = point_box_distance(A, half).min()
        assert segment_box_distance(p1, q1, half) == pytest.approx(brute_sb, abs=1e-3)
        assert segment_box_distance(p1, q1, half) <= brute_sb + 1e-12


def test_parallel_and_degenerate_segments():
    a, b = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    assert segment_segment_distance(a, b, a + [0, 2, 0], b + [0, 2, 0]) == pytest.approx(2.0)
    assert segment_segment_distance(a, b, np.array([3.0, 1, 0]), np.array([3.0, 1, 0])) == pytest.approx(np.sqrt(5))
    assert segment_segment_distance(a, a, np.array([0.5, 1, 0]), np.array([0.5, -1, 0])) == pytest.approx(0.5)


# ---- maps ----------------------------------------------------------------------------------


def test_2r_disc_map_equals_per_cell_fcl():
    robot = planar_arm([1.0, 0.8])
    obstacles = [Obstacle("disc", Sphere(0.25), at(1.2, 0.6))]
    cmap = compute_cspace_map(robot, obstacles, resolution=72)
    assert cmap.stats["method"] == "exact"
    assert np.array_equal(cmap.colliding, brute_force(robot, obstacles, cmap))
    assert 0.0 < cmap.free_fraction < 1.0


def test_2r_box_and_capsule_map_equals_per_cell_fcl():
    robot = planar_arm([1.0, 0.8])
    obstacles = [Obstacle("box", Box((0.4, 0.3, 0.2)), at(-1.0, -0.8) @ rotz(0.4)),
                 Obstacle("post", Capsule(0.1, 0.5), at(0.2, 1.3))]
    cmap = compute_cspace_map(robot, obstacles, resolution=60)
    assert np.array_equal(cmap.colliding, brute_force(robot, obstacles, cmap))


def test_3r_map_with_self_collision_equals_fcl():
    # Links 1 and 3 are not adjacent: folding the arm back makes them touch.
    robot = planar_arm([1.0, 0.6, 0.8], radius=0.06)
    obstacles = [Obstacle("disc", Sphere(0.2), at(0.0, 1.4))]
    cmap = compute_cspace_map(robot, obstacles, joints=(0, 1, 2), resolution=16)
    fcl_map = brute_force(robot, obstacles, cmap)
    assert np.array_equal(cmap.colliding, fcl_map)
    # Self-collision alone (no obstacles) marks some configurations: the folded-back ones.
    self_only = compute_cspace_map(robot, [], joints=(0, 1, 2), resolution=16)
    assert self_only.colliding.any() and not self_only.colliding.all()


def test_disc_reached_only_by_link1_gives_the_hand_solved_band():
    # l1 = 2 passes the disc (centre at distance D = 1, radius ρ = 0.2); link 2 stays
    # beyond 1.5 m from the base and never reaches it. Link 1 (radius r) hits the disc
    # exactly when D·|sin(θ1 − φ)| ≤ ρ + r with |θ1 − φ| < π/2: a band of half-width
    # asin((ρ + r) / D), whatever θ2 is.
    rho, r, D, phi = 0.2, 0.05, 1.0, 0.7
    robot = planar_arm([2.0, 0.5], radius=r)
    obstacles = [Obstacle("disc", Sphere(rho), at(D * np.cos(phi), D * np.sin(phi)))]
    cmap = compute_cspace_map(robot, obstacles, resolution=(720, 8))
    delta = np.arcsin((rho + r) / D)
    diff = np.angle(np.exp(1j * (cmap.axes[0] - phi)))
    expected = np.abs(diff) <= delta
    assert np.array_equal(cmap.colliding, np.repeat(expected[:, None], 8, axis=1))
    assert cmap.colliding.mean() == pytest.approx(2 * delta / (2 * np.pi), abs=1 / 720)


def test_slice_of_a_larger_arm_uses_fixed_joints():
    robot = planar_arm([1.0, 0.8, 0.5])
    obstacles = [Obstacle("disc", Sphere(0.3), at(1.5, 0.5))]
    fixed = np.array([0.0, 0.0, 1.0])
    cmap = compute_cspace_map(robot, obstacles, joints=(0, 1), resolution=40, fixed=fixed)
    assert np.array_equal(cmap.colliding, brute_force(robot, obstacles, cmap))
    assert np.all(cmap.configurations(np.array([[3, 5]]))[:, 2] == 1.0)


def test_bad_arguments_are_refused():
    robot = planar_arm([1.0, 0.8])
    with pytest.raises(ValueError, match="joints"):
        compute_cspace_map(robot, [], joints=(0, 0))
    with pytest.raises(ValueError, match="resolution"):
        compute_cspace_map(robot, [], resolution=(10,))
    with pytest.raises(ValueError, match="method"):
        compute_cspace_map(robot, [], method="magic")


# ---- paths, boundaries, images --------------------------------------------------------------


def test_conservative_grid_path_passes_fcl_validation(tmp_path):
    robot = planar_arm([1.0, 0.8])
    obstacles = [Obstacle("disc", Sphere(0.25), at(1.4, 0.7)), Obstacle("box", Box((0.4, 0.3, 0.2)), at(-1.0, -0.8))]
    problem = CSpaceProblem(robot=robot, obstacles=obstacles, start=np.array([0.0, 0.0]),
                            goal=np.array([2.5, -1.0]))
    result = get_planner("cspace.grid").solve(problem, {"resolution": 90}, seed=1)
    assert result.status.value == "solved", result.message
    path = np.asarray(result.solution["path"])
    assert np.allclose(path[0], [0.0, 0.0]) and np.allclose(path[-1], [2.5, -1.0])
    assert validate_path(Scene(obstacles, robot=robot), path).valid
    grid = unpack_map_bits(result.solution["colliding"])
    assert grid.shape == (90, 90) and grid.mean() == pytest.approx(1 - result.solution["free_fraction"])
    assert result.stats["spot_check"]["agree"] == result.stats["spot_check"]["cells"]


def test_enclosed_goal_has_no_grid_path_and_a_colliding_goal_is_infeasible():
    robot = planar_arm([1.0, 1.0])
    # Two discs beside the base block link 1 at θ1 ≈ ±π/2 for every θ2: the C-space splits
    # into the θ1 ≈ 0 side and the θ1 ≈ π side, with no path between them.
    obstacles = [Obstacle("a", Sphere(0.3), at(0.0, 0.6)), Obstacle("b", Sphere(0.3), at(0.0, -0.6))]
    problem = CSpaceProblem(robot=robot, obstacles=obstacles, start=np.array([0.0, 0.0]),
                            goal=np.array([np.pi - 0.05, 0.0]))
    result = get_planner("cspace.grid").solve(problem, {"resolution": 90}, seed=0)
    assert result.status.value == "failed"
    problem.goal = np.array([np.pi / 2, 0.0])
    result = get_planner("cspace.grid").solve(problem, {"resolution": 90}, seed=0)
    assert result.status.value == "infeasible" and "goal" in result.message


def test_boundaries_separate_free_and_colliding_cells(tmp_path):
    robot = planar_arm([1.0, 0.8])
    cmap = compute_cspace_map(robot, [Obstacle("disc", Sphere(0.25), at(1.2, 0.6))], resolution=120)
    lines = cmap.boundaries()
    assert lines
    step = cmap.axes[0][1] - cmap.axes[0][0]
    for line in lines:
        for q in line[:: max(1, len(line) // 20)]:
            # Within one cell of a boundary point there are free and colliding cells.
            near = (np.abs(cmap.axes[0][:, None] - q[0]) <= step) & (np.abs(cmap.axes[1][None, :] - q[1]) <= step)
            values = cmap.colliding[near]
            assert values.any() and not values.all()
    out = tmp_path / "cspace.png"
    cmap.save_image(out, path_values=np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert out.stat().st_size > 5000
