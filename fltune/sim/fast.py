"""Compiled fast path: the whole closed loop as CasADi ``mapaccum`` calls, generated C, cached .so.

One control sample (sensors -> controller mirror -> delay/clamp -> RK4 plant sub-steps, exactly the
reference loop's order, fltune/sim/simulate.py) is one CasADi SX function; ``mapaccum`` chains
``CHUNK`` samples, and the horizon is a few calls of that chunk (the state is carried between them),
so the per-sample Python overhead is gone. Plant, environment and controller constants are function
*inputs*, so one compiled function serves every model / Monte Carlo sample with the same structure
(n modes, obstacles, pushes, sub-steps, delay, controller family, filter order).

The function is compiled once with CasADi code generation + the C compiler (``CC``, default ``gcc``;
``-O1 -ffp-contract=off`` so no fused multiply-adds change the rounding) into a cache directory
(``$FLTUNE_CACHE_DIR``, else ``$XDG_CACHE_HOME/fltune``, else ``~/.cache/fltune``), keyed by a hash of
the serialised expression. Without a working compiler (or with ``FLTUNE_SIM_COMPILE=0``) the CasADi
virtual machine evaluates the same function (slower, identical results up to rounding).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .ccache import build_shared, cache_dir, compile_flags  # noqa: F401 (re-exported)
from .results import SimResult
from .prepared import NEAR_MARGIN_M, NEAR_PERIODS, _result, prepare, quantise
from .reference import simulate_reference

__all__ = ["simulate_fast", "build_loop_function", "sample_function", "loop_inputs",
           "unpack_outputs", "cache_dir", "compile_flags", "CHUNK"]

#: Samples per compiled call.
CHUNK = 1000

_FUNCS: dict = {}


def compensated_reference(mirror, theta_d):
    """``mirror.compensate`` (eq. 15) of every sample, evaluated once per distinct value (the same
    scalar function, so the same numbers as a per-sample loop)."""
    vals, inv = np.unique(np.asarray(theta_d, dtype=float), return_inverse=True)
    return np.array([mirror.compensate(float(v)) for v in vals])[inv.reshape(-1)]


def sample_function(prep, mirror, env_input: bool = False):
    """One control sample (X, U, P) -> (X', Y): SX sensors + controller, then the plant step with
    the fine (contact) or free sub-step count chosen by a short-circuit switch (only one runs).

    ``env_input``: the environment vector (with the exponential integrator's matrices, thousands of
    numbers) is a fourth input ``E`` instead of a slice of ``P`` (``P`` then holds the plant,
    controller, encoder and strain numbers): the compiled loop passes it by pointer instead of
    copying it every sample."""
    import casadi as ca
    plant, plant_free = prep.plant, prep.plant_free
    n, n_obs, n_push, d = prep.pp.n, prep.n_obs, prep.n_push, prep.delay
    nx = plant.nx                        # plant state incl. the bench-effect states
    nxa = plant.nxa                      # plant state + load-cell states (fltune.sim.dynamics.Plant)
    T = plant.sample_period_s
    ctrl = mirror.build()
    ncs = mirror.n_state
    nX = nxa + ncs + d + 2 * n_obs
    nU = 2 + n_obs + n_push
    n_p, n_e, n_c = prep.pvec.size, prep.evec.size, mirror.param_vector().size
    nP = n_p + n_e + n_c + 2
    X = ca.SX.sym("X", nX)
    U = ca.SX.sym("U", nU)
    P = ca.SX.sym("P", nP - n_e)     # plant, controller, encoder, strain quantum
    e = ca.SX.sym("E", n_e)          # environment (+ the exponential integrator's matrices)
    p, c = P[:n_p], P[n_p:n_p + n_c]
    enc, squant = P[n_p + n_c], P[n_p + n_c + 1]
    x = X[:nx]
    xa = X[:nxa]
    cs = X[nxa:nxa + ncs]
    buf = X[nxa + ncs:nxa + ncs + d]
    side = X[nxa + ncs + d:nxa + ncs + d + n_obs]
    prev_on = X[nxa + ncs + d + n_obs:]
    thd = U[0]
    on = U[1:1 + n_obs]
    fpush = U[1 + n_obs:1 + n_obs + n_push]
    noise = U[1 + n_obs + n_push]
    P_ = plant.layout.unpack(p)
    th, eta = x[0], x[1:n + 1]
    enc_safe = ca.if_else(enc > 0, enc, 1.0)
    if prep.enc_index:                       # backlash: the encoder is on the motor
        th = x[prep.enc_index]
    theta_m = ca.if_else(enc > 0, enc_safe * ca.floor(th / enc_safe + 0.5), th)
    strain_true = x[prep.aa_index] if prep.aa_index else ca.dot(P_["strain"], eta)
    raw = strain_true + noise
    sq_safe = ca.if_else(squant > 0, squant, 1.0)
    strain_m = ca.if_else(squant > 0, sq_safe * ca.floor(raw / sq_safe + 0.5), raw)
    near = ca.SX(0.0)
    if n_obs:
        coord = plant.coord(x, e)
        new = ca.logic_and(on > 0, prev_on == 0)
        side = ca.if_else(new, ca.if_else(coord <= 0, 1.0, -1.0), side)
        fc = plant.contact(x, on, side, p, e)
        for i in range(n_obs):   # same rule as simulate.near_contact
            o = i * (4 + n)
            xc, phic = e[o + 1], e[o + 4:o + 4 + n]
            sd = xc * x[n + 1] + ca.dot(phic, x[n + 2:2 * n + 2])
            hit = side[i] * coord[i] + (NEAR_PERIODS * T) * ca.fabs(sd) + NEAR_MARGIN_M > 0
            near = ca.logic_or(near, ca.logic_and(on[i] > 0, hit))
    else:
        fc = ca.SX(0, 1)
    cs_new, tau_cmd, sig = ctrl(cs, thd, theta_m, strain_m, c)
    if d:
        applied = buf[0]
        buf_new = ca.vertcat(*[buf[i] for i in range(1, d)], tau_cmd)
    else:
        applied, buf_new = tau_cmd, ca.SX(0, 1)
    peak = P_["tau_peak"]
    tau_app = ca.if_else(applied > peak, peak, ca.if_else(applied < -peak, -peak, applied))
    rest_new = ca.vertcat(cs_new, buf_new, side, on)
    Y = ca.vertcat(x, theta_m, strain_m, plant.outputs(x, p), tau_cmd, tau_app, fc,
                   plant.energy(x, p), near, sig)
    pre = ca.Function("fltune_pre", [X, U, P, e], [xa, tau_app, side, rest_new, Y, near])
    Xm, Um, Pm, Em = ca.MX.sym("X", nX), ca.MX.sym("U", nU), ca.MX.sym("P", nP - n_e), ca.MX.sym("E", n_e)
    xm, taum, sidem, restm, Ym, nearm = pre(Xm, Um, Pm, Em)
    onm, fpm = Um[1:1 + n_obs], Um[1 + n_obs:1 + n_obs + n_push]
    pm, em = Pm[:n_p], Em
    if n_obs:
        x_new = ca.if_else(nearm, plant.step_call(xm, taum, onm, sidem, fpm, pm, em),
                           plant_free.step_call(xm, taum, onm, sidem, fpm, pm, em), True)
    else:
        x_new = plant_free.step_call(xm, taum, onm, sidem, fpm, pm, em)
    if n_obs:   # load cell: F_f and J at t_k, the period's sub-step maxima of F and F_f (after the step)
        Ym = ca.vertcat(Ym, xm[nx], xm[nx + 2], x_new[nx + 3], x_new[nx + 4])
    if env_input:
        return ca.Function("fltune_sample", [Xm, Um, Pm, Em], [ca.vertcat(x_new, restm), Ym])
    inner = ca.Function("fltune_sample_e", [Xm, Um, Pm, Em], [ca.vertcat(x_new, restm), Ym])
    Pf = ca.MX.sym("P", nP)          # the loop_inputs layout: [p, e, controller, encoder, quantum]
    out = inner(Xm, Um, ca.vertcat(Pf[:n_p], Pf[n_p + n_e:]), Pf[n_p:n_p + n_e])
    return ca.Function("fltune_sample", [Xm, Um, Pf], list(out))


def _compile(fun, name: str):
    """Generated C + the C compiler, cached by content hash; returns an external Function or None."""
    import casadi as ca

    def write(tmp):
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        return Path(tmp) / f"{name}.c"

    so = build_shared(name, fun.serialize() + ca.__version__, write)
    if so is None:
        return None
    try:
        return ca.external(fun.name(), str(so))
    except RuntimeError:
        return None


def build_loop_function(prep, mirror, compile: bool = True):
    """The chunk function ``(X0, U[:, CHUNK], P) -> (X[:, CHUNK], Y[:, CHUNK])`` (cached)."""
    from .prepared import loop_structure_key
    key = (loop_structure_key(prep, mirror), bool(compile))
    f = _FUNCS.get(key)
    if f is not None:
        return f
    step = sample_function(prep, mirror)
    loop = step.mapaccum("fltune_loop", CHUNK)
    f = _compile(loop, "fltune_loop") if compile else None
    if f is None:
        f = loop
    _FUNCS[key] = f
    return f


def simulate_fast(model, controller, scenario, mirror, *, substeps=None,
                  friction_velocity_rad_s=None, compile: bool = True, integrator: str = "etd") -> SimResult:
    """Fast path of :func:`fltune.sim.simulate` (same inputs, same recorded quantities).

    ``mirror`` comes from :func:`fltune.sim.fast_controllers.mirror_for`; ``compile=False`` evaluates
    the same function on the CasADi virtual machine. The Python controller object is reset (to the
    initial measured angle) but not stepped.
    """
    prep = prepare(model, controller, scenario, substeps=substeps,
                   friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    s, pp = prep.sampled, prep.pp
    if not np.all(np.isfinite(s.theta_d)):
        return simulate_reference(model, controller, scenario, substeps=substeps,
                                  friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    f = build_loop_function(prep, mirror, compile)
    N1 = s.t.size
    thd = compensated_reference(mirror, s.theta_d)
    U, P, X = loop_inputs(prep, controller, mirror, thd)
    n_chunks = -(-N1 // CHUNK)
    # zero-copy evaluation through a FunctionBuffer; CasADi matrices are column-major, so a
    # C-ordered (CHUNK, rows) numpy array is the (rows, CHUNK) CasADi matrix
    Upad = np.zeros((n_chunks * CHUNK, U.shape[0]))
    Upad[:N1] = U.T
    Pb = np.ascontiguousarray(np.broadcast_to(P, (CHUNK, P.size)))
    Xb = np.ascontiguousarray(X, dtype=float)
    Xout = np.zeros((CHUNK, X.size))
    Yall = np.zeros((n_chunks * CHUNK, f.size1_out(1)))
    Ub = np.zeros((CHUNK, U.shape[0]))
    Yb = np.zeros((CHUNK, f.size1_out(1)))
    buf, run = f.buffer()
    buf.set_arg(0, memoryview(Xb))
    buf.set_arg(1, memoryview(Ub))
    buf.set_arg(2, memoryview(Pb))
    buf.set_res(0, memoryview(Xout))
    buf.set_res(1, memoryview(Yb))
    for i in range(n_chunks):
        Ub[:] = Upad[i * CHUNK:(i + 1) * CHUNK]
        run()
        Yall[i * CHUNK:(i + 1) * CHUNK] = Yb
        Xb[:] = Xout[-1]
    Y = Yall[:N1]
    res = unpack_outputs(Y, prep, mirror, "fast")
    if res is None:
        return simulate_reference(model, controller, scenario, substeps=substeps,
                                  friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    return res


def loop_inputs(prep, controller, mirror, thd):
    """Inputs of the sample function: ``U`` (rows: theta_d (compensated: ``thd``), obstacle on/off,
    push forces, strain noise; one column per sample), ``P`` (plant, environment, controller,
    encoder resolution, strain quantum) and the initial loop state ``X``. Resets ``controller`` to
    the initial measured angle (leaves the Python object consistent)."""
    s = prep.sampled
    theta0_m = float(quantise(prep.x0[prep.enc_index], prep.enc_res))
    controller.reset(theta0_m)
    U = np.vstack([np.asarray(thd, dtype=float)[None, :], s.obstacle_active.T, s.push_force.T,
                   s.strain_noise[None, :]])
    P = np.concatenate([prep.pvec, prep.evec, mirror.param_vector(), [prep.enc_res, prep.strain_quantum]])
    X = np.concatenate([prep.x0a, mirror.initial_state(theta0_m), np.zeros(prep.delay),
                        np.ones(prep.n_obs), np.zeros(prep.n_obs)])
    return U, P, X


def unpack_outputs(Y, prep, mirror, method):
    """The :class:`SimResult` of the per-sample outputs ``Y`` (rows: samples) of the sample function;
    None when a recorded quantity is not finite (the caller falls back to the reference loop)."""
    s, n, N1 = prep.sampled, prep.pp.n, Y.shape[0]
    n_lc = 4 if prep.n_obs else 0
    lc = Y[:, Y.shape[1] - n_lc:] if n_lc else None
    Y = Y[:, :Y.shape[1] - n_lc]
    if not np.all(np.isfinite(Y[:, :-len(mirror.signal_names)])) or (
            lc is not None and not np.all(np.isfinite(lc))):
        return None
    nx, no = prep.x0.size, prep.n_obs
    cols = np.cumsum([0, nx, 1, 1, 5, 1, 1, no, 1, 1])
    Xs, theta_m, strain_m, outs, tau_cmd, tau_app, fc, energy, fine = (
        Y[:, a:b] for a, b in zip(cols[:-1], cols[1:]))
    theta_m, strain_m, tau_cmd, tau_app, energy, fine = (
        v[:, 0] for v in (theta_m, strain_m, tau_cmd, tau_app, energy, fine))
    sig = Y[:, cols[-1]:]
    signals = {name: sig[:, j].copy() for j, name in enumerate(mirror.signal_names)}
    for name in mirror.nan_signals:
        signals[name] = np.full(N1, np.nan)
    for name in ("saturated", "actuator_saturated"):
        signals[name] = signals[name].astype(float)
    signals["fault"] = np.zeros(N1)
    signals["fault_now"] = np.zeros(N1)
    signals["fine_step"] = fine.copy()
    return _result(s, Xs, theta_m, strain_m, outs, tau_cmd, tau_app, fc, energy, signals, method,
                   prep, n, lc)
