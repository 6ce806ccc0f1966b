"""motionkit's arm.rrt_connect against pyroboplan's RRT and BiRRT on pyroboplan's own Panda example scene.

pyroboplan is not a motionkit dependency (its pins clash with ours), so it lives in a venv of its
own and this file has two roles:

- ``--role pyroboplan`` runs in pyroboplan's interpreter. It builds the scene of pyroboplan's
  ``examples/rrt_panda.py`` (``load_models``, ``add_self_collisions``, ``add_object_collisions``:
  a ground box, two spheres and two boxes in the universe frame, which is ``panda_link0``), draws
  seeded collision-free start/goal pairs with pyroboplan's own checker
  (``get_random_collision_free_state``), plans each pair with ``RRTPlanner`` using the example's
  options (RRT) and the same options with ``bidirectional_rrt=True`` (BiRRT), and prints ONE JSON
  document on stdout: the obstacles, the pairs, the panda_link7 pose at every start (for the frame
  check) and per run success, planning time (s) and path length (rad).
- the default role runs in motionkit's interpreter: it calls the first role as a subprocess,
  rebuilds the obstacles as a motionkit ``Scene``, re-checks every pair with our FCL scene and
  limits, plans the same pairs with ``get_planner("arm.rrt_connect")`` and prints one table.

Commands (one-time setup, then the benchmark; the default run takes about 1-2 min)::

    python3 -m venv ../prp-venv && ../prp-venv/bin/pip install pyroboplan   # pyroboplan 1.3.1
    python bench/pyroboplan_scene.py --pyroboplan-python ../prp-venv/bin/python
    python bench/pyroboplan_scene.py --repeats 3     # less timing noise, ~3 min
    python bench/pyroboplan_scene.py --fingers free  # pyroboplan's 9-joint model
    ../prp-venv/bin/python bench/pyroboplan_scene.py --role pyroboplan --pairs 3        # raw JSON

(``python`` is motionkit's interpreter.) The pyroboplan interpreter defaults to ``$PYROBOPLAN_PYTHON``;
when it is missing or cannot import pyroboplan the script prints "pyroboplan not available: ..."
and ``run_comparison`` returns ``[]``. From another benchmark::

    sys.path.insert(0, str(Path(__file__).parent)); import pyroboplan_scene
    pyroboplan_scene.print_table(pyroboplan_scene.run_comparison("../prp-venv/bin/python", 20, 0, 5.0))

Model differences, measured: pyroboplan ships its own panda_description. Its collision meshes
for links 0-7 and the hand are byte-identical to example-robot-data's, its SRDF is identical, and
the kinematics agree (the frame check below). Two things differ. (1) The joint limits are the old
MoveIt values (e.g. joint 1 +-2.9671, joint 4 [-3.1416, 0.0873]), wider than example-robot-data's
datasheet limits (+-2.8973, [-3.0718, -0.0698]). (2) Each finger is the ``finger.stl`` mesh, where
example-robot-data uses four small boxes. Pairs are therefore drawn by pyroboplan's checker and then
rejected unless every arm joint lies inside OUR limits (pyroboplan still plans in its wider box).
Pairs our FCL scene calls in collision are listed and left out of both sides' statistics.

Fingers: ``--fingers locked`` (default) reduces pyroboplan's model to the 7 arm joints with both
fingers locked at 0.04 m, like our Panda (``load_robot("panda")``, 0.04 m per finger), so both
plan in the same 7-D space. ``--fingers free`` keeps pyroboplan's 9-joint model, as in its
example: starts and goals have both fingers at 0.04 m, but its planner also samples the fingers
(its path lengths then count the 7 arm joints only).

Timing: pyroboplan's time is the wall time of ``RRTPlanner.plan`` (its start/goal checks, the
search, no shortcutting: its example leaves ``do_shortcutting = False``; its stdout prints go to
stderr). Ours is ``search_time_s + simplify_time_s`` (search plus shortcutting) and, separately, the
whole ``solve_time_s`` (also goal handling, the final FCL validation and time parameterization).
One warm-up solve of ours (numba's cached code loading) and the first import of toppra are not
counted. Medians and p95 are over solved runs; "med s (fail=limit)" counts a failure as the time
limit. Speed-up = pyroboplan's median planning time / our median (planning, and total); "per-pair x"
is the median, over the pairs both solved, of pyroboplan's time / our planning time on that pair.

Checks printed under the table: the frame check (panda_link7 at every start, ours vs pyroboplan's
universe frame), and the scene check (our FCL scene against pyroboplan's checker on 500 uniform
configurations; the only disagreements seen were finger contacts, mesh vs boxes). The share of
states the sphere model flagged for FCL confirmation is printed too: pyroboplan's ground box ends
1 mm below panda_link0, and the sphere cover of link 0 reaches 2 cm below it, so the sphere filter
flags nearly every configuration here and FCL decides them.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

DEFAULT_PYROBOPLAN_PYTHON = os.environ.get("PYROBOPLAN_PYTHON", "")
FINGER_OPENING_M = 0.04
ARM_DOF = 7
OURS = "arm.rrt_connect"
SPEEDUP_TARGET = 20.0

# RRTPlannerOptions of pyroboplan's examples/rrt_panda.py (max_planning_time and rng_seed set per run).
EXAMPLE_RRT_OPTIONS = {
    "max_step_size": 0.05,
    "max_connection_dist": 0.5,
    "rrt_connect": False,
    "rrt_star": False,
    "max_rewire_dist": 3.0,
    "fast_return": True,
    "goal_biasing_probability": 0.15,
    "collision_distance_padding": 0.0,
}
PYROBOPLAN_PLANNERS = {"pyroboplan.rrt": False, "pyroboplan.birrt": True}  # name -> bidirectional_rrt


class PyroboplanUnavailable(RuntimeError):
    """The pyroboplan interpreter is missing, cannot import pyroboplan, or its side failed."""


class SceneDocumentError(ValueError):
    """The pyroboplan side's JSON names an obstacle type or shape this script cannot rebuild."""


