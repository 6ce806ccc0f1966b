"""An on-disk cache of mesh sphere covers, so each process does not refit the robot's meshes.

Fitting a robot's meshes takes seconds (a greedy set cover over thousands of surface
samples), and ``motionkit compare`` runs every planner in a fresh process. A cover depends only
on the mesh, the cover parameters and the fitting code (the fitting function's whole module, its
compiled kernels included), so the key is a hash of all three: a change of any of them is a new
entry, never a stale one. The directory is
``$MOTIONKIT_CACHE_DIR`` or ``$XDG_CACHE_HOME/motionkit`` (default ``~/.cache/motionkit``);
when it cannot be written the cover is simply computed. Entries are written atomically.

``cached_arrays`` is the same store for any other per-mesh result a process would otherwise
recompute (``clearance``'s convex hulls, in ``mesh_hulls/``): named arrays under a caller's key.
"""

from __future__ import annotations

import hashlib
import inspect
import math
import os
import sys
import tempfile
import time
import zipfile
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


_last_line = [-math.inf]  # when the last progress line was printed (time.monotonic, s)


def _announce(triangles: int, params: dict) -> None:
    """A progress line on stderr when a cover is fitted, at most one every 30 s: a robot's meshes
    are fitted one after another within seconds, so a new robot gets one line, not one per mesh."""
    now = time.monotonic()
    if now - _last_line[0] < 30.0:
        return
    _last_line[0] = now
    print(f"motionkit: fitting the sphere covers of this robot's meshes once (seconds; first mesh {triangles} "
          f"triangles, {params}); cached in {cache_dir() / 'sphere_covers'}", file=sys.stderr, flush=True)


# The fitting module's source, per module object: ``inspect.getsource`` reads and tokenizes it
# (~1 ms a call, tens of ms over a robot's meshes), and it cannot change within a process.
_SOURCES: dict[object, bytes] = {}


def _source(code: object) -> bytes:
    """``inspect.getsource(code)`` (a module or function) encoded, read once per object per process."""
    text = _SOURCES.get(code)
    if text is None:
        text = _SOURCES[code] = inspect.getsource(code).encode()
    return text


def cached_cover(fit: Callable[..., tuple[np.ndarray, np.ndarray]], vertices: np.ndarray, faces: np.ndarray,
                 **params: float) -> tuple[np.ndarray, np.ndarray]:
    """``fit(vertices, faces, **params)`` -> (centres (K, 3), radii (K,)), from the cache when present."""
    V = np.ascontiguousarray(vertices, dtype=float)
    F = np.ascontiguousarray(faces, dtype=np.int64)
    h = hashlib.sha256()
    # The whole module of the fitting function: its compiled kernels are part of the fit.
    h.update(_source(inspect.getmodule(fit) or fit))
    h.update(repr(sorted(params.items())).encode())
    h.update(V.tobytes())
    h.update(F.tobytes())

    def compute() -> dict[str, np.ndarray]:
        _announce(len(F), params)
        centres, radii = fit(V, F, **params)
        return {"centres": centres, "radii": radii}

    got = cached_arrays("sphere_covers", h.hexdigest(), ("centres", "radii"), compute)
    return got["centres"], got["radii"]


def cached_arrays(kind: str, digest: str, names: tuple[str, ...],
                  compute: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The arrays ``compute()`` returns (``names`` -> arrays), stored as ``<cache_dir>/<kind>/<digest[:32]>.npz``.

    ``digest`` is a hex digest of everything the arrays depend on (the caller's key: content,
    parameters, the code that computes them); an entry that is missing, unreadable (a torn or
    foreign file) or lacks one of ``names`` is recomputed and rewritten. Arrays round-trip
    exactly (``.npz``, no pickles), so a cached value is bit for bit the computed one.
    """
    path = cache_dir() / kind / f"{digest[:32]}.npz"
    try:
        with np.load(path, allow_pickle=False) as z:
            return {name: z[name] for name in names}
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        pass
    arrays = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only home: the value is still correct, only recomputed next time
    return arrays
