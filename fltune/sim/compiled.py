"""Compiled closed loop: the whole scenario as ONE call of a compiled C loop (docs/simulator.md, "Loops").

The loop body is the fast path's sample function (:func:`fltune.sim.fast.sample_function`: sensors ->
controller mirror -> delay/clamp -> the plant's RK4 sub-steps with the load-cell states, the contact
step chosen by the near-contact rule and the onset split run only in a sub-step with a predicted
onset), generated to C by CasADi's code generator. A hand-written C driver in the same translation
unit runs it over every sample of the scenario and does the per-sample work around it: the
deflection compensation of the reference (eq. 15, the arithmetic of
:func:`fltune.control.deflection.table_offset`) and the state hand-over. Python calls it once per
scenario through ctypes.

The shared object is compiled with the system C compiler and the flags of :mod:`fltune.sim.ccache`
(``-ffp-contract=off``), cached by a hash of the serialised sample function and the driver source.
It evaluates the same generated code as the fast path, so both give the same numbers; the tests hold
it to the reference loop at the fast path's tolerances (tests/test_sim_compiled.py).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from .ccache import build_shared, compiler
from .fast_controllers import identity_reference
from .fast import loop_inputs, sample_function, unpack_outputs
from .prepared import loop_structure_key, prepare
from .reference import simulate_reference
from .results import SimResult

__all__ = ["simulate_compiled", "compiled_available", "build_compiled_loop", "DRIVER_SOURCE"]

#: The C driver appended to the generated sample function ``fltune_sample``.
DRIVER_SOURCE = r"""
#include <stdlib.h>
#include <string.h>

/* theta_d + theta_e(theta_d), fltune.control.deflection (same operations, same order) */
static double fltune_compensate(double td, long long mode, double coef, long long nt,
                                const double* xs, const double* ys) {
  if (mode == 0) return td;
  if (mode == 2) return td + coef * cos(td);
  double off;
  if (td <= xs[0]) {
    off = ys[0];
  } else if (td >= xs[nt - 1]) {
    off = ys[nt - 1];
  } else {
    long long i = 0;
    while (i + 1 < nt && xs[i + 1] <= td) i++;   /* bisect_right(xs, td) - 1 */
    off = ys[i] + (td - xs[i]) * (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]);
  }
  return td + off;
}