# =============================================================================================
# Role "pyroboplan": runs in pyroboplan's own interpreter (no motionkit import here).
# =============================================================================================


def _coal_shape(geometry) -> tuple[str, dict]:
    """(type, dimensions in m) of a coal primitive, in python-fcl's conventions (full sizes)."""
    kind = type(geometry).__name__
    if kind == "Box":
        return "box", {"size": [float(2.0 * h) for h in geometry.halfSide]}
    if kind == "Sphere":
        return "sphere", {"radius": float(geometry.radius)}
    if kind == "Cylinder":
        return "cylinder", {"radius": float(geometry.radius), "length": float(2.0 * geometry.halfLength)}
    if kind == "Capsule":
        return "capsule", {"radius": float(geometry.radius), "length": float(2.0 * geometry.halfLength)}
    raise SceneDocumentError(f"pyroboplan obstacle of unsupported coal type {kind}")


def build_pyroboplan_scene(fingers: str):
    """pyroboplan's example Panda scene: (model, collision_model) with self and obstacle pairs active.

    ``fingers``: "locked" (7 joints, fingers at ``FINGER_OPENING_M``) or "free" (its 9-joint model).
    """
    import pinocchio
    from pyroboplan.models.panda import add_object_collisions, add_self_collisions, load_models

    model, collision_model, visual_model = load_models()
    if fingers == "locked":
        q_ref = pinocchio.neutral(model)
        q_ref[ARM_DOF:] = FINGER_OPENING_M
        finger_joints = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
        model, (collision_model, visual_model) = pinocchio.buildReducedModel(
            model, [collision_model, visual_model], finger_joints, q_ref)
    elif fingers != "free":
        raise ValueError(f"fingers must be 'locked' or 'free', got {fingers!r}")
    add_self_collisions(model, collision_model)
    add_object_collisions(model, collision_model, visual_model)
    return model, collision_model


def _obstacles_of(collision_model) -> list[dict]:
    """The obstacles (geometries on the universe joint that are not robot links), universe frame."""
    out = []
    for g in collision_model.geometryObjects:
        if g.parentJoint != 0 or g.name.startswith("panda"):
            continue
        kind, dims = _coal_shape(g.geometry)
        out.append({"name": g.name, "type": kind, **dims, "pose": g.placement.homogeneous.tolist()})
    return out


