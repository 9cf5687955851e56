"""Design speed-ups give the previous implementation's numbers: the blocked forced-response recursion
against python-control's ``forced_response`` (scipy ``dlsim``) on the design's own closed loops, and
the whole PARAMS dict (K_s, margins, root-locus optima, certificates) against the old route run in the
same test (python-control/scipy responses, cvxpy SDPs, per-gain loops), with keep and auto PID."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


def _old_vc_peak(case, gain, spec):
    """The previous ``fltune.strain_gain._vc_peak`` (python-control forced_response -> scipy dlsim)."""
    import control as ct
    from fltune.strain_gain import manoeuvre
    if not math.isfinite(spec.velocity_limit) or spec.vc_fraction <= 0 or gain == 0:
        return 0.0
    t, theta_d = manoeuvre(spec.manoeuvre_rad, spec.velocity_limit, spec.accel_limit, case.loop.dt,
                           spec.settle_s)
    cl = case.loop.closed_loop(gain)
    u = np.zeros((cl.ninputs, len(t)))
    u[cl.input_index["theta_d"]] = theta_d
    return float(np.max(np.abs(ct.forced_response(cl, T=t, U=u).outputs[cl.output_index["v_c"]])))


def test_blocked_recursion_equals_dlsim_on_random_systems():
    from scipy import signal
    from fltune.stages.design.recursion import forced_response_siso
    rng = np.random.default_rng(3)
    for n, N, block in ((1, 7, 64), (5, 300, 64), (12, 2001, 50), (8, 129, 1)):
        A = rng.normal(size=(n, n))
        A *= 0.97 / max(abs(np.linalg.eigvals(A)))       # stable, non-normal
        b, c, d = rng.normal(size=n), rng.normal(size=n), float(rng.normal())
        u = rng.normal(size=N)
        _, y, _ = signal.dlsim((A, b[:, None], c[None, :], [[d]], 1.0), u)
        got = forced_response_siso(A, b, c, d, u, block=block)
        np.testing.assert_allclose(got, y[:, 0], rtol=1e-10, atol=1e-12 * np.max(np.abs(y)))


def _old_peak(J, b, kp, ki, kd):
    """The previous ``fltune.joint_gains._peaks_fast`` (scipy.signal.step)."""
    from scipy import signal
    poles = np.roots([J, kd + b, kp, ki])
    if np.any(poles.real >= 0):
        return math.inf
    t = np.linspace(0.0, 12.0 / float(np.min(-poles.real)), 2500)
    return float(np.max(signal.step(signal.lti([kd, kp, ki], [J, kd + b, kp, ki]), T=t)[1]))


def _old_ratio(inertia, viscous, kp, ki, kd):
    """The previous ``fltune.joint_gains.coupling_velocity_peak_ratio`` (scipy.signal.step)."""
    from scipy import signal
    poles = np.roots([inertia, kd + viscous, kp, ki])
    slow = float(np.min(np.abs(poles.real[np.abs(poles.real) > 0]))) if np.any(poles.real) else 1.0
    t = np.linspace(0.0, 12.0 / slow, 20001)
    return float(np.max(signal.step(signal.lti([kd, kp, ki], [inertia, kd + viscous, kp, ki]), T=t)[1]))


def test_step_response_equals_scipy_step():
    from scipy import signal
    from fltune.stages.design.recursion import step_response
    for num, den, tf in (([2.0, 30.0, 40.0], [0.1, 2.5, 30.0, 40.0], 3.0), ([1.0], [1.0, 1.0], 8.0),
                         ([0.5, 1.0], [1.0, 0.4, 4.0], 20.0)):
        t = np.linspace(0.0, tf, 2500)
        _, y = signal.step(signal.lti(num, den), T=t)
        np.testing.assert_allclose(step_response(num, den, t), y, rtol=1e-10, atol=1e-13)


def _old_response(sys, w):
    """The previous ``steps.response``: eigen-decomposition, else one ``np.linalg.solve`` per frequency."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    T = sys.dt if sys.dt not in (None, True, 0) else 0.0
    z = np.exp(1j * w * T) if T else 1j * w
    lam, Vm = np.linalg.eig(A)
    if np.linalg.cond(Vm) < 1e8:
        Bt = np.linalg.solve(Vm, B)[:, 0]
        Ct = (C @ Vm)[0]
        return (Ct * Bt) @ (1.0 / (z[None, :] - lam[:, None])) + D[0, 0]
    I = np.eye(A.shape[0])
    out = np.empty(len(w), complex)
    for k, zk in enumerate(z):
        out[k] = (C @ np.linalg.solve(zk * I - A, B))[0, 0] + D[0, 0]
    return out


