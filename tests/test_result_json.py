"""The Result's JSON form: every number as the standard JSON the element-by-element rules give
(non-finite floats as strings), whatever array type carries it."""

from __future__ import annotations

import json
import math

import numpy as np
from motionkit.planners.result import Result, Status, to_jsonable


def element_by_element(value):
    """The reference: numpy values to Python ones one at a time, non-finite floats as strings."""
    if isinstance(value, np.ndarray | list | tuple):
        return [element_by_element(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def test_arrays_become_the_json_of_their_elements():
    rng = np.random.default_rng(0)
    arrays = [rng.normal(size=(50, 7)), np.array([1.5, np.inf, -np.inf, np.nan]), np.arange(6).reshape(2, 3),
              np.array([True, False]), np.zeros((0, 3)), rng.normal(size=4).astype(np.float32),
              np.array([[1, 2], [3, 4]], dtype=np.int32), np.array(["a", "b"]), np.array([[np.nan, 1.0]])]
    for a in arrays:
        got = json.dumps(to_jsonable(a), allow_nan=False)
        assert got == json.dumps(element_by_element(a), allow_nan=False), a


def test_a_result_with_a_long_trajectory_round_trips():
    t = np.linspace(0.0, 30.0, 3001)
    q = np.sin(t)[:, None] * np.ones(7)
    r = Result(status=Status.SOLVED, planner="x", solution={"times": t, "positions": q, "cost": np.float64(2.5)},
               stats={"bad": np.array([np.nan, 1.0])})
    back = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    np.testing.assert_array_equal(np.asarray(back["solution"]["positions"]), q)
    assert back["solution"]["cost"] == 2.5 and back["stats"]["bad"] == ["nan", 1.0]