def draw_pairs(model, collision_model, n: int, seed: int, lower: np.ndarray, upper: np.ndarray):
    """``n`` (start, goal) pairs drawn with pyroboplan's sampler, kept when the arm joints lie in [lower, upper].

    Returns (pairs as a list of (q_start, q_goal) arrays of model.nq, number of rejected draws).
    Fingers of a 9-joint model are set to ``FINGER_OPENING_M`` and the state re-checked.
    """
    from pyroboplan.core.utils import check_collisions_at_state, get_random_collision_free_state

    np.random.seed(seed)  # pyroboplan samples with numpy's global generator
    rejected = 0

    def draw() -> np.ndarray:
        nonlocal rejected
        while True:
            q = get_random_collision_free_state(model, collision_model)
            if q is not None:
                q = np.array(q, dtype=float)
                q[ARM_DOF:] = FINGER_OPENING_M
                arm = q[:ARM_DOF]
                if np.all(arm >= lower) and np.all(arm <= upper) and not check_collisions_at_state(
                        model, collision_model, q):
                    return q
            rejected += 1

    pairs = [(draw(), draw()) for _ in range(n)]
    return pairs, rejected


def _length(path: np.ndarray) -> float:
    """L2 joint-space length (rad) over the arm joints of a (K, nq) path."""
    return float(np.sum(np.linalg.norm(np.diff(path[:, :ARM_DOF], axis=0), axis=1))) if len(path) > 1 else 0.0


def pyroboplan_side(n: int, seed: int, time_limit: float, fingers: str, lower, upper,
                    verdict_samples: int = 500, repeats: int = 1) -> dict:
    """Everything the motionkit side needs, as one JSON-ready dict (see the module docstring).

    Each run is repeated ``repeats`` times with the same seed; its time is the median (s) and it
    counts as solved when most repeats solved it (the lengths are those of the last repeat).
    """
    import importlib.metadata

    import pinocchio
    from pyroboplan.core.utils import check_collisions_at_state
    from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

    model, collision_model = build_pyroboplan_scene(fingers)
    data = model.createData()
    pairs, rejected = draw_pairs(model, collision_model, n, seed, np.asarray(lower), np.asarray(upper))
    link7 = model.getJointId("panda_joint7")
    starts_link7 = []
    for q_start, _ in pairs:
        pinocchio.forwardKinematics(model, data, q_start)
        starts_link7.append(data.oMi[link7].homogeneous.tolist())
    # Collision verdicts of its checker on uniform samples of both limit boxes' intersection, for the scene check.
    sampler = np.random.default_rng(seed + 10_000)
    lo = np.maximum(lower, model.lowerPositionLimit[:ARM_DOF])
    hi = np.minimum(upper, model.upperPositionLimit[:ARM_DOF])
    samples = sampler.uniform(lo, hi, size=(verdict_samples, ARM_DOF))
    verdicts = []
    for q in samples:
        full = np.full(model.nq, FINGER_OPENING_M)
        full[:ARM_DOF] = q
        verdicts.append(bool(check_collisions_at_state(model, collision_model, full)))
    runs = []
    for i, (q_start, q_goal) in enumerate(pairs):
        for name, bidirectional in PYROBOPLAN_PLANNERS.items():
            options = RRTPlannerOptions(**EXAMPLE_RRT_OPTIONS, bidirectional_rrt=bidirectional,
                                        max_planning_time=float(time_limit), rng_seed=seed + i)
            times, successes = [], []
            for _ in range(repeats):  # the same seed each time: the same tree, only the timing noise differs
                planner = RRTPlanner(model, collision_model, options=options)
                with contextlib.redirect_stdout(sys.stderr):  # its status prints would corrupt our JSON
                    t0 = time.perf_counter()
                    path = planner.plan(q_start, q_goal)
                    times.append(time.perf_counter() - t0)
                successes.append(bool(path))
            solved = bool(path) and 2 * sum(successes) > len(successes)
            runs.append({"pair": i, "planner": name, "success": solved, "time_s": float(np.median(times)),
                         "length_rad": _length(np.asarray(path)) if solved else None,
                         "waypoints": len(path) if solved else 0})
    return {
        "pyroboplan_version": importlib.metadata.version("pyroboplan"),
        "pinocchio_version": pinocchio.__version__,
        "fingers": fingers,
        "finger_note": (f"fingers locked at {FINGER_OPENING_M} m (7-joint reduced model)" if fingers == "locked"
                        else f"9-joint model: start/goal fingers at {FINGER_OPENING_M} m, sampled while planning"),
        "nq": int(model.nq),
        "lower": model.lowerPositionLimit[:ARM_DOF].tolist(),
        "upper": model.upperPositionLimit[:ARM_DOF].tolist(),
        "collision_pairs": len(collision_model.collisionPairs),
        "options": {**EXAMPLE_RRT_OPTIONS, "max_planning_time": float(time_limit), "rng_seed": f"{seed} + pair"},
        "frame": "pinocchio universe = panda_link0 (URDF root)",
        "obstacles": _obstacles_of(collision_model),
        "pairs": [{"start": s[:ARM_DOF].tolist(), "goal": g[:ARM_DOF].tolist()} for s, g in pairs],
        "rejected_draws": rejected,
        "start_link7_pose": starts_link7,
        "verdict_samples": samples.tolist(),
        "verdicts": verdicts,
        "runs": runs,
    }


