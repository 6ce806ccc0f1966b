"""Geometry sanity: finite positive sizes under a cap chosen where FCL's answers break down, sane
meshes, mesh files capped before reading, and contradicting FCL answers as errors, never "free".

Truths: the exact gap of a sphere placed next to a box face (for where FCL breaks down); the
numbers put into each bad shape (the error must name that field); the file's size on disk.
"""

from __future__ import annotations

import struct
import time
from dataclasses import replace

import fcl
import numpy as np
import pytest
from motionkit.planners.result import Status
from motionkit.planners.scene import (
    MAX_MESH_FILE_BYTES,
    CollisionUndecidedError,
    Obstacle,
    Scene,
    SceneError,
    load_stl,
)
from motionkit.planners.validate import validate_configurations, validate_path
from motionkit.problems.cli import main
from motionkit.problems.loader import load_problem
from motionkit.problems.run import solve_problem
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import MAX_EXTENT_M, Box, Capsule, Cylinder, GeometryError, Mesh, Sphere


def _face_answers(S: float, shape) -> tuple[bool, float, bool]:
    """(collides at +1 cm, distance at +1 cm, collides at -1 cm): ``shape`` (half size 1) by a cube of half side S."""
    box = fcl.CollisionObject(fcl.Box(2 * S, 2 * S, 2 * S), fcl.Transform())
    out = []
    for gap in (0.01, -0.01):
        o = fcl.CollisionObject(shape, fcl.Transform(np.array([S + 1.0 + gap, 0.3, -0.2])))
        out.append((bool(fcl.collide(box, o, fcl.CollisionRequest(), fcl.CollisionResult())),
                    float(fcl.distance(box, o, fcl.DistanceRequest(), fcl.DistanceResult()))))
    return out[0][0], out[0][1], out[1][0]


def test_fcl_breaks_down_beyond_the_cap():
    # The experiment behind MAX_EXTENT_M (robots/geometry.py): right at the cap and 1e5 above it...
    for S in (1.0, MAX_EXTENT_M, 1e5 * MAX_EXTENT_M):
        for shape in (fcl.Sphere(1.0), fcl.Capsule(1.0, 0.0), fcl.Box(2.0, 2.0, 2.0)):
            free_hit, d, deep_hit = _face_answers(S, shape)
            assert not free_hit and deep_hit and abs(d - 0.01) < 1e-6, (S, shape)
    # ...wrong beyond: the distance drifts by millimetres, then a free sphere is called colliding.
    assert abs(_face_answers(1e14, fcl.Sphere(1.0))[1] - 0.01) > 1e-3
    free_hit, d, _ = _face_answers(1e15, fcl.Sphere(1.0))
    assert free_hit and d < 0


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Box((1.0, float("nan"), 1.0)), "size[1]"),
        (lambda: Box((1.0, 1.0, float("inf"))), "size[2]"),
        (lambda: Box((0.0, 1.0, 1.0)), "size[0]"),
        (lambda: Box((1.0, -1.0, 1.0)), "size[1]"),
        (lambda: Box((1.0, 1.0, 1e300)), "size[2]"),
        (lambda: Box((1.0, 1.0)), "size"),
        (lambda: Box((True, 1.0, 1.0)), "size[0]"),
        (lambda: Sphere(2 * MAX_EXTENT_M), "radius"),
        (lambda: Sphere("0.1"), "radius"),
        (lambda: Cylinder(0.1, 0.0), "length"),
        (lambda: Capsule(-0.1, 0.2), "radius"),
        (lambda: Capsule(0.1, float("nan")), "length"),
    ],
)
def test_bad_primitive_sizes_raise_naming_the_field(make, field):
    with pytest.raises(GeometryError) as err:
        make()
    assert err.value.field == field and field in str(err.value)
    assert isinstance(err.value, ValueError)


def test_good_primitives_keep_their_sizes():
    assert Box([0.1, 0.2, MAX_EXTENT_M]).size == (0.1, 0.2, MAX_EXTENT_M)
    assert Capsule(0.05, 0.0).length == 0.0  # a capsule without a straight part is a sphere
    assert Sphere(1).radius == 1.0 and isinstance(Sphere(1).radius, float)


TRI = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@pytest.mark.parametrize(
    ("vertices", "faces", "field"),
    [
        (np.vstack([TRI, [[np.nan, 0, 0]]]), [[0, 1, 2]], "vertices[3]"),
        (np.vstack([TRI, [[1e39, 0, 0]]]), [[0, 1, 2]], "vertices[3]"),
        (TRI, [[0, 1, 3]], "faces"),
        (TRI, [[0, 1, -1]], "faces"),
        (TRI, np.zeros((0, 3), dtype=int), "faces"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), [[0, 1, 2]], "faces"),  # collinear: zero area
        (TRI[:2], [[0, 1, 1]], "vertices"),
    ],
)
def test_bad_meshes_raise_naming_the_field(vertices, faces, field):
    with pytest.raises(GeometryError) as err:
        Mesh(vertices=vertices, faces=np.asarray(faces), source="m.stl")
    assert err.value.field == field and "m.stl" in str(err.value)


