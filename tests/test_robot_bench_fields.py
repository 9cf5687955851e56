"""Robot-file fields of issue 12: optional joint bench effects, controller.delay_samples and
derivative_filter_hz -- defaults, round trip, and one-line errors naming the field."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

import fltune
from fltune.errors import InputError
from fltune.fileio import read_yaml
from fltune.robot import robot_from_dict

RECIPES = Path(fltune.__file__).parent / "recipes"


def _paper():
    return read_yaml(RECIPES / "paper-al-beam.yaml")


def test_defaults_when_absent():
    d = _paper()
    for k in ("current_loop_bandwidth_hz", "static_friction", "stribeck_velocity", "end_stop_stiffness",
              "end_stop_damping"):
        d["joint"].pop(k)
    d["controller"].pop("delay_samples")
    r = robot_from_dict(d)
    j = r.joint
    assert (j.current_loop_bandwidth_hz, j.static_friction_nm, j.backlash_rad, j.supply_voltage_v) == \
        (None, None, None, None)
    assert r.controller.delay_samples == 1 and r.controller.derivative_filter_hz is None
    assert "delay_samples" not in r.to_dict()["controller"]      # default left out: hashes unchanged


@pytest.mark.parametrize("recipe", ["paper-al-beam", "carbon-tube-heavy", "steel-strip-long"])
def test_round_trip(recipe):
    r = robot_from_dict(read_yaml(RECIPES / f"{recipe}.yaml"))
    assert robot_from_dict(r.to_dict()) == r


@pytest.mark.parametrize("where, key, value, expect", [
    ("controller", "delay_samples", -1, "controller.delay_samples"),
    ("controller", "delay_samples", 1.5, "controller.delay_samples"),
    ("controller", "delay_samples", True, "controller.delay_samples"),
    ("controller", "derivative_filter_hz", 600.0, "controller.derivative_filter_hz"),
    ("controller", "derivative_filter_hz", -5.0, "controller.derivative_filter_hz"),
    ("joint", "current_loop_bandwidth_hz", 0.0, "joint.current_loop_bandwidth_hz"),
    ("joint", "backlash_rad", -0.01, "joint.backlash_rad"),
    ("joint", "end_stop_stiffness", 0.0, "joint.end_stop_stiffness"),
    ("joint", "supply_voltage", 24.0, "joint.supply_voltage"),      # without resistance
])
def test_bad_values_name_the_field(where, key, value, expect):
    d = copy.deepcopy(_paper())
    d[where][key] = value
    with pytest.raises(InputError) as ei:
        robot_from_dict(d, "r.yaml")
    assert expect in str(ei.value) and "\n" not in str(ei.value)


def test_stribeck_velocity_needs_static_friction():
    d = _paper()
    d["joint"].pop("static_friction")
    with pytest.raises(InputError, match="joint.stribeck_velocity"):
        robot_from_dict(d)
