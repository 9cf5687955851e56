"""The LMIs written for Clarabel directly (fltune.lmi, the default) against the previous cvxpy
formulations (``certify.SDP_BACKEND = "cvxpy"``): the same norms to solver precision, the same
feasible/infeasible verdicts, the same circle-criterion sectors, on random stable and unstable
systems, continuous and discrete, and on the paper recipe's loops (nominal and perturbed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import fltune.certify as cert
from fltune.errors import FltuneError

RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture
def backend(monkeypatch):
    def use(name):
        monkeypatch.setattr(cert, "SDP_BACKEND", name)
    yield use


def _both(backend, f):
    out = {}
    for name in ("cvxpy", "clarabel"):
        backend(name)
        try:
            out[name] = f()
        except FltuneError as exc:
            out[name] = exc
    return out["cvxpy"], out["clarabel"]


def _random_stable(rng, n, m, p, discrete):
    A = rng.normal(size=(n, n))
    if discrete:
        A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    else:
        A -= (max(np.linalg.eigvals(A).real) + 0.3) * np.eye(n)
    return A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m))


def test_svec_is_clarabels_isometry():
    """svec(smat(p)) = p and <svec X, svec Y> = trace(X Y): the scaled triangle Clarabel's PSD cone
    is defined on (otherwise the LMI rows would be a different matrix)."""
    from fltune.lmi import svec, sym_basis
    rng = np.random.default_rng(0)
    for n in (1, 2, 5):
        E = sym_basis(n)
        p = rng.normal(size=E.shape[0])
        P = np.einsum("k,kij->ij", p, E)
        np.testing.assert_allclose(svec(P), p, rtol=0, atol=1e-15)
        X, Y = (lambda M: M + M.T)(rng.normal(size=(n, n))), (lambda M: M + M.T)(rng.normal(size=(n, n)))
        assert svec(X) @ svec(Y) == pytest.approx(np.trace(X @ Y), rel=1e-13)


def test_clarabel_psd_cone_orientation_on_a_known_sdp():
    """min t s.t. [[t, a], [a, 1]] >= 0 has t = a^2; with a 3x3 coupling the optimum is
    lambda_max-type closed form: min t s.t. t I - M >= 0 is lambda_max(M) (non-diagonal M, so a
    transposed triangle would give a different matrix and a different value)."""
    from fltune.lmi import solve_conic
    rng = np.random.default_rng(1)
    M = rng.normal(size=(4, 4))
    M = M + M.T
    status, x = solve_conic([1.0], [(-M, np.eye(4)[None])])
    assert status == "optimal"
    assert x[0] == pytest.approx(np.linalg.eigvalsh(M)[-1], rel=1e-7)


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("n,m,p", [(3, 1, 1), (7, 1, 1), (6, 2, 3), (11, 1, 1)])
def test_brl_norm_same_as_cvxpy_and_sweep(backend, discrete, n, m, p):
    import control as ct
    rng = np.random.default_rng(100 * n + 10 * m + p + discrete)
    A, B, C, D = _random_stable(rng, n, m, p, discrete)
    sys = ct.ss(A, B, C, D, 1.0 if discrete else 0)
    old, new = _both(backend, lambda: cert.hinf_norm(sys))
    assert new.norm == pytest.approx(old.norm, rel=1e-7)
    # an upper bound of every sampled gain, and close to the peak (hinf_norm's own check is 1e-3)
    assert new.norm >= new.sweep * (1 - 1e-7) and new.rel_diff < 1e-4
    assert new.states == old.states


@pytest.mark.parametrize("discrete", [False, True])
def test_unstable_system_fails_in_both(backend, discrete):
    """The certificate must FAIL for an unstable system (no norm, no bound), in both formulations."""
    import control as ct
    rng = np.random.default_rng(7)
    A, B, C, D = _random_stable(rng, 5, 1, 1, discrete)
    A = A + (1.2 * np.eye(5) if discrete else 0.6 * np.eye(5) + np.diag([0, 0, 0, 0, 2.0]))
    sys = ct.ss(A, B, C, D, 1.0 if discrete else 0)
    old, new = _both(backend, lambda: cert.hinf_norm(sys))
    assert isinstance(old, FltuneError) and isinstance(new, FltuneError)


@pytest.mark.parametrize("discrete", [False, True])
def test_circle_lmi_margins_and_verdicts_same_as_cvxpy(backend, discrete):
    """The S-procedure LMI margin s (feasible when s > 0) on random stable systems and sector
    widths: same sign (verdict) and the same value to solver precision, with both feasible and
    infeasible cases among them."""
    rng = np.random.default_rng(11 + discrete)
    verdicts = []
    for n in (3, 6, 9):
        A, B, C, _ = _random_stable(rng, n, 1, 1, discrete)
        Ab, Bb, Cb, _, _ = cert.balanced_realization(A, B, C, np.zeros((1, 1)), discrete=discrete)
        for k in (0.05, 1.0, 20.0):
            old, new = _both(backend, lambda: cert._circle_lmi(Ab, Bb, Cb, k, discrete=discrete))
            assert (old > 1e-9) == (new > 1e-9)
            assert new == pytest.approx(old, abs=1e-7)
            verdicts.append(new > 1e-9)
    assert any(verdicts) and not all(verdicts)


def _loop(num, den, dt=0):
    import control as ct
    return ct.ss(ct.tf(num, den, dt) if dt else ct.tf(num, den))


@pytest.mark.parametrize("num,den,kind", [
    ([0.5], [1, 1.0], "global"),                      # Re L > -1 everywhere: whole sector [0, 1]
    ([30.0, 20.0], [1, 1.2, 2.0, 0.0], "sector"),     # integrator: only [k1, 1]
    ([-2.0], [1, 1.0], "none"),                       # positive feedback, gain 2: must FAIL
])
def test_circle_criterion_same_outcome_as_cvxpy(backend, num, den, kind):
    old, new = _both(backend, lambda: cert.circle_criterion(_loop(num, den), 5.0))
    assert new == old               # certified flag, k1 (bit for bit), torque bound, detail
    got = "global" if new.certified else ("none" if math.isnan(new.sector_lower) else "sector")
    assert got == kind


def test_double_integrator_sector_is_the_frequency_domain_one(backend):
    """Double integrator + lead: at k1 -> 0 the transformed loop has poles at -4e-9 and its balanced
    realisation drops states (HSV < 1e-11 sigma_max), so the LMI alone 'certifies' [1e-8, 1] on a
    truncated model (margin 0.43) although the circle test fails there. The previous search took that
    (it asked the LMI at 1e-8 first); the screened search returns the sector where the frequency test
    and the LMI agree, and it must FAIL (not certify) every k1 where the frequency test fails."""
    L = _loop([4.0, 1.0], [1, 2.0, 5.0, 0.0, 0.0])
    old, new = _both(backend, lambda: cert.circle_criterion(L, 5.0))
    A, B, C = (np.asarray(x, float) for x in (L.A, L.B, -np.asarray(L.C)))
    stable = lambda M: bool(np.max(np.linalg.eigvals(M).real) < -1e-9)      # noqa: E731
    circle_test = cert._circle_frequency_test(A, B, C, 0, stable)
    assert old.sector_lower == pytest.approx(1e-8) and not circle_test(1e-8)   # the old over-claim
    k1 = new.sector_lower
    assert 0.1 < k1 < 0.3 and circle_test(k1) and not circle_test(10 ** (math.log10(k1) - 0.05))


def test_discrete_circle_criterion_same_outcome_as_cvxpy(backend):
    import control as ct
    L = ct.sample_system(ct.ss(ct.tf([30.0, 20.0], [1, 1.2, 2.0, 0.0])), 0.01, "zoh")
    old, new = _both(backend, lambda: cert.circle_criterion(L, 5.0))
    assert new == old and not new.certified and 0 < new.sector_lower < 1


def test_screened_sector_search_falls_back_on_a_lying_screen():
    """A screen that disagrees with the LMI cannot change the outcome: the LMI confirms the ends
    of the final bracket, and on disagreement the search is redone with the LMI alone."""
    boundary = 0.0123
    lmi = lambda k1: k1 >= boundary                     # noqa: E731  monotone, as the LMI
    exact = cert._sector_search(lmi, stable_open=False)[0]
    for screen in (lambda k1: True, lambda k1: False, lambda k1: k1 >= 0.5, lambda k1: k1 >= 1e-5):
        assert cert._sector_search_screened(lmi, screen, stable_open=False) == exact
    assert cert._sector_search_screened(lambda k1: True, lambda k1: False, True) == ("global", 0.0)
    assert cert._sector_search_screened(lambda k1: False, lambda k1: True, True)[0] == "none"


@pytest.fixture(scope="module")
def paper_cases():
    from fltune.model import load_model
    from fltune.stages.design import design
    res = design(load_model(RECIPE), payload_points=3)
    return res.steps["band"], res.cases, res


def test_paper_recipe_small_gain_bounds_same_as_cvxpy(backend, paper_cases):
    bd, cases, _ = paper_cases
    for c in (cases[0], cases[-1]):
        for bp, G in ((bd.analog, c.loop_c.joint.G()), (bd.digital, c.loop.joint.G())):
            old, new = _both(backend, lambda: cert.small_gain_bounds(bp, G))
            assert new["bound"] == pytest.approx(old["bound"], rel=1e-7)
            assert new["bound_loose"] == pytest.approx(old["bound_loose"], rel=1e-7)


def test_paper_recipe_perturbed_and_scaled_loops(backend, paper_cases):
    """Perturbed paper loops: G scaled by 1e-4 (a gauge near a node: tiny norm), a 3 % faster
    first mode (A perturbed), and a discrete loop; the bound follows the scaling exactly and both
    formulations agree."""
    import control as ct
    bd, cases, _ = paper_cases
    G = cases[0].loop.joint.G()
    Gs = ct.ss(G.A, G.B, 1e-4 * np.asarray(G.C), G.D, G.dt)
    old, new = _both(backend, lambda: cert.small_gain_bounds(bd.digital, Gs))
    base = cert.small_gain_bounds(bd.digital, G)
    assert new["bound"] == pytest.approx(old["bound"], rel=1e-7)
    assert new["bound"] == pytest.approx(1e4 * base["bound"], rel=1e-6)
    Gc = cases[0].loop_c.joint.G()
    Ap = np.asarray(Gc.A) * 1.03
    Gp = ct.ss(Ap, Gc.B, Gc.C, Gc.D)
    old, new = _both(backend, lambda: cert.small_gain_bounds(bd.analog, Gp))
    assert new["bound"] == pytest.approx(old["bound"], rel=1e-7)


def test_paper_recipe_circle_same_as_cvxpy(backend, paper_cases):
    _, _, res = paper_cases
    L = res.joint_loop
    old, new = _both(backend, lambda: cert.circle_criterion(L, 7.9))
    assert new == old
    assert not new.certified and 0 < new.sector_lower < 1      # the saturation is not global here


def test_paper_recipe_auto_pid_discrete_circle_solved_where_the_lmi_only_search_failed(backend):
    """With --pid auto the LMI-only search met an 'optimal_inaccurate' LMI in its bisection and gave
    up (design: "circle criterion not evaluated"). The screened search solves the LMI only at the
    ends of its bracket: its sector is certified by the LMI (margin > 0) and the frequency test fails
    one bracket width below it, where the LMI must FAIL too."""
    from fltune.model import load_model
    from fltune.stages.design import design
    res = design(load_model(RECIPE), pid="auto")
    L = res.joint_loop
    backend("cvxpy")
    with pytest.raises(FltuneError, match="not optimal"):
        cert.circle_criterion(L, 7.9)
    backend("clarabel")
    r = cert.circle_criterion(L, 7.9)
    k1 = r.sector_lower
    assert not r.certified and 0.05 < k1 < 0.5
    A, B, C = (np.asarray(x, float) for x in (L.A, L.B, -np.asarray(L.C)))
    stable = lambda M: bool(np.max(np.abs(np.linalg.eigvals(M))) < 1 - 1e-12)    # noqa: E731
    test = cert._circle_frequency_test(A, B, C, L.dt, stable)
    below = 10 ** (math.log10(k1) - 0.05)
    assert test(k1) and not test(below)
    for k, sign in ((k1, 1), (below, -1)):
        Ak = A + k * B @ C
        Ab, Bb, Cb, _, _ = cert.balanced_realization(Ak, B, C, np.zeros((1, 1)), discrete=True)
        assert sign * cert._circle_lmi(Ab, Bb, Cb, 1 - k, discrete=True) > 0
