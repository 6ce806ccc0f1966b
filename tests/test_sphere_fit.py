"""The compiled mesh-cover fit (planners/sphere_fit.py) against independent truths: the winding number
by the numpy solid-angle formula, the greedy set cover by a brute-force greedy on a dense distance
matrix, and covers tested on points sampled on every triangle."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners import sphere_fit as SF
from motionkit.robots.catalog import load_robot
from scipy.spatial import cKDTree


def _winding_numpy(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalized winding number by Van Oosterom–Strackee, as array expressions (256 points at a time)."""
    out = np.empty(len(points))
    for s in range(0, len(points), 256):
        A, B, C = (tri[None, :, k] - points[s : s + 256, None] for k in range(3))
        a, b, c = (np.linalg.norm(X, axis=2) for X in (A, B, C))
        det = np.einsum("ptk,ptk->pt", A, np.cross(B, C))
        den = a * b * c + np.einsum("ptk,ptk->pt", A, B) * c + np.einsum("ptk,ptk->pt", A, C) * b
        den += np.einsum("ptk,ptk->pt", B, C) * a
        out[s : s + 256] = np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)
    return out


def _box_mesh(size=(0.3, 0.2, 0.1), n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-oriented box surface, each face an n × n grid of squares split in two."""
    V, F = [], []
    half = 0.5 * np.asarray(size)
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = (axis + 1) % 3, (axis + 2) % 3  # e_u × e_v = e_axis
            if sign < 0:
                u, v = v, u  # keep the normal outward
            base = len(V)
            for i in range(n + 1):
                for j in range(n + 1):
                    p = np.zeros(3)
                    p[axis] = sign * half[axis]
                    p[u] = (2.0 * i / n - 1.0) * half[u]
                    p[v] = (2.0 * j / n - 1.0) * half[v]
                    V.append(p)
            for i in range(n):
                for j in range(n):
                    a, b = base + i * (n + 1) + j, base + (i + 1) * (n + 1) + j
                    F += [(a, b, b + 1), (a, b + 1, a + 1)]
    V, F = np.array(V), np.array(F)
    # Shared corner and edge vertices merged, so that the surface is closed as a mesh.
    Vu, inv = np.unique(np.round(V, 12), axis=0, return_inverse=True)
    return Vu, inv.reshape(-1)[F]


def _points_on_triangles(V, F, per: int, seed: int) -> np.ndarray:
    w = np.random.default_rng(seed).dirichlet([1.0, 1.0, 1.0], size=(len(F), per))
    return np.einsum("fsk,fkd->fsd", w, V[F]).reshape(-1, 3)


def _covered(P, C, R) -> np.ndarray:
    return (np.linalg.norm(P[:, None] - C[None], axis=2) <= R[None] + 1e-12).any(axis=1)


def test_box_mesh_helper_is_closed_and_outward():
    V, F = _box_mesh()
    assert SF.is_closed(F)
    assert _winding_numpy(np.zeros((1, 3)), V[F])[0] == pytest.approx(1.0)


def test_compiled_winding_number_equals_the_numpy_formula_on_closed_and_open_meshes():
    V, F = _box_mesh()
    rng = np.random.default_rng(0)
    P = rng.uniform(-0.25, 0.25, (400, 3))
    for faces in (F, F[: len(F) // 2]):  # closed, and open (half the faces)
        tri = np.ascontiguousarray(V[faces])
        w = _winding_numpy(P, tri)
        sure = np.abs(np.abs(w) - 0.5) > 1e-9  # away from the threshold, the answers must agree
        assert sure.mean() > 0.9
        np.testing.assert_array_equal(SF.winding_inside(P, tri)[sure], (np.abs(w) > 0.5)[sure])


def test_closedness_needs_every_edge_matched_in_the_opposite_direction():
    V, F = _box_mesh()
    assert not SF.is_closed(F[:-1])  # a hole
    flipped = F.copy()
    flipped[0] = flipped[0, ::-1]  # one triangle the wrong way round: its edges do not cancel
    assert not SF.is_closed(flipped)


@pytest.mark.parametrize("name", ["panda_link4_0", "panda_link0_0", "panda_hand_0"])
def test_inside_by_components_equals_the_winding_number_at_every_grid_point(name):
    mesh = next(g.shape for g in load_robot("panda").geometries if g.name == name)
    V, F = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)
    for V_, F_ in ((V, F), _box_mesh()):
        step, h = 0.008, 0.005
        lo, hi = V_.min(axis=0), V_.max(axis=0)
        grid = np.stack(np.meshgrid(*[np.arange(lo[i] + 0.5 * step, hi[i], step) for i in range(3)],
                                    indexing="ij"), axis=-1)
        samples = SF.subdivide(V_, F_, h)
        d = cKDTree(samples).query(grid.reshape(-1, 3))[0]
        got = SF.grid_inside(grid, d.reshape(grid.shape[:3]), V_, F_, step, h / np.sqrt(3.0)).reshape(-1)
        want = np.abs(_winding_numpy(grid.reshape(-1, 3), V_[F_])) > 0.5
        np.testing.assert_array_equal(got, want)


def _greedy_brute(samples, cand, reach, slack):
    """The greedy set cover with a full member matrix and argmax (the first of equal gains)."""
    D = np.linalg.norm(cand[:, None] - samples[None], axis=2)
    member = D <= reach[:, None]
    covered = np.zeros(len(samples), dtype=bool)
    centres, radii = [], []
    while True:
        gain = (member & ~covered).sum(axis=1)
        k = int(np.argmax(gain))
        if gain[k] == 0:
            break
        new = member[k] & ~covered
        covered |= new
        centres.append(cand[k])
        radii.append(D[k, new].max())
    for i in range(len(samples)):
        if not covered[i]:
            d = np.linalg.norm(samples - samples[i], axis=1)
            new = (d <= slack) & ~covered
            covered |= new
            centres.append(samples[i])
            radii.append(d[new].max())
    return np.array(centres), np.array(radii)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_greedy_cover_picks_the_spheres_of_a_brute_force_greedy(seed):
    rng = np.random.default_rng(seed)
    samples = rng.uniform(-0.1, 0.1, (600, 3))
    cand = rng.uniform(-0.08, 0.08, (150, 3))
    reach = rng.uniform(0.005, 0.06, 150)
    slack = 0.01
    for cell in (0.004, 0.02, 0.5):  # answers independent of the sample grid
        head, dims, start, order = SF.sample_grid(samples, cell)
        C, R = SF.greedy_cover(samples, cand, reach, slack, head, dims, start, order)
        C0, R0 = _greedy_brute(samples, cand, reach, slack)
        np.testing.assert_array_equal(C, C0)
        np.testing.assert_allclose(R, R0, rtol=0, atol=1e-15)
        assert _covered(samples, C, R).all()


def test_sample_grid_lists_every_sample_once_in_its_cell():
    samples = np.random.default_rng(3).uniform(-1.0, 2.0, (2000, 3))
    head, dims, start, order = SF.sample_grid(samples, 1e-4)  # a tiny cell: capped at _MAX_CELLS
    assert np.prod(dims) <= SF._MAX_CELLS and start[-1] == len(samples)
    np.testing.assert_array_equal(np.sort(order), np.arange(len(samples)))
    cell = np.repeat(np.arange(np.prod(dims)), np.diff(start))
    ijk = np.stack(np.unravel_index(cell, tuple(dims)), axis=1)
    lo = head[:3] + ijk * head[3]
    P = samples[order]
    assert np.all(P >= lo - 1e-12) and np.all(P <= lo + head[3] + 1e-12)


@pytest.mark.parametrize("closed", [True, False])
def test_cover_contains_points_on_every_triangle_of_closed_and_open_meshes(closed):
    V, F = _box_mesh((0.25, 0.12, 0.06), n=6)
    if not closed:
        F = F[np.random.default_rng(4).random(len(F)) < 0.7]  # holes: candidates from the winding number everywhere
    C, R = SF.cover_mesh(V, F, surface_step_m=0.008, slack_m=0.006, grid_m=0.01)
    P = _points_on_triangles(V, F, 40, 5)
    P = np.vstack([P, V])
    assert _covered(P, C, R).all()
    lo, hi = V.min(axis=0), V.max(axis=0)
    assert np.all(C - R[:, None] > lo - 0.03) and np.all(C + R[:, None] < hi + 0.03)


def test_the_arm_warm_up_compiles_the_fitting_kernels():
    """A new robot's first fit must not compile inside a planner's set-up: ``warm_up`` compiles them.
    Truth: the numba dispatchers' signature lists."""
    from motionkit.planners.warmup import warm_up

    warm_up(["arm"])
    for kernel in (SF.winding_inside, SF.greedy_cover):  # _ball is compiled inside greedy_cover
        assert kernel.signatures
