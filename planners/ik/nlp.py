"""IK as a nonlinear program (casadi: sqpmethod by default, Ipopt behind it), built once per robot and reused.

    minimise    cost(q)
    subject to  pose(q) = target            (equality)   or  within tolerances (inequalities)
                lower ≤ q ≤ upper
                dist(sphere_k(q), obstacle_j) ≥ r_k + margin   for every link sphere and obstacle

Costs: ``weighted`` F = Σ wᵢ|Δᵢ| (Δ = q − current) written exactly with slacks sᵢ ≥ |Δᵢ|, ``nominal``
Σ wᵢ (q − q_nom)ᵢ², ``manipulability`` −log det(J Jᵀ + εI) of the task Jacobian
(``select.task_rows``) plus a small weighted displacement. Orientation: vee(R*ᵀR − RᵀR*) / 2 = 0
(three equations, sin of the error angle times its axis) with tr(R*ᵀR) ≥ 1 to exclude the half-turn that also zeroes it.

Obstacles: boxes (any pose) and spheres; cylinders, capsules and meshes are replaced by their
bounding box in their own frame (conservative). The box constraint uses a smoothed squared
outside-distance, Σ smax(√(uᵢ² + ε²) − hᵢ)², with u the sphere centre in the box frame and
smax(x) = (x + √(x² + ε²)) / 2; the margin is raised by ε to stay conservative. Link spheres
come from ``link_spheres.fit_link_spheres``; with the pose as an equality the end-effector link
is fixed by the target, so its spheres are left out (FCL validation still checks it).

The casadi function is built once per (robot, number of boxes, number of spheres, cost,
constraint form) and kept; targets, the current configuration, weights, the nominal posture
and the obstacle poses are parameters, so a new query costs only the solver's iterations. The
default solver is casadi's sqpmethod (limited-memory SQP, DAQP QPs); when no start succeeds the
same starts go to Ipopt (``fallback_solver``). On ``bench/ik.py``'s Panda poses the pair returns
Ipopt's own answers at about a quarter of its time. With
``warm_start`` the solver was built with ``warm_start_init_point`` and gets the previous
solution's multipliers.
"""

from __future__ import annotations

import threading
import time
import weakref
from dataclasses import dataclass, field

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere

from .link_spheres import LinkSpheres, end_effector_link, fit_link_spheres, link_frames_expression
from .problem import check_pose, default_weights
from .select import task_rows

_EPS_DIST = 1e-3  # m: smoothing of |u| and max(x, 0) in the box distance
_BOX_PARAMS = 15  # centre (3), rotation (9, column-major), half extents (3)
_SPHERE_PARAMS = 4  # centre (3), radius


@dataclass
class NLPOutcome:
    """One NLP solve: ``q`` (dof,), Ipopt ``success`` and ``status``, ``iterations``, ``cost``,
    ``time_s`` (wall, this solve), ``start`` (which initial guess)."""

    q: np.ndarray
    success: bool
    status: str
    iterations: int
    cost: float
    time_s: float
    start: int = 0


@dataclass
class NLPSolutions:
    """All runs of ``solve_ik_nlp``; ``configurations`` (k, dof) are the successful ones, best cost first."""

    configurations: np.ndarray
    costs: np.ndarray
    runs: list[NLPOutcome] = field(default_factory=list)
    build_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.configurations.shape[0] > 0


