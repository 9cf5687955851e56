"""Bench effects of the plant (issue 12) against independent references.

- torque-speed envelope against the analytic line of bench-models.md (and the rigid-arm run-up to the
  no-load speed against its closed form);
- Stribeck breakaway and the stick-to-slip transition against a one-mass model integrated here by
  scipy's solve_ivp on a numpy right-hand side written in this file;
- end stop: peak penetration against ``omega_i sqrt(J/k)``, the energy kept per bounce against the
  restitution ``exp(-zeta pi/sqrt(1 - zeta^2))`` that the damping implies;
- backlash dead zone: the link does not move until the motor side has crossed the play;
- strain chain: noise RMS and ADC step of the simulated signal;
- every effect off: bitwise equal to the main branch's arrays (tests/fixtures/sim_baseline_main.npz,
  generated from the code before this change by tests/fixtures/make_sim_baseline.py);
- fast path == reference loop with every effect on.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fltune.model import build_model
from fltune.robot import robot_from_dict
from fltune.sim import Obstacle, Scenario, SensorOptions, simulate
from fltune.sim.effects import PlantEffects

from test_sim_fixtures import ConstantTorque

HERE = Path(__file__).resolve().parent


def _robot(joint: dict, *, gravity=0.0, controller=None, length=0.3, thickness=0.01, hub=0.1):
    """A short, stiff steel link on a heavy hub: nearly one rigid mass about the joint."""
    d = {"link": {"length": length, "material": "steel", "section": {"shape": "rectangle", "width": 0.02,
                                                                      "thickness": thickness},
                  "damping_ratio": 0.02},
         "payload": {"mass": 0.0},
         "joint": {"hub_inertia": hub, **joint},
         "strain_gauge": {"position": 0.03},
         "gravity": gravity,
         "controller": {"sample_rate": 1000, "torque_limit": 1.0, "velocity_limit": 3.0,
                        "time_constant": 0.1, **(controller or {})}}
    return robot_from_dict(d, "test")


def _rigid_inertia(robot) -> float:
    link, j = robot.link, robot.joint
    return (j.hub_inertia_kg_m2 + j.rotor_inertia_kg_m2 * j.gear_ratio ** 2
            + link.mass_per_length_kg_m * link.length_m ** 3 / 3.0)


# ---------------------------------------------------------------------------- torque-speed envelope
def test_envelope_matches_the_analytic_motor_lines():
    """Four quadrants of bench-models.md: tau in [max(-tau_p, N kt(-U - kt N w)/R), min(tau_p, N kt(U - kt N w)/R)]."""
    from fltune.sim.actuator import envelope_constants, torque_limits
    r = _robot({"gear_ratio": 50, "rotor_inertia": 1e-5, "peak_torque": 10.0, "torque_constant": 0.03,
                "supply_voltage": 24.0, "resistance": 1.2})
    ts, w0 = envelope_constants(r.joint)
    N, kt, U, R, tp = 50.0, 0.03, 24.0, 1.2, 10.0
    assert w0 == pytest.approx(U / (kt * N), rel=1e-14)
    for w in np.linspace(-2.5 * w0, 2.5 * w0, 41):
        lo, hi = (float(v) for v in torque_limits(w, tp, ts, w0))
        # both bounds also stay within the current limit +-tau_p (where the back-EMF alone would
        # drive more than I_peak, the drive's current loop holds it at the limit)
        clip = lambda x: min(tp, max(-tp, x))
        assert hi == pytest.approx(clip(N * kt * (U - kt * N * w) / R), rel=1e-12, abs=1e-12)
        assert lo == pytest.approx(clip(N * kt * (-U - kt * N * w) / R), rel=1e-12, abs=1e-12)
    # only max_speed: the line through (0, tau_p) and (max_speed, 0); braking stays at tau_p
    r2 = _robot({"peak_torque": 10.0, "max_speed": 6.0})
    ts2, w02 = envelope_constants(r2.joint)
    for w in (0.0, 1.5, 3.0, 5.9, 6.0):
        lo, hi = (float(v) for v in torque_limits(w, 10.0, ts2, w02))
        assert hi == pytest.approx(10.0 * (1.0 - w / 6.0), abs=1e-12)
        assert lo == -10.0


def test_full_command_runs_up_to_the_no_load_speed_along_the_closed_form():
    """Rigid arm, no friction, command = peak: J w' = tau_p (1 - w/w0), so w = w0 (1 - exp(-t tau_p/(J w0)))."""
    r = _robot({"peak_torque": 2.0, "max_speed": 4.0})
    model = build_model(r, n_modes=1)
    J = _rigid_inertia(r)
    res = simulate(model, ConstantTorque(2.0), Scenario(duration_s=1.0, reference=0.0, initial_eta="zero"),
                   method="reference")
    ref = 4.0 * (1.0 - np.exp(-res.t * 2.0 / (J * 4.0)))
    assert np.max(np.abs(res.theta_dot - ref)) < 2e-3 * 4.0
    assert res.theta_dot.max() < 4.0          # never above the no-load speed
    ideal = simulate(model, ConstantTorque(2.0), Scenario(duration_s=1.0, reference=0.0, initial_eta="zero",
                                                          plant_effects="ideal"), method="reference")
    assert ideal.theta_dot[-1] == pytest.approx(2.0 / J * 1.0, rel=2e-3)   # ideal motor: tau/J t


