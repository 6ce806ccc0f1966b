"""The sphere checker's robot-only tables are built once per robot and parameters: a cached build
answers exactly as an uncached one, and another robot, base, limit set or parameter never shares it."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from motionkit.planners import spheres
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.spheres import SphereChecker
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Sphere
from motionkit.robots.limits import JointLimits
from motionkit.robots.spatial import transform
from test_spheres import brute_force_hits, mixed_scene, random_edges, sample_near


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", finger_opening=0.065)


def answers(checker: SphereChecker, Q: np.ndarray, A: np.ndarray, B: np.ndarray, counts: np.ndarray) -> list:
    return [checker.in_collision_batch(Q), checker.edges_free(A, B, 0.05), checker.edges_free(A, B, 0.01, swept=True),
            checker.edges_first_hit(A, B, counts)]


def fresh(scene: Scene, monkeypatch, **kw) -> SphereChecker:
    """The checker built with an empty robot-tree cache (the uncached construction)."""
    with monkeypatch.context() as m:
        m.setattr(spheres, "_TREES", {})
        return SphereChecker(scene, **kw)


@pytest.mark.parametrize("inflate", [0.0, 0.02])
def test_cached_checkers_answer_as_uncached_ones_on_every_scene(panda, monkeypatch, inflate):
    scenes = [mixed_scene(panda, 1), mixed_scene(panda, 2), Scene([], panda)]
    first = SphereChecker(scenes[0], inflate_m=inflate)
    rng = np.random.default_rng(40)
    A, B = random_edges(panda, rng, 150, 0.4)
    counts = rng.integers(1, 8, len(A))
    for scene in scenes:
        Q = sample_near(scene, rng, 1000) if scene.obstacles else panda.limits.sample(rng, 1000)
        cached = SphereChecker(scene.with_robot(copy.copy(panda)), inflate_m=inflate)  # a copy: the same entry
        assert cached.model is first.model and cached._tables[2] is first._tables[2]  # really from the cache
        uncached = fresh(scene, monkeypatch, inflate_m=inflate)
        assert uncached._tables[2] is not first._tables[2]
        for got, want in zip(answers(cached, Q, A, B, counts), answers(uncached, Q, A, B, counts), strict=True):
            np.testing.assert_array_equal(got, want)
        for got, want in zip(cached._tables, uncached._tables, strict=True):
            np.testing.assert_array_equal(got, want)
        assert cached.self_pairs == uncached.self_pairs
        # And both are the brute-force answer (every sphere against every obstacle and pair).
        truth = brute_force_hits(scene, Q, inflate=inflate)
        assert 0.02 < truth.mean() < 0.98
        np.testing.assert_array_equal(cached.in_collision_batch(Q), truth)


def test_a_copy_with_another_base_or_limits_gets_its_own_tables(monkeypatch):
    puma = load_robot("puma560")
    obstacles = [Obstacle("slab", Box((0.6, 0.6, 0.05)), transform(p=[0.5, 0.0, 0.3])),
                 Obstacle("ball", Sphere(0.12), transform(p=[-0.3, 0.4, 0.5]))]
    base = SphereChecker(Scene(obstacles, puma))
    moved = copy.copy(puma)
    moved.base = transform(p=[0.0, 0.0, 0.25])  # same geometry tuple, other link poses
    assert moved.geometries is puma.geometries
    narrow = copy.copy(puma)
    lim = puma.limits
    narrow.limits = JointLimits(lower=0.5 * lim.lower, upper=0.5 * lim.upper, velocity=lim.velocity,
                                acceleration=lim.acceleration, jerk=lim.jerk)
    rng = np.random.default_rng(41)
    for robot in (moved, narrow):
        scene = Scene(obstacles, robot)
        got = SphereChecker(scene)
        assert got._tables[0] is not base._tables[0]  # rebuilt, not the first robot's entry
        Q = sample_near(scene, rng, 1000)
        truth = brute_force_hits(scene, Q)
        assert 0.05 < truth.mean() < 0.95
        np.testing.assert_array_equal(got.in_collision_batch(Q), truth)
        np.testing.assert_array_equal(got.in_collision_batch(Q), fresh(scene, monkeypatch).in_collision_batch(Q))
    # The moved base really changes answers: the first robot's tables would be wrong here.
    scene = Scene(obstacles, moved)
    Q = sample_near(scene, rng, 1000)
    assert (base.in_collision_batch(Q) != brute_force_hits(scene, Q)).any()


def test_parameters_and_other_robots_never_share_an_entry(panda):
    plain = SphereChecker(Scene([], panda))
    others = [SphereChecker(Scene([], panda), inflate_m=0.03), SphereChecker(Scene([], panda), cluster_size=3),
              SphereChecker(Scene([], load_robot("panda", finger_opening=0.0))),
              SphereChecker(Scene([], load_robot("ur5")))]
    for other in others:
        assert other._tables[2] is not plain._tables[2]
    np.testing.assert_allclose(others[0]._tables[2][:, 3], plain._tables[2][:, 3] + 0.03, atol=1e-12)
    assert len(others[1]._tables[2]) > len(plain._tables[2])  # smaller clusters: more nodes