def obstacle_primitives(scene) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(box params (B, 15), sphere params (S, 4), notes) for a planners Scene's obstacles."""
    boxes, spheres, notes = [], [], []
    if scene is None:
        return np.zeros((0, _BOX_PARAMS)), np.zeros((0, _SPHERE_PARAMS)), notes
    for o in scene.obstacles:
        T = np.asarray(o.pose, dtype=float)
        s = o.shape
        if isinstance(s, Sphere):
            spheres.append(np.concatenate([T[:3, 3], [s.radius]]))
            continue
        if isinstance(s, Box):
            half, centre = 0.5 * np.asarray(s.size, dtype=float), np.zeros(3)
        elif isinstance(s, Cylinder):
            half, centre = np.array([s.radius, s.radius, 0.5 * s.length]), np.zeros(3)
            notes.append(f"obstacle {o.name}: cylinder modelled by its bounding box")
        elif isinstance(s, Capsule):
            half, centre = np.array([s.radius, s.radius, 0.5 * s.length + s.radius]), np.zeros(3)
            notes.append(f"obstacle {o.name}: capsule modelled by its bounding box")
        elif isinstance(s, Mesh):
            V = np.asarray(s.vertices, dtype=float)
            half, centre = 0.5 * (V.max(0) - V.min(0)), 0.5 * (V.max(0) + V.min(0))
            notes.append(f"obstacle {o.name}: mesh modelled by its bounding box")
        else:
            raise TypeError(f"obstacle {o.name}: unsupported shape {type(s).__name__}")
        c = T[:3, :3] @ centre + T[:3, 3]
        boxes.append(np.concatenate([c, T[:3, :3].reshape(-1, order="F"), half]))
    return (np.array(boxes).reshape(-1, _BOX_PARAMS), np.array(spheres).reshape(-1, _SPHERE_PARAMS), notes)


def nlp_parameters(n: int, T, current, weights, nominal, position_tol, orientation_tol, boxes, spheres) -> np.ndarray:
    """P (12 + 3 n + 2 + 15 B + 4 S,): target p, R (column-major), current, weights, nominal (dof
    each), the two tolerances, then the box (B, 15) and sphere (S, 4) obstacle parameters."""
    P = np.empty(14 + 3 * n + boxes.size + spheres.size)
    P[0:3] = T[:3, 3]
    P[3:12] = T[:3, :3].reshape(-1, order="F")
    P[12:12 + n] = current
    P[12 + n:12 + 2 * n] = weights
    P[12 + 2 * n:12 + 3 * n] = nominal
    P[12 + 3 * n] = position_tol
    P[13 + 3 * n] = orientation_tol
    off = 14 + 3 * n
    P[off:off + boxes.size] = boxes.reshape(-1)
    P[off + boxes.size:] = spheres.reshape(-1)
    return P