# =============================================================================================
# Default role: motionkit's interpreter.
# =============================================================================================


def call_pyroboplan(pyroboplan_python: str, pairs: int, seed: int, time_limit: float, fingers: str,
                    lower, upper, repeats: int = 1) -> dict:
    """Run the pyroboplan role in ``pyroboplan_python`` and parse its JSON; raises PyroboplanUnavailable."""
    if not pyroboplan_python:
        raise PyroboplanUnavailable("no pyroboplan interpreter given (--pyroboplan-python or $PYROBOPLAN_PYTHON)")
    exe = Path(pyroboplan_python)
    if not exe.is_file() or not os.access(exe, os.X_OK):
        raise PyroboplanUnavailable(f"no interpreter at {pyroboplan_python}")
    probe = subprocess.run([str(exe), "-c", "import pyroboplan"], capture_output=True, text=True, timeout=120)
    if probe.returncode != 0:
        raise PyroboplanUnavailable(f"{pyroboplan_python} cannot import pyroboplan: "
                                    f"{(probe.stderr.strip().splitlines() or ['no error text'])[-1]}")
    cmd = [str(exe), str(Path(__file__).resolve()), "--role", "pyroboplan", "--pairs", str(pairs),
           "--seed", str(seed), "--time-limit", str(time_limit), "--fingers", fingers, "--repeats", str(repeats),
           "--lower=" + ",".join(map(repr, map(float, lower))), "--upper=" + ",".join(map(repr, map(float, upper)))]
    budget = 120.0 + 2.5 * pairs * len(PYROBOPLAN_PLANNERS) * time_limit * repeats
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=budget)
    if proc.returncode != 0:
        tail = "\n".join(proc.stderr.strip().splitlines()[-8:])
        raise PyroboplanUnavailable(f"pyroboplan side exited with {proc.returncode}:\n{tail}")
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError as exc:
        raise PyroboplanUnavailable(
            f"pyroboplan side printed no JSON document ({exc}): {proc.stdout[:200]!r}") from None


def motionkit_obstacles(doc: dict) -> list:
    """The JSON obstacles as motionkit ``Obstacle``s (poses in the Panda base frame = pyroboplan's universe)."""
    from motionkit.planners.scene import Obstacle
    from motionkit.robots.geometry import Box, Capsule, Cylinder, Sphere

    out = []
    for o in doc["obstacles"]:
        kind = o["type"]
        if kind == "box":
            shape = Box(tuple(o["size"]))
        elif kind == "sphere":
            shape = Sphere(o["radius"])
        elif kind == "cylinder":
            shape = Cylinder(o["radius"], o["length"])
        elif kind == "capsule":
            shape = Capsule(o["radius"], o["length"])
        else:
            raise SceneDocumentError(f"obstacle {o.get('name')!r}: unknown type {kind!r}")
        out.append(Obstacle(o["name"], shape, np.asarray(o["pose"], dtype=float)))
    return out


