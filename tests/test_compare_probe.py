"""A tiny test-only problem kind (``probe``) and planners that behave well or badly on purpose.

Nothing is registered on import (so other tests never see these planners): call
``register()`` (the compare tests do it in a fixture, and pass ``"test_compare_probe:register"``
as a worker import so dask workers register them too) and ``unregister()`` afterwards.

Planners (all accept kind ``probe``):
- ``probe.ok``: deterministic; a straight 2-D path from the origin to ``target`` with
  ``points`` waypoints, each jittered by ``jitter`` * N(0, 1) from ``default_rng(seed)``;
  ``stats["cost"] = weight * path length``; optional ``sleep_s`` before answering.
- ``probe.raise``: raises ``RuntimeError("planted failure")``.
- ``probe.hang``: sleeps 1000 s, ignoring its time limit.
- ``probe.exit``: ``os._exit(3)`` without a result.
- ``probe.segfault``: dereferences a null pointer (SIGSEGV).
- ``probe.hog``: allocates ``mb`` MB of memory.
- ``probe.leak``: allocates ``mb`` MB and keeps it in a module-level list (a leak that outlives the run).
"""

from __future__ import annotations

import ctypes
import os
import time
from dataclasses import dataclass

import numpy as np
from motionkit.planners.registry import PlannerOptions, register_planner
from motionkit.planners.result import Result, Status, Validation
from motionkit.problems.kinds import Section, register_kind


class ProbeSection(Section):
    target: list[float]


@dataclass(frozen=True)
class ProbeProblem:
    target: np.ndarray


def build(section: ProbeSection, ctx) -> ProbeProblem:
    return ProbeProblem(target=np.asarray(section.target, dtype=float))


class OkOptions(PlannerOptions):
    weight: float = 1.0
    points: int = 5
    jitter: float = 0.01
    sleep_s: float = 0.0


class NoOptions(PlannerOptions):
    pass


class HogOptions(PlannerOptions):
    mb: float = 2000.0


def solve_ok(problem: ProbeProblem, options: OkOptions, seed: int, time_limit: float) -> Result:
    if options.sleep_s:
        time.sleep(options.sleep_s)
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, options.points)[:, None]
    path = s * problem.target[None, :]
    path[1:-1] += options.jitter * rng.standard_normal((options.points - 2, path.shape[1]))
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return Result(status=Status.SOLVED, planner="probe.ok", solution={"path": path},
                  validation=Validation(valid=True, collision_free=True, within_limits=True,
                                        checked_at="probe"),
                  stats={"cost": options.weight * length, "path_length": length})


def solve_raise(problem, options, seed, time_limit):
    raise RuntimeError("planted failure")


def solve_hang(problem, options, seed, time_limit):
    time.sleep(1000.0)
    raise AssertionError("unreachable: the executor kills this run")


def solve_exit(problem, options, seed, time_limit):
    os._exit(3)


def solve_segfault(problem, options, seed, time_limit):
    ctypes.string_at(0)
    raise AssertionError("unreachable: reading address 0 kills the process")


def solve_hog(problem, options: HogOptions, seed, time_limit):
    block = np.ones(int(options.mb * 2**20 / 8))
    return Result(status=Status.SOLVED, planner="probe.hog", stats={"sum": float(block.sum())},
                  validation=Validation(valid=True, checked_at="probe"))


_LEAKED: list = []


def solve_leak(problem, options: HogOptions, seed, time_limit):
    _LEAKED.append(np.ones(int(options.mb * 2**20 / 8)))
    return Result(status=Status.SOLVED, planner="probe.leak", stats={"held_mb": options.mb * len(_LEAKED)},
                  validation=Validation(valid=True, checked_at="probe"))


PLANNERS = {
    "probe.ok": (solve_ok, OkOptions),
    "probe.raise": (solve_raise, NoOptions),
    "probe.hang": (solve_hang, NoOptions),
    "probe.exit": (solve_exit, NoOptions),
    "probe.segfault": (solve_segfault, NoOptions),
    "probe.hog": (solve_hog, HogOptions),
    "probe.leak": (solve_leak, HogOptions),
}


def register() -> None:
    """Register kind ``probe`` and the probe planners (idempotent)."""
    register_kind("probe", ProbeSection, build, "test-only probe problems")
    for pid, (fn, opts) in PLANNERS.items():
        register_planner(pid, kinds=("probe",), options=opts, summary=f"test probe {pid}")(fn)


def unregister() -> None:
    """Remove what ``register`` added (private registries: test-only helper)."""
    from motionkit.planners import registry
    from motionkit.problems import kinds

    for pid in PLANNERS:
        registry._REGISTRY.pop(pid, None)
    kinds._KINDS.pop("probe", None)


PROBE_PLUGIN = "test_compare_probe:register"


def write_problem(folder, name: str, planners: list[dict], target=(1.0, 2.0), seed: int = 0,
                  time_limit: float = 5.0, expected: dict | None = None) -> str:
    """Write a probe problem file; returns its path."""
    import yaml

    data = {"format_version": 1, "name": name, "kind": "probe", "planners": planners,
            "time_limit": time_limit, "seed": seed, "probe": {"target": list(target)}}
    if expected is not None:
        data["expected"] = expected
    path = os.path.join(str(folder), f"{name}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(data, f)
    return path
