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
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..registry import PlannerOptions, register_planner
from ..result import Result, Status
from .endpoints import check_endpoints, infeasible
from .link_expressions import link_pose_expressions
from .problem import ArmPlanProblem, JointGoal
from .search import SearchOutcome, SearchRequest
from .settings import SectionedOptions, Settings


class TrajOptSearchSettings(Settings):
    """The NLP: N waypoints, the clearance it asks for, its cost weights and Ipopt's settings."""

    waypoints: int = Field(24, ge=3, description="N; raised when (N-1) max_step_rad < 1.5 x the guide's largest travel")
    margin_m: float = Field(0.03, gt=0.0, description="required clearance of every robot sphere (m)")
    eps_m: float = Field(0.004, gt=0.0, description="smoothing length of the signed distances (m)")
    duration_factor: float = Field(1.5, gt=0.0, description="initial T: this times the guide's fastest traversal")
    max_duration_s: float = Field(60.0, gt=0.0, description="upper bound of the duration T (s)")
    time_weight: float = Field(0.01, ge=0.0, description="cost weight of T (1/s)")
    acceleration_weight: float = Field(0.05, ge=0.0, description="w_acc of the cost")
    max_iterations: int = Field(300, ge=1, description="Ipopt's iteration limit")
    hessian: Literal["exact", "limited-memory"] = Field(
        "exact", description="Ipopt's Hessian (exact converges in far fewer iterations here)")
    expand: bool = Field(False, description="expand the NLP to SX (faster iterations, much slower to build)")
    max_step_rad: float = Field(0.1, gt=0.0, description="largest change of any joint between waypoints (rad)")
    sphere_slack_m: float = Field(0.02, gt=0.0, description="slack of the NLP's coarser sphere covering (m)")


class WarmStartSettings(Settings):
    """The initial guess: the straight line, or a sampling planner's validated path."""

    initial: Literal["straight", "sampling"] = Field("sampling", description="straight line or sampling planner")
    planner: str = Field("arm.rrt_connect", description="the sampling planner (an arm_plan planner id)")
    options: dict = Field(default_factory=lambda: {"checker": {"kind": "spheres"}},
                          description="its options; kind spheres gets inflate_m = margin_m + sphere_slack_m")


class TrajOptValidationSettings(Settings):
    """The final FCL validation of the optimized waypoints."""

    eps_m: float = Field(0.005, gt=0.0, description="resolution of the final FCL validation (m)")
    retries: int = Field(1, ge=0, description="re-solves with a doubled margin after a failed validation")


class TrajOptOptions(SectionedOptions):
    """``arm.trajopt``: the NLP (``search``), its initial guess (``warm_start``) and the final
    validation (``validation``); the warm-start planner's options are checked with the rest."""

    search: TrajOptSearchSettings = Field(default_factory=TrajOptSearchSettings, description="the NLP")
    warm_start: WarmStartSettings = Field(default_factory=WarmStartSettings, description="the initial guess")
    validation: TrajOptValidationSettings = Field(default_factory=TrajOptValidationSettings,
                                                  description="final FCL validation")

    @model_validator(mode="after")
    def _warm_start_planner_accepts(self) -> TrajOptOptions:
        if self.warm_start.initial == "sampling":
            self.warm_start_options()
        return self

    def warm_start_options(self) -> PlannerOptions:
        """The sampling planner's typed options (``ValueError`` naming the planner when it has none such)."""
        from ..registry import UnknownPlannerError, get_planner

        try:
            spec = get_planner(self.warm_start.planner)
        except UnknownPlannerError as exc:
            raise ValueError(str(exc)) from None
        if "arm_plan" not in spec.kinds:
            raise ValueError(f"warm_start.planner {spec.id!r} does not plan arm_plan problems")
        if spec.id == "arm.trajopt":
            raise ValueError("warm_start.planner cannot be arm.trajopt itself")
        out = {k: dict(v) if isinstance(v, dict) else v for k, v in self.warm_start.options.items()}
        checker = out.get("checker")
        if isinstance(checker, dict) and checker.get("kind") == "spheres" and "inflate_m" not in checker:
            checker["inflate_m"] = self.search.margin_m + self.search.sphere_slack_m
        return spec.options(**out)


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


