"""Benchmark: FCL validation and the sphere checker on the Panda in MotionBenchMaker scenes.

Run: ``python bench/validation.py`` (about a minute; ``--configs N`` changes the
size of the conservativeness check, default 100,000). Needs ``../shared/mbm/mbm_panda_dev.tar.bz2``
beside the repository. Prints one table: time per path/segment of the validator (discrete at
the robot-derived resolution, and continuous), µs per configuration of the FCL scene query and
of the sphere checker (batches of 1 and 1,000, same configurations), and the sphere checker's
false-free (must be 0) and false-collision rates against FCL.
"""

from __future__ import annotations

import argparse
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.spheres import SphereChecker, SphereModel
from motionkit.planners.validate import densify_path, validate_path
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Cylinder, Sphere
from motionkit.robots.spatial import quat_to_matrix, transform

TARBALL = Path(__file__).resolve().parents[1].parent / "shared" / "mbm" / "mbm_panda_dev.tar.bz2"
FAMILIES = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"]


def scene_obstacles(path: Path) -> list[Obstacle]:
    """MoveIt PlanningScene YAML -> obstacles (box / cylinder [height, radius] / sphere)."""
    doc = yaml.safe_load(path.read_text())
    out = []
    for co in doc["world"]["collision_objects"]:
        for k, (prim, pose) in enumerate(zip(co["primitives"], co["primitive_poses"], strict=True)):
            d = prim["dimensions"]
            if prim["type"] == "box":
                shape = Box(tuple(d))
            elif prim["type"] == "cylinder":  # MoveIt: [height, radius]
                shape = Cylinder(d[1], d[0])
            else:
                shape = Sphere(d[0])
            T = transform(quat_to_matrix(pose["orientation"]), pose["position"])
            out.append(Obstacle(f"{co['id']}_{k}", shape, T))
    return out


def request_states(path: Path, names) -> tuple[np.ndarray, np.ndarray]:
    doc = yaml.safe_load(path.read_text())
    js = doc["start_state"]["joint_state"]
    start = dict(zip(js["name"], js["position"], strict=True))
    goal = {c["joint_name"]: c["position"] for c in doc["goal_constraints"][0]["joint_constraints"]}
    return np.array([start[n] for n in names]), np.array([goal[n] for n in names])


def timed(fn, repeat: int = 1) -> tuple[float, object]:
    t0 = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return (time.perf_counter() - t0) / repeat, out


def median_us(fn, per: int, repeat: int) -> float:
    """Median over ``repeat`` runs of ``fn``'s time in µs, divided by ``per`` items."""
    times = [timed(fn)[0] for _ in range(repeat)]
    return float(np.median(times)) / per * 1e6


def rrt_edges(robot, rng, count: int, length: float) -> tuple[np.ndarray, np.ndarray]:
    """``count`` edges of max-norm ``length`` from uniform starts in random directions (ends kept in limits)."""
    lim = robot.limits
    A = lim.sample(rng, count)
    d = rng.uniform(-1.0, 1.0, A.shape)
    d *= length / np.abs(d).max(axis=1, keepdims=True)
    B = np.where((A + d > lim.upper) | (A + d < lim.lower), A - d, A + d)  # reflect off a limit
    return A, B


_COMPILE_PROBE = """
import time
t0 = time.perf_counter()
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.spheres import SphereChecker
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box
robot = load_robot("planar2r")
scene = Scene([Obstacle("b", Box((0.2, 0.2, 0.2)))], robot)
t1 = time.perf_counter()
c = SphereChecker(scene)
c.in_collision_batch(robot.limits.sample(__import__("numpy").random.default_rng(0), 3))
c.edges_free(robot.limits.sample(__import__("numpy").random.default_rng(0), 3), robot.limits.sample(
    __import__("numpy").random.default_rng(1), 3), 0.05)
print(time.perf_counter() - t1)
"""


def compile_times() -> tuple[float, float]:
    """Seconds to build a first checker and query it in a fresh process: with an empty numba cache
    (a private NUMBA_CACHE_DIR, so the compile really happens) and again with that cache filled."""
    import os
    import subprocess
    import sys

    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = [float(subprocess.run([sys.executable, "-c", _COMPILE_PROBE], env=env, check=True, capture_output=True,
                                    text=True).stdout) for _ in range(2)]
    return out[0], out[1]


