"""Named data the compiled arm kernels (``_rrt_kernel``, ``_shortcut_kernel``) take.

Named tuples of arrays and numbers: numba passes them to compiled code as one argument and reads
their fields by name, so a kernel's signature says what it gets instead of listing two dozen
positional arrays. This module imports no numba (building the tables costs nothing).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class SphereTables(NamedTuple):
    """The sphere model of one scene as the sphere kernel reads it (layout: ``planners/_sphere_kernel``).

    ``weights`` (J,) the validator's motion bound (m/rad), which spaces the samples; ``body_weights``
    (NB, J) the same per body, which grows each body's spheres on swept edges; ``edge_bodies`` the body nodes the
    whole-edge screen tests against the world (every moving body when edges are swept);
    ``reach_bodies`` the bodies that can reach an obstacle at all (the unswept first-hit test);
    ``n_bodies`` body-node count; ``stack_size`` the tree walk's stack depth; then the kinematics
    (``j_f``, ``j_i``), the sphere tree (``n_f``, ``n_i``, ``c_f``), the obstacles (``o_f``,
    ``o_cyl``, ``o_ball``) and the self-collision pairs (``bp_i``, ``gp``).
    """

    weights: np.ndarray
    body_weights: np.ndarray
    edge_bodies: np.ndarray
    reach_bodies: np.ndarray
    n_bodies: int
    stack_size: int
    j_f: np.ndarray
    j_i: np.ndarray
    n_f: np.ndarray
    n_i: np.ndarray
    c_f: np.ndarray
    o_f: np.ndarray
    o_cyl: np.ndarray
    o_ball: np.ndarray
    bp_i: np.ndarray
    gp: np.ndarray


class EdgeRule(NamedTuple):
    """How an edge is cut and screened: ``resolution`` (m) of the motion bound between samples,
    ``swept``: spheres grown by half the motion between samples."""

    resolution: float
    swept: bool


class Tree(NamedTuple):
    """One RRT-Connect tree as arrays owned by the caller (capacity ``cap``): ``nodes`` (cap, J) and
    the same nodes joint-major in ``columns`` (J, cap) (the nearest-neighbour scan reads these),
    ``parent`` (cap,) (-1 at a root) and ``radius`` (cap,) each node's sampling radius (rad; inf:
    unbounded; ``Domain``)."""

    nodes: np.ndarray
    columns: np.ndarray
    parent: np.ndarray
    radius: np.ndarray


class Trees(NamedTuple):
    """The two trees of a search: ``start`` rooted at the start, ``goal`` at the goals."""

    start: Tree
    goal: Tree


class Growth(NamedTuple):
    """RRT-Connect's step rules: ``step`` the extend length (rad, L2), ``max_connect_nodes`` the
    most nodes one greedy connect adds."""

    step: float
    max_connect_nodes: int
    extend_prefix: bool


class Domain(NamedTuple):
    """Dynamic-domain sampling (Yershova, Jaillet, Siméon & LaValle, ICRA 2005): a sample farther
    than its nearest node's radius (rad, L2) is skipped. A node's radius starts unbounded; a failed
    extension from it sets it to ``radius`` (then shrinks it by the factor 1 − ``alpha``, down to
    ``min_radius``), a successful one widens a bounded radius by 1 + ``alpha``. ``radius`` = inf: off."""

    radius: float
    alpha: float
    min_radius: float


UNIFORM = Domain(np.inf, 0.0, 0.0)
"""No dynamic domain: every sample is used."""


def sphere_tables(spheres, swept: bool) -> SphereTables | None:
    """The ``SphereTables`` of a ``SphereChecker`` for edges screened ``swept`` or not; None when a
    fixed body touches the world (every configuration collides)."""
    raw = spheres.search_tables(swept)
    return None if raw is None else SphereTables(*raw)
