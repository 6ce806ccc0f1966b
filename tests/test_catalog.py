"""The robot catalog: names, errors, parameters, caching without shared mutable state."""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.robots import (
    ArmModel,
    RobotParameterError,
    SerialChain,
    UnknownRobotError,
    list_robots,
    load_robot,
)

NAMES = ["panda", "planar2r", "planar3r", "puma560", "ur5"]


def test_list_robots():
    assert list_robots() == NAMES


def test_unknown_robot_lists_the_known_names():
    with pytest.raises(UnknownRobotError) as info:
        load_robot("kuka")
    assert isinstance(info.value, KeyError)
    message = str(info.value)
    assert "kuka" in message
    for name in NAMES:
        assert name in message


@pytest.mark.parametrize(
    ("name", "params", "match"),
    [
        ("puma560", {"l1": 1.0}, "unknown parameter"),
        ("planar2r", {"l3": 1.0}, "accepted: l1, l2"),
        ("planar2r", {"l1": "long"}, "must be a number"),
        ("planar2r", {"l1": -1.0}, "positive"),
        ("planar3r", {"lower": [0, 0]}, "3 numbers"),
        ("planar2r", {"lower": [1, 1], "upper": [0, 2]}, "below"),
        ("panda", {"finger_opening": 0.2}, r"\[0, 0.08\]"),
        ("planar2r", {"velocity": 0.0}, "positive"),
    ],
)
def test_bad_parameters_raise_typed_error(name, params, match):
    with pytest.raises(RobotParameterError, match=match):
        load_robot(name, **params)


@pytest.mark.parametrize("name", NAMES)
def test_every_model_is_complete(name):
    arm = load_robot(name)
    assert isinstance(arm, ArmModel) and arm.name == name
    assert arm.limits.dof == arm.dof == len(arm.home)
    assert arm.limits.within(arm.home)
    assert arm.limits.source
    assert arm.ee_frame
    assert arm.geometries
    names = {g.name for g in arm.geometries}
    assert len(names) == len(arm.geometries)
    for g in arm.geometries:
        assert 0 <= g.link < len(arm.link_names)
        assert g.offset.shape == (4, 4)
    for pair in arm.allowed_collisions:
        assert len(pair) == 2 and pair <= names
    assert arm.link_poses(arm.home).shape == (len(arm.link_names), 4, 4)


def test_planar_parameters_and_defaults():
    arm = load_robot("planar3r", l1=0.5, l2=0.4, l3=0.3)
    assert np.allclose(arm.fk(np.zeros(3))[:3, 3], [1.2, 0, 0])
    assert np.allclose(arm.limits.lower, -np.pi) and np.allclose(arm.limits.upper, np.pi)
    limited = load_robot("planar2r", lower=[-1, -2], upper=[1, 2])
    assert np.allclose(limited.limits.upper, [1, 2])
    assert np.allclose(load_robot("planar2r").fk(np.zeros(2))[:3, 3], [2.0, 0, 0])


def test_puma_limits_are_corkes_qlim():
    puma = load_robot("puma560")
    assert isinstance(puma, SerialChain)
    assert np.allclose(np.rad2deg(puma.limits.lower), [-160, -45, -225, -110, -100, -266])
    assert np.allclose(np.rad2deg(puma.limits.upper), [160, 225, 45, 170, 100, 266])
    assert puma.limits.within([0, np.pi / 2, -np.pi / 2, 0, 0, 0])  # Corke's "ready" pose qr
    assert "Corke" in puma.limits.source


def test_cached_models_cannot_be_corrupted():
    a = load_robot("puma560")
    b = load_robot("puma560")
    assert a is not b
    with pytest.raises(ValueError):
        a.home[0] = 1.0
    with pytest.raises(ValueError):
        a.limits.upper[0] = 10.0
    with pytest.raises(ValueError):
        a.geometries[0].offset[0, 3] = 5.0
    a.home = np.ones(6)  # rebinding changes the caller's own copy only
    assert np.allclose(load_robot("puma560").home, 0.0)


def test_cached_urdf_copies_have_their_own_pinocchio_model():
    a = load_robot("panda")
    a.pin_model.upperPositionLimit[0] = 0.0  # a caller scribbling on its pinocchio model
    assert a.pin_model.upperPositionLimit[0] == 0.0
    b = load_robot("panda")
    assert b.pin_model.upperPositionLimit[0] == pytest.approx(2.8973)
    assert b.pin_data is not a.pin_data
    with pytest.raises(ValueError):
        b.geometries[1].shape.vertices[0, 0] = 1.0


def test_parameterised_models_are_cached_per_parameters():
    assert load_robot("planar2r", l1=0.5).joints[0].a == 0.5
    assert load_robot("planar2r", l1=0.7).joints[0].a == 0.7


@pytest.mark.parametrize("name", NAMES)
def test_models_pickle_round_trip(name):
    """Models travel to worker processes: a pickled copy computes the same kinematics."""
    import pickle

    arm = load_robot(name)
    back = pickle.loads(pickle.dumps(arm))
    Q = arm.limits.sample(np.random.default_rng(0), 5)
    assert np.array_equal(back.fk_batch(Q), arm.fk_batch(Q))
    assert back.allowed_collisions == arm.allowed_collisions
    assert [g.name for g in back.geometries] == [g.name for g in arm.geometries]
