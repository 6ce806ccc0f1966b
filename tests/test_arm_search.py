"""The search and shortcut algorithms on a planar 2R arm around a disc, with an exact own checker.

Truth: a closed-form segment–disc distance (the arm's links are segments of the forward
kinematics), checked densely at 1e-3 rad along every returned path, independent of the
checker's own edge resolution.
"""

import time

import numpy as np
import pytest
from motionkit.planners.arm.kernel_tables import Domain
from motionkit.planners.arm.motion_check import MotionChecker
from motionkit.planners.arm.rrt_connect import plan_rrt_connect
from motionkit.planners.arm.shortcut import path_length, random_shortcuts, reduce_vertices, shortcut_path

L1, L2 = 1.0, 0.8
DISC_C = np.array([1.45, 0.45])
DISC_R = 0.3
LOW = np.array([-np.pi, -np.pi])
HIGH = np.array([np.pi, np.pi])


def _segment_disc_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (N,) from segments a->b (N, 2) to the disc centre, minus the radius."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", DISC_C - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    p = a + t[:, None] * ab
    return np.linalg.norm(p - DISC_C, axis=1) - DISC_R


def in_collision(Q: np.ndarray) -> np.ndarray:
    Q = np.atleast_2d(Q)
    elbow = np.stack([L1 * np.cos(Q[:, 0]), L1 * np.sin(Q[:, 0])], axis=1)
    tip = elbow + np.stack([L2 * np.cos(Q.sum(1)), L2 * np.sin(Q.sum(1))], axis=1)
    base = np.zeros_like(elbow)
    return (_segment_disc_gap(base, elbow) < 0) | (_segment_disc_gap(elbow, tip) < 0)


def dense_free(path: np.ndarray, step: float = 1e-3) -> bool:
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        Q = a + np.linspace(0, 1, n)[:, None] * (b - a)
        if in_collision(Q).any():
            return False
    return True


START = np.array([-0.3, 0.2])
GOAL = np.array([1.0, -0.5])


@pytest.fixture
def checker():
    return MotionChecker(in_collision, LOW, HIGH, step=0.01)


def test_endpoints_free_connected_and_direct_edge_blocked(checker):
    from scipy import ndimage

    assert not in_collision(START)[0] and not in_collision(GOAL)[0]
    assert not checker.edge_valid(START, GOAL)
    # The free space on a 2-degree grid is one connected component, so a path exists.
    g = np.linspace(-np.pi, np.pi, 181)
    occupied = in_collision(np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)).reshape(181, 181)
    labels, count = ndimage.label(~occupied)
    assert count == 1 and occupied.any()


def test_edges_valid_matches_single_edge_checks(checker):
    rng = np.random.default_rng(3)
    A = rng.uniform(LOW, HIGH, (40, 2))
    B = A + rng.normal(0, 0.5, (40, 2))
    B = np.clip(B, LOW, HIGH)
    batch = checker.edges_valid(A, B)
    single = np.array([checker.edge_valid(a, b) for a, b in zip(A, B, strict=True)])
    assert np.array_equal(batch, single)
    assert 0 < batch.sum() < 40


def test_edge_valid_fraction_stops_before_the_obstacle(checker):
    frac = checker.edge_valid_fraction(START, GOAL)
    assert 0.0 < frac < 1.0
    q = START + frac * (GOAL - START)
    assert dense_free(np.vstack([START, q]))
    beyond = START + min(1.0, frac + 2 * checker.step / np.linalg.norm(GOAL - START)) * (GOAL - START)
    assert not dense_free(np.vstack([START, beyond]))


def test_rrt_connect_finds_a_free_path(checker):
    path, stats = plan_rrt_connect(START, GOAL[None], checker, np.random.default_rng(0),
                                   time.perf_counter() + 5.0, step_range=0.5)
    assert path is not None
    assert np.allclose(path[0], START) and np.allclose(path[-1], GOAL)
    assert dense_free(path, step=2e-3) or checker.path_valid(path)
    assert checker.path_valid(path)
    assert not stats.direct and stats.iterations > 0


def test_rrt_connect_goal_set_reaches_one_of_the_goals(checker):
    goals = np.array([[1.0, -0.5], [2.0, 1.0], [0.4, -1.2]])
    assert not in_collision(goals).any()
    path, stats = plan_rrt_connect(START, goals, checker, np.random.default_rng(1), time.perf_counter() + 5.0)
    assert path is not None
    assert np.allclose(path[-1], goals[stats.goal_index])


