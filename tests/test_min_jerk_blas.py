"""traj.min_jerk's shortest time holds on any BLAS kernel, and is the shortest to its stated tolerance.

The minimum-snap case of ``traj_min_jerk_min_time_4dof`` once gave 4.9162 s under OpenBLAS's
SkylakeX kernel and 4.6331 s under Haswell/Zen: feasibility was a first-order QP solver's
verdict at its iteration cap. Each core type runs in its own process (OpenBLAS reads
``OPENBLAS_CORETYPE`` once, at load) and reports the kernel it actually chose.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from motionkit.planners.trajectory.min_jerk import (
    TIME_TOLERANCE,
    JointBounds,
    MinJerkQP,
    _base_durations,
    min_jerk_through_vias,
)
from motionkit.robots.limits import JointLimits

W = np.array([[0.0, 0.0, 0.0, 0.0], [0.8, -0.4, 0.5, 0.2], [1.2, 0.3, -0.2, 0.6],
              [0.5, 0.9, 0.4, -0.3], [0.0, 0.2, 1.0, 0.0]])  # the library problem's waypoints (rad)


def _limits() -> JointLimits:
    inf = np.full(4, np.inf)
    return JointLimits.make(-inf, inf, np.full(4, 1.0), np.full(4, 3.0), np.full(4, 20.0))


_CHILD = """
import ctypes, glob, json, os, numpy as np
from motionkit.planners.trajectory.min_jerk import min_jerk_through_vias
from motionkit.robots.limits import JointLimits
lib = ctypes.CDLL(glob.glob(os.path.join(os.path.dirname(np.__file__), "..", "numpy.libs", "*openblas*.so"))[0])
name = None
for sym in ("scipy_openblas_get_corename64_", "openblas_get_corename64_", "openblas_get_corename"):
    try:
        fn = getattr(lib, sym)
    except AttributeError:
        continue
    fn.restype = ctypes.c_char_p
    name = fn().decode()
    break
W = np.array(json.loads(os.environ["MK_W"]))
inf = np.full(4, np.inf)
L = JointLimits.make(-inf, inf, np.full(4, 1.0), np.full(4, 3.0), np.full(4, 20.0))
out = {"core": name}
for order in (3, 4):
    r = min_jerk_through_vias(W, L, cost_order=order)
    out[str(order)] = [r.trajectory.duration, r.time_scale, r.cost]
print(json.dumps(out))
"""


def test_the_shortest_time_agrees_across_openblas_kernels_within_its_tolerance():
    runs = {}
    for core in ("Prescott", "Haswell", "Zen", "SkylakeX"):
        env = dict(os.environ, OPENBLAS_CORETYPE=core, MK_W=json.dumps(W.tolist()), OPENBLAS_NUM_THREADS="1")
        proc = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True,
                              timeout=300, check=False)
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs[core] = json.loads(proc.stdout.strip().splitlines()[-1])
    kernels = {r["core"] for r in runs.values()}
    assert len(kernels) >= 2, f"OpenBLAS ran one kernel only ({kernels}): the test compares nothing"
    for order in ("3", "4"):
        durations = np.array([r[order][0] for r in runs.values()])
        costs = np.array([r[order][2] for r in runs.values()])
        spread = durations.max() / durations.min() - 1.0
        assert spread <= TIME_TOLERANCE, (order, runs)
        assert costs.max() / costs.min() - 1.0 <= 1e-6, (order, runs)


@pytest.mark.parametrize("order", [3, 4])
def test_the_time_scale_is_the_shortest_grid_feasible_one_to_its_tolerance(order):
    # The independent truth: the exact LP. At the returned λ every joint is feasible; a bit
    # more than the tolerance below it, at least one joint is not (feasibility is monotone in λ).
    L = _limits()
    res = min_jerk_through_vias(W, L, cost_order=order)
    tau = _base_durations(W, L)
    qp = MinJerkQP(tau / tau.sum(), cost_order=order)
    bounds = [JointBounds(1.0, 3.0, 20.0) for _ in range(4)]
    lam = res.time_scale
    assert all(qp.feasible_point(W[:, j], lam, b) is not None for j, b in enumerate(bounds))
    shorter = lam / (1.0 + 2.0 * TIME_TOLERANCE)
    assert any(qp.feasible_point(W[:, j], shorter, b) is None for j, b in enumerate(bounds))
    # and the repair only stretched it to meet the limits between grid points (a few %)
    assert 1.0 <= res.repair_scale < 1.05
    assert res.trajectory.duration == pytest.approx(lam * res.repair_scale, rel=1e-12)
