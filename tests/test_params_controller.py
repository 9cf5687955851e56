"""ControllerParams: PARAMS dict parsing, validation, robot-file construction (budget: ~2 s)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import signal

from fltune.errors import InputError
from fltune.params import ControllerParams, default_bandpass_edges

SOS = signal.butter(1, [4.0, 10.0], "bandpass", fs=1000.0, output="sos")


def design_dict():
    return {
        "schema": "fltune-params/1", "fltune_version": "0.1.0", "input_hash": "x",
        "sample_rate_hz": 1000.0,
        "filter": {"low_hz": 4.0, "high_hz": 10.0, "center_hz": math.sqrt(40.0), "order": 2,
                   "sos": SOS.tolist()},
        "strain_feedback": {"gain": 3500.0, "small_gain_bound": 9000.0, "certified": False},
        "vbpsmc": {"kp": 150.0, "ki": 15.0, "kd": 6.5, "torque_limit": 7.9, "velocity_limit": 3.0,
                   "time_constant": 0.1},
        "deflection": {"mode": "table", "coefficient_rad": 0.014,
                       "table": {"theta_rad": [-1.0, 0.0, 1.0], "offset_rad": [0.007, 0.014, 0.007]}},
        "gravity_compensation_nm": 0.225,
        "actuator": {"peak_torque_nm": 12.0},
        "model": {"schema": "fltune-model/1"},
    }


def test_from_design_dict_reads_every_field():
    p = ControllerParams.from_design_dict(design_dict())
    assert (p.sample_rate_hz, p.kp, p.ki, p.kd) == (1000.0, 150.0, 15.0, 6.5)
    assert (p.torque_limit_nm, p.velocity_limit_rad_s, p.time_constant_s) == (7.9, 3.0, 0.1)
    assert p.strain_gain == 3500.0 and np.array_equal(p.filter_sos, SOS)
    assert p.deflection_mode == "table" and p.deflection_table_offset_rad == (0.007, 0.014, 0.007)
    assert p.gravity_compensation_nm == 0.225 and p.actuator_peak_torque_nm == 12.0


@pytest.mark.parametrize("inf", [math.inf, "inf", ".inf", "Infinity"])
def test_infinite_values(inf):
    d = design_dict()
    d["vbpsmc"]["velocity_limit"] = inf
    d["vbpsmc"]["torque_limit"] = inf
    d["actuator"]["peak_torque_nm"] = inf
    p = ControllerParams.from_design_dict(d)
    assert p.velocity_limit_rad_s == p.torque_limit_nm == p.actuator_peak_torque_nm == math.inf


def test_round_trip_through_json():
    p = ControllerParams.from_design_dict(design_dict())
    text = json.dumps(p.to_dict(), default=str).replace("Infinity", '"inf"')
    assert ControllerParams.from_design_dict(json.loads(text)) == p
    q = p.replace(velocity_limit_rad_s=math.inf)
    d = json.loads(json.dumps(q.to_dict()).replace("Infinity", '"inf"'))
    assert ControllerParams.from_design_dict(d) == q
    assert hash(q) == hash(ControllerParams.from_design_dict(d))


@pytest.mark.parametrize("path,value,field", [
    (("vbpsmc", "kp"), None, "vbpsmc.kp"),
    (("vbpsmc", "kd"), -1.0, "vbpsmc.kd"),
    (("vbpsmc", "time_constant"), 0.0, "vbpsmc.time_constant"),
    (("vbpsmc", "time_constant"), "inf", "vbpsmc.time_constant"),
    (("vbpsmc", "torque_limit"), 0.0, "vbpsmc.torque_limit"),
    (("vbpsmc", "velocity_limit"), "-inf", "vbpsmc.velocity_limit"),
    (("sample_rate_hz",), float("nan"), "sample_rate_hz"),
    (("sample_rate_hz",), "fast", "sample_rate_hz"),
    (("filter", "sos"), [[1, 2, 3]], "filter.sos"),
    (("filter", "sos"), [[1, 0, -1, 2.0, 0.1, 0.1]], "filter.sos"),
    (("filter", "sos"), [[1, 0, -1, 1.0, 0.0, 1.5]], "filter.sos"),    # unstable
    (("deflection", "mode"), "exact", "deflection.mode"),
    (("deflection", "table", "theta_rad"), [0.0, 0.0, 1.0], "deflection.table.theta_rad"),
    (("deflection", "table", "offset_rad"), [0.0], "deflection.table.offset_rad"),
    (("strain_feedback", "gain"), True, "strain_feedback.gain"),
    (("schema",), "fltune-model/1", "schema"),
])
def test_bad_values_name_the_key(path, value, field):
    d = design_dict()
    cur = d
    for key in path[:-1]:
        cur = cur[key]
    if value is None:
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    with pytest.raises(InputError) as exc:
        ControllerParams.from_design_dict(d, source="PARAMS.yaml")
    assert exc.value.field == field
    assert str(exc.value).startswith(f"PARAMS.yaml: {field}: ")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("missing", ["sample_rate_hz", "gravity_compensation_nm", "actuator", "vbpsmc"])
def test_missing_required(missing):
    d = design_dict()
    del d[missing]
    with pytest.raises(InputError, match="missing required key"):
        ControllerParams.from_design_dict(d)


def test_optional_sections():
    d = design_dict()
    del d["deflection"], d["strain_feedback"], d["filter"]
    p = ControllerParams.from_design_dict(d)
    assert p.deflection_mode == "off" and p.strain_gain == 0.0 and p.filter_sos.shape == (0, 6)
    d = design_dict()
    del d["filter"]
    with pytest.raises(InputError) as exc:      # K_s != 0 needs the filter
        ControllerParams.from_design_dict(d)
    assert exc.value.field == "filter.sos"
    d = design_dict()
    d["deflection"] = {"mode": "first-order", "coefficient_rad": 0.01}
    assert ControllerParams.from_design_dict(d).deflection_coefficient_rad == 0.01
    del d["deflection"]["coefficient_rad"]
    with pytest.raises(InputError, match="deflection.coefficient_rad"):
        ControllerParams.from_design_dict(d)


def test_direct_construction_is_validated():
    with pytest.raises(InputError, match="vbpsmc.ki"):
        ControllerParams(1000.0, 1.0, -1.0, 1.0, 1.0, 1.0, 0.1)
    with pytest.raises(InputError, match="filter.sos"):
        ControllerParams(1000.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.1, strain_gain=2.0)
    p = ControllerParams(1000.0, 1, 1, 1, "inf", 1.0, 0.1)
    assert p.torque_limit_nm == math.inf and isinstance(p.kp, float)
    assert not p.filter_sos.flags.writeable


# ----------------------------------------------------------------------------- from_robot
@pytest.fixture(scope="module")
def paper_robot_and_model():
    from pathlib import Path

    from fltune.model import build_model
    from fltune.robot import load_robot

    path = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"
    try:
        robot = load_robot(path)
        model = build_model(robot)
    except NotImplementedError:      # pragma: no cover - only while E1/E2 are stubs
        pytest.skip("robot/model loaders not implemented yet")
    return robot, model


def test_from_robot_paper_bench(paper_robot_and_model):
    robot, model = paper_robot_and_model
    p = ControllerParams.from_robot(robot, model)
    spec = robot.controller
    assert (p.kp, p.ki, p.kd) == (spec.pid.kp, spec.pid.ki, spec.pid.kd)
    assert (p.torque_limit_nm, p.velocity_limit_rad_s, p.time_constant_s) == (7.9, 3.0, 0.1)
    assert p.strain_gain == 3500.0
    assert p.gravity_compensation_nm == model.rigid.gravity_torque_nm
    assert p.actuator_peak_torque_nm == robot.joint.peak_torque_nm
    assert p.deflection_mode == "table"
    assert p.deflection_table_offset_rad == tuple(model.gravity.table_offset_rad)
    # band-pass: one biquad, unit gain and zero phase at the centre of the default band,
    # which brackets the first clamped mode with the lower edge >= 2.3 Hz
    f0 = model.basis[0].frequency_hz
    lo, hi = default_bandpass_edges(f0, 1000.0)
    assert lo >= 2.3 and lo < f0 < hi
    assert p.filter_sos.shape == (1, 6)
    # bilinear transform with pre-warping: the zero-phase centre is the warped geometric mean
    warp = lambda f: math.tan(math.pi * f / 1000.0)
    fc = 1000.0 / math.pi * math.atan(math.sqrt(warp(lo) * warp(hi)))
    assert fc == pytest.approx(math.sqrt(lo * hi), rel=1e-3)
    _, h = signal.sosfreqz(p.filter_sos, worN=[fc, lo, hi], fs=1000.0)
    assert abs(h[0]) == pytest.approx(1.0, abs=1e-9) and abs(np.angle(h[0])) < 1e-6
    assert abs(h[1]) == pytest.approx(1 / math.sqrt(2), rel=1e-6)     # -3 dB at the edges
    assert abs(h[2]) == pytest.approx(1 / math.sqrt(2), rel=1e-6)


def test_from_robot_without_pid_or_strain_gain(paper_robot_and_model):
    robot, model = paper_robot_and_model
    r2 = dataclasses.replace(robot, controller=dataclasses.replace(robot.controller, strain_gain=None))
    p = ControllerParams.from_robot(r2, model)
    assert p.strain_gain == 0.0 and p.filter_sos.shape == (0, 6)
    r3 = dataclasses.replace(robot, controller=dataclasses.replace(robot.controller, pid=None))
    with pytest.raises(InputError) as exc:
        ControllerParams.from_robot(r3, model)
    assert exc.value.field == "controller.pid"


def test_default_band_edges():
    assert default_bandpass_edges(6.0, 1000.0) == pytest.approx((4.0, 9.0))
    assert default_bandpass_edges(3.0, 1000.0) == pytest.approx((2.3, 4.5))
    with pytest.raises(InputError, match="controller.strain_gain"):
        default_bandpass_edges(1.4, 1000.0)


@pytest.mark.parametrize("recipe,expect", [("pinned-hub-explicit.yaml", None),
                                           ("steel-strip-long.yaml", "controller.pid")])
def test_from_robot_recipes(recipe, expect):
    from pathlib import Path

    from fltune.control import CONTROLLER_NAMES, make_controller
    from fltune.model import build_model
    from fltune.robot import load_robot

    path = Path(__file__).resolve().parents[1] / "recipes" / recipe
    try:
        robot = load_robot(path)
        model = build_model(robot)
    except NotImplementedError:      # pragma: no cover
        pytest.skip("robot/model loaders not implemented yet")
    if expect:
        with pytest.raises(InputError) as exc:
            ControllerParams.from_robot(robot, model)
        assert exc.value.field == expect and str(path) in str(exc.value)
        return
    p = ControllerParams.from_robot(robot, model)
    assert p.velocity_limit_rad_s == robot.controller.velocity_limit_rad_s
    for name in CONTROLLER_NAMES:
        c = make_controller(name, p)
        c.reset(0.0)
        assert math.isfinite(c.step(0.1, 0.0, 1e-5))
