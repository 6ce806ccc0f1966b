"""The ``motionkit`` command line: solve, list, show (and compare / regress, dispatched).

Exit status: 0 every run solved; 1 some run not solved; 2 bad input (a one-line
``motionkit: error: ...`` on stderr, never a traceback; ``--debug`` re-raises instead).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from importlib import import_module
from pathlib import Path

from .errors import ProblemError

EXIT_SOLVED, EXIT_NOT_SOLVED, EXIT_BAD_INPUT = 0, 1, 2
_DISPATCH = {"compare": "motionkit.problems.compare", "regress": "motionkit.problems.regress",
             "import-moveit": "motionkit.problems.moveit_import"}


class BadInput(Exception):
    """Bad command-line input; its message is printed as one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's usage + message is several lines; keep one
        raise BadInput(message)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("motionkit")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "unknown (not installed)"


class _VersionAction(argparse.Action):
    """``--version``: the installed version, read (``importlib.metadata``, ~15 ms) only when asked."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="show the program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"motionkit {_version()}")  # on stdout, as argparse's own version action
        parser.exit()


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="motionkit",
        description="Optimization-based motion planning toolkit.",
        epilog="FILE is a path, or a library name as printed by 'motionkit list problems'. "
        "exit status: 0 every run solved, 1 some run not solved, 2 bad input (one line on stderr)",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    solve = sub.add_parser("solve", help="solve a problem file with its planners")
    solve.add_argument("file", help="problem file, or a library name (motionkit list problems)")
    solve.add_argument("--planner", help="run only this planner id (default: every planner in the file)")
    solve.add_argument("--seed", type=int, help="override the file's seed")
    solve.add_argument("--time-limit", type=float, help="override the file's time limit (s)")
    solve.add_argument("--out", type=Path, help="write the results as a JSON list of Result objects")
    solve.add_argument(
        "--joint-trajectory",
        type=Path,
        metavar="YAML",
        help="write each timed trajectory as a ROS 2 trajectory_msgs/JointTrajectory YAML "
        "(several runs: the planner id is inserted before the suffix)",
    )
    solve.add_argument("--plot", type=Path, metavar="PNG", help="draw the runs' solutions into this PNG")
    solve.add_argument("--view", type=Path, metavar="HTML",
                       help="also write a self-contained 3-D replay of the solutions (offline HTML page)")

    lst = sub.add_parser("list", help="list robots, planners, the built-in problems or suites")
    lst.add_argument("what", choices=("robots", "planners", "problems", "suites"))

    show = sub.add_parser("show", help="one-screen summary of a problem file")
    show.add_argument("file", help="problem file, or a library name (motionkit list problems)")
    show.add_argument("--plot", type=Path, help="also draw the robot and the scene into this PNG")
    show.add_argument("--view", type=Path, metavar="HTML",
                      help="also write a self-contained 3-D view of the scene, start and goal (offline HTML page)")

    library = sub.add_parser("library", help="editable copies of the built-in problems")
    lib_sub = library.add_subparsers(dest="library_command", metavar="copy", required=True, parser_class=_Parser)
    copy = lib_sub.add_parser("copy", help="copy library problems (and the MoveIt files they use) into DIR")
    copy.add_argument("dest", type=Path, metavar="DIR")
    copy.add_argument("patterns", nargs="*", metavar="NAME", help="library names or globs (default: all)")
    copy.add_argument("--force", action="store_true", help="overwrite files that exist in DIR")

    warm = sub.add_parser("warmup", help="compile the numba kernels into their on-disk cache (once per install)")
    warm.add_argument("--groups", nargs="+", metavar="GROUP", help="only these kernel groups (default: all)")

    sub.add_parser("compare", help="compare planners on a suite (motionkit compare --help)", add_help=False)
    sub.add_parser(
        "regress", help="check results against baselines (motionkit regress --help)", add_help=False
    )
    sub.add_parser("import-moveit", add_help=False,
                   help="problem files + a suite from a folder or archive of MoveIt scene/request pairs")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``motionkit`` console script; returns the exit status.

    Called without ``argv`` (the console script, ``sys.exit(main())``), a command in ``_FAST_EXIT``
    ends the process as soon as its output is flushed and the atexit handlers have run
    (``_exit_now``): tearing down the interpreter's modules (numba's and LLVM's, scipy's,
    pinocchio's) costs ~0.2 s that no output depends on. Called with ``argv`` it only returns."""
    code = _run(argv)
    if argv is None:
        _exit_now(code)
    return code


