"""Exact special cases of the discrete FL-VB-PSMC family against independent reference implementations.

References written here from the notes (discrete-controllers.md), independently of fltune.control:
the a-form PSMC (Kikuuwe 2010), a textbook discrete PID, scipy.signal.sosfilt, numpy.interp.
Budget: a few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from fltune.control import CONTROLLER_NAMES, BiquadCascade, VBPSMC, make_controller, table_offset
from fltune.params import ControllerParams


def params(**kw):
    base = dict(sample_rate_hz=1000.0, kp=40.0, ki=15.0, kd=1.5, torque_limit_nm=2.0,
                velocity_limit_rad_s=1.5, time_constant_s=0.08)
    base.update(kw)
    return ControllerParams(**base)


def random_sequences(rng, n, theta0=0.0, scale=1.0):
    """Reference with steps and ramps, measured angle a noisy lagging copy, strain noise."""
    thd = np.cumsum(rng.normal(0, 0.02 * scale, n)) + scale * (rng.random(n) < 0.01) * rng.normal(0, 1, n).cumsum()
    th = theta0 + np.cumsum(rng.normal(0, 0.01 * scale, n))
    eps = rng.normal(0, 1e-4, n)
    return thd, th, eps


# ----------------------------------------------------------------------------- a-form PSMC
def aform_psmc(kp, ki, kd, F, H, T, thd, th, theta_reset):
    """Kikuuwe's a-form of PSMC, exactly as in the notes (V = inf, K_s = 0)."""
    G = kd + kp * T + ki * T * T
    c1 = (kp * H - kd + ki * T * (2 * H + T)) / (T * (H + T))
    c2 = (kp * H - kd + ki * H * T) / (T * (H + T))
    a1 = a2 = 0.0
    thd_prev, th_prev = thd[0], theta_reset
    out = []
    for k in range(len(thd)):
        sigma = thd[k] - th[k] + (H / T) * ((thd[k] - thd_prev) - (th[k] - th_prev))
        tau_star = G / (H + T) * sigma + c1 * a1 - c2 * a2
        tau = min(max(tau_star, -F), F)
        a_new = ((2 * kd + kp * T) * a1 - kd * a2 + T * T * tau) / G
        a2, a1 = a1, a_new
        thd_prev, th_prev = thd[k], th[k]
        out.append(tau)
    return np.array(out)


@pytest.mark.parametrize("seed", range(6))
def test_psmc_equals_aform(seed):
    rng = np.random.default_rng(seed)
    T = [1e-3, 2e-3, 5e-4][seed % 3]
    kp, ki, kd = rng.uniform(5, 200), rng.uniform(0, 50), rng.uniform(0.05, 5)
    F = rng.uniform(0.2, 5)
    H = rng.uniform(0.005, 0.5)
    p = params(sample_rate_hz=1 / T, kp=kp, ki=ki, kd=kd, torque_limit_nm=F, time_constant_s=H)
    theta0 = rng.normal()
    thd, th, eps = random_sequences(rng, 1500, theta0)
    ctrl = make_controller("psmc", p)
    ctrl.reset(theta0)
    tau = np.empty(len(thd))
    sat = 0
    for k in range(len(thd)):
        ctrl.step(thd[k], th[k], eps[k])
        tau[k] = ctrl.signals["torque_vb"]
        sat += ctrl.signals["saturated"]
    ref = aform_psmc(kp, ki, kd, F, H, T, thd, th, theta0)
    assert 0 < sat < len(thd)        # both regimes exercised
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-9 * max(1.0, F))


# ----------------------------------------------------------------------------- textbook PID
def textbook_pid(kp, ki, kd, T, thd, th, theta_reset):
    """tau = Kp e + Ki sum(T e) + Kd (e - e_prev)/T, e = theta_d - theta; zero reference derivative
    on the first sample (e_prev = theta_d(0) - theta_reset)."""
    integ = 0.0
    e_prev = thd[0] - theta_reset
    out = []
    for k in range(len(thd)):
        e = thd[k] - th[k]
        integ += T * e
        out.append(kp * e + ki * integ + kd * (e - e_prev) / T)
        e_prev = e
    return np.array(out)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("H", [0.01, 0.7])
