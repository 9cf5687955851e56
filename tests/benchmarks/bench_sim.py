"""Simulator speed benchmark (issue 4): 10 s of the paper recipe at 1 kHz, 3 modes, contact on.

Prints the real-time factor of the fast path (compiled CasADi mapaccum), of the reference loop, and
of the baseline: the same closed loop (same Python controller object) with the plant integrated by
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-9) over every control period; the ratio; and
the trajectory difference of fast path and baseline against a 4x-finer-step run (accuracy).

Run: python -m pytest tests/benchmarks/bench_sim.py -s
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "paper-al-beam.yaml"


def _model():
    from fltune.robot import load_robot
    robot = load_robot(RECIPE)
    try:
        from fltune.model import build_model
        return build_model(robot, n_modes=3), "fltune.model.build_model"
    except NotImplementedError:
        from test_sim_fixtures import model_for_robot
        return model_for_robot(robot, 3), "test fixture (build_model not available)"


def _scenario():
    from fltune.sim import Obstacle, Scenario
    ref = lambda t: 0.0 if t < 0.5 else (1.0 if t < 7.0 else 0.0)
    # the tip hits a load cell at 0.6 rad during the first move; removed at 4 s
    return Scenario(duration_s=10.0, reference=ref, name="paper-collision",
                    obstacles=(Obstacle(angle_rad=0.6, position_m=0.5, t_on_s=0.0, t_off_s=4.0),))


def baseline_solve_ivp(model, controller, scenario, rtol=1e-6, atol=1e-9):
    """The straightforward closed loop: solve_ivp of the CasADi ODE over each control period."""
    from scipy.integrate import solve_ivp
    from fltune.sim.simulate import _dot, prepare, quantise
    prep = prepare(model, controller, scenario)
    pp, s, ode = prep.pp, prep.sampled, prep.plant.ode
    n, N1, T = pp.n, prep.sampled.t.size, prep.sampled.sample_period_s
    x = prep.x0.copy()
    X = np.zeros((N1, x.size))
    tau = np.zeros(N1)
    controller.reset(float(quantise(x[0], prep.enc_res)))
    side = np.ones(prep.n_obs)
    prev_on = np.zeros(prep.n_obs)
    geo = [(ob.position_m, ob.angle_rad, pp.phi(ob.position_m)) for ob in scenario.obstacles]
    for k in range(N1):
        X[k] = x
        on = s.obstacle_active[k]
        for i, (xc, alpha, phic) in enumerate(geo):
            if on[i] > 0 and prev_on[i] == 0:
                side[i] = 1.0 if xc * x[0] + _dot(phic, x[1:n + 1]) - xc * alpha <= 0 else -1.0
        prev_on = on.copy()
        strain = quantise(_dot(pp.strain, x[1:n + 1]) + s.strain_noise[k], prep.strain_quantum)
        u = controller.step(float(s.theta_d[k]), float(quantise(x[0], prep.enc_res)), float(strain))
        u = min(max(u, -pp.tau_peak), pp.tau_peak)
        tau[k] = u
        args = (u, on, side.copy(), s.push_force[k], prep.pvec, prep.evec)
        sol = solve_ivp(lambda t, y: np.asarray(ode(y, *args)).ravel(), (0.0, T), x, method="RK45",
                        rtol=rtol, atol=atol)
        x = sol.y[:, -1]
    return X, tau


def test_bench_sim():
    from fltune.control import make_controller
    from fltune.params import ControllerParams
    from fltune.sim import simulate
    model, source = _model()
    params = ControllerParams.from_robot(model.robot, model)
    scen = _scenario()
    ctrl = make_controller("fl-vb-psmc", params)
    t0 = time.perf_counter()
    simulate(model, ctrl, scen, method="fast")            # compile (or load the cached .so)
    t_first = time.perf_counter() - t0
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        fast = simulate(model, ctrl, scen, method="fast")
        times.append(time.perf_counter() - t0)
    t_fast = min(times)
    t0 = time.perf_counter()
    ref = simulate(model, ctrl, scen, method="reference")
    t_ref = time.perf_counter() - t0
    t0 = time.perf_counter()
    Xb, tau_b = baseline_solve_ivp(model, make_controller("fl-vb-psmc", params), scen)
    t_base = time.perf_counter() - t0
    fine = simulate(model, ctrl, scen, method="fast",
                    substeps=(4 * fast.substeps_free, 4 * fast.substeps))
    d = scen.duration_s
    n = model.n_modes
    L = model.robot.link.length_m

    def tip_y(X):
        wl = X[:, 1:n + 1] @ np.array([m.shape(L) for m in model.basis])
        return L * np.sin(X[:, 0]) + wl * np.cos(X[:, 0])

    Xf = np.column_stack([fast.theta, fast.eta, fast.theta_dot, fast.eta_dot])
    Xfine = np.column_stack([fine.theta, fine.eta, fine.theta_dot, fine.eta_dot])
    print()
    print(f"model: {source}; {n} modes; substeps free/contact {fast.substeps_free}/{fast.substeps}; "
          f"peak contact force {fast.contact_force.max():.1f} N")
    print(f"fast path      : {t_fast * 1e3:8.1f} ms  -> {d / t_fast:7.1f}x real time "
          f"(first call incl. compile/load {t_first:.2f} s)")
    print(f"reference loop : {t_ref * 1e3:8.1f} ms  -> {d / t_ref:7.1f}x real time")
    print(f"solve_ivp base : {t_base * 1e3:8.1f} ms  -> {d / t_base:7.1f}x real time")
    print(f"ratio fast/baseline speed: {t_base / t_fast:.1f}x")
    print(f"fast == reference: max |dtau| {np.max(np.abs(fast.torque_cmd - ref.torque_cmd)):.2e} N m, "
          f"max |dtheta| {np.max(np.abs(fast.theta - ref.theta)):.2e} rad")
    for name, X in (("fast path", Xf), ("solve_ivp baseline", Xb)):
        print(f"{name:>18s} vs 4x-finer RK4: max |dtheta| {np.max(np.abs(X[:, 0] - Xfine[:, 0])):.2e} rad, "
              f"max |dtip_y| {np.max(np.abs(tip_y(X) - tip_y(Xfine))):.2e} m")
    print(f"fast vs baseline: max |dtheta| {np.max(np.abs(Xf[:, 0] - Xb[:, 0])):.2e} rad, "
          f"max |dtip_y| {np.max(np.abs(tip_y(Xf) - tip_y(Xb))):.2e} m, "
          f"max |dtau| {np.max(np.abs(fast.torque_cmd - tau_b)):.2e} N m")
    assert np.max(np.abs(fast.torque_cmd - ref.torque_cmd)) < 1e-9
    # accuracy without encoder quantisation (with it, two correct runs may differ by a count)
    import dataclasses
    from fltune.sim import SensorOptions
    scen_q = dataclasses.replace(scen, sensors=SensorOptions(quantise_encoder=False))
    fast_q = simulate(model, ctrl, scen_q, method="fast")
    fine_q = simulate(model, ctrl, scen_q, method="fast",
                      substeps=(8 * fast.substeps_free, 8 * fast.substeps))
    Xb_q, _ = baseline_solve_ivp(model, make_controller("fl-vb-psmc", params), scen_q)
    Xf_q = np.column_stack([fast_q.theta, fast_q.eta, fast_q.theta_dot, fast_q.eta_dot])
    Xfine_q = np.column_stack([fine_q.theta, fine_q.eta, fine_q.theta_dot, fine_q.eta_dot])
    print("encoder quantisation off, against an 8x-finer RK4 run:")
    for name, X in (("fast path", Xf_q), ("solve_ivp baseline", Xb_q)):
        print(f"{name:>18s}: max |dtheta| {np.max(np.abs(X[:, 0] - Xfine_q[:, 0])):.2e} rad, "
              f"max |dtip_y| {np.max(np.abs(tip_y(X) - tip_y(Xfine_q))):.2e} m, "
              f"max |dtheta| after contact (t > 4.1 s) "
              f"{np.max(np.abs(X[fast_q.t > 4.1, 0] - Xfine_q[fast_q.t > 4.1, 0])):.2e} rad")