class NLPIKSolver:
    """The casadi/Ipopt IK program of one robot for a fixed obstacle count and formulation.

    ``options``: extra casadi ``nlpsol`` options in ``_freeze`` form (``solve_ik_nlp`` takes a
    plain dict, ``solver_options``), applied over the defaults.
    """

    def __init__(self, robot, n_boxes: int, n_spheres: int, *, cost: str = "weighted",
                 pose_constraint: str = "equality", margin: float = 0.01, max_iter: int = 200,
                 warm_start: bool = False, spheres: LinkSpheres | None = None, solver: str = "ipopt",
                 options: tuple = ()) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        if cost not in ("weighted", "nominal", "manipulability"):
            raise ValueError(f"unknown NLP cost {cost!r}; known: weighted, nominal, manipulability")
        if pose_constraint not in ("equality", "tolerance"):
            raise ValueError(f"unknown pose constraint {pose_constraint!r}; known: equality, tolerance")
        self.robot = robot
        self.n = n = robot.dof
        self.n_boxes, self.n_spheres = n_boxes, n_spheres
        self.cost_kind, self.pose_constraint = cost, pose_constraint
        self.warm_start = warm_start
        # With the full pose fixed, the end-effector link cannot move, so its spheres would only
        # add constraints the optimizer cannot change (FCL validation still checks that link).
        skip = (end_effector_link(robot),) if pose_constraint == "equality" else ()
        self.spheres = spheres if spheres is not None else fit_link_spheres(robot, skip_links=skip)
        q = ca.SX.sym("q", n)
        # Parameters: target p (3), R (9, column-major), current (n), weights (n), nominal (n),
        # tolerances (2), obstacles.
        npar = 12 + 3 * n + 2 + _BOX_PARAMS * n_boxes + _SPHERE_PARAMS * n_spheres
        P = ca.SX.sym("p", npar)
        pt = P[0:3]
        Rt = ca.reshape(P[3:12], 3, 3)
        cur = P[12:12 + n]
        w = P[12 + n:12 + 2 * n]
        nom = P[12 + 2 * n:12 + 3 * n]
        tol_p, tol_o = P[12 + 3 * n], P[13 + 3 * n]
        off = 14 + 3 * n
        T = robot.fk_expression(q)
        p = T[:3, 3]
        R = T[:3, :3]
        E = ca.mtimes(Rt.T, R)
        e_rot = 0.5 * ca.vertcat(E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1])
        trace = E[0, 0] + E[1, 1] + E[2, 2]
        g, lbg, ubg = [], [], []
        if pose_constraint == "equality":
            g += [p - pt, e_rot]
            lbg += [0.0] * 6
            ubg += [0.0] * 6
        else:
            # 0.99 × the tolerance, so that Ipopt's feasibility slack stays inside the real one.
            g += [ca.sumsqr(p - pt) - (0.99 * tol_p) ** 2, ca.sumsqr(e_rot) - ca.sin(0.99 * tol_o) ** 2]
            lbg += [-ca.inf, -ca.inf]
            ubg += [0.0, 0.0]
        g.append(trace)
        lbg.append(1.0)
        ubg.append(ca.inf)
        # F = Σ wᵢ|Δᵢ| with slacks: |Δᵢ| ≤ sᵢ as two linear rows, minimise Σ wᵢ sᵢ (smooth, exact).
        slack = ca.SX.sym("s", n)
        d = q - cur
        g += [d - slack, d + slack]
        lbg += [-ca.inf] * n + [0.0] * n
        ubg += [0.0] * n + [ca.inf] * n
        f = ca.dot(w, slack)
        if cost == "nominal":
            f = ca.sum1(w * (q - nom) ** 2) + 1e-9 * ca.sum1(slack)
        elif cost == "manipulability":
            Jv = ca.jacobian(p, q)
            Rv = ca.jacobian(ca.reshape(R, 9, 1), q)
            cols = []
            for i in range(n):
                S = ca.mtimes(ca.reshape(Rv[:, i], 3, 3), R.T)
                cols.append(ca.vertcat(S[2, 1], S[0, 2], S[1, 0]))
            J = ca.vertcat(Jv, ca.horzcat(*cols))
            rows = task_rows(robot)  # the task the arm acts in, as select.manipulability measures it
            J = ca.vertcat(*[J[r, :] for r in rows])
            JJ = ca.mtimes(J, J.T) + 1e-6 * ca.SX.eye(len(rows))
            f = -ca.log(ca.det(JJ)) + 1e-2 * f
        self.n_collision = 0
        if n_boxes or n_spheres:
            sph = self.spheres
            frames = link_frames_expression(robot, q)
            centres = []
            for k in range(sph.count):
                F = frames[int(sph.link[k])]
                centres.append(ca.mtimes(F[:3, :3], ca.DM(sph.centre[k])) + F[:3, 3])
            for b in range(n_boxes):
                base = off + _BOX_PARAMS * b
                c_o = P[base:base + 3]
                R_o = ca.reshape(P[base + 3:base + 12], 3, 3)
                h = P[base + 12:base + 15]
                for k in range(sph.count):
                    u = ca.mtimes(R_o.T, centres[k] - c_o)
                    x = ca.sqrt(u**2 + _EPS_DIST**2) - h
                    out = 0.5 * (x + ca.sqrt(x**2 + _EPS_DIST**2))
                    g.append(ca.sumsqr(out) - (float(sph.radius[k]) + margin + _EPS_DIST) ** 2)
                    lbg.append(0.0)
                    ubg.append(ca.inf)
            off_s = off + _BOX_PARAMS * n_boxes
            for s in range(n_spheres):
                base = off_s + _SPHERE_PARAMS * s
                c_o, r_o = P[base:base + 3], P[base + 3]
                for k in range(sph.count):
                    g.append(ca.sumsqr(centres[k] - c_o) - (float(sph.radius[k]) + r_o + margin) ** 2)
                    lbg.append(0.0)
                    ubg.append(ca.inf)
            self.n_collision = sph.count * (n_boxes + n_spheres)
        if solver == "ipopt":
            opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": max_iter,
                    "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10, "ipopt.acceptable_tol": 1e-8,
                    "ipopt.acceptable_constr_viol_tol": 1e-9,
                    # MUMPS' scaling and ordering passes cost more than they save on these tiny
                    # KKT systems (~15 % of a Panda solve; same iterates to 1e-14 on 60 poses).
                    "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0, "ipopt.mumps_pivot_order": 0}
            if warm_start:
                opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
                             "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9})
        elif solver == "sqpmethod":
            # SQP with a limited-memory Hessian (the exact-Hessian variant stalled with
            # Search_Direction_Becomes_Too_Small on some targets; see the notes) and the DAQP
            # active-set QP: ~0.1 ms per QP here against ~0.25 ms for qrqp, same iterations.
            if ca.has_conic("daqp"):
                qp, qp_opts = "daqp", {"error_on_fail": False}
            else:
                qp, qp_opts = "qrqp", {"print_iter": False, "print_header": False, "error_on_fail": False}
            opts = {"qpsol": qp, "hessian_approximation": "limited-memory", "max_iter": max_iter,
                    "tol_pr": 1e-10, "tol_du": 1e-8, "print_time": False, "print_header": False,
                    "print_iteration": False, "print_status": False, "qpsol_options": qp_opts}
        else:
            raise ValueError(f"unknown NLP solver {solver!r}; known: ipopt, sqpmethod")
        opts.update(_thaw(options))
        self.solver_name = solver
        x = ca.vertcat(q, slack)
        gg = ca.vertcat(*g)
        self.solver = ca.nlpsol("ik_nlp", solver, {"x": x, "p": P, "f": f, "g": gg}, opts)
        self.cost_f = ca.Function("ik_nlp_cost", [x, P], [f])  # the objective, for polished starts
        self.collision_rows = slice(gg.shape[0] - self.n_collision, gg.shape[0])
        self.collision_g = ca.Function("collision_g", [q, P], [gg[self.collision_rows]])
        self.lbg = np.array(lbg, dtype=float)
        self.ubg = np.array(ubg, dtype=float)
        self.npar = npar
        self.lbx = np.concatenate([np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -1e19),
                                   np.zeros(n)])
        self.ubx = np.concatenate([np.where(np.isfinite(robot.limits.upper), robot.limits.upper, 1e19),
                                   np.full(n, 1e19)])
        self._last: dict | None = None
        self.build_time_s = time.perf_counter() - t0
        self.solves = 0

    def parameters(self, T, current, weights, nominal, position_tol, orientation_tol, boxes, spheres) -> np.ndarray:
        """The parameter vector P of this program (``nlp_parameters``)."""
        return nlp_parameters(self.n, T, current, weights, nominal, position_tol, orientation_tol, boxes, spheres)

    def solve(self, x0, P, *, start_is_free: bool = False) -> NLPOutcome:
        """One Ipopt run from ``x0`` (dof,) with parameters ``P``.

        ``start_is_free``: ``x0`` is collision-free on the exact geometry (FCL). The coarse
        spheres may still overlap an obstacle there; such a sphere–obstacle row then only asks
        not to get worse than at the start (its bound is lowered to its start value), instead
        of declaring a free configuration infeasible.
        """
        t0 = time.perf_counter()
        n = self.n
        q0 = np.clip(np.asarray(x0, dtype=float), self.lbx[:n], self.ubx[:n])
        s0 = np.abs(q0 - P[12:12 + n]) + 1e-6
        lbg = self.lbg
        if start_is_free and self.n_collision:
            g0 = np.asarray(self.collision_g(q0, P)).reshape(-1)
            lbg = self.lbg.copy()
            lbg[self.collision_rows] = np.minimum(0.0, g0 - 1e-9)
        args = {"x0": np.concatenate([q0, s0]), "p": P, "lbx": self.lbx, "ubx": self.ubx,
                "lbg": lbg, "ubg": self.ubg}
        if self.warm_start and self._last is not None and self.solver_name == "ipopt":
            args["lam_x0"] = self._last["lam_x"]
            args["lam_g0"] = self._last["lam_g"]
        sol = self.solver(**args)
        stats = self.solver.stats()
        self.solves += 1
        q = np.asarray(sol["x"]).reshape(-1)[:n]
        ok = bool(stats.get("success", False))
        status = str(stats.get("return_status", ""))
        if not ok and self.solver_name == "sqpmethod":
            # SQP may stop on a tiny step at a point that is feasible; accept it as a solution
            # (not proven optimal) when every constraint holds.
            gv = np.asarray(sol["g"]).reshape(-1)
            pose_ok = self.pose_constraint != "equality" or np.abs(gv[:6]).max() <= 1e-9
            if pose_ok and np.all(gv >= lbg - 1e-9) and np.all(gv <= self.ubg + 1e-9):
                ok = True
                status += " (feasible point accepted)"
        if ok:
            self._last = {"lam_x": np.asarray(sol["lam_x"]).reshape(-1), "lam_g": np.asarray(sol["lam_g"]).reshape(-1)}
        return NLPOutcome(q=q, success=ok, status=status,
                          iterations=int(stats.get("iter_count", -1)), cost=float(sol["f"]),
                          time_s=time.perf_counter() - t0)


