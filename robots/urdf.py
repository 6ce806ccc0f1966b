"""Arms built from URDF files through pinocchio: ``UrdfArm``, and the UR5 and Panda models.

The URDFs, SRDF and meshes come from the ``example-robot-data`` wheel, which installs them
under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` (found at run time,
never a fixed machine path).

Link frames: ``link_poses`` returns one frame per pinocchio joint of the (reduced) model,
index 0 being the universe (the base frame, identity) and index j the frame of joint j,
which for a URDF is the frame of that joint's child link. A collision shape hangs on the
link of its parent joint, offset by its placement in that joint frame, exactly as
pinocchio's ``GeometryObject`` does; shapes of links fused by fixed joints (or by joints
locked in a reduced model) land on the same link index.
"""

from __future__ import annotations

import os
import sys
import sysconfig
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

import numpy as np

from .geometry import Box, Capsule, CollisionGeometry, Cylinder, Mesh, Shape, Sphere
from .limits import JointLimits
from .model import ArmModel

# Batches up to this size go through pinocchio one configuration at a time (cheaper).
_SMALL_BATCH = 6


class RobotDataNotFoundError(FileNotFoundError):
    """The example-robot-data files (URDF, SRDF, meshes) are not installed where expected."""


class UnsupportedUrdfError(ValueError):
    """A URDF feature this module does not model (e.g. a joint type other than 1-DoF)."""


def example_robot_data_share() -> str:
    """The ``share`` folder holding ``example-robot-data/robots`` (pass it as a package dir).

    Looked up in the ``cmeel.prefix`` of this interpreter's purelib and platlib, then of
    every ``sys.path`` entry. Raises ``RobotDataNotFoundError`` when none has the data.
    """
    roots = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *sys.path]
    for root in roots:
        share = os.path.join(root, "cmeel.prefix", "share")
        if os.path.isdir(os.path.join(share, "example-robot-data", "robots")):
            return share
    raise RobotDataNotFoundError(
        "example-robot-data not found: no cmeel.prefix/share/example-robot-data/robots under "
        "site-packages; install it with `pip install example-robot-data`"
    )


def example_robot_data_path(relative: str) -> str:
    """Absolute path of ``relative`` inside ``example-robot-data/robots``; must exist."""
    path = os.path.join(example_robot_data_share(), "example-robot-data", "robots", relative)
    if not os.path.exists(path):
        raise RobotDataNotFoundError(f"example-robot-data file missing: {path}")
    return path


def _se3_matrix(M) -> np.ndarray:
    return np.array(M.homogeneous)


def shape_from_coal(geometry, source: str = "") -> Shape:
    """Our shape for a coal geometry (Box, Sphere, Cylinder, Capsule, or a BVH triangle mesh)."""
    import coal

    if isinstance(geometry, coal.Box):
        return Box(size=tuple(float(x) for x in 2.0 * np.asarray(geometry.halfSide)))
    if isinstance(geometry, coal.Sphere):
        return Sphere(radius=float(geometry.radius))
    if isinstance(geometry, coal.Cylinder):
        return Cylinder(radius=float(geometry.radius), length=2.0 * float(geometry.halfLength))
    if isinstance(geometry, coal.Capsule):
        return Capsule(radius=float(geometry.radius), length=2.0 * float(geometry.halfLength))
    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.array(geometry.vertices(), dtype=float).reshape(-1, 3)
        faces = np.array(
            [[t[0], t[1], t[2]] for t in (geometry.tri_indices(i) for i in range(geometry.num_tris))],
            dtype=np.int64,
        ).reshape(-1, 3)
        return Mesh(vertices=vertices, faces=faces, source=source)
    raise UnsupportedUrdfError(f"collision geometry {type(geometry).__name__} ({source}) is not supported")


