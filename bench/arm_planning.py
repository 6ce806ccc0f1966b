"""Arm planners on the MotionBenchMaker dev splits (../shared/mbm), one table per family.

    python bench/arm_planning.py            # catalog Panda, 2 problems per family, ~1-2 min
    python bench/arm_planning.py --full     # all 280 problems, 5 s limit each
    ... --robot fetch                       # an MBM robot (panda, ur5, fetch, baxter) from ../shared/robots
    ... --planners arm.rrt_connect,arm.ompl.bit_star --per-family 5 --checker spheres
    ... --per-family 10                                    # 70 problems, the sample in the issue note
    ... --options '{"checker": {"sphere_cover": "standard"}}'   # any option of our planners, as JSON
    ... --plot solved.png                                  # share solved over planning time, per family

Columns: success % (solved / problems), median and p95 of the planning time (search +
shortcutting, s) and of the whole run (planning + final FCL validation), median path length
(rad, L2 in joint space), median validation time, and the share of solved paths that pass FCL
validation (discrete + continuous) when re-checked here (must be 100 %). Every problem is built by
the problem-file loader, as ``motionkit solve`` builds it: the request's planning group is planned,
its start state holds every other joint (the catalog Panda's fingers at 0.065 m in MBM), and goals
are read as MoveIt reads them (a goal value beyond a joint bound is the bound; notes listed under
the table). Problems our model calls infeasible (start or goal in collision or outside the URDF
limits) are counted and named.
The naive baseline is OMPL RRTConnect with a per-state FCL Python callback (``arm.ompl.rrt_connect_naive``).
pyroboplan (not a dependency) runs in its own venv, given by ``--pyroboplan-python`` or
$PYROBOPLAN_PYTHON, on its own example scene (bench/pyroboplan_scene.py), in the same run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DEFAULT_PLANNERS = ("arm.rrt_connect", "arm.ompl.rrt_connect", "arm.ompl.rrt_connect_naive")
ROBOTS = ("catalog-panda", "panda", "ur5", "fetch", "baxter")


def robot_spec(robot: str) -> str | dict:
    """The problem file's ``robot:`` entry: the catalog Panda (example-robot-data) or an MBM robot's
    URDF + SRDF from ../shared/robots."""
    if robot == "catalog-panda":
        return "panda"
    folder = SHARED / "robots" / robot
    return {"urdf": str(folder / f"{robot}.urdf"), "srdf": str(folder / f"{robot}.srdf")}


def load_problems(robot: str, per_family: int | None, extract_to: Path, time_limit: float):
    """Every MBM problem of ``robot`` (``per_family`` of each family, or all) as (family, ArmPlanProblem),
    each built by the problem-file loader from a problem file naming the scene and request, exactly
    as ``motionkit solve`` builds it (MoveIt semantics: the group planned, the other joints at the
    request's start values, goals beyond a bound read as the bound)."""
    import yaml
    from motionkit.problems.loader import load_problem_text
    from motionkit.problems.moveit import mbm_problems, moveit_problem_data

    name = "panda" if robot == "catalog-panda" else robot
    archive = SHARED / "mbm" / f"mbm_{name}_dev.tar.bz2"
    out = []
    for family, i, scene_file, request_file in mbm_problems(archive, extract_to=extract_to, robot=name):
        if per_family is not None and i > per_family:
            continue
        data = moveit_problem_data(scene_file, request_file, robot=robot_spec(robot), time_limit=time_limit,
                                   name=f"{family}{i:04d}")
        loaded = load_problem_text(yaml.safe_dump(data, sort_keys=False), base_dir=scene_file.parent,
                                   file=str(request_file))
        out.append((family, loaded.problem))
    return out


def run(problems, planners, time_limit: float, seed: int, options: dict, revalidate: bool):
    from motionkit.planners.registry import get_planner
    from motionkit.planners.validate import validate_path
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    rows = []
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  transient=True) as progress:
        task = progress.add_task("planning", total=len(problems) * len(planners))
        for family, problem in problems:
            for pid in planners:
                progress.update(task, description=f"{pid} {problem.name}")
                result = get_planner(pid).solve(problem, dict(options), seed=seed, time_limit=time_limit)
                st = result.stats
                row = {
                    "family": family, "planner": pid, "problem": problem.name, "status": result.status.value,
                    "total_s": result.solve_time_s,
                    "planning_s": st.get("search_time_s", 0.0) + st.get("simplify_time_s", 0.0),
                    "validation_s": st.get("validation_time_s", 0.0),
                    "length": result.figures.path_length if result.figures.path_length is not None else np.nan,
                    "message": result.message,
                    "fcl_ok": None,
                }
                if result.solved:
                    row["fcl_ok"] = bool(validate_path(problem.scene, result.solution["path"]).valid) \
                        if revalidate else bool(result.validation.valid)
                rows.append(row)
                progress.advance(task)
    return rows


def _pct(values, q):
    return float(np.percentile(values, q)) if len(values) else float("nan")


