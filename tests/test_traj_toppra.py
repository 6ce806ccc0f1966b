"""TOPP-RA wrapper: exact composition against toppra's own output, overshoot repair, failure handling."""

import numpy as np
import pytest
from motionkit.planners.trajectory import TrajectoryError, TrajectoryProblem, verify_trajectory
from motionkit.planners.trajectory.piecewise import PiecewisePolynomial
from motionkit.planners.trajectory.toppra_param import toppra_parameterize
from motionkit.robots.limits import JointLimits

W = np.random.default_rng(2).uniform(-1.5, 1.5, (5, 6))


def _limits(v=1.0, a=2.0, j=np.inf):
    inf = np.full(6, np.inf)
    return JointLimits.make(-inf, inf, np.full(6, v), np.full(6, a), np.full(6, j))


def _toppra_reference(gridpoints):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    path = ta.SplineInterpolator(ss, W, bc_type="clamped")
    acc = constraint.JointAccelerationConstraint(
        np.full(6, 2.0), discretization_scheme=constraint.DiscretizationType.Interpolation
    )
    grid = np.unique(np.concatenate([np.linspace(0, ss[-1], gridpoints), ss]))
    inst = algo.TOPPRA(
        [constraint.JointVelocityConstraint(np.full(6, 1.0)), acc],
        path,
        gridpoints=grid,
        parametrizer="ParametrizeConstAccel",
    )
    return inst.compute_trajectory(0, 0)


def test_composition_matches_toppra_const_accel_output():
    # No repair: compare our exact degree-6 pieces with toppra's own ParametrizeConstAccel trajectory.
    ref = _toppra_reference(100)
    res = toppra_parameterize(W, 1.0, 2.0, gridpoints=100, repair="time_scaling", safety=0.0)
    lam = res.trajectory.duration / ref.duration
    ts = np.linspace(0.0, ref.duration, 997)
    ours = res.trajectory
    np.testing.assert_allclose(ours.evaluate(ts * lam), ref(ts), atol=1e-6)
    np.testing.assert_allclose(ours.evaluate(ts * lam, 1) * lam, ref(ts, 1), atol=1e-5)


def test_raw_toppra_overshoots_and_the_wrapper_repairs_it():
    ref = _toppra_reference(100)
    ts = np.linspace(0.0, ref.duration, 100001)
    raw_ratio = max(np.max(np.abs(ref(ts, 1))) / 1.0, np.max(np.abs(ref(ts, 2))) / 2.0)
    assert raw_ratio > 1.0  # toppra alone breaks a limit between gridpoints on this case
    res = toppra_parameterize(W, 1.0, 2.0, gridpoints=100)
    rep = verify_trajectory(
        res.trajectory, _limits(), vias=W, via_times=res.waypoint_times, via_tolerance=1e-9
    )
    assert rep.within_limits, rep.violations
    assert 0.0 <= res.margin < 1e-3
    assert res.scaling == pytest.approx(1.0 / (res.trajectory.duration / ref.duration), rel=1e-6)


def test_resolve_repair_also_meets_limits():
    res = toppra_parameterize(W, 1.0, 2.0, gridpoints=60, repair="resolve", safety=0.002)
    rep = verify_trajectory(res.trajectory, _limits(), vias=W, via_times=res.waypoint_times)
    assert rep.within_limits and res.attempts >= 1


def test_path_extrema_equal_generic_polynomial_extrema():
    res = toppra_parameterize(W, 1.0, 2.0, gridpoints=80)
    fresh = PiecewisePolynomial(res.trajectory.breaks, res.trajectory.coeffs)
    for order in (0, 1, 2):
        a = res.trajectory.extrema(order)
        b = fresh.extrema(order)
        np.testing.assert_allclose(a[0], b[0], atol=1e-12)
        np.testing.assert_allclose(a[1], b[1], atol=1e-12)


def test_planner_reports_toppra_failure(monkeypatch):
    import toppra.algorithm as algo
    from motionkit.planners import get_planner

    monkeypatch.setattr(algo.TOPPRA, "compute_parameterization", lambda self, a, b: (None, None, None))
    r = get_planner("traj.toppra").solve(TrajectoryProblem(W, _limits()))
    assert r.status.value == "failed" and "no parameterization" in r.message


def test_toppra_planner_refuses_jerk_limits_and_bad_input():
    from motionkit.planners import get_planner

    r = get_planner("traj.toppra").solve(TrajectoryProblem(W, _limits(j=10.0)))
    assert r.status.value == "failed" and "jerk" in r.message
    with pytest.raises(TrajectoryError):
        toppra_parameterize(np.array([[0.0, 0.0], [0.0, 0.0]]), 1.0, 1.0)


def test_toppra_is_imported_without_matplotlib_and_its_plt_still_works():
    """toppra's plotting import is deferred (``toppra_param._toppra_algorithm``). Truth: a fresh
    interpreter's ``sys.modules`` after a TOPP-RA solve, and toppra's own ``plt`` drawing a figure."""
    import subprocess
    import sys

    code = """
import sys
import numpy as np
from motionkit.planners.trajectory import toppra_parameterize
res = toppra_parameterize(np.array([[0.0, 0.0], [1.0, 0.5], [1.5, -0.5]]), [1.0, 1.0], [2.0, 2.0])
assert res.trajectory.duration > 0
print("matplotlib" in sys.modules, "matplotlib.pyplot" in sys.modules)
import matplotlib
matplotlib.use("Agg")
import toppra.algorithm.algorithm as alg
fig = alg.plt.figure()
import matplotlib.pyplot as plt
print(type(fig).__name__, alg.plt.gcf() is plt.gcf(), type(sys.modules["matplotlib.pyplot"]).__name__)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "Figure", "True", "module"]