def test_pid_variant_is_textbook_pid(seed, H):
    rng = np.random.default_rng(100 + seed)
    T = 1e-3
    kp, ki, kd = rng.uniform(5, 200), rng.uniform(0, 50), rng.uniform(0.05, 5)
    p = params(kp=kp, ki=ki, kd=kd, time_constant_s=H)
    theta0 = rng.normal()
    thd, th, eps = random_sequences(rng, 1000, theta0)   # thd[0] != theta0: arbitrary initial error
    ctrl = make_controller("pid", p)
    assert ctrl.params.torque_limit_nm == math.inf and ctrl.params.velocity_limit_rad_s == math.inf
    ctrl.reset(theta0)
    tau = np.array([ctrl.step(thd[k], th[k], eps[k]) for k in range(len(thd))])
    ref = textbook_pid(kp, ki, kd, T, thd, th, theta0)
    scale = np.max(np.abs(ref))
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-10 * scale)   # H has no effect


def test_vbpsmc_with_infinite_limits_is_pid_when_reference_starts_at_the_arm():
    """The notes' special case literally: V = F = inf, K_s = 0, proxy reset on the measured angle."""
    rng = np.random.default_rng(7)
    T = 1e-3
    p = params(torque_limit_nm=math.inf, velocity_limit_rad_s=math.inf)
    theta0 = 0.3
    thd, th, eps = random_sequences(rng, 1000, theta0)
    thd = thd - thd[0] + theta0
    ctrl = make_controller("vb-psmc", p)
    ctrl.reset(theta0)
    tau = np.array([ctrl.step(thd[k], th[k], eps[k]) for k in range(len(thd))])
    ref = textbook_pid(p.kp, p.ki, p.kd, T, thd, th, theta0)
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))


# ----------------------------------------------------------------------------- FL parts off
def test_fl_parts_switch_off_bitwise():
    rng = np.random.default_rng(3)
    sos = signal.butter(1, [4.0, 9.0], "bandpass", fs=1000.0, output="sos")
    table_th = tuple(np.linspace(-2, 2, 9))
    base = params(gravity_compensation_nm=0.7, actuator_peak_torque_nm=2.5, filter_sos=sos,
                  deflection_mode="table", deflection_table_theta_rad=table_th,
                  deflection_table_offset_rad=(0.0,) * 9)
    thd, th, eps = random_sequences(rng, 2000)
    runs = {}
    for name, p in (("fl", base.replace(strain_gain=0.0)), ("fl1", base.replace(strain_gain=0.0, deflection_mode="first-order")),
                    ("vb", base)):
        ctrl = make_controller("fl-vb-psmc" if name != "vb" else "vb-psmc", p)
        ctrl.reset(0.0)
        runs[name] = [ctrl.step(thd[k], th[k], eps[k]) for k in range(len(thd))]
    assert runs["fl"] == runs["vb"]          # bitwise (list equality of floats)
    assert runs["fl1"] == runs["vb"]         # c = 0 in the first-order form too


