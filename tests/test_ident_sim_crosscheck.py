"""Second source of truth: logs from the nonlinear simulator fltune.sim (eq. 3). Budget ~8 s.

- the simulator's joint-locked tap response equals the closed-form modal sum of
  fltune.ident.synthetic (two independent computations) to < 1 % of the peak;
- the ring-down fit on the simulator's log finds the model's clamped frequency (0.5 %) and
  damping (10 %) at 20 dB with offset and drift;
- the motor fit on the simulator's log (flexible link attached, gravity, encoder) finds the rigid
  inertia, friction and gravity torque within 5 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fltune.ident.modal_fit import fit_modes
from fltune.ident.motor_fit import fit_motor
from fltune.ident.synthetic import (damped_modes, make_motor_log_sim, make_strain_log_sim,
                                    strain_ringdown_from_model)

PAPER = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def model():
    from fltune.model import build_model
    from fltune.robot import load_robot
    return build_model(load_robot(PAPER), 3)


def test_simulator_tap_equals_closed_form(model):
    log = make_strain_log_sim(model, excitation="tap", snr_db=None, amplitude=1e-4)
    t = log.columns["time"]
    sim = log.columns["strain"] - log.truth["static_strain"]
    closed = damped_modes(t, strain_ringdown_from_model(model, excitation="tap", amplitude=1e-4),
                          t_event=log.truth["t_event_s"])
    print(f"simulator tap vs closed-form modal sum: max difference "
          f"{100 * np.max(np.abs(sim - closed)) / np.max(np.abs(closed)):.2g} % of the peak (limit 1 %)")
    assert np.max(np.abs(sim - closed)) < 0.01 * np.max(np.abs(closed))


def test_ringdown_fit_on_simulator_log(model):
    log = make_strain_log_sim(model, excitation="tap", snr_db=20.0, offset=2e-4,
                              drift_per_s=1e-5, seed=3)
    fit = fit_modes(log.columns["time"], log.columns["strain"])
    m1 = fit.modes[0]
    assert m1.frequency_hz == pytest.approx(model.basis[0].frequency_hz, rel=5e-3)
    assert m1.damping_ratio == pytest.approx(model.basis[0].damping_ratio, rel=0.10)
    assert fit.modes[1].frequency_hz == pytest.approx(model.basis[1].frequency_hz, rel=5e-3)


def test_motor_fit_on_simulator_log_with_flexible_link(model):
    log = make_motor_log_sim(model, duration_s=6.0, snr_db=30.0, seed=1)
    c, tr = log.columns, log.truth
    fit = fit_motor(c["time"], c["angle"], c["torque"], gravity_term=True)
    print("motor fit on the simulator's log: error " + ", ".join(
        f"{k} {100 * (got / tr[key] - 1):+.2g} %" for k, got, key in (
            ("J", fit.inertia_kg_m2, "inertia_kg_m2"), ("b", fit.viscous_nm_s_rad, "viscous_nm_s_rad"),
            ("Fc", fit.coulomb_nm, "coulomb_nm"), ("c", fit.gravity_torque_nm, "gravity_torque_nm")))
        + " (limit 5 %)")
    assert fit.inertia_kg_m2 == pytest.approx(tr["inertia_kg_m2"], rel=0.05)
    assert fit.viscous_nm_s_rad == pytest.approx(tr["viscous_nm_s_rad"], rel=0.05)
    assert fit.coulomb_nm == pytest.approx(tr["coulomb_nm"], rel=0.05)
    assert fit.gravity_torque_nm == pytest.approx(tr["gravity_torque_nm"], rel=0.05)