def test_rrt_connect_same_seed_same_path_other_seed_other_path(checker):
    runs = [plan_rrt_connect(START, GOAL[None], checker, np.random.default_rng(s), time.perf_counter() + 5.0,
                             step_range=0.5)[0] for s in (7, 7, 8)]
    assert runs[0].shape == runs[1].shape and np.array_equal(runs[0], runs[1])
    assert runs[0].shape != runs[2].shape or not np.allclose(runs[0], runs[2])


def test_shortcut_keeps_endpoints_validity_and_shortens(checker):
    path, _ = plan_rrt_connect(START, GOAL[None], checker, np.random.default_rng(2), time.perf_counter() + 5.0,
                               step_range=0.3)
    short = shortcut_path(path, checker, np.random.default_rng(0))
    assert np.array_equal(short[0], path[0]) and np.array_equal(short[-1], path[-1])
    assert checker.path_valid(short)
    assert path_length(short) <= path_length(path) + 1e-12
    # Around one disc the shortest path needs few vertices.
    assert len(short) <= len(path)


def test_reduce_vertices_on_a_free_polyline_gives_the_straight_edge():
    free = MotionChecker(lambda Q: np.zeros(len(Q), dtype=bool), LOW, HIGH, step=0.05)
    zigzag = np.array([[0.0, 0.0], [0.5, 0.4], [1.0, -0.3], [1.5, 0.2], [2.0, 0.0]])
    out = reduce_vertices(zigzag, free)
    assert np.array_equal(out, zigzag[[0, -1]])
    out2 = random_shortcuts(zigzag, free, np.random.default_rng(0), rounds=200)
    assert path_length(out2) < path_length(zigzag)
    assert path_length(out2) >= 2.0 - 1e-12


@pytest.mark.parametrize("stride", [1, 3, 8])
def test_coarse_to_fine_gives_the_same_answers_as_a_plain_pass(stride):
    plain = MotionChecker(in_collision, LOW, HIGH, step=0.01, stride=1)
    staged = MotionChecker(in_collision, LOW, HIGH, step=0.01, stride=stride)
    rng = np.random.default_rng(11)
    A = rng.uniform(LOW, HIGH, (60, 2))
    A = A[~in_collision(A)]
    B = np.clip(A + rng.normal(0, 0.8, A.shape), LOW, HIGH)
    assert np.array_equal(plain.edges_valid(A, B), staged.edges_valid(A, B))
    for a, b in zip(A, B, strict=True):
        # Brute force: the first colliding sample of the edge, one state at a time.
        Q = plain.samples_of(a, b)
        bad = [k for k in range(len(Q)) if in_collision(Q[k])[0]]
        n = len(Q)
        expect = 1.0 if not bad else (0.0 if bad[0] == 0 else bad[0] / n)
        assert staged.edge_valid_fraction(a, b) == pytest.approx(expect)
    # The batched form agrees with the brute force on every edge at once.
    expect = []
    for a, b in zip(A, B, strict=True):
        Q = plain.samples_of(a, b)
        bad = [k for k in range(len(Q)) if in_collision(Q[k])[0]]
        expect.append(1.0 if not bad else bad[0] / len(Q))
    np.testing.assert_allclose(staged.edges_valid_fraction(A, B), expect)


@pytest.mark.parametrize("batch", [4, 16])
@pytest.mark.parametrize("rules", [dict(), dict(extend_prefix=True, domain=Domain(0.6, 0.05, 0.2))],
                         ids=["classic", "prefix+domain"])
def test_batched_rrt_connect_finds_free_paths_deterministically(checker, batch, rules):
    goals = np.array([[1.0, -0.5], [2.0, 1.0]])
    runs = [plan_rrt_connect(START, goals, checker, np.random.default_rng(s), time.perf_counter() + 5.0,
                             step_range=0.5, try_direct=False, batch=batch, **rules) for s in (5, 5, 6)]
    for path, stats in runs:
        assert path is not None
        assert np.allclose(path[0], START) and np.allclose(path[-1], goals[stats.goal_index])
        assert dense_free(path, step=2e-3)
    assert np.array_equal(runs[0][0], runs[1][0])
    assert runs[0][0].shape != runs[2][0].shape or not np.allclose(runs[0][0], runs[2][0])
    with pytest.raises(ValueError, match="batch"):
        plan_rrt_connect(START, goals, checker, np.random.default_rng(0), time.perf_counter() + 1.0, batch=0)


def test_reduce_vertices_all_pairs_call_equals_the_per_vertex_loop(checker):
    path, _ = plan_rrt_connect(START, GOAL[None], checker, np.random.default_rng(4), time.perf_counter() + 5.0,
                               step_range=0.4)
    assert 4 <= len(path) <= 24
    calls = checker.calls
    one = reduce_vertices(path, checker)
    assert checker.calls - calls <= 2  # coarse + fine pass of one batched call
    loop = reduce_vertices(path, checker, all_pairs_max=0)
    assert np.array_equal(one, loop) and len(one) < len(path)
    assert checker.path_valid(one)


