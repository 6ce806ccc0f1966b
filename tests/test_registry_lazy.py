"""``get_planner`` imports only the planner package of the id's prefix. Truth: ``sys.modules`` of a
fresh interpreter, and the full registry (every package imported) for the specs it returns."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from motionkit.planners.registry import UnknownPlannerError, get_planner, list_planners
from motionkit.problems.errors import UnknownPlannerIdError
from motionkit.problems.loader import resolve_planner

_FRESH = """
import json, sys
from motionkit.planners.registry import get_planner
spec = get_planner(sys.argv[1])
print(json.dumps({"id": spec.id, "fn": spec.fn.__module__ + "." + spec.fn.__qualname__,
                  "loaded": sorted(m for m in sys.modules if m.startswith("motionkit.planners."))}))
"""


def _fresh(planner_id: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _FRESH, planner_id], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_an_arm_planner_loads_no_other_planner_package():
    got = _fresh("arm.rrt_connect")
    spec = get_planner("arm.rrt_connect")
    assert got["fn"] == f"{spec.fn.__module__}.{spec.fn.__qualname__}"
    packages = {m.split(".")[2] for m in got["loaded"]}
    assert "arm" in packages
    assert not packages & {"mobile", "cspace"}, got["loaded"]


@pytest.mark.parametrize("prefix", ["ik", "traj", "cspace", "mobile", "arm"])
def test_each_prefix_finds_the_same_spec_as_the_full_registry(prefix):
    ids = [s.id for s in list_planners() if s.id.split(".")[0] == prefix]
    assert ids
    got = _fresh(ids[0])
    spec = get_planner(ids[0])
    assert got == {**got, "id": spec.id, "fn": f"{spec.fn.__module__}.{spec.fn.__qualname__}"}


def test_unknown_ids_still_name_every_planner():
    with pytest.raises(UnknownPlannerError, match="arm.rrt_connect"):
        get_planner("arm.no_such_planner")
    with pytest.raises(UnknownPlannerIdError) as err:
        resolve_planner("ik.nlp", "arm_plan")
    assert "arm.rrt_connect" in str(err.value.expected)
