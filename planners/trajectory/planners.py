"""Trajectory planners registered for the `trajectory` and `time_parameterization` kinds.

Every planner builds a ``PiecewisePolynomial``, runs it through ``verify_trajectory`` and
returns a Result whose ``solution`` holds the trajectory sampled at ``sample_period``
(``times`` (N,), ``q``, ``qd``, ``qdd`` (N, dof)), the via points and their times. Only a
trajectory that passes the verifier is ``solved``.
"""

from __future__ import annotations

import functools
import time
from typing import Literal

import numpy as np
from pydantic import Field

from ..payloads import PolynomialTrajectory, SampledTrajectory
from ..registry import PlannerOptions, register_planner
from ..result import Result, Status
from .lspb import LSPBInfeasibleError, fit_lspb_through_vias, trapezoid_min_time
from .piecewise import PiecewisePolynomial, TrajectoryError
from .polynomial import cubic_spline, cubic_through_vias, quintic_through_vias
from .problem import TrajectoryProblem
from .ruckig_chain import RateLimits, blend_through_vias, state_to_state, stop_at_vias
from .verify import TrajectoryReport, verify_trajectory

KINDS = ("trajectory", "time_parameterization")


class TrajectoryOptions(PlannerOptions):
    """Options shared by every trajectory planner."""

    sample_period: float = Field(
        0.01, ge=1e-4, le=10.0, description="period (s) of the sampled solution, 0.1 ms to 10 s"
    )
    verify_hz: float = Field(
        1000.0, gt=0, le=100_000.0, description="sampling rate (Hz) of the verifier, besides exact extrema"
    )


class PolynomialOptions(TrajectoryOptions):
    """Polynomial planners: timing from the problem's ``times`` or from per-segment trapezoid times.

    ``time_scaling``: ``none`` keeps the times; ``slow_down`` stretches time uniformly just
    enough to meet every velocity/acceleration/jerk limit; ``fit`` stretches or shrinks it so
    that the tightest limit is met exactly.
    """

    time_scaling: Literal["none", "slow_down", "fit"] = Field(
        "slow_down", description="none, slow_down or fit (see the class docstring)"
    )


class CubicOptions(PolynomialOptions):
    via_velocities: Literal["heuristic", "spline", "given"] = Field(
        "heuristic",
        description="Craig's heuristic (C1), the clamped cubic spline (C2), or the problem's velocities "
        "(scaled by 1/λ when time scaling stretches time by λ)",
    )


class LSPBOptions(PolynomialOptions):
    acceleration_fraction: float = Field(
        1.0, gt=0, le=1.0, description="blend acceleration as a fraction of amax"
    )
    pseudo_vias: bool = Field(False, description="pass exactly through the vias with pseudo-via points")
    max_stretch_steps: int = Field(
        30, ge=1, le=1000, description="times the durations may be stretched by 10 % to fit"
    )


class RuckigOptions(TrajectoryOptions):
    pass


class BlendOptions(TrajectoryOptions):
    """``tolerance`` (rad): how far the motion may pass from each interior via (joint-space
    distance); ``None`` takes the problem's ``via_tolerance`` (1e-6 rad by default: exact)."""

    tolerance: float | None = Field(None, ge=0, description="allowed distance from each via (rad)")
    max_sweeps: int = Field(60, ge=1, le=100_000, description="passes of the via search over all vias")
    max_calls: int | None = Field(
        None,
        ge=1,
        description="Ruckig evaluations of the via search (None: 400 with jerk limits, 2000 without, "
        "per three vias)",
    )
    time_budget_s: float = Field(
        1.0, gt=0, le=3600.0, description="wall-clock cap of the via-state search (s; the time limit also caps it)"
    )
    seed_offset: int = Field(0, ge=0, description="added to the run seed for the random-perturbation phase")


class MinJerkOptions(TrajectoryOptions):
    """``cost``: integral of squared jerk or snap; ``duration`` (s) fixes the total time,
    ``None`` searches the shortest feasible one, to ``time_tolerance`` (relative: the time
    scale found is at most that fraction above the shortest grid-feasible one); ``grid``:
    limit checks per segment."""

    cost: Literal["jerk", "snap"] = "jerk"
    degree: int = Field(7, ge=5, le=11)
    grid: int = Field(20, ge=3, le=200)
    duration: float | None = Field(None, gt=0)
    time_tolerance: float = Field(1e-4, ge=1e-8, le=0.1)