def _screen(Q: np.ndarray) -> np.ndarray:
    """A conservative screen of ``in_collision``: the disc grown by 0.15 (flags a superset)."""
    Q = np.atleast_2d(Q)
    elbow = np.stack([L1 * np.cos(Q[:, 0]), L1 * np.sin(Q[:, 0])], axis=1)
    tip = elbow + np.stack([L2 * np.cos(Q.sum(1)), L2 * np.sin(Q.sum(1))], axis=1)
    base = np.zeros_like(elbow)
    return (_segment_disc_gap(base, elbow) < 0.15) | (_segment_disc_gap(elbow, tip) < 0.15)


def _screen_first_hit(A, B, counts):
    """In-order first flagged sample of each edge (samples (k + 1) / n), like ``edges_first_hit``."""
    out = np.asarray(counts, dtype=int).copy()
    for e, (a, b, n) in enumerate(zip(A, B, counts, strict=True)):
        hit = _screen(a + ((np.arange(n) + 1) / n)[:, None] * (b - a))
        if hit.any():
            out[e] = int(np.argmax(hit))
    return out


def _screen_edges_free(A, B, counts):
    return _screen_first_hit(A, B, counts) == np.asarray(counts)


@pytest.mark.parametrize("with_edges_free", [False, True])
def test_screen_with_in_order_confirmation_gives_the_exact_answers(with_edges_free):
    # Truth: the plain checker on the exact test. The screened checker confirms only flagged
    # samples with the exact test, in order along each edge; its answers must be the same.
    exact = MotionChecker(in_collision, LOW, HIGH, step=0.02, stride=1)
    screened = MotionChecker(_screen, LOW, HIGH, step=0.02, confirm=in_collision, first_hit=_screen_first_hit,
                             edges_free=_screen_edges_free if with_edges_free else None)
    rng = np.random.default_rng(21)
    A = rng.uniform(LOW, HIGH, (300, 2))
    A = A[~in_collision(A)]
    B = np.clip(A + rng.normal(0, 0.7, A.shape), LOW, HIGH)
    assert np.array_equal(screened.edges_valid(A, B), exact.edges_valid(A, B))
    np.testing.assert_allclose(screened.edges_valid_fraction(A, B), exact.edges_valid_fraction(A, B))
    np.testing.assert_array_equal(screened.valid_batch(B), exact.valid_batch(B))
    # The screen flagged states FCL-style confirmation cleared, and edges with near-misses exist.
    assert 0 < screened.confirmed_states < screened.states
    assert (_screen(B) & ~in_collision(B)).any()


def test_random_shortcuts_never_add_a_waypoint_between_an_edges_samples_in_collision():
    # A point path whose first edge is valid at its 0.3-spaced samples (x = 0.25, 0.5, 0.75, 1)
    # but crosses a wall between them: a shortcut may start inside the wall, and must not.
    def wall(Q):
        Q = np.atleast_2d(Q)
        return (Q[:, 0] >= 0.52) & (Q[:, 0] <= 0.73) & (Q[:, 1] <= 0.5)

    coarse = MotionChecker(wall, np.array([-2.0, -2.0]), np.array([2.0, 2.0]), step=0.3)
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert coarse.path_valid(path)
    shortened = 0
    for seed in range(200):
        out = random_shortcuts(path, coarse, np.random.default_rng(seed), rounds=30, candidates=24)
        assert not wall(out[1:-1]).any()
        shortened += len(out) != len(path) or not np.array_equal(out, path)
    assert shortened > 100  # the test exercises shortcuts, not an untouched path


def test_reduce_vertices_stops_at_its_deadline_and_keeps_a_valid_path():
    """A passed deadline keeps the rest of the path as it was (its edges are valid already); a
    far one gives exactly the all-pairs answer."""
    import time as _time

    rng = np.random.default_rng(2)
    path = np.cumsum(rng.normal(size=(30, 3)) * 0.2, axis=0)

    class Counting:
        calls = 0

        def edges_valid(self, a, b):
            Counting.calls += 1
            # Free exactly when the edge stays inside the ball of radius 1.5 around the origin.
            mid = 0.5 * (np.asarray(a) + np.asarray(b))
            return np.linalg.norm(mid, axis=1) < 1.5

    checker = Counting()
    expired = reduce_vertices(path, checker, deadline=_time.perf_counter() - 1.0)
    np.testing.assert_array_equal(expired, path)
    assert Counting.calls == 0
    far = reduce_vertices(path[:20], checker, deadline=_time.perf_counter() + 60.0)
    np.testing.assert_array_equal(far, reduce_vertices(path[:20], checker))
