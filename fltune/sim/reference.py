"""The reference loop (ground truth): the Python controller object and a CasADi plant-step call per
control sample, in the order given in fltune/sim/simulate.py's module docstring."""

from __future__ import annotations

import numpy as np

from .prepared import _dot, _result, near_contact, post_outputs, prepare, quantise
from .results import SimResult
from .scenario import Scenario

__all__ = ["simulate_reference"]


def _sig_arrays(rows: list[dict], n: int) -> dict:
    keys = sorted({k for r in rows for k in r})
    out = {}
    for k in keys:
        out[k] = np.array([float(r.get(k, np.nan)) for r in rows])
    return out


def simulate_reference(model, controller, scenario: Scenario, *, substeps: int | None = None,
                       friction_velocity_rad_s: float | None = None, integrator: str = "etd") -> SimResult:
    """Reference loop: Python controller ``step`` + CasADi plant step per sample (ground truth)."""
    prep = prepare(model, controller, scenario, substeps=substeps,
                   friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    pp, plant, s = prep.pp, prep.plant, prep.sampled
    n, N1 = pp.n, s.t.size
    X = np.zeros((N1, prep.x0.size))
    theta_m = np.zeros(N1)
    strain_m = np.zeros(N1)
    tau_cmd = np.zeros(N1)
    tau_app = np.zeros(N1)
    sides = np.ones((N1, prep.n_obs))
    sig_rows = []
    side = np.ones(prep.n_obs)
    prev_on = np.zeros(prep.n_obs)
    buf = [0.0] * prep.delay
    peak = pp.tau_peak
    geo = [(ob.position_m, ob.angle_rad, pp.phi(ob.position_m)) for ob in scenario.obstacles]
    x = prep.x0a.copy()
    nx = prep.x0.size             # plant state incl. the bench-effect states (load-cell states after it)
    lc = np.zeros((N1, 4))        # F_f, J at t_k; per-period sub-step maxima of F and F_f
    controller.reset(float(quantise(x[prep.enc_index], prep.enc_res)))
    p, e = prep.pvec, prep.evec
    off = plant.packed_offsets
    z = np.zeros(off[-1])
    z[off[5]:off[6]] = p
    z[off[6]:off[7]] = e
    step_packed, step_free = plant.step_packed, prep.plant_free.step_packed
    T = s.sample_period_s
    fine = np.zeros(N1, dtype=bool)
    for k in range(N1):
        X[k] = x[:nx]
        theta_m[k] = quantise(x[prep.enc_index], prep.enc_res)
        eps_k = x[prep.aa_index] if prep.aa_index else _dot(pp.strain, x[1:n + 1])
        strain_m[k] = quantise(eps_k + s.strain_noise[k], prep.strain_quantum)
        on = s.obstacle_active[k]
        if prep.n_obs:
            for i, (xc, alpha, phic) in enumerate(geo):
                if on[i] > 0 and prev_on[i] == 0:   # placed now: block the side it lies on
                    coord = xc * x[0] + _dot(phic, x[1:n + 1]) - xc * alpha
                    side[i] = 1.0 if coord <= 0 else -1.0
            prev_on = on.copy()
            sides[k] = side
        u = float(controller.step(float(s.theta_d[k]), float(theta_m[k]), float(strain_m[k])))
        tau_cmd[k] = u
        if prep.delay:
            buf.append(u)
            u = buf.pop(0)
        u = min(max(u, -peak), peak)
        tau_app[k] = u
        sig_rows.append(dict(getattr(controller, "signals", {}) or {}))
        z[:off[1]] = x
        z[off[1]] = u
        z[off[2]:off[3]] = on
        z[off[3]:off[4]] = side
        z[off[4]:off[5]] = s.push_force[k]
        fine[k] = prep.n_obs > 0 and near_contact(x[:nx], n, on, side, geo, T)
        x_new = np.asarray((step_packed if fine[k] else step_free)(z)).reshape(-1)
        if prep.n_obs:
            lc[k] = (x[nx], x[nx + 2], x_new[nx + 3], x_new[nx + 4])
        x = x_new
    outs, fc, energy = post_outputs(plant, X, s.obstacle_active, sides, p, e)
    signals = _sig_arrays(sig_rows, N1)
    signals["fine_step"] = fine.astype(float)
    return _result(s, X, theta_m, strain_m, outs, tau_cmd, tau_app, fc, energy, signals,
                   "reference", prep, n, lc)