TOPPRA_MAX_GRIDPOINTS = 20_000
"""TOPP-RA's largest grid: one solve is a pass of small LPs per grid point that cannot be
interrupted; measured under load on 2 cores, about 80-90 µs a point (1e4 points 0.9 s, 1e5
points 8 s and 250 MB peak), so 2e4 points stay within a couple of seconds."""


class ToppraOptions(TrajectoryOptions):
    gridpoints: int = Field(
        100, ge=2, le=TOPPRA_MAX_GRIDPOINTS, description="TOPP-RA grid points along the path (2 to 20000)"
    )
    repair: Literal["time_scaling", "resolve"] = Field(
        "time_scaling", description="how an overshoot between grid points is repaired"
    )
    max_attempts: int = Field(4, ge=1, le=100, description="solves allowed with repair='resolve'")
    safety: float = Field(1e-4, ge=0, lt=0.5, description="extra relative margin of a repair")


def _estimate_times(problem: TrajectoryProblem) -> np.ndarray:
    """Per-segment rest-to-rest trapezoid times of the slowest joint (finite limits needed)."""
    L = problem.limits
    if not (np.all(np.isfinite(L.velocity)) and np.all(np.isfinite(L.acceleration))):
        raise TrajectoryError(
            "problem has no times and infinite velocity/acceleration limits: cannot choose times"
        )
    d = np.abs(np.diff(problem.waypoints, axis=0))
    T = np.max(trapezoid_min_time(d, L.velocity[None, :], L.acceleration[None, :]), axis=1)
    return np.concatenate([[0.0], np.cumsum(np.maximum(T, 1e-3))])


def _scale_factor(traj: PiecewisePolynomial, problem: TrajectoryProblem, mode: str) -> float:
    if mode == "none":
        return 1.0
    L = problem.limits
    need = []
    for order, lim, root in ((1, L.velocity, 1.0), (2, L.acceleration, 2.0), (3, L.jerk, 3.0)):
        m, _ = traj.max_abs(order)
        jumps = traj.jumps(order - 1)
        if jumps.size:
            m = np.where((jumps > 1e-6 * (1 + m)).any(axis=0), np.inf, m)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(lim), m / lim, 0.0)
        r = r[np.isfinite(r)]
        if r.size:
            need.append(float(np.max(r)) ** (1.0 / root))
    lam = max(need) if need else 1.0
    if lam == 0.0:
        return 1.0
    return max(lam, 1.0) if mode == "slow_down" else lam


def _finish(
    problem: TrajectoryProblem,
    traj: PiecewisePolynomial,
    via_times: np.ndarray | None,
    options: TrajectoryOptions,
    stats: dict,
    message: str = "",
    t_start: float | None = None,
) -> Result:
    too_big = _sampling_too_big(traj, options)
    if too_big:
        return _failed(problem, too_big)
    report = verify_trajectory(
        traj,
        problem.limits,
        vias=problem.waypoints,
        via_times=via_times,
        via_tolerance=problem.via_tolerance,
        sample_hz=options.verify_hz,
        scene=problem.scene,
        robot=problem.robot,
        torque=problem.torque,
    )
    return result_from(report, traj, problem, via_times, options.sample_period, stats, message, t_start)


SAMPLE_BYTES_PER_JOINT = 64
"""A sample of the solution and of the verifier: t, q, q̇, q̈ and their checks, 8 B each, per joint."""


def _sampling_too_big(traj: PiecewisePolynomial, options: TrajectoryOptions) -> str:
    """Why sampling ``traj`` (duration s) every ``sample_period`` and verifying it at ``verify_hz``
    would exceed the per-run memory budget, or "" (a slow trajectory, e.g. under a 1e-9 rad/s limit,
    can last 10⁹ s: its samples are refused before they are allocated)."""
    from ..budget import MemoryEstimateError, check_memory

    rate = max(options.verify_hz, 1.0 / options.sample_period)
    option = "verify_hz" if options.verify_hz >= 1.0 / options.sample_period else "sample_period"
    n = traj.duration * rate
    try:
        check_memory(option, n * traj.dof * SAMPLE_BYTES_PER_JOINT,
                     f"{n:.3g} samples of a {traj.duration:.3g} s trajectory")
    except MemoryEstimateError as exc:
        return f"{exc} (options.{option})"
    return ""


