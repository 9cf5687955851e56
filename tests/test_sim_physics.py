"""Simulator validation against independent references (issue 4). Budget: part of 120 s for test_sim_*.

References: beam-reference.md frequency tables and static closed forms, an ODE of the rigid pendulum
(scipy solve_ivp), energy conservation (invariant), the contact law recomputed from the recorded state
and the static moment balance, and step-size halving.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fltune.errors import InputError
from fltune.sim import Obstacle, Push, Scenario, SensorOptions, simulate

from test_sim_fixtures import ConstantTorque, PDStandin, cantilever_model

# beam-reference.md, clamped, no rotary inertia
LAMBDA_TABLE = {0.0: (1.875104069, 4.694091133, 7.854757438),
                0.5: (1.419964430, 4.111133386, 7.190335242)}


def _zero_crossing_frequency(t, y):
    """Frequency (Hz) from linearly interpolated zero crossings (first to last)."""
    s = np.sign(y)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return (len(tc) - 1) / 2.0 / (tc[-1] - tc[0])


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_locked_joint_free_vibration_matches_modal_frequencies(mu):
    length, width, thickness, rho, E = 0.5, 0.02, 0.002, 2700.0, 70e9
    rho_a = rho * width * thickness
    ei = E * width * thickness ** 3 / 12
    model = cantilever_model(3, payload=mu * rho_a * length, hub=1e7, gravity=0.0)
    scen = Scenario(duration_s=2.0, reference=0.0, initial_eta=(1e-3, 1e-4, 1e-5))
    res = simulate(model, ConstantTorque(0.0), scen, method="reference")
    for j, lam in enumerate(LAMBDA_TABLE[mu]):
        f_ref = lam ** 2 * math.sqrt(ei / (rho_a * length ** 4)) / (2 * math.pi)
        f_sim = _zero_crossing_frequency(res.t, res.eta[:, j])
        assert abs(f_sim / f_ref - 1) < 1e-3, (j, f_sim, f_ref)


@pytest.mark.parametrize("gravity", [0.0, 9.81])
@pytest.mark.parametrize("integrator, substeps, bound", [("rk4", 10, 1e-6), ("etd", None, 1e-7)])
def test_energy_conserved_without_damping_and_input(gravity, integrator, substeps, bound):
    # joint free, large motion with the link ringing; RK4 h = 1e-4 s (substeps=10): omega_max*h ~ 0.08,
    # measured drift 2.4e-7 (the default free step, omega_max*h <= 0.1, h = 1.25e-4 s: 7.1e-7);
    # exponential scheme at its default step (1 sub-step, h = 1e-3 s; the modes are exact): 1.3e-9
    # without and 8.3e-9 with gravity
    model = cantilever_model(3, payload=0.02, gravity=gravity)
    scen = Scenario(duration_s=10.0, reference=0.0, initial_theta_dot_rad_s=3.0,
                    initial_eta=(2e-3, 3e-4, 3e-5))
    res = simulate(model, ConstantTorque(0.0), scen, method="reference", substeps=substeps,
                   integrator=integrator)
    assert np.ptp(res.eta[:, 0]) > 1e-3          # the link really vibrates
    if gravity:
        assert np.ptp(res.theta) > 2.0           # and swings through large angles
    drift = np.max(np.abs(res.energy - res.energy[0])) / abs(res.energy[0])
    print(f"\nenergy drift, undamped, 10 s, {integrator} h = {(res.t[1] - res.t[0]) / res.substeps_free:.2e} s, "
          f"gravity {gravity}: {drift:.2e} (bound {bound:.0e})")
    assert drift < bound, drift


# truncation error of the static tip deflection, (w_sim - w_exact)/w_exact, measured (docs/simulator.md)
@pytest.mark.parametrize("payload, n, bound", [
    (0.0, 1, 0.02), (0.0, 3, 3e-4), (0.0, 6, 2e-5),
    (0.02, 1, 6e-3), (0.02, 3, 4e-5), (0.02, 6, 2e-6)])
def test_static_gravity_deflection_converges_to_closed_form(payload, n, bound):
    model = cantilever_model(n, payload=payload, hub=1e7, zeta=0.7)
    link = model.robot.link
    ei, L, q = link.bending_stiffness_n_m2, link.length_m, link.mass_per_length_kg_m * 9.81
    exact = q * L ** 4 / (8 * ei) + payload * 9.81 * L ** 3 / (3 * ei)
    res = simulate(model, ConstantTorque(0.0), Scenario(duration_s=1.5, reference=0.0,
                                                          initial_eta="zero"), method="reference")
    err = (-res.tip_deflection[-1] - exact) / exact
    print(f"\nstatic tip deflection truncation, cantilever, payload {payload} kg, n = {n}: {err:+.2e}")
    assert abs(err) < bound, err
    assert abs(res.tip_deflection[-1] - res.tip_deflection[-50]) < 1e-6 * exact   # settled


def test_tip_push_static_deflection_closed_form():
    # point load F at a on a cantilever: w(L) = F a^2 (3L - a) / (6 EI)
    model = cantilever_model(6, hub=1e7, zeta=0.7, gravity=0.0)
    link = model.robot.link
    ei, L, a, F = link.bending_stiffness_n_m2, link.length_m, 0.3, 0.5
    res = simulate(model, ConstantTorque(0.0), Scenario(duration_s=1.5, reference=0.0,
                   pushes=(Push(a, 0.0, 10.0, F),)), method="reference")
    exact = F * a ** 2 * (3 * L - a) / (6 * ei)
    assert abs(res.tip_deflection[-1] / exact - 1) < 2e-3
    assert np.all(res.external_force == F)


def test_very_stiff_link_is_the_rigid_pendulum():
    model = cantilever_model(1, E=70e9 * 1e4, payload=0.02, gravity=9.81)
    res = simulate(model, ConstantTorque(0.0), Scenario(duration_s=1.0, reference=0.0),
                   method="reference")
    J, c = model.rigid.inertia_kg_m2, model.rigid.gravity_torque_nm
    sol = solve_ivp(lambda t, y: [y[1], -c * math.cos(y[0]) / J], (0, 1.0), [0.0, 0.0],
                    t_eval=res.t, rtol=1e-11, atol=1e-12, method="DOP853")
    assert np.ptp(res.theta) > 2.0
    print(f"\nvery stiff link vs rigid pendulum (DOP853), 1 s: max |dtheta| "
          f"{np.max(np.abs(res.theta - sol.y[0])):.2e} rad")
    assert np.max(np.abs(res.theta - sol.y[0])) < 2e-5


def _contact_scenario(alpha=0.3, t_off=1.5, torque=0.2):
    model = cantilever_model(3, zeta=0.05, gravity=0.0, viscous=0.05, payload=0.02)
    ob = Obstacle(angle_rad=alpha, position_m=0.5, t_on_s=0.0, t_off_s=t_off)
    scen = Scenario(duration_s=2.5, reference=0.0, obstacles=(ob,))
    return model, ob, scen, ConstantTorque(torque)


def test_contact_force_law_never_pulls_and_vanishes_on_release():
    model, ob, scen, ctrl = _contact_scenario()
    res = simulate(model, ctrl, scen, method="reference")
    xc = ob.position_m
    phic = np.array([m.shape(xc) for m in model.basis])
    pen = xc * (res.theta - ob.angle_rad) + res.eta @ phic
    rate = xc * res.theta_dot + res.eta_dot @ phic
    law = np.where(pen > 0, np.maximum(0.0, ob.stiffness * pen + ob.damping * rate), 0.0)
    on = res.t < ob.t_off_s
    assert res.contact_force.max() > 0.1                       # it did hit
    np.testing.assert_allclose(res.contact_force[on], law[on], rtol=1e-9, atol=1e-12)
    assert res.contact_force.min() >= 0.0
    assert np.all(res.contact_force[~on] == 0.0)
    # static moment balance about the hub just before release: tau = F x_c
    k = np.searchsorted(res.t, 1.45)
    assert abs(res.contact_force[k] * xc / 0.2 - 1) < 1e-2
    assert abs(res.tip_angle[k] - ob.angle_rad) < 1e-4     # the tip rests on the stop
    # after release the arm moves on through the obstacle's angle
    assert res.theta[-1] > ob.angle_rad


def test_obstacle_behind_the_link_blocks_decreasing_angle():
    model, ob, scen, _ = _contact_scenario(alpha=-0.3)
    res = simulate(model, ConstantTorque(-0.2), scen, method="reference")
    k = np.searchsorted(res.t, 1.45)
    assert abs(res.contact_force[k] * ob.position_m / 0.2 - 1) < 1e-2
    assert abs(res.tip_angle[k] + 0.3) < 1e-4 and res.contact_force.min() >= 0


@pytest.mark.parametrize("integrator, tol_contact, tol_imp", [("rk4", 1e-5, 1e-3), ("etd", 2e-5, 3e-3)])
def test_halving_the_step_changes_results_below_tolerance(integrator, tol_contact, tol_imp):
    # stated tolerances (docs/simulator.md), default step vs half step, PD closed loop:
    # free motion with friction: theta 5e-6 rad (measured rk4 1.0e-6, etd 3.8e-8), tip 1e-5 m
    # (4.9e-7); through repeated impacts on the stop (RK4 steps split at the predicted contact
    # onset): theta 1e-5 rad for rk4 (1.5e-6), 2e-5 for etd (1.04e-5: its contact step, 1/3 ms, is
    # 5x RK4's), tip 2e-5 m (3.3e-6), the sum of the sampled contact forces 1e-3 relative for rk4
    # (5.2e-5), 3e-3 for etd (1.3e-3).
    for obstacles, tol_theta in (((), 5e-6), ((Obstacle(0.4, 0.5, 0.0, 1.2),), tol_contact)):
        model = cantilever_model(3, payload=0.02, zeta=0.01, viscous=0.01, coulomb=0.02)
        ctrl = lambda: PDStandin(kp=20, kd=1.0, limit=2.0, gc=model.rigid.gravity_torque_nm)
        scen = Scenario(duration_s=2.0, reference=lambda t: 0.6 if t > 0.1 else 0.0,
                        obstacles=obstacles)
        a = simulate(model, ctrl(), scen, method="reference", integrator=integrator)
        b = simulate(model, ctrl(), scen, method="reference", integrator=integrator,
                     substeps=(2 * a.substeps_free, 2 * a.substeps))
        imp_a, imp_b = a.contact_force.sum(), b.contact_force.sum()
        print(f"\nhalving the step, {integrator}, {'impacts' if obstacles else 'free motion'}: "
              f"theta {np.max(np.abs(a.theta - b.theta)):.2e} rad, tip {np.max(np.abs(a.tip_y - b.tip_y)):.2e} m, "
              f"strain {np.max(np.abs(a.strain_true - b.strain_true)):.2e}"
              + (f", contact impulse {abs(imp_a / imp_b - 1):.2e} relative" if obstacles else ""))
        assert np.max(np.abs(a.theta - b.theta)) < tol_theta
        assert np.max(np.abs(a.tip_y - b.tip_y)) < 2 * tol_theta
        if obstacles:
            assert imp_a > 1000.0                      # > 1 N s: it pressed on the stop
            assert abs(imp_a / imp_b - 1) < tol_imp
        else:
            assert np.max(np.abs(a.strain_true - b.strain_true)) < 1e-7


def test_sensors_quantisation_noise_delay_and_tip_geometry():
    model = cantilever_model(3, payload=0.02, encoder_counts=4096, zeta=0.02)
    sens = SensorOptions(strain_noise_std=1e-6, strain_bias=2e-6, strain_quantum=1e-7, seed=3)
    ctrl = PDStandin(kp=20, kd=1.0, limit=2.0, gc=model.rigid.gravity_torque_nm)
    res = simulate(model, ctrl, Scenario(duration_s=0.5, reference=0.3, sensors=sens, delay_samples=1),
                   method="reference")
    r = 2 * math.pi / 4096
    assert np.allclose(res.theta_meas / r, np.round(res.theta_meas / r))
    assert np.max(np.abs(res.theta_meas - res.theta)) <= r / 2 + 1e-15
    noise = res.strain - res.strain_true
    assert abs(np.mean(noise) - 2e-6) < 3e-7 and 0.8e-6 < np.std(noise) < 1.2e-6
    assert np.allclose(res.strain / 1e-7, np.round(res.strain / 1e-7))
    assert res.torque_applied[0] == 0.0
    np.testing.assert_array_equal(res.torque_applied[1:], res.torque_cmd[:-1])
    L = model.robot.link.length_m
    wl = res.eta @ np.array([m.shape(L) for m in model.basis])
    np.testing.assert_allclose(res.tip_x, L * np.cos(res.theta) - wl * np.sin(res.theta), atol=1e-14)
    np.testing.assert_allclose(res.tip_y, L * np.sin(res.theta) + wl * np.cos(res.theta), atol=1e-14)
    again = simulate(model, PDStandin(kp=20, kd=1.0, limit=2.0, gc=model.rigid.gravity_torque_nm),
                     Scenario(duration_s=0.5, reference=0.3, sensors=sens, delay_samples=1),
                     method="reference")
    np.testing.assert_array_equal(again.strain, res.strain)        # seeded


def test_peak_torque_clamp_and_bad_input():
    model = cantilever_model(2, peak=0.5, gravity=0.0)
    res = simulate(model, ConstantTorque(3.0), Scenario(duration_s=0.05, reference=0.0),
                   method="reference")
    assert np.all(res.torque_cmd == 3.0) and np.all(res.torque_applied == 0.5)
    with pytest.raises(InputError):
        simulate(model, ConstantTorque(0.0), Scenario(duration_s=-1.0, reference=0.0))
    with pytest.raises(InputError):
        simulate(model, ConstantTorque(0.0), Scenario(duration_s=1.0, reference=0.0,
                 obstacles=(Obstacle(0.1, 0.9),)))


# ---------------------------------------------------------------- with fltune.model.build_model (E2)
def _recipe_model(n_modes, **joint_changes):
    import dataclasses
    from pathlib import Path
    from fltune.model import build_model
    from fltune.robot import load_robot
    robot = load_robot(Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml")
    link_changes = joint_changes.pop("link", {})
    gravity = joint_changes.pop("gravity", robot.gravity_m_s2)
    robot = dataclasses.replace(robot, gravity_m_s2=gravity,
                                joint=dataclasses.replace(robot.joint, **joint_changes),
                                link=dataclasses.replace(robot.link, **link_changes))
    return build_model(robot, n_modes)


def test_recipe_model_locked_joint_frequencies():
    # paper recipe with payload mass and rotary inertia: frequencies of the clamped-payload modes
    model = _recipe_model(3, hub_inertia_kg_m2=1e7, coulomb_friction_nm=0.0,
                          viscous_friction_nm_s_rad=0.0, gravity=0.0, link={"damping_ratio": (0.0,)})
    scen = Scenario(duration_s=2.0, reference=0.0, initial_eta=(1e-3, 1e-4, 1e-5),
                    sensors=SensorOptions(quantise_encoder=False))
    res = simulate(model, ConstantTorque(0.0), scen, method="reference")
    for j, mode in enumerate(model.basis):
        print(f"\nrecipe, locked joint: mode {j + 1} zero-crossing frequency vs model, relative "
              f"{abs(_zero_crossing_frequency(res.t, res.eta[:, j]) / mode.frequency_hz - 1):.1e}")
        assert abs(_zero_crossing_frequency(res.t, res.eta[:, j]) / mode.frequency_hz - 1) < 1e-3


@pytest.mark.parametrize("n, bound", [(1, 6e-3), (3, 4e-5), (6, 2e-6)])
def test_recipe_model_static_deflection_closed_form(n, bound):
    model = _recipe_model(n, hub_inertia_kg_m2=1e7, coulomb_friction_nm=0.0,
                          viscous_friction_nm_s_rad=0.0, link={"damping_ratio": (0.7,)})
    rb = model.robot
    ei, L = rb.link.bending_stiffness_n_m2, rb.link.length_m
    q, P = rb.link.mass_per_length_kg_m * rb.gravity_m_s2, rb.payload.mass_kg * rb.gravity_m_s2
    exact = q * L ** 4 / (8 * ei) + P * L ** 3 / (3 * ei)
    res = simulate(model, ConstantTorque(0.0), Scenario(duration_s=1.5, reference=0.0, initial_eta="zero",
                   sensors=SensorOptions(quantise_encoder=False)), method="reference")
    print(f"\nstatic tip deflection truncation, paper recipe, n = {n}: {-res.tip_deflection[-1] / exact - 1:+.2e}")
    assert abs(-res.tip_deflection[-1] / exact - 1) < bound


def test_tip_impact_speeds_up_a_light_hub_and_balances_angular_momentum():
    # A free joint (no torque, no gravity, no damping) moving at 2 rad/s hits a stop at the tip.
    # Reference (Lagrange, independent of the integrator): T does not depend on theta and there is no
    # potential in theta, so the angular momentum about the hub p = (m_rr0 + eta'M_w eta) theta_t +
    # m_rf'eta_t changes only by the contact moment: p(t) = p(0) - x_c int F dt. With a hub light
    # against the link (2e-4 vs 4.5e-3 kg m^2) the stopped tip makes the link pivot near the tip and
    # the HUB speeds up (measured 6.3 rad/s) while p falls; with a heavy hub it barely changes. This is
    # why verify's collision speed check excludes the contact phase (fltune.stages.verify.evaluate.free_joint_speed).
    from scipy.integrate import cumulative_trapezoid
    from fltune.sim.dynamics import plant_params
    peaks = {}
    for hub in (2e-4, 2e-2):
        model = cantilever_model(3, hub=hub, gravity=0.0, zeta=0.0)
        ob = Obstacle(angle_rad=0.2, position_m=0.5, stiffness_n_m=2e3, damping_n_s_m=0.0)
        scen = Scenario(duration_s=0.4, reference=0.0, obstacles=(ob,), initial_theta_dot_rad_s=2.0,
                        initial_eta="zero")
        res = simulate(model, ConstantTorque(0.0, sample_rate_hz=10000.0), scen, method="reference")
        pp = plant_params(model)
        eta, etad = np.asarray(res.eta), np.asarray(res.eta_dot)
        p = (pp.m_rr0 + np.einsum("ki,ij,kj->k", eta, pp.M_w, eta)) * res.theta_dot + etad @ pp.m_rf
        f = np.asarray(res.contact_force)
        ref = p[0] - 0.5 * cumulative_trapezoid(f, res.t, initial=0.0)
        print(f"\ntip impact, hub {hub} kg m^2: angular momentum balance, relative "
              f"{np.max(np.abs(p - ref)) / abs(p[0]):.1e}; peak hub speed in contact "
              f"{np.max(res.theta_dot[f > 0.0]):.1f} rad/s")
        assert np.max(np.abs(p - ref)) < 2e-3 * abs(p[0])           # measured 2.6e-4, 5.3e-5
        assert p[-1] < 0.0                                          # it bounced back
        on = f > 0.0
        assert np.max(np.abs(res.theta_dot[: int(np.argmax(on))] - 2.0)) < 1e-9   # free before contact
        peaks[hub] = float(np.max(res.theta_dot[on]))
    assert peaks[2e-4] > 2.5 * 2.0          # light hub: impact transient far above the approach speed
    assert peaks[2e-2] < 1.1 * 2.0          # heavy hub: hardly any
