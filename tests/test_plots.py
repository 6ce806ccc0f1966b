"""Plots follow one convention: q1 on x, joint names and units on the axes, limits from the
obstacles' extents, targets and footprints drawn. Checked on the figures' data, not pixels."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from motionkit.planners.cspace import compute_cspace_map  # noqa: E402
from motionkit.problems.executor import library_root  # noqa: E402
from motionkit.problems.loader import load_problem  # noqa: E402
from motionkit.problems.plot import problem_figure, result_figure  # noqa: E402
from motionkit.problems.run import solve_problem  # noqa: E402


def _load(rel: str):
    return load_problem(library_root() / rel)


def _image_value(ax, x: float, y: float) -> float:
    """The value of the axes' image at data point (x, y) (origin lower, extent in data units)."""
    im = ax.images[0]
    arr = np.asarray(im.get_array())
    x0, x1, y0, y1 = im.get_extent()
    col = int((x - x0) / (x1 - x0) * arr.shape[1])
    row = int((y - y0) / (y1 - y0) * arr.shape[0])
    return float(arr[row, col])


def test_the_cspace_image_has_q1_on_x_where_fcl_says_the_arm_collides():
    loaded = _load("arm/planar2r_around_disc.yaml")
    scene = loaded.problem.scene
    # a pair of configurations mirrored about q1 = q2: one collides, the other does not (FCL)
    hit, free = np.array([0.3, 0.5]), np.array([0.5, 0.3])
    assert scene.in_collision(hit) and not scene.in_collision(free)
    cmap = compute_cspace_map(loaded.robot, loaded.obstacles, joints=(0, 1), resolution=180)
    fig, ax = plt.subplots()
    cmap.draw(ax, loaded.robot.joint_names)
    assert _image_value(ax, *hit) == 1.0 and _image_value(ax, *free) == 0.0
    assert ax.get_xlabel() == "q1 joint1 (rad)" and ax.get_ylabel() == "q2 joint2 (rad)"
    plt.close(fig)


def test_the_scene_contains_every_obstacle_corner_and_the_ik_target():
    loaded = _load("ik/ur5_table.yaml")
    fig = problem_figure(loaded)
    ax = fig.axes[0]
    lims = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    for ob in loaded.obstacles:  # the table's box corners from its pose and size, not its centre
        half = 0.5 * np.asarray(ob.shape.size)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = corners @ ob.pose[:3, :3].T + ob.pose[:3, 3]
        assert np.all(world >= lims[:, 0]) and np.all(world <= lims[:, 1])
    target = np.asarray(loaded.problem.targets)[0, :3, 3]
    marks = [line for line in ax.get_lines() if line.get_label() == "IK target"]
    assert len(marks) == 1
    xs, ys, zs = marks[0].get_data_3d()
    assert np.allclose([xs[0], ys[0], zs[0]], target)
    assert ax.get_xlabel() == "x (m)" and ax.get_zlabel() == "z (m)"
    plt.close(fig)


def test_a_mobile_problem_shows_its_map_and_footprint():
    loaded = _load("mobile/visibility_two_boxes.yaml")
    problem = loaded.problem
    fig = problem_figure(loaded)
    ax = fig.axes[0]
    assert len(ax.patches) >= len(problem.world.obstacles)  # every obstacle filled
    c, s = np.cos(problem.start[2]), np.sin(problem.start[2])
    expected = problem.footprint @ np.array([[c, -s], [s, c]]).T + problem.start[:2]
    drawn = [np.column_stack(line.get_data()) for line in ax.get_lines()]
    assert any(d.shape == (len(expected) + 1, 2) and np.allclose(d[:-1], expected) for d in drawn)
    plt.close(fig)


def test_trajectory_figures_name_the_robots_joints_with_units():
    loaded = _load("trajectory/panda_jerk_limited_vias.yaml")
    results = solve_problem(loaded)
    fig = result_figure(loaded, results)
    axes = fig.axes
    titles = [ax.get_title() for ax in axes if ax.get_title()]
    assert titles == [f"q{j + 1} {name}" for j, name in enumerate(loaded.robot.joint_names)]
    ylabels = [ax.get_ylabel() for ax in axes if ax.get_ylabel()]
    assert ylabels == ["q (rad)", "dq/dt (rad/s)", "d²q/dt² (rad/s²)"]
    assert all(ax.get_xlabel() == "t (s)" for ax in axes[-len(titles):])
    legend = axes[0].get_legend_handles_labels()[1]
    assert legend == [r.planner for r in results]  # every planner, once
    # the curve drawn is the solution's own samples
    first = axes[0].get_lines()[0]
    assert np.allclose(first.get_xdata(), results[0].solution["times"])
    assert np.allclose(first.get_ydata(), np.asarray(results[0].solution["positions"])[:, 0])
    plt.close(fig)


def test_solve_plot_of_two_runs_of_one_planner_keeps_both():
    loaded = _load("mobile/visibility_two_boxes.yaml")
    results = solve_problem(loaded)
    assert [r.planner for r in results] == ["mobile.visibility", "mobile.visibility"]
    fig = result_figure(loaded, results)
    assert fig.axes[0].get_legend_handles_labels()[1] == ["mobile.visibility#1", "mobile.visibility#2"]
    assert fig.axes[0].get_xlabel() == "x (m)" and fig.axes[0].get_ylabel() == "y (m)"
    plt.close(fig)


def test_nothing_to_draw_is_a_clear_error():
    loaded = _load("ik/puma560_unreachable.yaml")
    results = solve_problem(loaded)
    assert not any(r.solved for r in results)
    with pytest.raises(ValueError, match="no result has a solution"):
        result_figure(loaded, results)
