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
LIBRARY = Path(__file__).resolve().parent / "library"
"""The installed problem library (``motionkit list problems``)."""

_DISPATCH = {"compare": "motionkit.problems.compare", "regress": "motionkit.problems.regress"}


class BadInput(Exception):
    """Bad command-line input; its message is printed as one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's usage + message is several lines; keep one
        raise BadInput(message)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="motionkit",
        description="Optimization-based motion planning toolkit.",
        epilog="exit status: 0 every run solved, 1 some run not solved, 2 bad input (one line on stderr)",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    solve = sub.add_parser("solve", help="solve a problem file with its planners")
    solve.add_argument("file", type=Path)
    solve.add_argument("--planner", help="run only this planner id (default: every planner in the file)")
    solve.add_argument("--seed", type=int, help="override the file's seed")
    solve.add_argument("--time-limit", type=float, help="override the file's time limit (s)")
    solve.add_argument("--out", type=Path, help="write the results as a JSON list of Result objects")
    solve.add_argument("--view", type=Path, metavar="HTML",
                       help="also write a self-contained 3-D replay of the solutions (offline HTML page)")

    lst = sub.add_parser("list", help="list robots, planners or the built-in problems")
    lst.add_argument("what", choices=("robots", "planners", "problems"))

    show = sub.add_parser("show", help="one-screen summary of a problem file")
    show.add_argument("file", type=Path)
    show.add_argument("--plot", type=Path, help="also draw the robot and the scene into this PNG")
    show.add_argument("--view", type=Path, metavar="HTML",
                      help="also write a self-contained 3-D view of the scene, start and goal (offline HTML page)")

    sub.add_parser("compare", help="compare planners on a suite (motionkit compare --help)", add_help=False)
    sub.add_parser(
        "regress", help="check results against baselines (motionkit regress --help)", add_help=False
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``motionkit`` console script; returns the exit status."""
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
        handler = {"solve": _cmd_solve, "list": _cmd_list, "show": _cmd_show}[args.command]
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
    from .run import solve_problem

    if args.time_limit is not None and not args.time_limit > 0:
        raise BadInput(f"--time-limit must be positive, got {args.time_limit}")
    if args.seed is not None and args.seed < 0:
        raise BadInput(f"--seed must be non-negative, got {args.seed}")
    loaded = load_problem(args.file)
    if args.view is not None:
        _viewable(loaded, args.view)  # bad input before the planners run, not after
    results = solve_problem(loaded, planner_id=args.planner, seed=args.seed, time_limit=args.time_limit)
    print(f"{loaded.name} ({loaded.kind}, {args.file})")
    for r in results:
        print("  " + summarize_result(r))
    if args.view is not None:
        print(f"view: {_write_view(loaded, results, args.view)}")
    if args.out is not None:
        text = json.dumps([r.to_dict() for r in results], indent=2)
        try:
            args.out.write_text(text + "\n", encoding="utf-8")
        except OSError as exc:
            raise BadInput(f"cannot write {args.out}: {exc.strerror or exc}") from None
    return EXIT_SOLVED if results and all(r.solved for r in results) else EXIT_NOT_SOLVED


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
    else:
        for rel, kind, planners, note in library_problems():
            print(f"{rel:<44} {kind:<22} {', '.join(planners)}{note}")
    return EXIT_SOLVED


def library_problems(root: Path | None = None) -> list[tuple[str, str, list[str], str]]:
    """``(relative path, kind, planner ids, note)`` for every YAML file under the library, sorted.

    Files are parsed, not built (fast); ``note`` says why a file could not be read.
    """
    from .loader import parse_yaml

    root = LIBRARY if root is None else Path(root)
    out = []
    for path in sorted(root.glob("**/*.yaml")) if root.is_dir() else []:
        rel = path.relative_to(root).as_posix()
        try:
            data = parse_yaml(path.read_text(encoding="utf-8"), str(path))
            kind = str(data.get("kind", "?"))
            planners = [str(p.get("id", "?")) for p in data.get("planners", []) if isinstance(p, dict)]
            out.append((rel, kind, planners, ""))
        except (ProblemError, AttributeError, OSError, UnicodeDecodeError) as exc:
            out.append((rel, "?", [], f"  (unreadable: {_one_line(exc)[:60]})"))
    return out


# ---- show -------------------------------------------------------------------------------------


def _cmd_show(args: argparse.Namespace) -> int:
    from .loader import load_problem

    loaded = load_problem(args.file)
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
    """A one-screen text summary of a loaded problem."""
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
            lines.append(f"  home:       {np.array2string(np.asarray(home), precision=3, max_line_width=90)}")
    obstacles = loaded.obstacles
    counts: dict[str, int] = {}
    for ob in obstacles:
        counts[type(ob.shape).__name__.lower()] = counts.get(type(ob.shape).__name__.lower(), 0) + 1
    scene = ", ".join(
        f"{n} {k}{'es' if k == 'box' and n > 1 else 's' if n > 1 else ''}" for k, n in counts.items()
    )
    src = f" (MoveIt: {loaded.spec.scene.moveit})" if loaded.spec.scene.moveit else ""
    lines.append(f"  scene:      {len(obstacles)} obstacles{': ' + scene if scene else ''}{src}")
    for ob in obstacles[:6]:
        p = ob.pose[:3, 3]
        lines.append(
            f"              {ob.name:<20} {_shape_text(ob.shape):<28} at [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}]"
        )
    if len(obstacles) > 6:
        lines.append(f"              ... {len(obstacles) - 6} more")
    for i, (pid, opts) in enumerate(loaded.planners):
        label = "planners:" if i == 0 else ""
        lines.append(f"  {label:<11} {pid}{'  ' + json.dumps(opts) if opts else ''}")
    lines.append(f"  time limit: {loaded.time_limit:g} s per planner, seed {loaded.seed}")
    if loaded.expected is not None:
        lines.append(f"  expected:   {loaded.expected.model_dump(exclude_defaults=True)}")
    section = loaded.section.model_dump(exclude_defaults=False)
    lines.append(f"  {loaded.kind}:")
    for key, value in section.items():
        lines.append(f"    {key}: {_short(value)}")
    return "\n".join(lines)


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
