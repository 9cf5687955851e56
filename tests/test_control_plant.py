"""Closed-loop behaviour on a simple plant integrated here (rigid inertia, viscous + Coulomb friction).

Independent references: the exponential recovery with time constant H (Kikuuwe 2010: the proxy
returns on the sliding manifold theta_d - theta_p + H d/dt(theta_d - theta_p) = 0), the step response
of the linear coupling loop (scipy.signal) for the joint-speed bound, and the continuous limit of
backward Euler (error O(T)). Budget: ~5 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from fltune.control import make_controller
from fltune.params import ControllerParams

J, B, FC = 0.05, 0.02, 0.05        # kg m^2, N m s/rad, N m
P = ControllerParams(1000.0, kp=100.0, ki=20.0, kd=4.5, torque_limit_nm=5.0, velocity_limit_rad_s=2.0,
                     time_constant_s=0.15)


def simulate_friction_plant(ctrl, theta_d, T, dur=2.5, n_sub=20):
    """J th'' = tau - B th' - FC sgn(th'), stick when the speed crosses zero and |tau| <= FC.
    Zero-order-hold torque, semi-implicit Euler sub-steps T/n_sub."""
    h = T / n_sub
    th = v = 0.0
    ctrl.reset(0.0)
    n = int(round(dur / T))
    out_th, out_v = np.empty(n), np.empty(n)
    for k in range(n):
        tau = ctrl.step(theta_d, th, 0.0)
        out_th[k], out_v[k] = th, v
        for _ in range(n_sub):
            if v == 0.0 and abs(tau) <= FC:
                continue
            s = math.copysign(1.0, v) if v != 0.0 else math.copysign(1.0, tau)
            vn = v + h * (tau - B * v - FC * s) / J
            if v != 0.0 and vn * v < 0.0:
                vn = 0.0
            v = vn
            th += h * v
    return np.arange(n) * T, out_th, out_v


def fitted_time_constant(t, err, hi):
    m = (err > 0.02) & (err < hi)
    slope = np.polyfit(t[m], np.log(err[m]), 1)[0]
    return -1.0 / slope


@pytest.fixture(scope="module")
def runs():
    return {name: simulate_friction_plant(make_controller(name, P), 1.0, P.sample_period_s)
            for name in ("psmc", "vb-psmc", "pd-sat")}


@pytest.mark.parametrize("name,fit_hi", [("psmc", 0.5), ("vb-psmc", 0.6 * 2.0 * 0.15)])
def test_psmc_family_recovers_without_overshoot_with_time_constant_H(runs, name, fit_hi):
    t, th, v = runs[name]
    assert th.max() <= 1.0 + 1e-4                 # no overshoot (1 rad step)
    tau = fitted_time_constant(t, 1.0 - th, fit_hi)
    assert tau == pytest.approx(P.time_constant_s, rel=0.03)     # measured: 0.1510 / 0.1504 s
    assert abs(1.0 - th[-1]) < 2e-3               # Coulomb friction + slow integral


def test_vbpsmc_joint_speed_stays_within_V(runs):
    """The proxy moves at |w| <= V; the arm follows through the linear coupling loop
    T(s) = (Kd s^2 + Kp s + Ki)/(J s^3 + (B + Kd) s^2 + Kp s + Ki), whose step-response peak bounds
    the speed overshoot over V (the tolerance, computed by scipy)."""
    _, _, v = runs["vb-psmc"]
    loop = signal.lti([P.kd, P.kp, P.ki], [J, B + P.kd, P.kp, P.ki])
    _, y = signal.step(loop, T=np.linspace(0, 2, 20001))
    peak = y.max()                                # 1.132 for these gains
    V = P.velocity_limit_rad_s
    assert 0.95 * V < v.max() <= V * peak * 1.01  # measured 2.265 rad/s for V = 2, bound 2.287
    _, _, v_psmc = runs["psmc"]
    assert v_psmc.max() > 2.0 * V                 # without the bound the same recovery is faster


def test_pdsat_overshoots(runs):
    t, th, _ = runs["pd-sat"]
    assert th.max() - 1.0 > 0.03                  # measured 0.069 rad


def linear_plant_run(name, T, dur=1.0):
    """J th'' = tau - B th' integrated exactly over each zero-order-hold period; theta on a 1 ms grid."""
    c = make_controller(name, P.replace(sample_rate_hz=1.0 / T))
    c.reset(0.0)
    n = int(round(dur / T))
    stride = int(round(1e-3 / T))
    decay = math.exp(-B * T / J)
    th = v = 0.0
    out = []
    for k in range(n):
        if k % stride == 0:
            out.append(th)
        tau = c.step(1.0, th, 0.0)
        v_inf = tau / B
        th = th + (J / B) * (1.0 - decay) * (v - v_inf) + v_inf * T
        v = v_inf + (v - v_inf) * decay
    return np.array(out)


@pytest.mark.parametrize("name", ["vb-psmc", "pd-sat"])
def test_continuous_limit_first_order(name):
    """T = 1, 0.1, 0.01 ms: successive differences shrink 10x per decade (backward Euler, O(T)).
    Measured ratios: vb-psmc 9.94, pd-sat 11.6."""
    y = [linear_plant_run(name, T) for T in (1e-3, 1e-4, 1e-5)]
    d1 = np.max(np.abs(y[0] - y[1]))
    d2 = np.max(np.abs(y[1] - y[2]))
    assert d2 < 2e-3 and 7.0 < d1 / d2 < 14.0