def check_pairs(doc: dict, robot, scene) -> tuple[list[int], list[str], float]:
    """Indices of the pairs our model accepts, a note per rejected pair, and the frame-check error.

    The frame check compares pyroboplan's panda_link7 pose at every start with ours (link 7 of
    ``robot.link_poses``, in our base frame): the max abs entry difference of the 4x4 matrices.
    """
    keep, notes = [], []
    frame_err = 0.0
    for i, (pair, T_theirs) in enumerate(zip(doc["pairs"], doc["start_link7_pose"], strict=True)):
        q_start, q_goal = np.asarray(pair["start"]), np.asarray(pair["goal"])
        T_ours = robot.link_poses(q_start)[robot.link_names.index("panda_link7")]
        frame_err = max(frame_err, float(np.max(np.abs(T_ours - np.asarray(T_theirs)))))
        problems = []
        for label, q in (("start", q_start), ("goal", q_goal)):
            if not robot.limits.within(q[None])[0]:
                problems.append(f"{label} outside our limits")
            contacts = scene.contacts(q)
            if contacts:
                problems.append(f"{label} in collision for our model: {contacts[:3]}")
        if problems:
            notes.append(f"pair {i} dropped: " + "; ".join(problems))
        else:
            keep.append(i)
    return keep, notes, frame_err


def compare_verdicts(doc: dict, scene) -> tuple[float, int, int]:
    """Agreement (%) of our FCL scene with pyroboplan's checker on its sampled configurations.

    Returns (agreement %, count colliding for pyroboplan only, count colliding for us only).
    """
    Q = np.asarray(doc["verdict_samples"], dtype=float).reshape(-1, ARM_DOF)
    theirs = np.asarray(doc["verdicts"], dtype=bool)
    ours = scene.in_collision_batch(Q) if len(Q) else np.zeros(0, bool)
    agree = 100.0 * float(np.mean(ours == theirs)) if len(Q) else float("nan")
    return agree, int(np.sum(theirs & ~ours)), int(np.sum(ours & ~theirs))


def run_ours(robot, scene, doc: dict, keep: list[int], seed: int, time_limit: float, repeats: int = 1) -> list[dict]:
    """Plan every kept pair with arm.rrt_connect (options {}, seed = seed + pair); one dict per run.

    Like pyroboplan's side: ``repeats`` solves with the same seed, median times, majority success.
    """
    import motionkit.planners.arm  # noqa: F401  (registers the arm planners)
    from motionkit.planners.arm import ArmPlanProblem, JointGoal
    from motionkit.planners.registry import get_planner

    spec = get_planner(OURS)

    def problem(i: int) -> ArmPlanProblem:
        pair = doc["pairs"][i]
        return ArmPlanProblem(robot, scene, np.asarray(pair["start"]), JointGoal(np.asarray(pair["goal"])[None]),
                              name=f"pyroboplan_pair{i:02d}")

    # Warm-up, not counted: numba's cached code, and toppra (its time parameterization), whose first
    # import pulls in matplotlib.pyplot (about 1 s here) inside whichever run needs it first.
    importlib.import_module("toppra")
    if keep:
        spec.solve(problem(keep[0]), {}, seed=seed, time_limit=time_limit)
    runs = []
    for i in keep:
        results = [spec.solve(problem(i), {}, seed=seed + i, time_limit=time_limit) for _ in range(repeats)]
        result = results[-1]
        st = result.stats
        plan = [r.stats.get("search_time_s", 0.0) + r.stats.get("simplify_time_s", 0.0) for r in results]
        runs.append({"pair": i, "planner": OURS,
                     "success": bool(result.solved) and 2 * sum(r.solved for r in results) > len(results),
                     "time_s": float(np.median(plan)),
                     "total_s": float(np.median([r.solve_time_s for r in results])),
                     "length_rad": result.figures.path_length if result.solved else None,
                     "raw_length_rad": st.get("raw_path_length_rad") if result.solved else None,
                     "fcl_valid": bool(result.validation.valid) if result.solved else None,
                     "status": result.status.value, "checker_states": int(st.get("checker_states", 0)),
                     "confirmed_states": int(st.get("checker_confirmed_states", 0))})
    return runs


