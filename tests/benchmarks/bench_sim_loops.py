"""Benchmark (issue 16): the three closed loops side by side on the paper collision scenario.

Paper recipe (bench plant effects as the recipe sets them), 10 s, fl-vb-psmc, the tip hits a load cell
at 0.6 rad during the first move. Per mode count (default 1, 3, 6; ``FLTUNE_BENCH_MODES``) it prints,
from the same process and interleaved rounds (median of ``FLTUNE_BENCH_ROUNDS``, default 5):

- compiled: one C call per scenario (fltune.sim.compiled), with the default exponential integrator
  ("etd") and with the RK4 scheme ("rk4", the previous default) in the same interleaved rounds;
- fast: the same generated sample function in chunks of 1000 samples from Python (fltune.sim.fast);
- numpy RK4 baseline: the same model (CasADi ODE), the same integrator and sub-steps and the same
  Python controller, stepped by a plain numpy loop (on the first 0.3 s, scaled to 10 s: it is slow);
- ODE evaluations per sample, counted from the recorded step choice: RK4 (4 per sub-step, + 4 per
  sub-step with a predicted onset) and the exponential scheme (4 stages + 1 for the event test per
  sub-step; a sub-step with an event runs the RK4 pieces on top, not counted: they are rare).

Target: >= 500x real time at 3 modes. Run: ``python -m pytest tests/benchmarks/bench_sim_loops.py -s``
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from pathlib import Path

import numpy as np

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "paper-al-beam.yaml"
MODES = tuple(int(v) for v in os.environ.get("FLTUNE_BENCH_MODES", "1,3,6").split(","))
ROUNDS = int(os.environ.get("FLTUNE_BENCH_ROUNDS", "5"))
BASE_S = float(os.environ.get("FLTUNE_BENCH_BASELINE_S", "0.3"))   # numpy RK4 slice, s (scaled to 10 s)


def _scenario(duration=10.0):
    from fltune.sim import Obstacle, Scenario
    ref = lambda t: 0.0 if t < 0.5 else (1.0 if t < 7.0 else 0.0)   # noqa: E731
    return Scenario(duration_s=duration, reference=ref, name="paper-collision",
                    obstacles=(Obstacle(angle_rad=0.6, position_m=0.5, t_on_s=0.0, t_off_s=4.0),))


def numpy_rk4_loop(model, controller, scenario):
    """The straightforward loop: the Python controller and a numpy RK4 over the CasADi ODE, with the
    simulator's sub-step counts and near-contact rule (no onset split, no load-cell states)."""
    from fltune.sim.prepared import _dot, near_contact, prepare, quantise
    prep = prepare(model, controller, scenario, integrator="rk4")
    pp, s, ode = prep.pp, prep.sampled, prep.plant.ode
    n, T = pp.n, s.sample_period_s
    x = prep.x0.copy()
    controller.reset(float(quantise(x[prep.enc_index], prep.enc_res)))
    side, prev_on = np.ones(prep.n_obs), np.zeros(prep.n_obs)
    geo = [(ob.position_m, ob.angle_rad, pp.phi(ob.position_m)) for ob in scenario.obstacles]
    calls = 0
    for k in range(s.t.size):
        on = s.obstacle_active[k]
        for i, (xc, alpha, phic) in enumerate(geo):
            if on[i] > 0 and prev_on[i] == 0:
                side[i] = 1.0 if xc * x[0] + _dot(phic, x[1:n + 1]) - xc * alpha <= 0 else -1.0
        prev_on = on.copy()
        strain = quantise(_dot(pp.strain, x[1:n + 1]) + s.strain_noise[k], prep.strain_quantum)
        u = controller.step(float(s.theta_d[k]), float(quantise(x[prep.enc_index], prep.enc_res)),
                            float(strain))
        u = min(max(u, -pp.tau_peak), pp.tau_peak)
        m = prep.substeps if near_contact(x, n, on, side, geo, T) else prep.substeps_free
        h = T / m
        f = lambda y: np.asarray(ode(y, u, on, side, s.push_force[k], prep.pvec, prep.evec)).ravel()  # noqa
        for _ in range(m):
            k1 = f(x)
            k2 = f(x + h / 2 * k1)
            k3 = f(x + h / 2 * k2)
            k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            calls += 4
    return calls / s.t.size


def _cpu(fn):
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def test_bench_sim_loops():
    from fltune.control import make_controller
    from fltune.model import build_model
    from fltune.params import ControllerParams
    from fltune.robot import load_robot
    from fltune.sim import simulate
    robot = load_robot(RECIPE)
    scen = _scenario()
    d = scen.duration_s
    print(f"\npaper collision scenario, {d:.0f} s at 1 kHz; medians of {ROUNDS} interleaved rounds; "
          f"x = real-time factor")
    for n in MODES:
        model = build_model(robot, n_modes=n)
        params = ControllerParams.from_robot(robot, model)
        ctrl = make_controller("fl-vb-psmc", params)
        comp = simulate(model, ctrl, scen, method="compiled")     # compile / load the cache
        comp_rk = simulate(model, ctrl, scen, method="compiled", integrator="rk4")
        fast = simulate(model, ctrl, scen, method="fast")
        tc, tr, tf = [], [], []
        for _ in range(ROUNDS):
            tc.append(_cpu(lambda: simulate(model, ctrl, scen, method="compiled")))
            tr.append(_cpu(lambda: simulate(model, ctrl, scen, method="compiled", integrator="rk4")))
            tf.append(_cpu(lambda: simulate(model, ctrl, scen, method="fast")))
        short = dataclasses.replace(scen, duration_s=BASE_S)
        t0 = time.process_time()
        calls_np = numpy_rk4_loop(model, make_controller("fl-vb-psmc", params), short)
        tb = time.process_time() - t0
        mc, mr, mf = statistics.median(tc), statistics.median(tr), statistics.median(tf)
        print(f"{n} mode(s), load average {os.getloadavg()[0]:.1f}; CPU time (user+sys) medians:")
        for name, res, m in (("etd", comp, mc), ("rk4", comp_rk, mr)):
            fine = res.signals["fine_step"]
            sf, sc = res.substeps_free, res.substeps
            per = 5 if name == "etd" else 4
            calls = float(np.mean(np.where(fine > 0, per * sc, per * sf)))
            print(f"  compiled {name}  : {m * 1e3:8.1f} ms  {d / m:7.1f}x   substeps free/contact {sf}/{sc}, "
                  f"contact step in {100 * fine.mean():.0f} % of the samples, {calls:.1f} ODE calls/sample")
        print(f"  etd / rk4 speed  : {mr / mc:.2f}x (same process, interleaved)")
        print(f"  fast etd (chunked, Python): {mf * 1e3:8.1f} ms  {d / mf:7.1f}x   compiled/fast {mf / mc:.2f}")
        print(f"  numpy RK4 loop baseline   : {tb * 1e3 * d / BASE_S:8.0f} ms  {BASE_S / tb:7.2f}x   "
              f"({BASE_S:g} s slice, {calls_np:.0f} ODE calls/sample)")
        np.testing.assert_array_equal(comp.theta, fast.theta)          # same generated code
        if n == 3:
            print(f"  target >= 500x at 3 modes: {'met' if d / mc >= 500 else f'NOT met ({500 * mc / d:.1f}x to go)'}"
                  f" (rk4 x {mr / mc:.2f}: {213 * mr / mc:.0f}x on the lead's idle 213x baseline)")