def _old_certificates(bd, cases):
    """The previous ``steps.certificates``: ||BP|| solved again at every payload."""
    from fltune.certify import small_gain_bounds
    from fltune.stages.design.steps import Certificates
    rc = [small_gain_bounds(bd.analog, c.loop_c.joint.G()) for c in cases]
    rd = [small_gain_bounds(bd.digital, c.loop.joint.G()) for c in cases]
    bc, bdd = min(r["bound"] for r in rc), min(r["bound"] for r in rd)
    loose = min(min(r["bound_loose"] for r in rc), min(r["bound_loose"] for r in rd))
    return Certificates(rc, rd, bc, bdd, min(bc, bdd), loose)


def _old_feasible(cases, gain, spec):
    """The previous ``strain_gain._feasible``: every figure (the v_c simulation too) at every gain."""
    from fltune.strain_gain import constraint_violation, evaluate_gain
    if abs(gain) >= spec.certified_bound:
        return "small-gain certificate"
    for c in cases:
        v = constraint_violation(evaluate_gain(c, gain, spec), spec)
        if v:
            return v
    return None


def _old_zeta1_many(self, gains):
    """The previous per-gain loop (``_worst`` in the sweep, ``zeta1`` in the root-locus table)."""
    from fltune.strain_gain import first_mode_damping
    return np.array([first_mode_damping(self.loop.joint.poles(), self.loop.dt, self.region) if g == 0
                     else first_mode_damping(self.loop.poles(float(g)), self.loop.dt, self.region)
                     for g in gains])


def _old_root_locus_roots(loop, gains, sign):
    """The previous route: python-control's ``root_locus_map`` (roots at infinity as NaN)."""
    from fltune.strain_gain import root_locus
    loci, _ = root_locus(loop, gains, sign)
    return np.where(np.isfinite(loci), loci, np.nan)


def _old_design(model, **kw):
    """``design_parameters`` with every replaced piece put back: python-control/scipy responses and
    simulations, the cvxpy SDPs and the LMI-only circle search, per-gain eigenvalues, the eager
    feasibility check, ||BP|| per payload, uncached poles."""
    import fltune.certify as cert
    import fltune.joint_gains as jg
    import fltune.strain_gain as sgm
    from fltune.stages.design import design_parameters, steps
    patches = [(sgm, "_vc_peak", _old_vc_peak), (jg, "_peaks_fast", _old_peak),
               (jg, "coupling_velocity_peak_ratio", _old_ratio), (cert, "SDP_BACKEND", "cvxpy"),
               (steps, "response", _old_response), (steps, "certificates", _old_certificates),
               (sgm, "_feasible", _old_feasible), (sgm, "root_locus_roots", _old_root_locus_roots),
               (sgm.LoopCase, "zeta1_many", _old_zeta1_many),
               (sgm.LoopCase, "poles", lambda self, gain: self.loop.poles(gain))]
    saved = [(obj, name, getattr(obj, name)) for obj, name, _ in patches]
    try:
        for obj, name, value in patches:
            setattr(obj, name, value)
        return design_parameters(model, **kw)
    finally:
        for obj, name, value in saved:
            setattr(obj, name, value)


@pytest.fixture(scope="module", params=[None, "auto"], ids=["pid-keep", "pid-auto"])
def old_and_new(request):
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    model = build_model(load_robot(RECIPE))
    kw = {"pid": request.param} if request.param else {}
    old = _old_design(model, **kw)
    new = design_parameters(model, **kw)
    return old, new


def _flat(d, prefix=""):
    """Every number of a nested dict/list, keyed by its path."""
    out = {}
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        if isinstance(v, (dict, list, tuple)):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = float(v)
    return out


def _sdp_key(k: str) -> bool:
    """Figures that come out of an SDP (solver precision ~1e-8, not rounding): the H-infinity norms
    and the small-gain bounds built from them."""
    return "small_gain" in k


