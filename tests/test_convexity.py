"""Convexity of meshes (``clearance.is_convex``) and the per-content hull cache.

Truth: the brute-force definition for a closed triangle mesh: it is convex exactly when every
vertex lies on the inner side of (or on) every face's plane. Evaluated here face by face over
all vertices, independently of Qhull's facets and of the validator's volume comparison.
"""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners import clearance
from motionkit.robots.geometry import Mesh

# Triangles of a unit cube's six faces, outward (vertex i = (x, y, z) bits of i).
_CUBE_FACES = np.array([
    [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
    [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
])


def _cube() -> Mesh:
    V = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
    return Mesh(V, _CUBE_FACES.copy())


def _dented_cube(depth: float) -> Mesh:
    """The unit cube with its top face (z = 1) replaced by a four-triangle fan to a centre vertex
    pushed down by ``depth`` (m): a pyramid-shaped dent of volume depth / 3."""
    cube = _cube()
    V = np.vstack([cube.vertices, [0.5, 0.5, 1.0 - depth]])
    top = [f for f in _CUBE_FACES.tolist() if all(cube.vertices[k][2] == 1.0 for k in f)]
    keep = [f for f in _CUBE_FACES.tolist() if f not in top]
    # The top square's corners counter-clockwise seen from +z: the fan's triangles face outward.
    ring = sorted({k for f in top for k in f}, key=lambda k: np.arctan2(V[k][1] - 0.5, V[k][0] - 0.5))
    fan = [[ring[i], ring[(i + 1) % 4], 8] for i in range(4)]
    return Mesh(V, np.array(keep + fan))


def _l_prism() -> Mesh:
    """An L-shaped prism (2 x 2 x 1 m with a 1 x 1 notch): non-convex, volume 3 m³."""
    poly = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)  # counter-clockwise
    n = len(poly)
    V = np.vstack([np.column_stack([poly, np.zeros(n)]), np.column_stack([poly, np.ones(n)])])
    fan = [[0, i, i + 1] for i in range(1, n - 1)]  # the L is star-shaped from vertex 0
    faces = [[n + a, n + b, n + c] for a, b, c in fan] + [[a, c, b] for a, b, c in fan]
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, n + j], [i, n + j, n + i]]
    return Mesh(V, np.array(faces))


def _sphere_hull(n: int, seed: int = 0) -> Mesh:
    """A convex polytope with ``n`` vertices on the unit sphere (its Qhull triangulation, outward)."""
    from scipy.spatial import ConvexHull

    P = np.random.default_rng(seed).normal(size=(n, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    h = ConvexHull(P)
    F = h.simplices.copy()
    normals = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    flip = np.einsum("ij,ij->i", normals, P[F[:, 0]]) < 0
    F[flip] = F[flip][:, ::-1]
    return Mesh(P, F)


def brute_force_convex(mesh: Mesh, tol_m: float = 1e-9) -> bool:
    """Every vertex on the inner side of every face's plane (outward faces of a closed mesh)."""
    V, F = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
    for f in F:
        n = np.cross(V[f[1]] - V[f[0]], V[f[2]] - V[f[0]])
        n /= np.linalg.norm(n)
        if ((V - V[f[0]]) @ n).max() > tol_m:
            return False
    return True


def _answer(mesh: Mesh) -> bool:
    _, planes, volume = clearance.convex_hull(mesh)
    return clearance.is_convex(mesh, planes, volume)


@pytest.mark.parametrize("name, mesh", [
    ("cube", _cube()),
    ("sphere polytope", _sphere_hull(400)),
    ("deep dent", _dented_cube(0.2)),
    ("shallow dent", _dented_cube(1e-3)),  # 0.03 % of the volume: only the plane test sees it
    ("L-shape", _l_prism()),
])
def test_convexity_matches_the_brute_force_definition(name, mesh):
    truth = brute_force_convex(mesh)
    assert truth == (name in ("cube", "sphere polytope"))
    assert _answer(mesh) is truth


def test_the_volumes_are_the_closed_forms():
    assert clearance.mesh_volume(_cube()) == pytest.approx(1.0)
    assert clearance.mesh_volume(_l_prism()) == pytest.approx(3.0)
    assert clearance.mesh_volume(_dented_cube(0.2)) == pytest.approx(1.0 - 0.2 / 3)


def test_the_plane_test_in_small_blocks_gives_the_same_answers(monkeypatch):
    # Blocks of a few points each: the block loop must visit every point, the last partial block too.
    meshes = [_sphere_hull(401, seed=3), _dented_cube(1e-3), _cube()]
    whole = [_answer(m) for m in meshes]
    monkeypatch.setattr(clearance, "_PLANE_BLOCK_ENTRIES", 7 * 800)
    assert [_answer(m) for m in meshes] == whole == [True, False, True]


def test_a_shallow_dent_passes_the_volume_comparison_and_fails_the_plane_test():
    mesh = _dented_cube(1e-3)
    _, planes, volume = clearance.convex_hull(mesh)
    assert abs(clearance.mesh_volume(mesh) - volume) <= 1e-3 * volume
    assert not clearance._on_boundary(np.asarray(mesh.vertices, dtype=float), planes, 1e-6)


def test_hulls_are_shared_by_equal_meshes_loaded_twice():
    a, b = _l_prism(), _l_prism()
    assert a is not b and clearance.mesh_key(a) == clearance.mesh_key(b)
    assert clearance._hull_of(a)[0] is clearance._hull_of(b)[0]
    assert clearance.mesh_key(_dented_cube(1e-3)) != clearance.mesh_key(_dented_cube(2e-3))