# Commands whose process may end without interpreter teardown (every file they write is closed
# before they return). compare / regress / import-moveit run worker pools and are left alone.
_FAST_EXIT = frozenset({"solve", "list", "show", "library", "warmup"})


def _exit_now(code: int) -> None:
    """``os._exit(code)`` after flushing stdout/stderr and running the atexit handlers, when the
    command is in ``_FAST_EXIT`` and no non-daemon thread is still running (the interpreter would
    wait for it); otherwise return, and the interpreter exits as usual."""
    import atexit
    import threading

    command = next((a for a in sys.argv[1:] if a != "--debug"), None)
    if command not in _FAST_EXIT or any(t is not threading.main_thread() and not t.daemon
                                        for t in threading.enumerate()):
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (BrokenPipeError, ValueError):  # a closed pipe or stream: nothing left to write to
        pass
    atexit._run_exitfuncs()  # what the interpreter would run first (logging's flush, coverage's save)
    os._exit(code)


def _run(argv: list[str] | None) -> int:
    """``main`` without the fast exit: parse ``argv`` (default ``sys.argv[1:]``) and run the command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    first = 0
    while first < len(argv) and argv[first] == "--debug":
        first += 1
    debug = first > 0 or "--debug" in argv
    try:
        if first < len(argv) and argv[first] in _DISPATCH:
            # compare / regress parse their own arguments
            return _dispatch(argv[first], argv[first + 1 :])
        args = _build_parser().parse_args(argv)
        handler = {"solve": _cmd_solve, "list": _cmd_list, "show": _cmd_show, "library": _cmd_library,
                   "warmup": _cmd_warmup}[
            args.command
        ]
        return handler(args)
    except BrokenPipeError:  # output piped into `head`: not an error of the input
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown from flushing again
        return EXIT_SOLVED
    except SystemExit as exc:  # --help
        return int(exc.code or 0) if isinstance(exc.code, int | None) else EXIT_BAD_INPUT
    except (BadInput, ProblemError) as exc:
        if debug:
            raise
        return _fail(str(exc))
    except Exception as exc:  # noqa: BLE001 - the CLI promises no traceback; --debug shows one
        if debug:
            raise
        return _fail(f"{type(exc).__name__}: {exc}")


def _fail(message: str) -> int:
    print(f"motionkit: error: {_one_line(message)}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _dispatch(command: str, rest: list[str]) -> int:
    module = _DISPATCH[command]
    try:
        mod = import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name not in (module, module.rsplit(".", 1)[0]):
            return _fail(f"{command}: cannot import {module}: {exc}")
        return _fail(f"'{command}' is not available in this installation (no module {module})")
    if not hasattr(mod, "cli_main"):
        return _fail(f"'{command}' is not available: {module} has no cli_main")
    return int(mod.cli_main(rest))


# ---- solve ------------------------------------------------------------------------------------


def _cmd_solve(args: argparse.Namespace) -> int:
    from .loader import load_problem
    from .problem_library import resolve_problem_file
    from .run import solve_problem

    if args.time_limit is not None and not args.time_limit > 0:
        raise BadInput(f"--time-limit must be positive, got {args.time_limit}")
    if args.seed is not None and args.seed < 0:
        raise BadInput(f"--seed must be non-negative, got {args.seed}")
    path = resolve_problem_file(args.file)
    loaded = load_problem(path)
    if args.joint_trajectory is not None and loaded.kind not in TIMED_KINDS:
        raise BadInput(
            f"--joint-trajectory: a {loaded.kind} problem has no timed trajectory "
            f"(kinds that have one: {', '.join(TIMED_KINDS)})"
        )
    if args.view is not None:
        _viewable(loaded, args.view)  # bad input before the planners run, not after
    _prepare_runs(loaded, args.planner)
    results = solve_problem(loaded, planner_id=args.planner, seed=args.seed, time_limit=args.time_limit)
    print(f"{loaded.name} ({loaded.kind}, {path})")
    for r in results:
        print("  " + summarize_result(r))
    if args.view is not None:
        print(f"view: {_write_view(loaded, results, args.view)}")
    if args.out is not None:
        text = json.dumps([r.to_dict() for r in results], indent=2)
        _write(args.out, lambda p: p.write_text(text + "\n", encoding="utf-8"))
    if args.joint_trajectory is not None:
        written = write_joint_trajectories(loaded, results, args.joint_trajectory)
        for w in written:
            print(f"joint trajectory: {w}")
        if not written:
            print("joint trajectory: none written (no solved run returned a timed trajectory)")
    if args.plot is not None:
        _write(args.plot, lambda p: plot_results(loaded, results, p))
        print(f"plot: {args.plot}")
    return EXIT_SOLVED if results and all(r.solved for r in results) else EXIT_NOT_SOLVED


def _write(path: Path, write) -> None:
    """``write(path)``, an unwritable path being bad input (exit 2), not a crash."""
    try:
        write(path)
    except OSError as exc:
        raise BadInput(f"cannot write {path}: {exc.strerror or exc}") from None


TIMED_KINDS = ("trajectory", "time_parameterization", "arm_plan")
"""Kinds whose solved runs carry a timed trajectory (``arm_plan``: when time-parameterized)."""


def write_joint_trajectories(loaded, results: list, path: Path) -> list[Path]:
    """Write the timed trajectory of each solved run as a ``trajectory_msgs/JointTrajectory`` YAML.

    One such run: ``path`` itself; several: ``path`` with the planner id inserted before the
    suffix (``traj.yaml`` -> ``traj.traj.ruckig.yaml``). Joint names are the robot's (``joint1``
    … ``jointN`` when the problem has no robot, as a trajectory problem given only limits).
    Unsolved runs are not written (their trajectory broke a limit or was not found). Returns the
    paths written (maybe none).
    """
    from motionkit.planners.trajectory.export import joint_trajectory_of

    found = []
    for r in results:
        if not (r.solved and r.solution):
            continue
        dof = _solution_dof(r.solution)
        names = getattr(loaded.robot, "joint_names", None) or tuple(f"joint{i + 1}" for i in range(dof))
        msg = joint_trajectory_of(r.solution, tuple(names))
        if msg is not None:
            found.append((r.planner, msg))
    written = []
    for planner, msg in found:
        target = path if len(found) == 1 else path.with_name(f"{path.stem}.{planner}{path.suffix or '.yaml'}")
        _write(target, msg.write_yaml)
        written.append(target)
    return written


def _solution_dof(solution: dict) -> int:
    for key in ("positions", "coefficients"):
        value = solution.get(key)
        if value is not None and len(value):
            import numpy as np

            return int(np.shape(value)[-1])
    return 0


def plot_results(loaded, results: list, out: Path) -> Path:
    """Draw the runs' solutions (the comparison report's figure of one problem) into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from motionkit.planners.result import Result

    from .report import plot_solutions

    as_written = [Result.from_dict(r.to_dict()) for r in results]  # the report draws from the JSON form
    fig = plt.figure(figsize=(7.0, 4.5))
    try:
        if not plot_solutions(loaded, as_written, fig):
            raise BadInput(f"--plot: no run of {loaded.name} returned a solution to draw")
        fig.suptitle(f"{loaded.name} ({loaded.kind})", fontsize=10)
        fig.tight_layout()
        fig.savefig(out, dpi=100)
    finally:
        plt.close(fig)
    return out