def test_every_number_equals_the_old_route(old_and_new):
    """Every number of PARAMS to 1e-9 relative, the SDP figures to 1e-7 (two formulations of the same
    LMI solved by Clarabel to its 1e-8 tolerance; their difference to the sweep to 1e-7 absolute)."""
    old, new = old_and_new
    ks_old, ks_new = old["strain_feedback"]["gain"], new["strain_feedback"]["gain"]
    assert ks_old != 0.0
    assert ks_new == pytest.approx(ks_old, rel=1e-9)
    fo, fn = _flat(old), _flat(new)
    assert fo.keys() == fn.keys()
    # a circle criterion the LMI-only search could not finish (one bisection LMI 'optimal_inaccurate'
    # with auto PID) has a sector now: checked against the LMI and the frequency test in
    # tests/test_certify_backends.py, not here
    unsolved = [n for n in ("circle", "circle_discrete") if "not solved" in old["certificates"][n]["detail"]]
    for n in unsolved:
        assert new["certificates"][n]["sector_lower"] > 0
        fo = {k: v for k, v in fo.items() if not k.startswith(f"certificates.{n}.")}

    def same(k):
        a, b = fo[k], fn[k]
        if math.isnan(a) and math.isnan(b):
            return True
        if k.endswith("relative_difference"):
            return abs(a - b) < 1e-7
        return b == pytest.approx(a, rel=1e-7 if _sdp_key(k) else 1e-9, abs=1e-12)
    bad = {k: (fo[k], fn[k]) for k in fo if not same(k)}
    assert not bad
    assert sum(_sdp_key(k) for k in fo) > 50                 # the certificates are compared
    assert any("vc_peak" in k for k in fo)          # the figure the recursion computes is compared
    assert any("root_locus_continuous" in k for k in fo)
    assert old["vbpsmc"]["pid_auto"]["velocity_peak_ratio"] > 0     # auto PID ran (its peaks compared)
    # verdicts: certified or not, the circle sectors bit for bit
    assert new["strain_feedback"]["certified"] == old["strain_feedback"]["certified"]
    for n in {"circle", "circle_discrete"} - set(unsolved):
        assert new["certificates"][n] == old["certificates"][n]
    assert new["warnings"] == [w for w in old["warnings"] if "circle criterion not evaluated" not in w]


def test_schur_response_equals_per_frequency_solve():
    """Random systems, a defective one (Jordan block: the eigenvector route is unusable) and the
    design's own joint loop: the Schur back-substitution against one LU solve per frequency."""
    import control as ct
    from fltune.freqresp import response_schur, response_solve
    rng = np.random.default_rng(5)
    cases = []
    for n in (1, 4, 13):
        A = rng.normal(size=(n, n)) - 2.5 * np.eye(n)
        cases.append((A, rng.normal(size=(n, 1)), rng.normal(size=(1, n)), rng.normal(size=(1, 1))))
    J = np.diag([-1.0, -1.0, -1.0]) + np.diag([1.0, 1.0], 1)          # one 3x3 Jordan block
    cases.append((J, np.ones((3, 1)), np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1))))
    w = np.logspace(-2, 3, 700)
    for A, B, C, D in cases:
        for z in (1j * w, np.exp(1j * w * 1e-3)):
            ref = np.array([(C @ np.linalg.solve(zk * np.eye(len(A)) - A, B))[0, 0] + D[0, 0] for zk in z])
            np.testing.assert_allclose(response_schur(A, B, C, D, z), ref, rtol=1e-10)
            np.testing.assert_allclose(response_solve(A, B, C, D, z), ref, rtol=1e-14)
    # the Jordan block in closed form: C (sI - J)^-1 B = sum_k 1/(s+1)^k, k = 1..3
    s = 1j * w
    np.testing.assert_allclose(response_schur(*cases[-1], s),
                               1 / (s + 1) + 1 / (s + 1) ** 2 + 1 / (s + 1) ** 3, rtol=1e-12)


def test_stacked_damping_and_root_locus_equal_the_per_gain_ones():
    from fltune.model import load_model
    from fltune.stages.design import design
    import fltune.strain_gain as sgm
    res = design(load_model(RECIPE), payload_points=1, circle=False)
    c = res.cases[0]
    g = np.concatenate([[0.0], np.linspace(-900.0, 2100.0, 37)])
    np.testing.assert_array_equal(c.zeta1_many(g), [c.zeta1(float(k)) for k in g])
    gains = np.linspace(0.0, 2000.0, 41)[1:]
    loci, _ = sgm.root_locus(c.loop_c, gains, +1)
    got = sgm.root_locus_roots(c.loop_c, gains, +1)
    for a, b in zip(loci, got):
        np.testing.assert_array_equal(np.sort_complex(a[np.isfinite(a)]), np.sort_complex(b))