# ---------------------------------------------------------------------------- Stribeck friction
def _one_mass(J, b, fc, fs, vs, eps, torque, t_end):
    def rhs(t, y):
        w = y[1]
        level = fc + (fs - fc) * math.exp(-(w / vs) ** 2)
        return [w, (torque(t) - b * w - level * math.tanh(w / eps)) / J]
    return rhs


def test_stribeck_breakaway_and_stick_to_slip_match_a_one_mass_integration():
    fc, fs, vs, b, eps = 0.1, 0.2, 0.2, 0.01, 2e-3
    r = _robot({"coulomb_friction": fc, "static_friction": fs, "stribeck_velocity": vs, "viscous_friction": b})
    model = build_model(r, n_modes=1)
    J, T, rate = _rigid_inertia(r), 1e-3, 0.5            # torque ramp 0.5 N m/s, held per sample
    ramp = lambda k: rate * k * T
    res = simulate(model, ConstantTorque(ramp), Scenario(duration_s=0.8, reference=0.0, initial_eta="zero"),
                   method="reference", friction_velocity_rad_s=eps)
    sol = solve_ivp(_one_mass(J, b, fc, fs, vs, eps, lambda t: rate * math.floor(t / T + 1e-9) * T, 0.8),
                    (0.0, 0.8), [0.0, 0.0], method="Radau", t_eval=res.t, rtol=1e-10, atol=1e-12,
                    max_step=T / 4)
    # breakaway torque: the peak of the friction the joint feels, tau - J w' (the regularised stick
    # creeps below it), is F_s, reached where the ramp crosses F_s
    tau_f = res.torque_applied[:-1] - J * np.diff(res.theta_dot) / T
    k_pk = int(np.argmax(tau_f))
    assert tau_f[k_pk] == pytest.approx(fs, rel=0.02)
    # ... at a ramp torque a little above F_s: the stick creeps (tanh regularisation), so the peak
    # friction is reached once the creep speed has grown to ~eps, 0.05 s later on this ramp
    assert fs <= res.torque_applied[k_pk] <= 1.15 * fs
    assert np.all(res.theta_dot[res.t < 0.8 * fs / rate] < 5 * eps)   # stuck (creep) well below F_s
    # the whole stick -> slip trajectory, against the hand-integrated one-mass model
    assert np.max(np.abs(res.theta_dot - sol.y[1])) < 0.02 * np.max(np.abs(sol.y[1]))
    assert np.max(np.abs(res.theta - sol.y[0])) < 0.02 * np.max(np.abs(sol.y[0]))
    # and the Stribeck hump shows: the ideal (Coulomb-only) plant breaks away at F_c already
    cou = simulate(model, ConstantTorque(ramp), Scenario(duration_s=0.8, reference=0.0, initial_eta="zero",
                                                         plant_effects="ideal"),
                   method="reference", friction_velocity_rad_s=eps)
    tau_fc = cou.torque_applied[:-1] - J * np.diff(cou.theta_dot) / T
    assert tau_fc.max() < fc + b * 0.5 + 0.01 < fs


