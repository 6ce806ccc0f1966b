"""Robot models: spatial maths, DH chains, URDF arms, mobile bases, collision shapes.

The names below are imported on first use (PEP 562): a problem file's parser that needs
``spatial`` does not import the URDF loader, the DH chains or the mobile bases.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import lazy_exports

if TYPE_CHECKING:  # the names, for type checkers and readers; imported on first use below
    from .catalog import RobotParameterError, UnknownRobotError, list_robots, load_robot
    from .dh import DHJoint, SerialChain
    from .geometry import Box, Capsule, CollisionGeometry, Cylinder, Mesh, Shape, Sphere, capsule_between
    from .limits import JointLimits
    from .mobile import PRESETS, KinematicConstraintError, MobileBase, load_base
    from .model import ArmModel
    from .spatial import (
        axis_angle_to_matrix,
        euler_zyx_to_matrix,
        euler_zyz_to_matrix,
        inverse_transform,
        matrix_to_axis_angle,
        matrix_to_euler_zyx,
        matrix_to_euler_zyz,
        matrix_to_quat,
        matrix_to_rotvec,
        matrix_to_rpy,
        pose_error,
        quat_to_matrix,
        rotvec_to_matrix,
        rotx,
        roty,
        rotz,
        rpy_to_matrix,
        transform,
    )
    from .srdf import SrdfError
    from .urdf import RobotDataNotFoundError, UnsupportedUrdfError, UrdfArm
    from .urdf_loader import NoSrdfWarning, load_urdf_robot
    from .wheels import Wheel, WheelType

# Each public name and the submodule that defines it: importing the package imports none of them.
_EXPORTS = {
    "RobotParameterError": "catalog",
    "UnknownRobotError": "catalog",
    "list_robots": "catalog",
    "load_robot": "catalog",
    "DHJoint": "dh",
    "SerialChain": "dh",
    "Box": "geometry",
    "Capsule": "geometry",
    "CollisionGeometry": "geometry",
    "Cylinder": "geometry",
    "Mesh": "geometry",
    "Shape": "geometry",
    "Sphere": "geometry",
    "capsule_between": "geometry",
    "JointLimits": "limits",
    "PRESETS": "mobile",
    "KinematicConstraintError": "mobile",
    "MobileBase": "mobile",
    "load_base": "mobile",
    "ArmModel": "model",
    "axis_angle_to_matrix": "spatial",
    "euler_zyx_to_matrix": "spatial",
    "euler_zyz_to_matrix": "spatial",
    "inverse_transform": "spatial",
    "matrix_to_axis_angle": "spatial",
    "matrix_to_euler_zyx": "spatial",
    "matrix_to_euler_zyz": "spatial",
    "matrix_to_quat": "spatial",
    "matrix_to_rotvec": "spatial",
    "matrix_to_rpy": "spatial",
    "pose_error": "spatial",
    "quat_to_matrix": "spatial",
    "rotvec_to_matrix": "spatial",
    "rotx": "spatial",
    "roty": "spatial",
    "rotz": "spatial",
    "rpy_to_matrix": "spatial",
    "transform": "spatial",
    "SrdfError": "srdf",
    "RobotDataNotFoundError": "urdf",
    "UnsupportedUrdfError": "urdf",
    "UrdfArm": "urdf",
    "NoSrdfWarning": "urdf_loader",
    "load_urdf_robot": "urdf_loader",
    "Wheel": "wheels",
    "WheelType": "wheels",
}

__all__ = [
    "ArmModel",
    "RobotParameterError",
    "UnknownRobotError",
    "axis_angle_to_matrix",
    "euler_zyx_to_matrix",
    "euler_zyz_to_matrix",
    "inverse_transform",
    "list_robots",
    "load_robot",
    "load_urdf_robot",
    "NoSrdfWarning",
    "RobotDataNotFoundError",
    "SrdfError",
    "UnsupportedUrdfError",
    "UrdfArm",
    "matrix_to_axis_angle",
    "matrix_to_euler_zyx",
    "matrix_to_euler_zyz",
    "matrix_to_quat",
    "matrix_to_rotvec",
    "matrix_to_rpy",
    "pose_error",
    "quat_to_matrix",
    "rotvec_to_matrix",
    "rotx",
    "roty",
    "rotz",
    "rpy_to_matrix",
    "transform",
    "Box",
    "Capsule",
    "CollisionGeometry",
    "Cylinder",
    "DHJoint",
    "JointLimits",
    "Mesh",
    "SerialChain",
    "Shape",
    "Sphere",
    "capsule_between",
    "PRESETS",
    "KinematicConstraintError",
    "MobileBase",
    "load_base",
    "Wheel",
    "WheelType",
]


# Each public name is imported from its submodule on first use (PEP 562), then kept here.
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