def _softmin(ca, xs, kappa: float):
    """Log-sum-exp soft minimum of the expressions ``xs`` (never above the true minimum)."""
    m = xs[0]
    for x in xs[1:]:
        m = ca.fmin(m, x)
    acc = 0
    for x in xs:
        acc = acc + ca.exp(-kappa * (x - m))
    return m - ca.log(acc) / kappa


def _clearance_rows(ca, C, radii, nb: int, ns: int, nc: int, eps: float):
    """The clearance rows of one configuration, one per obstacle: a soft minimum over the robot's
    sphere centres ``C`` (expressions) of the smooth signed distance minus the radius, and the
    obstacle parameters (boxes, spheres, cylinders, margin) they read.

    The log-sum-exp soft minimum is conservative, and keeps the NLP at O constraints per point
    instead of S · O.
    """
    sabs, box_like = _smooth_sdf_terms(ca, eps)
    pb, ps, pc = ca.SX.sym("pb", 15, max(nb, 1)), ca.SX.sym("ps", 4, max(ns, 1)), ca.SX.sym("pc", 14, max(nc, 1))
    margin = ca.SX.sym("margin")
    kappa = 1.0 / eps
    g = []
    for o in range(nb):
        R = ca.reshape(pb[0:9, o], 3, 3).T
        xs = []
        for s in range(len(radii)):
            p = ca.mtimes(R.T, C[s] - pb[9:12, o])
            d = ca.vertcat(*[sabs(p[i]) - pb[12 + i, o] for i in range(3)])
            xs.append(box_like(d) - float(radii[s]))
        g.append(_softmin(ca, xs, kappa) - margin)
    for o in range(ns):
        xs = []
        for s in range(len(radii)):
            diff = C[s] - ps[0:3, o]
            xs.append(ca.sqrt(ca.dot(diff, diff) + eps**2) - ps[3, o] - float(radii[s]))
        g.append(_softmin(ca, xs, kappa) - margin)
    for o in range(nc):
        R = ca.reshape(pc[0:9, o], 3, 3).T
        xs = []
        for s in range(len(radii)):
            p = ca.mtimes(R.T, C[s] - pc[9:12, o])
            rho = ca.sqrt(p[0] ** 2 + p[1] ** 2 + eps**2)
            d = ca.vertcat(rho - pc[12, o], sabs(p[2]) - pc[13, o])
            xs.append(box_like(d) - float(radii[s]))
        g.append(_softmin(ca, xs, kappa) - margin)
    return g, (pb, ps, pc, margin)


def _clearance_function(ca, robot, nb: int, ns: int, nc: int, opts: TrajOptSearchSettings):
    """(casadi Function (q, boxes, spheres, cylinders, margin) -> clearance rows, rows per point,
    sphere count) on the NLP's coarser sphere covering."""
    links, centres, radii = _sphere_model(robot, opts.sphere_slack_m)
    q = ca.SX.sym("q", robot.dof)
    frames = link_pose_expressions(robot, q)
    C = []
    for s in range(len(radii)):
        F = frames[int(links[s])]
        C.append(ca.mtimes(F[:3, :3], ca.DM(centres[s])) + F[:3, 3])
    g, params = _clearance_rows(ca, C, radii, nb, ns, nc, opts.eps_m)
    point = ca.Function("clearance", [q, *params], [ca.vertcat(*g) if g else ca.SX(0, 1)])
    return point, len(g), len(radii)


