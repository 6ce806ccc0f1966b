"""Robot models: spatial maths, DH chains, URDF arms, mobile bases, collision shapes."""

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