def _prepare_runs(loaded, planner_id: str | None) -> None:
    """What ``compare`` does in its parent before any run, for the runs ``solve`` is about to make
    (``run.planned_runs``), so that no planner's clock or wall time pays it:

    - compile, or load from the cache, the numba kernels the problem's planners may call
      (``warmup.groups_for_problem``): on a fresh install compilation takes seconds to tens of
      seconds (``motionkit warmup`` compiles every group ahead, e.g. right after installing);
    - for an arm problem, the per-robot set-up of each run's planner options
      (``warmup.prepare_problem``: the sphere cover, fitted once per robot and then read from
      disk, the checker's robot tree, the motion bound, mesh hulls, TOPP-RA's first call), which
      the planner would otherwise do inside its run.

    A robot the set-up fails on is left to the run to report, as in ``compare``."""
    import contextlib

    from motionkit.planners.registry import get_planner
    from motionkit.planners.warmup import groups_for_problem, kernel_cache_present, prepare_problem, warm_up

    from .run import planned_runs

    groups = groups_for_problem(loaded.kind, loaded.problem)
    missing = [g for g in groups if not kernel_cache_present([g])]
    if missing:
        print(f"motionkit: compiling the numba kernels of {', '.join(missing)} once for this install (seconds "
              "to tens of seconds; later runs load them from the cache; 'motionkit warmup' compiles all ahead)",
              file=sys.stderr)
    warm_up(groups)
    if loaded.kind != "arm_plan":
        return  # the per-robot set-up is the arm pipeline's (IK, C-space and timing planners build none of it)
    for pid, options in planned_runs(loaded, planner_id):
        with contextlib.suppress(Exception):
            prepare_problem(loaded.problem, get_planner(pid).options(**dict(options)))