def result_from(
    report: TrajectoryReport,
    traj: PiecewisePolynomial,
    problem: TrajectoryProblem,
    via_times: np.ndarray | None,
    period: float,
    stats: dict,
    message: str = "",
    t_start: float | None = None,
) -> Result:
    """A Result from a verified trajectory: solved only when the report is valid."""
    t, q, qd, qdd = traj.sample(period)
    solution = PolynomialTrajectory(
        samples=SampledTrajectory(t, q, qd, qdd), period_s=period, duration_s=traj.duration,
        via_points=problem.waypoints, via_times=via_times, breaks=traj.breaks, coefficients=traj.coeffs,
    ).to_dict()
    validation = report.to_validation()
    st = dict(stats)
    st.update(report.summary())
    if report.valid:
        status = Status.SOLVED
        msg = message or f"duration {traj.duration:.4f} s, all limits met"
    else:
        status = Status.FAILED
        reasons = list(report.violations)
        if report.collision is not None and not report.collision.valid:
            reasons.append("collision check failed")
        msg = (message + "; " if message else "") + "; ".join(reasons[:3])
    r = Result(
        status=status,
        planner="",
        message=msg,
        solution=solution,
        validation=validation,
        stats=st,
        problem=problem.name,
    )
    if t_start is not None:
        r.solve_time_s = time.perf_counter() - t_start
    return r


def _failed(problem: TrajectoryProblem, message: str, status: Status = Status.FAILED) -> Result:
    return Result(status=status, planner="", message=message, problem=problem.name)


def _traj_planner(id: str, options: type[PlannerOptions], summary: str):
    """register_planner for both kinds, turning bad input (TrajectoryError) into a failed Result."""

    def deco(fn):
        @functools.wraps(fn)
        def guarded(problem, opts, seed: int, time_limit: float) -> Result:
            if not isinstance(problem, TrajectoryProblem):
                raise TypeError(f"{id} solves a TrajectoryProblem, got {type(problem).__name__}")
            try:
                return fn(problem, opts, seed, time_limit)
            except TrajectoryError as err:
                return _failed(problem, f"{type(err).__name__}: {err}")

        register_planner(id, kinds=KINDS, options=options, summary=summary)(guarded)
        return fn

    return deco


def _times(problem: TrajectoryProblem) -> np.ndarray:
    return problem.times if problem.times is not None else _estimate_times(problem)


@_traj_planner(
    "traj.cubic", CubicOptions, "cubic segments through the vias (Craig heuristic C1, or clamped C2 spline)"
)
def solve_cubic(problem: TrajectoryProblem, options: CubicOptions, seed: int, time_limit: float) -> Result:
    t0 = time.perf_counter()
    T = _times(problem)
    if options.via_velocities == "given":
        if problem.velocities is None:
            return _failed(problem, "via_velocities='given' but the problem states no velocities")
        traj = cubic_through_vias(problem.waypoints, T, velocities=problem.velocities)
    elif options.via_velocities == "spline":
        traj = cubic_spline(problem.waypoints, T)
    else:
        traj = cubic_through_vias(problem.waypoints, T)
    lam = _scale_factor(traj, problem, options.time_scaling)
    if lam != 1.0:
        traj = traj.time_scaled(lam)
    return _finish(problem, traj, T * lam, options, {"time_scale": lam}, t_start=t0)


@_traj_planner(
    "traj.quintic", PolynomialOptions, "quintic segments with heuristic via velocities and accelerations (C2)"
)
def solve_quintic(
    problem: TrajectoryProblem, options: PolynomialOptions, seed: int, time_limit: float
) -> Result:
    t0 = time.perf_counter()
    T = _times(problem)
    traj = quintic_through_vias(problem.waypoints, T)
    lam = _scale_factor(traj, problem, options.time_scaling)
    if lam != 1.0:
        traj = traj.time_scaled(lam)
    return _finish(problem, traj, T * lam, options, {"time_scale": lam}, t_start=t0)


