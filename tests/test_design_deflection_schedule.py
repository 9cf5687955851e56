"""Payload-scheduled deflection compensation against the exact offset at three payloads.

Exact reference, independent of fltune.statics: Euler-Bernoulli cantilever under its own weight and a
tip mass M, tip deflection at theta = 0 ``w0 = -g (rho A L^4 / 8 + M L^3 / 3) / EI``; the offset e
puts the deflected tip on the commanded ray, ``e + atan(w0 cos(theta_d + e) / L) = 0`` (eq. 15),
solved by brentq."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
RECIPE = ROOT / "recipes" / "paper-al-beam.yaml"


def _exact(robot, theta, m):
    from scipy.optimize import brentq
    L = robot.link.length_m
    rho_a = robot.link.mass_per_length_kg_m
    EI = robot.link.bending_stiffness_n_m2
    w0 = -robot.gravity_m_s2 * (rho_a * L ** 4 / 8 + m * L ** 3 / 3) / EI
    return np.array([brentq(lambda e: e + math.atan(w0 * math.cos(t + e) / L), -0.5, 0.5, xtol=1e-15)
                     for t in theta])


@pytest.fixture(scope="module")
def controller_and_robot():
    from fltune.control import make_controller
    from fltune.stages.design import steps
    from fltune.model import load_model
    from fltune.params import ControllerParams

    model = load_model(RECIPE)
    defl = steps.deflection_map(model)
    p = {"schema": "fltune-params/1", "sample_rate_hz": 1000.0, "strain_feedback": {"gain": 0.0},
         "vbpsmc": {"kp": 150.0, "ki": 15.0, "kd": 6.5, "torque_limit": 7.9, "velocity_limit": 3.0,
                    "time_constant": 0.1},
         "deflection": defl, "gravity_compensation_nm": 0.2, "actuator": {"peak_torque_nm": 12.0},
         "model": {}}
    cp = ControllerParams.from_design_dict(p)
    return make_controller("fl-vb-psmc", cp), model.robot, defl


@pytest.mark.parametrize("m", [0.0073, 0.031, 0.05])
def test_scheduled_offset_matches_exact_offset(controller_and_robot, m):
    ctrl, robot, defl = controller_and_robot
    assert ctrl.set_payload(m)
    th = np.linspace(-1.5, 1.5, 41)
    got = np.array([ctrl._comp(t) - t for t in th])
    exact = _exact(robot, th, m)
    L = robot.link.length_m
    # table interpolation in theta (91 points) + payload rows: tip error below 5 um on a 0.5 m link
    assert np.max(np.abs(got - exact)) * L < 5e-6
    # without scheduling (nominal map at this payload) the error is what the schedule removes
    nominal = _exact(robot, th, robot.payload.mass_kg)
    if abs(m - robot.payload.mass_kg) > 0.01:
        assert np.max(np.abs(nominal - exact)) > 50 * np.max(np.abs(got - exact))


def test_without_a_payload_call_the_map_is_the_nominal_table(controller_and_robot):
    from fltune.control import make_controller
    ctrl, robot, defl = controller_and_robot
    fresh = make_controller("fl-vb-psmc", ctrl.params)
    th = np.linspace(-1.5, 1.5, 17)
    from fltune.control.deflection import table_offset
    xs, ys = tuple(defl["table"]["theta_rad"]), tuple(defl["table"]["offset_rad"])
    assert [fresh._comp(t) for t in th] == [t + table_offset(t, xs, ys) for t in th]
    assert fresh.set_payload(float("nan")) is False


def test_schedule_rows_are_chosen_by_accuracy():
    from fltune.deflection_schedule import payload_schedule
    from fltune.robot import load_robot
    r = load_robot(RECIPE)
    th = np.linspace(-1.5, 1.5, 31)
    coarse = payload_schedule(r, th, points=2, tolerance_rad=1e-3)
    fine = payload_schedule(r, th, points=2, tolerance_rad=1e-7)
    assert len(coarse["payload_kg"]) == 2 and len(fine["payload_kg"]) > 2
    assert fine["max_interpolation_error_rad"] <= 1e-7
