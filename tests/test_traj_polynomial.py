"""Polynomial and LSPB trajectories against textbook values and closed forms (Craig ch. 7)."""

import numpy as np
import pytest
from motionkit.planners.trajectory import (
    LSPBInfeasibleError,
    PiecewisePolynomial,
    cubic,
    cubic_coefficients,
    cubic_spline,
    cubic_through_vias,
    heuristic_via_velocities,
    lspb,
    lspb_blend_time,
    lspb_min_time,
    lspb_straight_line,
    lspb_through_vias,
    quintic,
    quintic_through_vias,
)


def test_craig_example_7_1_coefficients():
    # Craig, Example 7.1: 15 deg -> 75 deg in 3 s, rest to rest.
    c = cubic_coefficients(15.0, 75.0, 3.0)[:, 0]
    assert c[0] == pytest.approx(15.0, abs=1e-12)
    assert c[1] == pytest.approx(0.0, abs=1e-12)
    assert c[2] == pytest.approx(20.0, abs=1e-12)
    assert c[3] == pytest.approx(-4.44, abs=5e-3)
    assert c[3] == pytest.approx(-40.0 / 9.0, abs=1e-12)


def test_cubic_boundary_conditions():
    rng = np.random.default_rng(0)
    q0, qf, v0, vf = rng.normal(size=(4, 5))
    tf = 1.7
    tr = cubic(q0, qf, tf, v0, vf)
    np.testing.assert_allclose(tr.evaluate(0.0), q0, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(tf), qf, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(0.0, 1), v0, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(tf, 1), vf, atol=1e-12)


def test_quintic_boundary_conditions():
    rng = np.random.default_rng(1)
    q0, qf, v0, vf, a0, af = rng.normal(size=(6, 4))
    tf = 2.3
    tr = quintic(q0, qf, tf, v0, vf, a0, af)
    for t, q, v, a in ((0.0, q0, v0, a0), (tf, qf, vf, af)):
        np.testing.assert_allclose(tr.evaluate(t), q, atol=1e-12)
        np.testing.assert_allclose(tr.evaluate(t, 1), v, atol=1e-12)
        np.testing.assert_allclose(tr.evaluate(t, 2), a, atol=1e-12)


def test_quintic_rest_to_rest_peaks_match_closed_form():
    # Rest-to-rest quintic: peak velocity 15d/(8T) at T/2, peak acceleration 10d/(sqrt(3) T^2).
    d, T = 1.3, 2.0
    tr = quintic([0.0], [d], T)
    vmax, tv = tr.max_abs(1)
    amax, _ = tr.max_abs(2)
    assert vmax[0] == pytest.approx(15 * d / (8 * T), rel=1e-12)
    assert tv[0] == pytest.approx(T / 2, abs=1e-9)
    assert amax[0] == pytest.approx(10 * d / (np.sqrt(3) * T**2), rel=1e-12)


def test_cubic_spline_is_c2_at_vias_and_interpolates():
    rng = np.random.default_rng(2)
    P = rng.uniform(-1, 1, (6, 3))
    T = np.cumsum(rng.uniform(0.5, 1.5, 6)) - 0.5
    v0, v1 = rng.normal(size=(2, 3))
    tr = cubic_spline(P, T, v0, v1)
    np.testing.assert_allclose(tr.evaluate(T), P, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(T[0], 1), v0, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(T[-1], 1), v1, atol=1e-12)
    for order in (0, 1, 2):
        assert np.max(tr.jumps(order)) < 1e-11
    # Jerk does jump: a C2 cubic spline is not C3 in general.
    assert np.max(tr.jumps(3)) > 1e-3


def test_heuristic_via_velocities_follow_craig():
    P = np.array([[0.0], [1.0], [3.0], [2.0], [2.5]])
    T = np.array([0.0, 1.0, 2.0, 3.0, 5.0])
    V = heuristic_via_velocities(P, T)
    # slopes 1, 2, -1, 0.25: mean where the sign is kept, zero where it changes.
    np.testing.assert_allclose(V[:, 0], [0.0, 1.5, 0.0, 0.0, 0.0])
    tr = cubic_through_vias(P, T)
    np.testing.assert_allclose(tr.evaluate(T), P, atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(T, 1), V, atol=1e-12)
    assert np.max(tr.jumps(1)) < 1e-12


def test_quintic_through_vias_is_c2():
    P = np.array([[0.0, 1.0], [1.0, 0.5], [0.5, 0.0], [2.0, 1.0]])
    T = np.array([0.0, 1.0, 2.5, 3.0])
    tr = quintic_through_vias(P, T)
    np.testing.assert_allclose(tr.evaluate(T), P, atol=1e-12)
    for order in (0, 1, 2):
        assert np.max(tr.jumps(order)) < 1e-11


