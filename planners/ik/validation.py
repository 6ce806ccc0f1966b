"""The final check of IK answers: FK re-check against the targets, joint limits, collision.

Every configuration is re-run through the robot's own FK and compared with its target
(position error in m, orientation error as a rotation angle in rad). Limits and collisions go
through ``planners/validate.validate_configurations`` when that module is present; otherwise
they are checked here with ``JointLimits.within`` and ``Scene.in_collision`` (FCL), and
``checked_at`` says which path was taken.
"""

from __future__ import annotations

import numpy as np

from ..result import Validation
from .pose import pose_errors

# Up to this many configurations the validation also reports the minimum clearance.
CLEARANCE_MAX = 16


def fk_errors(robot, Q, targets, position_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(position errors (k,) m, orientation errors (k,) rad) of Q (k, dof) against targets (k, 4, 4)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    T = robot.fk_batch(Q)
    dp, dr = pose_errors(T, targets)
    if position_only:
        dr = np.zeros_like(dr)
    return dp, dr


def _limits_and_collision(robot, scene, Q) -> tuple[Validation | None, str]:
    try:
        from ..validate import validate_configurations
    except ImportError:
        return None, ""
    target = scene if scene is not None else robot
    if scene is not None and getattr(scene, "robot", None) is None:
        target = scene.with_robot(robot)
    # Clearance means one exact distance query per configuration: only for short lists.
    return validate_configurations(target, Q, clearance=Q.shape[0] <= CLEARANCE_MAX), "planners.validate"


def validate_ik(robot, scene, Q, targets, position_tol: float, orientation_tol: float,
                position_only: bool = False) -> Validation:
    """Validation of IK configurations Q (k, dof), each against its target (k, 4, 4).

    ``valid`` only when every configuration reaches its target within the tolerances (re-checked
    by FK), lies within the joint limits and (with a scene) is collision-free.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    targets = np.broadcast_to(np.asarray(targets, dtype=float), (Q.shape[0], 4, 4))
    if Q.shape[0] == 0:
        return Validation(valid=False, checked_at="no configurations", details={"reason": "nothing to validate"})
    dp, dr = fk_errors(robot, Q, targets, position_only)
    fk_ok = (dp <= position_tol) & (dr <= orientation_tol)
    details: dict = {"max_position_error_m": float(dp.max()), "max_orientation_error_rad": float(dr.max())}
    if not fk_ok.all():
        details["fk_failed"] = [int(i) for i in np.flatnonzero(~fk_ok)]
    base, how = _limits_and_collision(robot, scene, Q)
    if base is not None:
        within = base.within_limits
        collision_free = base.collision_free
        details.update({f"validate.{k}": v for k, v in base.details.items()})
        ok_lc = base.valid
        clearance = base.min_clearance_m
        checked = f"fk-recheck+{how}({base.checked_at})"
    else:
        inside = robot.limits.within(Q)
        within = bool(np.all(inside))
        if not within:
            details["outside_limits"] = [int(i) for i in np.flatnonzero(~inside)]
        collision_free = None
        clearance = None
        if scene is not None:
            sc = scene if getattr(scene, "robot", None) is not None else scene.with_robot(robot)
            hits = sc.in_collision_batch(Q)
            collision_free = not bool(hits.any())
            if not collision_free:
                i = int(np.flatnonzero(hits)[0])
                details["collisions"] = [int(k) for k in np.flatnonzero(hits)]
                details["first_contacts"] = [list(p) for p in sc.contacts(Q[i])]
        ok_lc = within and collision_free is not False
        checked = "fk-recheck+limits" + ("+fcl(scene.in_collision_batch)" if scene is not None else "")
    return Validation(valid=bool(fk_ok.all()) and bool(ok_lc), collision_free=collision_free,
                      min_clearance_m=clearance, within_limits=within, checked_at=checked, details=details,
                      min_clearance_pair=base.min_clearance_pair if base is not None else None)