class _Solver:
    """One casadi/Ipopt NLP for a robot, N waypoints and obstacle counts (nb, ns, nc)."""

    def __init__(self, robot, n: int, nb: int, ns: int, nc: int, checks: int, opts: TrajOptSearchSettings) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        dof = robot.dof
        point, self.per_point, self.sphere_count = _clearance_function(ca, robot, nb, ns, nc, opts)
        # Decision variables: interior waypoints only; start and goal are parameters.
        X = ca.MX.sym("X", dof, n - 2)
        T = ca.MX.sym("T")
        vmax, q0, q1 = ca.MX.sym("vmax", dof), ca.MX.sym("q0", dof), ca.MX.sym("q1", dof)
        Pb, Ps, Pc = ca.MX.sym("Pb", 15, max(nb, 1)), ca.MX.sym("Ps", 4, max(ns, 1)), ca.MX.sym("Pc", 14, max(nc, 1))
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
            "print_time": False, "expand": bool(opts.expand), "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": int(opts.max_iterations), "ipopt.tol": 1e-4, "ipopt.mu_strategy": "adaptive",
            "ipopt.constr_viol_tol": 1e-6, "ipopt.hessian_approximation": opts.hessian,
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


def checks_per_segment(robot, opts: TrajOptSearchSettings, margin: float) -> int:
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
                   opts: TrajOptSearchSettings) -> tuple[_Solver, bool]:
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


@dataclass(frozen=True)
class TrajOptStats:
    """One optimization: the smoothness cost J of the initial guess and of the result; Ipopt's
    return status, iterations and success; the largest constraint violation; Ipopt's time and the
    NLP's build time (s, 0 when a cached solver was reused); the optimized duration T (s); the
    NLP's size (waypoints, robot spheres, clearance constraints, check points per segment)."""

    initial_cost: float
    ipopt_status: str
    iterations: int
    constraint_violation: float
    success: bool
    solve_time_s: float
    build_time_s: float
    solver_reused: bool
    duration_s: float
    waypoints: int
    spheres: int
    clearance_constraints: int
    checks_per_segment: int
    cost: float

    def then(self, later: TrajOptStats) -> TrajOptStats:
        """Over two optimizations: the later one's."""
        return later

    def as_dict(self) -> dict:
        return asdict(self)


def optimize_path(problem: ArmPlanProblem, goal: np.ndarray, Q0: np.ndarray, opts: TrajOptSearchSettings,
                  margin: float | None = None) -> tuple[np.ndarray, TrajOptStats]:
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
    w = opts.acceleration_weight
    return Q, TrajOptStats(smoothness_cost(Q0, w), st["ipopt_status"], st["iterations"], st["constraint_violation"],
                           st["success"], time.perf_counter() - t0, solver.build_time_s if built else 0.0, not built,
                           T, n, solver.sphere_count, solver.n_clear, checks, smoothness_cost(Q, w))


class TrajOptSearch:
    """Trajectory optimization as a ``Search``: the NLP from the ``guide`` path (M, dof) resampled to
    ``n`` waypoints, to the request's first goal, every robot sphere ``margin_m`` clear. The request's
    checker is not used (the NLP has its own sphere model); no iteration budgets."""

    budgets = None

    def __init__(self, problem: ArmPlanProblem, guide: np.ndarray, n: int, settings: TrajOptSearchSettings,
                 margin_m: float) -> None:
        self.problem, self.guide, self.n, self.settings, self.margin_m = problem, guide, n, settings, margin_m

    def __call__(self, request: SearchRequest) -> SearchOutcome:
        Q0 = resample_by_arc_length(self.guide, self.n)
        Q, stats = optimize_path(self.problem, request.goals[0], Q0, self.settings, margin=self.margin_m)
        return SearchOutcome(Q, stats)


