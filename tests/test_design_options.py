"""design_parameters options: unknown keys, --certified, --keep-strain-gain without a gain, PID rule.
Budget: ~8 s."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from fltune.errors import InputError

RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def model():
    from fltune.model import load_model
    return load_model(RECIPE)


def test_unknown_option_is_an_input_error(model):
    from fltune.stages.design import design_parameters
    with pytest.raises(InputError, match="unknown design option"):
        design_parameters(model, ordre=2)


def test_certified_restricts_gain_below_small_gain_bound(model):
    from fltune.stages.design import design_parameters
    p = design_parameters(model, certified=True, payload_points=1, circle=False)
    sf = p["strain_feedback"]
    assert sf["certified"] is True
    assert abs(sf["gain"]) < sf["small_gain_bound"]
    assert sf["binding_constraint"] == "small-gain certificate"
    # still adds damping
    assert sf["damping_ratio"] > sf["damping_ratio_open"]


def test_keep_strain_gain_needs_a_gain(model):
    from fltune.stages.design import design_parameters
    robot = model.robot
    r2 = dataclasses.replace(robot, controller=dataclasses.replace(robot.controller, strain_gain=None))
    m2 = dataclasses.replace(model, robot=r2)
    with pytest.raises(InputError, match="controller.strain_gain"):
        design_parameters(m2, keep_strain_gain=True, payload_points=1, circle=False)


def test_pid_rule_places_a_triple_pole_on_the_rigid_model():
    from fltune.stages.design import pid_rule
    J, wb, b = 0.1, 8.0, 0.05
    kp, ki, kd = pid_rule(J, wb, b)
    roots = np.roots([J, kd + b, kp, ki])
    assert np.allclose(roots, -wb, atol=1e-3 * wb)


def test_auto_pid_used_without_robot_pid_keeps_bandwidth_below_first_mode(model):
    from fltune.stages.design import design_parameters
    robot = model.robot
    r2 = dataclasses.replace(robot, controller=dataclasses.replace(robot.controller, pid=None))
    p = design_parameters(dataclasses.replace(model, robot=r2), payload_points=1, circle=False)
    vb = p["vbpsmc"]
    assert vb["pid_source"].startswith("auto") and vb["pid_mode"] == "auto"
    J = model.rigid.inertia_kg_m2
    assert math.sqrt(vb["kp"] / J) < 2 * math.pi * p["per_payload"][0]["first_mode_hz"] / 2
    assert p["margins"]["joint_loop"]["gm_db"] > 6 and p["margins"]["joint_loop"]["pm_deg"] > 30


def test_calibrated_model_is_not_recalibrated_at_other_payloads():
    """A model calibrated on a measurement carries E_eff in its robot: the off-nominal payload
    models design uses must equal a fresh build of that robot (regression: the measured/geometry
    frequency ratio used to be applied a second time)."""
    import dataclasses

    from fltune.stages.design import _models_for_payloads
    from fltune.model import build_model
    from fltune.robot import load_robot

    robot = load_robot(Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml")
    geometry = build_model(robot)
    stiff = dataclasses.replace(robot, link=dataclasses.replace(
        robot.link, youngs_modulus_pa=1.21 * robot.link.youngs_modulus_pa))
    calibrated = build_model(stiff)
    marked = tuple(dataclasses.replace(m, source="measured", geometry_frequency_hz=g.frequency_hz)
                   for m, g in zip(calibrated.basis, geometry.basis))
    calibrated = dataclasses.replace(calibrated, modes=marked, clamped_modes=marked)
    for m, mm in zip((0.0, 0.05), _models_for_payloads(calibrated, [0.0, 0.05], None)):
        truth = build_model(stiff.with_payload_mass(m))
        assert mm.basis[0].frequency_hz == pytest.approx(truth.basis[0].frequency_hz, rel=1e-12)


def test_worst_payload_joint_margins_match_verify_linear_analysis():
    """design's worst-payload joint-loop margins against verify's own loop (python-control
    evaluation on its own grid) at the payload design names."""
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.verify.linear_checks import loop_analysis

    robot = load_robot(Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml")
    params = design_parameters(build_model(robot), circle=False)
    worst = params["margins"]["joint_loop_worst_payload"]
    assert worst["pm_deg"] <= params["margins"]["joint_loop"]["pm_deg"] + 1e-9
    m = build_model(robot.with_payload_mass(worst["pm_payload_mass_kg"]))
    # the design model holds the recipe's torque delay (controller.delay_samples, default 1)
    ref = loop_analysis(m, params, delay=params["design_model"]["delay_samples"] > 0)["joint_margins"]
    assert worst["pm_deg"] == pytest.approx(ref["pm_deg"], abs=0.5)


def test_design_holds_every_sample_of_a_longer_delay():
    """Closed form: one more sample of pure delay leaves |L| alone and lowers the phase at the
    crossover f_c by 360 f_c T degrees, so the joint loop's phase margin (without strain feedback, the
    recipe's own gains: nothing else moves) drops by exactly that per sample. Before, every delay >= 2
    was designed as one sample (the margin stayed put)."""
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.design import design_parameters
    import fltune
    model = build_model(load_robot(Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"))
    T = 1.0 / float(model.robot.controller.sample_rate_hz)
    res = {d: design_parameters(model, delay=d, circle=False, payload_points=2) for d in (1, 2, 3)}
    for d in (2, 3):
        a = res[d - 1]["margins"]["joint_loop_no_strain_feedback"]
        b = res[d]["margins"]["joint_loop_no_strain_feedback"]
        assert res[d]["design_model"]["delay_samples"] == d
        assert b["crossover_hz"] == pytest.approx(a["crossover_hz"], rel=1e-9)
        assert a["pm_deg"] - b["pm_deg"] == pytest.approx(360.0 * b["crossover_hz"] * T, rel=1e-4)
        assert not any("holds one sample" in w for w in res[d].get("warnings", []))
