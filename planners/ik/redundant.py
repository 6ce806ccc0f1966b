"""A well-spread sample of the IK solutions of a redundant arm (e.g. the 7-DoF Panda).

A 7-DoF arm reaching a 6-DoF pose has a one-dimensional self-motion manifold (possibly several
branches), so "all solutions" is a continuum. ``solve_all`` sweeps one joint (the redundancy
parameter, by default the last one, as in closed-form Panda IK) over evenly spaced values inside
its limits, and at each value solves the remaining 6-DoF problem numerically from several
random starts, collecting distinct solutions. The result is a sample, never the whole set.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .numeric import solve_ik_numeric
from .problem import check_pose


@dataclass
class RedundantSample:
    """``configurations`` (k, dof) distinct solutions; ``swept_joint`` the joint index swept and
    ``values`` (k,) its value per solution; ``statement`` says that this is a sample."""

    configurations: np.ndarray
    swept_joint: int
    values: np.ndarray
    statement: str = ""
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.configurations.shape[0])


def solve_all(robot, T, *, swept_joint: int | None = None, n_values: int = 16, per_value: int = 4,
              seed: int = 0, time_limit: float = 2.0, distinct_tol: float = 0.05, position_tol: float = 1e-6,
              orientation_tol: float = 1e-6) -> RedundantSample:
    """A sample of IK solutions of pose ``T`` (4, 4) spread along the redundant joint.

    Two phases, each with half of ``time_limit`` (s): (1) random restarts of the numeric solver
    collect distinct solutions (they reveal which values of the swept joint are feasible: for a
    fixed hand pose usually only an interval, limited by the other joints' limits); (2) the swept
    joint (default: the last one) is fixed at ``n_values`` evenly spaced values across the
    feasible range found in (1) and, at each, up to ``per_value`` distinct solutions of the other
    joints are sought. Solutions closer than ``distinct_tol`` (rad, max over joints) to one
    already kept are dropped. Seeded by ``seed``.
    """
    T = check_pose(T)
    n = robot.dof
    if n <= 6:
        raise ValueError(f"{robot.name} has {n} joints: solve_all samples redundant arms (dof > 6); "
                         "use solve_ik_analytic for the complete set")
    j = n - 1 if swept_joint is None else int(swept_joint)
    if not 0 <= j < n:
        raise ValueError(f"swept_joint {j} outside 0 … {n - 1}")
    kept: list[np.ndarray] = []

    def keep(Q) -> None:
        for q in Q:
            if all(np.abs(q - other).max() > distinct_tol for other in kept):
                kept.append(q)

    first = solve_ik_numeric(robot, T, seed=seed, time_limit=0.5 * time_limit, num_solutions=n_values,
                             distinct_tol=distinct_tol, position_tol=position_tol, orientation_tol=orientation_tol)
    keep(first.configurations)
    notes = [f"restart phase: {first.configurations.shape[0]} distinct solutions in {first.restarts + 1} runs"]
    if kept:
        vals = np.array([q[j] for q in kept])
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.5 * (hi - lo) / max(n_values - 1, 1)
        lo = max(lo - pad, float(robot.limits.lower[j]))
        hi = min(hi + pad, float(robot.limits.upper[j]))
        values = np.linspace(lo, hi, n_values)
        per_time = 0.5 * time_limit / n_values
        for k, v in enumerate(values):
            s = solve_ik_numeric(robot, T, seed=seed + 1 + k, time_limit=per_time, num_solutions=per_value,
                                 max_restarts=8 * per_value, locked={j: float(v)}, distinct_tol=distinct_tol,
                                 position_tol=position_tol, orientation_tol=orientation_tol)
            keep(s.configurations)
        span = f"[{lo:.3f}, {hi:.3f}]"
    else:
        span = "(no solution found)"
    Q = np.array(kept).reshape(-1, n)
    statement = (f"a sample of {Q.shape[0]} solutions, joint {j + 1} swept at {n_values} values over {span} rad "
                 f"(the feasible range seen); the solution set of a {n}-DoF arm is a continuum, not this list")
    return RedundantSample(configurations=Q, swept_joint=j, values=Q[:, j].copy(), statement=statement, notes=notes)
