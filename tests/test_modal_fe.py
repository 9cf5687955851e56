"""Exact modes against a second method (Hermite-cubic FE), quadrature and invariants (budget: < 8 s).

- exact vs FE frequencies (numerics-notes.md: 200 elements reproduce mode 1 to ~1e-6);
- FE rigid rotation r^T M r = link + payload (+ hub) inertia about the joint (exact closed form);
- orthogonality/normalisation of the shapes by adaptive quadrature (scipy.integrate.quad);
- Rayleigh quotient of admissible trial functions is an upper bound of omega_1^2;
- pinned-hub (free-joint) modes are orthogonal to the rigid rotation (zero net angular momentum).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from fltune.modal import BeamData, exact_modes, fe_frequencies, fe_matrices

BEAMS = {
    "paper-like": BeamData(0.5, 2.294, 0.10368, 0.02, 1e-7, 0.0993),
    "bare": BeamData(1.2, 40.0, 0.8, 0.0, 0.0, 0.01),
    "heavy rotary": BeamData(0.8, 15.0, 0.3, 0.5, 2e-3, 0.02),
}


@pytest.mark.parametrize("name", sorted(BEAMS))
@pytest.mark.parametrize("boundary", ["clamped", "pinned-hub"])
def test_exact_vs_finite_elements(name, boundary):
    b = BEAMS[name]
    ex = np.array([m.omega_rad_s for m in exact_modes(b, 6, boundary)])
    fe = fe_frequencies(b, 6, boundary, n_elements=150)
    rel = np.abs(ex - fe) / ex
    assert np.all(rel[:3] < 1e-6)
    assert np.all(rel < 1e-4)
    # FE with consistent mass is an upper bound (Rayleigh-Ritz) and converges with refinement
    coarse = fe_frequencies(b, 6, boundary, n_elements=8)
    assert np.all(coarse >= ex * (1 - 1e-9))
    assert np.all(np.abs(coarse - ex) / ex >= rel - 1e-9)


@pytest.mark.parametrize("hub", [0.0, 0.02])
def test_fe_rigid_rotation_inertia_is_exact(hub):
    # the rigid rotation needs the hub rotation DOF: the pinned-hub matrices (w(0) = 0 is kept)
    import dataclasses
    b = dataclasses.replace(BEAMS["heavy rotary"], hub_inertia_kg_m2=hub)
    K, M, x, free = fe_matrices(b, "pinned-hub", n_elements=40)
    full = np.zeros(2 * len(x))
    full[0::2] = x       # translations: w = x
    full[1::2] = 1.0     # rotations: w' = 1
    r = full[free]
    expected = b.rho_a_kg_m * b.length_m ** 3 / 3 + b.tip_mass_kg * b.length_m ** 2 \
        + b.tip_inertia_kg_m2 + hub
    assert np.max(np.abs(K @ r)) < 1e-9 * np.max(np.abs(K))   # rigid rotation is strain-free
    assert r @ M @ r == pytest.approx(expected, rel=1e-12)


def _inner(b, f, g, boundary):
    L = b.length_m
    val = quad(lambda x: b.rho_a_kg_m * f.shape(x) * g.shape(x), 0, L, limit=200,
               epsabs=1e-13, epsrel=1e-12)[0]
    val += b.tip_mass_kg * f.shape(L) * g.shape(L) + b.tip_inertia_kg_m2 * f.slope(L) * g.slope(L)
    if boundary == "pinned-hub":
        val += b.hub_inertia_kg_m2 * f.slope(0.0) * g.slope(0.0)
    return val


@pytest.mark.parametrize("boundary", ["clamped", "pinned-hub"])
def test_orthonormal_by_quadrature(boundary):
    b = BEAMS["heavy rotary"]
    modes = exact_modes(b, 5, boundary)
    gram = np.array([[_inner(b, f, g, boundary) for g in modes] for f in modes])
    assert np.max(np.abs(gram - np.eye(5))) < 1e-9
    # stiffness orthogonality: int EI phi_i'' phi_j'' = omega_i^2 delta_ij
    om2 = np.array([m.omega_rad_s ** 2 for m in modes])
    kmat = np.array([[quad(lambda x: b.ei_n_m2 * f.curvature(x) * g.curvature(x), 0, b.length_m,
                           limit=200, epsabs=1e-11 * om2[-1], epsrel=1e-11)[0] for g in modes]
                     for f in modes])
    assert np.max(np.abs(kmat - np.diag(om2)) / om2[None, :]) < 1e-8


def test_rayleigh_quotient_is_upper_bound_of_omega1():
    for b in BEAMS.values():
        L = b.length_m
        w1 = exact_modes(b, 1)[0].omega_rad_s
        # admissible trial functions (psi(0) = psi'(0) = 0): x^2 and the tip-load static shape
        # (x^2 gives 20 EI/(rhoA L^4) = 1.62 omega_1^2 on the bare cantilever, the static shape ~1.01)
        for psi, d1, d2, bound in ((lambda x: x ** 2, lambda x: 2 * x, lambda x: 2.0 + 0 * x, 1.7),
                                   (lambda x: x ** 2 * (3 * L - x), lambda x: 6 * L * x - 3 * x ** 2,
                                    lambda x: 6 * L - 6 * x, 1.05)):
            num = quad(lambda x: b.ei_n_m2 * d2(x) ** 2, 0, L)[0]
            den = quad(lambda x: b.rho_a_kg_m * psi(x) ** 2, 0, L)[0] + b.tip_mass_kg * psi(L) ** 2 \
                + b.tip_inertia_kg_m2 * d1(L) ** 2
            r = num / den
            assert w1 ** 2 <= r
            assert r < bound * w1 ** 2     # and not a vacuous one


def test_pinned_hub_modes_carry_no_angular_momentum():
    b = BEAMS["heavy rotary"]
    L = b.length_m
    for m in exact_modes(b, 5, "pinned-hub"):
        h = quad(lambda x: b.rho_a_kg_m * x * m.shape(x), 0, L, epsabs=1e-13)[0] \
            + b.tip_mass_kg * L * m.shape(L) + b.tip_inertia_kg_m2 * m.slope(L) \
            + b.hub_inertia_kg_m2 * m.slope(0.0)
        scale = np.sqrt(b.rho_a_kg_m * L ** 3 / 3 + b.tip_mass_kg * L ** 2 + b.hub_inertia_kg_m2)
        assert abs(h) < 1e-9 * scale
