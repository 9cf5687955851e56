"""Robot description: every validation rule raises a one-line InputError naming field and value.

Budget (all tests/test_robot_*.py together): 40 s on an idle machine; this module takes ~1 s.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from fltune.errors import InputError
from fltune.fileio import read_yaml
from fltune.robot import load_robot, robot_from_dict

RECIPES = Path(__file__).resolve().parents[1] / "recipes"
BASE = read_yaml(RECIPES / "paper-al-beam.yaml")
class _Delete:
    """Sentinel: delete the key (stable repr so that pytest-xdist workers collect the same ids)."""

    def __repr__(self):
        return "<deleted>"


_DELETE = _Delete()


def _mutated(path: str, value) -> dict:
    d = copy.deepcopy(BASE)
    node = d
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[k]
    if value is _DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return d


def _error(path: str, value) -> InputError:
    with pytest.raises(InputError) as info:
        robot_from_dict(_mutated(path, value), "robot.yaml")
    return info.value


def test_message_format_of_the_issue():
    err = _error("link.section.thickness", -0.003)
    assert str(err) == "robot.yaml: link.section.thickness: must be a positive length in m, got -0.003"
    assert err.field == "link.section.thickness" and err.source == "robot.yaml"


# (field set, bad value, field named in the error, text that must appear)
CASES = [
    # lengths: type, finite, positive
    ("link.length", -0.5, "link.length", "-0.5"),
    ("link.length", 0, "link.length", "got 0"),
    ("link.length", float("nan"), "link.length", "nan"),
    ("link.length", float("inf"), "link.length", "inf"),
    ("link.length", True, "link.length", "got true"),
    ("link.length", "long", "link.length", "'long'"),
    ("link.length", [0.5], "link.length", "[0.5]"),
    ("link.length", {"a": 1}, "link.length", "{'a': 1}"),
    ("link.length", "5 kg", "link.length", "unknown unit"),
    ("link.section.width", 0.0, "link.section.width", "positive length"),
    ("link.section.shape", "square", "link.section.shape", "'square'"),
    ("link.section.shape", "tube", "link.section.width", "unknown key for shape tube"),
    ("link.section", {"shape": "tube", "outer_diameter": 0.02}, "link.section.wall_thickness",
     "required"),
    ("link.section", {"shape": "tube", "outer_diameter": 0.02, "wall_thickness": 0.01},
     "link.section.wall_thickness", "half the outer diameter"),
    ("link.section", {"shape": "tube", "outer_diameter": 0.02, "wall_thickness": -0.001},
     "link.section.wall_thickness", "-0.001"),
    ("link.section", {"shape": "explicit", "area": 1e-5, "second_moment": 0, "outer_fiber": 1e-3},
     "link.section.second_moment", "positive second moment"),
    ("link.section", {"shape": "explicit", "area": 1e-5, "second_moment": 1e-11},
     "link.section.outer_fiber", "required"),
    ("link.section", {"width": 0.01}, "link.section.thickness", "required"),
    ("link.section", {"width": 0.01, "outer_diameter": 0.02}, "link.section.shape", "required"),
    ("link.section", [0.012, 0.0032], "link.section", "mapping"),
    ("link.section", {"shape": "rectangle", "width": 0.01, "thickness": 0.002, "area": 1e-5},
     "link.section.area", "unknown key for shape rectangle"),
    ("link.material", "unobtainium", "link.material", "'unobtainium'"),
    ("link.material", 7, "link.material", "got 7"),
    ("link.youngs_modulus", -70e9, "link.youngs_modulus", "Young's modulus in Pa"),
    ("link.density", "heavy", "link.density", "'heavy'"),
    ("link.damping_ratio", 1.0, "link.damping_ratio", "[0, 1)"),
    ("link.damping_ratio", -0.01, "link.damping_ratio", "-0.01"),
    ("link.damping_ratio", [0.01, "x"], "link.damping_ratio[1]", "'x'"),
    ("link.damping_ratio", [], "link.damping_ratio", "[]"),
    ("link.damping_ratio", float("nan"), "link.damping_ratio", "nan"),
    ("link.length", _DELETE, "link.length", "required"),
    ("link.section", _DELETE, "link.section", "required"),
    ("link", _DELETE, "link", "required"),
    ("link", "aluminium", "link", "mapping"),
    # payload
    ("payload.mass", -0.02, "payload.mass", "non-negative mass in kg"),
    ("payload.inertia", -1e-7, "payload.inertia", "-1e-07"),
    ("payload.mass_range", [0.05, 0.01], "payload.mass_range", "min <= max"),
    ("payload.mass_range", [0.03, 0.05], "payload.mass_range", "contain payload.mass"),
    ("payload.mass_range", [0.0, 0.01], "payload.mass_range", "contain payload.mass"),
    ("payload.mass_range", [-0.01, 0.05], "payload.mass_range[0]", "-0.01"),
    ("payload.mass_range", [0.0], "payload.mass_range", "[min, max]"),
    ("payload.mass_range", 0.05, "payload.mass_range", "0.05"),
    ("payload.mass_range", [0.0, float("inf")], "payload.mass_range[1]", "inf"),
    ("payload", [1], "payload", "mapping"),
    # joint
    ("joint.hub_inertia", -1.0, "joint.hub_inertia", "non-negative rotary inertia"),
    ("joint.rotor_inertia", "big", "joint.rotor_inertia", "'big'"),
    ("joint.gear_ratio", 0, "joint.gear_ratio", "positive gear ratio"),
    ("joint.peak_torque", -12.0, "joint.peak_torque", "-12.0"),
    ("joint.peak_torque", float("-inf"), "joint.peak_torque", "-inf"),
    ("joint.peak_torque", 5.0, "controller.torque_limit", "joint.peak_torque"),
    ("joint.max_speed", 0.0, "joint.max_speed", "positive speed in rad/s"),
    ("joint.viscous_friction", -0.05, "joint.viscous_friction", "-0.05"),
    ("joint.coulomb_friction", float("nan"), "joint.coulomb_friction", "nan"),
    ("joint.encoder_counts", 0, "joint.encoder_counts", "positive integer"),
    ("joint.encoder_counts", 4096.5, "joint.encoder_counts", "4096.5"),
    ("joint.encoder_counts", True, "joint.encoder_counts", "true"),
    ("joint.encoder_counts", "4096", "joint.encoder_counts", "'4096'"),
    ("joint.torque_constant", 0.0, "joint.torque_constant", "torque constant"),
    ("joint.range", [1.0, -1.0], "joint.range", "min < max"),
    ("joint.range", [1.0, 1.0], "joint.range", "min < max"),
    ("joint.range", [float("nan"), 1.0], "joint.range[0]", "nan"),
    ("joint.range", [-1.0, float("inf")], "joint.range[1]", "inf"),
    ("joint.range", "all", "joint.range", "'all'"),
    # strain gauge
    ("strain_gauge.position", 0.0, "strain_gauge.position", "got 0.0"),
    ("strain_gauge.position", 0.5, "strain_gauge.position", "inside the link"),
    ("strain_gauge.position", 0.7, "strain_gauge.position", "0.7"),
    ("strain_gauge.position", _DELETE, "strain_gauge.position", "required"),
    ("strain_gauge.gauge_factor", -2.0, "strain_gauge.gauge_factor", "positive gauge factor"),
    ("strain_gauge.bridge", "double", "strain_gauge.bridge", "quarter, half, full"),
    ("strain_gauge.bridge", "hlf", "strain_gauge.bridge", "did you mean 'half'"),
    ("strain_gauge", _DELETE, "strain_gauge", "required"),
    # top level
    ("gravity", -9.81, "gravity", "-9.81"),
    ("gravity", float("inf"), "gravity", "inf"),
    ("gravity", "down", "gravity", "'down'"),
    ("boundary", "free", "boundary", "clamped, pinned-hub"),
    ("boundary", 1, "boundary", "got 1"),
    ("name", 42, "name", "got 42"),
    ("name", "", "name", "non-empty"),
    ("requirements", [1, 2], "requirements", "mapping"),
    # controller
    ("controller.sample_rate", 0, "controller.sample_rate", "positive frequency in Hz"),
    ("controller.sample_rate", float("inf"), "controller.sample_rate", "inf"),
    ("controller.torque_limit", -7.9, "controller.torque_limit", "-7.9"),
    ("controller.velocity_limit", 0, "controller.velocity_limit", "positive speed"),
    ("controller.time_constant", 0, "controller.time_constant", "positive time in s"),
    ("controller.time_constant", 0.0005, "controller.time_constant", "one sample period"),
    ("controller.pid", {"kp": 150, "ki": 15}, "controller.pid.kd", "required"),
    ("controller.pid", {"kp": 0, "ki": 15, "kd": 6.5}, "controller.pid.kp", "positive gain"),
    ("controller.pid", {"kp": 150, "ki": -1, "kd": 6.5}, "controller.pid.ki", "-1"),
    ("controller.pid", {"kp": 150, "ki": 15, "kd": -6.5}, "controller.pid.kd", "-6.5"),
    ("controller.pid", {"kp": 150, "ki": 15, "kd": 6.5, "kf": 1}, "controller.pid.kf",
     "unknown key"),
    ("controller.pid", 150, "controller.pid", "mapping"),
    ("controller.strain_gain", float("nan"), "controller.strain_gain", "nan"),
    ("controller.strain_gain", float("inf"), "controller.strain_gain", "inf"),
    ("controller.strain_gain", "big", "controller.strain_gain", "'big'"),
    ("controller.sample_rate", _DELETE, "controller.sample_rate", "required"),
    # plausibility bounds and physics of the model (catch unit mistakes)
    ("link.length", 500, "link.length", "between 0.01 and 50 m"),
    ("link.youngs_modulus", 70, "link.youngs_modulus", "plausibility bound"),
    ("link.density", 2.7, "link.density", "got 2.7"),
    ("link.section.thickness", 3.2, "link.section.thickness", "slender link"),
    ("link.section.thickness", 0.06, "link.section.thickness", "<= link.length / 10 = 0.05 m"),
    ("link.section.width", 1e-7, "link.section.width", "at least 1e-05 m"),
    ("link.section.width", 12, "link.section.width", "must not exceed link.length"),
    ("link.section.thickness", 0.0003, "link.section", "small-deflection model"),
    ("payload.mass", 5.0, "payload.mass_range", "contain payload.mass"),
    ("joint.encoder_counts", 2 ** 40, "joint.encoder_counts", "up to 2^32"),
    ("controller", _DELETE, "controller", "required"),
]


@pytest.mark.parametrize("path, value, field, text", CASES,
                         ids=[f"{c[0]}={c[1]!r}"[:60] for c in CASES])
def test_each_rule_names_field_and_value(path, value, field, text):
    err = _error(path, value)
    assert err.field == field
    msg = str(err)
    assert msg.startswith(f"robot.yaml: {field}: "), msg
    assert text in msg, msg
    assert "\n" not in msg


def test_material_xor_explicit_values():
    d = copy.deepcopy(BASE)
    del d["link"]["material"]
    with pytest.raises(InputError) as info:
        robot_from_dict(d, "r.yaml")
    assert info.value.field == "link.youngs_modulus" and "link.material" in str(info.value)
    d["link"]["youngs_modulus"] = 70e9
    with pytest.raises(InputError) as info:
        robot_from_dict(d, "r.yaml")
    assert info.value.field == "link.density"
    d["link"]["density"] = 2700
    assert robot_from_dict(d).link.material is None


def test_valid_edge_values_are_accepted():
    ok = [("gravity", 0), ("controller.strain_gain", -3500), ("controller.strain_gain", 0),
          ("joint.peak_torque", float("inf")), ("joint.peak_torque", ".inf"),
          ("joint.max_speed", "inf"), ("payload.mass_range", [0.02, 0.02]),
          ("payload.mass", 0.0), ("link.damping_ratio", 0.0), ("joint.encoder_counts", 4096.0),
          ("controller.pid", {"kp": 1, "ki": 0, "kd": 0}), ("controller.time_constant", 0.001),
          ("boundary", "pinned-hub"), ("strain_gauge.bridge", "Full"), ("link.material", "Aluminum"),
          ("payload", None), ("joint", None), ("controller.pid", None), ("requirements", None)]
    for path, value in ok:
        d = _mutated(path, value)
        if path == "payload.mass":
            d["payload"]["mass_range"] = [0.0, 0.05]
        robot_from_dict(d, "ok.yaml")


@pytest.mark.parametrize("parent, typo, hint", [
    ("", "gravty", "gravity"), ("", "controler", "controller"), ("link", "lenght", "length"),
    ("link.section", "thicknes", "thickness"), ("payload", "mas", "mass"),
    ("joint", "gear", "gear_ratio"), ("strain_gauge", "positon", "position"),
    ("controller", "sample_rate_hz", "sample_rate"), ("controller.pid", "Kp", "kp"),
    ("joint", "encoder_count", "encoder_counts"), ("link", "damping", "damping_ratio"),
])
def test_unknown_key_with_did_you_mean(parent, typo, hint):
    d = copy.deepcopy(BASE)
    node = d
    for k in filter(None, parent.split(".")):
        node = node[k]
    node[typo] = 1
    with pytest.raises(InputError) as info:
        robot_from_dict(d, "robot.yaml")
    field = f"{parent}.{typo}" if parent else typo
    assert info.value.field == field
    assert f"did you mean '{hint}'" in str(info.value)
    assert str(info.value).startswith(f"robot.yaml: {field}: unknown key")


def test_unknown_key_without_close_match_lists_allowed():
    d = copy.deepcopy(BASE)
    d["zzzz"] = 1
    with pytest.raises(InputError) as info:
        robot_from_dict(d, "robot.yaml")
    assert "did you mean" not in str(info.value) and "allowed: name" in str(info.value)


def test_non_string_key_and_non_mapping_top_level():
    d = copy.deepcopy(BASE)
    d["link"][3] = 1
    with pytest.raises(InputError) as info:
        robot_from_dict(d, "robot.yaml")
    assert info.value.field == "link.3"
    with pytest.raises(InputError) as info:
        robot_from_dict([1, 2], "robot.yaml")
    assert "mapping" in str(info.value)


def test_load_robot_file_errors(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_robot(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("link: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_robot(bad)
    neg = tmp_path / "neg.yaml"
    text = (RECIPES / "paper-al-beam.yaml").read_text().replace("thickness: 0.0032", "thickness: -0.003")
    neg.write_text(text)
    with pytest.raises(InputError) as info:
        load_robot(neg)
    assert str(info.value) == f"{neg}: link.section.thickness: must be a positive length in m, got -0.003"


def test_gravity_sag_limit_against_closed_form():
    """The sag check uses w_L = q L^4/(8EI) + P L^3/(3EI): find the payload at which it reaches
    0.1 L in closed form and check both sides of it."""
    from fltune.robot import SAG_LIMIT_FRACTION, static_tip_sag_m
    d = copy.deepcopy(BASE)
    del d["payload"]["mass_range"]
    r = robot_from_dict(d)
    L, ei, rho_a, g = 0.5, 70e9 * 0.012 * 0.0032 ** 3 / 12, 2700 * 0.012 * 0.0032, 9.81
    assert static_tip_sag_m(r.link, 0.02, g) == pytest.approx(
        rho_a * g * L ** 4 / (8 * ei) + 0.02 * g * L ** 3 / (3 * ei), rel=1e-12)
    m_limit = (SAG_LIMIT_FRACTION * L - rho_a * g * L ** 4 / (8 * ei)) * 3 * ei / (g * L ** 3)
    d["payload"]["mass"] = m_limit * 0.999
    robot_from_dict(d)
    d["payload"]["mass"] = m_limit * 1.001
    with pytest.raises(InputError, match="small-deflection"):
        robot_from_dict(d)
    d["gravity"] = 0.0                       # horizontal arm: no sag, accepted
    robot_from_dict(d)