# ---------------------------------------------------------------------------- end stops
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2])
def test_end_stop_penetration_and_restitution(zeta):
    k, w_i = 1.0e4, 2.0
    # a heavy hub (1 kg m^2, the link 0.4 % of it): the stop's 16 Hz is far below the link's modes,
    # so the arm is one rigid mass on the stop spring
    r0 = _robot({"range": [-1.0, 1.0]}, hub=1.0)
    J = _rigid_inertia(r0)
    c = 2.0 * zeta * math.sqrt(k * J)
    r = _robot({"range": [-1.0, 1.0], "end_stop_stiffness": k, "end_stop_damping": c}, hub=1.0)
    model = build_model(r, n_modes=1)
    sc = Scenario(duration_s=0.25, reference=0.0, initial_theta_rad=0.95, initial_theta_dot_rad_s=w_i,
                  initial_eta="zero")
    res = simulate(model, ConstantTorque(0.0), sc, method="reference", substeps=40)
    pen = res.theta.max() - 1.0
    wd = math.sqrt(1 - zeta ** 2)
    # peak penetration of the damped spring-mass (zeta = 0: w_i sqrt(J/k))
    t_pk = math.atan2(wd, zeta) / (wd * math.sqrt(k / J))
    pen_ref = w_i * math.sqrt(J / k) * math.exp(-zeta * math.sqrt(k / J) * t_pk)
    assert pen == pytest.approx(pen_ref, rel=0.01)
    assert pen == pytest.approx(res.theta.max() - 1.0)
    # rebound speed after leaving the stop: restitution of the linear spring-damper, exp(-zeta pi/wd).
    # The stop never pulls (force clipped at 0), so the contact ends when k pen + c pen' = 0, a little
    # before pen = 0, and keeps a little more energy: within 2 % of the closed form at zeta = 0.05,
    # 8.6 % above it at zeta = 0.2 (measured), never below it.
    w_out = -res.theta_dot[-1]
    e_ref = math.exp(-zeta * math.pi / wd)
    ke_in, ke_out = 0.5 * J * w_i ** 2, 0.5 * J * w_out ** 2
    if zeta <= 0.05:
        assert w_out / w_i == pytest.approx(e_ref, rel=0.02 if zeta else 2e-3)
        assert 1.0 - ke_out / ke_in == pytest.approx(1.0 - e_ref ** 2, abs=0.02)
    else:
        assert e_ref < w_out / w_i < 1.1 * e_ref
    # without stops the joint sails through the limit
    free = simulate(model, ConstantTorque(0.0), dataclasses.replace(sc, plant_effects="ideal"), method="reference")
    assert free.theta.max() > 1.3


