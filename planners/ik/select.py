"""Choosing among IK solutions: filters, then a ranking by a cost rule.

Costs (lower is better; Δ = ``joint_difference(robot, q, current)``, wrapped only for
free-turning revolute joints):

- ``weighted``: F = Σ wᵢ|Δᵢ| (the course notes' rule; default weights larger for proximal joints);
- ``linf``: max |Δᵢ| (the largest single joint move, rad);
- ``limits``: −min over joints of (distance to the nearer limit) / (limit span) (prefer the middle);
- ``manipulability``: −√det(J Jᵀ) of the task Jacobian (Yoshikawa: x, y for planar 2R, x, y, φ for
  planar 3R, all six directions for spatial arms; prefer well-conditioned postures);
- ``clearance``: −(signed distance to the nearest obstacle or self pair, m) (needs a scene);
- a callable ``cost(q, current) -> float``.

Filters (before ranking), each rejected candidate with its reason: within the joint limits,
collision-free in the Scene (the contact pairs are named), clearance ≥ ``min_clearance`` (m).
Ties are broken by F, then by the candidate's index.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .angles import joint_difference
from .problem import IKInputError, default_weights

RULES = ("weighted", "linf", "limits", "manipulability", "clearance")


@dataclass
class Selection:
    """The outcome of ``select_solution``.

    ``selected``: index into the candidates of the best one (None when all were rejected);
    ``ranking``: accepted candidates best first, each {"index", "cost", "F", "linf"};
    ``rejected``: {"index", "reason", "contacts" (list of [a, b] pairs, maybe empty)}.
    """

    selected: int | None
    ranking: list[dict] = field(default_factory=list)
    rejected: list[dict] = field(default_factory=list)
    rule: str = "weighted"

    @property
    def order(self) -> list[int]:
        return [r["index"] for r in self.ranking]


def weighted_cost(robot, current, Q, weights) -> np.ndarray:
    """F = Σ wᵢ|Δᵢ| for candidates Q (k, dof) from ``current`` (dof,) -> (k,)."""
    D = joint_difference(robot, np.atleast_2d(Q), current)
    return np.abs(D) @ np.asarray(weights, dtype=float)


def linf_cost(robot, current, Q) -> np.ndarray:
    """max |Δᵢ| for candidates Q (k, dof) -> (k,) rad."""
    return np.abs(joint_difference(robot, np.atleast_2d(Q), current)).max(axis=1)


def limit_margin(robot, Q) -> np.ndarray:
    """(k,) smallest normalised distance to a limit (0 at a limit, 0.5 at mid-range; 0.5 if unlimited)."""
    lo, hi = robot.limits.lower, robot.limits.upper
    span = hi - lo
    finite = np.isfinite(span)
    Q = np.atleast_2d(Q)
    m = np.where(finite, np.minimum(Q - lo, hi - Q) / np.where(finite, span, 1.0), 0.5)
    return m.min(axis=1)


def task_rows(robot) -> tuple[int, ...]:
    """Rows of the geometric Jacobian (base frame, rows [v; ω]) for the task the arm acts in.

    Planar arms (``robot.planar``, joints about the base z axis) act in the plane: (x, y) for fewer
    than three joints, (x, y, φ) otherwise (rows v_x, v_y, ω_z). Spatial arms act in all six
    directions.
    """
    if getattr(robot, "planar", False):
        return (0, 1) if robot.dof < 3 else (0, 1, 5)
    return (0, 1, 2, 3, 4, 5)


def task_jacobian(robot, q) -> np.ndarray:
    """The task Jacobian (len(task_rows), dof): the rows ``task_rows(robot)`` of ``robot.jacobian(q)``."""
    return robot.jacobian(q)[list(task_rows(robot))]


def manipulability(robot, q) -> float:
    """Yoshikawa's measure √det(J Jᵀ) of the task Jacobian ``task_jacobian(robot, q)`` (≥ 0).

    Units: those of the Jacobian's rows (m for position rows, 1 for angular rows, per rad of joint
    motion). 0 at every singularity of the task; for the planar 2R arm it is l1 · l2 · |sin θ2|.
    """
    J = task_jacobian(robot, q)
    if J.shape[0] > J.shape[1]:
        return 0.0  # fewer joints than task directions: J Jᵀ is rank deficient everywhere
    # det(J Jᵀ) = Π σᵢ² for the m = rows singular values: the SVD avoids the squared round-off.
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def select_solution(current, candidates, weights=None, *, robot, rule: str | Callable = "weighted",
                    scene=None, min_clearance: float | None = None, require_within_limits: bool = True,
                    ) -> Selection:
    """Rank IK ``candidates`` (k, dof) against the ``current`` configuration (dof,).

    ``weights`` (dof,) for F (default ``default_weights``). ``rule``: one of ``RULES`` or a
    callable ``cost(q, current) -> float`` (lower is better). ``scene``: a planners ``Scene``
    (the robot attached or attachable) used to reject colliding candidates; ``min_clearance``
    (m) also rejects candidates closer than that. Returns a ``Selection``.
    """
    Q = np.asarray(candidates, dtype=float)
    if Q.ndim == 1:
        Q = Q[None]
    n = robot.dof
    if Q.shape[0] and Q.shape[1] != n:
        raise IKInputError(f"candidates: expected shape (k, {n}), got {Q.shape}")
    current = np.asarray(current, dtype=float).reshape(-1)
    if current.shape != (n,):
        raise IKInputError(f"current: expected {n} joint values, got {current.shape[0]}")
    w = default_weights(n) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (n,) or np.any(w < 0):
        raise IKInputError(f"weights: expected {n} non-negative numbers, got {w}")
    if not callable(rule) and rule not in RULES:
        raise IKInputError(f"unknown selection rule {rule!r}; known: {', '.join(RULES)} or a callable")
    if rule == "clearance" and scene is None:
        raise IKInputError("selection rule 'clearance' needs a scene")
    if scene is not None and getattr(scene, "robot", None) is None:
        scene = scene.with_robot(robot)

    rejected: list[dict] = []
    accepted: list[int] = []
    clearance: dict[int, float] = {}
    inside = robot.limits.within(Q) if Q.shape[0] else np.zeros(0, bool)
    # One vectorized broad-phase pass; contacts are computed only for the colliding ones.
    hits = scene.in_collision_batch(Q) if scene is not None and Q.shape[0] else np.zeros(Q.shape[0], bool)
    for i, q in enumerate(Q):
        if require_within_limits and not inside[i]:
            bad = "; ".join(f"joint {j + 1} = {v:.4f} outside [{lo:.4f}, {hi:.4f}]"
                            for j, v, lo, hi in robot.limits.violations(q))
            rejected.append({"index": i, "reason": f"outside joint limits: {bad}", "contacts": []})
            continue
        if scene is not None:
            if hits[i]:
                pairs = scene.contacts(q)
                names = ", ".join(f"{a}–{b}" for a, b in pairs) or "(contact pair not resolved)"
                rejected.append({"index": i, "reason": f"in collision: {names}",
                                 "contacts": [list(p) for p in pairs]})
                continue
            if min_clearance is not None or rule == "clearance":
                d, pair = scene.min_distance(q)
                clearance[i] = d
                if min_clearance is not None and d < min_clearance:
                    rejected.append({"index": i, "reason": f"clearance {d:.4f} m < {min_clearance:.4f} m "
                                     f"({pair[0]}–{pair[1]})", "contacts": []})
                    continue
        accepted.append(i)

    if not accepted:
        return Selection(selected=None, rejected=rejected, rule=rule if isinstance(rule, str) else "callable")
    A = Q[accepted]
    F = weighted_cost(robot, current, A, w)
    Linf = linf_cost(robot, current, A)
    if callable(rule):
        cost = np.array([float(rule(q, current)) for q in A])
    elif rule == "weighted":
        cost = F
    elif rule == "linf":
        cost = Linf
    elif rule == "limits":
        cost = -limit_margin(robot, A)
    elif rule == "manipulability":
        cost = -np.array([manipulability(robot, q) for q in A])
    else:
        cost = -np.array([clearance[i] for i in accepted])
    order = np.lexsort((np.array(accepted), F, cost))
    ranking = [{"index": accepted[k], "cost": float(cost[k]), "F": float(F[k]), "linf": float(Linf[k])}
               for k in order]
    return Selection(selected=ranking[0]["index"], ranking=ranking, rejected=rejected,
                     rule=rule if isinstance(rule, str) else "callable")
