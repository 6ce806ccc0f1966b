"""Problem file -> ``LoadedProblem``: YAML, the shared schema, robot, scene, planners, kind section.

Order of checks (the first failure raises a typed ``ProblemError`` naming the file, the
dotted field path and what was expected): file exists and is YAML (duplicate keys refused);
``format_version``; ``kind``; the shared part (``problems/schema.py``); the robot (catalog);
the scene (obstacles, MoveIt file); each planner id, that it accepts the kind, and its
options; the kind section (its ``Section`` model, then its ``build``, which checks lengths
and limits against the robot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from .errors import (
    FieldTypeError,
    MissingFieldError,
    PlannerOptionsError,
    ProblemError,
    ProblemFileNotFoundError,
    ProblemSyntaxError,
    ProblemValidationError,
    UnknownKeyError,
    UnknownOptionError,
    UnknownPlannerIdError,
    from_validation_error,
)
from .kinds import BuildContext, Section, get_kind
from .robot_spec import RobotHints, load_robot_spec
from .schema import FORMAT_VERSIONS, ObstacleSpec, ProblemFile, allowed_keys
from .sources import note_read, recording_reads


@dataclass
class LoadedProblem:
    """A validated problem file, ready to solve.

    ``robot``: the catalog model (``ArmModel``) or None; ``scene``: a ``planners.scene.Scene``
    with the obstacles and the robot attached (None when there is neither); ``obstacles``: the
    obstacle list; ``planners``: ``(id, options dict)`` per run, options already checked by
    the planner's options model; ``time_limit`` in s; ``problem``: the planner-layer object
    built by the kind; ``section``: the validated kind section; ``spec``: the shared part;
    ``source_files``: every other file the load read (MoveIt scene/request, meshes), in order
    (``problems/sources.py``; the resume fingerprint hashes them).
    """

    name: str
    kind: str
    description: str
    robot: Any
    scene: Any
    obstacles: list
    planners: list[tuple[str, dict]]
    time_limit: float
    seed: int
    expected: Any
    problem: Any
    section: Section
    spec: ProblemFile
    path: Path | None = None
    base_dir: Path = field(default_factory=Path.cwd)
    source_files: list[Path] = field(default_factory=list)


# ---- YAML ---------------------------------------------------------------------------------


class _StrictLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """SafeLoader (libyaml's when available) that refuses duplicate mapping keys (PyYAML
    silently keeps the last one)."""


def _mapping_without_duplicates(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    out = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"unhashable key {key!r}", key_node.start_mark
            ) from None
        if key in out:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates)


MAX_YAML_BYTES = 4 * 1024 * 1024
"""Largest YAML file read (bytes; 4 MiB): a problem file or a MoveIt scene or request (MBM's are
under 8 kB; validating 4 MiB of poses already takes seconds)."""

MAX_YAML_NODES = 1_000_000
"""Most YAML nodes a document may stand for once its aliases are expanded (an alias bomb, a few
lines that expand to 10⁹ strings, is refused before anything is built from it)."""


def _expanded_nodes(root: yaml.Node, cap: int) -> int | None:
    """Nodes of the document with every alias expanded, or None when above ``cap`` or recursive.

    Aliased nodes are shared in the composed graph, so the count is memoized per node (iterative
    post-order; a node met again while it is still open is a recursive alias)."""
    size: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if isinstance(node, yaml.ScalarNode):
            size[key] = 1
            continue
        children = node.value if isinstance(node, yaml.SequenceNode) else [n for kv in node.value for n in kv]
        if done:
            open_.discard(key)
            total = 1 + sum(size[id(c)] for c in children)
            if total > cap:
                return None
            size[key] = total
            continue
        if key in size:
            continue
        if key in open_:
            return None
        open_.add(key)
        stack.append((node, True))
        for c in children:
            if id(c) in open_:
                return None
            if id(c) not in size:
                stack.append((c, False))
    return size[id(root)]


def read_yaml_text(path: Path) -> str:
    """The text of the YAML file at ``path`` (an existing file); ``ProblemSyntaxError`` for a file
    over ``MAX_YAML_BYTES`` (checked before reading) or one that cannot be read as UTF-8."""
    try:
        n_bytes = path.stat().st_size
        if n_bytes > MAX_YAML_BYTES:
            raise ProblemSyntaxError("YAML file too large", file=str(path),
                                     expected=f"at most {MAX_YAML_BYTES} bytes", got=n_bytes)
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemSyntaxError(f"cannot read file: {exc}", file=str(path)) from None


def parse_yaml(text: str, file: str | None = None) -> Any:
    """``text`` parsed as YAML; ``ProblemSyntaxError`` with the line and column on failure, for a
    text over ``MAX_YAML_BYTES`` characters, and for aliases that expand past ``MAX_YAML_NODES`` nodes."""
    if len(text) > MAX_YAML_BYTES:
        raise ProblemSyntaxError("YAML text too large", file=file, expected=f"at most {MAX_YAML_BYTES} characters",
                                 got=len(text))
    loader = _StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_nodes(node, MAX_YAML_NODES) is None:
            raise ProblemSyntaxError("YAML aliases expand too far (or refer to themselves)", file=file,
                                     expected=f"at most {MAX_YAML_NODES} nodes once aliases are expanded")
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ProblemSyntaxError(f"YAML syntax error: {problem}", file=file, field=where) from None
    finally:
        loader.dispose()


# ---- entry points -----------------------------------------------------------------------------


def load_problem(path: str | Path) -> LoadedProblem:
    """Read, validate and build the problem file at ``path`` (relative paths inside it are
    resolved against its folder)."""
    path = Path(path)
    if not path.is_file():
        raise ProblemFileNotFoundError(
            "problem file not found" if not path.exists() else "not a file",
            file=str(path),
            expected="an existing YAML file",
        )
    text = read_yaml_text(path)
    loaded = load_problem_text(text, path.parent, file=str(path))
    loaded.path = path
    return loaded


def load_problem_text(text: str, base_dir: str | Path = ".", file: str | None = None) -> LoadedProblem:
    """As ``load_problem`` for YAML ``text``; ``base_dir`` resolves relative paths, ``file`` names
    the source in error messages (default ``<text>``)."""
    file = file or "<text>"
    data = parse_yaml(text, file)
    try:
        with recording_reads() as reads:
            loaded = _load(data, Path(base_dir), file)
    except ProblemError as err:
        if err.file is not None and err.file != file and "(read for " not in err.message:
            # the defect is in a file this one refers to (a MoveIt scene or request)
            err.message += f" (read for {file})"
        raise err.with_file(file) from None
    loaded.source_files = list(dict.fromkeys(reads))
    return loaded


def _load(data: Any, base_dir: Path, file: str) -> LoadedProblem:
    if not isinstance(data, dict):
        raise FieldTypeError(
            "the file is not a YAML mapping",
            field="(top level)",
            expected="a mapping of format_version, name, kind, ...",
            got="an empty file" if data is None else type(data).__name__,
        )
    _check_format_version(data)
    kind = data.get("kind")
    if not isinstance(kind, str):
        if "kind" not in data:
            raise MissingFieldError("missing required field", field="kind")
        raise FieldTypeError("wrong type", field="kind", expected="a string", got=kind)
    kind_spec = get_kind(kind)
    shared = {k: v for k, v in data.items() if k != kind}
    if kind not in data:
        raise MissingFieldError(f"missing the {kind!r} section of a {kind} problem", field=kind)
    try:
        spec = ProblemFile.model_validate(shared)
    except ValidationError as exc:
        raise _shared_error(exc, kind) from None

    robot = load_robot_spec(spec.robot, base_dir, _robot_hints(kind_spec, data[kind], base_dir))
    obstacles = _load_obstacles(spec, base_dir)
    scene = _make_scene(obstacles, robot)
    planners = _check_planners(spec, kind)

    raw_section = data[kind] if data[kind] is not None else {}
    try:
        section = kind_spec.section.model_validate(raw_section)
    except ValidationError as exc:
        raise from_validation_error(
            exc, prefix=kind, keys_at=lambda loc: allowed_keys(kind_spec.section, loc)
        ) from None
    ctx = BuildContext(
        name=spec.name,
        kind=kind,
        robot=robot,
        scene=scene,
        base_dir=base_dir,
        file=file,
        robot_spec=spec.robot,
    )
    try:
        problem = kind_spec.build(section, ctx)
    except ProblemError:
        raise
    except ValidationError as exc:
        # a model the kind built from already-validated values (e.g. a PoseSpec): no field path
        # inside the section is known, so the error names the section
        err = from_validation_error(exc)
        raise type(err)(err.message, field=kind, expected=err.expected, got=err.got) from None
    except ValueError as exc:
        # the planner-layer constructors validate too; their ValueErrors are bad input here
        raise ProblemValidationError(f"invalid {kind} problem: {_one_line(exc)}", field=kind) from None
    _precheck_planners(planners, kind, problem)
    return LoadedProblem(
        name=spec.name,
        kind=kind,
        description=spec.description,
        robot=robot,
        scene=scene,
        obstacles=obstacles,
        planners=planners,
        time_limit=spec.time_limit,
        seed=spec.seed,
        expected=spec.expected,
        problem=problem,
        section=section,
        spec=spec,
        base_dir=base_dir,
    )


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _check_format_version(data: dict) -> None:
    from .errors import FormatVersionError

    expected = " or ".join(map(str, FORMAT_VERSIONS))
    if "format_version" not in data:
        raise FormatVersionError("missing format_version", field="format_version", expected=expected)
    v = data["format_version"]
    if isinstance(v, bool) or not isinstance(v, int) or v not in FORMAT_VERSIONS:
        raise FormatVersionError(
            "unsupported format_version", field="format_version", expected=expected, got=v
        )


def _shared_error(exc: ValidationError, kind: str) -> ProblemError:
    def keys_at(loc: tuple) -> list[str] | None:
        keys = allowed_keys(ProblemFile, loc)
        return keys + [kind] if keys is not None and loc == () else keys

    return from_validation_error(exc, keys_at=keys_at)


# ---- robot, scene, planners -------------------------------------------------------------------------


def _robot_hints(kind_spec, raw_section: Any, base_dir: Path) -> RobotHints | None:
    """What the kind's section says about the robot (a MoveIt request's group and start state)."""
    return kind_spec.robot_hints(raw_section, base_dir) if kind_spec.robot_hints is not None else None


def _obstacle_shape(ob: ObstacleSpec, base_dir: Path, where: str) -> Any:
    from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere

    if ob.type == "box":
        return Box(size=tuple(ob.size))
    if ob.type == "sphere":
        return Sphere(radius=ob.radius)
    if ob.type == "cylinder":
        return Cylinder(radius=ob.radius, length=ob.length)
    if ob.type == "capsule":
        return Capsule(radius=ob.radius, length=ob.length)
    from motionkit.planners.scene import SceneError, load_stl

    path = base_dir / ob.file
    if not path.is_file():
        raise ProblemFileNotFoundError(
            f"mesh file {str(path)!r} not found",
            field=f"{where}.file",
            expected="an STL file (relative to the problem file)",
            got=ob.file,
        )
    try:
        mesh = load_stl(path)
        note_read(path)
    except SceneError as exc:
        raise ProblemValidationError(f"bad mesh file: {_one_line(exc)}", field=f"{where}.file") from None
    if ob.scale is not None:
        mesh = Mesh(vertices=mesh.vertices * np.asarray(ob.scale), faces=mesh.faces, source=mesh.source)
    return mesh


def _load_obstacles(spec: ProblemFile, base_dir: Path) -> list:
    from motionkit.planners.scene import Obstacle, SceneError
    from motionkit.robots.geometry import GeometryError

    obstacles = []
    for i, ob in enumerate(spec.scene.obstacles):
        where = f"scene.obstacles[{i}]"
        try:
            shape = _obstacle_shape(ob, base_dir, where)
            obstacles.append(Obstacle(name=ob.name, shape=shape, pose=ob.pose.to_matrix()))
        except (GeometryError, SceneError) as exc:  # sizes or positions FCL cannot answer for
            field = f"{where}.{exc.field}" if isinstance(exc, GeometryError) else f"{where}.pose"
            raise ProblemValidationError(_one_line(exc), field=field) from None
    if spec.scene.moveit is not None:
        from .moveit import load_moveit_scene

        path = base_dir / spec.scene.moveit
        if not path.is_file():
            raise ProblemFileNotFoundError(
                f"MoveIt scene file {str(path)!r} not found",
                field="scene.moveit",
                expected="a PlanningScene YAML file (relative to the problem file)",
                got=spec.scene.moveit,
            )
        names = {o.name for o in obstacles}
        for ob in load_moveit_scene(path, field="scene.moveit"):
            if ob.name in names:
                raise ProblemValidationError(
                    f"obstacle {ob.name!r} is both in scene.obstacles and in the MoveIt scene",
                    field="scene.moveit",
                )
            obstacles.append(ob)
    return obstacles


def _make_scene(obstacles: list, robot: Any) -> Any:
    from motionkit.robots.model import ArmModel

    if not obstacles and robot is None:
        return None
    from motionkit.planners.scene import Scene, SceneError

    try:
        return Scene(obstacles, robot=robot if isinstance(robot, ArmModel) else None)
    except SceneError as exc:
        raise ProblemValidationError(f"bad scene: {_one_line(exc)}", field="scene") from None


def _check_planners(spec: ProblemFile, kind: str) -> list[tuple[str, dict]]:
    out = []
    for i, entry in enumerate(spec.planners):
        planner = resolve_planner(entry.id, kind, field=f"planners[{i}].id")
        options = check_planner_options(planner, entry.options, field=f"planners[{i}].options")
        out.append((entry.id, options))
    return out


def _precheck_planners(planners: list[tuple[str, dict]], kind: str, problem: Any) -> None:
    """Each planner's ``precheck`` on the built problem: sizes past the per-run memory budget and
    options that do not fit the problem are load-time errors naming ``planners[i].options.<option>``."""
    from motionkit.planners.budget import MemoryEstimateError

    for i, (planner_id, options) in enumerate(planners):
        planner = resolve_planner(planner_id, kind)
        if planner.precheck is None:
            continue
        field = f"planners[{i}].options"
        try:
            planner.precheck(problem, planner.options(**options))
        except MemoryEstimateError as exc:
            raise PlannerOptionsError(
                f"{planner_id} (planners[{i}]): {_one_line(exc)}",
                field=f"{field}.{exc.option}" if exc.option else exc.problem_field or f"planners[{i}]",
                expected="a size within the per-run memory budget (docs/FORMATS.md)",
                got=options.get(exc.option) if exc.option else None,
            ) from None
        except ValueError as exc:
            option = getattr(exc, "option", None)
            raise PlannerOptionsError(
                f"{planner_id}: {_one_line(exc)}",
                field=f"{field}.{option}" if option else field,
                got=options.get(option) if option else None,
            ) from None


def resolve_planner(planner_id: str, kind: str, field: str = "planner") -> Any:
    """The registry's ``PlannerSpec`` for ``planner_id``; ``UnknownPlannerIdError`` (listing the
    planners for ``kind``) when it is not registered or does not accept ``kind``."""
    from motionkit.planners.registry import UnknownPlannerError, get_planner, list_planners

    def listing() -> str:  # every planner package is imported for the message only
        for_kind = [p.id for p in list_planners(kind)]
        return ", ".join(for_kind) if for_kind else f"none registered for kind {kind!r}"

    try:
        planner = get_planner(planner_id)
    except UnknownPlannerError:
        raise UnknownPlannerIdError(
            f"unknown planner {planner_id!r}", field=field, expected="one of " + listing(), got=planner_id
        ) from None
    if kind not in planner.kinds:
        raise UnknownPlannerIdError(
            f"planner {planner_id!r} does not accept {kind} problems (it accepts {', '.join(planner.kinds)})",
            field=field,
            expected="one of " + listing(),
            got=planner_id,
        )
    return planner


def check_planner_options(planner: Any, options: dict, field: str = "options") -> dict:
    """``options`` validated by the planner's options model; returns them as given.
    ``PlannerOptionsError`` naming ``<field>.<key>`` otherwise."""
    try:
        planner.options(**options)
    except ValidationError as exc:
        err = from_validation_error(exc, prefix=field, keys_at=lambda loc: allowed_keys(planner.options, loc))
        cls = UnknownOptionError if isinstance(err, UnknownKeyError) else PlannerOptionsError
        raise cls(
            f"{planner.id}: {err.message}", field=err.field, expected=err.expected, got=err.got
        ) from None
    except TypeError as exc:
        raise PlannerOptionsError(f"{planner.id}: {_one_line(exc)}", field=field) from None
    return dict(options)
