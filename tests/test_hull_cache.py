"""The on-disk store of mesh hulls (``clearance._stored_hull``): what a later process reads back is
what it would have computed, and a changed mesh, hull code or a torn file never yields a stale hull.

Truth: the unit cube's closed forms (its eight corners are its hull, it is convex, a sphere of
radius r centred 2 m beyond a face is 2 - r away, to GJK's ~1e-5 m), and ``clearance.convex_hull``
computed afresh.
"""

from __future__ import annotations

import fcl
import numpy as np
import pytest
from motionkit.planners import clearance
from motionkit.robots.geometry import Mesh
from test_convexity import _cube, _l_prism


@pytest.fixture()
def fresh(tmp_path, monkeypatch):
    """An empty cache directory and empty in-process hull tables (as in a new process)."""
    monkeypatch.setenv("MOTIONKIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(clearance, "_HULLS", {})
    monkeypatch.setattr(clearance, "_BY_ID", {})
    return tmp_path / "mesh_hulls"


def _new_process(monkeypatch) -> None:
    monkeypatch.setattr(clearance, "_HULLS", {})
    monkeypatch.setattr(clearance, "_BY_ID", {})


def _distance_to_sphere(hull: fcl.Convex, centre, radius: float) -> float:
    sphere = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform(np.asarray(centre, dtype=float)))
    return fcl.distance(fcl.CollisionObject(hull), sphere, fcl.DistanceRequest(), fcl.DistanceResult())


def test_a_stored_hull_is_read_back_by_a_later_process_without_recomputing(fresh, monkeypatch):
    cube = _cube()
    hull, convex = clearance._hull_of(cube)
    entries = list(fresh.glob("*.npz"))
    assert len(entries) == 1 and convex is True
    with np.load(entries[0]) as z:
        assert sorted(map(tuple, z["vertices"])) == sorted(map(tuple, cube.vertices))  # the 8 corners
        assert len(z["faces"]) == 12 and bool(z["convex"]) is True
    _new_process(monkeypatch)
    monkeypatch.setattr(clearance, "_hull_geometry", lambda shape: pytest.fail("recomputed a stored hull"))
    again, convex_again = clearance._hull_of(_cube())
    assert convex_again is True and again is not hull
    for h in (hull, again):
        assert _distance_to_sphere(h, (3.0, 0.5, 0.5), 0.25) == pytest.approx(1.75, abs=1e-5)


def test_stored_and_fresh_hulls_of_a_non_convex_mesh_are_the_same_arrays(fresh, monkeypatch):
    prism = _l_prism()
    HV, faces, planes, volume = clearance._hull_geometry(prism)
    assert clearance._hull_of(prism)[1] is False  # the L is not its hull
    _new_process(monkeypatch)
    stored_V, stored_F, convex = clearance._stored_hull(prism, clearance.mesh_key(prism))
    np.testing.assert_array_equal(stored_V, HV)  # bit for bit
    np.testing.assert_array_equal(stored_F, faces)
    assert convex is clearance.is_convex(prism, planes, volume) is False
    fresh_hull = clearance.convex_hull(prism)[0]
    stored_hull = clearance._hull_of(prism)[0]
    for centre in [(3.0, 0.5, 0.5), (1.5, 1.5, 0.5), (-1.0, -1.0, 2.0)]:
        assert _distance_to_sphere(stored_hull, centre, 0.1) == _distance_to_sphere(fresh_hull, centre, 0.1)


def test_another_mesh_or_other_hull_code_is_a_new_entry(fresh, monkeypatch):
    clearance._hull_of(_cube())
    moved = Mesh(np.asarray(_cube().vertices) + 0.5, _cube().faces)
    clearance._hull_of(moved)
    assert len(list(fresh.glob("*.npz"))) == 2
    _new_process(monkeypatch)
    monkeypatch.setattr(clearance, "_HULL_CODE", [b"another version of the hull code"])
    calls = []
    real = clearance._hull_geometry
    monkeypatch.setattr(clearance, "_hull_geometry", lambda shape: calls.append(1) or real(shape))
    clearance._hull_of(_cube())
    assert calls == [1] and len(list(fresh.glob("*.npz"))) == 3


def test_a_torn_entry_is_recomputed_and_rewritten(fresh, monkeypatch):
    clearance._hull_of(_cube())
    (entry,) = fresh.glob("*.npz")
    entry.write_bytes(b"PK\x03\x04 not a whole zip file")
    _new_process(monkeypatch)
    hull, convex = clearance._hull_of(_cube())
    assert convex is True and _distance_to_sphere(hull, (0.5, 0.5, -2.0), 0.5) == pytest.approx(1.5, abs=1e-5)
    with np.load(entry) as z:
        assert len(z["vertices"]) == 8