def srdf_disabled_links(srdf_path: str) -> set[frozenset[str]]:
    """Link pairs of every ``<disable_collisions link1=… link2=…/>`` in an SRDF file."""
    try:
        root = ET.parse(srdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotDataNotFoundError(f"cannot read SRDF {srdf_path}: {exc}") from None
    return {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}


@dataclass(frozen=True)
class _ChainJoint:
    """One 1-DoF joint of the tree: parent index, fixed placement, motion axis, kind."""

    parent: int
    placement: np.ndarray  # (4, 4) in the parent joint frame
    axis: np.ndarray  # (3,) unit, in the joint frame
    prismatic: bool
    aligned: int  # 0/1/2 when the axis is +x/+y/+z, else -1


_AXES = {"X": 0, "Y": 1, "Z": 2}
_ALIGNED_JOINTS = tuple(f"JointModel{kind}{axis}" for kind in "RP" for axis in "XYZ")


def _chain_joint(model, j: int) -> _ChainJoint:
    jm = model.joints[j]
    short = jm.shortname()
    if jm.nq != 1 or jm.nv != 1:
        raise UnsupportedUrdfError(f"joint {model.names[j]} ({short}) is not a 1-DoF joint")
    if short in _ALIGNED_JOINTS:
        k = _AXES[short[-1]]
        axis = np.eye(3)[k]
        prismatic = short[-2] == "P"
    elif short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.array(jm.extract().axis, dtype=float)
        axis /= np.linalg.norm(axis)
        k = -1
        prismatic = short == "JointModelPrismaticUnaligned"
    else:
        raise UnsupportedUrdfError(f"joint {model.names[j]}: joint type {short} is not supported")
    return _ChainJoint(
        parent=int(model.parents[j]), placement=_se3_matrix(model.jointPlacements[j]),
        axis=axis, prismatic=prismatic, aligned=k,
    )


CONTINUOUS_BOUND = np.pi  # rad: a continuous joint is planned in [−π, π]


def urdf_text_without_continuous(urdf_path: str) -> tuple[str | None, tuple[str, ...], tuple[str, ...]]:
    """The URDF's XML with every ``continuous`` joint written as a revolute one bounded to ±π,
    the names of those joints, and of those among them with no velocity bound (urdfdom needs one
    on a revolute joint: 0 is written and ``build_pinocchio_models`` restores inf); ``(None, (), ())``
    when the URDF has no continuous joint (it is then loaded from its file unchanged)."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise RobotDataNotFoundError(f"cannot load URDF {urdf_path}: {exc}") from None
    joints = [j for j in root.iter("joint") if j.get("type") == "continuous"]
    if not joints:
        return None, (), ()
    unbounded = []
    for joint in joints:
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        if limit.get("velocity") is None:
            unbounded.append(joint.get("name"))
        for key, value in (("effort", "0"), ("velocity", "0")):
            limit.set(key, limit.get(key, value))
        limit.set("lower", repr(-CONTINUOUS_BOUND))
        limit.set("upper", repr(CONTINUOUS_BOUND))
    return ET.tostring(root, encoding="unicode"), tuple(j.get("name") for j in joints), tuple(unbounded)


def load_pinocchio_model(urdf_path: str):
    """The pinocchio model of a URDF file, continuous joints as revolute ±π (see ``UrdfArm``)."""
    import pinocchio as pin

    text, _, unbounded = urdf_text_without_continuous(urdf_path)
    try:
        model = pin.buildModelFromUrdf(urdf_path) if text is None else pin.buildModelFromXML(text)
    except (RuntimeError, ValueError, OSError) as exc:
        raise RobotDataNotFoundError(str(exc)) from None
    _unbound_velocities(model, unbounded)
    return model


def build_pinocchio_models(name: str, urdf_path: str, package_dirs: list[str]):
    """(model, collision geometry model, continuous joint names) of a URDF file."""
    import pinocchio as pin

    text, continuous, unbounded = urdf_text_without_continuous(urdf_path)
    try:
        if text is None:
            model, geom = pin.buildModelsFromUrdf(urdf_path, package_dirs=package_dirs,
                                                  geometry_types=pin.GeometryType.COLLISION)
        else:
            model = pin.buildModelFromXML(text)
            geom = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION, package_dirs=package_dirs)
    except (RuntimeError, ValueError, OSError) as exc:
        raise RobotDataNotFoundError(f"{name}: cannot load URDF {urdf_path}: {exc}") from None
    if isinstance(geom, tuple | list):
        geom = geom[0]
    _unbound_velocities(model, unbounded)
    return model, geom, continuous


def _unbound_velocities(model, joint_names: tuple[str, ...]) -> None:
    v = np.array(model.velocityLimit)
    for jname in joint_names:
        v[model.joints[model.getJointId(jname)].idx_v] = np.inf
    model.velocityLimit = v


def wrap_continuous(value: float) -> float:
    """A continuous joint's angle (rad) as the same angle in [−π, π]."""
    value = float(value)
    if -CONTINUOUS_BOUND <= value <= CONTINUOUS_BOUND:
        return value
    wrapped = (value + np.pi) % (2.0 * np.pi) - np.pi
    return CONTINUOUS_BOUND if wrapped == -np.pi and value > 0 else wrapped


def _checked_base_pose(base_pose, name: str) -> np.ndarray:
    B = np.array(base_pose, dtype=float)
    if B.shape != (4, 4) or not np.all(np.isfinite(B)) or not np.allclose(B[3], [0, 0, 0, 1]):
        raise ValueError(f"{name}: base_pose must be a finite homogeneous transform (4, 4)")
    if not np.allclose(B[:3, :3] @ B[:3, :3].T, np.eye(3), atol=1e-9) or np.linalg.det(B[:3, :3]) < 0:
        raise ValueError(f"{name}: base_pose's rotation is not a rotation matrix")
    return B


def _place_base(model, geom, B: np.ndarray) -> None:
    """Put the URDF root at world pose ``B``: joints, frames and shapes hanging from the universe
    (pinocchio joint 0) are moved by ``B``; everything else is relative to them."""
    import pinocchio as pin

    if np.array_equal(B, np.eye(4)):
        return
    M = pin.SE3(B[:3, :3].copy(), B[:3, 3].copy())
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = M * model.jointPlacements[j]
    for i in range(1, len(model.frames)):
        frame = model.frames[i]
        if frame.parentJoint == 0:
            frame.placement = M * frame.placement
            model.frames[i] = frame
    for i, g in enumerate(geom.geometryObjects):
        if g.parentJoint == 0:
            g.placement = M * g.placement
            geom.geometryObjects[i] = g


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class UrdfArm(ArmModel):
    """A fixed-base arm from a URDF (pinocchio model), all joints 1-DoF revolute or prismatic.

    ``pin_model`` / ``pin_data`` are the pinocchio (reduced) model and a scratch data of this
    instance; ``ee_frame_id`` indexes ``pin_model.frames``. Do not modify ``pin_model``:
    kinematics, limits and geometry are read from it once, at construction.

    Parameters: ``urdf_path``; ``package_dirs`` for ``package://`` mesh URIs; ``ee_frame``
    (a frame name of the URDF); ``locked_joints`` {joint name: value} removed with
    ``pin.buildReducedModel`` (the value fixes them); ``home`` (dof,); optional
    ``velocity``/``acceleration``/``jerk`` (dof,) overriding the URDF (which has velocity
    only; missing bounds are inf); ``limits_source`` cites them; ``srdf_path`` whose
    ``disable_collisions`` pairs are allowed (plus shapes on the same rigid link; without
    an SRDF, shapes on adjacent links are allowed too); ``base_pose`` (4, 4), the pose of the
    URDF's root link in the world frame (default identity): every frame, link pose and Jacobian
    this arm returns is then in the world frame.

    A ``continuous`` joint is modelled as a revolute joint bounded to [−π, π] (``CONTINUOUS_BOUND``,
    the bounds MoveIt's OMPL interface samples a continuous joint in); ``continuous_joints`` names
    them, so a reader can wrap their values into that range (``wrap_continuous``).
    """

    def __init__(
        self,
        name: str,
        urdf_path: str,
        *,
        ee_frame: str,
        home,
        package_dirs: list[str] | None = None,
        locked_joints: dict[str, float] | None = None,
        srdf_path: str | None = None,
        velocity=None,
        acceleration=None,
        jerk=None,
        limits_source: str = "",
        base_pose=None,
    ) -> None:
        import pinocchio as pin

        self._init_args = (name, urdf_path, dict(
            ee_frame=ee_frame, home=np.array(home, dtype=float), package_dirs=list(package_dirs or []),
            locked_joints=dict(locked_joints or {}), srdf_path=srdf_path, velocity=velocity,
            acceleration=acceleration, jerk=jerk, limits_source=limits_source,
            base_pose=None if base_pose is None else np.array(base_pose, dtype=float),
        ))
        self.name = name
        self.urdf_path = urdf_path
        self.srdf_path = srdf_path
        full, geom, self.continuous_joints = build_pinocchio_models(name, urdf_path, package_dirs or [])
        locked_joints = dict(locked_joints or {})
        if locked_joints:
            q_ref = pin.neutral(full)
            ids = []
            for jname, value in locked_joints.items():
                if not full.existJointName(jname):
                    raise UnsupportedUrdfError(f"{name}: no joint {jname!r} to lock in {urdf_path}")
                jid = full.getJointId(jname)
                q_ref[full.joints[jid].idx_q] = value
                ids.append(jid)
            model, geom = pin.buildReducedModel(full, geom, ids, q_ref)
        else:
            model = full
        self.base_pose = np.eye(4) if base_pose is None else _checked_base_pose(base_pose, name)
        _place_base(model, geom, self.base_pose)
        self.locked_joints = MappingProxyType(locked_joints)
        self.pin_model = model
        self.pin_data = model.createData()
        self._pin_geometry = geom
        if not model.existFrame(ee_frame):
            raise UnsupportedUrdfError(f"{name}: end-effector frame {ee_frame!r} not in {urdf_path}")
        self.ee_frame = ee_frame
        self.ee_frame_id = int(model.getFrameId(ee_frame))

        self._chain = tuple(_chain_joint(model, j) for j in range(1, model.njoints))
        frame = model.frames[self.ee_frame_id]
        self._ee_joint = int(frame.parentJoint)
        self._ee_placement = _se3_matrix(frame.placement)
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        self.link_names = tuple(self._link_name(j) for j in range(model.njoints))
        self.revolute = np.array([not cj.prismatic for cj in self._chain])

        n = model.nq
        self.limits = JointLimits.make(
            np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit),
            np.array(model.velocityLimit) if velocity is None else velocity,
            acceleration, jerk, source=limits_source,
        )
        self.home = np.asarray(home, dtype=float).reshape(-1)
        if self.home.shape != (n,):
            raise ValueError(f"{name}: home needs {n} values, got {self.home.shape[0]}")
        if not self.limits.within(self.home):
            raise ValueError(f"{name}: home outside the joint limits: {self.limits.violations(self.home)}")

        self.geometries = tuple(
            CollisionGeometry(
                name=g.name, link=int(g.parentJoint),
                shape=shape_from_coal(g.geometry, g.meshPath if g.meshPath not in ("", "BOX") else g.name),
                offset=_se3_matrix(g.placement),
            )
            for g in geom.geometryObjects
        )
        # Geometry name -> the URDF link it was declared on (before fixed/locked joints merged links).
        self.geometry_links = MappingProxyType(
            {g.name: model.frames[g.parentFrame].name for g in geom.geometryObjects}
        )
        self.allowed_collisions = self._allowed_pairs(srdf_path)

    def _link_name(self, j: int) -> str:
        """The URDF link whose frame coincides with joint j's frame (joint name as fallback)."""
        if j == 0:
            # The root link: the body frame on the universe whose parent frame is the universe.
            for f in self.pin_model.frames:
                if f.parentJoint == 0 and str(f.type).endswith("BODY"):
                    return f.name
            return "universe"
        for f in self.pin_model.frames:
            if f.parentJoint == j and str(f.type).endswith("BODY") and f.placement.isIdentity(1e-12):
                return f.name
        return self.pin_model.names[j]

    def _allowed_pairs(self, srdf_path: str | None) -> frozenset[frozenset[str]]:
        disabled = srdf_disabled_links(srdf_path) if srdf_path else set()
        pairs = set()
        for a in self.geometries:
            for b in self.geometries:
                if a.name >= b.name:
                    continue
                la, lb = self.geometry_links[a.name], self.geometry_links[b.name]
                rigid = a.link == b.link
                adjacent = not srdf_path and abs(a.link - b.link) <= 1
                if rigid or adjacent or frozenset((la, lb)) in disabled:
                    pairs.add(frozenset((a.name, b.name)))
        return frozenset(pairs)

    def __copy__(self) -> UrdfArm:
        """A copy with its own pinocchio model and data (the arrays stay shared, read-only)."""
        import pinocchio as pin

        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.pin_model = pin.Model(self.pin_model)
        new.pin_data = new.pin_model.createData()
        return new

    def __reduce__(self):
        """Pickled as its construction arguments (pinocchio and coal objects are rebuilt)."""
        name, urdf_path, kwargs = self._init_args
        return (_rebuild_urdf_arm, (name, urdf_path, kwargs))

    def joint_tree(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The joint tree the batch FK walks, as arrays for compiled code (new copies).

        Returns parent (J,) int64 (the link joint j hangs from: 0 = base, k = after joint k − 1),
        placement (J, 3, 4) of joint j's frame in that link's frame (rotation | translation, m),
        axis (J, 3) unit motion axis in joint j's frame, prismatic (J,) bool. Link j + 1 =
        link parent[j] · placement[j] · (rotation by q_j about axis[j], or translation by q_j
        along it): pinocchio's ``oMi[i] = oMi[parent] · jointPlacement · M(q)``.
        """
        chain = self._chain
        return (
            np.array([cj.parent for cj in chain], dtype=np.int64),
            np.ascontiguousarray(np.array([cj.placement[:3, :] for cj in chain], dtype=float).reshape(-1, 3, 4)),
            np.array([cj.axis for cj in chain], dtype=float).reshape(-1, 3),
            np.array([cj.prismatic for cj in chain], dtype=np.bool_),
        )

    # ---- single configuration (pinocchio) --------------------------------------------
    def fk(self, q) -> np.ndarray:
        import pinocchio as pin

        q = self.check_configuration(q)
        pin.forwardKinematics(self.pin_model, self.pin_data, q)
        return np.array(pin.updateFramePlacement(self.pin_model, self.pin_data, self.ee_frame_id).homogeneous)

    def link_poses(self, q) -> np.ndarray:
        import pinocchio as pin

        q = self.check_configuration(q)
        pin.forwardKinematics(self.pin_model, self.pin_data, q)
        return np.array([M.homogeneous for M in self.pin_data.oMi])

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the end-effector frame origin, rows [v; ω], base axes.

        pinocchio ``computeFrameJacobian`` in ``LOCAL_WORLD_ALIGNED``.
        """
        import pinocchio as pin

        q = self.check_configuration(q)
        return np.array(pin.computeFrameJacobian(self.pin_model, self.pin_data, q, self.ee_frame_id,
                                                 pin.LOCAL_WORLD_ALIGNED))

    # ---- batches (numpy over N) ------------------------------------------------------
    def _check_batch(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.dof:
            raise ValueError(f"{self.name}: expected configurations of shape (N, {self.dof}), got {Q.shape}")
        return Q

    def _walk(self, Q: np.ndarray, upto: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """World rotations (N, 3, 3) and positions (N, 3) of joints 0 … upto, for Q (N, dof).

        ``oMi[j] = oMi[parent] · placement_j · motion_j(q_j)``: the product ``R_parent ·
        R_placement`` is one broadcast matmul against a constant (3, 3); the joint rotation
        then only mixes two of its columns (axis-aligned joints) or adds Rodrigues terms.
        """
        N = Q.shape[0]
        Rs = [np.broadcast_to(np.eye(3), (N, 3, 3))]
        ps = [np.zeros((N, 3))]
        for j in range(1, upto + 1):
            cj = self._chain[j - 1]
            Rp, pp = Rs[cj.parent], ps[cj.parent]
            A = Rp @ cj.placement[:3, :3]
            p = pp + Rp @ cj.placement[:3, 3]
            q = Q[:, j - 1]
            if cj.prismatic:
                p = p + (A @ cj.axis) * q[:, None]
                R = A
            elif cj.aligned >= 0:
                c, s = np.cos(q)[:, None], np.sin(q)[:, None]
                u, v = (cj.aligned + 1) % 3, (cj.aligned + 2) % 3
                R = np.empty((N, 3, 3))
                R[:, :, cj.aligned] = A[:, :, cj.aligned]
                R[:, :, u] = c * A[:, :, u] + s * A[:, :, v]
                R[:, :, v] = c * A[:, :, v] - s * A[:, :, u]
            else:
                K = _skew(cj.axis)
                c, s = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
                R = A + s * (A @ K) + (1.0 - c) * (A @ (K @ K))
            Rs.append(R)
            ps.append(p)
        return Rs, ps

    def link_poses_batch(self, Q) -> np.ndarray:
        Q = self._check_batch(Q)
        if Q.shape[0] <= _SMALL_BATCH:
            # The numpy tree walk has a fixed cost of ~80 µs; pinocchio does one configuration
            # in ~12 µs, so a few configurations are cheaper one by one.
            return np.array([self.link_poses(q) for q in Q]).reshape(Q.shape[0], -1, 4, 4)
        Rs, ps = self._walk(Q, len(self._chain))
        out = np.zeros((Q.shape[0], len(Rs), 4, 4))
        for j, (R, p) in enumerate(zip(Rs, ps, strict=True)):
            out[:, j, :3, :3] = R
            out[:, j, :3, 3] = p
        out[:, :, 3, 3] = 1.0
        return out

    def fk_batch(self, Q) -> np.ndarray:
        Q = self._check_batch(Q)
        Rs, ps = self._walk(Q, self._ee_joint)
        R, p = Rs[self._ee_joint], ps[self._ee_joint]
        out = np.zeros((Q.shape[0], 4, 4))
        out[:, :3, :3] = R @ self._ee_placement[:3, :3]
        out[:, :3, 3] = p + R @ self._ee_placement[:3, 3]
        out[:, 3, 3] = 1.0
        return out

    # ---- casadi ----------------------------------------------------------------------
    def fk_expression(self, q):
        """End-effector pose as a casadi 4x4 expression of the symbolic ``q`` (SX or MX, dof×1).

        The same joint tree as ``fk_batch`` (placements and axes read from pinocchio).
        """
        import casadi as ca

        frames = [ca.DM.eye(4)]
        for j in range(1, self._ee_joint + 1):
            cj = self._chain[j - 1]
            qj = q[j - 1]
            M = ca.DM(cj.placement)
            if cj.prismatic:
                motion = ca.vertcat(
                    ca.horzcat(ca.DM.eye(3), ca.DM(cj.axis) * qj), ca.DM([[0, 0, 0, 1]])
                )
            else:
                K = ca.DM(_skew(cj.axis))
                Rm = ca.DM.eye(3) + ca.sin(qj) * K + (1 - ca.cos(qj)) * ca.mtimes(K, K)
                motion = ca.vertcat(ca.horzcat(Rm, ca.DM.zeros(3, 1)), ca.DM([[0, 0, 0, 1]]))
            frames.append(ca.mtimes(ca.mtimes(frames[cj.parent], M), motion))
        return ca.mtimes(frames[self._ee_joint], ca.DM(self._ee_placement))

    @cached_property
    def casadi_fk(self):
        """casadi Function ``fk(q[dof]) -> T[4x4]``, built once per model copy."""
        import casadi as ca

        q = ca.SX.sym("q", self.dof)
        return ca.Function("fk", [q], [self.fk_expression(q)], ["q"], ["T"])


def _rebuild_urdf_arm(name: str, urdf_path: str, kwargs: dict) -> UrdfArm:
    return UrdfArm(name, urdf_path, **kwargs)


# ---- the catalog's URDF robots -------------------------------------------------------
UR5_HOME = (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0)
PANDA_HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)

# Franka Emika "Robot and interface specifications" (FCI documentation, control parameters),
# per joint 1-7.
PANDA_ACCELERATION = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)  # rad/s²
PANDA_JERK = (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0)  # rad/s³
PANDA_VELOCITY = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)  # rad/s


