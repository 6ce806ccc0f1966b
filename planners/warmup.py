"""Compile every numba kernel once, before anything is timed.

The hot loops (sphere checker, the compiled RRT-Connect and shortcutting on it, the scene's
broad phase and URDF link poses, the continuous validator, numeric IK, the wavefront) are numba
functions compiled on their first call and cached on disk (``__pycache__`` beside each module).
On a fresh install the first call of each compiles for seconds, and inside a planner's time
limit that would turn a solvable problem into a time-out; later processes load the cache in
well under a second. ``warm_up`` makes those first calls on a tiny Panda problem. The
comparison runner calls it in the parent before it forks its workers (which then inherit the
compiled code), the test suite once per session.

``prepare_robot`` does the per-robot work a run would otherwise repeat (the robot's sphere
cover, its motion bound, the convex hulls of its meshes, and the kernels' signatures for its
arrays): the comparison runner calls it in the parent for every problem's robot, so forked
runs inherit it; each is computed once per robot object, whatever the scene, and the caches
are keyed so that a run gets the same values it would have computed itself.
"""

from __future__ import annotations

import functools
import time

import numpy as np

# Modules whose numba kernels are compiled with cache=True (relative to the planners package), by
# the group of planners that call them; ``warm_up`` compiles a group's kernels together.
KERNEL_GROUPS: dict[str, tuple[str, ...]] = {
    "scene": ("scene.py",),  # URDF link poses and the FCL broad phase: every scene of a URDF arm
    "arm": ("_sphere_kernel.py", "sphere_fit.py", "arm/_rrt_kernel.py", "arm/_shortcut_kernel.py"),  # sampling planners
    "ik": ("ik/numeric.py",),  # numeric IK: ik planners, pose goals, Cartesian paths
    "mobile": ("mobile/wavefront.py",),
}
KERNEL_MODULES = tuple(m for group in KERNEL_GROUPS.values() for m in group)

# The groups a problem kind's planners may call (a kind not listed: every group).
KIND_GROUPS: dict[str, tuple[str, ...]] = {
    "arm_plan": ("scene", "arm", "ik"),
    "ik": ("scene", "ik"),
    "trajectory": ("scene", "ik"),
    "time_parameterization": ("scene", "ik"),
    "cspace": ("scene",),
    "mobile_plan": ("mobile",),
}


def groups_for_kind(kind: str) -> tuple[str, ...]:
    """The kernel groups (``KERNEL_GROUPS`` keys) the planners of problem kind ``kind`` may call."""
    return KIND_GROUPS.get(kind, tuple(KERNEL_GROUPS))


def groups_for_problem(kind: str, problem=None) -> tuple[str, ...]:
    """``groups_for_kind``, without numeric IK for an arm problem with joint goals (only pose goals
    call IK)."""
    groups = groups_for_kind(kind)
    if kind == "arm_plan" and problem is not None:
        from .arm.problem import JointGoal

        if isinstance(getattr(problem, "goal", None), JointGoal):
            groups = tuple(g for g in groups if g != "ik")
    return groups


def kernel_cache_present(groups=None, modules=None) -> bool:
    """True when every kernel module of ``groups`` (default: all), or the ``modules`` given (paths
    relative to the planners package, as in ``KERNEL_GROUPS``), has a numba cache index beside it
    (``__pycache__/<module>.*.nbi``), i.e. this install has compiled those kernels before. With
    ``NUMBA_CACHE_DIR`` set the cache lives elsewhere and is assumed present. A cache of another
    CPU still misses; that is not detected."""
    import os
    from pathlib import Path

    if os.environ.get("NUMBA_CACHE_DIR"):
        return True
    root = Path(__file__).resolve().parent
    if modules is None:
        names = tuple(KERNEL_GROUPS) if groups is None else tuple(groups)
        modules = tuple(m for g in names for m in KERNEL_GROUPS[g])
    for rel in modules:
        module = root / rel
        if not any((module.parent / "__pycache__").glob(f"{module.stem}.*.nbi")):
            return False
    return True


@functools.cache
def _tiny_panda():
    """The Panda, a scene with one box and two nearby writable configurations (numba compiles one
    signature per array flag, and planners pass their own writable arrays, not ``robot.home``).
    Built once per process: every warmer uses it, none changes it (the configurations are copied)."""
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Box

    from .scene import Obstacle, Scene

    robot = load_robot("panda")
    pose = np.eye(4)
    pose[:3, 3] = (0.6, 0.0, 0.4)
    scene = Scene([Obstacle("warm_up_box", Box((0.1, 0.1, 0.1)), pose)], robot)
    q0 = np.array(robot.home, dtype=float)
    return robot, scene, q0, q0 + 0.05


def _configs():
    """The tiny Panda with fresh writable copies of its two configurations."""
    robot, scene, q0, q1 = _tiny_panda()
    return robot, scene, q0.copy(), q1.copy()


def _warm_scene() -> None:
    from .validate import validate_path

    _, scene, q0, q1 = _configs()
    scene.in_collision(q0)
    scene.in_collision_batch(np.vstack([q0, q1]))
    scene.min_distance(q0)
    scene._broad.poses_one(q0)  # the clearance search's placements (not every tiny path needs one)
    validate_path(scene, np.vstack([q0, q1]), continuous=True)


