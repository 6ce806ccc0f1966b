"""IK benchmark, TRAC-IK protocol: closed form, numeric and NLP solvers side by side in one table.

    python bench/ik.py            # reduced counts (about a minute)
    python bench/ik.py --full     # 10,000 poses per row (NLP: 1,000)
    python bench/ik.py --full --rows numeric   # only the numeric rows (closed, numeric, nlp, all)

Protocol (Beeson & Ames, TRAC-IK, 2015): poses from uniformly random configurations within the
joint limits; numeric solvers start at the middle of the joint limits; success = position error
≤ 1e-6 m and orientation error ≤ 1e-6 rad, re-checked here by the robot's own FK, and the answer
within the limits; numeric timeout 5 ms per pose. Times are wall clock per pose from Python.
The ``timeouts`` column counts the poses whose search the 5 ms wall-clock limit ended: on a
loaded machine a descheduled process loses its budget while it waits, so it shows the load too.

Rows:
- closed form, PUMA 560 and UR5: one call per pose of the vectorized solver (all 8 branches),
  the full ``solve_ik_analytic`` (2π copies inside the limits, dedupe, reasons), and one batch
  call for all poses (time per pose, median of three calls). Success = some solution reproduces the pose to 1e-6 and
  the set contains the original configuration (mod 2π, to 1e-6 rad).
- numeric (Panda, UR5): ``solve_ik_numeric`` (LM + joint clamping + seed-table and random
  restarts) with the 5 ms limit on the wall clock (the protocol) and on the thread's CPU time
  (``clock="cpu"``: the same search, blind to the time the process waits descheduled), and the
  baseline: a plain pinocchio damped-least-squares loop from the same seed, no restarts.
- NLP (Panda, weighted cost F, 4 box obstacles, link-sphere constraints): Ipopt from the
  mid-range seed; Ipopt, casadi's sqpmethod (DAQP QPs) and sqpmethod with an Ipopt fallback
  seeded by numeric solutions (``nlp.numeric_starts``, as ``ik.nlp`` does by default: one numeric solution,
  a few more when it collides, collision-free ones first; the time includes the seeding);
  success also requires FCL collision-freedom.
- NLP (UR5 over a table, 6 DoF): ``ik.nlp``'s seeding with the isolated-start polish (default)
  against Ipopt from every start.
- roboticstoolbox-python ``Puma560().ikine_a`` (8 calls) when it is importable.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from motionkit.planners.ik import solve_ik_analytic, solve_ik_analytic_batch, solve_ik_nlp, solve_ik_numeric
from motionkit.planners.ik.nlp import numeric_starts
from motionkit.planners.ik.pose import pose_errors
from motionkit.planners.scene import Obstacle, Scene
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box

TOL = 1e-6
# rad: "the set contains the original". Near a singularity the UR5 URDF's 11-digit π/2 (a 1e-11
# pose difference from its DH model) moves a solution by up to ~5e-7 rad (pose still within 1e-11).
CONTAINS_TOL = 1e-6
TIMEOUT_S = 0.005
# Puma560.ikine_a configurations: left/right arm, elbow up/down, wrist no-flip/flip.
RTB_CONFIGS = ("lun", "luf", "ldn", "ldf", "run", "ruf", "rdn", "rdf")

Row = dict


def _row(solver, robot, ok, times, sols, target="", timeouts=None) -> Row:
    """One table row; ``timeouts``: poses whose search the time limit ended (None: no time limit)."""
    times = np.asarray(times, dtype=float)
    return {"solver": solver, "robot": robot, "n": len(ok), "success": 100.0 * np.mean(ok),
            "median_us": 1e6 * float(np.median(times)), "p95_us": 1e6 * float(np.percentile(times, 95)),
            "solutions": float(np.mean(sols)), "target": target, "timeouts": timeouts}


def _reaches(robot, Q, T) -> np.ndarray:
    dp, dr = pose_errors(robot.fk_batch(np.atleast_2d(Q)), T)
    return (dp <= TOL) & (dr <= TOL)


def closed_form_rows(name: str, n: int, rng) -> list[Row]:
    robot = load_robot(name)
    Q = robot.limits.sample(rng, n)
    T = robot.fk_batch(Q)
    solve_ik_analytic_batch(robot, T[:2])  # build and cache the solver
    times, ok, sols = [], [], []
    for k in range(n):
        t0 = time.perf_counter()
        out = solve_ik_analytic_batch(robot, T[k])
        times.append(time.perf_counter() - t0)
        valid = out.q[0, out.valid[0]]
        good = _reaches(robot, valid, T[k]).any()
        contains = (np.abs(np.mod(valid - Q[k] + np.pi, 2 * np.pi) - np.pi).max(axis=1) < CONTAINS_TOL).any()
        ok.append(bool(good and contains))
        sols.append(valid.shape[0])
    rows = [_row("closed form, one pose (8 branches)", name, ok, times, sols, "median ≤ 30 µs")]
    m = min(n, 2000)
    times, ok, sols = [], [], []
    for k in range(m):
        t0 = time.perf_counter()
        s = solve_ik_analytic(robot, T[k])
        times.append(time.perf_counter() - t0)
        ok.append(bool(s.solved and np.abs(s.configurations - Q[k]).max(axis=1).min() < CONTAINS_TOL))
        sols.append(len(s))
    rows.append(_row("closed form, solve_ik_analytic (2π copies)", name, ok, times, sols))
    # One call is one wall-clock sample: take the median of three calls so that a single
    # scheduler hiccup on the shared machine does not decide the row.
    calls = []
    for _ in range(3):
        t0 = time.perf_counter()
        out = solve_ik_analytic_batch(robot, T)
        calls.append((time.perf_counter() - t0) / n)
    per = float(np.median(calls))
    N, S, d = out.q.shape
    Ts = robot.fk_batch(np.where(out.valid[..., None], out.q, 0.0).reshape(-1, d)).reshape(N, S, 4, 4)
    dp, dr = pose_errors(Ts, T[:, None])
    good = (out.valid & (dp <= TOL) & (dr <= TOL)).any(axis=1)
    rows.append(_row(f"closed form, batch of {n}", name, good, [per], out.valid.sum(axis=1), "≤ 3 µs per pose"))
    return rows


def pinocchio_dls(robot, T, q0, timeout: float, damping: float = 1e-6, max_iter: int = 1000):
    """The plain baseline: pinocchio FK + frame Jacobian, damped least squares, no restarts.

    Returns (q (dof,), timed_out: the time limit ended the loop)."""
    import pinocchio as pin

    model, data, fid = robot.pin_model, robot.pin_model.createData(), robot.ee_frame_id
    target = pin.SE3(T[:3, :3], T[:3, 3])
    q = q0.copy()
    deadline = time.perf_counter() + timeout
    for _ in range(max_iter):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[fid].actInv(target)).vector  # local frame error
        if np.linalg.norm(err[:3]) < TOL * 0.5 and np.linalg.norm(err[3:]) < TOL * 0.5:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
        J = pin.Jlog6(data.oMf[fid].actInv(target)) @ J
        v = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
        q = np.clip(pin.integrate(model, q, v), model.lowerPositionLimit, model.upperPositionLimit)
        if time.perf_counter() > deadline:
            return q, True
    return q, False


def numeric_rows(name: str, n: int, rng) -> list[Row]:
    robot = load_robot(name)
    Q = robot.limits.sample(rng, n)
    T = robot.fk_batch(Q)
    mid = robot.limits.middle
    solve_ik_numeric(robot, T[0], q0=mid)
    rows = []
    for label, clock in (("numeric LM + restarts (5 ms wall)", "wall"),
                         ("numeric LM + restarts (5 ms thread CPU)", "cpu")):
        times, ok, timeouts = [], [], 0
        for k in range(n):
            t0 = time.perf_counter()
            s = solve_ik_numeric(robot, T[k], q0=mid, seed=k, time_limit=TIMEOUT_S, clock=clock)
            times.append(time.perf_counter() - t0)
            ok.append(bool(s.success and _reaches(robot, s.configurations[0], T[k]).all()
                           and robot.limits.within(s.configurations[0])))
            timeouts += s.timed_out
        rows.append(_row(label, name, ok, times, np.array(ok, float), "≥ 99.9 %, median ≤ 300 µs", timeouts))
    times, ok, timeouts = [], [], 0
    for k in range(n):
        t0 = time.perf_counter()
        q, timed_out = pinocchio_dls(robot, T[k], mid, TIMEOUT_S)
        times.append(time.perf_counter() - t0)
        ok.append(bool(_reaches(robot, q, T[k]).all() and robot.limits.within(q)))
        timeouts += timed_out
    rows.append(_row("baseline: pinocchio DLS loop", name, ok, times, np.array(ok, float), timeouts=timeouts))
    return rows


def _box(name, p, size) -> Obstacle:
    T = np.eye(4)
    T[:3, 3] = p
    return Obstacle(name, Box(size=size), T)


def nlp_rows(n: int, rng) -> list[Row]:
    robot = load_robot("panda")
    scene = Scene([_box("table", [0.5, 0.0, -0.06], (1.0, 1.0, 0.1)), _box("wall", [0.0, -0.6, 0.5], (2.0, 0.05, 1.0)),
                   _box("shelf", [0.6, 0.4, 0.75], (0.3, 0.3, 0.05)), _box("post", [-0.4, 0.3, 0.4], (0.1, 0.1, 0.8))],
                  robot)
    Q = robot.limits.sample(rng, 4 * n)
    Q = Q[~scene.in_collision_batch(Q)][:n]
    T = robot.fk_batch(Q)
    mid = robot.limits.middle
    w = (robot.dof - np.arange(robot.dof)) / robot.dof
    t0 = time.perf_counter()
    solve_ik_nlp(robot, T[0], current=mid, scene=scene, weights=w, restarts=0, solver="ipopt")
    build = time.perf_counter() - t0
    solve_ik_nlp(robot, T[0], current=mid, scene=scene, weights=w, restarts=0, solver="sqpmethod")
    rows = []
    variants = (("NLP Ipopt, mid-range start", False, "ipopt"), ("NLP Ipopt, numeric-seeded", True, "ipopt"),
                ("NLP sqpmethod, numeric-seeded", True, "sqpmethod"),
                ("NLP sqpmethod + Ipopt fallback (ik.nlp)", True, "sqpmethod+ipopt"))
    for label, seeded, solver_spec in variants:
        solver, _, fallback = solver_spec.partition("+")
        times, ok = [], []
        for k in range(len(Q)):
            t0 = time.perf_counter()
            starts = free = None
            if seeded:
                starts, free = numeric_starts(robot, T[k], q0=mid, scene=scene, seed=k, time_limit=TIMEOUT_S)
            s = solve_ik_nlp(robot, T[k], current=mid, scene=scene, weights=w, starts=starts, restarts=0,
                             solver=solver, starts_free=free, fallback_solver=fallback or None)
            times.append(time.perf_counter() - t0)
            good = False
            if s.success:
                q = s.configurations[0]
                good = bool(_reaches(robot, q, T[k]).all() and robot.limits.within(q) and not scene.in_collision(q))
            ok.append(good)
        rows.append(_row(label, "panda+4 boxes", ok, times, np.array(ok, float), "median ≤ 2 ms"))
    rows[0]["target"] += f" (built once: {build * 1e3:.0f} ms incl. first solve)"
    return rows


def nlp_ur5_rows(n: int, rng) -> list[Row]:
    """UR5 over a table (6 DoF: the pose fixes q locally), seeded as ``ik.nlp`` does: the default
    Newton-polishes a start already on the pose (``nlp.isolated_polish``), against Ipopt from
    every start (``polish_isolated=False``). Success: FK to 1e-6, limits, FCL collision-free."""
    robot = load_robot("ur5")
    scene = Scene([_box("table", [0.0, 0.0, -0.07], (2.0, 2.0, 0.1))], robot)
    Q = robot.limits.sample(rng, 4 * n)
    Q = Q[~scene.in_collision_batch(Q)][:n]
    T = robot.fk_batch(Q)
    for solver in ("sqpmethod", "ipopt"):  # build both once
        solve_ik_nlp(robot, T[0], scene=scene, restarts=0, polish_isolated=False, solver=solver)
    rows = []
    for label, polish, solver in (("NLP numeric-seeded, isolated polished (ik.nlp)", True, "sqpmethod"),
                                  ("NLP Ipopt from every start, numeric-seeded", False, "ipopt")):
        times, ok = [], []
        for k in range(len(Q)):
            t0 = time.perf_counter()
            starts, free = numeric_starts(robot, T[k], q0=robot.home, scene=scene, seed=k, time_limit=TIMEOUT_S)
            s = solve_ik_nlp(robot, T[k], current=robot.home, scene=scene, starts=starts, starts_free=free,
                             restarts=0, polish_isolated=polish, solver=solver,
                             fallback_solver="ipopt" if solver != "ipopt" else None)
            times.append(time.perf_counter() - t0)
            q = s.configurations[0] if s.success else None
            ok.append(q is not None and bool(_reaches(robot, q, T[k]).all() and robot.limits.within(q)
                                             and not scene.in_collision(q)))
        rows.append(_row(label, "ur5+table", ok, times, np.array(ok, float), "median ≤ 2 ms"))
    return rows


def rtb_rows(n: int, rng) -> list[Row]:
    try:
        from roboticstoolbox.models.DH import Puma560
    except ImportError:
        return [{"solver": "roboticstoolbox Puma560().ikine_a", "robot": "puma560", "n": 0, "success": np.nan,
                 "median_us": np.nan, "p95_us": np.nan, "solutions": np.nan, "target": "not installed (bench extra)"}]
    rtb = Puma560()
    Q = rng.uniform(rtb.qlim[0], rtb.qlim[1], size=(n, 6))
    times, ok = [], []
    for q in Q:
        T = rtb.fkine(q)
        t0 = time.perf_counter()
        sols = [rtb.ikine_a(T, config=c) for c in RTB_CONFIGS]
        times.append(time.perf_counter() - t0)
        ok.append(any(s.success for s in sols))
    return [_row("roboticstoolbox Puma560().ikine_a x8", "puma560", ok, times, np.full(n, 8.0))]


def print_table(rows: list[Row]) -> None:
    head = f"{'solver':44s} {'robot':14s} {'poses':>6s} {'success %':>9s} {'median µs':>10s} {'p95 µs':>9s} " \
           f"{'sol/pose':>8s} {'timeouts':>8s}  target"
    print(head)
    print("-" * len(head))
    for r in rows:
        timeouts = "" if r.get("timeouts") is None else str(r["timeouts"])
        print(f"{r['solver']:44s} {r['robot']:14s} {r['n']:6d} {r['success']:9.2f} {r['median_us']:10.1f} "
              f"{r['p95_us']:9.1f} {r['solutions']:8.2f} {timeouts:>8s}  {r['target']}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="10,000 poses per row (NLP 1,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rows", choices=("all", "closed", "numeric", "nlp"), default="all",
                    help="which solver family to run (the poses of a family do not depend on this)")
    args = ap.parse_args(argv)
    n_cf, n_num, n_nlp = (10_000, 10_000, 1_000) if args.full else (2_000, 500, 40)
    # One generator per family, so that a family run alone sees the same poses as in the full table.
    rng_cf, rng_num, rng_nlp = (np.random.default_rng([args.seed, k]) for k in range(3))
    rows: list[Row] = []
    if args.rows in ("all", "closed"):
        for name in ("puma560", "ur5"):
            rows += closed_form_rows(name, n_cf, rng_cf)
        rows += rtb_rows(min(n_cf, 200), rng_cf)
    if args.rows in ("all", "numeric"):
        for name in ("panda", "ur5"):
            rows += numeric_rows(name, n_num, rng_num)
    if args.rows in ("all", "nlp"):
        rows += nlp_rows(n_nlp, rng_nlp)
        rows += nlp_ur5_rows(n_nlp, rng_nlp)
    print_table(rows)
    # Times are wall clock: on a shared machine they scale with the load, so print it.
    load = os.getloadavg()
    print(f"load average (1/5/15 min) at the end: {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} on "
          f"{os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