_solvers: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_lock = threading.Lock()


def nlp_solver_for(robot, n_boxes: int, n_spheres: int, **kw) -> NLPIKSolver:
    """The NLP solver of ``robot`` for that obstacle count and formulation (built once, cached)."""
    if not kw.get("options", True):
        del kw["options"]  # no extra options: the same solver as when ``options`` is not passed
    key = (n_boxes, n_spheres, tuple(sorted(kw.items())))
    with _lock:
        per_robot = _solvers.setdefault(robot, {})
        solver = per_robot.get(key)
    if solver is None:
        solver = NLPIKSolver(robot, n_boxes, n_spheres, **kw)
        with _lock:
            per_robot[key] = solver
    return solver


class _FrozenOptions(tuple):
    """A dict of casadi options as a hashable, sorted tuple of (key, value) pairs."""


def _freeze(options: dict | None) -> tuple:
    """casadi options (nested dicts too) in hashable form, for the solver cache key."""
    return _FrozenOptions(sorted((k, _freeze(v) if isinstance(v, dict) else v) for k, v in (options or {}).items()))


def _thaw(options: tuple) -> dict:
    """The inverse of ``_freeze``."""
    return {k: _thaw(v) if isinstance(v, _FrozenOptions) else v for k, v in options}


def _in_collision(scene, robot, q) -> bool:
    sc = scene if getattr(scene, "robot", None) is not None else scene.with_robot(robot)
    return bool(sc.in_collision(q))


