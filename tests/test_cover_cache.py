"""The on-disk cover cache reads a fitting function's module source once per process, under the documented key."""

from __future__ import annotations

import hashlib
import inspect

import numpy as np
from motionkit.planners import _cover_cache
from motionkit.planners._cover_cache import cached_cover


def box_fit(V: np.ndarray, F: np.ndarray, slack_m: float) -> tuple[np.ndarray, np.ndarray]:
    """One sphere around the vertices (a stand-in fitter: cheap, and its answer is known)."""
    c = 0.5 * (V.min(axis=0) + V.max(axis=0))
    return c[None], np.array([np.linalg.norm(V - c, axis=1).max() + slack_m])


def test_source_is_read_once_per_module_and_names_the_entry(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONKIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(_cover_cache, "_SOURCES", {})
    calls = []
    real = inspect.getsource
    monkeypatch.setattr(_cover_cache.inspect, "getsource", lambda f: calls.append(f) or real(f))
    rng = np.random.default_rng(0)
    meshes = [(rng.normal(size=(20, 3)), rng.integers(0, 20, (30, 3))) for _ in range(5)]
    for V, F in meshes:
        C, r = cached_cover(box_fit, V, F, slack_m=0.01)
        np.testing.assert_allclose(r[0], np.linalg.norm(V - C[0], axis=1).max() + 0.01)
    module = inspect.getmodule(box_fit)
    assert calls == [module]  # five meshes, one read
    # The entry's name is the documented hash of (module source, parameters, vertices, faces).
    V, F = meshes[0]
    h = hashlib.sha256()
    for part in (real(module).encode(), repr([("slack_m", 0.01)]).encode(), V.astype(float).tobytes(),
                 F.astype(np.int64).tobytes()):
        h.update(part)
    assert (tmp_path / "sphere_covers" / f"{h.hexdigest()[:32]}.npz").is_file()
    assert len(list((tmp_path / "sphere_covers").glob("*.npz"))) == 5