@_traj_planner("traj.lspb", LSPBOptions, "linear segments with parabolic blends through the vias (Craig 7.3)")
def solve_lspb(problem: TrajectoryProblem, options: LSPBOptions, seed: int, time_limit: float) -> Result:
    t0 = time.perf_counter()
    L = problem.limits
    if not np.all(np.isfinite(L.acceleration)):
        return _failed(problem, "LSPB needs finite acceleration limits (the blend acceleration)")
    if np.all(np.isfinite(L.jerk)):
        return _failed(problem, "LSPB has unbounded jerk at every blend; the problem limits jerk")
    td = None if problem.times is None else np.diff(problem.times)
    try:
        traj, via_times, passed, steps = fit_lspb_through_vias(
            problem.waypoints,
            L.velocity,
            options.acceleration_fraction * L.acceleration,
            td,
            pseudo_vias=options.pseudo_vias,
            max_stretch_steps=options.max_stretch_steps,
            stretch=options.time_scaling != "none",
        )
    except LSPBInfeasibleError as err:
        return _failed(problem, f"LSPB infeasible: {err} (condition: {err.condition})", Status.INFEASIBLE)
    stats = {"stretch_steps": steps, "vias_passed_exactly": passed.tolist()}
    # Blended vias are passed near, not through (by design): the verifier measures the closest
    # distance, which must be within the problem's via_tolerance (or use pseudo_vias).
    vt = via_times if passed.all() else None
    return _finish(problem, traj, vt, options, stats, t_start=t0)


def _rate_limits(problem: TrajectoryProblem, jerk: bool = True) -> RateLimits:
    L = problem.limits
    return RateLimits.make(problem.dof, L.velocity, L.acceleration, L.jerk if jerk else np.inf)


@_traj_planner(
    "traj.ruckig", RuckigOptions, "Ruckig time-optimal jerk-limited state-to-state motion (two waypoints)"
)
def solve_ruckig(problem: TrajectoryProblem, options: RuckigOptions, seed: int, time_limit: float) -> Result:
    t0 = time.perf_counter()
    if problem.waypoints.shape[0] != 2:
        return _failed(
            problem,
            "traj.ruckig moves between two states; use traj.ruckig_blend or traj.stop_at_vias for via points",
        )
    traj = state_to_state(_rate_limits(problem), problem.waypoints[0], problem.waypoints[1])
    return _finish(problem, traj, np.array([0.0, traj.duration]), options, {}, t_start=t0)


@_traj_planner(
    "traj.stop_at_vias",
    RuckigOptions,
    "time-optimal jerk-limited segments, at rest at every via (the baseline chain)",
)
def solve_stop_at_vias(
    problem: TrajectoryProblem, options: RuckigOptions, seed: int, time_limit: float
) -> Result:
    t0 = time.perf_counter()
    traj, vt = stop_at_vias(_rate_limits(problem), problem.waypoints)
    return _finish(problem, traj, vt, options, {}, t_start=t0)


@_traj_planner(
    "traj.ruckig_blend",
    BlendOptions,
    "time-optimal jerk-limited motion through every via without stopping (chained Ruckig)",
)
def solve_ruckig_blend(
    problem: TrajectoryProblem, options: BlendOptions, seed: int, time_limit: float
) -> Result:
    t0 = time.perf_counter()
    tol = problem.via_tolerance if options.tolerance is None else options.tolerance
    if tol > problem.via_tolerance:
        return _failed(
            problem,
            f"blend tolerance {tol} rad exceeds the problem's via_tolerance {problem.via_tolerance} rad",
        )
    # Stay strictly inside the tolerance so rounding never puts a via just outside it.
    traj, vt, st = blend_through_vias(
        _rate_limits(problem),
        problem.waypoints,
        tolerance=0.999 * tol,
        max_sweeps=options.max_sweeps,
        time_budget_s=min(options.time_budget_s, time_limit),
        seed=seed + options.seed_offset,
        max_calls=options.max_calls,
        position_limits=(problem.limits.lower, problem.limits.upper),
    )
    stats = {
        "stop_chain_duration_s": st.stop_duration,
        "ruckig_calls": st.ruckig_calls,
        "sweeps": st.sweeps,
        "search_time_s": st.compute_s,
        "via_state_scale": st.via_state_scale,
        "shortening": 1.0 - traj.duration / st.stop_duration if st.stop_duration > 0 else 0.0,
    }
    return _finish(problem, traj, vt, options, stats, t_start=t0)


