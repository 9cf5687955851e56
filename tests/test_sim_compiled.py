"""Compiled closed loop (one C call per scenario, fltune/sim/compiled.py) == reference loop at the fast
path's tolerances, == fast path bit for bit (the same generated sample function, the deflection
compensation in C with the Python arithmetic), the dispatcher's choice, and the conditional onset
split (a sub-step without a predicted onset runs one RK4 step, with the same numbers)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
import scipy.signal as sg

from fltune.sim import Obstacle, Push, Scenario, simulate
from fltune.sim.fast import simulate_fast
from fltune.sim.fast_controllers import mirror_for

from test_sim_fast import _setup

control = pytest.importorskip("fltune.control")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")

FIELDS = ("theta", "theta_dot", "eta", "eta_dot", "theta_meas", "strain", "torque_cmd", "torque_applied",
          "contact_forces", "energy", "tip_y", "contact_force_filtered", "contact_impulse",
          "contact_force_substep_max", "contact_force_filtered_substep_max")


def _compare_ref(comp, ref):
    assert comp.method == "compiled" and ref.method == "reference"
    for key, atol in (("torque_cmd", 1e-9), ("torque_applied", 1e-9), ("theta", 1e-9), ("eta", 1e-9),
                      ("strain", 1e-12), ("contact_force", 1e-6), ("contact_impulse", 1e-9),
                      ("contact_force_substep_max", 1e-6)):
        np.testing.assert_allclose(getattr(comp, key), getattr(ref, key), rtol=0, atol=atol, err_msg=key)
    np.testing.assert_array_equal(comp.signals["fine_step"], ref.signals["fine_step"])
    for key in ("proxy_angle", "v_c", "torque_unclamped", "theta_d_compensated", "saturated"):
        a, b = comp.signals[key], np.asarray(ref.signals[key], dtype=float)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, equal_nan=True, err_msg=key)


def _bitwise(comp, fast):
    for key in FIELDS:
        np.testing.assert_array_equal(getattr(comp, key), getattr(fast, key), err_msg=key)
    for key, v in fast.signals.items():
        np.testing.assert_array_equal(comp.signals[key], v, err_msg=key)


@pytest.mark.parametrize("name", ["fl-vb-psmc", "pd-sat", "pid"])
def test_compiled_equals_reference_and_fast(name, tmp_path, monkeypatch):
    import fltune.sim.compiled as comp_mod
    monkeypatch.setenv("FLTUNE_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(comp_mod, "_LOOPS", {})
    model, params, scen = _setup()       # table deflection, delay 1, an obstacle and a push, noise
    ctrl = control.make_controller(name, params)
    ref = simulate(model, ctrl, scen, method="reference")
    comp = simulate(model, ctrl, scen, method="compiled")
    _compare_ref(comp, ref)
    fast = simulate(model, ctrl, scen, method="fast")
    _bitwise(comp, fast)
    assert ref.contact_force.max() > 1.0
    assert len(list(tmp_path.glob("fltune_cloop_*.so"))) == 1           # really compiled, cached


def test_compiled_first_order_deflection_two_obstacles():
    model, params, _ = _setup()
    sos = sg.butter(2, [3.0, 14.0], "bandpass", fs=1000, output="sos")
    params = params.replace(filter_sos=sos, deflection_mode="first-order", deflection_coefficient_rad=0.02)
    scen = Scenario(duration_s=1.2, reference=lambda t: 0.7 * math.sin(3 * t), initial_theta_rad=0.1,
                    obstacles=(Obstacle(0.5, 0.4, 0.0, 0.6), Obstacle(-0.2, 0.5, 0.3, 1.2)),
                    pushes=(Push(0.2, 0.1, 0.4, 1.5), Push(0.5, 0.7, 0.9, -1.0)))
    ctrl = control.make_controller("fl-vb-psmc", params)
    ref = simulate(model, ctrl, scen, method="reference")
    comp = simulate(model, ctrl, scen, method="compiled")
    _compare_ref(comp, ref)
    _bitwise(comp, simulate_fast(model, ctrl, scen, mirror_for(ctrl)))
    assert np.all(ref.contact_forces.max(axis=0) > 0.5)


def test_auto_picks_compiled_and_falls_back_without_compiler(monkeypatch):
    model, params, scen = _setup()
    ctrl = control.make_controller("vb-psmc", params)
    assert simulate(model, ctrl, scen, method="auto").method == "compiled"
    monkeypatch.setenv("FLTUNE_SIM_COMPILE", "0")
    assert simulate(model, ctrl, scen, method="auto").method == "fast"
    from fltune.errors import InputError
    with pytest.raises(InputError, match="C compiler"):
        simulate(model, ctrl, scen, method="compiled")


def test_onset_split_only_where_predicted():
    # the conditional sub-step equals the unconditional split (both halves always run, the old
    # scheme) at a sub-step with and one without a predicted onset
    import casadi as ca
    from fltune.sim.prepared import prepare
    model, params, scen = _setup()
    prep = prepare(model, control.make_controller("fl-vb-psmc", params), scen, integrator="rk4")
    pl = prep.plant
    n, nq = prep.pp.n, prep.pp.n + 1
    ob = scen.obstacles[0]
    xc, phic = ob.position_m, prep.pp.phi(ob.position_m)
    h = pl.sample_period_s / pl.substeps
    x = prep.x0a.copy()
    x[1:nq] = 0.0
    x[nq + 1:2 * nq] = 0.0
    rate = 0.5                                     # rad/s towards the stop
    x[nq] = rate
    on, side, fp = np.ones(1), np.ones(1), np.zeros(prep.n_push)
    for gap_steps, expect_split in ((0.5, True), (3.0, False)):
        x[0] = ob.angle_rad - gap_steps * h * rate      # onset half-way into / beyond the sub-step
        args = (x, 0.0, on, side, fp, prep.pvec, prep.evec)
        got = np.asarray(pl.substep(*args)).ravel()
        # old scheme by hand: both halves always, split at the linear prediction
        pen = xc * x[0] - xc * ob.angle_rad
        sd = xc * x[nq]
        t_s = min(max(-pen / sd, 0.0), h) if (pen <= 0 and pen + sd * h > 0) else h
        ode = pl.ode
        nx = pl.nx
        def rk4(x0, hh, o):
            f = lambda y: np.asarray(ode(y[:nx], 0.0, o, side, fp, prep.pvec, prep.evec)).ravel()
            k1 = f(x0); k2 = f(x0 + hh / 2 * k1); k3 = f(x0 + hh / 2 * k2); k4 = f(x0 + hh * k3)
            return x0 + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        before = np.zeros(1) if t_s < h else on
        xs = rk4(x[:nx], t_s, before)
        xe = rk4(xs, h - t_s, on)
        assert (t_s < h) == expect_split
        np.testing.assert_allclose(got[:nx], xe, rtol=0, atol=1e-12)
