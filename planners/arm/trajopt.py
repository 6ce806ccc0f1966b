"""Trajectory optimization for arms with casadi + Ipopt, registered as ``arm.trajopt``.

Decision variables: N waypoints ``q_0 … q_{N-1}`` (dof each) at uniform times over a duration T,
``q_0`` = start and ``q_{N-1}`` = goal fixed. Cost (dimensionless in time, rad² units)::

    J(Q) = (N-1) Σ_k |q_{k+1} - q_k|²  +  w_acc (N-1)³ Σ_k |q_{k+1} - 2 q_k + q_{k-1}|²

(for evenly spaced points on a straight line the first term is the squared path length).
The duration T is a variable too (cost ``time_weight · T``). Constraints: joint limits
(bounds), velocity limits ``|q_{k+1} - q_k| ≤ v_max T/(N-1)`` (linear in Q and T),
and for every obstacle o, at every interior waypoint and at enough points inside every segment
(``checks_per_segment``, from the joint-step bound ``max_step_rad``) that the whole motion clears:
``softmin_s (sdf_o(c_s(q)) - r_s) ≥ margin`` over the robot's spheres s (sphere model), the
log-sum-exp soft minimum being a lower bound of the true minimum (conservative). ``sdf_o`` is a smooth signed distance
(smoothing length ``eps``, overestimating by at most about 2 eps, which the margin covers) of a
box, sphere or cylinder; capsules are enclosed by cylinders and meshes by their bounding box.
Obstacles are parameters of the NLP, so one solver is built per (robot, N, number of boxes,
spheres, cylinders) and reused. Self-collision is not constrained; the final FCL validation
(continuous) checks it with everything else.

Warm start: the straight line, or a sampling planner's shortcut path resampled to N points by
arc length. Reports Ipopt iterations and status, the largest constraint violation, the cost of
the initial guess and of the result, and the FCL verdict.
"""

from __future__ import annotations

import time
import weakref
from typing import Literal

import numpy as np

from ..registry import register_planner
from ..result import Result, Status
from .link_expressions import link_pose_expressions
from .pipeline import ArmPlannerOptions, _check_endpoints
from .problem import ArmPlanProblem, JointGoal


class TrajOptOptions(ArmPlannerOptions):
    """``waypoints``: N. ``margin_m``: required clearance of every robot sphere (m). ``eps_m``:
    smoothing length of the signed distances (m). ``initial``: "straight" or "sampling" (warm
    start from ``sampling_planner``'s validated path, run with ``sampling_options`` and, on the
    sphere checker, its spheres inflated by ``margin_m + sphere_slack_m`` so that the warm start
    keeps about the clearance the optimization asks for). The duration T (s) is a decision variable
    in [1 ms, ``max_duration_s``] with cost ``time_weight``·T, started at ``duration_factor`` times
    the fastest traversal of the initial guess. ``acceleration_weight``: w_acc.
    ``max_iterations``: Ipopt's limit; ``hessian``: Ipopt's Hessian ("exact" converges in far
    fewer iterations here); ``expand``: expand the NLP to SX (faster iterations, much slower to
    build). ``max_step_rad``: bound on every joint's change between consecutive waypoints (rad);
    the clearance-checked points inside each segment follow from it (``checks_per_segment``) so
    that no obstacle slips between checked points. ``sphere_slack_m``: slack of the sphere
    covering used here (m; coarser than the checker's: fewer spheres, smaller NLP). N is raised when
    ``(N-1) · max_step_rad`` is less than 1.5 times the initial guess's largest joint travel.
    ``retries``: re-solves (same solver) with a doubled margin when the result fails FCL
    validation."""

    waypoints: int = 24
    margin_m: float = 0.03
    eps_m: float = 0.004
    initial: Literal["straight", "sampling"] = "sampling"
    sampling_planner: str = "arm.rrt_connect"
    sampling_options: dict = {"checker": "spheres"}
    duration_factor: float = 1.5
    max_duration_s: float = 60.0
    time_weight: float = 0.01
    acceleration_weight: float = 0.05
    max_iterations: int = 300
    hessian: Literal["exact", "limited-memory"] = "exact"
    expand: bool = False
    max_step_rad: float = 0.1
    sphere_slack_m: float = 0.02
    retries: int = 1