def _warm_arm() -> None:
    from .arm.checkers import motion_checker
    from .arm.problem import ArmPlanProblem, JointGoal
    from .arm.rrt_connect import plan_rrt_connect
    from .arm.settings import CheckerSettings
    from .arm.shortcut import shortcut_path
    from .sphere_fit import cover_mesh
    from .spheres import SphereChecker

    if not kernel_cache_present(modules=("sphere_fit.py",)):
        # The cover fit's kernels, compiled when missing: the Panda's covers may come from the disk
        # cache, a new robot's not. When cached they are left to load at a fit's first call (~50 ms
        # inside a fit of seconds), so a process whose covers are all on disk never loads them.
        cover_mesh(0.01 * np.eye(3), np.array([[0, 1, 2]]))
    robot, scene, q0, q1 = _configs()
    # The "fine" cover: the search checker's default, so a Panda problem reuses this robot tree.
    spheres = SphereChecker(scene, cover="fine")
    spheres.in_collision_batch(q0[None])
    spheres.edges_free(q0[None], q1[None], 0.05, swept=True)
    spheres.edges_free(q0[None], q1[None], counts=np.array([2]))
    spheres.edges_first_hit(q0[None], q1[None], np.array([2]))
    problem = ArmPlanProblem(robot, scene, q0, JointGoal(q1[None]))
    for swept in (True, False):
        checker = motion_checker(problem, CheckerSettings(kind="spheres", swept_edges=swept))
        plan_rrt_connect(q0, q1[None], checker, np.random.default_rng(0), time.perf_counter() + 5.0,
                         try_direct=False, max_iterations=1)
        shortcut_path(np.vstack([q0, 0.5 * (q0 + q1), q1]), checker, np.random.default_rng(0), rounds=2, candidates=2)


def _warm_ik() -> None:
    from .ik.numeric import solve_ik_numeric

    robot, _, _, q1 = _configs()
    solve_ik_numeric(robot, robot.fk(q1), time_limit=5.0)


def _warm_mobile() -> None:
    from .mobile.wavefront import descend, wavefront_distances

    free = np.zeros((3, 3), dtype=bool)
    for connectivity in (4, 8):
        descend(wavefront_distances(free, (0, 0), connectivity), (2, 2), connectivity)


_WARMERS = {"scene": _warm_scene, "arm": _warm_arm, "ik": _warm_ik, "mobile": _warm_mobile}


def warm_up(groups=None) -> float:
    """Compile (or load from the cache) the kernels of ``groups`` (``KERNEL_GROUPS`` keys; default:
    every group); returns the seconds it took."""
    t0 = time.perf_counter()
    for name in KERNEL_GROUPS if groups is None else groups:
        _WARMERS[name]()
    return time.perf_counter() - t0


_PREPARED: dict[tuple, tuple] = {}


def prepare_robot(robot, checker=None) -> bool:
    """Compute once per robot (object, keyed by its geometry tuple, which the catalog's copies of
    one model share) and search checker what every arm run on it builds first: the sphere
    checker's robot model and kernel signatures for ``checker`` (an ``arm.settings.CheckerSettings``;
    None: the default one), the motion bound and the mesh hulls the validator reads. Works on an
    obstacle-free scene, so nothing of any problem's scene is done ahead of its run. Returns True
    when it did the work now, False when it was done before (or the object is not an arm with
    collision geometry)."""
    geometries = getattr(robot, "geometries", None)
    if not geometries or getattr(robot, "dof", 0) < 1:
        return False
    from .arm.settings import CheckerSettings

    checker = CheckerSettings() if checker is None else checker
    key = (id(geometries), checker.kind, checker.sphere_cover, checker.inflate_m)
    hit = _PREPARED.get(key)
    if hit is not None and hit[0] is geometries:
        return False
    from .arm.checkers import motion_checker
    from .arm.problem import ArmPlanProblem, JointGoal
    from .scene import Scene
    from .validate import validate_path

    scene = Scene([], robot)
    q0 = np.array(robot.home, dtype=float)
    q1 = np.clip(q0 + 0.01, robot.limits.lower, robot.limits.upper)
    problem = ArmPlanProblem(robot, scene, q0, JointGoal(q1[None]))
    motion_checker(problem, checker).edges_valid(q0[None], q1[None])
    scene.in_collision(q0)
    validate_path(scene, np.vstack([q0, q1]), continuous=True)
    warm_timing(robot)
    _PREPARED[key] = (geometries,)
    return True


_TIMING_WARM = False


def warm_timing(robot) -> None:
    """TOPP-RA's first call in a process costs about a second on a fresh import and some
    milliseconds of solver set-up after it, a one-time cost like numba's start-up: paid in
    set-up (or once in ``compare``'s parent, inherited by its forked runs), not inside a run's
    clock. Robots without finite velocity and acceleration limits are not timed: nothing to do."""
    global _TIMING_WARM
    lim = robot.limits
    if _TIMING_WARM or not (np.all(np.isfinite(lim.velocity)) and np.all(np.isfinite(lim.acceleration))):
        return
    from .trajectory.piecewise import TrajectoryError
    from .trajectory.toppra_param import toppra_parameterize

    q0 = np.clip(np.asarray(robot.home, dtype=float), lim.lower, lim.upper)
    span = np.asarray(lim.upper, dtype=float) - np.asarray(lim.lower, dtype=float)
    path = np.vstack([q0, q0 + 0.01 * np.where(np.isfinite(span), span, 1.0)])
    try:
        toppra_parameterize(path, lim.velocity, lim.acceleration).trajectory.sample(0.01)
    except TrajectoryError:
        pass  # a failed warm-up only leaves the one-time cost inside the first run
    _TIMING_WARM = True


def prepare_problem(problem, options=None) -> bool:
    """``prepare_robot`` of an arm problem's robot (``problem.robot`` with a ``problem.scene``) for
    the search checker of a planner's validated ``options`` (their ``checker`` section, if any);
    False for other problems."""
    robot = getattr(problem, "robot", None)
    if robot is None or getattr(problem, "scene", None) is None:
        return False
    return prepare_robot(robot, getattr(options, "checker", None))