# ---------------------------------------------------------------------------- backlash
def test_backlash_dead_zone():
    play, tau = 0.02, 0.05
    r = _robot({"gear_ratio": 50, "rotor_inertia": 2e-5, "backlash_rad": play, "encoder_counts": 4096})
    model = build_model(r, n_modes=1)
    jm = 2e-5 * 50 ** 2
    res = simulate(model, ConstantTorque(tau), Scenario(duration_s=0.3, reference=0.0, initial_eta="zero"),
                   method="reference")
    t_c = math.sqrt(2 * (play / 2) * jm / tau)        # motor side crosses half the play from the centre
    before = res.t < t_c - 2e-3
    assert np.all(res.theta[before] == 0.0)           # link untouched inside the dead zone
    # the encoder is on the motor: it reads the free motor's parabola tau t^2/(2 J_m), quantised
    res_enc = 2 * math.pi / (4096 * 50)
    np.testing.assert_allclose(res.theta_meas[before], tau * res.t[before] ** 2 / (2 * jm), atol=res_enc)
    assert res.theta[-1] > 0.01                       # engaged: the link is driven afterwards
    # without backlash the link moves from the first sample on
    stiff = simulate(model, ConstantTorque(tau), Scenario(duration_s=0.3, reference=0.0, initial_eta="zero",
                                                          plant_effects="ideal"), method="reference")
    assert stiff.theta[5] > 0


# ---------------------------------------------------------------------------- strain chain
def test_strain_chain_noise_rms_and_adc_step():
    from fltune.sim.sensors import StrainSignal, strain_chain
    sig = StrainSignal(unit="V", bridge="half", gauge_factor=2.1, excitation_v=5.0, amplifier_gain=500.0,
                       adc_bits=16, adc_range_v=10.0, noise_rms=2e-3)     # noise_rms in the signal's unit (V)
    noise, q, aa = strain_chain(sig, 1000.0)
    vps = 500.0 * 5.0 * 2.1 / 2                        # V per unit strain, half bridge in bending
    assert q == pytest.approx(10.0 / 2 ** 16 / vps, rel=1e-14)
    assert noise == pytest.approx(2e-3 / vps, rel=1e-14)
    # amplifier input noise density: amplified like the bridge output, so referred to strain by V_ex b(GF)
    dens = dataclasses.replace(sig, noise_rms=0.0, noise_density_v_per_sqrt_hz=1e-5, anti_alias_hz=200.0)
    assert strain_chain(dens, 1000.0)[0] == pytest.approx(1e-5 * math.sqrt(math.pi / 2 * 200.0) / (vps / 500.0))
    counts = dataclasses.replace(sig, unit="counts", noise_rms=2.0)       # 2 counts rms = 2 ADC steps
    assert strain_chain(counts, 1000.0)[0] == pytest.approx(2.0 * q, rel=1e-12)
    r = _robot({})
    model = build_model(r, n_modes=2)
    sc = Scenario(duration_s=2.0, reference=0.0, initial_eta="zero",
                  sensors=SensorOptions(strain_noise_std=noise, strain_quantum=q, seed=4))
    res = simulate(model, ConstantTorque(0.0), sc, method="reference")
    err = res.strain - res.strain_true
    assert np.std(err) == pytest.approx(math.sqrt(noise ** 2 + q ** 2 / 12), rel=4 / math.sqrt(res.t.size))
    steps = res.strain / q
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)   # every value on the ADC grid
    assert len(np.unique(np.round(np.diff(np.sort(np.unique(steps)))))) >= 1


def test_anti_alias_low_pass_on_the_strain_signal():
    """First-order low-pass at f_c: the measured amplitude of the first mode's ring-down is
    1/sqrt(1 + (f1/f_c)^2) of the true strain's."""
    r = _robot({}, length=0.5, thickness=0.003)
    model = build_model(r, n_modes=1)
    f1 = model.basis[0].frequency_hz
    fc = 2.0 * f1
    sc = Scenario(duration_s=1.0, reference=0.0, initial_eta=[1e-3],
                  sensors=SensorOptions(quantise_encoder=False, anti_alias_hz=fc))
    res = simulate(model, ConstantTorque(0.0), sc, method="reference")
    sel = res.t > 0.3
    # the free hub raises the ring-down frequency above the clamped f1: measure it on the true strain
    x = res.strain_true[sel] - np.mean(res.strain_true[sel])
    tt = res.t[sel]
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tz = tt[i] - x[i] * (tt[i + 1] - tt[i]) / (x[i + 1] - x[i])
    f = (len(tz) - 1) / (tz[-1] - tz[0])
    ratio = np.std(res.strain[sel]) / np.std(res.strain_true[sel])
    assert ratio == pytest.approx(1.0 / math.sqrt(1.0 + (f / fc) ** 2), rel=0.01)


