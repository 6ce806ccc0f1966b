"""Forward-kinematics benchmark: batched and single-configuration FK of the catalog arms.

    python bench/fk.py            # short run (about 10 s)
    python bench/fk.py --full     # 1,000,000 PUMA configurations, 100,000 for the URDF arms

Rows: PUMA 560 batch FK (target ≤ 2 µs per configuration) and single-configuration FK;
Panda / UR5 batched link poses (numpy tree walk) against a Python loop over pinocchio;
roboticstoolbox-python's Puma560 ``fkine`` beside ours when it is importable. Times are the
best of ``--repeat`` runs, wall clock, in µs per configuration.

Collision rows (target ≤ 50 µs per configuration): the Panda (fingers at the MBM requests'
0.065 m) in the MotionBenchMaker scene ``bookshelf_small_panda/scene0001`` from
``../shared/mbm/mbm_panda_dev.tar.bz2``, ``Scene.in_collision`` one configuration at a time
and ``Scene.in_collision_batch`` on batches of 1,000, the same random configurations; these
rows give the median of ``max(5, --repeat)`` runs (the machine is shared). Skipped when the
MBM data is absent.
"""

from __future__ import annotations

import argparse
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np
from motionkit.robots import load_robot

PUMA_TARGET_US = 2.0
COLLISION_TARGET_US = 50.0
MBM_TARBALL = Path(__file__).resolve().parents[1].parent / "shared" / "mbm" / "mbm_panda_dev.tar.bz2"
MBM_SCENE = "problems/bookshelf_small_panda/scene0001.yaml"


def best_time(fn, repeat: int) -> float:
    """Smallest wall-clock time of ``repeat`` calls of ``fn()``, in s."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def per_call(fn, args, repeat: int) -> float:
    """µs per element of ``args`` for a Python loop calling ``fn(a)``."""
    def loop():
        for a in args:
            fn(a)

    return best_time(loop, repeat) / len(args) * 1e6


def median_time(fn, repeat: int) -> float:
    """Median wall-clock time of ``repeat`` calls of ``fn()``, in s."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


Row = tuple[str, int, float, str]


def collision_rows(n_single: int, n_batch: int, repeat: int, seed: int) -> list[Row]:
    """Panda FCL collision queries in an MBM scene, µs per configuration (median of ``repeat`` runs)."""
    if not MBM_TARBALL.exists():
        return [("panda FCL in_collision (MBM scene)", 0, float("nan"), f"skipped: {MBM_TARBALL} absent")]
    from motionkit.planners.scene import Scene
    from motionkit.problems.moveit import load_moveit_scene

    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(MBM_TARBALL, "r:bz2") as tar:
            tar.extractall(tmp, members=[tar.getmember(MBM_SCENE)], filter="data")
        obstacles = load_moveit_scene(Path(tmp) / MBM_SCENE)
    panda = load_robot("panda", finger_opening=0.065)
    scene = Scene(obstacles, panda)
    Q = panda.limits.sample(np.random.default_rng(seed), n_batch)
    scene.in_collision_batch(Q[:10])  # compile (or load) the kernels, warm the caches
    scene.in_collision(Q[0])
    colliding = scene.in_collision_batch(Q).mean()
    where = f"{len(obstacles)} obstacles, {colliding:.0%} of configurations collide"

    def one_by_one():
        for q in Q[:n_single]:
            scene.in_collision(q)

    out = []
    us = median_time(one_by_one, repeat) / n_single * 1e6
    verdict = "meets" if us <= COLLISION_TARGET_US else "MISSES"
    out.append(("panda FCL in_collision (one configuration)", n_single, us,
                f"target <= {COLLISION_TARGET_US:g} us: {verdict}; {where}"))
    us = median_time(lambda: scene.in_collision_batch(Q), repeat) / n_batch * 1e6
    verdict = "meets" if us <= COLLISION_TARGET_US else "MISSES"
    out.append(("panda FCL in_collision_batch (1,000)", n_batch, us,
                f"target <= {COLLISION_TARGET_US:g} us: {verdict}"))
    return out


