"""An on-disk cache of mesh sphere covers, so each process does not refit the robot's meshes.

Fitting the Panda's meshes takes seconds (a greedy set cover over thousands of surface
samples), and ``motionkit compare`` runs every planner in a fresh process. A cover depends only
on the mesh, the cover parameters and the fitting code, so the key is a hash of all three: a
change of any of them is a new entry, never a stale one. The directory is
``$MOTIONKIT_CACHE_DIR`` or ``$XDG_CACHE_HOME/motionkit`` (default ``~/.cache/motionkit``);
when it cannot be written the cover is simply computed. Entries are written atomically.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np


def cache_dir() -> Path:
    """The cache directory (not created here)."""
    explicit = os.environ.get("MOTIONKIT_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "motionkit"


# The fitting function's source, per function object: ``inspect.getsource`` reads and tokenizes
# its module (~1 ms a call, tens of ms over a robot's meshes), and a function's source cannot
# change within a process (a redefined function is another object, so another entry). The bytes
# hashed are the same as before, so the entries already on disk stay valid.
_SOURCES: dict[Callable, bytes] = {}


def _source(fit: Callable) -> bytes:
    """``inspect.getsource(fit)`` encoded, read once per function object per process."""
    text = _SOURCES.get(fit)
    if text is None:
        text = _SOURCES[fit] = inspect.getsource(fit).encode()
    return text


def cached_cover(fit: Callable[..., tuple[np.ndarray, np.ndarray]], vertices: np.ndarray, faces: np.ndarray,
                 **params: float) -> tuple[np.ndarray, np.ndarray]:
    """``fit(vertices, faces, **params)`` -> (centres (K, 3), radii (K,)), from the cache when present."""
    V = np.ascontiguousarray(vertices, dtype=float)
    F = np.ascontiguousarray(faces, dtype=np.int64)
    h = hashlib.sha256()
    h.update(_source(fit))
    h.update(repr(sorted(params.items())).encode())
    h.update(V.tobytes())
    h.update(F.tobytes())
    path = cache_dir() / "sphere_covers" / f"{h.hexdigest()[:32]}.npz"
    try:
        with np.load(path) as z:
            return z["centres"], z["radii"]
    except (OSError, KeyError, ValueError):
        pass
    centres, radii = fit(V, F, **params)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, centres=centres, radii=radii)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only home: the cover is still correct, only recomputed next time
    return centres, radii
