"""The NLP's isolated-start shortcut (6-DoF arm, pose as an equality): the Newton-polished start
against Ipopt run from the same start (a second solver), FK re-checks, and the cases it declines."""

from __future__ import annotations

import numpy as np
from motionkit.planners.ik import solve_ik_nlp
from motionkit.planners.ik.nlp import isolated_polish, numeric_starts
from motionkit.planners.ik.pose import pose_errors
from motionkit.planners.scene import Obstacle, Scene
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box


def _ur5_table():
    robot = load_robot("ur5")
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, -0.07]
    return robot, Scene([Obstacle("table", Box(size=(2.0, 2.0, 0.1)), T)], robot)


def test_polished_start_matches_ipopt_from_the_same_start():
    robot, scene = _ur5_table()
    rng = np.random.default_rng(3)
    Q = robot.limits.sample(rng, 80)
    Q = Q[~scene.in_collision_batch(Q)][:12]
    compared = 0
    for k, T in enumerate(robot.fk_batch(Q)):
        starts, free = numeric_starts(robot, T, q0=robot.home, scene=scene, seed=k, time_limit=0.05)
        assert starts is not None
        fast = solve_ik_nlp(robot, T, current=robot.home, scene=scene, starts=starts, starts_free=free, restarts=0)
        slow = solve_ik_nlp(robot, T, current=robot.home, scene=scene, starts=starts, starts_free=free, restarts=0,
                            polish_isolated=False)
        assert fast.success
        q = fast.configurations[0]
        dp, dr = pose_errors(robot.fk(q), T)
        assert dp <= 1e-10 and dr <= 1e-10 and robot.limits.within(q) and not scene.in_collision(q)
        w = (6 - np.arange(6)) / 6
        assert abs(fast.costs[0] - np.abs(q - robot.home) @ w) <= 1e-12  # the weighted cost F, recomputed
        if free[0] and fast.runs[0].status.startswith("isolated") and slow.runs[0].success:
            # Ipopt from the same feasible start ends at the same isolated root.
            assert np.abs(slow.configurations[0] - q).max() <= 1e-7
            compared += 1
    assert compared >= 8


def test_polish_declines_redundant_far_and_singular_starts():
    panda = load_robot("panda")
    qp = np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6])
    assert isolated_polish(panda, qp, panda.fk(qp)) is None  # 7 DoF: a self-motion, not a point
    robot = load_robot("ur5")
    q = np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2])
    T = robot.fk(q)
    assert isolated_polish(robot, q + 1e-3, T) is None  # off the pose: the solver's job
    got = isolated_polish(robot, q + 1e-7, T)
    assert got is not None
    dp, dr = pose_errors(robot.fk(got[0]), T)
    assert dp <= 1e-10 and dr <= 1e-10 and np.abs(got[0] - q).max() <= 1e-6
    q_sing = np.array([0.3, -1.2, 1.4, -1.8, 0.0, 0.2])  # wrist 5 at 0: joints 4 and 6 align
    assert np.linalg.svd(robot.jacobian(q_sing), compute_uv=False)[-1] < 1e-3
    assert isolated_polish(robot, q_sing, robot.fk(q_sing)) is None
