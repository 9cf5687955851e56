"""The linear discrete closed loop (fltune.linear) against the nonlinear simulator (E4's CasADi plant
driven by E3's FL-VB-PSMC controller) on an unsaturated move without gravity and Coulomb friction:
an independent check of the plant matrices, the exact discrete controller and the filter insertion.
Budget: ~8 s."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


def test_linear_closed_loop_equals_nonlinear_simulation_small_move():
    import control as ct
    from fltune.control import make_controller
    from fltune.filters import bandpass_from_edges
    from fltune.linear import joint_system, plant_data_from_model, strain_loop
    from fltune.model import build_model
    from fltune.params import ControllerParams
    from fltune.robot import robot_from_dict
    from fltune.sim import Scenario, SensorOptions, simulate

    d = yaml.safe_load(RECIPE.read_text())
    d["joint"]["coulomb_friction"] = 0.0
    d["gravity"] = 0.0
    model = build_model(robot_from_dict(d, "crosscheck"))
    fs, K = 1000.0, 900.0
    bp = bandpass_from_edges(3.3, 13.1, fs)
    kp, ki, kd, H = 150.0, 15.0, 6.5, 0.1
    cp = ControllerParams(fs, kp, ki, kd, 7.9, 3.0, H, strain_gain=K, filter_sos=bp.sos,
                          actuator_peak_torque_nm=12.0)
    A = 0.05
    ref = lambda t: A * 0.5 * (1 - math.cos(math.pi * min(t, 0.3) / 0.3))  # noqa: E731
    # the ideal motor: the bench effects (Stribeck, current loop, end stops) are outside the linear model
    sc = Scenario(duration_s=1.0, reference=ref, sensors=SensorOptions(quantise_encoder=False),
                  plant_effects="ideal")
    res = simulate(model, make_controller("fl-vb-psmc", cp), sc)
    assert not np.any(res.signals["saturated"])

    J = joint_system(plant_data_from_model(model), kp, ki, kd, H, T=1 / fs)
    cl = strain_loop(J, bp.digital_ss()).closed_loop(K)
    u = np.zeros((cl.ninputs, len(res.t)))
    u[cl.input_index["theta_d"]] = res.theta_d
    lin = ct.forced_response(cl, T=res.t, U=u).outputs
    for name, sim in (("theta", res.theta), ("strain", res.strain_true), ("v_c", res.v_c)):
        y = lin[cl.output_index[name]]
        assert np.max(np.abs(sim - y)) < 2e-3 * np.max(np.abs(y)), name