def _polished(cost_kind: str, cost_f, x0, T, P, scene, robot, k: int) -> NLPOutcome | None:
    """The NLP's answer from an isolated feasible start without the solver (``isolated_polish``):
    the Newton-polished start when it stays within the limits and, with a ``scene``, is
    collision-free by FCL; None otherwise (the solver then runs from ``x0``). The cost is the
    NLP's objective at the optimal slacks |Δᵢ|: numpy for weighted and nominal, ``cost_f()``
    (the built solver's objective Function) for manipulability."""
    t0 = time.perf_counter()
    r = isolated_polish(robot, x0, T)
    if r is None or not robot.limits.within(r[0]) or (scene is not None and _in_collision(scene, robot, r[0])):
        return None
    q, steps = r
    n = q.shape[0]
    d = np.abs(q - P[12:12 + n])
    w, nom = P[12 + n:12 + 2 * n], P[12 + 2 * n:12 + 3 * n]
    if cost_kind == "weighted":
        cost = float(w @ d)
    elif cost_kind == "nominal":
        cost = float(w @ (q - nom) ** 2 + 1e-9 * d.sum())
    else:
        cost = float(cost_f()(np.concatenate([q, d]), P))
    return NLPOutcome(q=q, success=True, status=f"isolated start polished ({steps} Newton steps)",
                      iterations=steps, cost=cost, time_s=time.perf_counter() - t0, start=k)