def smoothness_cost(Q: np.ndarray, acceleration_weight: float) -> float:
    """J(Q) of the module docstring for waypoints Q (N, dof), numpy (for reports and comparisons)."""
    Q = np.asarray(Q, dtype=float)
    n1 = len(Q) - 1
    vel = np.diff(Q, axis=0)
    acc = Q[2:] - 2 * Q[1:-1] + Q[:-2]
    return float(n1 * np.sum(vel**2) + acceleration_weight * n1**3 * np.sum(acc**2))


def resample_by_arc_length(path: np.ndarray, n: int) -> np.ndarray:
    """``n`` points (n, dof) evenly spaced by L2 arc length along the polyline ``path`` (M, dof)."""
    path = np.asarray(path, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if cum[-1] <= 0:
        return np.repeat(path[:1], n, axis=0)
    s = np.linspace(0.0, cum[-1], n)
    seg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2)
    span = np.where(cum[seg + 1] > cum[seg], cum[seg + 1] - cum[seg], 1.0)
    t = np.clip((s - cum[seg]) / span, 0.0, 1.0)
    out = path[seg] + t[:, None] * (path[seg + 1] - path[seg])
    out[0], out[-1] = path[0], path[-1]
    return out


# ---- obstacles as parameters ----------------------------------------------------------------


