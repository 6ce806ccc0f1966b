"""The vectorized 2π-copy enumeration of ``solve_ik_analytic`` against the per-branch
``copies_within_limits`` and a brute-force sweep of turn counts, free-turning joints included."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
from motionkit.planners.ik.analytic import _branch_copies
from motionkit.planners.ik.angles import TWO_PI, _copy_range, copies_within_limits

TOL = 1e-9


def test_branch_copies_match_per_branch_enumeration_and_brute_force():
    rng = np.random.default_rng(0)
    lo = np.array([-2 * np.pi, -np.pi, -np.inf, -1.5 * np.pi, -0.5, -4.0])
    hi = np.array([2 * np.pi, np.pi, np.inf, 2.5 * np.pi, 0.5, 4.0])
    revolute = np.array([True, True, True, True, False, True])
    lim = SimpleNamespace(lower=lo, upper=hi)
    Q = rng.uniform(-np.pi, np.pi, size=(40, 6))
    Q[:, 4] = rng.uniform(-0.4, 0.4, size=40)  # prismatic, inside its limits
    Q[0, 3] = -1.5 * np.pi + 0.5 * TOL  # a copy within the tolerance outside a limit: clamped
    kmin, kmax = _copy_range(Q, lo, hi, revolute, TOL)
    assert (kmax >= kmin).all()
    got, row_of = _branch_copies(Q, kmin, kmax, lim, revolute)
    ref = [copies_within_limits(q, lo, hi, revolute, TOL) for q in Q]
    assert np.array_equal(got, np.concatenate(ref))
    assert np.array_equal(row_of, np.repeat(np.arange(40), [len(r) for r in ref]))
    assert got.shape[0] > 2 * 40  # several branches with several copies
    assert (got >= lo).all() and (got <= hi).all()
    finite = np.isfinite(lo)
    for r, q in enumerate(Q):
        # Brute force: every turn vector in [-3, 3] on the limited revolute joints.
        mine = got[row_of == r]
        rev = np.flatnonzero(revolute & finite)
        want = 0
        for ks in itertools.product(range(-3, 4), repeat=len(rev)):
            c = q.copy()
            c[rev] += TWO_PI * np.array(ks)
            if ((c >= lo - TOL) & (c <= hi + TOL))[finite].all():
                want += 1
                assert np.abs(np.clip(c, lo, hi)[finite] - mine[:, finite]).max(axis=1).min() == 0.0
        assert want == mine.shape[0]
        # Free-turning joint: wrapped into (-π, π] when the branch has several copies.
        if mine.shape[0] > 1:
            assert np.all(np.abs(mine[:, 2]) <= np.pi)