def _cmd_warmup(args: argparse.Namespace) -> int:
    """Compile (or load) the kernels of ``--groups`` (default: all) and say how long it took."""
    from motionkit.planners.warmup import KERNEL_GROUPS, kernel_cache_present, warm_up

    groups = list(args.groups or KERNEL_GROUPS)
    unknown = [g for g in groups if g not in KERNEL_GROUPS]
    if unknown:
        raise BadInput(f"unknown kernel group(s) {', '.join(unknown)}: expected {', '.join(KERNEL_GROUPS)}")
    cached = [g for g in groups if kernel_cache_present([g])]
    seconds = warm_up(groups)
    print(f"kernels ready: {', '.join(groups)} in {seconds:.1f} s"
          + (f" ({', '.join(cached)} loaded from the cache)" if cached else ""))
    return EXIT_SOLVED


def summarize_result(r) -> str:
    """One line: status, planner, time, validation, message."""
    parts = [f"{r.status.value:<10}", f"{r.planner:<24}", f"{r.solve_time_s * 1e3:9.1f} ms"]
    v = r.validation
    if v is not None:
        check = "valid" if v.valid else "INVALID"
        if v.min_clearance_m is not None:
            check += f", clearance {v.min_clearance_m:.4f} m"
        parts.append(check)
    if r.message:
        parts.append(_one_line(r.message)[:100])
    return "  ".join(parts)


# ---- list -------------------------------------------------------------------------------------


def _cmd_list(args: argparse.Namespace) -> int:
    if args.what == "robots":
        from motionkit.robots.catalog import list_robots, load_robot

        for name in list_robots():
            try:
                robot = load_robot(name)
                print(f"{name:<12} {robot.dof} joints, end effector {robot.ee_frame}")
            except Exception as exc:  # noqa: BLE001 - listing must not stop at one broken model
                print(f"{name:<12} (unavailable: {_one_line(exc)[:80]})")
    elif args.what == "planners":
        from motionkit.planners.registry import list_planners

        for p in list_planners():
            print(f"{p.id:<28} {','.join(p.kinds):<24} {p.summary}")
    elif args.what == "problems":
        from .problem_library import library_problems

        for e in library_problems():
            note = f"  ({e.note})" if e.note else ""
            print(f"{e.name:<44} {e.kind:<22} {', '.join(e.planners)}{note}")
    else:
        _list_suites()
    return EXIT_SOLVED


def _list_suites() -> None:
    """Each built-in suite: name, number of problems, description (``motionkit compare NAME``)."""
    from .compare import CompareInputError, list_suites, load_suite, suites_root

    for name in list_suites():
        try:
            suite = load_suite(suites_root() / f"{name}.yaml")
            print(f"{name:<14} {len(suite.problems):>3} problems  {_one_line(suite.description)[:90]}")
        except CompareInputError as exc:  # listing must not stop at one broken suite
            print(f"{name:<14} (unreadable: {_one_line(exc)[:80]})")