def _run(solver: NLPIKSolver, x0, P, free: bool, scene, robot, k: int) -> NLPOutcome:
    """One solve from ``x0``; with a ``scene``, a success in collision by FCL is turned into a failure."""
    out = solver.solve(x0, P, start_is_free=free)
    if out.success and scene is not None and _in_collision(scene, robot, out.q):
        out.success = False
        out.status += " (rejected: in collision by FCL)"
    out.start = k
    return out


# The NLP's own feasibility tolerance on the pose rows (Ipopt's constr_viol_tol): a polished
# isolated start is accepted when its residual is this small, as an Ipopt answer would be.
_POLISH_TOL = 1e-10
_ISOLATED_START_TOL = 1e-5  # m, rad: starts farther off the pose go to the solver
_ISOLATED_MIN_SIGMA = 1e-3  # smallest singular value of J (6, 6) for the root to count as isolated


def isolated_polish(robot, x0, T, *, max_steps: int = 4) -> tuple[np.ndarray, int] | None:
    """``x0`` (dof,) polished onto pose ``T`` (4, 4) by Newton steps, when it is an isolated root.

    For a 6-DoF arm with the full pose as an equality, the pose fixes q locally wherever the
    Jacobian J (6, 6; [v; ω], base axes) is nonsingular: the feasible set near such a start is
    the single point q*, so q* is a strict local minimiser of the NLP whatever the cost, and the
    solver started there can only refine it. Here Newton's method refines it directly.

    Returns (q (dof,), steps) with the position error (m) and sin of the orientation error (rad)
    ≤ 1e-10, or None: wrong dof, the start farther than 1e-5 from the pose, J nearly singular
    (σ_min < 1e-3), or Newton not converging. Limits and collisions are the caller's to check.
    """
    if robot.dof != 6:
        return None
    q = np.array(x0, dtype=float)
    Rt, pt = T[:3, :3], T[:3, 3]
    for step in range(max_steps + 1):
        Tq = robot.fk(q)
        Re = Rt @ Tq[:3, :3].T  # the rotation still to apply, base axes
        # e: [pt - p; sin θ · axis of Re]: zero at the root, with J as its Jacobian there.
        e = np.concatenate([pt - Tq[:3, 3], 0.5 * np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0],
                                                            Re[1, 0] - Re[0, 1]])])
        err = np.abs(e).max()
        if step == 0 and (err > _ISOLATED_START_TOL or np.trace(Re) < 1.0):
            return None
        J = robot.jacobian(q)
        if step == 0 and np.linalg.svd(J, compute_uv=False)[-1] < _ISOLATED_MIN_SIGMA:
            return None  # near a singularity the root need not be isolated: leave it to the solver
        if err <= _POLISH_TOL * 1e-2:
            return q, step
        if step == max_steps:
            break
        q = q + np.linalg.solve(J, e)
    return (q, max_steps) if err <= _POLISH_TOL else None


