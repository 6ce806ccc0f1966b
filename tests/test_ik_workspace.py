"""Planar workspaces against their closed forms (annuli without joint limits) and the figure."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.ik import planar_workspace, plot_planar_workspace
from motionkit.robots.catalog import load_robot


def _radius_grid(ws):
    X, Y = np.meshgrid(ws.xs, ws.ys)
    return np.hypot(X, Y)


def _agree(mask, truth, r, band):
    """Masks agree away from the boundaries (cells within ``band`` of a boundary radius are skipped)."""
    return np.all(mask[~band] == truth[~band])


def test_planar2r_reachable_is_the_annulus_and_dextrous_empty():
    robot = load_robot("planar2r", l1=1.0, l2=0.6, lower=[-10, -10], upper=[10, 10])
    ws = planar_workspace(robot, resolution=101)
    r = _radius_grid(ws)
    h = ws.xs[1] - ws.xs[0]
    truth = (r >= 0.4) & (r <= 1.6)
    band = (np.abs(r - 0.4) < h) | (np.abs(r - 1.6) < h)
    assert _agree(ws.reachable, truth, r, band)
    assert not ws.dextrous.any()
    area, _ = ws.areas()
    assert area == pytest.approx(np.pi * (1.6**2 - 0.4**2), rel=0.03)


def test_planar3r_dextrous_matches_closed_form():
    robot = load_robot("planar3r", l1=1.0, l2=0.8, l3=0.3, lower=[-10] * 3, upper=[10] * 3)
    ws = planar_workspace(robot, resolution=81, n_headings=36)
    r = _radius_grid(ws)
    h = ws.xs[1] - ws.xs[0]
    reach = r <= 2.1
    dex = (np.abs(r - 0.3) >= 0.2) & (r + 0.3 <= 1.8)
    band = np.zeros_like(r, dtype=bool)
    for edge in (2.1, 0.1, 0.5, 1.5):
        band |= np.abs(r - edge) < 1.5 * h
    assert _agree(ws.reachable, reach, r, band)
    assert _agree(ws.dextrous, dex, r, band)


def test_joint_limits_shrink_the_workspace():
    free = planar_workspace(load_robot("planar2r", lower=[-10, -10], upper=[10, 10]), resolution=81)
    half = planar_workspace(load_robot("planar2r", lower=[0.0, -np.pi], upper=[np.pi, np.pi]), resolution=81)
    assert half.reachable.sum() < free.reachable.sum()
    assert not (half.reachable & ~free.reachable).any()
    # θ1 ∈ [0, π] with θ2 free cannot reach points far below the x axis.
    far_below = (np.meshgrid(half.xs, half.ys)[1] < -1.1)
    assert not (half.reachable & far_below).any()


def test_workspace_figure_written(tmp_path):
    ws = planar_workspace(load_robot("planar3r"), resolution=61, n_headings=12)
    out = plot_planar_workspace(ws, tmp_path / "ws.png")
    assert out.exists() and out.stat().st_size > 1000


def test_non_planar_arm_rejected():
    with pytest.raises(ValueError, match="planar"):
        planar_workspace(load_robot("puma560"))