def rows(n_puma: int, n_urdf: int, n_single: int, repeat: int, seed: int) -> list[Row]:
    rng = np.random.default_rng(seed)
    out: list[Row] = []

    puma = load_robot("puma560")
    Q = puma.limits.sample(rng, n_puma)
    puma.fk_batch(Q[:10])
    us = best_time(lambda: puma.fk_batch(Q), repeat) / n_puma * 1e6
    verdict = "meets" if us <= PUMA_TARGET_US else "MISSES"
    out.append(("puma560 fk_batch", n_puma, us, f"target <= {PUMA_TARGET_US} us: {verdict}"))
    m = min(n_puma, 200_000)  # 7 frames per configuration: keep the output below 100 MB
    us = best_time(lambda: puma.link_poses_batch(Q[:m]), repeat) / m * 1e6
    out.append(("puma560 link_poses_batch (7 frames)", m, us, ""))
    out.append(("puma560 fk (one configuration)", n_single, per_call(puma.fk, Q[:n_single], repeat), ""))
    out.append(("puma560 jacobian", n_single, per_call(puma.jacobian, Q[:n_single], repeat), ""))
    f = puma.casadi_fk
    out.append(("puma560 casadi_fk call", n_single // 10, per_call(f, Q[: n_single // 10], repeat),
                "casadi Function call overhead"))

    try:
        import roboticstoolbox as rtb
    except ImportError:
        out.append(("roboticstoolbox Puma560 fkine", 0, float("nan"),
                    "skipped: roboticstoolbox-python not installed (pip install '.[bench]')"))
    else:
        ref = rtb.models.DH.Puma560()
        m = min(n_puma, 10000)
        Qr = Q[:m]
        us = best_time(lambda: ref.fkine(Qr), repeat) / m * 1e6
        # The toolbox's table has d1 = shoulder height; ours has d1 = 0, so T_rtb = Tz(d1) · T_ours.
        lift = np.eye(4)
        lift[2, 3] = ref.links[0].d
        agree = max(np.abs(np.array(ref.fkine(q).A) - lift @ puma.fk(q)).max() for q in Qr[:100])
        out.append(("roboticstoolbox Puma560 fkine (trajectory)", m, us,
                    f"max |T_rtb - Tz(d1) T_ours| = {agree:.1e} on 100 configurations"))
        out.append(("roboticstoolbox Puma560 fkine (one)", n_single // 10,
                    per_call(ref.fkine, Qr[: n_single // 10], repeat), ""))

    import pinocchio as pin

    for name in ("panda", "ur5"):
        arm = load_robot(name)
        Qa = arm.limits.sample(rng, n_urdf)
        arm.link_poses_batch(Qa[:10])
        us = best_time(lambda arm=arm, Qa=Qa: arm.link_poses_batch(Qa), repeat) / n_urdf * 1e6
        out.append((f"{name} link_poses_batch ({len(arm.link_names)} frames)", n_urdf, us, "numpy tree walk"))
        us = best_time(lambda arm=arm, Qa=Qa: arm.fk_batch(Qa), repeat) / n_urdf * 1e6
        out.append((f"{name} fk_batch", n_urdf, us, ""))
        model, data = arm.pin_model, arm.pin_model.createData()

        def pin_link_poses(q, model=model, data=data):
            pin.forwardKinematics(model, data, q)
            return np.array([M.homogeneous for M in data.oMi])

        def pin_fk_only(q, model=model, data=data):
            pin.forwardKinematics(model, data, q)

        m = min(n_urdf, 20000)
        us = per_call(pin_link_poses, Qa[:m], repeat)
        out.append((f"{name} pinocchio loop, link poses to numpy", m, us, "forwardKinematics + oMi"))
        us = per_call(pin_fk_only, Qa[:m], repeat)
        out.append((f"{name} pinocchio loop, forwardKinematics only", m, us, "no conversion"))
        us = per_call(arm.fk, Qa[:n_single], repeat)
        out.append((f"{name} fk (one configuration)", n_single, us, "pinocchio"))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--full", action="store_true", help="1e6 PUMA and 1e5 URDF configurations")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    n_puma, n_urdf = (1_000_000, 100_000) if args.full else (100_000, 10_000)
    table = rows(n_puma, n_urdf, n_single=5000, repeat=args.repeat, seed=args.seed)
    table += collision_rows(n_single=1000, n_batch=1000, repeat=max(5, args.repeat), seed=args.seed)
    width = max(len(r[0]) for r in table)
    print(f"{'case':<{width}}  {'N':>9}  {'us/config':>10}  note")
    print("-" * (width + 40))
    for name, n, us, note in table:
        shown = "-" if np.isnan(us) else f"{us:10.3f}"
        print(f"{name:<{width}}  {n:>9}  {shown:>10}  {note}")


if __name__ == "__main__":
    main()