def _warm_start(problem: ArmPlanProblem, goals: np.ndarray, options: TrajOptOptions, seed: int,
                deadline: float) -> tuple[np.ndarray, dict] | Result:
    """The initial guess (M, dof) from the start to its goal and its stats, or the failed Result of
    the warm-start planner (given half the time left)."""
    from ..registry import get_planner

    ws = options.warm_start
    if ws.initial == "straight":
        goal = goals[int(np.argmin(np.linalg.norm(goals - problem.start, axis=1)))]
        return np.vstack([problem.start, goal]), {"initial": ws.initial}
    sub = ArmPlanProblem(problem.robot, problem.scene, problem.start, JointGoal(goals), name=problem.name)
    budget = max(0.05, 0.5 * (deadline - time.perf_counter()))
    first = get_planner(ws.planner).solve(sub, options.warm_start_options(), seed=seed, time_limit=budget)
    if not first.solved:
        return Result(status=Status.FAILED, planner="arm.trajopt",
                      message=f"warm start by {ws.planner} failed: {first.message}", stats={"warm_start": first.stats})
    return np.asarray(first.solution["path"]), {"initial": ws.initial,
                                                "warm_start_path_length_rad": first.stats.get("path_length_rad")}


@register_planner("arm.trajopt", kinds=("arm_plan",), options=TrajOptOptions,
                  summary="casadi/Ipopt trajectory optimization over N waypoints with sphere clearance constraints")
def solve_trajopt(problem: ArmPlanProblem, options: TrajOptOptions, seed: int, time_limit: float) -> Result:
    """Goals, endpoint checks, warm start, then the NLP and FCL validation, re-solved with a doubled
    margin after a failed validation (``validation.retries`` times)."""
    from .goals import goal_configurations
    from .repair import validate

    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)
    goals = goal_configurations(problem, seed=seed, deadline=deadline)
    if len(goals) == 0:
        return infeasible("no goal configuration from IK", "goal", problem.name)
    usable = check_endpoints(problem, goals)
    if usable.infeasible is not None:
        return usable.infeasible
    warm = _warm_start(problem, usable.goals, options, seed, deadline)
    if isinstance(warm, Result):
        return warm
    guide, stats = warm
    opts = options.search
    travel = float(np.abs(np.diff(guide, axis=0)).sum(axis=0).max())
    n = max(opts.waypoints, int(np.ceil(1.5 * travel / opts.max_step_rad)) + 1)
    margin, validation = opts.margin_m, None
    for attempt in range(options.validation.retries + 1):
        outcome = TrajOptSearch(problem, guide, n, opts, margin)(
            SearchRequest(problem.start, guide[-1][None], None, seed, deadline))
        stats.update(outcome.stats.as_dict())
        ts = time.perf_counter()
        validation = validate(problem, outcome.path, options.validation.eps_m)
        stats.update(validation_time_s=time.perf_counter() - ts, fcl_valid=bool(validation.valid),
                     attempts=attempt + 1)
        if validation.valid or time.perf_counter() >= deadline:
            break
        # Same N, so the built solver is reused; a larger margin keeps the motion between the
        # checked points further from the obstacles.
        margin *= 2.0
    return _trajopt_result(problem, outcome.path, validation, stats, t0)


def _trajopt_result(problem: ArmPlanProblem, Q: np.ndarray, validation, stats: dict, t0: float) -> Result:
    from ..payloads import JointPath
    from .shortcut import path_length

    stats["planning_time_s"] = time.perf_counter() - t0
    if validation.valid:
        stats["path_length_rad"] = path_length(Q)
        return Result(status=Status.SOLVED, planner="arm.trajopt",
                      message=f"optimized ({stats['ipopt_status']}), FCL-valid",
                      solution=JointPath(Q, list(problem.robot.joint_names), Q[-1],
                                         waypoint_times=np.linspace(0.0, stats["duration_s"], len(Q))).to_dict(),
                      validation=validation, stats=stats, problem=problem.name)
    return Result(status=Status.FAILED, planner="arm.trajopt",
                  message=f"optimized path failed FCL validation: {validation.details}",
                  validation=validation, stats=stats, problem=problem.name)