def _binary_stl(path, triangles) -> None:
    tris = np.asarray(triangles, dtype="<f4").reshape(-1, 3, 3)
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", 0, 0, 0) + t.tobytes() + b"\0\0")


def test_mesh_file_over_the_cap_is_refused_before_reading(tmp_path):
    big = tmp_path / "huge.stl"
    with open(big, "wb") as f:
        f.truncate(MAX_MESH_FILE_BYTES + 1)  # sparse: no disk used, but stat reports the size
    t0 = time.perf_counter()
    with pytest.raises(SceneError) as err:
        load_stl(big)
    assert time.perf_counter() - t0 < 1.0  # refused from the size alone, nothing read
    assert str(big) in str(err.value) and str(MAX_MESH_FILE_BYTES + 1) in str(err.value)


def test_stl_with_non_finite_or_huge_vertices_is_refused(tmp_path):
    for value in (np.nan, 1e38):
        path = tmp_path / f"bad_{value}.stl"
        _binary_stl(path, [[0, 0, 0], [1, 0, 0], [0, value, 0]])
        with pytest.raises(SceneError) as err:
            load_stl(path)
        assert str(path) in str(err.value) and "vertices[" in str(err.value)


PROBLEM = """format_version: 1
name: sanity
kind: ik
robot: {{name: planar2r, params: {{l1: 1.0, l2: 0.8}}}}
scene:
  obstacles:
    - {obstacle}
planners:
  - {{id: ik.analytic}}
time_limit: 2
seed: 0
ik:
  target: {{position: [1.2, 0.6, 0.0], rpy: [0.0, 0.0, 0.0]}}
  position_only: true
"""


@pytest.mark.parametrize(
    ("obstacle", "field"),
    [
        ("{name: huge, type: box, size: [1.0e+300, 1.0e+300, 1.0e+300]}", "scene.obstacles[0].size[0]"),
        ("{name: huge, type: box, size: [1.0, 1.0e+100, 1.0]}", "scene.obstacles[0].size[1]"),
        ("{name: far, type: sphere, radius: 0.1, pose: {position: [1.0e+9, 0, 0]}}", "scene.obstacles[0].pose"),
        ("{name: m, type: mesh, file: bad.stl}", "scene.obstacles[0].file"),
    ],
)
def test_problem_files_with_insane_geometry_exit_2_naming_file_and_field(tmp_path, capsys, obstacle, field):
    _binary_stl(tmp_path / "bad.stl", [[0, 0, 0], [1, 0, 0], [0, np.nan, 0]])
    path = tmp_path / "p.yaml"
    path.write_text(PROBLEM.format(obstacle=obstacle))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path.name) in err and field in err and len(err.strip().splitlines()) == 1


def _unchecked_box(size: float) -> Box:
    """A Box that skipped the size check (as one built by code that bypasses the dataclass would)."""
    box = object.__new__(Box)
    object.__setattr__(box, "size", (size, size, size))
    return box


@pytest.mark.filterwarnings("ignore:overflow encountered")  # the bounding sphere of a 1e300 box
@pytest.mark.parametrize("size", [1e300, 1e100])
def test_contradicting_fcl_answers_are_an_error_not_solved(tmp_path, size):
    # The reproduction of issue 15: a box this large around the planar arm was "solved",
    # collision_free true, min_clearance_m -1.0 (FCL: no collision, distance -1).
    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    scene = Scene([Obstacle("huge", _unchecked_box(size))], robot)
    q = np.array([0.3, 0.5])
    with pytest.raises(CollisionUndecidedError) as err:
        validate_configurations(scene, q[None])
    assert err.value.pair[1] == "huge"
    with pytest.raises(CollisionUndecidedError):
        validate_path(scene, [q, q + 0.1])

    # Through the problem layer, as `motionkit solve` runs it: status error, with the reason.
    path = tmp_path / "p.yaml"
    path.write_text(PROBLEM.format(obstacle="{name: huge, type: box, size: [1.0, 1.0, 1.0]}"))
    loaded = load_problem(path)
    scene = Scene([Obstacle("huge", _unchecked_box(size))], loaded.problem.scene.robot)
    loaded = replace(loaded, problem=replace(loaded.problem, scene=scene))
    (result,) = solve_problem(loaded)
    assert result.status == Status.ERROR and "cannot decide" in result.message, result.message