# ---- library ----------------------------------------------------------------------------------


def _cmd_library(args: argparse.Namespace) -> int:
    from .problem_library import copy_library

    try:
        copied = copy_library(args.dest, args.patterns or None, overwrite=args.force)
    except (FileExistsError, ValueError) as exc:
        raise BadInput(f"library copy: {exc}") from None
    except OSError as exc:
        raise BadInput(f"library copy: cannot write {args.dest}: {exc.strerror or exc}") from None
    print(
        f"copied {len(copied.problems)} problems and {len(copied.references)} files they refer to "
        f"into {args.dest}"
    )
    return EXIT_SOLVED


# ---- show -------------------------------------------------------------------------------------


def _cmd_show(args: argparse.Namespace) -> int:
    from .loader import load_problem
    from .problem_library import resolve_problem_file

    loaded = load_problem(resolve_problem_file(args.file))
    print(describe_problem(loaded))
    if args.plot is not None:
        from .plot import plot_problem

        try:
            plot_problem(loaded, args.plot)
        except OSError as exc:
            raise BadInput(f"cannot write {args.plot}: {exc.strerror or exc}") from None
        print(f"plot: {args.plot}")
    if args.view is not None:
        _viewable(loaded, args.view)
        print(f"view: {_write_view(loaded, [], args.view)}")
    return EXIT_SOLVED


def _viewable(loaded, out: Path) -> None:
    """BadInput unless ``loaded`` has something to show in 3-D and ``out``'s folder exists."""
    from .view_problem import ViewError, problem_view

    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: no folder {out.parent}")
    try:
        problem_view(loaded)
    except ViewError as exc:
        raise BadInput(f"--view: {exc}") from None


def _write_view(loaded, results, out: Path) -> Path:
    """The 3-D replay page of ``loaded`` and ``results`` (none: the start and goal) at ``out``."""
    from .view_page import write_view
    from .view_problem import problem_view

    try:
        return write_view(problem_view(loaded, results), out)
    except OSError as exc:
        raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from None


def describe_problem(loaded) -> str:
    """A one-screen text summary of a loaded problem: what the planners will be given (values a
    MoveIt request supplies are shown as read, a mobile map's obstacles counted)."""
    import numpy as np

    lines = [f"{loaded.name}  ({loaded.kind})"]
    if loaded.path is not None:
        lines.append(f"  file:       {loaded.path}")
    if loaded.description:
        lines.append(f"  about:      {_one_line(loaded.description)[:100]}")
    robot = loaded.robot
    if robot is not None:
        text = f"{robot.name}, {robot.dof} joints"
        if getattr(loaded.spec.robot, "params", None):
            text += f", params {loaded.spec.robot.params}"
        lines.append(f"  robot:      {text}")
        home = getattr(robot, "home", None)
        if home is not None:
            lines.append(f"  home:       {_vector(np.asarray(home))}")
    lines += _scene_lines(loaded)
    lines += _map_lines(getattr(loaded.problem, "world", None), getattr(loaded.problem, "grid", None))
    for i, (pid, opts) in enumerate(loaded.planners):
        label = "planners:" if i == 0 else ""
        lines.append(f"  {label:<11} {pid}{'  ' + json.dumps(opts) if opts else ''}")
    lines.append(f"  time limit: {loaded.time_limit:g} s per planner, seed {loaded.seed}")
    if loaded.expected is not None:
        lines.append(f"  expected:   {loaded.expected.model_dump(exclude_defaults=True)}")
    lines += _section_lines(loaded)
    return "\n".join(lines)


def _vector(v) -> str:
    import numpy as np

    return np.array2string(np.asarray(v, dtype=float), precision=3, max_line_width=90, separator=", ")