def _pct(values, q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def summarize(runs: list[dict], planner: str, time_limit: float) -> dict:
    """One row: success %, median/p95 planning time (s, solved runs), median with failures at the limit, lengths."""
    mine = [r for r in runs if r["planner"] == planner]
    solved = [r for r in mine if r["success"]]
    times = [r["time_s"] for r in solved]
    row = {
        "planner": planner, "runs": len(mine), "solved": len(solved),
        "success_pct": 100.0 * len(solved) / max(1, len(mine)),
        "plan_med_s": _pct(times, 50), "plan_p95_s": _pct(times, 95),
        "plan_med_fail_at_limit_s": _pct([r["time_s"] if r["success"] else time_limit for r in mine], 50),
        "len_med_rad": _pct([r["length_rad"] for r in solved], 50),
    }
    if planner == OURS:
        row["total_med_s"] = _pct([r["total_s"] for r in solved], 50)
        row["total_p95_s"] = _pct([r["total_s"] for r in solved], 95)
        row["raw_len_med_rad"] = _pct([r["raw_length_rad"] for r in solved], 50)
        row["fcl_valid_pct"] = 100.0 * sum(bool(r["fcl_valid"]) for r in solved) / max(1, len(solved))
    return row


def run_comparison(pyroboplan_python: str = DEFAULT_PYROBOPLAN_PYTHON, pairs: int = 20, seed: int = 0,
                   time_limit: float = 5.0, fingers: str = "locked", repeats: int = 1) -> list[dict]:
    """Both sides on the same pairs of pyroboplan's Panda example scene; one summary dict per planner.

    Returns [] (after printing "pyroboplan not available: <reason>") when the pyroboplan
    interpreter is missing or fails. Every row carries ``notes`` (scene, frame check, dropped
    pairs) and the pyroboplan rows carry ``speedup_plan`` / ``speedup_total``: their median planning
    time over our median planning (search + shortcut) / total solve time.
    """
    from motionkit.planners.scene import Scene
    from motionkit.robots.catalog import load_robot

    if pairs < 1 or time_limit <= 0 or repeats < 1:
        raise ValueError(f"need pairs >= 1, time_limit > 0 and repeats >= 1, got pairs={pairs}, "
                         f"time_limit={time_limit}, repeats={repeats}")
    robot = load_robot("panda", finger_opening=FINGER_OPENING_M)
    try:
        doc = call_pyroboplan(pyroboplan_python, pairs, seed, time_limit, fingers,
                              robot.limits.lower, robot.limits.upper, repeats)
    except (PyroboplanUnavailable, subprocess.TimeoutExpired, OSError) as exc:
        print(f"pyroboplan not available: {exc}")
        return []
    scene = Scene(motionkit_obstacles(doc), robot)
    keep, dropped, frame_err = check_pairs(doc, robot, scene)
    agree, theirs_only, ours_only = compare_verdicts(doc, scene)
    ours = run_ours(robot, scene, doc, keep, seed, time_limit, repeats)
    kept = set(keep)
    theirs = [r for r in doc["runs"] if r["pair"] in kept]
    obstacles = ", ".join(
        f"{o['name']} {o['type']} {o.get('size', o.get('radius'))} "
        f"at {np.round(np.asarray(o['pose'])[:3, 3], 3).tolist()}" for o in doc["obstacles"])
    notes = [
        f"pyroboplan {doc['pyroboplan_version']} (pinocchio {doc['pinocchio_version']}), {doc['finger_note']}; "
        f"ours: load_robot('panda'), fingers {FINGER_OPENING_M} m",
        f"scene ({doc['frame']}): {obstacles}",
        f"frame check: max |panda_link7 pose ours - pyroboplan| over {len(doc['pairs'])} starts = {frame_err:.2e}",
        f"scene check on {len(doc['verdicts'])} uniform configurations: collision verdicts agree on {agree:.1f} %; "
        f"{theirs_only} colliding for pyroboplan only, {ours_only} for our FCL scene only",
        f"pairs: {len(doc['pairs'])} drawn by pyroboplan (seed {seed}), {doc['rejected_draws']} draws rejected "
        f"outside our limits or colliding, {len(keep)} kept after our FCL re-check",
        f"pyroboplan options: {doc['options']}; time limit {time_limit:g} s; paths not shortcut (as in its example)"
        f"; {repeats} solve(s) per run, median time",
        *dropped,
    ]
    states = sum(r["checker_states"] for r in ours)
    if states:
        share = 100.0 * sum(r["confirmed_states"] for r in ours) / states
        notes.append(f"ours: {share:.0f} % of the {states} states our search/shortcut checked were flagged by "
                     "the sphere model and confirmed by FCL")
    rows = [summarize(ours, OURS, time_limit)]
    our_time = {r["pair"]: r["time_s"] for r in ours if r["success"]}
    for name in PYROBOPLAN_PLANNERS:
        row = summarize(theirs, name, time_limit)
        row["speedup_plan"] = row["plan_med_s"] / rows[0]["plan_med_s"]
        row["speedup_total"] = row["plan_med_s"] / rows[0]["total_med_s"]
        ratios = [r["time_s"] / our_time[r["pair"]] for r in theirs
                  if r["planner"] == name and r["success"] and r["pair"] in our_time]
        row["speedup_per_pair_med"] = _pct(ratios, 50)
        rows.append(row)
    for row in rows:
        row["notes"] = notes
        row["time_limit_s"] = time_limit
    return rows


def print_table(rows: list[dict]) -> None:
    """The side-by-side table of ``run_comparison``'s rows (prints nothing for [])."""
    from rich.console import Console
    from rich.table import Table

    if not rows:
        return
    console = Console(width=190)
    limit = rows[0]["time_limit_s"]
    table = Table(title=f"pyroboplan's Panda example scene, {rows[0]['runs']} pairs, {limit:g} s limit")
    columns = ("planner", "success %", "plan med s", "plan p95 s", "med s (fail=limit)", "total med s",
               "len med rad", "raw len med rad", "FCL-valid %", "ours x faster (plan)", "ours x faster (total)",
               "per-pair x (med)")
    for col in columns:
        table.add_column(col, justify="left" if col == "planner" else "right")

    def f(row, key, fmt):
        v = row.get(key)
        return "-" if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, fmt)

    for row in rows:
        table.add_row(row["planner"], f"{row['success_pct']:.0f} ({row['solved']}/{row['runs']})",
                      f(row, "plan_med_s", ".4f"), f(row, "plan_p95_s", ".4f"),
                      f(row, "plan_med_fail_at_limit_s", ".4f"),
                      f(row, "total_med_s", ".4f"), f(row, "len_med_rad", ".2f"),
                      f(row, "raw_len_med_rad", ".2f") if row["planner"] == OURS else f(row, "len_med_rad", ".2f"),
                      f(row, "fcl_valid_pct", ".0f"), f(row, "speedup_plan", ".1f"), f(row, "speedup_total", ".1f"),
                      f(row, "speedup_per_pair_med", ".1f"))
    console.print(table)
    for note in rows[0]["notes"]:
        console.print(f"  {note}", soft_wrap=True)
    speedups = [r["speedup_plan"] for r in rows if "speedup_plan" in r]
    worst = min(speedups) if speedups and not np.any(np.isnan(speedups)) else float("nan")
    verdict = "met" if worst >= SPEEDUP_TARGET else "MISSED"
    console.print(f"  target: ours >= {SPEEDUP_TARGET:g}x faster than pyroboplan (median planning time): "
                  f"worst {worst:.1f}x -> {verdict}")


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--role", choices=("compare", "pyroboplan"), default="compare",
                    help="compare (motionkit's python, default) or pyroboplan (pyroboplan's python, prints JSON)")
    ap.add_argument("--pyroboplan-python", default=DEFAULT_PYROBOPLAN_PYTHON)
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=5.0, help="s per run (pyroboplan's max_planning_time)")
    ap.add_argument("--fingers", choices=("locked", "free"), default="locked")
    ap.add_argument("--repeats", type=int, default=1, help="solves per run (same seed), median time kept")
    ap.add_argument("--lower", type=_floats, help="pyroboplan role: arm joint lower limits pairs must respect (rad)")
    ap.add_argument("--upper", type=_floats, help="pyroboplan role: arm joint upper limits (rad)")
    args = ap.parse_args(argv)
    if args.role == "pyroboplan":
        lower = args.lower if args.lower is not None else [-np.inf] * ARM_DOF
        upper = args.upper if args.upper is not None else [np.inf] * ARM_DOF
        doc = pyroboplan_side(args.pairs, args.seed, args.time_limit, args.fingers, np.asarray(lower),
                              np.asarray(upper), repeats=args.repeats)
        sys.stdout.write(json.dumps(doc) + "\n")
        return 0
    t0 = time.perf_counter()
    rows = run_comparison(args.pyroboplan_python, args.pairs, args.seed, args.time_limit, args.fingers, args.repeats)
    print_table(rows)
    print(f"wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