def test_strain_feedback_is_gain_times_sosfilt():
    rng = np.random.default_rng(4)
    sos = signal.butter(2, [3.0, 12.0], "bandpass", fs=1000.0, output="sos")   # two biquads
    p = params(strain_gain=250.0, filter_sos=sos, torque_limit_nm=math.inf, velocity_limit_rad_s=math.inf)
    ctrl = make_controller("fl-vb-psmc", p)
    ctrl.reset(0.0)
    eps = rng.normal(0, 1e-4, 3000) + 1e-4 * np.sin(2 * np.pi * 6 * np.arange(3000) / 1000)
    vc = []
    for k in range(len(eps)):
        ctrl.step(0.0, 0.0, eps[k])
        vc.append(ctrl.signals["v_c"])
    ref = 250.0 * signal.sosfilt(sos, eps)
    np.testing.assert_allclose(vc, ref, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("order,band", [(1, (2.3, 9.0)), (2, (5.0, 40.0)), (3, (1.0, 100.0))])
def test_biquad_cascade_matches_sosfilt(order, band):
    rng = np.random.default_rng(order)
    sos = signal.butter(order, band, "bandpass", fs=1000.0, output="sos")
    x = rng.normal(size=4000)
    f = BiquadCascade(sos)
    y = np.array([f.step(float(v)) for v in x])
    ref = signal.sosfilt(sos, x)
    np.testing.assert_allclose(y, ref, rtol=1e-12, atol=1e-14)
    f.reset()
    assert f.state() == (0.0,) * (2 * sos.shape[0])


def test_deflection_table_is_clamped_linear_interpolation():
    rng = np.random.default_rng(5)
    xs = tuple(np.sort(rng.uniform(-2, 2, 12)))
    ys = tuple(rng.normal(0, 0.01, 12))
    q = rng.uniform(-3, 3, 500)
    got = [table_offset(float(v), xs, ys) for v in q]
    np.testing.assert_allclose(got, np.interp(q, xs, ys), rtol=0, atol=1e-15)


@pytest.mark.parametrize("mode", ["table", "first-order"])
def test_compensated_reference(mode):
    xs = tuple(np.linspace(-1.5, 1.5, 31))
    ys = tuple(-0.02 * np.cos(np.array(xs)))
    p = params(deflection_mode=mode, deflection_coefficient_rad=-0.02, deflection_table_theta_rad=xs,
               deflection_table_offset_rad=ys)
    ctrl = make_controller("fl-vb-psmc", p)
    ctrl.reset(0.0)
    for thd in (-2.0, -0.33, 0.0, 0.71, 1.5, 2.5):
        ctrl.step(thd, 0.0, 0.0)
        got = ctrl.signals["theta_d_compensated"]
        if mode == "first-order":
            assert got == thd + (-0.02 * math.cos(thd))
        else:
            assert got == pytest.approx(thd + np.interp(thd, xs, ys), abs=1e-15)
    # the deflection-free variants pass the reference through
    c2 = make_controller("vb-psmc-no-deflection", p)
    c2.reset(0.0)
    c2.step(0.71, 0.0, 0.0)
    assert c2.signals["theta_d_compensated"] == 0.71


def test_pdsat_is_clamped_pd_plus_gravity():
    rng = np.random.default_rng(6)
    T = 1e-3
    p = params(gravity_compensation_nm=0.9, actuator_peak_torque_nm=2.4)
    theta0 = 0.2
    thd, th, eps = random_sequences(rng, 800, theta0)
    ctrl = make_controller("pd-sat", p)
    ctrl.reset(theta0)
    e_prev = thd[0] - theta0
    for k in range(len(thd)):
        tau = ctrl.step(thd[k], th[k], eps[k])
        e = thd[k] - th[k]
        ref = min(max(min(max(p.kp * e + p.kd * (e - e_prev) / T, -2.0), 2.0) + 0.9 * math.cos(th[k]), -2.4), 2.4)
        e_prev = e
        assert tau == pytest.approx(ref, abs=1e-12)


def test_variants_share_the_parameter_set():
    sos = signal.butter(1, [4.0, 9.0], "bandpass", fs=1000.0, output="sos")
    p = params(strain_gain=3.0, filter_sos=sos, deflection_mode="first-order", deflection_coefficient_rad=0.01,
               gravity_compensation_nm=0.5, actuator_peak_torque_nm=3.0)
    eff = {n: make_controller(n, p).params for n in CONTROLLER_NAMES}
    assert eff["fl-vb-psmc"] == p
    assert eff["vb-psmc-no-deflection"] == p.replace(deflection_mode="off")
    assert eff["vb-psmc"].strain_gain == 0 and eff["vb-psmc"].deflection_mode == "off"
    assert eff["psmc"].velocity_limit_rad_s == math.inf and eff["psmc"].torque_limit_nm == 2.0
    assert eff["pid"].velocity_limit_rad_s == eff["pid"].torque_limit_nm == math.inf
    for n, q in eff.items():
        assert (q.kp, q.ki, q.kd, q.time_constant_s) == (p.kp, p.ki, p.kd, p.time_constant_s)
        assert q.gravity_compensation_nm == 0.5 and q.actuator_peak_torque_nm == 3.0
        assert make_controller(n, p).name == n
    assert isinstance(make_controller("psmc", p), VBPSMC)


def test_first_step_has_no_reference_velocity_kick():
    """After reset the previous reference is the current one: a reference far from the arm moves the
    proxy by T*(thd - theta)/(H + T) only (no H*(thd - thd_prev)/T term)."""
    p = params(velocity_limit_rad_s=math.inf, torque_limit_nm=math.inf)
    c = make_controller("vb-psmc", p)
    c.reset(0.1)
    c.step(1.1, 0.1, 0.0)
    T, H = p.sample_period_s, p.time_constant_s
    assert c.signals["proxy_angle"] == pytest.approx(0.1 + T * 1.0 / (H + T), rel=1e-12)


def test_signals_are_plain_python_scalars():
    """Mirrors and loggers read the signals: plain float/bool/int, never numpy scalars."""
    sos = signal.butter(1, [4.0, 9.0], "bandpass", fs=1000.0, output="sos")
    p = params(strain_gain=100.0, filter_sos=sos, gravity_compensation_nm=0.3)
    for name in CONTROLLER_NAMES:
        c = make_controller(name, p)
        c.reset(np.float64(0.1))
        c.step(np.float64(0.5), np.float64(0.1), np.float64(1e-4))
        for key, value in c.signals.items():
            assert type(value) in (float, bool, int), (name, key, type(value))