def test_lspb_blend_time_matches_closed_form():
    q0, qf, tf, a = 0.2, 1.4, 2.0, 2.5
    tb_closed = tf / 2 - np.sqrt(a**2 * tf**2 - 4 * a * (qf - q0)) / (2 * a)
    assert lspb_blend_time(q0, qf, tf, a) == pytest.approx(tb_closed, abs=1e-15)
    tr = lspb([q0], [qf], tf, acceleration=a)
    np.testing.assert_allclose(tr.breaks, [0.0, tb_closed, tf - tb_closed, tf], atol=1e-12)
    # Linear part at a*tb, end at rest at qf, continuous position and velocity.
    assert tr.evaluate(tf / 2, 1)[0] == pytest.approx(a * tb_closed, rel=1e-12)
    assert tr.evaluate(tf)[0] == pytest.approx(qf, abs=1e-12)
    assert tr.evaluate(tf, 1)[0] == pytest.approx(0.0, abs=1e-12)
    assert np.max(tr.jumps(0)) < 1e-12 and np.max(tr.jumps(1)) < 1e-12
    assert tr.max_abs(2)[0][0] == pytest.approx(a, rel=1e-12)


def test_lspb_infeasible_is_refused_with_condition_named():
    # 4|qf - q0|/tf^2 = 4 > 3.
    with pytest.raises(LSPBInfeasibleError) as err:
        lspb([0.0], [1.0], 1.0, acceleration=3.0)
    assert err.value.condition == "|acceleration| >= 4*|qf - q0|/tf^2"
    assert "4*|qf-q0|/tf^2" in str(err.value)
    # At the boundary it is feasible: a pure parabolic (bang-bang) profile, tb = tf/2.
    tr = lspb([0.0], [1.0], 1.0, acceleration=4.0)
    assert tr.evaluate(0.5, 1)[0] == pytest.approx(2.0, rel=1e-9)


def test_lspb_min_time_is_the_trapezoid():
    d, v, a = 3.0, 1.0, 2.0
    tr = lspb_min_time([0.0, 0.0], [d, 0.3], v, a)
    assert tr.duration == pytest.approx(d / v + v / a, abs=1e-12)
    assert tr.max_abs(1)[0][0] == pytest.approx(v, rel=1e-12)
    assert tr.max_abs(2)[0][0] == pytest.approx(a, rel=1e-12)
    np.testing.assert_allclose(tr.evaluate(tr.t_end), [d, 0.3], atol=1e-12)


def test_straight_line_trapezoid_stays_on_the_segment_at_the_tightest_limit():
    q0, qf = np.array([0.2, -1.0, 0.5]), np.array([1.4, 0.6, 0.5])
    v, a = np.array([1.0, 2.0, 1.0]), np.array([3.0, 1.5, 2.0])
    tr = lspb_straight_line(q0, qf, v, a)
    d = np.abs(qf - q0)
    vs, acc = min(v[:2] / d[:2]), min(a[:2] / d[:2])  # joint 3 does not move
    # Closed form of the scalar trapezoid over s in [0, 1].
    tf = 1 / vs + vs / acc if vs * vs / acc <= 1 else 2 / np.sqrt(acc)
    assert tr.duration == pytest.approx(tf, rel=1e-8)
    t = np.linspace(tr.t_start, tr.t_end, 501)
    Q = np.array([tr.evaluate(x) for x in t])
    s = (Q[:, 0] - q0[0]) / (qf[0] - q0[0])
    np.testing.assert_allclose(Q, q0 + s[:, None] * (qf - q0), atol=1e-12)  # on the segment
    assert np.all(np.diff(s) >= -1e-12)
    vel, accel = tr.max_abs(1)[0], tr.max_abs(2)[0]
    assert np.all(vel <= v) and np.all(accel <= a)
    assert max(vel / v) == pytest.approx(1.0, abs=1e-6) or max(accel / a) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(tr.evaluate(tr.t_end), qf, atol=1e-12)
    # A short segment never reaches the velocity limit: the triangular profile.
    short = lspb_straight_line(q0, q0 + 0.01 * (qf - q0), v, a)
    assert short.duration == pytest.approx(2 / np.sqrt(min(a[:2] / (0.01 * d[:2]))), rel=1e-8)


def test_straight_line_trapezoid_is_what_toppra_finds_on_a_segment():
    from motionkit.planners.trajectory.toppra_param import toppra_parameterize

    q0, qf = np.array([0.0, 0.3, -0.2, 1.0]), np.array([1.2, -0.4, 0.6, 1.5])
    v, a = np.array([2.0, 1.5, 2.5, 3.0]), np.array([5.0, 4.0, 6.0, 8.0])
    ours = lspb_straight_line(q0, qf, v, a).duration
    toppra = toppra_parameterize(np.vstack([q0, qf]), v, a, gridpoints=400).trajectory.duration
    # TOPP-RA's grid makes it a little slower, never faster than the optimum.
    assert ours <= toppra <= ours * 1.02


