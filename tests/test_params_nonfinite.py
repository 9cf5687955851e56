"""The one non-finite-number parser (fltune.fileio.parse_float, re-exported by fltune.params) and
load_params' new home. Budget: < 1 s."""

import json
import math

import pytest

from fltune.errors import InputError
from fltune.fileio import nonfinite_from_text, parse_float


@pytest.mark.parametrize("text", ["inf", ".inf", "+inf", "+.inf", "Infinity", " INF ", ".Inf"])
def test_positive_infinity_spellings(text):
    assert nonfinite_from_text(text) == math.inf
    assert parse_float(text, "k", allow_inf=True) == math.inf


@pytest.mark.parametrize("text", ["-inf", "-.inf", "-Infinity"])
def test_negative_infinity_only_where_allowed(text):
    assert nonfinite_from_text(text) == -math.inf
    assert parse_float(text, "k", allow_inf=True, allow_neg_inf=True) == -math.inf
    with pytest.raises(InputError, match="finite number or inf"):
        parse_float(text, "k", allow_inf=True)


@pytest.mark.parametrize("value", ["nan", ".nan", math.nan, True, None, "abc", [1.0]])
def test_never_a_number(value):
    with pytest.raises(InputError) as e:
        parse_float(value, "vbpsmc.torque_limit", "p.yaml", allow_inf=True, allow_neg_inf=True)
    assert "vbpsmc.torque_limit" in str(e.value) and "p.yaml" in str(e.value)


def test_finite_values_and_plain_strings():
    assert parse_float("1e-3", "k") == 1e-3 and parse_float(7, "k") == 7.0
    assert nonfinite_from_text("information") is None and nonfinite_from_text(1.0) is None
    with pytest.raises(InputError, match="a finite number, got"):
        parse_float(math.inf, "k")


def test_params_and_design_reexport_the_same_functions():
    import fltune.stages.design
    import fltune.params
    assert fltune.params.parse_float is parse_float
    assert fltune.stages.design.load_params is fltune.params.load_params


def test_load_params_json_decodes_nonfinite_strings(tmp_path):
    # the JSON decoding of load_params (load_params itself then validates a complete set)
    from fltune.params import PARAMS_SCHEMA, _read_json_mapping
    d = {"schema": PARAMS_SCHEMA, "sample_rate_hz": 1000.0, "filter": {}, "strain_feedback": {},
         "vbpsmc": {"torque_limit": "inf", "velocity_limit": ".inf", "x": ["-inf", "nan", "name"]},
         "gravity_compensation_nm": 0.0, "actuator": {}, "model": {}}
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d), encoding="utf-8")
    v = _read_json_mapping(p, str(p))["vbpsmc"]
    assert v["torque_limit"] == math.inf and v["velocity_limit"] == math.inf
    assert v["x"][0] == -math.inf and math.isnan(v["x"][1]) and v["x"][2] == "name"
