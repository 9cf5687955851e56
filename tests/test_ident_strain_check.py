"""Gauge sign and scale check (fltune.ident.strain_check).

References: the closed-form statics (fltune.statics through model.gravity) for the static strain,
the analytic harmonic response of each mode for the dynamic part, and the nonlinear simulator
(fltune.sim) for a whole motor log whose strain the check did not compute.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from fltune.ident import identify_from_logs
from fltune.ident.logs import motor_log_from_arrays
from fltune.ident.strain_check import check_strain_sign, predicted_strain
from fltune.ident.synthetic import make_motor_log_sim
from fltune.model import build_model
from fltune.robot import load_robot

PAPER = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def model():
    return build_model(load_robot(PAPER))


@pytest.fixture(scope="module")
def sim_log(model):
    return make_motor_log_sim(model, duration_s=8.0, with_strain=True, strain_noise_std=5e-6, seed=3)


def test_static_prediction_equals_closed_form_statics(model):
    t = np.arange(2000) / 1000.0
    for theta in (0.0, 0.7, -1.2):
        eps = predicted_strain(model, t, np.full(t.size, theta), np.zeros(t.size))
        closed = model.gravity.static_strain_at_gauge * math.cos(theta)   # eqs. 13-14, closed form
        assert eps[-1] == pytest.approx(closed, rel=5e-3)  # 3-mode truncation of the gauge strain


def test_harmonic_prediction_equals_modal_frequency_response(model):
    horizontal = dataclasses.replace(model.robot, gravity_m_s2=0.0)
    m0 = dataclasses.replace(model, robot=horizontal)
    fs, f = 1000.0, 2.0
    t = np.arange(int(30 * fs)) / fs
    W = 2 * math.pi * f
    acc = np.sin(W * t)
    eps = predicted_strain(m0, t, np.zeros(t.size), acc)
    H = sum(-md.strain_per_modal_coordinate * md.participation
            / (md.omega_rad_s ** 2 - W ** 2 + 2j * md.damping_ratio * md.omega_rad_s * W)
            for md in model.basis)
    tail = t > 25.0     # the free transient (time constant 1/(zeta omega_1) = 2.4 s) has decayed
    expected = np.imag(H * np.exp(1j * W * t))
    assert np.max(np.abs(eps[tail] - expected[tail])) < 0.02 * abs(H)


def test_simulated_motor_log_gives_slope_one(model, sim_log):
    c = sim_log.columns
    chk = check_strain_sign(model, c["time"], c["angle"], c["strain"])
    print(f"strain gauge check on the simulator's motor log: slope {chk.slope:+.4g} (limit 1 +- 0.15)")
    assert chk.slope == pytest.approx(1.0, abs=0.15)
    assert not chk.reversed and chk.r_squared > 0.9


@pytest.mark.parametrize("factor", [-1.0, 2.0])
def test_reversed_or_scaled_gauge_is_seen(model, sim_log, factor):
    c = sim_log.columns
    ref = check_strain_sign(model, c["time"], c["angle"], c["strain"]).slope
    chk = check_strain_sign(model, c["time"], c["angle"], factor * c["strain"] + 4e-4)  # + tare offset
    assert chk.slope == pytest.approx(factor * ref, rel=1e-6)
    assert chk.reversed == (factor < 0)


def test_identify_warns_on_reversed_gauge(model, sim_log):
    c = sim_log.columns
    log = motor_log_from_arrays(c["time"], c["angle"], torque=c["torque"], source="rev.csv",
                                strain=-c["strain"])
    _, report = identify_from_logs(model.robot, model, motor_log=log)
    assert report["motor_log"]["strain_sign_check"]["reversed"] is True
    assert any("polarity is reversed" in w for w in report["warnings"])
    log_ok = dataclasses.replace(log, strain=c["strain"])
    _, report_ok = identify_from_logs(model.robot, model, motor_log=log_ok)
    assert not any("polarity" in w or "predicted from the joint motion (>" in w
                   for w in report_ok["warnings"])


def test_strain_column_must_be_finite(sim_log):
    from fltune.errors import InputError

    c = sim_log.columns
    bad = c["strain"].copy()
    bad[10] = np.nan
    with pytest.raises(InputError, match="strain"):
        motor_log_from_arrays(c["time"], c["angle"], torque=c["torque"], source="x.csv", strain=bad)
