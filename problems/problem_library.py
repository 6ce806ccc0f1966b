"""The built-in problem library: its problem files, names that resolve from any directory, copies.

The library is the folder ``library/`` inside the installed package (site-packages after a
plain ``pip install``, the checkout's ``problems/library`` after an editable one). A library
*name* is a problem file's path relative to that folder, e.g. ``cspace/planar2r_disc_box.yaml``
(the ``.yaml`` may be left off). Files a problem refers to (MoveIt PlanningScene and
MotionPlanRequest files, meshes) are part of the library but are not problems.
"""

from __future__ import annotations

import difflib
import fnmatch
import shutil
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from .errors import ProblemError, ProblemFileNotFoundError

LIBRARY = Path(__file__).resolve().parent / "library"
"""The installed problem library."""


@dataclass(frozen=True)
class LibraryEntry:
    """One problem file of the library.

    ``name``: its path relative to the library (POSIX separators), the name ``solve``/``show``
    accept; ``kind`` and ``planners`` (ids) as written in the file (``"?"`` / empty when it
    cannot be read, with the reason in ``note``); ``references``: library-relative paths of the
    files it refers to (``scene.moveit``, ``arm_plan.moveit_request``, mesh ``file``s).
    """

    name: str
    kind: str
    planners: tuple[str, ...]
    note: str = ""
    references: tuple[str, ...] = ()


def _referenced(data: dict[str, Any]) -> list[str]:
    """Paths (as written, relative to the problem file) of the files a parsed problem refers to."""
    refs: list[str] = []
    scene = data.get("scene")
    if isinstance(scene, dict):
        if isinstance(scene.get("moveit"), str):
            refs.append(scene["moveit"])
        for ob in scene.get("obstacles") or []:
            if isinstance(ob, dict) and isinstance(ob.get("file"), str):
                refs.append(ob["file"])
    section = data.get("arm_plan")
    if isinstance(section, dict) and isinstance(section.get("moveit_request"), str):
        refs.append(section["moveit_request"])
    return refs


def _library_relative(path: Path, root: Path) -> str | None:
    try:
        return path.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:
        return None


def _read_entry(path: Path, root: Path) -> LibraryEntry | None:
    """The entry of ``path``; None for a YAML mapping that is not a problem (no ``kind``, no
    ``format_version``), such as a MoveIt file no problem refers to."""
    from .loader import parse_yaml

    name = path.relative_to(root).as_posix()
    try:
        data = parse_yaml(path.read_text(encoding="utf-8"), str(path))
    except (ProblemError, OSError, UnicodeDecodeError) as exc:
        return LibraryEntry(name, "?", (), f"unreadable: {' '.join(str(exc).split())[:60]}")
    if not isinstance(data, dict):
        return LibraryEntry(name, "?", (), "unreadable: not a YAML mapping")
    if "kind" not in data and "format_version" not in data:
        return None
    planners = tuple(str(p.get("id", "?")) for p in data.get("planners") or [] if isinstance(p, dict))
    refs = tuple(
        rel for ref in _referenced(data) if (rel := _library_relative(path.parent / ref, root)) is not None
    )
    return LibraryEntry(name, str(data.get("kind", "?")), planners, "", refs)


def library_problems(root: Path | None = None) -> list[LibraryEntry]:
    """Every problem file under the library (``root``, default the installed one), sorted by name.

    Files are parsed, not built (fast). A file another library problem refers to (a MoveIt
    scene or request) is not listed, nor is a YAML mapping without ``kind`` and
    ``format_version``; a file that cannot be parsed is listed with the reason in ``note``.
    """
    root = LIBRARY if root is None else Path(root)
    if not root.is_dir():
        return []
    entries = [e for p in sorted(root.glob("**/*.yaml")) if (e := _read_entry(p, root)) is not None]
    referenced = {ref for e in entries for ref in e.references}
    return [e for e in entries if e.name not in referenced]


def resolve_problem_file(arg: str | Path, root: Path | None = None) -> Path:
    """The problem file ``arg`` names: the path itself when it exists (relative to the current
    directory), else the library file of that name (``.yaml`` optional).

    Raises ``ProblemFileNotFoundError`` naming ``arg`` and the nearest library names when
    neither exists.
    """
    root = LIBRARY if root is None else Path(root)
    path = Path(arg)
    if path.exists():
        return path
    if not path.is_absolute():
        rel = PurePosixPath(path.as_posix())
        for candidate in (root / rel, root / rel.with_suffix(rel.suffix or ".yaml")):
            if candidate.is_file():
                return candidate
    names = [e.name for e in library_problems(root)]
    text = path.as_posix()
    near = difflib.get_close_matches(text, names, n=3, cutoff=0.5)
    near += [n for n in names if PurePosixPath(n).stem == path.stem and n not in near]
    hint = ", ".join(near[:3]) if near else "motionkit list problems"
    raise ProblemFileNotFoundError(
        "problem file not found, neither here nor in the library",
        file=str(arg),
        expected=f"an existing YAML file or a library name (nearest: {hint})",
    )


@dataclass(frozen=True)
class CopiedLibrary:
    """What ``copy_library`` wrote: the problems and the files they refer to (absolute paths)."""

    problems: tuple[Path, ...]
    references: tuple[Path, ...]


def copy_library(
    dest: str | Path, patterns: list[str] | None = None, root: Path | None = None, overwrite: bool = False
) -> CopiedLibrary:
    """Copy the library's problems whose names match ``patterns`` (``fnmatch`` globs on the
    name, default all) into ``dest``, with every file they refer to, keeping the relative paths,
    so the copies load and solve as they are and can be edited.

    Raises ``FileExistsError`` (nothing written) when a target exists and not ``overwrite``,
    ``ValueError`` when a pattern matches no problem.
    """
    root = LIBRARY if root is None else Path(root)
    dest = Path(dest)
    entries = library_problems(root)
    chosen = entries
    if patterns:
        for pat in patterns:
            if not any(fnmatch.fnmatch(e.name, pat) for e in entries):
                raise ValueError(f"no library problem matches {pat!r} (see: motionkit list problems)")
        chosen = [e for e in entries if any(fnmatch.fnmatch(e.name, pat) for pat in patterns)]
    problems = [e.name for e in chosen]
    refs = sorted({r for e in chosen for r in e.references} - set(problems))
    targets = [dest / name for name in problems + refs]
    existing = [t for t in targets if t.exists()]
    if existing and not overwrite:
        raise FileExistsError(f"{existing[0]} exists ({len(existing)} of {len(targets)} targets); use --force")
    for name, target in zip(problems + refs, targets, strict=True):
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / name, target)
    return CopiedLibrary(
        tuple(t.resolve() for t in targets[: len(problems)]), tuple(t.resolve() for t in targets[len(problems) :])
    )
