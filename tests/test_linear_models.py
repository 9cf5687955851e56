"""fltune.linear: plant against closed forms and the exact pinned-hub modes, discrete controller
against E3's Python controller, continuous vs discrete poles, affine strain loop vs python-control.
Budget: ~10 s."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fltune.linear import (PlantData, controller_dss, damping_of_poles, joint_system, plant_ss,
                           s_from_z, strain_loop)

RECIPE = __import__("pathlib").Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def paper_model():
    from fltune.model import load_model
    return load_model(RECIPE)


PD1 = PlantData(inertia=0.05, viscous=0.0, omega=(40.0,), zeta=(0.0,), participation=(0.1,),
                strain_gain=(1e-3,), tip_gain=(1.0,), length=0.5)


def test_single_mode_plant_pinned_frequency_closed_form():
    # det(K - w^2 M) = 0  ->  w_pin^2 = w^2 J / (J - p^2)
    P = plant_ss(PD1)
    ev = np.linalg.eigvals(np.asarray(P.A))
    w_pin = 40.0 * math.sqrt(0.05 / (0.05 - 0.01))
    assert np.max(np.abs(ev.imag)) == pytest.approx(w_pin, rel=1e-12)
    assert np.sum(np.abs(ev) < 1e-9) == 2          # rigid double integrator


def test_plant_free_modes_match_exact_pinned_hub_modes(paper_model):
    """Assumed modes (clamped basis) with a free joint must reproduce the exact pinned-hub modes
    (E2's boundary-determinant roots): independent reference."""
    from fltune.linear import plant_data_from_model
    pd = plant_data_from_model(paper_model)
    ev = np.linalg.eigvals(np.asarray(plant_ss(pd).A))
    f = np.sort(np.abs(ev.imag[ev.imag > 1e-6])) / (2 * math.pi)
    hub = [m.frequency_hz for m in paper_model.hub_modes]
    assert f[0] == pytest.approx(hub[0], rel=0.01)


def test_continuous_joint_loop_rigid_closed_form():
    """No modes, K_s = 0: characteristic polynomial (J s^3 + (kd + b) s^2 + kp s + ki)(s + 1/H)."""
    pd = PlantData(inertia=0.1, viscous=0.05, omega=(300.0,), zeta=(0.5,), participation=(1e-6,),
                   strain_gain=(1.0,), tip_gain=(1.0,))
    kp, ki, kd, H = 20.0, 5.0, 1.5, 0.1
    J = joint_system(pd, kp, ki, kd, H)
    p = np.sort_complex(J.poles())
    ref = np.concatenate([np.roots([0.1, kd + 0.05, kp, ki]), [-1 / H], np.roots([1, 300.0, 300.0 ** 2])])
    assert np.allclose(np.sort_complex(ref), p, rtol=1e-4, atol=1e-6)


def test_discrete_controller_equals_python_controller_unsaturated():
    """The LTI form of steps 1-7 equals E3's controller with F = V = inf (any strain gain)."""
    from fltune.control import make_controller
    from fltune.params import ControllerParams
    from scipy.signal import butter, sosfilt

    fs = 1000.0
    T = 1 / fs
    kp, ki, kd, H, Ks = 150.0, 15.0, 6.5, 0.1, 800.0
    sos = butter(1, [3.0, 13.0], "bandpass", fs=fs, output="sos")
    cp = ControllerParams(fs, kp, ki, kd, math.inf, math.inf, H, strain_gain=Ks, filter_sos=sos)
    ctrl = make_controller("fl-vb-psmc", cp)
    rng = np.random.default_rng(1)
    n = 400
    thd = np.cumsum(rng.normal(0, 0.01, n))
    th = np.cumsum(rng.normal(0, 0.01, n)) + 0.05
    eps = rng.normal(0, 1e-4, n)
    ctrl.reset(th[0])
    tau_py = np.array([ctrl.step(a, b, c) for a, b, c in zip(thd, th, eps)])
    C = controller_dss(kp, ki, kd, H, T)
    vc = Ks * sosfilt(sos, eps)
    A, B, Cm, D = (np.asarray(x) for x in (C.A, C.B, C.C, C.D))
    x = np.array([th[0], thd[0], 0.0, 0.0])      # reset: theta_p = theta(0), thd(k-1) = thd(0)
    tau_lti = np.empty(n)
    for k in range(n):
        u = np.array([thd[k], th[k], vc[k]])
        tau_lti[k] = (Cm @ x + D @ u)[0]
        x = A @ x + B @ u
    assert np.allclose(tau_lti, tau_py, rtol=1e-9, atol=1e-9 * np.max(np.abs(tau_py)))


def test_continuous_and_discrete_poles_agree_below_nyquist(paper_model):
    """Flexible-mode poles agree to 0.5 % at 1 kHz; every pole below 200 Hz converges at first order
    in T (backward-Euler controller + ZOH): the error drops ~10x per decade of T."""
    from fltune.linear import plant_data_from_model
    pd = plant_data_from_model(paper_model)
    pc = joint_system(pd, 150, 15, 6.5, 0.1).poles()
    sel = pc[(pc.imag > 0) & (np.abs(pc) < 2 * math.pi * 200)]

    def errors(T):
        pz = joint_system(pd, 150, 15, 6.5, 0.1, T=T).poles()
        sd = s_from_z(pz[np.abs(pz) > 1e-12], T)
        return np.array([np.min(np.abs(sd - s)) / abs(s) for s in sel])

    e3, e4 = errors(1e-3), errors(1e-4)
    _, zc = damping_of_poles(sel)
    flex = zc < 0.1                       # the lightly damped (flexible) poles
    assert flex.sum() >= 2
    assert np.all(e3[flex] < 0.005)
    assert np.all(e4 < 0.2 * e3 + 1e-9)   # first-order convergence
    assert np.all(e4 < 0.01)


def test_strain_loop_affine_poles_equal_python_control_feedback():
    import control as ct
    from fltune.filters import bandpass_from_edges
    pd = PlantData(inertia=0.1, viscous=0.05, omega=(40.0, 250.0), zeta=(0.01, 0.005),
                   participation=(0.09, -0.013), strain_gain=(0.1, -0.55), tip_gain=(5.5, 2.8))
    for T in (None, 1e-3):
        J = joint_system(pd, 150, 15, 6.5, 0.1, T=T)
        bp = bandpass_from_edges(3.2, 13.0, 1000.0)
        bps = bp.analog_ss() if T is None else bp.digital_ss()
        loop = strain_loop(J, bps)
        G = J.G()
        for K in (300.0, 1500.0):
            cl = ct.feedback(G, K * bps, sign=+1)
            ref = np.sort_complex(np.linalg.eigvals(np.asarray(cl.A)))
            mine = np.sort_complex(loop.poles(K))
            # compare as multisets (G has the same states as the joint system)
            for r in ref:
                assert np.min(np.abs(mine - r)) < 1e-6 * max(1.0, abs(r))


def test_root_locus_map_matches_affine_poles():
    from fltune.filters import bandpass_from_edges
    from fltune.strain_gain import root_locus
    pd = PlantData(inertia=0.1, viscous=0.05, omega=(40.0,), zeta=(0.01,), participation=(0.09,),
                   strain_gain=(0.1,), tip_gain=(5.5,))
    J = joint_system(pd, 150, 15, 6.5, 0.1)
    loop = strain_loop(J, bandpass_from_edges(3.2, 13.0, 1000.0).analog_ss())
    loci, gains = root_locus(loop, np.array([0.0, 500.0, 2000.0]), +1)
    for row, k in zip(loci, gains):
        mine = loop.poles(k)
        for r in row:
            assert np.min(np.abs(mine - r)) < 1e-4 * max(1.0, abs(r))


@pytest.mark.parametrize("delay", [False, True])
def test_discrete_joint_system_equals_hand_written_recursion(delay):
    """ZOH plant + exact controller (+ one-sample torque delay) wired by interconnect == a hand-written
    sample loop using scipy's matrix exponential for the ZOH."""
    import control as ct
    from scipy.linalg import expm
    pd = PlantData(inertia=0.1, viscous=0.05, omega=(40.0, 250.0), zeta=(0.01, 0.005),
                   participation=(0.09, -0.013), strain_gain=(0.1, -0.55), tip_gain=(5.5, 2.8))
    T, kp, ki, kd, H = 1e-3, 150.0, 15.0, 6.5, 0.1
    J = joint_system(pd, kp, ki, kd, H, T=T, delay=delay)
    n = 300
    thd = 0.1 * np.sin(np.arange(n) * T * 20.0)
    u = np.zeros((J.sys.ninputs, n))
    u[J.sys.input_index["theta_d"]] = thd
    y = ct.forced_response(J.sys, T=np.arange(n) * T, U=u).outputs[J.sys.output_index["theta"]]
    P = plant_ss(pd)
    A, B = np.asarray(P.A), np.asarray(P.B)[:, :1]
    nx = A.shape[0]
    M = expm(np.block([[A, B], [np.zeros((1, nx + 1))]]) * T)
    Ad, Bd = M[:nx, :nx], M[:nx, nx:]
    C = controller_dss(kp, ki, kd, H, T)
    Ac, Bc, Cc, Dc = (np.asarray(x) for x in (C.A, C.B, C.C, C.D))
    x, xc, tau_prev = np.zeros(nx), np.zeros(Ac.shape[0]), 0.0
    ref = np.empty(n)
    for k in range(n):
        theta = x[0]
        ref[k] = theta
        uc = np.array([thd[k], theta, 0.0])
        tau = float((Cc @ xc + Dc @ uc)[0])
        xc = Ac @ xc + Bc @ uc
        applied = tau_prev if delay else tau
        x = Ad @ x + Bd[:, 0] * applied
        tau_prev = tau
    assert np.allclose(y, ref, rtol=1e-8, atol=1e-10)