def free_path(scene: Scene, q0: np.ndarray, q1: np.ndarray, m: int = 100) -> np.ndarray:
    """m waypoints on the straight joint line from q0 towards q1, shortened until the path is valid."""
    for alpha in (1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1, 0.05):
        path = q0 + np.linspace(0.0, alpha, m)[:, None] * (q1 - q0)
        if validate_path(scene, path, clearance=False).valid:
            return path
    raise RuntimeError("no valid straight path found from the start state")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=100_000, help="configurations in the conservativeness check")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if not TARBALL.exists():
        raise SystemExit(f"MBM data not found: {TARBALL}")
    rng = np.random.default_rng(args.seed)
    panda = load_robot("panda", finger_opening=0.065)  # the MBM requests' finger state
    rows: list[tuple[str, str, str]] = []
    # Machine reference: dependencies.md measured 0.76 µs for a free capsule–box fcl.collide.
    import fcl

    a = fcl.CollisionObject(fcl.Capsule(0.1, 0.6), fcl.Transform(np.array([0.0, 0.0, 2.0])))
    b = fcl.CollisionObject(fcl.Box(1.0, 0.5, 0.2))
    t_ref, _ = timed(lambda: [fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) for _ in range(2000)])
    rows.append(
        ("machine reference: fcl.collide capsule-box", f"{t_ref / 2000 * 1e6:.2f} µs", "0.76 µs in dependencies.md")
    )
    with tempfile.TemporaryDirectory() as tmp:
        wanted = [
            f"problems/{f}_panda/{kind}{i:04d}.yaml" for f in FAMILIES for i in (1, 2) for kind in ("scene", "request")
        ]
        with tarfile.open(TARBALL, "r:bz2") as tar:
            tar.extractall(tmp, members=[tar.getmember(w) for w in wanted], filter="data")
        root = Path(tmp) / "problems"
        scene = Scene(scene_obstacles(root / "bookshelf_small_panda/scene0001.yaml"), panda)
        q_start, q_goal = request_states(root / "bookshelf_small_panda/request0001.yaml", panda.joint_names)

        # ---- validator on a 100-waypoint path --------------------------------------------
        path = free_path(scene, q_start, q_goal)
        segs = len(path) - 1
        samples = len(densify_path(panda, path, 0.005)[0])
        validate_path(scene, path, clearance=False)  # warm up (hulls for continuous checks)
        t_disc, v_disc = timed(lambda: validate_path(scene, path, continuous=False, clearance=False), 3)
        t_cont, v_cont = timed(lambda: validate_path(scene, path, discrete=False, clearance=False), 3)
        t_all, v_all = timed(lambda: validate_path(scene, path), 1)
        assert v_disc.valid and v_cont.valid and v_all.valid
        rows.append(
            (
                "validate_path discrete (eps 5 mm)",
                f"{t_disc * 1e3:.1f} ms/path, {t_disc / segs * 1e6:.0f} µs/seg",
                f"{samples} samples",
            )
        )
        rows.append(
            (
                "validate_path continuous (screw, 2 cm)",
                f"{t_cont * 1e3:.1f} ms/path, {t_cont / segs * 1e6:.0f} µs/seg",
                "target ≤ 200 µs/seg",
            )
        )
        rows.append(("validate_path full (+clearance)", f"{t_all * 1e3:.1f} ms/path", f"{segs} segments"))

        # ---- FCL scene query vs the sphere checker, same configurations ------------------
        Q = panda.limits.sample(rng, 1000)
        checker = SphereChecker(scene)
        scene.in_collision_batch(Q[:50])
        checker.in_collision_batch(Q[:50])
        f1 = median_us(lambda: [scene.in_collision(q) for q in Q[:300]], 300, 3)
        fb = median_us(lambda: scene.in_collision_batch(Q), 1000, 3)
        s1 = median_us(lambda: [checker.in_collision(q) for q in Q[:1000]], 1000, 5)
        sb = median_us(lambda: checker.in_collision_batch(Q), 1000, 9)
        fk = median_us(lambda: panda.link_poses_batch(Q), 1000, 5)
        rows.append(("FCL in_collision, batch of 1", f"{f1:.1f} µs/config", "target ≤ 50 µs"))
        rows.append(("FCL in_collision_batch, 1000", f"{fb:.1f} µs/config", "target ≤ 50 µs"))
        rows.append(("sphere checker, batch of 1", f"{s1:.2f} µs/config", f"{f1 / s1:.1f}× FCL; aim ≤ 20 µs"))
        rows.append(
            ("sphere checker, batch of 1000", f"{sb:.2f} µs/config", f"{fb / sb:.1f}× FCL; target ≤ 3 µs, ≥ 10×")
        )
        rows.append(("  numpy batched FK, for scale", f"{fk:.2f} µs/config", "the kernel does its own FK"))
        model = SphereModel.for_robot(panda)
        rows.append(("sphere model", f"{model.count} spheres", f"{len(panda.geometries)} geometries"))
        fine = SphereChecker(scene, cover="fine")  # the arm planners' default cover
        fine.in_collision_batch(Q[:50])
        sf = median_us(lambda: fine.in_collision_batch(Q), 1000, 9)
        rows.append(("  fine cover (planners' default), batch of 1000", f"{sf:.2f} µs/config",
                     f"{fine.model.count} spheres, {fb / sf:.1f}× FCL"))

        # ---- edges: typical RRT edges, 0.3 rad max-norm, samples 0.05 rad apart ---------------
        A, B = rrt_edges(panda, rng, 1000, 0.3)
        n_samples = len(A) * (int(np.ceil(0.3 / 0.05 - 1e-9)) + 1)
        free = checker.edges_free(A, B, 0.05)
        e_b = median_us(lambda: checker.edges_free(A, B, 0.05), len(A), 9)
        e_1 = median_us(lambda: [checker.edge_free(a, b, 0.05) for a, b in zip(A, B, strict=True)], len(A), 5)
        e_s = median_us(lambda: checker.edges_free(A, B, 0.05, swept=True), len(A), 9)
        free_s = checker.edges_free(A, B, 0.05, swept=True)
        S = A[:, None] + np.linspace(0.0, 1.0, 7)[None, :, None] * (B - A)[:, None]  # the same 7 samples
        e_f = median_us(lambda: scene.in_collision_batch(S.reshape(-1, panda.dof)), len(A), 3)
        rows.append(("edges_free, 1000 edges of 0.3 rad, step 0.05", f"{e_b:.2f} µs/edge",
                     f"{free.mean():.0%} free; {n_samples // len(A)} samples/edge"))
        rows.append(("  edge_free, one edge per call", f"{e_1:.2f} µs/edge", ""))
        rows.append(("  edges_free swept=True", f"{e_s:.2f} µs/edge", f"{free_s.mean():.0%} free (conservative)"))
        rows.append(("  FCL on the same samples (all 7)", f"{e_f:.1f} µs/edge", f"{e_f / e_b:.0f}× edges_free"))
        cold, warm = compile_times()
        rows.append(("numba compile: first checker, cold / cached", f"{cold:.1f} s / {warm:.2f} s",
                     "build + first query, fresh process"))

        # ---- conservativeness on the MBM scenes ------------------------------------------
        scenes = sorted(root.glob("*/scene*.yaml"))
        per = int(np.ceil(args.configs / len(scenes)))
        total = ff = fc = nc = 0
        ff_fine = fc_fine = 0
        t_fcl = t_sph = 0.0
        for path_s in scenes:
            sc = Scene(scene_obstacles(path_s), panda)
            ch = SphereChecker(sc)
            Qs = panda.limits.sample(rng, per)
            dt, truth = timed(
                lambda sc=sc, Qs=Qs: np.concatenate(
                    [sc.in_collision_batch(Qs[i : i + 1000]) for i in range(0, len(Qs), 1000)]
                )
            )
            t_fcl += dt
            dt, mine = timed(
                lambda ch=ch, Qs=Qs: np.concatenate(
                    [ch.in_collision_batch(Qs[i : i + 1000]) for i in range(0, len(Qs), 1000)]
                )
            )
            t_sph += dt
            total += len(Qs)
            nc += int(truth.sum())
            ff += int(np.sum(truth & ~mine))
            fc += int(np.sum(mine & ~truth))
            fine_hits = SphereChecker(sc, cover="fine").in_collision_batch(Qs)
            ff_fine += int(np.sum(truth & ~fine_hits))
            fc_fine += int(np.sum(fine_hits & ~truth))
        rows.append(
            (f"conservativeness, {len(scenes)} MBM scenes", f"{total} configs", f"{nc / total:.1%} collide (FCL)")
        )
        rows.append(("  false free (must be 0)", f"{ff}", f"{ff / total:.4%}"))
        rows.append(("  false collision", f"{fc}", f"{fc / total:.2%} of all, {fc / max(1, total - nc):.2%} of free"))
        rows.append(("  time FCL / spheres", f"{t_fcl / total * 1e6:.1f} / {t_sph / total * 1e6:.1f} µs/config", ""))
        rows.append(("  fine cover: false free / false collision", f"{ff_fine} / {fc_fine}",
                     f"{fc_fine / total:.2%} of all, {fc_fine / max(1, total - nc):.2%} of free"))

    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    print(f"{'measure':<{w0}}  {'value':<{w1}}  note")
    print("-" * (w0 + w1 + 40))
    for a, b, c in rows:
        print(f"{a:<{w0}}  {b:<{w1}}  {c}")


if __name__ == "__main__":
    main()
