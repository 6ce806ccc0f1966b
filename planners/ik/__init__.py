"""Inverse kinematics: every closed-form solution, numeric and NLP solvers, choice among solutions.

Importing this package registers the planners ``ik.analytic``, ``ik.numeric``, ``ik.nlp`` and
``ik.path`` (module ``planners``). casadi is imported only when an NLP solver is built.
"""

from . import planners as _planners  # noqa: F401  (registers the IK planners)
from .analytic import (
    closed_form_for,
    has_closed_form,
    solve_ik_analytic,
    solve_ik_analytic_batch,
    solve_ik_analytic_many,
)
from .angles import copies_within_limits, joint_difference, wrap_to_pi
from .closed_form_common import BatchSolutions, NoClosedFormError
from .closed_form_planar import planar2r_geometric
from .nlp import NLPIKSolver, NLPSolutions, numeric_starts, solve_ik_nlp
from .numeric import NumericSolutions, solve_ik_numeric
from .path import PathChoice, cartesian_line, consistent_path, greedy_path
from .problem import IKInputError, IKProblem, IKSolutions, default_weights
from .redundant import RedundantSample, solve_all
from .select import RULES, Selection, manipulability, select_solution, task_jacobian
from .validation import validate_ik
from .workspace import PlanarWorkspace, planar_workspace, plot_planar_workspace

__all__ = [
    "RULES",
    "BatchSolutions",
    "IKInputError",
    "IKProblem",
    "IKSolutions",
    "NLPIKSolver",
    "NLPSolutions",
    "NoClosedFormError",
    "NumericSolutions",
    "PathChoice",
    "PlanarWorkspace",
    "RedundantSample",
    "Selection",
    "cartesian_line",
    "closed_form_for",
    "consistent_path",
    "copies_within_limits",
    "default_weights",
    "greedy_path",
    "has_closed_form",
    "joint_difference",
    "manipulability",
    "numeric_starts",
    "planar2r_geometric",
    "planar_workspace",
    "plot_planar_workspace",
    "select_solution",
    "solve_all",
    "solve_ik_analytic",
    "solve_ik_analytic_batch",
    "solve_ik_analytic_many",
    "solve_ik_nlp",
    "solve_ik_numeric",
    "task_jacobian",
    "validate_ik",
    "wrap_to_pi",
]
