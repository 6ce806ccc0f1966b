"""Trajectories: polynomials, LSPB, optimal and time-optimal timing, and the one verifier.

Every trajectory is a ``PiecewisePolynomial`` (piecewise polynomial in time, evaluable for
q, q̇, q̈, q⃛ at arrays of times, with exact extrema per piece) and every planner's output goes
through ``verify_trajectory`` (exact extrema + 1 kHz samples, via distances, optional
collision and torque checks) before it may be called solved.

Planners (kinds ``trajectory`` and ``time_parameterization``):
``traj.cubic`` (Craig heuristic / given via velocities / C2 spline), ``traj.quintic``,
``traj.lspb`` (Craig 7.3, pseudo-vias), ``traj.ruckig`` (state to state),
``traj.stop_at_vias`` (rest at every via), ``traj.ruckig_blend`` (time-optimal,
jerk-limited, through the vias without stopping), ``traj.toppra`` (TOPP-RA, verified and
repaired; torque limits for URDF arms), ``traj.min_jerk`` (HiGHS LP time search + QP), ``traj.min_time``
(casadi/Ipopt). ``time_path`` times any joint path for other planners.

Importing this package registers the planners. toppra, osqp, casadi, pinocchio and
matplotlib are imported only when used.

The names below are imported on first use (PEP 562); importing the package imports only the
registering module ``planners`` (and what it uses), not the Cartesian, export, optimal-timing or
torque modules.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from motionkit.robots._lazy import lazy_exports

from . import planners as _planners  # noqa: F401  (registers the planners)
from .lspb import lspb  # the function, bound over the submodule of the same name (imported by planners anyway)

if TYPE_CHECKING:  # the names, for type checkers and readers; imported on first use below
    from .cartesian import CartesianPathError, arc_poses, joint_path, line_poses, time_cartesian_path, track_poses
    from .export import JointTrajectoryMsg, export_csv, export_json, joint_trajectory_of, plot_trajectory
    from .lspb import (
        LSPBInfeasibleError,
        fit_lspb_through_vias,
        lspb,
        lspb_blend_time,
        lspb_min_time,
        lspb_straight_line,
        lspb_through_vias,
        trapezoid_min_time,
    )
    from .min_jerk import min_jerk_through_vias
    from .min_time import min_time_through_vias
    from .piecewise import PiecewisePolynomial, TrajectoryError, concatenate
    from .polynomial import (
        cubic,
        cubic_coefficients,
        cubic_spline,
        cubic_through_vias,
        heuristic_via_velocities,
        quintic,
        quintic_coefficients,
        quintic_through_vias,
    )
    from .problem import TrajectoryProblem
    from .ruckig_chain import RateLimits, blend_through_vias, ruckig_to_piecewise, state_to_state, stop_at_vias
    from .timing import time_path
    from .toppra_param import ToppraFailure, toppra_parameterize
    from .torque import TorqueModel
    from .verify import TrajectoryReport, verify_trajectory

# Each public name and the submodule that defines it: importing the package imports none of them.
_EXPORTS = {
    "CartesianPathError": "cartesian",
    "arc_poses": "cartesian",
    "joint_path": "cartesian",
    "line_poses": "cartesian",
    "time_cartesian_path": "cartesian",
    "track_poses": "cartesian",
    "JointTrajectoryMsg": "export",
    "export_csv": "export",
    "export_json": "export",
    "joint_trajectory_of": "export",
    "plot_trajectory": "export",
    "LSPBInfeasibleError": "lspb",
    "fit_lspb_through_vias": "lspb",
    "lspb": "lspb",
    "lspb_blend_time": "lspb",
    "lspb_min_time": "lspb",
    "lspb_straight_line": "lspb",
    "lspb_through_vias": "lspb",
    "trapezoid_min_time": "lspb",
    "min_jerk_through_vias": "min_jerk",
    "min_time_through_vias": "min_time",
    "PiecewisePolynomial": "piecewise",
    "TrajectoryError": "piecewise",
    "concatenate": "piecewise",
    "cubic": "polynomial",
    "cubic_coefficients": "polynomial",
    "cubic_spline": "polynomial",
    "cubic_through_vias": "polynomial",
    "heuristic_via_velocities": "polynomial",
    "quintic": "polynomial",
    "quintic_coefficients": "polynomial",
    "quintic_through_vias": "polynomial",
    "TrajectoryProblem": "problem",
    "RateLimits": "ruckig_chain",
    "blend_through_vias": "ruckig_chain",
    "ruckig_to_piecewise": "ruckig_chain",
    "state_to_state": "ruckig_chain",
    "stop_at_vias": "ruckig_chain",
    "time_path": "timing",
    "ToppraFailure": "toppra_param",
    "toppra_parameterize": "toppra_param",
    "TorqueModel": "torque",
    "TrajectoryReport": "verify",
    "verify_trajectory": "verify",
}

__all__ = [
    "CartesianPathError",
    "JointTrajectoryMsg",
    "LSPBInfeasibleError",
    "PiecewisePolynomial",
    "RateLimits",
    "ToppraFailure",
    "TorqueModel",
    "TrajectoryError",
    "TrajectoryProblem",
    "TrajectoryReport",
    "arc_poses",
    "blend_through_vias",
    "concatenate",
    "cubic",
    "cubic_coefficients",
    "cubic_spline",
    "cubic_through_vias",
    "export_csv",
    "export_json",
    "fit_lspb_through_vias",
    "heuristic_via_velocities",
    "joint_path",
    "joint_trajectory_of",
    "line_poses",
    "lspb",
    "lspb_blend_time",
    "lspb_min_time",
    "lspb_straight_line",
    "lspb_through_vias",
    "min_jerk_through_vias",
    "min_time_through_vias",
    "plot_trajectory",
    "quintic",
    "quintic_coefficients",
    "quintic_through_vias",
    "ruckig_to_piecewise",
    "state_to_state",
    "stop_at_vias",
    "time_cartesian_path",
    "time_path",
    "toppra_parameterize",
    "track_poses",
    "trapezoid_min_time",
    "verify_trajectory",
]


# Each public name is imported from its submodule on first use (PEP 562), then kept here.
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
