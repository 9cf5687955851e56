"""Gravity deflection and the joint offset map (eqs. 13-15) against independent references
(budget: < 5 s).

- closed form vs a numerical double integration (scipy solve_ivp) of eq. 13 with the moment of
  eq. 14 written out from the paper's F_g, F_PL form, and vs the handbook tip formulas of
  beam-reference.md; the moment of eq. 14 vs the equilibrium integral of the loads;
- static deflection through the clamped modes converges to the closed form;
- exact offset: the deflected tip lies on the commanded ray (geometry in the inertial frame);
  first-order form differs by O(c^2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from fltune import statics as st
from fltune.modal import BeamData, exact_modes

BEAM = st.StaticBeam(length_m=0.5, ei_n_m2=2.294, rho_a_kg_m=0.10368, tip_mass_kg=0.02,
                     gravity_m_s2=9.81)


def eq14(x, theta, b=BEAM):
    """Paper eq. 14 as printed, F_g = rhoA g L (link weight), F_PL = M g."""
    L = b.length_m
    fg = b.rho_a_kg_m * b.gravity_m_s2 * L
    fpl = b.tip_mass_kg * b.gravity_m_s2
    c = math.cos(theta)
    return -(fg * L / 2 + fpl * L) * c + (fg + fpl) * x * c - fg * x ** 2 / (2 * L) * c


@pytest.mark.parametrize("theta", [0.0, 0.7, -1.2, math.pi])
def test_closed_form_vs_double_integration_of_eq13(theta):
    L, EI = BEAM.length_m, BEAM.ei_n_m2
    sol = solve_ivp(lambda x, y: [y[1], eq14(x, theta) / EI], (0, L), [0.0, 0.0],
                    rtol=1e-12, atol=1e-15, dense_output=True)
    x = np.linspace(0, L, 11)
    w_num, s_num = sol.sol(x)
    scale = abs(eq14(0, 0)) * L ** 2 / EI
    assert np.max(np.abs(st.static_deflection(BEAM, x, theta) - w_num)) < 1e-10 * scale
    assert np.max(np.abs(st.static_slope(BEAM, x, theta) - s_num)) < 1e-10 * scale / L
    # handbook tip formulas (beam-reference.md), towards gravity
    q, p = BEAM.rho_a_kg_m * 9.81 * math.cos(theta), BEAM.tip_mass_kg * 9.81 * math.cos(theta)
    assert st.tip_deflection(BEAM, theta) == pytest.approx(-(q * L ** 4 / (8 * EI) + p * L ** 3 / (3 * EI)),
                                                           rel=1e-12, abs=1e-18)
    assert st.tip_slope(BEAM, theta) == pytest.approx(-(q * L ** 3 / (6 * EI) + p * L ** 2 / (2 * EI)),
                                                      rel=1e-12, abs=1e-18)


def test_eq14_moment_is_the_equilibrium_of_the_loads():
    L = BEAM.length_m
    q, p = BEAM.loads(0.3)
    for x in np.linspace(0, L, 7):
        # moment of the loads outboard of x (towards -w): hogging, negative
        m = -(quad(lambda s: q * (s - x), x, L)[0] + p * (L - x))
        assert float(st.bending_moment(BEAM, x, 0.3)) == pytest.approx(m, rel=1e-12, abs=1e-15)
        assert float(st.bending_moment(BEAM, x, 0.3)) == pytest.approx(eq14(x, 0.3), rel=1e-12,
                                                                        abs=1e-15)


def test_signs_and_strain():
    # theta = 0: tip down, slope down, gauge strain negative (robot.py convention)
    assert st.tip_deflection(BEAM) < 0 and st.tip_slope(BEAM) < 0
    h2 = 0.0016
    eps = st.static_strain(BEAM, 0.05, h2)
    assert eps < 0
    L = BEAM.length_m
    q, p = BEAM.loads(0.0)
    mb = q * (L - 0.05) ** 2 / 2 + p * (L - 0.05)          # beam-reference.md, magnitude
    assert eps == pytest.approx(-h2 * mb / BEAM.ei_n_m2, rel=1e-12)
    # arm pointing straight up or down: no transverse load
    assert abs(st.tip_deflection(BEAM, math.pi / 2)) < 1e-18
    zero_g = st.StaticBeam(0.5, 2.294, 0.10368, 0.02, 0.0)
    assert st.tip_deflection(zero_g) == 0.0


def test_modal_static_deflection_converges_to_closed_form():
    b = BeamData(0.5, 2.294, 0.10368, 0.02, 1e-6)
    modes = exact_modes(b, 10)
    from fltune.modal import gauss_legendre_nodes
    xq, wq = gauss_legendre_nodes(b.length_m)

    class M:  # minimal view with the quantities modal_static_deflection needs
        def __init__(self, e):
            self.e = e
            self.omega_rad_s = e.omega_rad_s
            self.gravity_load_factor = b.rho_a_kg_m * np.sum(wq * e.shape(xq)) + b.tip_mass_kg * e.shape(b.length_m)
            self.shape, self.slope, self.curvature = e.shape, e.slope, e.curvature

    views = [M(e) for e in modes]
    L = b.length_m
    exact_tip = st.tip_deflection(BEAM, 0.4)
    errs = [abs(st.modal_static_deflection(views[:n], L, 9.81, 0.4) - exact_tip) / abs(exact_tip)
            for n in (1, 2, 3, 5, 10)]
    assert errs[0] < 0.01                      # mode 1 carries > 99 % of the static tip deflection
    assert all(e2 < e1 for e1, e2 in zip(errs, errs[1:]))
    assert errs[-1] < 1e-6
    # whole shape and slope with 10 modes
    x = np.linspace(0, L, 9)
    w10 = st.modal_static_deflection(views, x, 9.81, 0.4)
    assert np.max(np.abs(w10 - st.static_deflection(BEAM, x, 0.4))) < 1e-6 * abs(exact_tip)
    s10 = st.modal_static_deflection(views, x, 9.81, 0.4, derivative=1)
    assert np.max(np.abs(s10 - st.static_slope(BEAM, x, 0.4))) < 5e-5 * abs(st.tip_slope(BEAM, 0.4))
    # curvature (strain) converges too, more slowly: the gauge strain within 1 %
    c10 = st.modal_static_deflection(views, 0.05, 9.81, 0.4, derivative=2)
    assert c10 == pytest.approx(float(st.static_curvature(BEAM, 0.05, 0.4)), rel=1e-2)


def _tip_polar_angle(theta, w0, L):
    """Inertial-frame polar angle of the tip (L, w0 cos theta) of the frame rotated by theta."""
    w = w0 * math.cos(theta)
    x = L * math.cos(theta) - w * math.sin(theta)
    y = L * math.sin(theta) + w * math.cos(theta)
    return math.atan2(y, x)


@pytest.mark.parametrize("w0", [-0.007, -0.05, 0.02])
def test_exact_offset_puts_tip_on_ray(w0):
    L = 0.5
    td = np.linspace(-math.pi + 1e-3, math.pi - 1e-3, 41)
    e = st.joint_offset(td, w0, L)
    for a, b in zip(td, e):
        assert abs(_tip_polar_angle(a + b, w0, L) - a) < 1e-13
    # scalar in, 0-d out
    e0 = float(st.joint_offset(0.0, w0, L))
    assert e0 == pytest.approx(-math.atan(w0 * math.cos(e0) / L), rel=1e-13)
    assert abs(e0 + math.atan(w0 / L)) < abs(w0 / L) ** 3  # = c (1 - c^2/2) + O(c^4) at theta_d = 0


def test_first_order_error_is_order_c_squared():
    L = 0.5
    th = np.linspace(-math.pi, math.pi, 721)
    errs = []
    for w0 in (-0.005, -0.01, -0.02):
        c = st.first_order_coefficient(w0, L)
        err = np.max(np.abs(st.joint_offset(th, w0, L) - c * np.cos(th)))
        # theta_e = c cos - c^2 sin cos + O(c^3): max = c^2 / 2 at 45 degrees
        assert err == pytest.approx(c ** 2 / 2, rel=0.1)
        errs.append(err)
    assert errs[1] / errs[0] == pytest.approx(4.0, rel=0.05)
    assert errs[2] / errs[1] == pytest.approx(4.0, rel=0.05)


def test_offset_table_over_range():
    th, off = st.offset_table(-0.007, 0.5, (-math.pi / 2, math.pi / 2))
    assert len(th) == st.TABLE_POINTS and th[0] == -math.pi / 2 and th[-1] == math.pi / 2
    assert np.all(off > -1e-15)            # gravity always lifts the joint above the ray
    assert off[len(off) // 2] == pytest.approx(float(st.joint_offset(0.0, -0.007, 0.5)), rel=1e-14)
    assert np.argmax(off) == len(off) // 2  # largest at the horizontal


def test_bad_deflection_rejected():
    with pytest.raises(ValueError):
        st.joint_offset(0.0, -0.6, 0.5)
