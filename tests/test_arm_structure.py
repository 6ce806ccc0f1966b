"""The arm pipeline's structure: short functions, and options that a planner reads or refuses.

Truths: the source's own syntax tree (function lengths), and the list, written here by hand from
what each planner's code reads, of options each arm planner must refuse; refusal is checked both
through the registry (``get_planner(id).options``) and through ``load_problem`` on a temporary
problem file (a typed ``UnknownOptionError`` naming the dotted field).
"""

from __future__ import annotations

import ast
import typing
from pathlib import Path

import pytest
from annotated_types import Ge, Gt, Le, Lt
from motionkit.planners.registry import get_planner, list_planners
from motionkit.problems import errors as E
from motionkit.problems.loader import load_problem
from pydantic import BaseModel, ValidationError

ARM = Path(__file__).resolve().parents[1] / "planners" / "arm"
OMPL = ["arm.ompl.rrt_connect", "arm.ompl.rrt_star", "arm.ompl.informed_rrt_star", "arm.ompl.bit_star",
        "arm.ompl.prm_star", "arm.ompl.kpiece1", "arm.ompl.fmt", "arm.ompl.aorrtc"]
ARM_PLANNERS = ["arm.rrt_connect", *OMPL, "arm.ompl.rrt_connect_naive", "arm.trajopt"]

# Options each planner does not read, as (planner, options): only RRT-Connect counts iterations;
# the baseline has no repair time cap; trajectory optimization has no search checker, shortcutting
# or time parameterization; flat pre-sectioned names are refused everywhere.
NOT_READ = [
    *[(p, {"search": {"sphere_first_iterations": 64}}) for p in OMPL + ["arm.ompl.rrt_connect_naive"]],
    *[(p, {"search": {"restart_iterations": 100}}) for p in OMPL + ["arm.ompl.rrt_connect_naive"]],
    ("arm.ompl.rrt_connect", {"search": {"improve_time_s": 0.1}}),
    ("arm.ompl.kpiece1", {"search": {"rewire_factor": 1.2}}),
    ("arm.ompl.fmt", {"search": {"goal_bias": 0.1}}),
    ("arm.ompl.rrt_connect_naive", {"search": {"repair_time_s": 0.1}}),
    ("arm.rrt_connect", {"search": {"repair_time_s": 0.1}}),
    ("arm.rrt_connect", {"search": {"num_samples": 100}}),
    ("arm.trajopt", {"checker": {"kind": "fcl"}}),
    ("arm.trajopt", {"simplify": {"method": "none"}}),
    ("arm.trajopt", {"timing": {"enabled": False}}),
    ("arm.trajopt", {"validation": {"max_attempts": 3}}),
    *[(p, {"range": 1.0}) for p in ARM_PLANNERS],
    *[(p, {"edge_resolution_m": 0.02}) for p in ARM_PLANNERS],
]


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def test_no_function_in_planners_arm_is_longer_than_60_lines():
    long = []
    for path in sorted(ARM.glob("*.py")):
        for fn in _functions(ast.parse(path.read_text(), filename=str(path))):
            lines = fn.end_lineno - fn.lineno + 1
            if lines > 60:
                long.append(f"{path.name}:{fn.lineno} {fn.name} ({lines} lines)")
    assert not long, long


def test_the_arm_planners_are_the_ones_listed_here():
    assert sorted(s.id for s in list_planners("arm_plan")) == sorted(ARM_PLANNERS)


@pytest.mark.parametrize(("planner", "options"), NOT_READ)
def test_an_option_a_planner_does_not_read_is_refused_by_its_options_model(planner, options):
    with pytest.raises(ValidationError, match="Extra inputs are not permitted|belongs in the section"):
        get_planner(planner).options(**options)


def test_a_flat_option_is_refused_with_the_section_it_belongs_in(tmp_path):
    with pytest.raises(E.UnknownOptionError, match="belongs in the section 'search'") as info:
        load_problem(_problem_file(tmp_path, "arm.rrt_connect", {"range": 0.5}))
    assert info.value.field == "planners[0].options.range"
    with pytest.raises(E.UnknownOptionError, match="belongs in the section 'checker'"):
        load_problem(_problem_file(tmp_path, "arm.ompl.rrt_connect", {"edge_resolution_m": 0.02}))
    # An option no section of the planner has gets no such hint.
    with pytest.raises(E.UnknownOptionError) as info:
        load_problem(_problem_file(tmp_path, "arm.trajopt", {"edge_resolution_m": 0.02}))
    assert "belongs" not in str(info.value)