def numeric_starts(robot, T, *, q0=None, scene=None, seed: int = 0, time_limit: float = 0.005, count: int = 1,
                   extra: int = 3, **numeric_kw) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Initial guesses for ``solve_ik_nlp``: numeric IK solutions of pose ``T``, collision-free first.

    Returns (starts (k, dof), free (k,) bool: collision-free by FCL; None without a scene), or
    (None, None) when the numeric solver found nothing. Pass them as ``starts`` and ``starts_free``.

    One ``solve_ik_numeric`` run for ``count`` solutions (``time_limit`` s, ``seed``); when a
    ``scene`` is given and none of them is collision-free (FCL), a second run (seed + 1) looks for
    ``count + extra`` more, because an NLP started inside an obstacle often fails to leave it.
    """
    from .numeric import solve_ik_numeric

    ns = solve_ik_numeric(robot, T, q0=q0, seed=seed, time_limit=time_limit, num_solutions=count, **numeric_kw)
    Q = ns.configurations
    if not ns.success:
        return None, None
    if scene is None:
        return Q, None
    free = np.array([not _in_collision(scene, robot, q) for q in Q], dtype=bool)
    if not free.any():
        more = solve_ik_numeric(robot, T, q0=None, seed=seed + 1, time_limit=time_limit,
                                num_solutions=count + extra, **numeric_kw).configurations
        if more.shape[0]:
            more_free = np.array([not _in_collision(scene, robot, q) for q in more], dtype=bool)
            Q = np.concatenate([more[more_free], Q, more[~more_free]])
            free = np.concatenate([more_free[more_free], free, more_free[~more_free]])
    order = np.concatenate([np.flatnonzero(free), np.flatnonzero(~free)])
    return Q[order], free[order]


class _LazySolver:
    """``nlp_solver_for(robot, n_boxes, n_spheres, **kw)`` on first use (a polished start needs
    no solver); ``build_time_s``: that first call's time when it built the solver, else 0."""

    def __init__(self, robot, n_boxes: int, n_spheres: int, **kw) -> None:
        self.args, self.kw = (robot, n_boxes, n_spheres), kw
        self.build_time_s = 0.0
        self._solver: NLPIKSolver | None = None

    def get(self) -> NLPIKSolver:
        if self._solver is None:
            t0 = time.perf_counter()
            self._solver = nlp_solver_for(*self.args, **self.kw)
            self.build_time_s = time.perf_counter() - t0 if self._solver.solves == 0 else 0.0
        return self._solver


def _initial_guesses(robot, starts, current, restarts: int, seed: int):
    """The given ``starts`` (k, dof) first, then ``current``, then ``restarts`` random
    configurations inside the limits (``default_rng(seed)``, drawn only when reached)."""
    yield from ([] if starts is None else list(np.atleast_2d(starts)))
    yield current
    rng = np.random.default_rng(seed)
    for _ in range(restarts):
        yield robot.limits.sample(rng, 1)[0]


def _start_is_free(check: bool, starts_free, k: int, x0, scene, robot) -> bool:
    """Whether guess ``k`` is collision-free by FCL: the caller's ``starts_free[k]`` when given
    (and the guess is within the limits), else checked here; False without collision checks."""
    if check and starts_free is not None and k < len(starts_free) and robot.limits.within(x0):
        return bool(starts_free[k])
    return bool(check and robot.limits.within(x0) and not _in_collision(scene, robot, x0))