# ---------------------------------------------------------------------------- effects off: bitwise
def test_every_effect_off_is_bitwise_todays_result():
    spec = importlib.util.spec_from_file_location("make_sim_baseline", HERE / "fixtures" / "make_sim_baseline.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ref = np.load(HERE / "fixtures" / "sim_baseline_main.npz")
    n = 0
    for key, model, ctrl, scen, method in mod.cases():
        # the fixture is the RK4 scheme's result (the scheme of the baseline, kept as integrator="rk4")
        res = simulate(model, ctrl, dataclasses.replace(scen, plant_effects="ideal"), method=method,
                       integrator="rk4")
        for f in ("theta", "theta_dot", "eta", "theta_meas", "strain", "torque_cmd", "torque_applied",
                  "contact_force", "tip_deflection"):
            np.testing.assert_array_equal(getattr(res, f), ref[f"{key}:{f}"], err_msg=f"{key}:{f}")
            n += 1
    assert n == len(ref.files)


def test_the_recipe_effects_change_the_result():
    """The same case with the recipe's effects on is not today's result (the switch is real)."""
    spec = importlib.util.spec_from_file_location("make_sim_baseline", HERE / "fixtures" / "make_sim_baseline.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ref = np.load(HERE / "fixtures" / "sim_baseline_main.npz")
    key, model, ctrl, scen, method = next(iter(mod.cases()))
    res = simulate(model, ctrl, scen, method=method)
    assert not np.array_equal(res.theta, ref[f"{key}:theta"])


# ---------------------------------------------------------------------------- fast == reference
@pytest.mark.parametrize("name", ["fl-vb-psmc", "pd-sat"])
def test_fast_path_equals_reference_loop_with_every_effect_on(name):
    from fltune.control import make_controller
    from fltune.params import ControllerParams
    r = _robot({"gear_ratio": 50, "rotor_inertia": 2e-5, "peak_torque": 8.0, "max_speed": 5.0,
                "coulomb_friction": 0.05, "static_friction": 0.08, "viscous_friction": 0.02,
                "current_loop_bandwidth_hz": 800, "backlash_rad": 0.004, "range": [-0.6, 0.6],
                "encoder_counts": 4096},
               gravity=9.81, controller={"pid": {"kp": 60, "ki": 5, "kd": 2.0}, "strain_gain": 0.0,
                                         "derivative_filter_hz": 80})
    model = build_model(r, n_modes=2)
    p = ControllerParams.from_robot(r, model)
    sc = Scenario(duration_s=1.2, reference=lambda t: 0.0 if t < 0.05 else 0.9, delay_samples=1,
                  obstacles=(Obstacle(0.3, 0.3, 0.6, 1.0),),
                  sensors=SensorOptions(strain_noise_std=1e-6, strain_quantum=1e-7, seed=2, anti_alias_hz=300.0))
    fast = simulate(model, make_controller(name, p), sc, method="fast")
    refr = simulate(model, make_controller(name, p), sc, method="reference")
    assert fast.method == "fast"
    for f in ("theta", "theta_dot", "eta", "torque_cmd", "torque_applied", "theta_meas"):
        np.testing.assert_allclose(getattr(fast, f), getattr(refr, f), rtol=0, atol=1e-9, err_msg=f)
    np.testing.assert_allclose(fast.strain, refr.strain, rtol=0, atol=1e-12)
    assert refr.theta.max() <= 0.6 + 0.05             # the stop holds the joint
