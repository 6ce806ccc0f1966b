"""Settings of the arm planners, one pydantic model per concern.

Every arm planner's options are a ``PlannerOptions`` with one nested section per concern it
reads: ``search`` (the planner's own search settings, defined beside each planner), ``checker``
(the collision test the search and the shortcutting use, and how finely edges are sampled),
``simplify`` (shortcutting), ``validation`` (the final FCL validation and the repairs a failed
one leads to) and ``timing`` (time parameterization). A planner that does not read a concern has
no section for it, so an option it would ignore is an unknown key, rejected where the options
are validated (``load_problem`` for a problem file, ``get_planner(id).options(**...)``).

In a problem file::

    planners:
      - id: arm.rrt_connect
        options: {search: {range: 0.8}, checker: {kind: fcl}, timing: {enabled: false}}
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from ..registry import PlannerOptions


class Settings(BaseModel):
    """Base of one concern's settings: immutable, unknown keys rejected."""

    # Strict and finite as every planner option (registry.PlannerOptions): "16" is no integer,
    # true no number, .nan no bound.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class CheckerSettings(Settings):
    """The collision test of the search and the shortcutting (the final validation is always FCL)."""

    kind: Literal["spheres", "spheres_fcl", "fcl"] = Field(
        "spheres_fcl", description="spheres screening + FCL deciding what they flag; spheres alone; or FCL")
    sphere_cover: Literal["standard", "fine", "tight"] = Field(
        "fine", description="sphere cover of the robot's meshes (spheres.MESH_COVERS; fine: fewer false contacts "
        "than standard; tight: fewer still, about 2.3 times the spheres)")
    inflate_m: float = Field(
        0.0, ge=0.0, description="grow the robot's spheres by this much (m) for a clearance; kind spheres only")
    edge_resolution_m: float = Field(
        0.05, gt=0.0, description="largest motion of any robot point between checked edge samples (m)")
    swept_edges: bool = Field(
        True, description="screen whole edges with spheres grown by half the motion between samples")


class SimplifySettings(Settings):
    """Shortcutting of the raw search path, on the search's checker."""

    method: Literal["shortcut", "none"] = Field("shortcut", description="our batched shortcutter, or none")
    rounds: int = Field(12, ge=0, description="rounds of random shortcuts")
    candidates: int = Field(8, ge=1, description="random shortcuts tried per round, checked in one call")
    time_s: float | None = Field(
        None, gt=0.0, description="time cap of the shortcutting (s; None: only the run's limit; machine-dependent)")


class ValidationSettings(Settings):
    """The final FCL validation (discrete + continuous) and the repairs a failed one starts."""

    eps_m: float = Field(0.005, gt=0.0, description="resolution of the final FCL validation (m)")
    max_attempts: int = Field(16, ge=1, description="searches and segment repairs tried in all")


class TimingSettings(Settings):
    """Time parameterization of the validated path (TOPP-RA, or trapezoids per segment)."""

    enabled: bool = Field(True, description="add a validated timed trajectory to the solution")
    period_s: float = Field(0.01, gt=0.0, description="sampling period of the timed trajectory (s)")


class SectionedOptions(PlannerOptions):
    """Planner options made of sections: a key given at the top level that belongs in a section is
    refused with a message naming the section (options before the sections were flat)."""

    @model_validator(mode="before")
    @classmethod
    def _key_in_its_section(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        for key in data:
            if key in cls.model_fields:
                continue
            homes = [name for name, info in cls.model_fields.items()
                     if isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel)
                     and key in info.annotation.model_fields]
            if homes:
                raise PydanticCustomError(
                    "extra_forbidden", "unknown key '{key}': it belongs in the section '{home}' ({home}.{key})",
                    {"key": key, "home": homes[0], "field": key})
        return data


class ArmPlannerOptions(SectionedOptions):
    """The concerns every sampling-based arm planner reads; ``search`` is added per planner."""

    checker: CheckerSettings = Field(default_factory=CheckerSettings, description="the search's collision test")
    simplify: SimplifySettings = Field(default_factory=SimplifySettings, description="shortcutting")
    validation: ValidationSettings = Field(default_factory=ValidationSettings,
                                           description="final FCL validation and repairs")
    timing: TimingSettings = Field(default_factory=TimingSettings, description="time parameterization")