@_traj_planner(
    "traj.toppra",
    ToppraOptions,
    "TOPP-RA along the cubic-spline path, verified between gridpoints and repaired",
)
def solve_toppra(problem: TrajectoryProblem, options: ToppraOptions, seed: int, time_limit: float) -> Result:
    from .toppra_param import ToppraFailure, toppra_parameterize

    t0 = time.perf_counter()
    L = problem.limits
    if np.any(np.isfinite(L.jerk)):
        return _failed(problem, "TOPP-RA does not limit jerk, and this problem has jerk limits")
    try:
        res = toppra_parameterize(
            problem.waypoints,
            L.velocity,
            L.acceleration,
            gridpoints=options.gridpoints,
            repair=options.repair,
            torque=problem.torque,
            max_attempts=options.max_attempts,
            safety=options.safety,
        )
    except ToppraFailure as err:
        return _failed(problem, str(err))
    stats = {
        "scaling": res.scaling,
        "margin": res.margin,
        "attempts": res.attempts,
        "gridpoints": res.gridpoints,
        "torque_ratio": res.torque_ratio,
    }
    return _finish(problem, res.trajectory, res.waypoint_times, options, stats, t_start=t0)


@_traj_planner(
    "traj.min_jerk",
    MinJerkOptions,
    "minimum-jerk/snap through the vias: HiGHS LP time search, OSQP shape, limits on a grid",
)
def solve_min_jerk(
    problem: TrajectoryProblem, options: MinJerkOptions, seed: int, time_limit: float
) -> Result:
    from .min_jerk import min_jerk_through_vias

    t0 = time.perf_counter()
    try:
        res = min_jerk_through_vias(
            problem.waypoints,
            problem.limits,
            duration=options.duration,
            degree=options.degree,
            cost_order=3 if options.cost == "jerk" else 4,
            grid=options.grid,
            time_tolerance=options.time_tolerance,
            durations=None if problem.times is None else np.diff(problem.times),
        )
    except TrajectoryError as err:
        return _failed(problem, str(err), Status.INFEASIBLE)
    stats = {
        "time_scale": res.time_scale,
        "repair_scale": res.repair_scale,
        "qp_solves": res.qp_solves,
        "lp_solves": res.lp_solves,
        "cost": res.cost,
    }
    return _finish(problem, res.trajectory, res.via_times, options, stats, t_start=t0)


class MinTimeOptions(TrajectoryOptions):
    """``intervals``: constant-jerk intervals per segment; ``warm_budget_s``: cap (s) of the warm start."""

    intervals: int = Field(24, ge=2, le=200, description="constant-jerk intervals per segment")
    max_iter: int = Field(200, ge=1, le=100_000, description="Ipopt iterations")
    warm_budget_s: float = Field(1.0, gt=0, le=3600.0, description="cap (s) of the warm start")


@_traj_planner(
    "traj.min_time",
    MinTimeOptions,
    "minimum time with jerk limits through the vias: casadi/Ipopt multiple shooting",
)
def solve_min_time(
    problem: TrajectoryProblem, options: MinTimeOptions, seed: int, time_limit: float
) -> Result:
    from .min_time import min_time_through_vias

    t0 = time.perf_counter()
    L = problem.limits
    if not np.all(np.isfinite(L.jerk)):
        return _failed(problem, "traj.min_time needs finite jerk limits (use traj.ruckig_blend for v/a only)")
    warm, warm_times, _ = blend_through_vias(
        _rate_limits(problem), problem.waypoints, time_budget_s=options.warm_budget_s, seed=seed
    )
    if np.any(np.diff(warm_times) <= 0):
        return _failed(problem, "repeated waypoints: remove duplicates for traj.min_time")
    res = min_time_through_vias(
        problem.waypoints,
        L,
        warm,
        warm_times,
        intervals=options.intervals,
        max_iter=options.max_iter,
        max_wall_time=max(0.1, time_limit - (time.perf_counter() - t0)),
    )
    stats = {
        "warm_start_duration_s": res.warm_start_duration,
        "ipopt_status": res.status,
        "iterations": res.iterations,
        "repair_scale": res.repair_scale,
    }
    traj, vt, msg = res.trajectory, res.via_times, ""
    if not res.status.startswith("Solve_Succeeded") or traj.duration > warm.duration:
        traj, vt = warm, warm_times
        msg = f"NLP ({res.status}) did not improve on its warm start; returning the Ruckig blend"
        stats["used_warm_start"] = True
    return _finish(problem, traj, vt, options, stats, msg, t_start=t0)
