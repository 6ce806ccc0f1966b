"""Trajectories: polynomials, LSPB, Ruckig chains through vias, TOPP-RA, and the one verifier.

Importing this package registers the planners (``traj.*``) for the ``trajectory`` and
``time_parameterization`` kinds. toppra, osqp and matplotlib are imported only when used.
"""

from . import planners as _planners  # noqa: F401  (registers the planners)
from .export import export_csv, export_json, plot_trajectory
from .lspb import LSPBInfeasibleError, lspb, lspb_blend_time, lspb_min_time, lspb_through_vias, trapezoid_min_time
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
from .verify import TrajectoryReport, verify_trajectory

__all__ = [
    "LSPBInfeasibleError",
    "PiecewisePolynomial",
    "RateLimits",
    "TrajectoryError",
    "TrajectoryProblem",
    "TrajectoryReport",
    "blend_through_vias",
    "concatenate",
    "cubic",
    "cubic_coefficients",
    "cubic_spline",
    "cubic_through_vias",
    "export_csv",
    "export_json",
    "heuristic_via_velocities",
    "lspb",
    "lspb_blend_time",
    "lspb_min_time",
    "lspb_through_vias",
    "plot_trajectory",
    "quintic",
    "quintic_coefficients",
    "quintic_through_vias",
    "ruckig_to_piecewise",
    "state_to_state",
    "stop_at_vias",
    "trapezoid_min_time",
    "verify_trajectory",
]
