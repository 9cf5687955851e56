"""The optional first-order low-pass on the PID derivative (controller.derivative_filter_hz, issue 12).

- PD-sat's derivative term equals scipy's lfilter of the error with the backward-Euler filter
  ``d_k = (T_f d_(k-1) + K_d (e_k - e_(k-1))) / (T_f + T)`` (an independent evaluation);
- VB-PSMC unsaturated: ``tau* - K_p e - K_i a`` is the same filter of its coupling error; saturated:
  the pulled-back error puts the filtered PID torque exactly on +-F (coefficient k_p + k_i T + k_d/(T_f + T));
- absent: the behaviour is today's (identical torques to a run without the key);
- the C runtime with the filter equals Python to 1e-9 in double.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from fltune.control import make_controller
from fltune.params import ControllerParams

from test_export_fixtures import GCC, compile_driver, fixture_params, rel_err, run_driver


def _params(**kw):
    base = dict(sample_rate_hz=1000.0, kp=150.0, ki=15.0, kd=6.5, torque_limit_nm=7.9,
                velocity_limit_rad_s=3.0, time_constant_s=0.1)
    base.update(kw)
    return ControllerParams(**base)


def _inputs(n=3000, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    theta_d = 0.5 * np.sin(2 * math.pi * 0.7 * t) + (t > 1.0) * 0.8
    theta = theta_d - 0.05 * np.sin(2 * math.pi * 3.0 * t) + 2.07e-5 * rng.integers(-2, 3, n)
    return theta_d, theta


def test_pd_sat_derivative_is_the_backward_euler_low_pass():
    fc = 40.0
    p = _params(torque_limit_nm=math.inf, derivative_filter_hz=fc)
    T, tf = 1e-3, 1.0 / (2 * math.pi * fc)
    c = make_controller("pd-sat", p)
    theta_d, theta = _inputs()
    c.reset(float(theta[0]))
    tau_star = []
    for a, b in zip(theta_d, theta):
        c.step(a, b, 0.0)
        tau_star.append(c.signals["torque_star"])
    err = theta_d - theta
    de = np.diff(np.r_[theta_d[0] - theta[0], err])        # first step: no reference kick
    d = lfilter([p.kd / (tf + T)], [1.0, -tf / (tf + T)], de)
    np.testing.assert_allclose(np.array(tau_star) - p.kp * err, d, rtol=0, atol=1e-10)
    # the filter does what it is for: one encoder count at rest kicks kd/(T_f + T), not kd/T
    assert p.kd / (tf + T) < 0.21 * p.kd / T


def test_vbpsmc_filtered_derivative_and_pull_back():
    fc = 30.0
    p = _params(derivative_filter_hz=fc, torque_limit_nm=2.0)
    T, tf = 1e-3, 1.0 / (2 * math.pi * fc)
    c = make_controller("vb-psmc", p)
    theta_d, theta = _inputs()
    c.reset(float(theta[0]))
    e_prev, d_prev, n_sat = 0.0, 0.0, 0
    for a, b in zip(theta_d, theta):
        c.step(a, b, 0.0)
        s = c.signals
        e, a_new = s["coupling_error"], s["integral"]
        d = (tf * d_prev + p.kd * (e - e_prev)) / (tf + T)
        # tau_vb = K_p e + K_i a + d with the committed (possibly pulled-back) e: on +-F when saturated
        assert p.kp * e + p.ki * a_new + d == pytest.approx(s["torque_vb"], abs=1e-9)
        n_sat += bool(s["saturated"])
        e_prev, d_prev = e, d
    assert 100 < n_sat < len(theta)       # both branches exercised


def test_absent_filter_is_todays_law():
    theta_d, theta = _inputs(800)
    for name in ("fl-vb-psmc", "pd-sat", "pid"):
        a, b = make_controller(name, _params()), make_controller(name, _params(derivative_filter_hz=None))
        a.reset(0.0)
        b.reset(0.0)
        for x, y in zip(theta_d, theta):
            assert a.step(x, y, 0.0) == b.step(x, y, 0.0)
    assert "derivative_filter" not in _params().to_dict()
    p = _params(derivative_filter_hz=25.0)
    assert ControllerParams.from_design_dict(p.to_dict()) == p


def test_bad_cutoff_is_rejected():
    from fltune.errors import InputError
    with pytest.raises(InputError, match="derivative_filter_hz"):
        _params(derivative_filter_hz=600.0)
    with pytest.raises(InputError, match="derivative_filter_hz"):
        _params(derivative_filter_hz=-1.0)


@pytest.mark.skipif(GCC is None, reason="gcc not installed")
@pytest.mark.parametrize("variant", ["fl-vb-psmc", "pd-sat"])
def test_c_runtime_matches_python_to_1e9(tmp_path, variant):
    from fltune.stages.export import write_exports
    from fltune.stages.export.vectors import make_test_vectors, read_csv, render_csv
    params = fixture_params()
    params["derivative_filter"] = {"cutoff_hz": 35.0}
    write_exports(params, tmp_path, formats=("c",), precision="double", controller=variant)
    cdir = tmp_path / "c"
    assert "FLTUNE_DERIVATIVE_FILTER" in (cdir / "fltune_params.h").read_text()
    vs = make_test_vectors(params, controller=variant, duration_s=10.0, plant="rigid")
    vec = tmp_path / "v.csv"
    vec.write_text(render_csv(vs))
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    compile_driver(cdir, tmp_path / "drv_f", double=False, extra=("-Wconversion",))  # strict float build
    c, py = run_driver(exe, vec, tmp_path / "out.csv"), read_csv(vec)[0]
    for col in ("torque_nm", "torque_star_nm", "coupling_error_rad", "integral_rad_s"):
        if variant == "pd-sat" and col in ("coupling_error_rad", "integral_rad_s"):
            continue
        fs = float(np.nanmax(np.abs(py[col][np.isfinite(py[col])]), initial=0.0))
        assert rel_err(c[col], py[col], floor=max(1e-3 * fs, 1e-300)).max() <= 1e-9, col
    # and the filter is really in the vectors: without it the torques differ
    plain = tmp_path / "plain.csv"
    plain.write_text(render_csv(make_test_vectors(fixture_params(), controller=variant, duration_s=10.0,
                                                  plant="rigid")))
    assert np.nanmax(np.abs(read_csv(plain)[0]["torque_star_nm"] - py["torque_star_nm"])) > 1e-3