def test_multi_segment_lspb_craig_first_last_segments():
    P = np.array([[0.0], [1.0], [0.5], [2.0]])
    td = np.array([1.0, 1.0, 1.5])
    acc = 10.0
    tr, times, passed = lspb_through_vias(P, td, acc)
    # First blend (Craig 7.3): t1 = td - sqrt(td^2 - 2 d / a), velocity d/(td - t1/2).
    t1 = 1.0 - np.sqrt(1.0 - 2.0 * 1.0 / acc)
    v12 = 1.0 / (1.0 - t1 / 2)
    assert tr.evaluate(t1 + 1e-3, 1)[0] == pytest.approx(v12, rel=1e-12)
    # Last blend: tn = td - sqrt(td^2 + 2 d / a_n) with a_n = sign(q_{n-1} - q_n)|a|.
    d = 2.0 - 0.5
    tn = 1.5 - np.sqrt(1.5**2 + 2 * d / (-acc))
    assert tr.evaluate(times[-1] - tn - 1e-3, 1)[0] == pytest.approx(d / (1.5 - tn / 2), rel=1e-12)
    assert tr.evaluate(times[-1])[0] == pytest.approx(2.0, abs=1e-12)
    assert np.max(tr.jumps(0)) < 1e-12 and np.max(tr.jumps(1)) < 1e-12
    assert not passed[1:-1].any()  # blends round the vias


def test_lspb_pseudo_vias_pass_exactly():
    P = np.array([[0.0, 0.0], [0.6, 0.3], [0.3, 0.9], [1.2, 0.9], [1.5, 0.0]])
    tr, times, passed = lspb_through_vias(P, np.ones(4), 30.0, pseudo_vias=True)
    assert passed.all()
    np.testing.assert_allclose(tr.evaluate(times), P, atol=1e-12)
    assert np.max(tr.jumps(1)) < 1e-12


def test_time_scaling_scales_derivatives():
    tr = quintic([0.0, 1.0], [1.0, -1.0], 1.0)
    s = tr.time_scaled(2.0)
    assert s.duration == pytest.approx(2.0)
    np.testing.assert_allclose(s.evaluate(1.0, 1), tr.evaluate(0.5, 1) / 2.0, atol=1e-12)
    np.testing.assert_allclose(s.evaluate(1.3, 3), tr.evaluate(0.65, 3) / 8.0, atol=1e-12)


def test_analytic_extrema_bound_dense_sampling():
    rng = np.random.default_rng(3)
    breaks = np.cumsum(np.concatenate([[0.0], rng.uniform(0.2, 1.0, 7)]))
    tr = PiecewisePolynomial(breaks, rng.normal(size=(7, 6, 4)))
    t = np.linspace(breaks[0], breaks[-1], 200001)
    dt = t[1] - t[0]
    for order in range(4):
        exact, _ = tr.max_abs(order)
        dense = np.max(np.abs(tr.evaluate(t, order)), axis=0)
        slope = np.max(np.abs(tr.evaluate(t, order + 1)), axis=0)
        # Never below a sample, and above the best sample by at most dt * max|next derivative|.
        assert np.all(exact >= dense - 1e-12)
        assert np.all(exact - dense <= dt * slope + 1e-12)


def test_real_roots_match_numpy_roots():
    from motionkit.planners.trajectory.piecewise import real_roots_in

    rng = np.random.default_rng(4)
    for deg in (1, 2, 3, 4, 5, 6):
        C = rng.normal(size=(300, deg + 1))
        lo, hi = np.full(300, -1.5), np.full(300, 2.0)
        mine = real_roots_in(C, lo, hi)
        for i in range(300):
            ref = np.roots(C[i, ::-1])
            ref = np.sort(ref[(np.abs(ref.imag) < 1e-7) & (ref.real > -1.5) & (ref.real < 2.0)].real)
            got = np.sort(mine[i][~np.isnan(mine[i])])
            assert got.shape == ref.shape, (deg, i, got, ref)
            np.testing.assert_allclose(got, ref, atol=1e-7)


def test_analytic_extrema_of_degree_seven_pieces():
    rng = np.random.default_rng(5)
    breaks = np.cumsum(np.concatenate([[0.0], rng.uniform(0.5, 1.0, 5)]))
    tr = PiecewisePolynomial(breaks, rng.normal(size=(5, 8, 3)))
    t = np.linspace(breaks[0], breaks[-1], 400001)
    dt = t[1] - t[0]
    for order in range(4):
        exact, _ = tr.max_abs(order)
        dense = np.max(np.abs(tr.evaluate(t, order)), axis=0)
        slope = np.max(np.abs(tr.evaluate(t, order + 1)), axis=0)
        assert np.all(exact >= dense - 1e-12)
        assert np.all(exact - dense <= dt * slope + 1e-12)
