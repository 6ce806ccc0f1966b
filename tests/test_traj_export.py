"""The ROS 2 ``trajectory_msgs/JointTrajectory`` export: exact time split, round trip, samples.

Truths: the time split against exact decimal arithmetic (``decimal.Decimal`` of the float,
rounded half-even to 1 ns); the points against the pieces' polynomials evaluated here with
``numpy.polynomial`` (not through ``PiecewisePolynomial``).
"""

from __future__ import annotations

from decimal import ROUND_HALF_EVEN, Decimal

import numpy as np
import pytest
import yaml
from motionkit.planners.trajectory import JointTrajectoryMsg, PiecewisePolynomial, joint_trajectory_of
from motionkit.planners.trajectory.export import duration_msg, duration_seconds

# two cubic pieces of a 2-joint trajectory starting at t = 0.5 s (ascending local powers)
BREAKS = np.array([0.5, 1.2, 2.0])
COEFFS = np.array(
    [
        [[0.1, -0.3], [0.0, 0.2], [1.5, -0.4], [-0.7, 0.25]],
        [[0.0, 0.0], [0.3, -0.1], [-0.2, 0.6], [0.05, -0.3]],
    ]
)
NAMES = ("shoulder", "elbow")


def _exact_ns(t: float) -> int:
    return int((Decimal(t) * 10**9).to_integral_value(rounding=ROUND_HALF_EVEN))


def _closed_form(t_abs: np.ndarray, order: int) -> np.ndarray:
    """Derivative ``order`` of the pieces at absolute times, evaluated piece by piece."""
    out = np.zeros((len(t_abs), 2))
    for i, t in enumerate(t_abs):
        k = min(int(np.searchsorted(BREAKS, t, side="right")) - 1, len(COEFFS) - 1)
        for j in range(2):
            p = np.polynomial.Polynomial(COEFFS[k, :, j]).deriv(order)
            out[i, j] = p(t - BREAKS[k])
    return out


@pytest.mark.parametrize(
    ("t", "sec", "nanosec"),
    [
        (0.0, 0, 0),
        (1.5, 1, 500_000_000),
        (0.07, 0, 70_000_000),  # 0.07 is 0.070000000000000006661... in binary
        (2.9999999996, 3, 0),  # rounds up into the next second
        (1e-10, 0, 0),
        (123456.000000001, 123456, 1),
        (-0.5, -1, 500_000_000),  # ROS 2 Duration: negative sec, nanosec in [0, 1e9)
    ],
)
def test_duration_split_known_values(t, sec, nanosec):
    msg = duration_msg(t)
    assert msg == {"sec": sec, "nanosec": nanosec}
    assert type(msg["sec"]) is int and type(msg["nanosec"]) is int


def test_duration_split_is_exact_to_the_nanosecond():
    rng = np.random.default_rng(3)
    for t in np.concatenate([rng.uniform(0, 10, 2000), rng.uniform(0, 1e5, 500), np.arange(0, 5, 0.01)]):
        msg = duration_msg(float(t))
        assert 0 <= msg["nanosec"] < 10**9
        assert msg["sec"] * 10**9 + msg["nanosec"] == _exact_ns(float(t))
        assert abs(Decimal(duration_seconds(msg)) - Decimal(float(t))) <= Decimal("0.5e-9") + Decimal(1e-15) * abs(
            Decimal(float(t))
        )
    with pytest.raises(ValueError, match="finite"):
        duration_msg(float("nan"))


def test_points_equal_the_trajectory_at_their_times():
    traj = PiecewisePolynomial(BREAKS, COEFFS)
    msg = JointTrajectoryMsg.from_polynomial(traj, NAMES, period=0.013)
    t = msg.times
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert abs(t[-1] - 1.5) <= 0.5e-9  # the end time (duration 1.5 s) is included
    assert len(t) == int(np.floor(1.5 / 0.013)) + 2
    for order, values in enumerate((msg.positions, msg.velocities, msg.accelerations)):
        np.testing.assert_allclose(values, _closed_form(BREAKS[0] + t, order), rtol=0, atol=1e-12)


def test_yaml_round_trip_is_exact(tmp_path):
    traj = PiecewisePolynomial(BREAKS, COEFFS)
    msg = JointTrajectoryMsg.from_polynomial(traj, NAMES, period=0.05)
    path = msg.write_yaml(tmp_path / "traj.yaml")
    data = yaml.safe_load(path.read_text())
    assert list(data) == ["header", "joint_names", "points"]
    assert data["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert data["joint_names"] == list(NAMES)
    point = data["points"][3]
    assert set(point) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    assert point["time_from_start"] == {"sec": 0, "nanosec": 150_000_000}
    stamps = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in data["points"]]
    assert stamps == sorted(set(stamps))  # strictly increasing
    back = JointTrajectoryMsg.from_msg(data)
    assert back.joint_names == NAMES
    for a, b in ((back.times, msg.times), (back.positions, msg.positions), (back.velocities, msg.velocities),
                 (back.accelerations, msg.accelerations)):
        assert np.array_equal(a, b)  # floats written as their shortest round-trip repr


def test_from_a_result_solution():
    traj = PiecewisePolynomial(BREAKS, COEFFS)
    t, q, qd, qdd = traj.sample(0.1)
    timed_path = {"path": q[[0, -1]], "time_parameterized": True, "times": t, "positions": q,
                  "velocities": qd, "accelerations": qdd}
    msg = joint_trajectory_of(timed_path, NAMES)
    np.testing.assert_allclose(msg.times, t - 0.5, atol=0.5e-9)
    assert np.array_equal(msg.positions, q)
    trajectory = {"period_s": 0.1, "times": t, "positions": q, "breaks": traj.breaks, "coefficients": traj.coeffs}
    msg2 = joint_trajectory_of(trajectory, NAMES)
    np.testing.assert_allclose(msg2.positions, q, atol=1e-12)
    assert joint_trajectory_of({"path": q, "time_parameterized": False}, NAMES) is None


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match=r"positions must be \(N, dof\)"):
        JointTrajectoryMsg(NAMES, [0.0, 1.0], np.zeros((2, 3)), np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="non-decreasing"):
        JointTrajectoryMsg(NAMES, [0.0, -1.0], np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        JointTrajectoryMsg(NAMES, [0.0], np.full((1, 2), np.nan), np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="joint names"):
        JointTrajectoryMsg.from_polynomial(PiecewisePolynomial(BREAKS, COEFFS), ("one",))
