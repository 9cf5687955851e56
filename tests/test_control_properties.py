"""Invariants of the discrete controllers under random gains and inputs (hypothesis), fault handling.

Properties: torque within the actuator limit and the VB part within F; the sliding-manifold velocity
within V, and the proxy velocity within V whenever the F clamp is inactive; finite state;
superposition of the unsaturated law; the backward-Euler proxy model of the notes; non-finite inputs
never reach the state. Budget: ~15 s.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from fltune.control import (CONTROLLER_NAMES, FAULT_REFERENCE, FAULT_STRAIN, FAULT_THETA, SIGNAL_NAMES,
                            fault_names, make_controller)
from fltune.errors import InputError
from fltune.params import ControllerParams

pos = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def param_sets(draw, limits=True):
    fs = draw(st.sampled_from([100.0, 500.0, 1000.0, 4000.0]))
    f_lo = draw(pos(0.5, 5.0))
    sos = signal.butter(draw(st.integers(1, 2)), [f_lo, f_lo * draw(pos(1.5, 6.0))], "bandpass", fs=fs,
                        output="sos")
    n_tab = 7
    return ControllerParams(
        sample_rate_hz=fs, kp=draw(pos(0.0, 500.0)), ki=draw(pos(0.0, 200.0)), kd=draw(pos(0.0, 20.0)),
        torque_limit_nm=draw(pos(0.05, 10.0)) if limits else math.inf,
        velocity_limit_rad_s=draw(pos(0.05, 10.0)) if limits else math.inf,
        time_constant_s=draw(pos(1e-3, 1.0)), strain_gain=draw(pos(-5000.0, 5000.0)), filter_sos=sos,
        deflection_mode=draw(st.sampled_from(["table", "first-order", "off"])),
        deflection_coefficient_rad=draw(pos(-0.05, 0.05)),
        deflection_table_theta_rad=tuple(np.linspace(-2, 2, n_tab)),
        deflection_table_offset_rad=tuple(draw(st.lists(pos(-0.05, 0.05), min_size=n_tab, max_size=n_tab))),
        gravity_compensation_nm=draw(pos(-2.0, 2.0)),
        actuator_peak_torque_nm=draw(st.one_of(pos(0.1, 20.0), st.just(math.inf))) if limits else math.inf,
    )


triples = st.lists(st.tuples(pos(-4.0, 4.0), pos(-4.0, 4.0), pos(-2e-3, 2e-3)), min_size=1, max_size=60)


@settings(max_examples=120, deadline=None)
@given(p=param_sets(), seq=triples, name=st.sampled_from(CONTROLLER_NAMES), theta0=pos(-3.0, 3.0))
def test_limits_and_finite_state(p, seq, name, theta0):
    ctrl = make_controller(name, p)
    ctrl.reset(theta0)
    eff = ctrl.params
    F, V, tmax = eff.torque_limit_nm, eff.velocity_limit_rad_s, p.actuator_peak_torque_nm
    for thd, th, eps in seq:
        tau = ctrl.step(thd, th, eps)
        s = ctrl.signals
        assert set(SIGNAL_NAMES) <= set(s)
        assert math.isfinite(tau) and abs(tau) <= tmax
        assert abs(s["torque_vb"]) <= F
        assert s["saturated"] == (abs(s["torque_star"]) > F)
        assert s["fault"] == 0
        if name != "pd-sat":
            assert abs(s["sliding_velocity"]) <= V
            if not s["saturated"] and V < math.inf:
                assert abs(s["proxy_velocity"]) <= V * (1 + 1e-9) + 1e-9 * (1 + abs(s["proxy_angle"])) * eff.sample_rate_hz
        assert all(math.isfinite(x) for x in ctrl.state() if isinstance(x, float))


@settings(max_examples=60, deadline=None)
@given(p=param_sets(limits=False), data=st.data(), alpha=pos(-3.0, 3.0), beta=pos(-3.0, 3.0))
def test_unsaturated_law_is_linear(p, data, alpha, beta):
    """With F = V = inf (no clamp active), no gravity compensation, the map (theta_d, theta, eps) -> tau
    from reset(0) is linear: tau(alpha u + beta v) = alpha tau(u) + beta tau(v)."""
    n = data.draw(st.integers(1, 40))
    seqs = [data.draw(st.lists(st.tuples(pos(-1, 1), pos(-1, 1), pos(-1e-3, 1e-3)), min_size=n, max_size=n))
            for _ in range(2)]
    p = p.replace(gravity_compensation_nm=0.0, deflection_mode="off")
    u, v = (np.array(s) for s in seqs)

    def run(x):
        c = make_controller("fl-vb-psmc", p)
        c.reset(0.0)
        return np.array([c.step(*map(float, row)) for row in x])

    lhs = run(alpha * u + beta * v)
    rhs = alpha * run(u) + beta * run(v)
    scale = 1.0 + np.max(np.abs(run(u))) * abs(alpha) + np.max(np.abs(run(v))) * abs(beta)
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-8 * scale)


@settings(max_examples=60, deadline=None)
@given(p=param_sets(limits=False), seq=triples)
def test_proxy_follows_backward_euler_of_the_linear_model(p, seq):
    """Unsaturated: (thp(k) - thp(k-1))/T = dthd/T + v_c + (thd(k) - thp(k))/H (notes, linear model)."""
    c = make_controller("fl-vb-psmc", p)
    c.reset(0.0)
    T, H = p.sample_period_s, p.time_constant_s
    thp_prev, thd_prev = 0.0, None
    for row in seq:
        c.step(*row)
        s = c.signals
        thd = s["theta_d_compensated"]
        thd_prev = thd if thd_prev is None else thd_prev
        lhs = (s["proxy_angle"] - thp_prev) / T
        rhs = (thd - thd_prev) / T + s["v_c"] + (thd - s["proxy_angle"]) / H
        assert lhs == pytest.approx(rhs, rel=1e-7, abs=1e-7 * (1 + abs(thd) + abs(thp_prev)) / T)
        thp_prev, thd_prev = s["proxy_angle"], thd


# ----------------------------------------------------------------------------- faults
def bad():
    return st.sampled_from([math.nan, math.inf, -math.inf])


@settings(max_examples=80, deadline=None)
@given(p=param_sets(), seq=triples, name=st.sampled_from(CONTROLLER_NAMES), data=st.data())
def test_non_finite_inputs_never_enter_the_state(p, seq, name, data):
    ctrl = make_controller(name, p)
    ctrl.reset(0.1)
    tmax = p.actuator_peak_torque_nm
    latched = 0
    for thd, th, eps in seq:
        which = data.draw(st.sets(st.sampled_from(["theta", "strain", "reference"]), max_size=3))
        x = {"reference": thd, "theta": th, "strain": eps}
        for k in which:
            x[k] = data.draw(bad())
        before = ctrl.state()
        twin = copy.deepcopy(ctrl)
        tau = ctrl.step(x["reference"], x["theta"], x["strain"])
        s = ctrl.signals
        assert math.isfinite(tau) and abs(tau) <= tmax
        expect = (FAULT_THETA if "theta" in which else 0) | (FAULT_STRAIN if "strain" in which else 0) \
            | (FAULT_REFERENCE if "reference" in which else 0)
        assert s["fault_now"] == expect
        latched |= expect
        assert s["fault"] == latched                      # latched until reset
        assert all(math.isfinite(v) for v in ctrl.state() if isinstance(v, float))
        if "theta" in which:
            # state frozen, output = gravity compensation at the last valid angle, clamped
            assert ctrl.state()[:-1] == before[:-1] if name == "pd-sat" else \
                ctrl.state()[:6] + ctrl.state()[7:] == before[:6] + before[7:]
            gc = p.gravity_compensation_nm * math.cos(before[2] if name == "pd-sat" else before[4])
            assert tau == min(max(gc, -tmax), tmax)
        elif which:
            # the step equals a healthy step with the held reference / without strain feedback
            if "reference" in which:
                held = twin.signals["theta_d_compensated"]
                if not math.isfinite(held):          # first step after reset: hold the reset angle
                    held = 0.1
                assert s["theta_d_compensated"] == held
            if "strain" in which and name in ("fl-vb-psmc", "vb-psmc-no-deflection") and p.strain_gain:
                assert s["v_c"] == 0.0
                assert ctrl.state()[7:] == before[7:]     # filter states untouched
    ctrl.reset(0.2)
    fresh = make_controller(name, p)
    fresh.reset(0.2)
    assert ctrl.signals["fault"] == 0 and ctrl.state() == fresh.state()


def test_reference_fault_holds_the_last_reference_exactly():
    p = ControllerParams(1000.0, 40.0, 10.0, 1.0, 2.0, 1.0, 0.1)
    a, b = make_controller("vb-psmc", p), make_controller("vb-psmc", p)
    for c in (a, b):
        c.reset(0.0)
        c.step(0.5, 0.0, 0.0)
    ta = [a.step(math.nan, 0.01 * k, 0.0) for k in range(5)]
    tb = [b.step(0.5, 0.01 * k, 0.0) for k in range(5)]
    assert ta == tb and a.signals["fault"] == FAULT_REFERENCE and fault_names(a.signals["fault"]) == ["REFERENCE"]


def test_strain_fault_drops_strain_feedback_for_the_sample():
    sos = signal.butter(1, [4.0, 9.0], "bandpass", fs=1000.0, output="sos")
    p = ControllerParams(1000.0, 40.0, 10.0, 1.0, 2.0, 1.0, 0.1, strain_gain=1000.0, filter_sos=sos)
    a, b = make_controller("fl-vb-psmc", p), make_controller("vb-psmc", p)
    for c in (a, b):
        c.reset(0.0)
    # no strain history yet: a faulted strain sample is a vb-psmc step, the filter stays at zero
    assert a.step(0.3, 0.0, math.nan) == b.step(0.3, 0.0, 0.0)
    assert a.state()[7:] == (0.0, 0.0) and a.signals["fault"] == FAULT_STRAIN


def test_reset_needs_a_finite_angle():
    p = ControllerParams(1000.0, 40.0, 10.0, 1.0, 2.0, 1.0, 0.1)
    for name in CONTROLLER_NAMES:
        with pytest.raises(InputError):
            make_controller(name, p).reset(math.nan)