def solve_ik_nlp(robot, T, *, current=None, scene=None, weights=None, nominal=None, cost: str = "weighted",
                 pose_constraint: str = "equality", position_tol: float = 1e-6, orientation_tol: float = 1e-6,
                 collision: bool = True, margin: float = 0.01, starts=None, restarts: int = 4, seed: int = 0,
                 time_limit: float = 1.0, max_iter: int = 200, warm_start: bool = False,
                 solver: str = "sqpmethod", solver_options: dict | None = None,
                 starts_free=None, fallback_solver: str | None = "ipopt", polish_isolated: bool = True) -> NLPSolutions:
    """Solve the IK NLP for pose ``T`` (4, 4) from one or more initial guesses.

    ``current`` (dof,): the displacement reference (default home); ``starts`` (k, dof): initial
    guesses tried first, then ``current`` itself, then up to ``restarts`` random starts inside
    the limits (``numpy.random.default_rng(seed)``), stopping at the first success or the
    ``time_limit`` (s). ``scene``: obstacles for the collision constraints (``collision``);
    ``margin`` (m) the clearance asked of every link sphere. ``solver``: "ipopt" (interior point)
    or "sqpmethod" (casadi SQP, DAQP or qrqp QPs, limited-memory Hessian). A run counts as a success only when
    the solver says so and, with a ``scene`` and ``collision``, its answer is collision-free by
    FCL (the link spheres are an approximation); otherwise the next guess is tried. Callers
    re-check the pose by FK. ``starts_free`` (k,) bool, optional: whether each given start is
    already known to be collision-free by FCL (saves re-checking it). ``fallback_solver``
    (e.g. "ipopt" behind a fast "sqpmethod"): when no run succeeded, the same initial guesses
    are tried again with that solver (its runs are marked in their status), within ``time_limit``.
    ``polish_isolated`` (6-DoF arm, pose as an equality): a guess already on the pose (1e-5),
    at a nonsingular Jacobian and collision-free by FCL is an isolated feasible point, hence a
    local minimiser whatever the cost; it is Newton-polished (``isolated_polish``) instead of
    handing it to the solver, which would return the same point after its iterations.
    """
    T = check_pose(T)
    n = robot.dof
    current = np.asarray(robot.home if current is None else current, dtype=float).reshape(n)
    w = default_weights(n) if weights is None else np.asarray(weights, dtype=float)
    nom = robot.limits.middle if nominal is None else np.asarray(nominal, dtype=float)
    boxes, sph, notes = obstacle_primitives(scene if collision else None)
    lazy = _LazySolver(robot, boxes.shape[0], sph.shape[0], cost=cost, pose_constraint=pose_constraint,
                       margin=margin, max_iter=max_iter, warm_start=warm_start, solver=solver,
                       options=_freeze(solver_options))
    P = nlp_parameters(n, T, current, w, nom, position_tol, orientation_tol, boxes, sph)
    runs: list[NLPOutcome] = []
    deadline = time.perf_counter() + time_limit
    check = scene is not None and collision
    polish = polish_isolated and pose_constraint == "equality" and n == 6
    tried: list[tuple[np.ndarray, bool]] = []  # (initial guess, collision-free by FCL)
    for k, x0 in enumerate(_initial_guesses(robot, starts, current, restarts, seed)):
        free = _start_is_free(check, starts_free, k, x0, scene, robot)
        tried.append((x0, free))
        out = None
        if polish and (free or not check):
            out = _polished(cost, lambda: lazy.get().cost_f, x0, T, P, scene if check else None, robot, k)
        if out is None:
            out = _run(lazy.get(), x0, P, free, scene if check else None, robot, k)
        runs.append(out)
        if out.success or time.perf_counter() > deadline:
            break
    if fallback_solver and not any(r.success for r in runs) and time.perf_counter() <= deadline:
        fallback = nlp_solver_for(robot, boxes.shape[0], sph.shape[0], cost=cost, pose_constraint=pose_constraint,
                                  margin=margin, max_iter=max_iter, warm_start=warm_start, solver=fallback_solver)
        for k, (x0, free) in enumerate(tried):
            out = _run(fallback, x0, P, free, scene if check else None, robot, k)
            out.status = f"{fallback_solver} fallback: {out.status}"
            runs.append(out)
            if out.success or time.perf_counter() > deadline:
                break
    good = [r for r in runs if r.success]
    good.sort(key=lambda r: r.cost)
    Q = np.array([r.q for r in good]).reshape(-1, n)
    return NLPSolutions(configurations=Q, costs=np.array([r.cost for r in good]), runs=runs,
                        build_time_s=lazy.build_time_s,
                        notes=notes)
