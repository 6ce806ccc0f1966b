"""Trajectory benchmark (issue 4): 6 joints through 5 waypoints, every method side by side.

    python bench/trajectory.py           # median of 20 runs per row (about 1 min)
    python bench/trajectory.py --runs 5  # quicker

Case: waypoints ``numpy.random.default_rng(2).uniform(-1.5, 1.5, (5, 6))``, v = 1 rad/s,
a = 2 rad/s², j = 10 rad/s³ for the jerk-limited rows. Every row of ours is checked by the
one verifier (exact extrema of the polynomial pieces + 1 kHz samples). "compute ms" is the
median wall time of the method itself (for traj.toppra: TOPP-RA, exact composition and the
overshoot repair; for the polynomial/LSPB rows: construction, time fitting and sampling at
100 Hz), "verify ms" the median time of the full verifier, "total ms" their sum. The raw
toppra row samples toppra's own output densely (10 kHz); "viol" there counts joints over
their velocity or acceleration limit on those samples. The blend rows
use the default deterministic budget (400 Ruckig calls with jerk limits, 2000 without).
Rows for roboticstoolbox-python / pyroboplan are printed only when they are importable.
Timings depend on the machine's load; the load average is printed.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import time

import numpy as np
from motionkit.planners.trajectory import (
    RateLimits,
    blend_through_vias,
    cubic_spline,
    cubic_through_vias,
    lspb_through_vias,
    quintic_through_vias,
    stop_at_vias,
    verify_trajectory,
)
from motionkit.planners.trajectory.lspb import fit_lspb_through_vias
from motionkit.planners.trajectory.min_jerk import min_jerk_through_vias
from motionkit.planners.trajectory.min_time import min_time_through_vias
from motionkit.planners.trajectory.planners import _scale_factor
from motionkit.planners.trajectory.problem import TrajectoryProblem
from motionkit.planners.trajectory.toppra_param import toppra_parameterize
from motionkit.robots.limits import JointLimits

W = np.random.default_rng(2).uniform(-1.5, 1.5, (5, 6))
N = 6
V, A, J = 1.0, 2.0, 10.0


def limits(jerk: float) -> JointLimits:
    inf = np.full(N, np.inf)
    return JointLimits.make(-inf, inf, np.full(N, V), np.full(N, A), np.full(N, jerk))


def timed(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) * 1e3, out


def verified(traj, via_times, jerk: float, tol: float, runs: int):
    return timed(
        lambda: verify_trajectory(traj, limits(jerk), vias=W, via_times=via_times, via_tolerance=tol), runs
    )[::-1]


def raw_toppra(gridpoints: int = 100):
    """toppra exactly as its docs suggest: spline path, Interpolation, ConstAccel; no verification."""
    import logging

    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    path = ta.SplineInterpolator(ss, W, bc_type="clamped")
    pc_vel = constraint.JointVelocityConstraint(np.full(N, V))
    pc_acc = constraint.JointAccelerationConstraint(
        np.full(N, A), discretization_scheme=constraint.DiscretizationType.Interpolation
    )
    inst = algo.TOPPRA(
        [pc_vel, pc_acc],
        path,
        gridpoints=np.linspace(0, ss[-1], gridpoints),
        parametrizer="ParametrizeConstAccel",
    )
    return inst.compute_trajectory(0, 0)


def _mstraj_row(W: np.ndarray, V: float, A: float, repeats: int) -> tuple:
    """roboticstoolbox-python's multi-segment ``mstraj`` on the same case (tacc = v/a, qdmax = v).

    Its output is sampled positions only; rates are measured by finite differences at 1 kHz.
    """
    import time as _time

    from roboticstoolbox import mstraj

    dt = 1e-3
    times = []
    for _ in range(repeats):
        t0 = _time.perf_counter()
        out = mstraj(W[1:], dt=dt, tacc=V / A, qdmax=V, q0=W[0])
        times.append(_time.perf_counter() - t0)
    q = np.asarray(out.q)
    qd = np.diff(q, axis=0) / dt
    qdd = np.diff(qd, axis=0) / dt
    dev = max(float(np.min(np.linalg.norm(q - w, axis=1))) for w in W)
    n_bad = int(((np.abs(qd).max(axis=0) > V * 1.001) | (np.abs(qdd).max(axis=0) > A * 1.001)).sum())
    rep = (float(np.abs(qd).max() / V), float(np.abs(qdd).max() / A), dev, n_bad)
    return ("roboticstoolbox-python mstraj (tacc = v/a)", float(len(q) * dt), 1e3 * float(np.median(times)),
            None, rep, None, "ref 9.14 s, 1.32x v, 6.9x a")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    R = args.runs
    rows = []

    def add(name, jerk, fn, tol=1e-6, target=""):
        ms, (traj, vt) = timed(fn, R)
        rep, vms = verified(traj, vt, jerk, tol, R)
        rows.append((name, traj.duration, ms, vms, rep, jerk, target))

    # Raw toppra (reference, unverified): dense sampling of its own output.
    ms, tr = timed(raw_toppra, R)
    ts = np.linspace(0.0, tr.duration, int(tr.duration * 10000) + 1)
    qd, qdd = tr(ts, 1), tr(ts, 2)
    via_dev = max(np.min(np.linalg.norm(tr(ts) - w, axis=1)) for w in W)
    rows.append(
        (
            "toppra 0.6.10 raw (spline, 100 gp, no check)",
            tr.duration,
            ms,
            None,
            (
                np.max(np.abs(qd)) / V,
                np.max(np.abs(qdd)) / A,
                via_dev,
                # joints over a limit somewhere on the 10 kHz samples (velocity + acceleration)
                int(np.sum(np.max(np.abs(qd), axis=0) > V) + np.sum(np.max(np.abs(qdd), axis=0) > A)),
            ),
            np.inf,
            "ref 10.0 s",
        )
    )

    add(
        "traj.toppra (100 gp, verified + repaired)",
        np.inf,
        lambda: (lambda r: (r.trajectory, r.waypoint_times))(toppra_parameterize(W, V, A, gridpoints=100)),
        target="<= 5 ms",
    )
    add(
        "traj.stop_at_vias (Ruckig, v/a)",
        np.inf,
        lambda: stop_at_vias(RateLimits.make(N, V, A, np.inf), W),
        target="9.38 s",
    )
    add(
        "traj.ruckig_blend exact (v/a)",
        np.inf,
        lambda: blend_through_vias(RateLimits.make(N, V, A, np.inf), W)[:2],
        target="<= 8.8 s",
    )
    add(
        "traj.ruckig_blend tol 0.01 rad (v/a)",
        np.inf,
        lambda: blend_through_vias(RateLimits.make(N, V, A, np.inf), W, tolerance=0.00999)[:2],
        tol=0.01,
        target="<= 8.8 s",
    )
    prob_va = TrajectoryProblem(W, limits(np.inf))

    def spline_fit():
        T = np.concatenate([[0.0], np.cumsum(np.ones(4) * 2.0)])
        tr = cubic_spline(W, T)
        lam = _scale_factor(tr, prob_va, "fit")
        tr = tr.time_scaled(lam)
        tr.sample(0.01)
        return tr, T * lam

    add("cubic spline, time-scaled to fit (build+100 Hz)", np.inf, spline_fit, target="<= 1 ms")

    def lspb_fit():
        tr, T, _, _ = fit_lspb_through_vias(W, V, A, pseudo_vias=True, pseudo_fraction=0.2)
        tr.sample(0.01)
        return tr, T

    add("LSPB + pseudo-vias, stretched to fit (build+100 Hz)", np.inf, lspb_fit, target="<= 1 ms")
    stop_j = stop_at_vias(RateLimits.make(N, V, A, J), W)[0].duration
    add(
        "traj.stop_at_vias (Ruckig, v/a/j)",
        J,
        lambda: stop_at_vias(RateLimits.make(N, V, A, J), W),
        target="10.18 s",
    )
    add(
        "traj.ruckig_blend exact (v/a/j)",
        J,
        lambda: blend_through_vias(RateLimits.make(N, V, A, J), W)[:2],
        target=f"<= {0.9 * stop_j:.2f} s, <= 20 ms",
    )
    add(
        "traj.ruckig_blend tol 0.01 rad (v/a/j)",
        J,
        lambda: blend_through_vias(RateLimits.make(N, V, A, J), W, tolerance=0.00999)[:2],
        tol=0.01,
    )
    add(
        "traj.min_jerk (HiGHS LP bisection on time, HiGHS QP shape)",
        J,
        lambda: (lambda r: (r.trajectory, r.via_times))(min_jerk_through_vias(W, limits(J))),
    )
    warm, warm_t, _ = blend_through_vias(RateLimits.make(N, V, A, J), W)
    add(
        "traj.min_time (casadi/Ipopt, 24/segment, warm)",
        J,
        lambda: (lambda r: (r.trajectory, r.via_times))(
            min_time_through_vias(W, limits(J), warm, warm_t, intervals=24)
        ),
    )

    if importlib.util.find_spec("roboticstoolbox") is not None:
        rows.append(_mstraj_row(W, V, A, R))
    for mod, label in (("roboticstoolbox", "roboticstoolbox-python mstraj"), ("pyroboplan", "pyroboplan")):
        if importlib.util.find_spec(mod) is None:
            rows.append((f"{label}: not installed (bench extra)", None, None, None, None, None, ""))

    header = (
        f"{'method':50s} {'duration s':>10s} {'compute ms':>10s} {'verify ms':>9s} {'total ms':>8s} "
        f"{'max|qd|/v':>9s} {'max|qdd|/a':>10s} {'max|qddd|/j':>11s} {'via dev rad':>11s} {'viol':>4s} "
        "target"
    )
    print(
        f"case: 6 joints, 5 waypoints default_rng(2).uniform(-1.5, 1.5), v={V}, a={A}, j={J}; median of {R}; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    print(header)
    print("-" * len(header))
    for name, dur, ms, vms, rep, jerk, target in rows:
        if dur is None:
            print(name)
            continue
        if isinstance(rep, tuple):
            rv, ra, dev, nviol = rep
            print(
                f"{name:50s} {dur:10.3f} {ms:10.2f} {'-':>9s} {ms:8.2f} {rv:9.3f} {ra:10.3f} {'-':>11s} "
                f"{dev:11.2e} {nviol:4d} {target}"
            )
            continue
        rj = rep.worst_ratio("jerk")
        jtxt = f"{rj:11.3f}" if np.isfinite(jerk) else f"{'-':>11s}"
        print(
            f"{name:50s} {dur:10.3f} {ms:10.2f} {vms:9.2f} {ms + vms:8.2f} "
            f"{rep.worst_ratio('velocity'):9.3f} {rep.worst_ratio('acceleration'):10.3f} {jtxt} "
            f"{rep.max_via_deviation:11.2e} {len(rep.violations):4d} {target}"
        )

    # The construction target alone: given times, build and sample at 100 Hz (no fitting, no verification).
    T = np.arange(5.0) * 2.5
    builds = (
        ("cubic, Craig heuristic vias", lambda: cubic_through_vias(W, T).sample(0.01)),
        ("cubic spline (C2)", lambda: cubic_spline(W, T).sample(0.01)),
        ("quintic through vias", lambda: quintic_through_vias(W, T).sample(0.01)),
        ("LSPB through vias (Craig 7.3)", lambda: lspb_through_vias(W, np.full(4, 2.5), A)[0].sample(0.01)),
        (
            "LSPB + pseudo-vias",
            lambda: lspb_through_vias(W, np.full(4, 2.5), A, pseudo_vias=True)[0].sample(0.01),
        ),
    )
    print()
    print("construction + sampling at 100 Hz only (times given, 2.5 s per segment; target <= 1 ms):")
    for label, fn in builds:
        print(f"  {label:40s} {timed(fn, R)[0]:8.3f} ms")


if __name__ == "__main__":
    main()
