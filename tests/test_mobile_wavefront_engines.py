"""The wavefront's two engines (numba kernels; numpy BFS levels + the descent's Python code, used while
numba is not set up) against a plain deque BFS, and the choice between them."""

from __future__ import annotations

import subprocess
import sys
from collections import deque

import numpy as np
import pytest
from motionkit.planners.mobile import wavefront as wf


def _deque_bfs(occ: np.ndarray, goal: tuple[int, int], connectivity: int) -> np.ndarray:
    h, w = occ.shape
    dist = np.full((h, w), wf.UNREACHED, np.int32)
    dist[goal] = 0
    q = deque([goal])
    while q:
        r, c = q.popleft()
        for dr, dc in wf._MOVES[:connectivity].tolist():
            rr, cc = r + dr, c + dc
            if 0 <= rr < h and 0 <= cc < w and not occ[rr, cc] and dist[rr, cc] == wf.UNREACHED:
                dist[rr, cc] = dist[r, c] + 1
                q.append((rr, cc))
    return dist


def _field(engine, occ: np.ndarray, goal: tuple[int, int], connectivity: int) -> np.ndarray:
    """wavefront_distances with the given BFS engine."""
    return wf.wavefront_distances(occ, goal, connectivity, bfs=engine)


@pytest.mark.parametrize("connectivity", [4, 8])
def test_numpy_and_numba_engines_give_the_deque_bfs_field_and_the_same_descent(connectivity):
    rng = np.random.default_rng(connectivity)
    compiled_bfs, compiled_descend = wf._kernels()
    for _ in range(20):
        occ = rng.random((rng.integers(5, 40), rng.integers(5, 40))) < 0.3
        goal = (int(rng.integers(occ.shape[0])), int(rng.integers(occ.shape[1])))
        occ[goal] = False
        truth = _deque_bfs(occ, goal, connectivity)
        a, b = _field(wf._bfs_levels, occ, goal, connectivity), _field(compiled_bfs, occ, goal, connectivity)
        np.testing.assert_array_equal(a, truth)
        np.testing.assert_array_equal(b, truth)
        reached = np.argwhere(truth > 0)
        if len(reached):
            r, c = reached[rng.integers(len(reached))]
            out1 = np.empty((int(truth[r, c]) + 1, 2), np.int64)
            out2 = out1.copy()
            moves = wf._MOVES[:connectivity]
            assert wf._descend_kernel(truth, int(r), int(c), moves, out1) == len(out1)
            assert compiled_descend(truth, int(r), int(c), moves, out2) == len(out2)
            np.testing.assert_array_equal(out1, out2)
            assert tuple(out1[-1]) == goal


def test_a_fresh_process_plans_without_numba_and_a_warm_one_with_it():
    code = ("import sys, numpy as np\n"
            "from motionkit.planners.mobile.wavefront import wavefront_distances, descend, _compiled_ready\n"
            "occ = np.zeros((30, 30), bool); occ[5:25, 15] = True\n"
            "p = descend(wavefront_distances(occ, (0, 29), 8), (29, 0), 8)\n"
            "print(len(p), 'numba.core.registry' in sys.modules, _compiled_ready())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    length, numba_loaded, ready = out.stdout.split()
    assert not wf.NUMPY_MAX_CELLS < 900 and numba_loaded == "False" and ready == "False"
    # In this process the compiled kernels are loaded (the test above): same path from them.
    occ = np.zeros((30, 30), bool)
    occ[5:25, 15] = True
    assert wf._compiled_ready()
    assert len(wf.descend(wf.wavefront_distances(occ, (0, 29), 8), (29, 0), 8)) == int(length)