def _scene_lines(loaded) -> list[str]:
    """The shared scene's obstacles: counts by shape, the first six with their positions (m)."""
    obstacles = loaded.obstacles
    counts: dict[str, int] = {}
    for ob in obstacles:
        counts[type(ob.shape).__name__.lower()] = counts.get(type(ob.shape).__name__.lower(), 0) + 1
    scene = ", ".join(
        f"{n} {k}{'es' if k == 'box' and n > 1 else 's' if n > 1 else ''}" for k, n in counts.items()
    )
    src = f" (MoveIt: {loaded.spec.scene.moveit})" if loaded.spec.scene.moveit else ""
    if not obstacles and loaded.kind == "mobile_plan":
        return []  # a mobile problem's obstacles are in its map (the shared ones are added to it)
    lines = [f"  scene:      {len(obstacles)} obstacles{': ' + scene if scene else ''}{src}"]
    for ob in obstacles[:6]:
        p = ob.pose[:3, 3]
        lines.append(
            f"              {ob.name:<20} {_shape_text(ob.shape):<28} at [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}]"
        )
    if len(obstacles) > 6:
        lines.append(f"              ... {len(obstacles) - 6} more")
    return lines


def _map_lines(world, grid) -> list[str]:
    """A mobile problem's map: bounds (m), polygon obstacles (counted, the first six's extents), grid."""
    if world is None:
        return []
    x0, y0, x1, y1 = world.bounds
    obstacles = list(getattr(world, "obstacles", ()))
    lines = [f"  map:        {len(obstacles)} obstacles in [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m"]
    if grid is not None:
        h, w = grid.shape
        lines[0] += f", from a {w} x {h} grid of {grid.resolution:g} m cells ({int(grid.occ.sum())} occupied)"
    for poly in obstacles[:6]:
        bx0, by0, bx1, by1 = poly.bounds
        lines.append(
            f"              polygon, {len(poly.exterior.coords) - 1} vertices, "
            f"x [{bx0:.3f}, {bx1:.3f}], y [{by0:.3f}, {by1:.3f}]"
        )
    if len(obstacles) > 6:
        lines.append(f"              ... {len(obstacles) - 6} more")
    return lines


def _section_lines(loaded) -> list[str]:
    """The kind section's fields that are set; a start or goal the file leaves to a MoveIt request
    is printed as the problem has it."""
    import numpy as np

    lines = [f"  {loaded.kind}:"]
    for key, value in _without_none(loaded.section.model_dump(exclude_defaults=False)).items():
        lines.append(f"    {key}: {_short(value)}")
    limits = getattr(loaded.problem, "limits", None)
    if limits is not None and hasattr(limits, "velocity"):  # what the planners get (the robot's where unset)
        for name, unit in (("velocity", "rad/s"), ("acceleration", "rad/s²"), ("jerk", "rad/s³")):
            bound = np.asarray(getattr(limits, name), dtype=float)
            text = "none" if not np.isfinite(bound).any() else _vector(bound)
            lines.append(f"    {name} limit used ({unit}): {text}")
    if getattr(loaded.section, "moveit_request", None) is None:
        return lines
    start = getattr(loaded.problem, "start", None)
    if loaded.section.model_dump().get("start") is None and start is not None:
        lines.append(f"    start (from the request): {_vector(start)}")
    goals = getattr(getattr(loaded.problem, "goal", None), "configurations", None)
    if goals is not None:
        goals = np.atleast_2d(goals)
        lines.append(f"    goals (from the request): {len(goals)}, the first {_vector(goals[0])}")
    notes = getattr(loaded.problem, "metadata", {}).get("moveit_goal_adjustments")
    for note in notes or []:
        lines.append(f"    note: {_one_line(note)[:100]}")
    return lines


def _without_none(value):
    """``value`` with every unset (None) mapping entry left out, recursively: only what the file sets."""
    if isinstance(value, dict):
        return {k: _without_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_without_none(v) for v in value]
    return value


def _shape_text(shape) -> str:
    name = type(shape).__name__.lower()
    if hasattr(shape, "size"):
        return f"{name} {tuple(round(float(s), 3) for s in shape.size)}"
    if hasattr(shape, "length"):
        return f"{name} r={shape.radius:.3f} l={shape.length:.3f}"
    if hasattr(shape, "radius"):
        return f"{name} r={shape.radius:.3f}"
    return f"{name} ({len(shape.faces)} triangles)"


def _short(value, width: int = 90) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= width else text[: width - 3] + "..."
