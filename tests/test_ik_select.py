"""The selector on hand-made cases: F = Σ wᵢ|Δθᵢ| computed by hand, L∞ ≠ F, wrapped vs real
differences, filters with the reason (and contact pair) of every rejection, other rules."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.ik import (
    IKInputError,
    IKProblem,
    default_weights,
    joint_difference,
    select_solution,
    solve_ik_analytic,
)
from motionkit.planners.registry import get_planner
from motionkit.planners.scene import Obstacle, Scene
from motionkit.robots import DHJoint, JointLimits, SerialChain
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Sphere


def _point(x, y) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = [x, y]
    return T


def test_default_weights_decrease_from_the_base():
    assert default_weights(3).tolist() == pytest.approx([1.0, 2 / 3, 1 / 3])


def test_planar3r_choice_matches_hand_computed_F():
    robot = load_robot("planar3r")
    T = robot.fk(np.array([0.4, 0.9, -0.6]))
    sols = solve_ik_analytic(robot, T).configurations
    assert sols.shape[0] == 2
    current = np.array([0.0, 0.0, 0.0])
    w = [3.0, 2.0, 1.0]
    # By hand: F = 3|θ1| + 2|θ2| + 1|θ3| for each of the two solutions.
    hand = [3 * abs(q[0]) + 2 * abs(q[1]) + 1 * abs(q[2]) for q in sols]
    sel = select_solution(current, sols, w, robot=robot)
    assert sel.selected == int(np.argmin(hand))
    assert [r["F"] for r in sel.ranking] == pytest.approx(sorted(hand))


def test_linf_choice_differs_from_F():
    robot = load_robot("planar3r")
    current = np.zeros(3)
    candidates = np.array([[0.2, 0.2, 0.0],   # F = 3·0.2 + 2·0.2 = 1.0, L∞ = 0.2
                           [0.0, 0.0, 0.9]])  # F = 0.9,              L∞ = 0.9
    w = [3.0, 2.0, 1.0]
    by_f = select_solution(current, candidates, w, robot=robot, rule="weighted")
    by_linf = select_solution(current, candidates, w, robot=robot, rule="linf")
    assert by_f.selected == 1 and by_f.ranking[0]["F"] == pytest.approx(0.9)
    assert by_linf.selected == 0 and by_linf.ranking[0]["linf"] == pytest.approx(0.2)


def test_wrapped_difference_only_for_unlimited_joints():
    free = SerialChain(name="free2r", joints=(DHJoint(a=1.0), DHJoint(a=1.0)),
                       limits=JointLimits.make([-np.inf, -np.inf], [np.inf, np.inf]), home=np.zeros(2))
    limited = load_robot("planar2r")
    d_free = joint_difference(free, [-3.0, 0.0], [3.0, 0.0])
    d_lim = joint_difference(limited, [-3.0, 0.0], [3.0, 0.0])
    assert d_free[0] == pytest.approx(2 * np.pi - 6.0)  # through ±π: 0.283 rad
    assert d_lim[0] == pytest.approx(-6.0)  # a limited joint cannot pass its stop
    cands = np.array([[-3.0, 0.0], [1.0, 0.0]])
    assert select_solution([3.0, 0.0], cands, [1, 1], robot=free).selected == 0
    assert select_solution([3.0, 0.0], cands, [1, 1], robot=limited).selected == 1


def test_out_of_limit_candidate_rejected_with_reason():
    robot = load_robot("planar2r")
    sel = select_solution([0, 0], np.array([[3.5, 0.0], [0.5, 0.2]]), robot=robot)
    assert sel.selected == 1
    assert sel.rejected[0]["index"] == 0
    assert "outside joint limits: joint 1 = 3.5000" in sel.rejected[0]["reason"]


def test_nearest_solution_collides_and_is_rejected_with_contact_pair():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    sols = solve_ik_analytic(robot, _point(1.2, 0.6)).configurations
    current = np.array([1.2, -1.0])
    free = select_solution(current, sols, [2.0, 1.0], robot=robot)
    nearest = free.selected
    elbow = robot.link_poses(sols[nearest])[1][:3, 3]
    T = np.eye(4)
    T[:3, 3] = elbow
    scene = Scene([Obstacle("disc", Sphere(0.12), T)], robot)
    sel = select_solution(current, sols, [2.0, 1.0], robot=robot, scene=scene)
    assert sel.selected == 1 - nearest
    (rej,) = sel.rejected
    assert rej["index"] == nearest
    assert ["link1_a", "disc"] in rej["contacts"] or ["link2_a", "disc"] in rej["contacts"]
    assert "in collision" in rej["reason"] and "disc" in rej["reason"]


def test_min_clearance_filter():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    sols = solve_ik_analytic(robot, _point(1.2, 0.6)).configurations
    T = np.eye(4)
    T[:3, 3] = [0.45, 1.12, 0.0]  # 0.23 m from the elbow-up elbow, clear of it by 0.23 - 0.15 - 0.05
    scene = Scene([Obstacle("disc", Sphere(0.15), T)], robot)
    loose = select_solution([1.2, -1.0], sols, [2.0, 1.0], robot=robot, scene=scene)
    strict = select_solution([1.2, -1.0], sols, [2.0, 1.0], robot=robot, scene=scene, min_clearance=0.1)
    assert len(loose.rejected) == 0
    assert len(strict.rejected) == 1 and "clearance" in strict.rejected[0]["reason"]


def test_manipulability_and_limits_rules_against_closed_forms():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    cands = np.array([[0.0, 0.3], [0.0, 1.5], [0.0, -2.5]])
    # Planar 2R: √det(J Jᵀ) over the (x, y) rows is l1 l2 |sin θ2|.
    sel = select_solution([0, 0], cands, robot=robot, rule="manipulability")
    assert sel.order == [1, 2, 0]
    assert [-r["cost"] for r in sel.ranking] == pytest.approx([0.8 * abs(np.sin(t)) for t in (1.5, -2.5, 0.3)])
    lim = select_solution([0, 0], cands, robot=robot, rule="limits")
    # Normalised distance to the nearer limit, by hand: θ2 = 0.3 → (π − 0.3)/2π etc.; θ1 = 0 → 0.5.
    assert lim.order == [0, 1, 2]
    assert -lim.ranking[0]["cost"] == pytest.approx((np.pi - 0.3) / (2 * np.pi))


def test_callable_rule_and_bad_rule():
    robot = load_robot("planar2r")
    cands = np.array([[0.1, 0.1], [1.0, -1.0]])
    sel = select_solution([0, 0], cands, robot=robot, rule=lambda q, cur: -abs(q[1]))
    assert sel.selected == 1 and sel.rule == "callable"
    with pytest.raises(IKInputError, match="unknown selection rule"):
        select_solution([0, 0], cands, robot=robot, rule="cheapest")
    with pytest.raises(IKInputError, match="current"):
        select_solution([0, 0, 0], cands, robot=robot)


def test_planner_result_fields_and_rejection_with_contact():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    T = np.eye(4)
    T[:3, 3] = [0.45467, 0.89066, 0.0]  # the elbow of the elbow-up solution
    scene = Scene([Obstacle("disc", Sphere(0.12), T)], robot)
    problem = IKProblem(robot=robot, targets=_point(1.2, 0.6), current=[1.2, -1.0], weights=[2.0, 1.0],
                        scene=scene, position_only=True)
    res = get_planner("ik.analytic").solve(problem)
    assert res.solved and res.validation.valid and res.validation.collision_free
    sol = res.solution
    assert sol["configurations"].shape == (1, 2)
    assert sol["selected"] == 0 and sol["branches"] == ["elbow down"]
    assert sol["rejected"][0]["branch"] == "elbow up"
    assert any("disc" in pair for pair in sol["rejected"][0]["contacts"])
    assert res.to_json()  # every field serialises


def test_clearance_rule_picks_the_largest_fcl_distance():
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    sols = solve_ik_analytic(robot, _point(1.2, 0.6)).configurations
    T = np.eye(4)
    T[:3, 3] = [0.6, 1.2, 0.0]
    scene = Scene([Obstacle("disc", Sphere(0.1), T)], robot)
    sel = select_solution([0, 0], sols, robot=robot, scene=scene, rule="clearance")
    d = [scene.min_distance(q)[0] for q in sols]
    assert sel.selected == int(np.argmax(d))
    assert -sel.ranking[0]["cost"] == pytest.approx(max(d))
    with pytest.raises(IKInputError, match="needs a scene"):
        select_solution([0, 0], sols, robot=robot, rule="clearance")
