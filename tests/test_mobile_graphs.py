"""The roadmap planners' Dijkstra in plain Python against scipy's csgraph Dijkstra (the second library)."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.mobile import graphs


@pytest.mark.parametrize("seed", range(6))
def test_python_dijkstra_agrees_with_scipy(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 200))
    nodes = rng.uniform(0, 10, (n, 2))
    edges = rng.integers(0, n, (int(rng.integers(1, 4 * n)), 2))
    edges = np.vstack([edges, edges[: len(edges) // 10]])  # some parallel edges: their weights add up
    s, t = 0, n - 1
    py = graphs.shortest_path(nodes, edges, s, t)
    monkeypatch.setattr(graphs, "PYTHON_MAX_EDGES", -1)
    sp = graphs.shortest_path(nodes, edges, s, t)
    assert (py[0] is None) == (sp[0] is None)
    if py[0] is not None:
        assert py[0] == sp[0] and py[1] == pytest.approx(sp[1], rel=1e-12)
        assert py[0][0] == s and py[0][-1] == t


def test_a_fresh_process_plans_a_visibility_path_without_scipy_sparse():
    import subprocess
    import sys

    code = ("import sys\n"
            "from motionkit.problems.loader import load_problem\n"
            "from motionkit.problems.run import solve_problem\n"
            "r = solve_problem(load_problem('problems/library/mobile/visibility_two_boxes.yaml'))\n"
            "print(all(x.solved for x in r), 'scipy.sparse' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120,
                         cwd=__file__.rsplit("/tests/", 1)[0])
    assert out.stdout.split() == ["True", "False"]