def build_ur5() -> UrdfArm:
    """Universal Robots UR5 (``ur_description/urdf/ur5_robot.urdf``), 6 joints, end-effector ``tool0``.

    ``tool0`` is the ROS-Industrial flange frame (the URDF also has ``ee_link``, rotated so
    its x axis points out of the flange). Home: shoulder lifted, elbow bent, wrist down.
    Allowed collisions: the ``disable_collisions`` pairs of example-robot-data's ``ur5.srdf``
    (adjacent links, and the forearm against wrists 1–3) and shapes on one rigid link.
    """
    from .urdf_loader import load_urdf_robot

    return load_urdf_robot(
        example_robot_data_path("ur_description/urdf/ur5_robot.urdf"),
        example_robot_data_path("ur_description/srdf/ur5.srdf"),
        name="ur5", ee_frame="tool0", home=UR5_HOME, package_dirs=[example_robot_data_share()],
        limits_source=("position and velocity: example-robot-data ur5_robot.urdf <limit>; "
                       "acceleration and jerk: not given there, unknown (inf)"),
    )


PANDA_MAX_FINGER_OPENING = 0.08


def build_panda(finger_opening: float = 0.04) -> UrdfArm:
    """Franka Emika Panda (``panda_description/urdf/panda.urdf``), its SRDF group ``arm`` (7 joints).

    The two finger joints, outside the group, are held at ``finger_opening`` m each. The URDF's
    range is 0 … 0.04 (0.04 = fully open); up to 0.08 is accepted because problem data can state a
    wider opening (the MotionBenchMaker start states say 0.065, and with 0.04 the closed-in
    fingers touch the grasp target in 27 of the 40 cage goals, while 0.065 clears all of them).
    End-effector ``panda_hand_tcp``. Home [0, −0.785, 0, −2.356, 0, 1.571, 0.785] (the SRDF
    "default" pose; ``pin.neutral`` is outside the joint-4 limits). Allowed collisions: the
    SRDF's ``disable_collisions`` pairs and shapes on one rigid link (hand and fingers are rigid on link 7 once locked).
    """
    from .urdf_loader import load_urdf_robot

    try:
        opening = float(finger_opening)
    except (TypeError, ValueError):
        raise ValueError(f"panda: finger_opening must be a number (m), got {finger_opening!r}") from None
    if not 0.0 <= opening <= PANDA_MAX_FINGER_OPENING:
        raise ValueError(f"panda: finger_opening must lie in [0, {PANDA_MAX_FINGER_OPENING}] m, got {opening}")
    return load_urdf_robot(
        example_robot_data_path("panda_description/urdf/panda.urdf"),
        example_robot_data_path("panda_description/srdf/panda.srdf"), "arm",
        name="panda", ee_frame="panda_hand_tcp", home=PANDA_HOME, package_dirs=[example_robot_data_share()],
        joint_values={"panda_finger_joint1": opening, "panda_finger_joint2": opening},
        velocity=PANDA_VELOCITY, acceleration=PANDA_ACCELERATION, jerk=PANDA_JERK,
        limits_source=("position: example-robot-data panda.urdf <limit> (equal to the Franka datasheet); "
                       "velocity, acceleration, jerk: Franka Emika 'Robot and interface specifications' "
                       "(FCI docs, control parameters)"),
    )
