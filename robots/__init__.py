"""Robot models: spatial maths, DH chains, URDF arms, mobile bases, collision shapes."""

from .dh import DHJoint, SerialChain
from .geometry import Box, Capsule, CollisionGeometry, Cylinder, Mesh, Shape, Sphere, capsule_between
from .limits import JointLimits
from .model import ArmModel

__all__ = [
    "ArmModel",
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
]