def _problem_file(tmp_path: Path, planner: str, options: dict) -> Path:
    import yaml

    text = {
        "format_version": 1, "name": "arm_options_check", "kind": "arm_plan", "robot": "planar2r",
        "planners": [{"id": planner, "options": options}], "time_limit": 1.0, "seed": 0,
        "arm_plan": {"start": [-0.3, 0.3], "goal": [0.9, -0.6]},
    }
    path = tmp_path / "problem.yaml"
    path.write_text(yaml.safe_dump(text))
    return path


def _first_unknown(model: type[BaseModel], options: dict) -> str:
    """The dotted path of the (single-key) ``options`` down to the first key ``model`` does not define."""
    key, value = next(iter(options.items()))
    if key not in model.model_fields:
        return key
    return f"{key}.{_first_unknown(model.model_fields[key].annotation, value)}"


@pytest.mark.parametrize(("planner", "options"), NOT_READ)
def test_an_option_a_planner_does_not_read_is_refused_at_load(tmp_path, planner, options):
    with pytest.raises(E.UnknownOptionError) as info:
        load_problem(_problem_file(tmp_path, planner, options))
    assert info.value.field == f"planners[0].options.{_first_unknown(get_planner(planner).options, options)}"


@pytest.mark.parametrize("planner", ARM_PLANNERS)
def test_each_arm_planner_accepts_its_defaults_and_every_section_it_reads(tmp_path, planner):
    spec = get_planner(planner)
    defaults = spec.options().model_dump()
    # Every section given back as it was dumped is accepted, at load too.
    assert spec.options(**defaults).model_dump() == defaults
    load_problem(_problem_file(tmp_path, planner, defaults))


def test_the_warm_start_planners_options_are_checked_with_trajopts():
    spec = get_planner("arm.trajopt")
    with pytest.raises(ValidationError, match="Extra inputs"):
        spec.options(warm_start={"options": {"search": {"bogus": 1}}})
    with pytest.raises(ValidationError, match="unknown planner"):
        spec.options(warm_start={"planner": "arm.nope"})
    with pytest.raises(ValidationError, match="does not plan arm_plan"):
        spec.options(warm_start={"planner": "ik.numeric"})
    # The straight-line warm start reads no planner, so none is checked.
    assert spec.options(warm_start={"initial": "straight", "planner": "arm.nope"}).warm_start.initial == "straight"
    # Spheres warm starts plan with the optimization's clearance unless told otherwise.
    opts = spec.options(search={"margin_m": 0.05, "sphere_slack_m": 0.01})
    assert opts.warm_start_options().checker.inflate_m == pytest.approx(0.06)


def _numeric(annotation) -> bool:
    args = typing.get_args(annotation) or (annotation,)
    return any(a in (int, float) for a in args) and bool not in args


def _sections(model: type[BaseModel], prefix: str = ""):
    for name, info in model.model_fields.items():
        yield f"{prefix}{name}", info
        ann = info.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            yield from _sections(ann, f"{prefix}{name}.")


@pytest.mark.parametrize("planner", ARM_PLANNERS)
def test_every_arm_planner_option_is_documented_and_numbers_are_bounded(planner):
    undocumented, unbounded = [], []
    for name, info in _sections(get_planner(planner).options):
        if not (info.description or "").strip():
            undocumented.append(name)
        if _numeric(info.annotation) and not any(isinstance(m, Ge | Gt | Le | Lt) for m in info.metadata):
            unbounded.append(name)
    assert not undocumented and not unbounded, (undocumented, unbounded)


@pytest.mark.parametrize("planner", ARM_PLANNERS)
def test_every_nested_number_is_strict_and_finite(planner):
    """A section's numbers refuse a string, a boolean and NaN, as top-level planner options do."""
    model = get_planner(planner).options
    checked = 0
    for name, info in _sections(model):
        if "." not in name or not _numeric(info.annotation):
            continue
        section, field = name.split(".", 1)
        if "." in field:
            continue
        for bad in ("1", True, float("nan")):
            with pytest.raises(ValidationError):
                model(**{section: {field: bad}})
        checked += 1
    assert checked > 0