def print_tables(rows, planners, time_limit: float) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=160)
    families = sorted({r["family"] for r in rows})
    for group in families + ["overall"]:
        sel = [r for r in rows if group == "overall" or r["family"] == group]
        table = Table(title=f"{group} ({len({r['problem'] for r in sel})} problems, {time_limit:g} s limit)")
        for col in ("planner", "success %", "infeasible", "plan med s", "plan p95 s", "total med s",
                    "total p95 s", "len med rad", "valid. med s", "FCL-valid %"):
            table.add_column(col, justify="right" if col != "planner" else "left")
        for pid in planners:
            mine = [r for r in sel if r["planner"] == pid]
            solved = [r for r in mine if r["status"] == "solved"]
            infeasible = sum(r["status"] == "infeasible" for r in mine)
            plan = [r["planning_s"] for r in solved]
            total = [r["total_s"] for r in solved]
            ok = [r["fcl_ok"] for r in solved]
            table.add_row(
                pid, f"{100.0 * len(solved) / max(1, len(mine)):.1f}", str(infeasible),
                f"{_pct(plan, 50):.3f}", f"{_pct(plan, 95):.3f}", f"{_pct(total, 50):.3f}", f"{_pct(total, 95):.3f}",
                f"{_pct([r['length'] for r in solved], 50):.2f}",
                f"{_pct([r['validation_s'] for r in solved], 50):.3f}",
                f"{100.0 * sum(ok) / len(ok):.1f}" if ok else "-",
            )
        console.print(table)
    infeasible = sorted({(r["problem"], r["message"][:110]) for r in rows if r["status"] == "infeasible"})
    if infeasible:
        console.print(f"[bold]{len(infeasible)} problems infeasible (start or goal in collision):[/bold]")
        for name, msg in infeasible:
            console.print(f"  {name}: {msg}")
    failed = [r for r in rows if r["status"] not in ("solved", "infeasible")]
    for r in failed:
        console.print(f"  {r['planner']} {r['problem']}: {r['status']}: {r['message'][:140]}")


def plot_solved_over_time(rows, planners, time_limit: float, path: Path) -> Path:
    """Share of problems solved within t (planning time, log axis), one curve per planner and a
    panel per family, saved to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = sorted({r["family"] for r in rows}) + ["overall"]
    cols = 4
    fig, axes = plt.subplots(-(-len(families) // cols), cols, figsize=(4 * cols, 3.2 * -(-len(families) // cols)),
                             squeeze=False, sharex=True, sharey=True)
    t = np.logspace(-4, np.log10(time_limit), 200)
    for ax, group in zip(axes.flat, families, strict=False):
        for pid in planners:
            mine = [r for r in rows if r["planner"] == pid and (group == "overall" or r["family"] == group)]
            done = np.sort([r["planning_s"] for r in mine if r["status"] == "solved"])
            if mine:
                ax.step(t, 100.0 * np.searchsorted(done, t, side="right") / len(mine), where="post", label=pid)
        ax.set_xscale("log")
        ax.set_title(f"{group} ({len({r['problem'] for r in rows if group == 'overall' or r['family'] == group})})")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes.flat[len(families):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("planning time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("solved (%)")
    axes.flat[0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", choices=ROBOTS, default="catalog-panda",
                    help="catalog-panda (example-robot-data, fingers from the request) or an MBM robot from "
                         "../shared/robots (default: catalog-panda)")
    ap.add_argument("--full", action="store_true", help="all problems (default: --per-family of each family)")
    ap.add_argument("--per-family", type=int, default=2)
    ap.add_argument("--planners", default=",".join(DEFAULT_PLANNERS))
    ap.add_argument("--time-limit", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--checker", choices=("fcl", "spheres", "spheres_fcl"), default=None,
                    help="search checker for our planners (default: the planners' own default)")
    ap.add_argument("--revalidate", action="store_true", help="re-run the FCL validator on every solved path")
    ap.add_argument("--pyroboplan-python", default=os.environ.get("PYROBOPLAN_PYTHON", ""),
                    help="interpreter of a venv with pyroboplan (its example-scene comparison runs when given)")
    ap.add_argument("--edge-resolution", type=float, default=None,
                    help="edge_resolution_m of our planners (m; default: the planners' own)")
    ap.add_argument("--plot", default="", help="save the share solved over planning time to this PNG")
    ap.add_argument("--options", default="",
                    help="more options of our planners, as JSON ('{\"search\": {\"range\": 1.0}}')")
    args = ap.parse_args(argv)
    if not (SHARED / "mbm").is_dir():
        print(f"MBM data not found: {SHARED / 'mbm'}", file=sys.stderr)
        return 2
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    checker = {"kind": args.checker} if args.checker else {}
    if args.edge_resolution is not None:
        checker["edge_resolution_m"] = args.edge_resolution
    options = {"checker": checker} if checker else {}
    if args.options:
        import json

        more = json.loads(args.options)
        # A section given both ways is merged (the JSON's keys win).
        options.update({k: {**options.get(k, {}), **v} if isinstance(v, dict) else v for k, v in more.items()})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        problems = load_problems(args.robot, None if args.full else args.per_family, Path(tmp), args.time_limit)
        print(f"{len(problems)} {args.robot} problems loaded in {time.perf_counter() - t0:.1f} s")
        rows = []
        for pid in planners:
            # Options apply to our planners only; the naive baseline keeps its own checker.
            opts = {} if pid.endswith("_naive") else options
            rows += run(problems, [pid], args.time_limit, args.seed, opts, args.revalidate)
        print_tables(rows, planners, args.time_limit)
        if args.plot:
            print(f"plot: {plot_solved_over_time(rows, planners, args.time_limit, Path(args.plot))}")
        for _, problem in problems:
            for note in (problem.metadata.get("moveit_goal_adjustments", [])
                         + problem.metadata.get("moveit_start_adjustments", [])):
                print(f"  {problem.name}: {note}")
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import pyroboplan_scene

        if args.robot == "catalog-panda":
            pyroboplan_scene.print_table(pyroboplan_scene.run_comparison(args.pyroboplan_python, 20, args.seed, 5.0))
        print(f"wall time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
