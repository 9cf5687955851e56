"""Fast path (compiled CasADi mapaccum) == reference loop (Python controller + CasADi plant step),
sample by sample, for every fltune.control variant. Budget: part of 120 s for test_sim_*.

Most variants run the fast path on the CasADi virtual machine (``compile=False``: the same function
the C code is generated from) to keep the test quick; one variant goes through gcc.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as sg

from fltune.sim import Obstacle, Push, Scenario, SensorOptions, simulate
from fltune.sim.fast import simulate_fast
from fltune.sim.fast_controllers import mirror_for

from test_sim_fixtures import PDStandin, cantilever_model

control = pytest.importorskip("fltune.control")


def _setup():
    model = cantilever_model(3, width=0.012, thickness=0.0032, payload=0.02, hub=0.1, zeta=0.01,
                             viscous=0.05, coulomb=0.1, peak=12.0, encoder_counts=4096 * 74)
    from fltune.params import ControllerParams
    sos = sg.butter(1, [3.0, 14.0], "bandpass", fs=1000, output="sos")
    table = np.linspace(-1.6, 1.6, 9)
    params = ControllerParams(1000.0, 150.0, 15.0, 6.5, 7.9, 3.0, 0.1, strain_gain=3500.0,
                              filter_sos=sos, deflection_mode="table",
                              deflection_table_theta_rad=tuple(table),
                              deflection_table_offset_rad=tuple(0.01 * np.cos(table)),
                              gravity_compensation_nm=model.rigid.gravity_torque_nm,
                              actuator_peak_torque_nm=12.0)
    scen = Scenario(duration_s=1.5, reference=lambda t: 0.0 if t < 0.05 else 0.7,
                    obstacles=(Obstacle(0.45, 0.5, 0.0, 0.8),),
                    pushes=(Push(0.3, 1.0, 1.3, lambda t: 2.0 * math.sin(20 * t)),),
                    sensors=SensorOptions(strain_noise_std=2e-6, strain_bias=1e-6, strain_quantum=1e-7,
                                          seed=7),
                    delay_samples=1)
    return model, params, scen


def _compare(fast, ref):
    assert fast.method == "fast" and ref.method == "reference"
    np.testing.assert_allclose(fast.torque_cmd, ref.torque_cmd, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.torque_applied, ref.torque_applied, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.theta, ref.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.eta, ref.eta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.strain, ref.strain, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.contact_force, ref.contact_force, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(fast.signals["fine_step"], ref.signals["fine_step"])
    for key in ("proxy_angle", "v_c", "torque_unclamped", "theta_d_compensated", "saturated"):
        a, b = fast.signals[key], np.asarray(ref.signals[key], dtype=float)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, equal_nan=True, err_msg=key)


@pytest.mark.parametrize("name", ["vb-psmc-no-deflection", "vb-psmc", "psmc", "pd-sat", "pid"])
def test_fast_path_equals_reference_vm(name):
    model, params, scen = _setup()
    ctrl = control.make_controller(name, params)
    ref = simulate(model, ctrl, scen, method="reference")
    fast = simulate_fast(model, ctrl, scen, mirror_for(ctrl), compile=False)
    _compare(fast, ref)
    assert ref.contact_force.max() > 1.0 and np.any(ref.signals["fine_step"] == 0)


def test_fast_path_compiled_equals_reference_fl_vb_psmc(tmp_path, monkeypatch):
    # the paper recipe through fltune.model.build_model and ControllerParams.from_robot; compiled
    # from scratch into an empty cache directory (gcc), as on a fresh machine
    import shutil
    import fltune.sim.fast as fast_mod
    if shutil.which("gcc") is None:
        pytest.skip("no C compiler: the fast path runs on the CasADi VM (tested above)")
    monkeypatch.setenv("FLTUNE_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(fast_mod, "_FUNCS", {})
    from pathlib import Path
    from fltune.model import build_model
    from fltune.params import ControllerParams
    from fltune.robot import load_robot
    robot = load_robot(Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml")
    model = build_model(robot, 3)
    params = ControllerParams.from_robot(robot, model)
    assert params.deflection_mode != "off" and params.strain_gain != 0
    _, _, scen = _setup()
    ctrl = control.make_controller("fl-vb-psmc", params)
    ref = simulate(model, ctrl, scen, method="reference")
    fast = simulate(model, ctrl, scen, method="fast")
    _compare(fast, ref)
    assert np.max(np.abs(ref.v_c)) > 1e-3          # strain feedback active
    assert ref.contact_force.max() > 1.0 and np.max(np.abs(ref.external_force)) > 1.0
    assert len(list(tmp_path.glob("fltune_loop_*.so"))) == 1        # really compiled and cached
    assert next(iter(fast_mod._FUNCS.values())).is_a("External")   # the .so, not the VM


def test_unknown_controller_runs_on_reference_path():
    model, _, scen = _setup()
    res = simulate(model, PDStandin(gc=model.rigid.gravity_torque_nm), scen, method="auto")
    assert res.method == "reference"
    assert np.all(np.isnan(res.proxy_angle))


def test_fast_path_two_biquads_first_order_deflection_two_obstacles_vm():
    model, params, _ = _setup()
    sos = sg.butter(2, [3.0, 14.0], "bandpass", fs=1000, output="sos")
    params = params.replace(filter_sos=sos, deflection_mode="first-order", deflection_coefficient_rad=0.02)
    scen = Scenario(duration_s=1.2, reference=lambda t: 0.7 * math.sin(3 * t), initial_theta_rad=0.1,
                    obstacles=(Obstacle(0.5, 0.4, 0.0, 0.6), Obstacle(-0.2, 0.5, 0.3, 1.2)),
                    pushes=(Push(0.2, 0.1, 0.4, 1.5), Push(0.5, 0.7, 0.9, -1.0)))
    ctrl = control.make_controller("fl-vb-psmc", params)
    ref = simulate(model, ctrl, scen, method="reference")
    fast = simulate_fast(model, ctrl, scen, mirror_for(ctrl), compile=False)
    _compare(fast, ref)
    assert ref.contact_forces.shape[1] == 2 and np.all(ref.contact_forces.max(axis=0) > 0.5)
