"""``motionkit regress``: solver regression baselines and the check against them.

A baseline (``problems/baselines/SUITE.json``, readable JSON, one entry per problem ×
planner × seed, key ``"PROBLEM | PLANNER | seed N"``) holds:

- ``status`` — must match, or be one of ``also_seen`` (other statuses the ``--update``
  passes saw for the same seed: a flaky run is recorded as such rather than failing at random);
  a run of a planner the suite lists as ``volatile`` (its answer depends on timing) may change
  status (also against the problem file's ``expected.status``: a warning), and is never held
  to a hash or to deterministic tolerances;
- ``figures`` — the key figures of ``compare.key_figures`` (``cost``, ``path_length``,
  ``duration_s``, ``n_solutions``) that the run has, each ``{value, abs_tol, rel_tol}``; a
  change is ``|now - value| > abs_tol + rel_tol * |value|``. Tolerances: for a deterministic
  run, its planner family's (``FAMILY_TOLERANCES``: derived from the solver's own tolerance,
  so that floating-point noise — another BLAS kernel, another CPU — passes and a changed
  answer does not); for a run whose solution differed between the ``--update`` passes,
  ``rel_tol = max(0.25, 3 × the largest relative spread seen)``; a figure the problem file
  states in ``expected.figures`` keeps the file's tolerance;
- ``solution_hash`` — SHA-256 (16 hex digits) of the solution with every number rounded to
  ``HASH_DECIMALS`` decimals, only for a deterministic run of a **bit-exact** family (its
  answer is a choice among grid cells, not a floating-point result), else null; and
  ``solution_signature`` (per solution field: count, mean, RMS, min, max of its numbers) for
  every deterministic run. A bit-exact run is a change when its hash differs and the signature
  moved beyond 1e-6 of a field's scale (rounding turns 1e-12 noise on a value next to a
  rounding boundary into another hash, which is not a change of the answer). Any other
  deterministic run is judged by its figures and its signature at the family's ``rel_tol``
  (counts of sampled fields may differ by 1 %: a duration 1e-9 longer can add a sample);
- ``time_ratio`` — solve time divided by the reference operation
  (``executor.reference_operation_s``) timed in the same process just before the solve.
  Timing is only warned about, never fails, and only beyond the noise of the same pass: a run
  is SLOWER when its ratio exceeds the baseline's by more than ``TIME_WARN_FACTOR`` times the
  pass's timing noise (``timing_noise``: the spread of the reference operation over the
  pass's runs and within each run). So is a run that now hits its time limit (``timeout``).

``--update`` writes the baseline file it read (``--baseline PATH``, default the suite's file
in the package's ``problems/baselines/``) and refuses a path inside an installed
(site-packages) package: bless into a source checkout, or pass ``--baseline``.

A run the baseline does not know (``NEW``: added since the last ``--update``) is a warning;
one the baseline has but the suite no longer runs (``MISSING``) is a change.

The problem file's own ``expected`` (status and figures: a ``stats`` entry, a key figure or
``solve_time_s``) is checked too, and a miss is a change like any other (``EXPECTED``);
``--update`` cannot bless it away — fix the solver or the file.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motionkit.planners.payloads import upgrade_signature_v1
from motionkit.problems.compare import (
    ArgumentParser,
    CompareInputError,
    Comparison,
    Suite,
    add_run_arguments,
    check_run_arguments,
    default_workers,
    key_figures,
    parse_args,
    resolve_inputs,
    run_comparison,
    write_json_atomic,
)
from motionkit.problems.executor import ExecutorConnectError, reference_operation_s

BASELINE_FORMAT = "motionkit-baseline/2"
"""Format 2: solution signatures keyed by the Result format-2 solution keys (docs/FORMATS.md §2).
A ``motionkit-baseline/1`` file is read with its signatures' fields renamed
(``payloads.upgrade_signature_v1``); ``--update`` writes format 2."""
HASH_DECIMALS = 6
DETERMINISTIC_TOL = {"abs_tol": 1e-9, "rel_tol": 1e-6}
NONDETERMINISTIC_MIN_REL_TOL = 0.25
TIME_WARN_FACTOR = 2.0  # slower than this many times the pass's own timing noise: a warning
TIME_WARN_MIN_S = 0.05  # runs faster than this are too noisy to warn about
SIGNATURE_COUNT_REL_TOL = 0.01  # sampled fields of a non-bit-exact run may gain or lose 1 % of samples


@dataclass(frozen=True)
class FamilyTolerance:
    """How the deterministic runs of one planner family are judged.

    ``rel_tol``/``abs_tol``: of every key figure and of the solution signature; ``bit_exact``:
    the solution is a choice among grid cells (exact by design), so its hash is kept;
    ``why``: where the tolerance comes from.
    """

    rel_tol: float
    abs_tol: float
    bit_exact: bool
    why: str


_CLOSED_FORM = FamilyTolerance(1e-9, 1e-9, False, "closed form: libm/BLAS rounding only (~1e-15 relative)")
_SEEDED_SEARCH = FamilyTolerance(
    1e-6, 1e-9, False, "seeded sampling search with float collision checks: the same samples on any "
    "machine; figures move only by FK/BLAS rounding (measured < 1e-9 across OpenBLAS kernels)")
_GRID = FamilyTolerance(1e-9, 1e-9, True, "search over grid cells: the answer is a set of cells, exact by design")
# Longest matching prefix of the planner id wins; ids outside every family: DEFAULT_FAMILY.
FAMILY_TOLERANCES: dict[str, FamilyTolerance] = {
    "ik.analytic": _CLOSED_FORM,
    "ik.path": FamilyTolerance(1e-9, 1e-9, False, "closed-form IK per pose, then a graph search over them"),
    "ik.numeric": FamilyTolerance(1e-5, 1e-6, False, "Levenberg–Marquardt stops at 1e-6 m / 1e-6 rad pose error"),
    "ik.nlp": FamilyTolerance(1e-6, 1e-8, False, "Ipopt tol 1e-10, constraint violation 1e-10"),
    "traj.cubic": _CLOSED_FORM,
    "traj.quintic": _CLOSED_FORM,
    "traj.lspb": _CLOSED_FORM,
    "traj.stop_at_vias": FamilyTolerance(1e-8, 1e-9, False, "Ruckig's closed-form profiles, roots polished to ~1e-12"),
    "traj.ruckig": FamilyTolerance(1e-8, 1e-9, False, "Ruckig's closed-form profiles, roots polished to ~1e-12"),
    "traj.toppra": FamilyTolerance(1e-6, 1e-9, False, "TOPP-RA's per-stage LPs (seidel) and a spline fit; "
                                   "the repair's bisection stops at 1e-6"),
    "traj.min_jerk": FamilyTolerance(1e-4, 1e-9, False, "the time search stops within time_tolerance "
                                     "(1e-4 relative) of the shortest feasible time; exact LP/QP otherwise"),
    "traj.min_time": FamilyTolerance(1e-5, 1e-9, False, "Ipopt tol 1e-8 on a multiple-shooting NLP"),
    "cspace.grid": _GRID,
    "mobile.wavefront": _GRID,
    "mobile.grid_cells": _GRID,
    "mobile.quadtree": _GRID,
    "mobile.casadi_smooth": FamilyTolerance(1e-6, 1e-9, False, "Ipopt (default tol 1e-8) on the smoothing NLP"),
    "mobile.potential": FamilyTolerance(1e-6, 1e-9, False, "fixed-step gradient descent: rounding accumulates "
                                        "over its steps"),
    "mobile.": FamilyTolerance(1e-6, 1e-9, False, "polygon geometry (shapely/GEOS) and float path lengths"),
    "mobile.ompl.": _SEEDED_SEARCH,
    "arm.": _SEEDED_SEARCH,
}
DEFAULT_FAMILY = FamilyTolerance(DETERMINISTIC_TOL["rel_tol"], DETERMINISTIC_TOL["abs_tol"], True,
                                 "unknown family (a plugin): held exactly, hash kept")


def family_tolerance(planner_id: str) -> FamilyTolerance:
    """The ``FAMILY_TOLERANCES`` entry of the longest prefix of ``planner_id`` (else ``DEFAULT_FAMILY``)."""
    best = max((p for p in FAMILY_TOLERANCES if planner_id.startswith(p)), key=len, default=None)
    return FAMILY_TOLERANCES[best] if best is not None else DEFAULT_FAMILY


def is_installed_location(path: Path) -> bool:
    """True when ``path`` lies inside a site-packages (or dist-packages) folder of this Python."""
    import site
    import sysconfig

    roots = {sysconfig.get_paths()[k] for k in ("purelib", "platlib")}
    roots |= set(site.getsitepackages()) | {site.getusersitepackages()}
    resolved = Path(path).resolve()
    for root in roots:
        try:
            resolved.relative_to(Path(root).resolve())
            return True
        except ValueError:
            continue
    return any(part in ("site-packages", "dist-packages") for part in resolved.parts)


def baselines_root() -> Path:
    """Folder of the baselines of the built-in suites inside the package."""
    return Path(__file__).resolve().parent / "baselines"


# ---------------------------------------------------------------------------------------------
# Hash, reference operation, entries


def _rounded(value: Any, decimals: int) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        r = round(value, decimals)
        return 0.0 if r == 0 else r  # one zero: -0.0 and 0.0 hash alike
    if isinstance(value, dict):
        return {str(k): _rounded(v, decimals) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple):
        return [_rounded(v, decimals) for v in value]
    return str(value)


def solution_hash(solution: dict[str, Any], decimals: int = HASH_DECIMALS) -> str:
    """SHA-256 (first 16 hex digits) of ``solution`` (JSON form) with numbers rounded to ``decimals``."""
    text = json.dumps(_rounded(solution or {}, decimals), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _numeric_leaves(value: Any, prefix: str, out: dict[str, list[float]]) -> None:
    if isinstance(value, bool):
        out.setdefault(prefix, []).append(float(value))
    elif isinstance(value, int | float):
        out.setdefault(prefix, []).append(float(value))
    elif isinstance(value, dict):
        for k in sorted(value, key=str):
            _numeric_leaves(value[k], f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(value, list | tuple):
        for v in value:
            _numeric_leaves(v, prefix, out)


def solution_signature(solution: dict[str, Any]) -> dict[str, list[float]]:
    """Per solution field (dotted path), the numbers it holds summarised as
    ``[count, mean, root-mean-square, min, max]`` — compared with a tolerance when the hash
    differs, so that 1e-9 noise on a value sitting at a rounding boundary is not a change."""
    leaves: dict[str, list[float]] = {}
    _numeric_leaves(solution or {}, "", leaves)
    out = {}
    for key, values in sorted(leaves.items()):
        finite = [v for v in values if math.isfinite(v)]
        if not finite:
            out[key] = [float(len(values)), 0.0, 0.0, 0.0, 0.0]
            continue
        n = len(finite)
        mean = math.fsum(finite) / n
        rms = math.sqrt(math.fsum(v * v for v in finite) / n)
        out[key] = [float(len(values)), mean, rms, min(finite), max(finite)]
    return out


def signature_difference(then: dict[str, list[float]], now: dict[str, list[float]],
                         rel_tol: float = 1e-6, count_rel_tol: float = 0.0) -> str | None:
    """The first field whose summary moved beyond ``rel_tol`` of its scale, or None.

    ``count_rel_tol``: a field's number count may change by that fraction (then only its
    min and max are compared: a sample more or less shifts the mean and RMS by ~1/count).
    """
    for key in sorted(set(then) | set(now)):
        a, b = then.get(key), now.get(key)
        if a is None or b is None:
            return f"{key} {'added' if a is None else 'removed'}"
        same_count = a[0] == b[0]
        if not same_count and abs(a[0] - b[0]) > count_rel_tol * max(a[0], b[0]):
            return f"{key}: {int(a[0])} -> {int(b[0])} numbers"
        scale = max(abs(a[3]), abs(a[4]), abs(a[2]), 1e-9)
        for name, x, y in zip(("mean", "rms", "min", "max"), a[1:], b[1:], strict=True):
            if (same_count or name in ("min", "max")) and abs(x - y) > rel_tol * scale:
                return f"{key} {name}: {x:.9g} -> {y:.9g}"
    return None


def solutions_agree(planner_id: str, then: dict[str, list[float]], now: dict[str, list[float]]) -> str | None:
    """None when two signatures of ``planner_id``'s solution agree within its family's tolerance,
    else the first difference."""
    fam = family_tolerance(planner_id)
    if fam.bit_exact:
        return signature_difference(then, now)
    return signature_difference(then, now, rel_tol=max(fam.rel_tol, 1e-6), count_rel_tol=SIGNATURE_COUNT_REL_TOL)


def timing_noise(observations: list[Observation]) -> float:
    """The timing noise of one pass (>= 1): the larger of the reference operation's spread over
    the pass's runs (90th / 10th percentile of their own timings) and the median spread within
    a run (max / min of its repeats). 1 when the pass timed nothing."""
    import statistics

    refs = sorted(o.reference_s for o in observations if o.reference_s)
    within = [o.reference_spread for o in observations if o.reference_spread]
    across = 1.0
    if len(refs) >= 3:
        q = statistics.quantiles(refs, n=10, method="inclusive")
        across = q[-1] / q[0]
    return max(1.0, across, statistics.median(within) if within else 1.0)


def entry_key(problem: str, planner: str, seed: Any) -> str:
    return f"{problem} | {planner} | seed {seed}"


@dataclass
class Observation:
    """One run seen by regress: its key, status, figures, hash and solve time."""

    key: str
    problem: str
    planner: str
    planner_id: str
    seed: Any
    status: str
    figures: dict[str, float | None]
    solution_hash: str
    solve_time_s: float
    signature: dict[str, list[float]] = field(default_factory=dict)
    expected: Any = None
    stats: dict[str, float] = field(default_factory=dict)
    reference_s: float | None = None  # the reference operation timed in the run's own process
    reference_spread: float | None = None  # max / min of those timings (noise of the moment)

    def time_ratio(self, fallback_reference_s: float) -> float:
        """Solve time over the reference operation (the run's own timing if it has one)."""
        return self.solve_time_s / (self.reference_s or fallback_reference_s)


def observe(comparison: Comparison) -> dict[str, Observation]:
    """Observations of every run of a comparison, by entry key."""
    out: dict[str, Observation] = {}
    loaded_by_ref = comparison.plan.problems
    for task in comparison.plan.tasks:
        rec = comparison.records.get(task.key)
        if rec is None:
            continue
        loaded = loaded_by_ref.get(task.problem)
        expected = None
        if loaded is not None and getattr(loaded, "expected", None) is not None:
            expected = loaded.expected.for_planner(task.planner_id)
        key = entry_key(task.problem_name, task.planner_label, task.seed)
        out[key] = Observation(
            key=key, problem=task.problem_name, planner=task.planner_label, planner_id=task.planner_id,
            seed=task.seed, status=rec.get("status", "error"),
            figures=key_figures(rec, getattr(loaded, "kind", "")),
            solution_hash=solution_hash(rec.get("solution") or {}),
            signature=solution_signature(rec.get("solution") or {}),
            solve_time_s=float(rec.get("solve_time_s") or 0.0), expected=expected,
            stats={k: float(v) for k, v in (rec.get("stats") or {}).items()
                   if isinstance(v, int | float) and not isinstance(v, bool)},
            reference_s=(rec.get("run") or {}).get("reference_s"),
            reference_spread=(rec.get("run") or {}).get("reference_spread"))
    return out


# ---------------------------------------------------------------------------------------------
# Baseline files


def make_baseline(suite: Suite, first: dict[str, Observation], others: list[dict[str, Observation]],
                  reference_s: float) -> dict[str, Any]:
    """The baseline document from passes over the suite: ``first`` gives the values, ``others``
    (further passes with the same seeds) decide what is deterministic and how far figures and
    statuses wander. A status seen in any pass is accepted later (``also_seen``)."""
    runs: dict[str, Any] = {}
    for key, obs in sorted(first.items()):
        again = [o[key] for o in others if key in o]
        volatile = obs.planner_id in suite.volatile or f"{obs.problem} | {obs.planner}" in suite.volatile
        fam = family_tolerance(obs.planner_id)
        deterministic = not volatile and len(again) == len(others) and bool(others) and all(
            a.status == obs.status and (a.solution_hash == obs.solution_hash
                                        or solutions_agree(obs.planner_id, obs.signature, a.signature) is None)
            for a in again)
        figures = {}
        for name, value in obs.figures.items():
            if value is None:
                continue
            if deterministic:
                tol = {"abs_tol": fam.abs_tol, "rel_tol": fam.rel_tol}
            else:
                seen = [a.figures.get(name) for a in again if a.figures.get(name) is not None]
                spread = max((abs(v - value) / max(abs(value), 1e-12) for v in seen), default=0.0)
                tol = {"abs_tol": DETERMINISTIC_TOL["abs_tol"],
                       "rel_tol": round(max(NONDETERMINISTIC_MIN_REL_TOL, 3.0 * spread), 6)}
            stated = obs.expected.figures.get(name) if obs.expected is not None else None
            if stated is not None and stated.value is not None:
                tol = {"abs_tol": stated.abs_tol or 0.0, "rel_tol": stated.rel_tol or 0.0}
            figures[name] = {"value": value, **tol}
        runs[key] = {
            "problem": obs.problem, "planner": obs.planner, "planner_id": obs.planner_id, "seed": obs.seed,
            "status": obs.status, "volatile": volatile,
            "also_seen": sorted({a.status for a in again} - {obs.status}), "deterministic": deterministic,
            "bit_exact": fam.bit_exact,
            "solution_hash": obs.solution_hash if deterministic and fam.bit_exact else None,
            "solution_signature": obs.signature if deterministic else None,
            "figures": figures, "time_ratio": round(obs.time_ratio(reference_s), 3),
        }
    return {
        "format": BASELINE_FORMAT,
        "suite": suite.name,
        "updated": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "hash_decimals": HASH_DECIMALS,
        "reference_operation_s": reference_s,
        "runs": runs,
    }


def read_baseline(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise CompareInputError(f"cannot read baseline {path}: {exc.strerror}") from None
    except ValueError as exc:
        raise CompareInputError(f"baseline {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("format") not in (BASELINE_FORMAT, "motionkit-baseline/1") \
            or "runs" not in data:
        raise CompareInputError(f"baseline {path} is not a {BASELINE_FORMAT} (or motionkit-baseline/1) file")
    if data["format"] == "motionkit-baseline/1":
        for run in data["runs"].values():
            if run.get("solution_signature"):
                run["solution_signature"] = upgrade_signature_v1(run["solution_signature"])
        data["format"] = BASELINE_FORMAT
    return data


# ---------------------------------------------------------------------------------------------
# Comparing


@dataclass
class Change:
    """A difference: ``kind`` is CHANGED, MISSING or EXPECTED (failures), NEW, SLOWER, TIMEOUT or
    VOLATILE (warnings)."""

    kind: str
    key: str
    figure: str
    baseline: str
    now: str
    note: str = ""


@dataclass
class RegressReport:
    changes: list[Change] = field(default_factory=list)
    warnings: list[Change] = field(default_factory=list)
    checked: int = 0
    timing_noise: float = 1.0  # the pass's timing noise (``timing_noise``) the SLOWER test allowed for

    @property
    def ok(self) -> bool:
        return not self.changes


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def check_expected(obs: Observation) -> list[Change]:
    """Misses of the problem file's own ``expected`` status and figures."""
    exp = obs.expected
    if exp is None:
        return []
    out = []
    if exp.status is not None and exp.status != obs.status:
        kind = "TIMEOUT" if obs.status == "timeout" else "EXPECTED"
        out.append(Change(kind, obs.key, "status", exp.status, obs.status, "problem file"))
        if kind == "TIMEOUT":
            return out
    for name, spec in exp.figures.items():
        # a stated figure is a stats entry, a key figure, or solve_time_s
        now = obs.solve_time_s if name == "solve_time_s" else obs.stats.get(name, obs.figures.get(name))
        if now is None:
            out.append(Change("EXPECTED", obs.key, name, "stated", "absent", "problem file"))
            continue
        bad = False
        if spec.value is not None:
            bad = abs(now - spec.value) > (spec.abs_tol or 0.0) + (spec.rel_tol or 0.0) * abs(spec.value)
        if spec.min is not None and now < spec.min or spec.max is not None and now > spec.max:
            bad = True
        if bad:
            stated = _fmt(spec.value) if spec.value is not None else f"[{_fmt(spec.min)}, {_fmt(spec.max)}]"
            out.append(Change("EXPECTED", obs.key, name, stated, _fmt(now), "problem file"))
    return out


def compare_to_baseline(baseline: dict[str, Any], now: dict[str, Observation], reference_s: float,
                        check_missing: bool = True) -> RegressReport:
    """Every change beyond tolerance (and the timing warnings) of ``now`` against ``baseline``."""
    report = RegressReport()
    runs = baseline.get("runs", {})
    noise = timing_noise(list(now.values()))
    report.timing_noise = noise
    for key, obs in now.items():
        report.checked += 1
        base = runs.get(key)
        for change in check_expected(obs):
            if change.kind == "EXPECTED" and change.figure == "status" and base is not None and base.get("volatile"):
                # a timing-dependent run may change status (suite: volatile); the file's wish warns
                change.kind = "VOLATILE"
            (report.warnings if change.kind in ("TIMEOUT", "VOLATILE") else report.changes).append(change)
        if base is None:
            # nothing to regress against yet (a problem or planner added since the last --update)
            report.warnings.append(Change("NEW", key, "status", "-", obs.status, "no baseline yet (--update)"))
            continue
        if obs.status != base["status"]:
            if obs.status == "timeout":
                # ran out of time: a timing regression (or a busy machine), which only warns
                report.warnings.append(Change("TIMEOUT", key, "status", base["status"], obs.status,
                                              "hit its time limit (timing only warns)"))
            elif base.get("volatile"):
                report.warnings.append(Change("VOLATILE", key, "status", base["status"], obs.status,
                                              "timing-dependent planner (suite: volatile)"))
            elif obs.status not in base.get("also_seen", ()):
                report.changes.append(Change("CHANGED", key, "status", base["status"], obs.status))
            continue  # figures and hash belong to the baseline's status
        for name, spec in (base.get("figures") or {}).items():
            value = obs.figures.get(name)
            if value is None:
                report.changes.append(Change("CHANGED", key, name, _fmt(spec["value"]), "absent"))
                continue
            tol = spec.get("abs_tol", 0.0) + spec.get("rel_tol", 0.0) * abs(spec["value"])
            if abs(value - spec["value"]) > tol:
                report.changes.append(Change("CHANGED", key, name, _fmt(spec["value"]), _fmt(value),
                                             f"tolerance {tol:.3g}"))
        for name, value in obs.figures.items():
            if value is not None and name not in (base.get("figures") or {}):
                report.changes.append(Change("CHANGED", key, name, "absent", _fmt(value)))
        if base.get("solution_hash") and base["solution_hash"] != obs.solution_hash:
            moved = signature_difference(base.get("solution_signature") or {}, obs.signature)
            if moved is not None or not base.get("solution_signature"):
                report.changes.append(Change("CHANGED", key, "solution_hash", base["solution_hash"],
                                             obs.solution_hash, f"solution differs: {moved}"))
        elif not base.get("solution_hash") and base.get("deterministic") and base.get("solution_signature"):
            moved = solutions_agree(obs.planner_id, base["solution_signature"], obs.signature)
            if moved is not None:
                report.changes.append(Change("CHANGED", key, "solution", "signature", "moved",
                                             f"solution differs beyond the family tolerance: {moved}"))
        ratio_then = base.get("time_ratio")
        ratio_now = obs.time_ratio(reference_s)
        slower = ratio_then and ratio_now > TIME_WARN_FACTOR * noise * ratio_then
        if slower and obs.solve_time_s > TIME_WARN_MIN_S:
            note = (f"x{ratio_now / ratio_then:.1f} (solve time / reference operation; "
                    f"timing noise of this pass x{noise:.2f})")
            report.warnings.append(Change("SLOWER", key, "time_ratio", _fmt(ratio_then), _fmt(ratio_now),
                                          note))
    if check_missing:
        for key in sorted(set(runs) - set(now)):
            report.changes.append(Change("MISSING", key, "status", runs[key]["status"], "-", "not run now"))
    return report


def format_changes(items: list[Change]) -> str:
    """An aligned table: kind, run, figure, baseline, now, note."""
    if not items:
        return ""
    rows = [("", "run", "figure", "baseline", "now", "")] + [
        (c.kind, c.key, c.figure, c.baseline, c.now, c.note) for c in items]
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    return "\n".join("  ".join(r[i].ljust(widths[i]) for i in range(5)) + "  " + r[5] for r in rows).rstrip()


# ---------------------------------------------------------------------------------------------
# Running


@dataclass
class RegressOutcome:
    report: RegressReport
    baseline_path: Path
    updated: bool = False
    previous: RegressReport | None = None


def run_regress(suite: Suite, baseline_path: Path, *, update: bool = False, out_dir: Path | None = None,
                update_passes: int = 3, **run_options: Any) -> RegressOutcome:
    """Run ``suite`` and compare with (or, with ``update``, rewrite) the baseline file.

    ``run_options`` go to ``compare.run_comparison`` (planners, repeat, seed, time_limit,
    workers, dask, imports, progress, ...). Runs go to ``out_dir`` (default: a temporary folder,
    removed afterwards), always computed afresh. ``update`` runs the suite ``update_passes``
    times, alternating 1 and 2 local workers after the first pass so that results which depend
    on timing (time-budgeted searches) show up as not deterministic.
    """
    baseline_path = Path(baseline_path)
    if not update and not baseline_path.is_file():
        raise CompareInputError(f"no baseline at {baseline_path}; create it with --update")
    if update and is_installed_location(baseline_path):
        raise CompareInputError(f"--update would write {baseline_path}, inside an installed package; "
                                "run it from a source checkout (pip install -e) or pass --baseline PATH")
    run_options.setdefault("report", False)
    run_options.setdefault("time_reference", True)
    tmp = Path(tempfile.mkdtemp(prefix="motionkit-regress-"))
    try:
        first_dir = Path(out_dir) if out_dir is not None else tmp / "run1"
        if first_dir.exists() and any((first_dir / "runs").glob("*.json")):
            raise CompareInputError(f"{first_dir} already holds runs; regress needs a fresh folder")
        ref_before = reference_operation_s()
        first = observe(run_comparison(suite, first_dir, **run_options))
        reference_s = min(ref_before, reference_operation_s())
        if not update:
            report = compare_to_baseline(read_baseline(baseline_path), first, reference_s)
            return RegressOutcome(report=report, baseline_path=baseline_path)
        others = []
        for k in range(1, max(1, update_passes)):
            options = dict(run_options)
            if not options.get("dask"):
                options["workers"] = 1 if k % 2 else 2
            others.append(observe(run_comparison(suite, tmp / f"run{k + 1}", **options)))
        previous = None
        if baseline_path.is_file():
            previous = compare_to_baseline(read_baseline(baseline_path), first, reference_s)
            previous.changes = [c for c in previous.changes if c.kind != "EXPECTED"]
        document = make_baseline(suite, first, others, reference_s)
        write_json_atomic(baseline_path, document)
        # The written baseline must accept the run it came from.
        report = compare_to_baseline(document, first, reference_s)
        report.changes = [c for c in report.changes if c.kind == "EXPECTED"]
        return RegressOutcome(report=report, baseline_path=baseline_path, updated=True, previous=previous)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def default_baseline_path(suite: Suite) -> Path:
    return baselines_root() / f"{suite.name}.json"


def cli_main(argv: list[str] | None = None) -> int:
    """``motionkit regress``: 0 no change beyond tolerance, 1 changes, 2 bad input."""
    p = ArgumentParser(prog="motionkit regress", description="Run a suite and compare every "
                                "run with its regression baseline (or bless a new baseline with --update).")
    p.add_argument("inputs", nargs="+", metavar="SUITE_OR_FILES")
    p.add_argument("--update", action="store_true",
                   help="write the baseline from this run (shows what changed)")
    p.add_argument("--baseline", type=Path, default=None,
                   help="baseline file to read and, with --update, to write (default: "
                        "problems/baselines/SUITE.json in the package; never written inside site-packages)")
    p.add_argument("--out", type=Path, default=None, help="keep the runs in this (fresh) folder")
    p.add_argument("--update-passes", type=int, default=3,
                   help="with --update: passes over the suite that decide what is deterministic (>= 2)")
    add_run_arguments(p)
    try:
        args = parse_args(p, argv)
        if isinstance(args, int):
            return args
        check_run_arguments(args)
        if args.update_passes < 2:
            raise CompareInputError(f"--update-passes must be >= 2, got {args.update_passes}")
        suite = resolve_inputs(args.inputs)
        path = args.baseline or default_baseline_path(suite)
        workers = args.workers or default_workers(args.dask)
        outcome = run_regress(
            suite, path, update=args.update, out_dir=args.out, update_passes=args.update_passes,
            planners=args.planners, repeat=args.repeat,
            seed=args.seed, time_limit=args.time_limit, workers=workers, dask=args.dask, grace_s=args.grace,
            memory_limit_mb=args.memory_limit, imports=tuple(args.imports), progress=not args.quiet,
            runs_per_worker=args.runs_per_worker)
    except (CompareInputError, ExecutorConnectError) as exc:
        print(f"motionkit regress: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("motionkit regress: interrupted", file=sys.stderr)
        return 1
    report = outcome.report
    if outcome.updated:
        prev = outcome.previous
        if prev is None:
            print(f"new baseline {outcome.baseline_path}: {report.checked} runs")
        elif prev.changes:
            print(f"updated {outcome.baseline_path}; changes blessed:")
            print(format_changes(prev.changes))
        new = [c for c in (prev.warnings if prev is not None else []) if c.kind == "NEW"]
        if new:
            print(f"{len(new)} new run(s) recorded: " + ", ".join(c.key for c in new))
        else:
            print(f"updated {outcome.baseline_path}: no change beyond tolerance ({report.checked} runs)")
    if report.warnings and not outcome.updated:
        print("warnings (not failures):")
        print(format_changes(report.warnings))
    if report.changes:
        print(f"{len(report.changes)} change(s) beyond tolerance in {report.checked} runs:")
        print(format_changes(report.changes))
        return 1
    if not outcome.updated:
        print(f"regress: {report.checked} runs match {outcome.baseline_path}")
    return 0
