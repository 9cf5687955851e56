"""Exact Euler-Bernoulli eigenvalues against independent references (budget: < 5 s).

References: the lambda table and pinned-free values of /work/shared/reference/beam-reference.md,
the closed-form frequency equations (written out here, independent of the 4x4 determinant used by
fltune.modal), the clamped-free asymptote and the boundary conditions themselves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from fltune.modal import BeamData, eigenvalue_roots, exact_modes, fe_frequencies

# beam-reference.md, "Values (clamped, no rotary inertia)"
TABLE = {
    0.0: (1.875104069, 4.694091133, 7.854757438),
    0.1: (1.722741521, 4.399522816, 7.451056673),
    0.2: (1.616399660, 4.267061567, 7.318372673),
    0.5: (1.419964430, 4.111133386, 7.190335242),
    1.0: (1.247917410, 4.031139437, 7.134132241),
    2.0: (1.076195664, 3.982573288, 7.102650186),
}
PINNED_FREE = (3.926602312, 7.068582746, 10.21017612)


def closed_form(lam, mu, jb):
    """Clamped, tip mass and rotary inertia (beam-reference.md), divided by cosh(lam)."""
    c, s, ch, sh = math.cos(lam), math.sin(lam), math.cosh(lam), math.sinh(lam)
    val = (1 + c * ch + mu * lam * (c * sh - s * ch) - jb * lam ** 3 * (s * ch + c * sh)
           + mu * jb * lam ** 4 * (1 - c * ch))
    return val / ch / (1 + mu * lam) / (1 + jb * lam ** 3)


@pytest.mark.parametrize("mu", sorted(TABLE))
def test_clamped_tip_mass_table(mu):
    lam = eigenvalue_roots(3, mu, 0.0)
    # the table has 9-10 significant digits: agreement to its last digit (<= 1e-8 absolute)
    assert np.max(np.abs(lam - np.array(TABLE[mu]))) < 1e-8


def test_pinned_free_values_and_equation():
    lam = eigenvalue_roots(3, 0.0, 0.0, 0.0)
    assert np.max(np.abs(lam - np.array(PINNED_FREE))) < 1e-8
    for l in lam:  # tan(l) = tanh(l)
        assert abs(math.sin(l) * math.cosh(l) - math.cos(l) * math.sinh(l)) / math.cosh(l) < 1e-12


@pytest.mark.parametrize("mu,jb", [(0.0, 0.0), (0.386, 0.0), (0.3, 0.01), (1.0, 0.1), (0.05, 1.0),
                                   (5.0, 0.002)])
def test_closed_form_with_rotary_inertia_vanishes_at_roots(mu, jb):
    lam = eigenvalue_roots(6, mu, jb)
    assert np.all(np.diff(lam) > 0.5)
    for l in lam:
        assert abs(closed_form(l, mu, jb)) < 1e-10
    # no root missed: the closed form changes sign exactly 6 times up to the 6th root (+ margin)
    grid = np.linspace(1e-3, lam[-1] + 0.5 * (lam[-1] - lam[-2]), 20000)
    vals = np.array([closed_form(g, mu, jb) for g in grid])
    assert np.count_nonzero(np.sign(vals[1:]) != np.sign(vals[:-1])) == 6


def test_ten_modes_clamped_free_asymptote():
    lam = eigenvalue_roots(10, 0.0, 0.0)
    # cos(l) cosh(l) = -1  ->  l_j -> (2j - 1) pi / 2, correction ~ 2 (-1)^j exp(-l_j)
    for j, l in enumerate(lam, start=1):
        assert abs(math.cos(l) + 1.0 / math.cosh(l)) < 1e-12
        if j >= 4:
            assert abs(l - (2 * j - 1) * math.pi / 2) < 3 * math.exp(-l)


def test_huge_hub_inertia_recovers_clamped():
    clamped = eigenvalue_roots(5, 0.4, 0.01)
    for jh, tol in ((1e4, 1e-4), (1e8, 1e-8)):
        pinned = eigenvalue_roots(5, 0.4, 0.01, jh)
        assert np.max(np.abs(pinned - clamped) / clamped) < tol
    # a light hub makes the joint free: frequencies go up, not down
    assert np.all(eigenvalue_roots(5, 0.4, 0.01, 0.1) > clamped)


def _beam():
    return BeamData(length_m=0.7, ei_n_m2=3.1, rho_a_kg_m=0.12, tip_mass_kg=0.05,
                    tip_inertia_kg_m2=2e-4, hub_inertia_kg_m2=0.003)


@pytest.mark.parametrize("boundary", ["clamped", "pinned-hub"])
def test_shapes_satisfy_boundary_conditions_and_ode(boundary):
    b = _beam()
    L, EI = b.length_m, b.ei_n_m2
    for m in exact_modes(b, 8, boundary):
        w2 = m.omega_rad_s ** 2
        scale = max(abs(m.derivative(L, k)) * m.beta_per_m ** (3 - k) for k in range(4))
        assert abs(m.shape(0.0)) < 1e-10 * scale
        if boundary == "clamped":
            assert abs(m.slope(0.0)) < 1e-10 * scale
        else:  # EI phi''(0) = -J_h w^2 phi'(0)
            assert abs(EI * m.curvature(0.0) + b.hub_inertia_kg_m2 * w2 * m.slope(0.0)) \
                < 1e-9 * EI * scale
        # tip: EI phi''(L) = J w^2 phi'(L),  EI phi'''(L) = -M w^2 phi(L)
        assert abs(EI * m.curvature(L) - b.tip_inertia_kg_m2 * w2 * m.slope(L)) < 1e-9 * EI * scale
        assert abs(EI * m.derivative(L, 3) + b.tip_mass_kg * w2 * m.shape(L)) < 1e-9 * EI * scale
        # field equation EI phi'''' = rhoA w^2 phi, checked by finite differences of phi''
        x = np.linspace(0.1, 0.6, 7)
        h = 1e-3
        d4 = (m.curvature(x + h) - 2 * m.curvature(x) + m.curvature(x - h)) / h ** 2
        rhs = b.rho_a_kg_m * w2 / EI * m.shape(x)
        assert np.max(np.abs(d4 - rhs)) < 1e-4 * m.beta_per_m ** 4 * np.max(np.abs(m.shape(x))) + 1e-6 * scale * m.beta_per_m
        assert m.shape(L) > 0


def test_classic_coefficients_match_stable_basis():
    b = _beam()
    for m in exact_modes(b, 5):
        c1, c2, c3, c4 = m.coefficients
        x = np.linspace(0, b.length_m, 11)
        bx = m.beta_per_m * x
        classic = c1 * np.cos(bx) + c2 * np.sin(bx) + c3 * np.cosh(bx) + c4 * np.sinh(bx)
        assert np.allclose(classic, m.shape(x), rtol=0, atol=1e-9 * np.max(np.abs(m.shape(x))))


@settings(max_examples=30)
@given(mu=hs.floats(0.0, 200.0), jb=hs.floats(0.0, 2.0), jh=hs.one_of(hs.none(), hs.floats(0.0, 50.0)))
def test_random_payloads_roots_match_closed_form_and_fe(mu, jb, jh):
    """Property: any payload/hub -> roots of the closed form (clamped) and of the FE model."""
    n = 4
    lam = eigenvalue_roots(n, mu, jb, jh)
    assert np.all(np.diff(lam) > 0) and lam[0] > 0
    if jh is None:
        for l in lam:
            assert abs(closed_form(l, mu, jb)) < 1e-9
    b = BeamData(1.0, 1.0, 1.0, mu, jb, 0.0 if jh is None else jh)
    fe = fe_frequencies(b, n, "clamped" if jh is None else "pinned-hub", n_elements=60)
    assert np.max(np.abs(fe - lam ** 2) / lam ** 2) < 1e-5
