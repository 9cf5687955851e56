"""Design speed-ups give the previous implementation's numbers: the blocked forced-response recursion
against python-control's ``forced_response`` (scipy ``dlsim``) on the design's own closed loops, and
K_s with its margins from the whole strain-gain step computed here by the old route."""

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


@pytest.fixture(scope="module")
def old_and_new():
    import fltune.joint_gains as jg
    import fltune.strain_gain as sgm
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    model = build_model(load_robot(RECIPE))
    saved = sgm._vc_peak, jg._peaks_fast, jg.coupling_velocity_peak_ratio
    sgm._vc_peak, jg._peaks_fast, jg.coupling_velocity_peak_ratio = _old_vc_peak, _old_peak, _old_ratio
    try:
        old = design_parameters(model)
    finally:
        sgm._vc_peak, jg._peaks_fast, jg.coupling_velocity_peak_ratio = saved
    new = design_parameters(model)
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


def test_strain_gain_and_margins_equal_old_route(old_and_new):
    old, new = old_and_new
    ks_old, ks_new = old["strain_feedback"]["gain"], new["strain_feedback"]["gain"]
    assert ks_old != 0.0
    assert ks_new == pytest.approx(ks_old, rel=1e-9)
    fo, fn = _flat(old), _flat(new)
    assert fo.keys() == fn.keys()
    bad = {k: (fo[k], fn[k]) for k in fo
           if not (math.isnan(fo[k]) and math.isnan(fn[k])) and fn[k] != pytest.approx(fo[k], rel=1e-9, abs=1e-12)}
    assert not bad
    assert any("vc_peak" in k for k in fo)          # the figure the recursion computes is compared
    assert old["vbpsmc"]["pid_auto"]["velocity_peak_ratio"] > 0     # auto PID ran (its peaks compared)