/* N samples: U (N x nU, row per sample), Y (N x nY). Returns 0, or 1 + the failing sample. */
CASADI_SYMBOL_EXPORT long long fltune_run(long long N, long long nX, long long nU, long long nY,
    const double* X0, const double* U, const double* P, const double* E, double* Y, double* Xend,
    long long dmode, double dcoef, long long nt, const double* txs, const double* tys) {
  casadi_int sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0;
  long long k, status = 0;
  fltune_sample_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (sz_arg < 4) sz_arg = 4;
  if (sz_res < 2) sz_res = 2;
  const casadi_real** arg = (const casadi_real**) malloc(sizeof(casadi_real*) * sz_arg);
  casadi_real** res = (casadi_real**) malloc(sizeof(casadi_real*) * sz_res);
  casadi_int* iw = (casadi_int*) malloc(sizeof(casadi_int) * (sz_iw > 0 ? sz_iw : 1));
  casadi_real* w = (casadi_real*) malloc(sizeof(casadi_real) * (sz_w > 0 ? sz_w : 1));
  double* x = (double*) malloc(sizeof(double) * nX);
  double* xn = (double*) malloc(sizeof(double) * nX);
  double* u = (double*) malloc(sizeof(double) * (nU > 0 ? nU : 1));
  if (!arg || !res || !iw || !w || !x || !xn || !u) { status = -1; goto done; }
  memcpy(x, X0, sizeof(double) * nX);
  for (k = 0; k < N; k++) {
    double* t;
    memcpy(u, U + k * nU, sizeof(double) * nU);
    u[0] = fltune_compensate(u[0], dmode, dcoef, nt, txs, tys);
    arg[0] = x; arg[1] = u; arg[2] = P; arg[3] = E;
    res[0] = xn; res[1] = Y + k * nY;
    if (fltune_sample(arg, res, iw, w, 0)) { status = 1 + k; break; }
    t = x; x = xn; xn = t;
  }
  memcpy(Xend, x, sizeof(double) * nX);
done:
  free(arg); free(res); free(iw); free(w); free(x); free(xn); free(u);
  return status;
}
"""

_LOOPS: dict = {}


def compiled_available() -> bool:
    """True when a C compiler is there (``$CC``/gcc on PATH and ``FLTUNE_SIM_COMPILE`` not 0)."""
    return compiler() is not None


class CompiledLoop:
    """ctypes handle of one compiled loop (one structure: modes, obstacles, pushes, steps, delay,
    controller family)."""

    def __init__(self, so: Path, nX: int, nU: int, nY: int):
        self.lib = ctypes.CDLL(str(so))
        self.nX, self.nU, self.nY = nX, nU, nY
        f = self.lib.fltune_run
        dp = ctypes.POINTER(ctypes.c_double)
        ll = ctypes.c_longlong
        f.restype = ll
        f.argtypes = [ll, ll, ll, ll, dp, dp, dp, dp, dp, dp, ll, ctypes.c_double, ll, dp, dp]
        self._f = f

    def run(self, X0, U, P, E, deflection):
        """Run the loop over the columns of ``U`` (``P`` without, ``E`` the environment vector);
        returns (Y (N x nY), final state, status)."""
        N = U.shape[1]
        Uc = np.ascontiguousarray(U.T, dtype=float)
        Y = np.zeros((N, self.nY))
        Xend = np.zeros(self.nX)
        X0 = np.ascontiguousarray(X0, dtype=float)
        P = np.ascontiguousarray(P, dtype=float)
        E = np.ascontiguousarray(E if len(E) else [0.0], dtype=float)
        mode, coef, xs, ys = deflection
        xs = np.ascontiguousarray(xs if len(xs) else [0.0], dtype=float)
        ys = np.ascontiguousarray(ys if len(ys) else [0.0], dtype=float)
        ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))   # noqa: E731
        status = self._f(N, self.nX, self.nU, self.nY, ptr(X0), ptr(Uc), ptr(P), ptr(E), ptr(Y), ptr(Xend),
                         int(mode), float(coef), int(xs.size), ptr(xs), ptr(ys))
        return Y, Xend, int(status)


def _deflection_args(mirror):
    """(mode, coefficient, table theta, table offset) of the mirror's compensation, or None when the
    compensation is not a :class:`fltune.control.DeflectionCompensator` the C driver knows."""
    from fltune.control import DeflectionCompensator
    comp = mirror.compensate
    if isinstance(comp, DeflectionCompensator):
        if comp.mode == "off":
            return (0, 0.0, (), ())
        if comp.mode == "first-order":
            return (2, float(comp._c), (), ())
        if comp.mode == "table" and len(comp._xs) >= 1 and len(comp._xs) == len(comp._ys):
            return (1, 0.0, tuple(comp._xs), tuple(comp._ys))
        return None
    if comp is identity_reference:     # PD-sat uses the raw reference
        return (0, 0.0, (), ())
    return None


def build_compiled_loop(prep, mirror) -> CompiledLoop | None:
    """The compiled loop for this structure (in-process and on-disk cache), or None (no compiler or
    compilation failed)."""
    key = loop_structure_key(prep, mirror)
    loop = _LOOPS.get(key)
    if loop is not None:
        return loop
    import casadi as ca
    fun = sample_function(prep, mirror, env_input=True)
    name = "fltune_cloop"

    def write(tmp):
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(str(tmp) + "/")
        src = Path(tmp) / f"{name}.c"
        with open(src, "a") as fh:
            fh.write(DRIVER_SOURCE)
        return src

    so = build_shared(name, fun.serialize() + ca.__version__ + DRIVER_SOURCE, write)
    if so is None:
        return None
    try:
        loop = CompiledLoop(so, fun.size1_in(0), fun.size1_in(1), fun.size1_out(1))
    except OSError:
        return None
    _LOOPS[key] = loop
    return loop


def simulate_compiled(model, controller, scenario, mirror, *, substeps=None,
                      friction_velocity_rad_s=None, integrator: str = "etd") -> SimResult | None:
    """Compiled loop of :func:`fltune.sim.simulate` (same inputs, same recorded quantities).

    Returns None when no loop can be compiled here (the dispatcher then runs the fast path). Falls
    back to the reference loop for a non-finite reference or result, like the fast path.
    """
    prep = prepare(model, controller, scenario, substeps=substeps,
                   friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    s = prep.sampled
    defl = _deflection_args(mirror)
    if defl is None:
        return None
    if not np.all(np.isfinite(s.theta_d)):
        return simulate_reference(model, controller, scenario, substeps=substeps,
                                  friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    loop = build_compiled_loop(prep, mirror)
    if loop is None:
        return None
    U, P, X = loop_inputs(prep, controller, mirror, s.theta_d)     # raw reference: compensated in C
    n_p, n_e = prep.pvec.size, prep.evec.size
    Y, _, status = loop.run(X, U, np.concatenate([P[:n_p], P[n_p + n_e:]]), P[n_p:n_p + n_e], defl)
    res = unpack_outputs(Y, prep, mirror, "compiled") if status == 0 else None
    if res is None:
        return simulate_reference(model, controller, scenario, substeps=substeps,
                                  friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    return res
