"""fltune.certify: BRL SDP norms against closed forms and sweeps, small-gain bounds, circle-criterion
LMI against the frequency-domain circle test. Budget: ~10 s."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fltune.certify import balanced_realization, circle_criterion, hinf_norm, small_gain_bounds
from fltune.errors import FltuneError


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.3])
def test_second_order_peak_closed_form(zeta):
    import control as ct
    w = 40.0
    sys = ct.ss(ct.tf([w * w], [1, 2 * zeta * w, w * w]))
    r = hinf_norm(sys)
    exact = 1.0 / (2 * zeta * math.sqrt(1 - zeta ** 2))
    assert r.norm == pytest.approx(exact, rel=1e-5)
    assert r.sweep == pytest.approx(exact, rel=1e-7)


def test_lightly_damped_mode_times_high_pass_balanced_sdp_vs_sweep():
    """The numerics-notes case (omega = 40, zeta = 0.01, first-order high-pass)."""
    import control as ct
    sys = ct.ss(ct.tf([1600.0], [1, 0.8, 1600.0]) * ct.tf([1, 0], [1, 10]))
    r = hinf_norm(sys)
    assert r.rel_diff < 1e-3
    # closed form of the peak near 40 rad/s: |G(j40)| = 1/(2 zeta) * 40/sqrt(1700) (approximately)
    assert r.norm == pytest.approx(50 * 40 / math.sqrt(1700), rel=2e-3)


def test_balancing_preserves_the_transfer_function():
    import control as ct
    sys = ct.ss(ct.tf([1, 3], [1, 0.4, 400.0]) * ct.tf([2.0], [1, 5]))
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    Ab, Bb, Cb, Db, hsv = balanced_realization(A, B, C, D)
    for w in (0.3, 20.0, 300.0):
        h0 = (C @ np.linalg.solve(1j * w * np.eye(3) - A, B) + D)[0, 0]
        h1 = (Cb @ np.linalg.solve(1j * w * np.eye(len(hsv)) - Ab, Bb) + Db)[0, 0]
        assert abs(h1 - h0) < 1e-9 * abs(h0)
    assert np.all(np.diff(hsv) <= 0)


def test_unstable_system_fails_loudly():
    import control as ct
    with pytest.raises(FltuneError):
        hinf_norm(ct.ss(ct.tf([1.0], [1, -1.0])))


def test_butterworth_bandpass_norm_is_one_and_small_gain_product_bound():
    import control as ct
    from fltune.filters import bandpass_from_edges
    bp = bandpass_from_edges(3.3, 13.1, 1000.0).analog_ss()
    G = ct.ss(ct.tf([1e-3 * 1600.0], [1, 0.8, 1600.0]))
    sg = small_gain_bounds(bp, G)
    assert sg["norm_bp"]["norm"] == pytest.approx(1.0, rel=1e-6)
    # ||BP G|| <= ||BP|| ||G||  ->  the product bound is the looser one
    assert sg["bound"] >= sg["bound_loose"] * (1 - 1e-9)
    peak_g = 1e-3 / (2 * 0.01 * math.sqrt(1 - 1e-4))
    assert sg["norm_g"]["norm"] == pytest.approx(peak_g, rel=1e-5)


def _min_re_one_plus(sys, w):
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return min((1 + (C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D)[0, 0]).real for wk in w)


@pytest.mark.parametrize("k", [0.5, 2.0, 6.0, 7.5])
def test_circle_lmi_agrees_with_frequency_domain_circle_test(k):
    """Hurwitz L = k/(s+1)^3, sector [0, 1]: certified iff Re(1 + L(jw)) > 0 for all w."""
    import control as ct
    L = ct.ss(ct.tf([k], [1, 3, 3, 1]))
    res = circle_criterion(L, torque_limit=1.0)
    fd = _min_re_one_plus(L, np.logspace(-3, 3, 20000)) > 0
    assert res.certified == fd


def test_circle_with_integrators_gives_a_finite_sector():
    """PID + double integrator: never globally certified, but a sector [k1, 1] with k1 < 1."""
    import control as ct
    J, kp, ki, kd = 0.1, 20.0, 5.0, 2.0
    L = ct.ss(ct.tf([kd, kp, ki], [J, 0, 0, 0]))
    res = circle_criterion(L, torque_limit=2.0)
    assert not res.certified
    assert 0 < res.sector_lower < 1
    assert res.torque_bound_nm == pytest.approx(2.0 / res.sector_lower)
    # the loop with gain sector_lower is stable (necessary condition), gain below Routh limit is not
    routh = J * ki / (kd * kp)
    assert res.sector_lower > routh


def test_discrete_brl_sdp_vs_sweep_and_continuous_limit():
    """Discrete bounded-real lemma on a ZOH-sampled resonance: equals its own sweep, and tends to the
    continuous closed form 1/(2 zeta sqrt(1 - zeta^2)) as T -> 0."""
    import control as ct
    w, zeta = 40.0, 0.02
    exact = 1.0 / (2 * zeta * math.sqrt(1 - zeta ** 2))
    G = ct.ss(ct.tf([w * w], [1, 2 * zeta * w, w * w]))
    errs = []
    for T in (1e-3, 1e-4):
        r = hinf_norm(ct.sample_system(G, T, "zoh"))
        assert r.rel_diff < 1e-6
        errs.append(abs(r.norm - exact) / exact)
    assert errs[0] < 5e-3 and errs[1] < 0.2 * errs[0] + 1e-6


@pytest.mark.parametrize("k", [1.0, 1e-9])
def test_hinf_norm_tiny_gain_matches_closed_form(k):
    """A lightly damped mode seen through a tiny gain (a strain gauge near a curvature node:
    ||G|| ~ 1e-6..1e-9). Closed form: max |k w^2/(s^2 + 2 z w s + w^2)| = k / (2 z sqrt(1 - z^2)).
    Scaling only C by the norm unbalanced the realisation and Clarabel returned
    'optimal_inaccurate' (17 % off on the gauge-at-the-tip robot); B and C now share the scale."""
    import control

    from fltune.certify import hinf_norm

    w, z = 2 * math.pi * 6.5, 0.005
    res = hinf_norm(control.ss(control.tf([k * w * w], [1.0, 2 * z * w, w * w])))
    assert res.norm == pytest.approx(k / (2 * z * math.sqrt(1 - z * z)), rel=1e-6)


def _min_re_one_plus_discrete(sys, w):
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return min((1 + (C @ np.linalg.solve(np.exp(1j * wk) * np.eye(n) - A, B) + D)[0, 0]).real
               for wk in w)


@pytest.mark.parametrize("k", [0.5, 2.0, 6.0, 7.5])
def test_discrete_circle_lmi_agrees_with_unit_circle_test(k):
    """ZOH-sampled Schur L(z), sector [0, 1]: the discrete KYP LMI certifies iff
    Re(1 + L(e^jw)) > 0 on the unit circle (the discrete circle test)."""
    import control as ct
    L = ct.sample_system(ct.ss(ct.tf([k], [1, 3, 3, 1])), 0.1, "zoh")
    res = circle_criterion(L, torque_limit=1.0)
    fd = _min_re_one_plus_discrete(L, np.linspace(1e-4, math.pi, 20000)) > 0
    assert res.certified == fd


def test_discrete_circle_sector_tends_to_continuous():
    """The smallest certified sector of the sampled PID loop approaches the continuous one as T -> 0
    (within the bisection's resolution, 0.05 decades)."""
    import control as ct
    J, kp, ki, kd = 0.1, 20.0, 5.0, 2.0
    plant = ct.ss(ct.tf([1.0], [J, 0, 0]))
    pid = ct.ss(ct.tf([kd, kp, ki], [1e-2, 1, 0]))  # proper PID (10 ms derivative filter)
    L = ct.ss(ct.series(pid, plant))
    k_c = circle_criterion(L, torque_limit=2.0).sector_lower
    k_coarse = circle_criterion(ct.sample_system(L, 1e-2, "zoh"), torque_limit=2.0).sector_lower
    k_fine = circle_criterion(ct.sample_system(L, 1e-3, "zoh"), torque_limit=2.0).sector_lower
    assert k_fine == pytest.approx(k_c, rel=0.13)
    assert abs(k_fine - k_c) <= abs(k_coarse - k_c) + 1e-12