def _obstacle_parameters(scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Boxes (nb, 15) [R row-major 9, t 3, half extents 3], spheres (ns, 4) [c, r], cylinders (nc, 14)
    [R 9, t 3, radius, half length]; capsules become enclosing cylinders, meshes enclosing boxes."""
    from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere

    boxes, spheres, cylinders = [], [], []
    for ob in scene.obstacles:
        T, sh = ob.pose, ob.shape
        R, t = T[:3, :3], T[:3, 3]
        if isinstance(sh, Box):
            boxes.append(np.concatenate([R.ravel(), t, 0.5 * np.asarray(sh.size, dtype=float)]))
        elif isinstance(sh, Sphere):
            spheres.append(np.concatenate([t, [sh.radius]]))
        elif isinstance(sh, Cylinder):
            cylinders.append(np.concatenate([R.ravel(), t, [sh.radius, 0.5 * sh.length]]))
        elif isinstance(sh, Capsule):
            cylinders.append(np.concatenate([R.ravel(), t, [sh.radius, 0.5 * sh.length + sh.radius]]))
        elif isinstance(sh, Mesh):
            V = np.asarray(sh.vertices, dtype=float)
            lo, hi = V.min(axis=0), V.max(axis=0)
            boxes.append(np.concatenate([R.ravel(), t + R @ (0.5 * (lo + hi)), 0.5 * (hi - lo)]))
    return (np.array(boxes).reshape(-1, 15), np.array(spheres).reshape(-1, 4),
            np.array(cylinders).reshape(-1, 14))


def _smooth_sdf_terms(ca, eps: float):
    def sabs(x):
        return ca.sqrt(x * x + eps * eps)

    def pos(x):
        return 0.5 * (x + ca.sqrt(x * x + eps * eps))

    def neg(x):
        return 0.5 * (x - ca.sqrt(x * x + eps * eps))

    def smax(d):
        # Log-sum-exp shifted by the max: identical to the smooth function, no overflow.
        m = d[0]
        for i in range(1, d.numel()):
            m = ca.fmax(m, d[i])
        k = 1.0 / eps
        acc = 0
        for i in range(d.numel()):
            acc = acc + ca.exp(k * (d[i] - m))
        return m + ca.log(acc) / k

    def box_like(d):
        outside = 0
        for i in range(d.numel()):
            outside = outside + pos(d[i]) ** 2
        return ca.sqrt(outside + eps * eps) - eps + neg(smax(d))

    return sabs, box_like


def _sphere_model(robot, slack_m: float):
    """(link index (S,), centre in link frame (S, 3), radius (S,)) of spheres covering the robot.

    The covering is the sphere model's own (``spheres.cover_shape``) with a coarser ``slack_m``:
    fewer, larger spheres (still containing every collision geometry) keep the NLP small.
    """
    from ..spheres import cover_shape

    links, centres, radii = [], [], []
    for g in robot.geometries:
        C, r = cover_shape(g.shape, slack_m=slack_m)
        off = np.asarray(g.offset, dtype=float)
        centres.append(C @ off[:3, :3].T + off[:3, 3])
        radii.append(np.asarray(r, dtype=float))
        links.append(np.full(len(r), g.link))
    return np.concatenate(links).astype(int), np.vstack(centres), np.concatenate(radii)


class _Solver:
    """One casadi/Ipopt NLP for a robot, N waypoints and obstacle counts (nb, ns, nc)."""

    def __init__(self, robot, n: int, nb: int, ns: int, nc: int, checks: int, opts: TrajOptOptions) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        dof = robot.dof
        links, centres, radii = _sphere_model(robot, opts.sphere_slack_m)
        self.sphere_count = len(radii)
        q = ca.SX.sym("q", dof)
        frames = link_pose_expressions(robot, q)
        C = []
        for s in range(len(radii)):
            F = frames[int(links[s])]
            C.append(ca.mtimes(F[:3, :3], ca.DM(centres[s])) + F[:3, 3])
        sabs, box_like = _smooth_sdf_terms(ca, opts.eps_m)
        pb = ca.SX.sym("pb", 15, max(nb, 1))
        ps = ca.SX.sym("ps", 4, max(ns, 1))
        pc = ca.SX.sym("pc", 14, max(nc, 1))
        margin = ca.SX.sym("margin")
        # One constraint per (point, obstacle): a soft minimum over the robot's spheres of
        # sdf - radius. The log-sum-exp soft minimum never exceeds the true minimum, so it is
        # conservative, and it keeps the NLP at O constraints per point instead of S * O.
        kappa = 1.0 / opts.eps_m

        def softmin(xs):
            m = xs[0]
            for x in xs[1:]:
                m = ca.fmin(m, x)
            acc = 0
            for x in xs:
                acc = acc + ca.exp(-kappa * (x - m))
            return m - ca.log(acc) / kappa

        g = []
        for o in range(nb):
            R = ca.reshape(pb[0:9, o], 3, 3).T
            xs = []
            for s in range(len(radii)):
                p = ca.mtimes(R.T, C[s] - pb[9:12, o])
                d = ca.vertcat(*[sabs(p[i]) - pb[12 + i, o] for i in range(3)])
                xs.append(box_like(d) - float(radii[s]))
            g.append(softmin(xs) - margin)
        for o in range(ns):
            xs = []
            for s in range(len(radii)):
                diff = C[s] - ps[0:3, o]
                xs.append(ca.sqrt(ca.dot(diff, diff) + opts.eps_m**2) - ps[3, o] - float(radii[s]))
            g.append(softmin(xs) - margin)
        for o in range(nc):
            R = ca.reshape(pc[0:9, o], 3, 3).T
            xs = []
            for s in range(len(radii)):
                p = ca.mtimes(R.T, C[s] - pc[9:12, o])
                rho = ca.sqrt(p[0] ** 2 + p[1] ** 2 + opts.eps_m**2)
                d = ca.vertcat(rho - pc[12, o], sabs(p[2]) - pc[13, o])
                xs.append(box_like(d) - float(radii[s]))
            g.append(softmin(xs) - margin)
        self.per_point = len(g)
        point = ca.Function("clearance", [q, pb, ps, pc, margin], [ca.vertcat(*g) if g else ca.SX(0, 1)])
        # Decision variables: interior waypoints only; start and goal are parameters.
        X = ca.MX.sym("X", dof, n - 2)
        T = ca.MX.sym("T")
        vmax = ca.MX.sym("vmax", dof)
        q0 = ca.MX.sym("q0", dof)
        q1 = ca.MX.sym("q1", dof)
        Pb = ca.MX.sym("Pb", 15, max(nb, 1))
        Ps = ca.MX.sym("Ps", 4, max(ns, 1))
        Pc = ca.MX.sym("Pc", 14, max(nc, 1))
        M = ca.MX.sym("M")
        Qall = ca.horzcat(q0, X, q1)
        V = Qall[:, 1:] - Qall[:, :-1]
        A = Qall[:, 2:] - 2 * Qall[:, 1:-1] + Qall[:, :-2]
        n1 = n - 1
        J = n1 * ca.sumsqr(V) + opts.acceleration_weight * n1**3 * ca.sumsqr(A) + opts.time_weight * T
        # Interior check points of every segment at fractions 1/(c+1) ... c/(c+1).
        c_n = int(checks)
        inner = [Qall[:, :-1] + (j / (c_n + 1)) * (Qall[:, 1:] - Qall[:, :-1]) for j in range(1, c_n + 1)]
        pts = ca.horzcat(X, *inner)
        k = pts.shape[1]
        # Velocity limits, linear in (Q, T): |Δq_k| <= v_max T / (N-1), as two one-sided rows.
        vt = ca.repmat(vmax * T / n1, 1, n1)
        constraints = [ca.vec(V - vt), ca.vec(V + vt), ca.vec(V)]
        if self.per_point:
            G = point.map(k, "serial")(pts, ca.repmat(Pb, 1, k), ca.repmat(Ps, 1, k), ca.repmat(Pc, 1, k),
                                        ca.repmat(M, 1, k))
            constraints.append(ca.vec(G))
        self.n_vel = 2 * dof * n1
        self.n_clear = self.per_point * k
        p = ca.vertcat(q0, q1, vmax, ca.vec(Pb), ca.vec(Ps), ca.vec(Pc), M)
        nlp = {"x": ca.vertcat(ca.vec(X), T), "p": p, "f": J, "g": ca.vertcat(*constraints)}
        self.solver = ca.nlpsol("trajopt", "ipopt", nlp, {
            "print_time": False,
            "expand": bool(opts.expand),
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": int(opts.max_iterations),
            "ipopt.tol": 1e-4,
            "ipopt.mu_strategy": "adaptive",
            "ipopt.constr_viol_tol": 1e-6,
            "ipopt.hessian_approximation": opts.hessian,
        })
        self.dof, self.n, self.shapes = dof, n, (max(nb, 1), max(ns, 1), max(nc, 1))
        self.build_time_s = time.perf_counter() - t0

    def solve(self, start, goal, Q0, T0, lower, upper, vmax, t_max, max_step, boxes, spheres, cylinders, margin):
        """Optimize from waypoints Q0 (N, dof) and duration T0 (s); returns (Q (N, dof), T, stats)."""
        dof, n = self.dof, self.n
        nb, ns, nc = self.shapes

        def pad(a, rows, cols):
            out = np.zeros((rows, cols))
            out[:, : a.shape[0]] = a.T
            return out

        p = np.concatenate([start, goal, vmax, pad(boxes, 15, nb).ravel(order="F"),
                            pad(spheres, 4, ns).ravel(order="F"), pad(cylinders, 14, nc).ravel(order="F"),
                            [margin]])
        x0 = np.concatenate([Q0[1:-1].T.ravel(order="F"), [T0]])
        lbx = np.concatenate([np.tile(lower, n - 2), [1e-3]])
        ubx = np.concatenate([np.tile(upper, n - 2), [t_max]])
        half = self.n_vel // 2
        lbg = np.concatenate([np.full(half, -np.inf), np.zeros(half), np.full(half, -max_step),
                              np.zeros(self.n_clear)])
        ubg = np.concatenate([np.zeros(half), np.full(half, np.inf), np.full(half, max_step),
                              np.full(self.n_clear, np.inf)])
        sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self.solver.stats()
        x = np.array(sol["x"]).ravel()
        X = x[:-1].reshape(n - 2, dof)
        g = np.array(sol["g"]).ravel()
        viol = float(max(0.0, np.max(np.concatenate([lbg - g, g - ubg, [0.0]]))))
        Q = np.vstack([start, X, goal])
        return Q, float(x[-1]), {"ipopt_status": stats.get("return_status", ""),
                                 "iterations": int(stats.get("iter_count", 0)),
                                 "constraint_violation": viol, "success": bool(stats.get("success", False))}


_SOLVERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def warm_start_options(opts: TrajOptOptions) -> dict:
    """Options of the sampling planner that warm-starts the optimization (see ``TrajOptOptions``)."""
    out = dict(opts.sampling_options)
    if out.get("checker") == "spheres" and "inflate_m" not in out:
        out["inflate_m"] = opts.margin_m + opts.sphere_slack_m
    return out


def checks_per_segment(robot, opts: TrajOptOptions, margin: float) -> int:
    """Interior check points per segment so that the motion between checked points stays clear.

    A joint step of at most ``max_step_rad`` moves no point of the robot more than
    ``D = max_step_rad · Σ_j w_j`` (the validator's motion bound ``w``, m/rad). With c evenly spaced
    interior checks every point of the motion is within ``D / (2 (c + 1))`` of a checked position,
    and checked positions are at least ``margin - 2 eps`` clear (the smoothing overestimates by at
    most 2 eps), so ``c + 1 >= D / (2 (margin - 2 eps))`` keeps the whole motion clear of the
    obstacles (self-collision is left to the final validation).
    """
    from ..validate import motion_bound

    slack = margin - 2.0 * opts.eps_m
    if slack <= 0:
        raise ValueError(f"margin_m ({margin}) must exceed twice eps_m ({opts.eps_m})")
    D = opts.max_step_rad * float(motion_bound(robot).weights.sum())
    return max(1, int(np.ceil(D / (2.0 * slack))) - 1)


def trajopt_solver(robot, n: int, nb: int, ns: int, nc: int, checks: int,
                   opts: TrajOptOptions) -> tuple[_Solver, bool]:
    """The cached solver for this robot and problem size, and whether it was built just now."""
    per_robot = _SOLVERS.setdefault(robot, {})
    key = (n, checks, opts.sphere_slack_m, max(nb, 1), max(ns, 1), max(nc, 1), opts.eps_m,
           opts.acceleration_weight, opts.time_weight, opts.max_iterations, opts.hessian, opts.expand)
    if key in per_robot:
        return per_robot[key], False
    solver = _Solver(robot, n, max(nb, 1), max(ns, 1), max(nc, 1), checks, opts)
    per_robot[key] = solver
    return solver, True


def _far_dummies(boxes, spheres, cylinders):
    """Pad empty obstacle lists with one tiny obstacle 1 km away (the NLP has a fixed slot count)."""
    far = 1000.0
    if len(boxes) == 0:
        boxes = np.concatenate([np.eye(3).ravel(), [far, far, far], [1e-3] * 3])[None]
    if len(spheres) == 0:
        spheres = np.array([[far, far, far, 1e-3]])
    if len(cylinders) == 0:
        cylinders = np.concatenate([np.eye(3).ravel(), [far, far, far], [1e-3, 1e-3]])[None]
    return boxes, spheres, cylinders


def optimize_path(problem: ArmPlanProblem, goal: np.ndarray, Q0: np.ndarray, opts: TrajOptOptions,
                  margin: float | None = None) -> tuple[np.ndarray, dict]:
    """Optimize from the initial waypoints Q0 (N, dof) to ``goal``; returns waypoints (N, dof) and stats."""
    robot = problem.robot
    n = len(Q0)
    boxes, spheres, cylinders = _far_dummies(*_obstacle_parameters(problem.scene))
    margin = opts.margin_m if margin is None else margin
    checks = checks_per_segment(robot, opts, margin)
    solver, built = trajopt_solver(robot, n, len(boxes), len(spheres), len(cylinders), checks, opts)
    lim = robot.limits
    vmax = np.where(np.isfinite(lim.velocity), lim.velocity, 1e3)
    # Initial duration: the initial guess at full speed, times duration_factor.
    T0 = max(0.1, opts.duration_factor * float(np.max(np.abs(np.diff(Q0, axis=0)).max(axis=0) * (n - 1) / vmax)))
    t0 = time.perf_counter()
    Q, T, st = solver.solve(problem.start, goal, Q0, T0, lim.lower, lim.upper, vmax, opts.max_duration_s,
                            opts.max_step_rad, boxes, spheres, cylinders, margin)
    st.update(solve_time_s=time.perf_counter() - t0, build_time_s=solver.build_time_s if built else 0.0,
              solver_reused=not built, duration_s=T, waypoints=n, spheres=solver.sphere_count,
              clearance_constraints=solver.n_clear, checks_per_segment=checks)
    return Q, st


@register_planner("arm.trajopt", kinds=("arm_plan",), options=TrajOptOptions,
                  summary="casadi/Ipopt trajectory optimization over N waypoints with sphere clearance constraints")
def solve_trajopt(problem: ArmPlanProblem, options: TrajOptOptions, seed: int, time_limit: float) -> Result:
    from ..registry import get_planner
    from ..validate import validate_path
    from .goals import goal_configurations

    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)
    goals = goal_configurations(problem, seed=seed, deadline=deadline)
    if len(goals) == 0:
        return Result(status=Status.INFEASIBLE, planner="arm.trajopt", message="no goal configuration from IK")
    early, goals = _check_endpoints(problem, goals)
    if early is not None:
        return early
    stats: dict = {"initial": options.initial}
    if options.initial == "sampling":
        sub = ArmPlanProblem(problem.robot, problem.scene, problem.start, JointGoal(goals), name=problem.name)
        budget = max(0.05, 0.5 * (deadline - time.perf_counter()))
        first = get_planner(options.sampling_planner).solve(sub, warm_start_options(options), seed=seed,
                                                            time_limit=budget)
        if not first.solved:
            return Result(status=Status.FAILED, planner="arm.trajopt",
                          message=f"warm start by {options.sampling_planner} failed: {first.message}",
                          stats={"warm_start": first.stats})
        guide = np.asarray(first.solution["path"])
        goal = guide[-1]
        stats["warm_start_path_length_rad"] = first.stats.get("path_length_rad")
    else:
        goal = goals[int(np.argmin(np.linalg.norm(goals - problem.start, axis=1)))]
        guide = np.vstack([problem.start, goal])
    travel = float(np.abs(np.diff(guide, axis=0)).sum(axis=0).max())
    n = max(options.waypoints, int(np.ceil(1.5 * travel / options.max_step_rad)) + 1)
    margin = options.margin_m
    validation = None
    for attempt in range(options.retries + 1):
        Q0 = resample_by_arc_length(guide, n)
        stats["initial_cost"] = smoothness_cost(Q0, options.acceleration_weight)
        Q, st = optimize_path(problem, goal, Q0, options, margin=margin)
        stats.update(st)
        stats["cost"] = smoothness_cost(Q, options.acceleration_weight)
        ts = time.perf_counter()
        validation = validate_path(problem.scene, Q, eps_m=options.validation_eps_m, continuous=True)
        stats["validation_time_s"] = time.perf_counter() - ts
        stats["fcl_valid"] = bool(validation.valid)
        stats["attempts"] = attempt + 1
        if validation.valid or time.perf_counter() >= deadline:
            break
        # Same N, so the built solver is reused; a larger margin keeps the motion between the
        # checked points further from the obstacles.
        margin *= 2.0
    stats["planning_time_s"] = time.perf_counter() - t0
    if validation is not None and validation.valid:
        from .shortcut import path_length

        stats["path_length_rad"] = path_length(Q)
        return Result(status=Status.SOLVED, planner="arm.trajopt",
                      message=f"optimized ({stats['ipopt_status']}), FCL-valid",
                      solution={"path": Q, "times": np.linspace(0.0, stats["duration_s"], len(Q)),
                                "joint_names": list(problem.robot.joint_names), "goal": goal},
                      validation=validation, stats=stats, problem=problem.name)
    return Result(status=Status.FAILED, planner="arm.trajopt",
                  message=f"optimized path failed FCL validation: {validation.details if validation else ''}",
                  validation=validation, stats=stats, problem=problem.name)
