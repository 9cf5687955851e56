"""Contact force as a load cell measures it (issue 11, item 1), against independent references.

- the impulse ``int F dt`` the simulator integrates with the plant, against the angular-momentum
  balance of the free link (``dp/dt = -x_c F`` with no torque, gravity or damping);
- the load-cell low-pass, against ``scipy.signal.lsim`` of the same second-order filter driven by the
  force of a finely sampled (100 kHz) run of the same physics;
- the raw sub-step peak, against the peak of that finely sampled run;
- that the filtered peak and the impulse do not depend on where the impact falls between two control
  instants, while the control-instant sample of the raw force does;
- fast path == reference loop for the new arrays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as sg

from fltune.sim import Obstacle, Scenario, SensorOptions, simulate

from test_sim_fixtures import ConstantTorque, PDStandin, cantilever_model

V0 = 2.0          # rad/s, approach speed of the free (torque-free) link
XC = 0.5          # m, load cell at the tip


def _impact(fs: float, obstacle_angle: float = 0.1, duration: float = 0.12, bandwidth: float = 30.0):
    """A torque-free link rotating rigidly at V0 into a load cell at the tip (no gravity, no damping)."""
    model = cantilever_model(3, hub=2e-3, gravity=0.0, zeta=0.0)
    ob = Obstacle(angle_rad=obstacle_angle, position_m=XC, stiffness_n_m=2e5, damping_n_s_m=100.0)
    scen = Scenario(duration_s=duration, reference=0.0, obstacles=(ob,), initial_theta_dot_rad_s=V0,
                    initial_eta="zero", sensors=SensorOptions(load_cell_bandwidth_hz=bandwidth))
    # The onset (t = 50 ms) falls exactly on both control grids; whether a sample sees the onset jump
    # c*v then rests on the round-off sign of the penetration, which this test's figures were made
    # with under the RK4 scheme (the exponential default's impulse and peaks against a fine
    # reference: tests/test_sim_integrator.py).
    return model, simulate(model, ConstantTorque(0.0, sample_rate_hz=fs), scen, method="reference",
                           integrator="rk4")


@pytest.fixture(scope="module")
def coarse():
    return _impact(1000.0)


@pytest.fixture(scope="module")
def fine():
    return _impact(100000.0)


def _momentum(model, res):
    from fltune.sim.dynamics import plant_params
    pp = plant_params(model)
    eta, etad = np.asarray(res.eta), np.asarray(res.eta_dot)
    return (pp.m_rr0 + np.einsum("ki,ij,kj->k", eta, pp.M_w, eta)) * res.theta_dot + etad @ pp.m_rf


def test_impulse_matches_angular_momentum_balance(coarse):
    # no torque, no gravity, no friction: dp/dt = -x_c F, so p(t) = p(0) - x_c J(t) exactly
    model, res = coarse
    p = _momentum(model, res)
    J = res.contact_impulse
    assert J[-1] > 0.01                                   # it hit and bounced (p changes sign)
    assert p[-1] < 0.0
    np.testing.assert_allclose(p, p[0] - XC * J, rtol=0, atol=1e-4 * abs(p[0]))
    # the control-instant samples of F summed with T would miss most of a sub-millisecond impact;
    # the integrated J does not (same J from a 100x finer control grid below)


def test_impulse_and_substep_peak_match_a_finely_stepped_run(coarse, fine):
    _, a = coarse
    _, b = fine
    assert b.substeps >= 1 and b.sample_period_s == pytest.approx(1e-5)
    # impulse: the 1 kHz run's integrated J against the momentum change of the 100 kHz run (its own
    # states only; a trapezoid of the samples is no reference: the Kelvin-Voigt force jumps to c*v at
    # each onset, and each jump costs F_jump * dt / 2 of trapezoid error)
    model, _ = fine
    pb = _momentum(model, b)
    jb = (pb[0] - pb[-1]) / XC
    assert abs(a.contact_impulse[-1] / jb - 1.0) < 1e-3
    # the 1 kHz control-instant samples summed times T (what a sampled force gives) are far off
    assert abs(a.contact_force.sum() * 1e-3 / jb - 1.0) > 0.01
    # raw peak at the sub-steps against the 100 kHz samples. Here the peak is the Kelvin-Voigt onset
    # jump c * v_impact (100 N s/m * 2 rad/s * 0.5 m = 100 N), which the RK4 step split at the
    # predicted onset evaluates exactly; a crest inside a sub-step would be missed by <= (omega h)^2/8
    pk_fine = float(b.contact_force.max())
    pk_sub = float(a.contact_force_substep_max.max())
    assert pk_fine == pytest.approx(100.0 * V0 * XC, rel=1e-3)
    assert abs(pk_sub / pk_fine - 1.0) < 0.01
    assert a.contact_force.max() < 0.5 * pk_sub           # the control-instant samples miss it


def test_load_cell_filter_matches_scipy_lsim(coarse, fine):
    _, a = coarse
    model, b = fine
    w, z = 2 * math.pi * 30.0, 0.7
    # LP(F) = [w^2 s / (s^2 + 2 z w s + w^2)] J with J = int F dt: drive lsim with the impulse taken
    # from the 100 kHz run's momentum change (continuous, where F jumps at every onset)
    pb = _momentum(model, b)
    jb = (pb[0] - pb) / XC
    lp = sg.lti([w * w, 0.0], [1.0, 2 * z * w, w * w])
    _, yb, _ = sg.lsim(lp, jb, b.t)
    yk = np.interp(a.t, b.t, yb)
    scale = float(np.max(yb))
    assert scale > 1.0
    assert np.max(np.abs(a.contact_force_filtered - yk)) < 5e-3 * scale
    # the filtered peak, at the sub-steps, is the lsim peak
    assert abs(a.contact_force_filtered_substep_max.max() / scale - 1.0) < 5e-3
    # and a load cell at 30 Hz shows a fraction of the sub-millisecond raw peak
    assert scale < 0.5 * b.contact_force.max()


def test_filtered_peak_and_impulse_do_not_depend_on_the_impact_phase():
    # shift the load cell by a fraction of the distance covered in one control period: the impact
    # physics is the same, only the instant relative to the 1 kHz grid (and to the sub-step grid:
    # fractions not multiples of 1/substeps) moves
    raw_samples, filt, filt_ci, imp = [], [], [], []
    for frac in (0.0, 0.13, 0.37, 0.61, 0.89):
        _, r = _impact(1000.0, obstacle_angle=0.1 + frac * V0 * 1e-3)
        raw_samples.append(float(r.contact_force.max()))
        filt.append(float(r.contact_force_filtered_substep_max.max()))
        filt_ci.append(float(r.contact_force_filtered.max()))
        imp.append(float(r.contact_impulse[-1]))
    raw_samples, filt, filt_ci, imp = map(np.asarray, (raw_samples, filt, filt_ci, imp))
    spread = lambda v: v.max() / v.min() - 1.0
    # the control-instant sample of the impact (a few ms of bounces) depends on where the samples fall
    # (measured 2.4 N to 10.7 N against a 100 N onset force)
    assert spread(raw_samples) > 1.0
    # the 30 Hz filter's crest read at the sub-steps (h = T/40): (omega_lc h)^2 / 2 ~ 1e-5, plus RK4
    # error (measured 5e-5); read only at the control instants it would be up to (omega_lc T)^2/2 =
    # 1.8 % low (measured 0.3 %); the impulse is an integral (measured 2e-6)
    assert spread(filt) < 1e-3
    assert spread(filt_ci) < 0.018
    assert spread(imp) < 1e-4


def test_fast_path_equals_reference_for_load_cell_arrays():
    control = pytest.importorskip("fltune.control")
    from fltune.params import ControllerParams
    model = cantilever_model(3, width=0.012, thickness=0.0032, payload=0.02, hub=0.1, zeta=0.01,
                             viscous=0.05, coulomb=0.1, peak=12.0)
    params = ControllerParams(1000.0, 150.0, 15.0, 6.5, 2.0, 3.0, 0.1,
                              gravity_compensation_nm=model.rigid.gravity_torque_nm,
                              actuator_peak_torque_nm=12.0)
    scen = Scenario(duration_s=0.8, reference=lambda t: 0.0 if t < 0.05 else 0.7,
                    obstacles=(Obstacle(0.45, 0.5, 0.0, 0.6),))
    ref = simulate(model, control.make_controller("pd-sat", params), scen, method="reference")
    from fltune.sim.fast import simulate_fast
    from fltune.sim.fast_controllers import mirror_for
    c = control.make_controller("pd-sat", params)
    fast = simulate_fast(model, c, scen, mirror_for(c), compile=False)
    assert ref.contact_force_substep_max.max() > 1.0
    for name in ("contact_force_filtered", "contact_impulse", "contact_force_substep_max",
                 "contact_force_filtered_substep_max"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=0, atol=1e-6,
                                   err_msg=name)


def test_no_obstacle_gives_zero_load_cell_arrays():
    model = cantilever_model(2, gravity=0.0)
    res = simulate(model, PDStandin(kp=5, kd=0.5, limit=1.0), Scenario(duration_s=0.05, reference=0.1),
                   method="reference")
    assert np.all(res.contact_force_filtered == 0) and np.all(res.contact_impulse == 0)


# ------------------------------------------------------------------ windows defined by the physics
def _synthetic_contact(T=1e-3, t_end=2.0, t_release=1.5):
    """A 0.4 ms impact between two control instants (100 N crest, 0.02 N s) at 0.5004 s, then 4 N
    from 0.6 s to the release: per-period sub-step maxima and the impulse as the simulator gives them."""
    t = np.round(np.arange(0.0, t_end + T / 2, T), 9)
    n = t.size
    smax, J = np.zeros(n), np.zeros(n)
    k_imp, k_qs0, k_rel = 500, 600, int(round(t_release / T))
    smax[k_imp] = 100.0
    J[k_imp + 1:] = 0.02
    smax[k_qs0:k_rel] = 4.0
    J[k_qs0 + 1:] += 4.0 * T * np.clip(np.arange(1, n - k_qs0), 0, k_rel - k_qs0)
    force = np.where((t > 0.6 - 1e-9) & (t < t_release - 1e-9), 4.0, 0.0)   # control instants
    force[k_qs0] = 0.0
    return t, force, smax, 0.5 * smax, J


def test_contact_metrics_find_the_contact_at_the_substeps():
    from fltune.stages.verify import metrics as M
    t, force, smax, fmax, J = _synthetic_contact()
    during = t < 1.5
    old = M.contact_metrics(t, force, during)
    assert old["first_contact_s"] == pytest.approx(0.601)    # control instants miss the impact
    c = M.contact_metrics(t, force, during, substep_max=smax, filtered_substep_max=fmax, impulse=J,
                          transient_s=0.3)
    assert c["first_contact_s"] == pytest.approx(0.5)       # the period in which the impact falls
    assert c["contact_end_s"] == pytest.approx(1.5)
    assert c["raw_peak_n"] == pytest.approx(100.0) and c["filtered_peak_n"] == pytest.approx(50.0)
    assert c["impulse_n_s"] == pytest.approx(0.02 + 4.0 * 0.9, rel=1e-9)
    assert c["quasi_static_start_s"] == pytest.approx(0.8)
    assert c["quasi_static_n"] == pytest.approx(4.0, rel=1e-9)
    # a transient longer than the contact: no quasi-static figure rather than a wrong one
    c = M.contact_metrics(t, force, during, substep_max=smax, filtered_substep_max=fmax, impulse=J,
                          transient_s=2.0)
    assert math.isnan(c["quasi_static_n"])
    z = np.zeros_like(t)
    c = M.contact_metrics(t, z, during, substep_max=z, filtered_substep_max=z, impulse=z)
    assert c["impulse_n_s"] == 0.0 and math.isnan(c["first_contact_s"])


def test_collision_metrics_report_the_springback_and_check_it():
    # joint: 3 rad/s approach, an 8 rad/s impact transient inside the contact, and a 3.6 rad/s
    # spring-back 20 ms after the release; the checked speed keeps the spring-back (it is not hidden)
    from types import SimpleNamespace
    from fltune.stages.verify.evaluate import collision_metrics
    from fltune.stages.verify.scenarios import collision_windows
    t, force, smax, fmax, J = _synthetic_contact()
    thd = np.where(t < 0.5, 3.0, 0.0)
    thd[(t > 0.502) & (t < 0.51)] = 8.0
    thd[(t > 1.52) & (t < 1.525)] = -3.6
    thd[t > 1.7] = -1.0
    w = collision_windows(first_mode_hz=5.0, time_constant_s=0.1)
    assert w == {"impact_transient_s": pytest.approx(0.6), "springback_s": pytest.approx(0.1)}
    meta = {"t_release_s": 1.5, "torque_limit_nm": 2.0, "load_cell_bandwidth_hz": 30.0, **w}
    z = np.zeros_like(t)
    res = SimpleNamespace(t=t, contact_force=force, theta_dot=thd, theta=np.cumsum(thd) * 1e-3,
                          strain_true=np.where(smax > 0, 1e-3, 0.0), v_c=z, torque_applied=z, signals={},
                          contact_force_substep_max=smax, contact_force_filtered_substep_max=fmax,
                          contact_impulse=J)
    m = collision_metrics(res, meta, band_rad=0.01)
    assert m["first_contact_s"] == pytest.approx(0.5)
    assert m["max_pre_contact_velocity_rad_s"] == pytest.approx(3.0)
    assert m["max_joint_velocity_rad_s"] == pytest.approx(8.0)
    assert m["springback_max_joint_velocity_rad_s"] == pytest.approx(3.6)
    assert m["max_free_joint_velocity_rad_s"] == pytest.approx(3.6)
    assert m["quasi_static_start_s"] == pytest.approx(1.1)
    assert m["quasi_static_contact_force_n"] == pytest.approx(4.0)
    assert m["contact_strain_static"] == pytest.approx(1e-3)
    assert m["peak_contact_force_n"] == pytest.approx(50.0)       # the filtered peak
    assert m["raw_peak_contact_force_n"] == pytest.approx(100.0)
    assert m["sampled_peak_contact_force_n"] == pytest.approx(4.0)
