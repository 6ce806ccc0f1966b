"""Numeric (DLS/LM) and NLP IK: every reported success re-checked by FK, within limits and (NLP
with obstacles) collision-free by FCL; distinct solutions; seeds; the redundant-arm sample."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.ik import IKProblem, solve_all, solve_ik_nlp, solve_ik_numeric
from motionkit.planners.ik.nlp import nlp_solver_for
from motionkit.planners.ik.pose import pose_errors
from motionkit.planners.registry import get_planner
from motionkit.planners.scene import Obstacle, Scene
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box

TOL = 1e-6


def _box(name, p, size) -> Obstacle:
    T = np.eye(4)
    T[:3, 3] = p
    return Obstacle(name, Box(size=size), T)


@pytest.fixture(scope="module")
def panda_scene():
    robot = load_robot("panda")
    scene = Scene([_box("table", [0.5, 0.0, -0.06], (1.0, 1.0, 0.1)), _box("wall", [0.0, -0.6, 0.5], (2.0, 0.05, 1.0)),
                   _box("shelf", [0.6, 0.4, 0.75], (0.3, 0.3, 0.05)), _box("post", [-0.4, 0.3, 0.4], (0.1, 0.1, 0.8))],
                  robot)
    return robot, scene


@pytest.mark.parametrize("name", ["panda", "ur5", "puma560"])
def test_numeric_successes_reach_tolerance_within_limits(name):
    robot = load_robot(name)
    rng = np.random.default_rng(1)
    Q = robot.limits.sample(rng, 15)
    T = robot.fk_batch(Q)
    solved = 0
    for k in range(len(Q)):
        s = solve_ik_numeric(robot, T[k], seed=k, time_limit=0.2)
        for q in s.configurations:
            dp, dr = pose_errors(robot.fk(q), T[k])
            assert dp <= TOL and dr <= TOL
            assert robot.limits.within(q)
        solved += s.success
    assert solved >= 14


def test_numeric_is_deterministic_per_seed_and_finds_distinct_solutions():
    robot = load_robot("ur5")
    T = robot.fk(np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2]))
    a = solve_ik_numeric(robot, T, seed=3, num_solutions=4, time_limit=1.0, q0=np.zeros(6))
    b = solve_ik_numeric(robot, T, seed=3, num_solutions=4, time_limit=1.0, q0=np.zeros(6))
    assert np.array_equal(a.configurations, b.configurations)
    assert a.configurations.shape[0] == 4
    d = np.abs(a.configurations[:, None] - a.configurations[None]).max(axis=2)
    assert (d[~np.eye(4, dtype=bool)] > 1e-3).all()


def test_numeric_unreachable_reports_failure_with_best_error():
    robot = load_robot("panda")
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]
    s = solve_ik_numeric(robot, T, time_limit=0.05, max_restarts=10**6)
    assert not s.success and s.timed_out
    assert s.best_error[0] > 0.8
    capped = solve_ik_numeric(robot, T, time_limit=5.0, max_restarts=5)
    assert not capped.success and not capped.timed_out and capped.restarts == 5


def test_numeric_locked_joint_stays_fixed():
    robot = load_robot("panda")
    q = np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6])
    s = solve_ik_numeric(robot, robot.fk(q), locked={6: 0.6}, time_limit=0.5)
    assert s.success and np.all(s.configurations[:, 6] == 0.6)


def test_nlp_collision_free_by_fcl_and_reaches_pose(panda_scene):
    robot, scene = panda_scene
    rng = np.random.default_rng(2)
    Q = robot.limits.sample(rng, 60)
    Q = Q[~scene.in_collision_batch(Q)][:6]
    successes = 0
    for k, q in enumerate(Q):
        T = robot.fk(q)
        s = solve_ik_nlp(robot, T, current=robot.home, scene=scene, seed=k, time_limit=2.0)
        for qs in s.configurations:
            dp, dr = pose_errors(robot.fk(qs), T)
            assert dp <= TOL and dr <= TOL
            assert robot.limits.within(qs)
            assert not scene.in_collision(qs)
        successes += s.success
    assert successes >= 4


def test_nlp_weighted_cost_not_worse_than_its_start(panda_scene):
    robot, scene = panda_scene
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    start = solve_ik_numeric(robot, T, seed=0, q0=robot.home).configurations[0]
    w = np.array([7, 6, 5, 4, 3, 2, 1], dtype=float) / 7
    s = solve_ik_nlp(robot, T, current=robot.home, scene=scene, weights=w, starts=start[None], restarts=0)
    assert s.success
    f_start = np.abs(start - robot.home) @ w
    f_nlp = np.abs(s.configurations[0] - robot.home) @ w
    assert f_nlp <= f_start + 1e-6


def test_nlp_solver_built_once_and_reused(panda_scene):
    robot, scene = panda_scene
    a = nlp_solver_for(robot, 4, 0, cost="weighted", pose_constraint="equality", margin=0.01, max_iter=200,
                       warm_start=False, solver="sqpmethod")  # the default solver
    T = robot.fk(np.array([0.1, -0.5, 0.0, -2.2, 0.0, 1.7, 0.7]))
    before = a.solves
    solve_ik_nlp(robot, T, scene=scene)
    b = nlp_solver_for(robot, 4, 0, cost="weighted", pose_constraint="equality", margin=0.01, max_iter=200,
                       warm_start=False, solver="sqpmethod")
    assert a is b and b.solves > before


def test_nlp_tolerance_form_and_nominal_cost():
    robot = load_robot("ur5")
    T = robot.fk(np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2]))
    s = solve_ik_nlp(robot, T, pose_constraint="tolerance", position_tol=1e-3, orientation_tol=1e-3,
                     cost="nominal", nominal=robot.home)
    assert s.success
    dp, dr = pose_errors(robot.fk(s.configurations[0]), T)
    assert dp <= 1e-3 + 1e-9 and dr <= 1e-3 + 1e-9


def test_nlp_manipulability_cost_improves_on_its_start():
    from motionkit.planners.ik.select import manipulability

    robot = load_robot("panda")
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    start = solve_ik_numeric(robot, T, seed=0, q0=robot.home).configurations[0]
    s = solve_ik_nlp(robot, T, current=start, cost="manipulability", starts=None, restarts=0)
    assert s.success
    q = s.configurations[0]
    dp, dr = pose_errors(robot.fk(q), T)
    assert dp <= TOL and dr <= TOL
    assert manipulability(robot, q) > manipulability(robot, start)


@pytest.mark.parametrize("solver", ["ipopt", "sqpmethod"])
def test_nlp_planner_validates_with_fcl(panda_scene, solver):
    robot, scene = panda_scene
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    problem = IKProblem(robot=robot, targets=T, scene=scene)
    res = get_planner("ik.nlp").solve(problem, {"solver": solver}, seed=0, time_limit=3.0)
    assert res.solved
    assert res.validation.collision_free and res.validation.within_limits
    assert not scene.in_collision(res.solution["configurations"][res.solution["selected"]])


def test_numeric_planner_result_is_validated():
    robot = load_robot("panda")
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    res = get_planner("ik.numeric").solve(IKProblem(robot=robot, targets=T), seed=1, time_limit=1.0)
    assert res.solved and res.validation.valid
    assert res.validation.details["max_position_error_m"] <= TOL


def test_solve_all_panda_is_a_spread_sample():
    robot = load_robot("panda")
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    s = solve_all(robot, T, n_values=8, per_value=2, time_limit=2.0, seed=0)
    assert len(s) >= 8
    assert "sample" in s.statement and "not this list" in s.statement
    dp, dr = pose_errors(robot.fk_batch(s.configurations), T)
    assert dp.max() <= TOL and dr.max() <= TOL
    assert robot.limits.within(s.configurations).all()
    assert np.allclose(s.configurations[:, 6], s.values)
    assert len(np.unique(np.round(s.values, 9))) >= 5  # spread over the swept joint
    assert s.values.max() - s.values.min() > 0.3
    with pytest.raises(ValueError, match="redundant"):
        solve_all(load_robot("ur5"), T)


def test_seed_table_ranks_by_pose_distance_brute_force():
    from motionkit.planners.ik.numeric import SEED_TABLE_ANGLE_WEIGHT, _seed_table

    robot = load_robot("panda")
    lim = robot.limits
    table = _seed_table(robot, np.asarray(lim.lower, float), np.asarray(lim.upper, float))
    assert lim.within(table.Q).all()
    T = robot.fk(np.array([0.4, 1.5, 2.1, -1.1, 2.7, 1.6, 2.6]))  # near several limits
    got = table.nearest(T[:3, :3], T[:3, 3], 10, position_only=False)
    # Independent truth: FK of every table entry, position distance² + w²·‖R − R*‖_F².
    Tq = robot.fk_batch(table.Q)
    d = ((Tq[:, :3, 3] - T[:3, 3]) ** 2).sum(axis=1) + SEED_TABLE_ANGLE_WEIGHT**2 * (
        (Tq[:, :3, :3] - T[:3, :3]) ** 2).sum(axis=(1, 2))
    order = np.argsort(d)[:10]
    assert np.allclose(got, table.Q[order])


def test_numeric_without_seed_table_still_reaches_tolerance():
    robot = load_robot("panda")
    q = np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6])
    s = solve_ik_numeric(robot, robot.fk(q), seed=4, time_limit=0.5, seed_table=False)
    assert s.success
    dp, dr = pose_errors(robot.fk(s.configurations[0]), robot.fk(q))
    assert dp <= TOL and dr <= TOL


def test_numeric_starts_put_collision_free_first(panda_scene):
    from motionkit.planners.ik.nlp import numeric_starts

    robot, scene = panda_scene
    rng = np.random.default_rng(5)
    Q = robot.limits.sample(rng, 40)
    Q = Q[~scene.in_collision_batch(Q)][:6]
    for k, T in enumerate(robot.fk_batch(Q)):
        starts, free = numeric_starts(robot, T, scene=scene, seed=k, time_limit=0.05, count=2)
        assert starts is not None and len(starts) == len(free)
        truth = np.array([not scene.in_collision(q) for q in starts])
        assert np.array_equal(free, truth)
        assert not np.any(np.diff(free.astype(int)) > 0)  # free ones first
        dp, dr = pose_errors(robot.fk_batch(starts), T)
        assert dp.max() <= TOL and dr.max() <= TOL


def test_nlp_fallback_solver_runs_after_a_failed_primary(panda_scene):
    robot, scene = panda_scene
    T = robot.fk(np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6]))
    # One SQP iteration cannot converge: the Ipopt fallback must take over from the same guesses.
    s = solve_ik_nlp(robot, T, current=robot.home, scene=scene, restarts=0, solver="sqpmethod",
                     solver_options={"max_iter": 1}, fallback_solver="ipopt")
    assert not s.runs[0].success
    assert s.success and s.runs[-1].status.startswith("ipopt fallback")
    q = s.configurations[0]
    dp, dr = pose_errors(robot.fk(q), T)
    assert dp <= TOL and dr <= TOL and robot.limits.within(q) and not scene.in_collision(q)


def _chain_of(robot):
    from motionkit.planners.ik.numeric import _kinematics

    kin = _kinematics(robot)
    assert kin.chain is not None  # URDF arms with 1-DoF joints take the compiled path
    return kin.chain


def _chain_fk_jacobian(chain, q):
    from motionkit.planners.ik.numeric import _chain_pose_jacobian, _kernels

    _kernels()
    chain_f, chain_i = chain
    Rw, pw, J = np.empty((len(chain_f), 3, 3)), np.empty((len(chain_f), 3)), np.empty((6, len(q)))
    _chain_pose_jacobian(np.asarray(q, dtype=float), chain_f, chain_i, Rw, pw, J)
    return Rw[-1], pw[-1], J


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_compiled_chain_matches_pinocchio_fk_and_jacobian(name):
    robot = load_robot(name)
    chain = _chain_of(robot)
    for q in robot.limits.sample(np.random.default_rng(3), 20):
        R, p, J = _chain_fk_jacobian(chain, q)
        T = robot.fk(q)  # pinocchio forwardKinematics + updateFramePlacement
        assert np.allclose(R, T[:3, :3], atol=1e-12) and np.allclose(p, T[:3, 3], atol=1e-12)
        assert np.allclose(J, robot.jacobian(q), atol=1e-12)  # pinocchio LOCAL_WORLD_ALIGNED


def test_compiled_chain_handles_unaligned_and_prismatic_joints():
    import pinocchio as pin
    from motionkit.planners.ik.numeric import _pin_chain

    # A hand-built tree: an unaligned revolute, a prismatic, a branch off the path, an aligned revolute.
    model = pin.Model()
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    rot = pin.rpy.rpyToMatrix(0.3, -0.2, 0.7)
    j1 = model.addJoint(0, pin.JointModelRevoluteUnaligned(axis), pin.SE3(rot, np.array([0.1, 0.0, 0.3])), "j1")
    j2 = model.addJoint(j1, pin.JointModelPY(), pin.SE3(rot.T, np.array([0.0, 0.2, 0.1])), "j2")
    model.addJoint(j1, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.0])), "branch")
    j4 = model.addJoint(j2, pin.JointModelRZ(), pin.SE3(rot, np.array([0.3, -0.1, 0.0])), "j4")
    fid = model.addFrame(pin.Frame("tip", j4, 0, pin.SE3(rot.T, np.array([0.0, 0.0, 0.15])), pin.FrameType.OP_FRAME))
    data = model.createData()
    chain = _pin_chain(model, fid, model.nq)
    assert chain is not None
    for q in np.random.default_rng(4).uniform(-2.0, 2.0, size=(10, model.nq)):
        R, p, J = _chain_fk_jacobian(chain, q)
        pin.framesForwardKinematics(model, data, q)
        Jp = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(R, data.oMf[fid].rotation, atol=1e-12)
        assert np.allclose(p, data.oMf[fid].translation, atol=1e-12)
        assert np.allclose(J, Jp, atol=1e-12)
        assert np.all(J[:, 2] == 0.0)  # the branch joint does not move the tip


def test_compiled_log3_matches_scipy_rotation_vectors():
    from motionkit.planners.ik.numeric import _kernels
    from scipy.spatial.transform import Rotation

    _kernels()
    from motionkit.planners.ik.numeric import _log3_kernel

    rng = np.random.default_rng(6)
    axes = rng.normal(size=(40, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0.0, np.pi, 30), [0.0, 1e-9, 1e-4, 2.9, 3.0, np.pi - 1e-3, np.pi - 1e-7,
                                                         np.pi - 1e-10, 3.1, np.pi]])
    out = np.empty(3)
    for a, th in zip(axes, angles, strict=True):
        R = Rotation.from_rotvec(th * a).as_matrix()
        _log3_kernel(R, out)
        if th < np.pi - 1e-6:
            assert np.allclose(out, th * a, atol=1e-9)
        else:  # at π the sign of the axis is not defined by R: check exp(log R) = R
            assert abs(np.linalg.norm(out) - th) < 1e-6
            assert np.allclose(Rotation.from_rotvec(out).as_matrix(), R, atol=1e-6)


def test_compiled_cholesky_solve_matches_numpy():
    from motionkit.planners.ik.numeric import _kernels

    _kernels()
    from motionkit.planners.ik.numeric import _cholesky_solve

    rng = np.random.default_rng(7)
    for m in (3, 6):
        B = rng.normal(size=(m, 7))
        A = B @ B.T + 1e-3 * np.eye(m)
        b = rng.normal(size=m)
        work, x = np.zeros((6, 6)), np.zeros(6)
        work[:m, :m] = A
        assert _cholesky_solve(work, b, m, x)
        assert np.allclose(x[:m], np.linalg.solve(A, b), rtol=1e-9, atol=1e-12)
    work = np.zeros((6, 6))
    work[:3, :3] = np.diag([1.0, -1.0, 1.0])
    assert not _cholesky_solve(work, np.ones(3), 3, np.zeros(6))


class _PlainArm:
    """The same arm without ``pin_model``: the solver takes its pure-Python pose/Jacobian path."""

    def __init__(self, robot) -> None:
        self.robot, self.dof, self.limits = robot, robot.dof, robot.limits

    def fk(self, q):
        return self.robot.fk(q)

    def fk_batch(self, Q):
        return self.robot.fk_batch(Q)

    def jacobian(self, q):
        return self.robot.jacobian(q)


def test_compiled_and_python_paths_give_the_same_solutions():
    robot = load_robot("panda")
    plain = _PlainArm(robot)
    Q = robot.limits.sample(np.random.default_rng(8), 12)
    same = 0
    for k, T in enumerate(robot.fk_batch(Q)):
        a = solve_ik_numeric(robot, T, seed=k, time_limit=2.0)
        b = solve_ik_numeric(plain, T, seed=k, time_limit=2.0)
        assert a.success and b.success
        for q in (a.configurations[0], b.configurations[0]):
            dp, dr = pose_errors(robot.fk(q), T)
            assert dp <= TOL and dr <= TOL and robot.limits.within(q)
        # Same iteration on kinematics equal to ~1e-16: the same answer but for rare chaotic runs.
        same += a.restarts == b.restarts and np.abs(a.configurations[0] - b.configurations[0]).max() < 1e-6
    assert same >= 10


def test_numeric_cpu_clock_bounds_the_search_and_bad_clock_raises():
    robot = load_robot("panda")
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]  # out of reach: only the time limit ends the search
    s = solve_ik_numeric(robot, T, time_limit=0.02, max_restarts=10**6, clock="cpu")
    assert not s.success and s.timed_out and s.restarts > 0
    q = np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6])
    a = solve_ik_numeric(robot, robot.fk(q), seed=2, clock="cpu")
    b = solve_ik_numeric(robot, robot.fk(q), seed=2, clock="wall")
    assert a.success and np.array_equal(a.configurations, b.configurations)
    with pytest.raises(ValueError, match="clock"):
        solve_ik_numeric(robot, robot.fk(q), clock="sundial")


def _dh_arm_with_prismatic_joint():
    from motionkit.robots.dh import DHJoint, SerialChain
    from motionkit.robots.limits import JointLimits

    joints = (DHJoint(a=0.1, alpha=np.pi / 2, d=0.3, offset=0.2), DHJoint(a=0.4, alpha=0.3, theta=0.5, offset=0.1,
                                                                          prismatic=True),
              DHJoint(a=0.2, alpha=-np.pi / 2, d=0.05), DHJoint(alpha=np.pi / 2, d=0.25, offset=-0.4))
    base, tool = np.eye(4), np.eye(4)
    base[:3, :3] = _rotation(0.3, -0.1, 0.2)
    base[:3, 3] = [0.1, -0.2, 0.3]
    tool[:3, :3] = _rotation(-0.2, 0.4, 0.1)
    tool[:3, 3] = [0.0, 0.05, 0.1]
    limits = JointLimits.make([-2.5, 0.0, -2.5, -2.5], [2.5, 0.5, 2.5, 2.5])
    return SerialChain(name="dh4", joints=joints, limits=limits, home=np.zeros(4), base=base, tool=tool)


def _rotation(r: float, p: float, y: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", [r, p, y]).as_matrix()


@pytest.mark.parametrize("name", ["puma560", "planar3r", "dh4"])
def test_compiled_chain_matches_dh_fk_and_jacobian(name):
    robot = _dh_arm_with_prismatic_joint() if name == "dh4" else load_robot(name)
    chain = _chain_of(robot)
    for q in robot.limits.sample(np.random.default_rng(9), 20):
        R, p, J = _chain_fk_jacobian(chain, q)
        T = robot.fk(q)  # the chain's own DH walk
        assert np.allclose(R, T[:3, :3], atol=1e-12) and np.allclose(p, T[:3, 3], atol=1e-12)
        assert np.allclose(J, robot.jacobian(q), atol=1e-12)


def test_dh_chain_table_follows_a_replaced_tool():
    robot = _dh_arm_with_prismatic_joint()
    q = np.array([0.4, 0.2, -0.7, 1.1])
    s = solve_ik_numeric(robot, robot.fk(q), seed=0, time_limit=0.5, position_only=True)
    assert s.success
    tool = robot.tool.copy()
    tool[:3, 3] += [0.1, 0.0, 0.2]
    robot.tool = tool
    T = robot.fk(q)
    s = solve_ik_numeric(robot, T, seed=0, time_limit=0.5, position_only=True)
    assert s.success
    dp, _ = pose_errors(robot.fk(s.configurations[0]), T)
    assert dp <= TOL and robot.limits.within(s.configurations[0])
    assert np.allclose(_chain_fk_jacobian(_chain_of(robot), q)[1], T[:3, 3], atol=1e-12)


def test_the_seed_tables_sobol_points_are_scipys_and_cached_on_disk(tmp_path, monkeypatch):
    """Truth: ``scipy.stats.qmc`` itself; the cached file is read back (a fresh interpreter then
    solves IK without importing scipy.stats), and a damaged entry is recomputed."""
    import subprocess
    import sys

    from motionkit.planners.ik.numeric import sobol_unit_points
    from scipy.stats import qmc

    monkeypatch.setenv("MOTIONKIT_CACHE_DIR", str(tmp_path))
    want = qmc.Sobol(d=7, scramble=True, seed=7).random(8192)
    np.testing.assert_array_equal(sobol_unit_points(7, 8192, 7), want)
    (entry,) = (tmp_path / "seed_tables").iterdir()
    np.testing.assert_array_equal(np.load(entry), want)
    np.testing.assert_array_equal(sobol_unit_points(7, 8192, 7), want)  # from the file
    entry.write_bytes(b"not an array")
    np.testing.assert_array_equal(sobol_unit_points(7, 8192, 7), want)
    code = ("import sys\nfrom motionkit.robots.catalog import load_robot\n"
            "from motionkit.planners.ik.numeric import solve_ik_numeric\n"
            "r = load_robot('panda')\nq = np.array(r.home) + 0.1\n"
            "s = solve_ik_numeric(r, r.fk(q), time_limit=5.0)\nprint(s.success, 'scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", "import numpy as np\n" + code], capture_output=True, text=True,
                         check=True, env={**__import__("os").environ, "MOTIONKIT_CACHE_DIR": str(tmp_path)})
    assert out.stdout.split() == ["True", "False"]
