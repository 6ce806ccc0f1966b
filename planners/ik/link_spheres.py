"""A coarse sphere model of an arm for smooth collision constraints, and symbolic link frames.

Per moving link, the points of all its collision geometries (mesh vertices, box corners,
capsule/cylinder end circles, sphere extreme points), in the link frame, are split along their
principal axis into at most ``max_per_link`` groups; each group gets the smallest enclosing
sphere about its bounding-box centre. A handful of spheres per link keeps an NLP small; it is a
model for optimization only — answers are always re-checked with FCL on the exact geometry.

``link_frames_expression(robot, q)`` gives the casadi 4x4 frame of every link (the same
indexing as ``robot.link_poses``): from the DH table for a ``SerialChain`` and from the
pinocchio joint placements and axes for a URDF arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere


@dataclass(frozen=True)
class LinkSpheres:
    """``link`` (S,) link indices, ``centre`` (S, 3) in the link frame (m), ``radius`` (S,) m."""

    link: np.ndarray
    centre: np.ndarray
    radius: np.ndarray

    @property
    def count(self) -> int:
        return int(self.radius.shape[0])

    def centres_world(self, link_poses: np.ndarray) -> np.ndarray:
        """World centres (S, 3) for link poses (L, 4, 4)."""
        T = link_poses[self.link]
        return np.einsum("sij,sj->si", T[:, :3, :3], self.centre) + T[:, :3, 3]


def _circle(radius: float, z: float, k: int = 8) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(k, z)])


def shape_points(shape) -> np.ndarray:
    """Points (P, 3) in the shape frame whose convex hull contains the shape (up to curvature)."""
    if isinstance(shape, Mesh):
        return np.asarray(shape.vertices, dtype=float)
    if isinstance(shape, Box):
        h = 0.5 * np.asarray(shape.size, dtype=float)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    if isinstance(shape, Sphere):
        r = shape.radius
        return np.vstack([np.eye(3) * r, -np.eye(3) * r])
    if isinstance(shape, Cylinder):
        return np.vstack([_circle(shape.radius, -0.5 * shape.length), _circle(shape.radius, 0.5 * shape.length)])
    if isinstance(shape, Capsule):
        r, h = shape.radius, 0.5 * shape.length
        return np.vstack([_circle(r, -h), _circle(r, h), [[0, 0, -h - r], [0, 0, h + r]]])
    raise TypeError(f"unsupported shape {type(shape).__name__}")


def end_effector_link(robot) -> int:
    """Index (into ``link_poses``) of the link that carries the end-effector frame."""
    if hasattr(robot, "pin_model") and hasattr(robot, "ee_frame_id"):
        return int(robot.pin_model.frames[int(robot.ee_frame_id)].parentJoint)
    return robot.dof


def fit_link_spheres(robot, max_per_link: int = 4, target_radius: float = 0.06,
                     skip_links: tuple[int, ...] = ()) -> LinkSpheres:
    """The coarse sphere model of ``robot``'s moving links.

    Link 0 (the base, which never moves) and the links in ``skip_links`` are left out.
    """
    by_link: dict[int, list[np.ndarray]] = {}
    for g in robot.geometries:
        if g.link == 0 or g.link in skip_links:
            continue
        P = shape_points(g.shape)
        off = np.asarray(g.offset, dtype=float)
        by_link.setdefault(g.link, []).append(P @ off[:3, :3].T + off[:3, 3])
    links, centres, radii = [], [], []
    for link in sorted(by_link):
        P = np.vstack(by_link[link])
        mean = P.mean(axis=0)
        _, _, Vt = np.linalg.svd(P - mean, full_matrices=False)
        t = (P - mean) @ Vt[0]
        extent = float(t.max() - t.min())
        k = int(np.clip(np.ceil(extent / (2 * target_radius)), 1, max_per_link))
        edges = np.linspace(t.min(), t.max(), k + 1)
        for b in range(k):
            sel = (t >= edges[b] - 1e-12) & (t <= edges[b + 1] + 1e-12)
            if not sel.any():
                continue
            G = P[sel]
            c = 0.5 * (G.min(axis=0) + G.max(axis=0))
            links.append(link)
            centres.append(c)
            radii.append(float(np.linalg.norm(G - c, axis=1).max()))
    return LinkSpheres(link=np.array(links, dtype=int), centre=np.array(centres).reshape(-1, 3),
                       radius=np.array(radii))


def _skew(w) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _urdf_joints(model) -> list[tuple[int, np.ndarray, np.ndarray, bool]]:
    """(parent, placement (4, 4), axis (3,), prismatic) per pinocchio joint 1 … njoints-1."""
    out = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        name = jm.shortname()
        prismatic = name.startswith("JointModelP")
        if name[-1] in "XYZ" and ("JointModelR" in name or "JointModelP" in name) and "Unaligned" not in name:
            axis = np.eye(3)["XYZ".index(name[-1])]
        elif "Unaligned" in name:
            axis = np.asarray(jm.axis, dtype=float)
            axis = axis / np.linalg.norm(axis)
        else:
            raise TypeError(f"joint {model.names[j]}: type {name} not supported in symbolic kinematics")
        out.append((int(model.parents[j]), np.asarray(model.jointPlacements[j].homogeneous), axis, prismatic))
    return out


def link_frames_expression(robot, q) -> list:
    """casadi 4x4 frames of every link for the symbolic ``q`` (dof×1), indexed like ``link_poses``."""
    import casadi as ca

    if hasattr(robot, "pin_model"):
        frames = [ca.DM.eye(4)]
        for j, (parent, M, axis, prismatic) in enumerate(_urdf_joints(robot.pin_model)):
            qj = q[j]
            if prismatic:
                motion = ca.vertcat(ca.horzcat(ca.DM.eye(3), ca.DM(axis) * qj), ca.DM([[0, 0, 0, 1]]))
            else:
                K = ca.DM(_skew(axis))
                Rm = ca.DM.eye(3) + ca.sin(qj) * K + (1 - ca.cos(qj)) * ca.mtimes(K, K)
                motion = ca.vertcat(ca.horzcat(Rm, ca.DM.zeros(3, 1)), ca.DM([[0, 0, 0, 1]]))
            frames.append(ca.mtimes(ca.mtimes(frames[parent], ca.DM(M)), motion))
        return frames
    frames = [ca.DM(robot.base)]
    for i, jt in enumerate(robot.joints):
        qi = q[i] + float(jt.offset)
        theta = float(jt.theta) if jt.prismatic else qi
        d = qi if jt.prismatic else float(jt.d)
        ct, st = ca.cos(theta), ca.sin(theta)
        c, s = float(np.cos(jt.alpha)), float(np.sin(jt.alpha))
        A = ca.vertcat(ca.horzcat(ct, -st * c, st * s, jt.a * ct), ca.horzcat(st, ct * c, -ct * s, jt.a * st),
                       ca.horzcat(0, s, c, d), ca.horzcat(0, 0, 0, 1))
        frames.append(ca.mtimes(frames[-1], A))
    return frames
