"""Strain-feedback gain K_s (eq. 32): sign, root locus, constrained optimisation over the payload range.

Objective: maximise the worst-case (over payloads) damping ratio of the first flexible mode, where the
"first-mode damping" of a closed loop is the smallest damping ratio among its poles whose natural
frequency lies in the first-mode region ``[w1/rho, w1 rho]`` (``w1`` the joint-controlled first mode at
K_s = 0, ``rho = sqrt(w2/w1)``; ``rho = 3`` with one mode). Taking the minimum over the region makes the
measure insensitive to which branch "is" the mode when the mode and band-pass poles interact.

Constraints, for every payload and every K between 0 and the chosen value:
* every closed-loop pole stable, damping ratio >= ``damping_floor`` for every pole (spillover onto modes
  2..n and the filter poles);
* strain-loop gain margin >= ``gm_db`` (distance in dB of every negative-real-axis crossing from 0 dB, so a
  conditionally stable loop needs the same margin downwards) and phase margin >= ``pm_deg``;
* peak ``|v_c|`` during the reference manoeuvre <= ``vc_fraction * V``. Manoeuvre (:func:`manoeuvre`): a
  move of ``manoeuvre_rad`` at the velocity limit V with the acceleration limited to the rigid-body
  torque capacity ``(F - tau_g)/J`` (so the real controller stays nearly unsaturated), then 1 s hold,
  simulated on the linear discrete closed loop.

The feasible set is the interval ``[0, K_feas]`` found by a scan plus bisection; the optimum is found by
``scipy.optimize.minimize_scalar(method='bounded')`` on it and verified against a dense sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fltune.errors import InfeasibleError

__all__ = ["LoopCase", "GainSpec", "GainResult", "manoeuvre", "margins_from_response", "first_mode_damping",
           "choose_strain_gain", "evaluate_gain", "constraint_violation", "root_locus", "root_locus_roots"]


def margins_from_response(L: np.ndarray, w: np.ndarray) -> dict:
    """Gain and phase margins of a negative-feedback loop from its frequency response on a grid.

    Crossings are located by sign changes between grid points and linear interpolation (in log
    magnitude). python-control's ``stability_margins`` is not used directly: on discrete loops its
    polynomial method reports spurious crossings (seen on this project's joint loop).

    Returns
    -------
    dict with ``gm_db`` (smallest |20 log10 |L|| over negative-real-axis crossings, inf if none),
    ``gm_upper_db`` (crossings with |L| < 1), ``gm_lower_db`` (crossings with |L| > 1, negative dB or
    -inf), ``pm_deg`` (smallest 180 - |arg L| over gain crossovers, inf if none), ``wpc``/``wgc`` (rad/s).
    """
    L = np.asarray(L, complex)
    logm = np.log10(np.maximum(np.abs(L), 1e-300))
    im = L.imag
    gms, wpcs = [], []
    idx = np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]
    for i in idx:
        t = im[i] / (im[i] - im[i + 1])
        re = L[i].real + t * (L[i + 1].real - L[i].real)
        if re < 0:
            gms.append(-20.0 * (logm[i] + t * (logm[i + 1] - logm[i])))
            wpcs.append(w[i] + t * (w[i + 1] - w[i]))
    pms, wgcs = [], []
    idx = np.nonzero(np.sign(logm[:-1]) * np.sign(logm[1:]) < 0)[0]
    for i in idx:
        t = logm[i] / (logm[i] - logm[i + 1])
        z = L[i] + t * (L[i + 1] - L[i])
        pms.append(180.0 - abs(math.degrees(np.angle(z))))
        wgcs.append(w[i] + t * (w[i + 1] - w[i]))
    gms = np.array(gms)
    up = gms[gms > 0]
    lo = gms[gms < 0]
    out = {
        "gm_db": float(np.min(np.abs(gms))) if gms.size else math.inf,
        "gm_upper_db": float(up.min()) if up.size else math.inf,
        "gm_lower_db": float(lo.max()) if lo.size else -math.inf,
        "pm_deg": float(min(pms)) if pms else math.inf,
        "wpc_rad_s": float(wpcs[int(np.argmin(np.abs(gms)))]) if gms.size else math.nan,
        "wgc_rad_s": float(wgcs[int(np.argmin(pms))]) if pms else math.nan,
    }
    return out


def _damping(poles: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wn, zeta, stable) of poles; discrete through s = ln z / T; z = 0 counts as zeta = 1."""
    p = np.asarray(poles, complex)
    if T > 0:
        mag = np.abs(p)
        stable = mag < 1.0
        safe = np.where(mag > 1e-300, p, 1e-300)
        s = np.log(safe) / T
    else:
        stable = p.real < 0
        s = p
    wn = np.abs(s)
    zeta = np.where(wn > 0, -s.real / np.where(wn > 0, wn, 1.0), 1.0)
    if T > 0:
        zeta = np.where(np.abs(p) < 1e-12, 1.0, zeta)
    return wn, zeta, stable


@dataclass
class LoopCase:
    """One payload: its strain loop (discrete design model), the continuous twin, first-mode data."""
    payload_mass: float
    loop: object                 # linear.StrainLoop (discrete, the design model)
    loop_c: object               # linear.StrainLoop (continuous)
    w1: float                    # joint-controlled first mode at K_s = 0, rad/s
    w2: float                    # second mode (rad/s) or inf
    zeta1_open: float
    freq: np.ndarray = field(default=None)   # grid (rad/s) for margins
    L1: np.ndarray = field(default=None)     # response of BP*G on the grid (K_s = 1, positive fb)
    ref_response: object = None
    _poles: dict = field(default_factory=dict, repr=False, compare=False)

    def poles(self, gain: float) -> np.ndarray:
        """``loop.poles(gain)``, computed once per gain (the search asks for the same gain from
        :meth:`zeta1` and :func:`evaluate_gain`)."""
        p = self._poles.get(gain)
        if p is None:
            p = self._poles[gain] = self.loop.poles(gain)
        return p

    def zeta1(self, gain: float) -> float:
        """First-mode damping at ``gain``; at K_s = 0 the filter is out of the loop, so only the
        joint system's poles count."""
        if gain == 0:
            return first_mode_damping(self.loop.joint.poles(), self.loop.dt, self.region)
        return first_mode_damping(self.poles(gain), self.loop.dt, self.region)

    def zeta1_many(self, gains) -> np.ndarray:
        """:meth:`zeta1` at every gain of ``gains``: one stacked eigenvalue call over
        ``A0 + K A1`` (the same LAPACK routine per matrix as :meth:`zeta1`)."""
        g = np.asarray(gains, dtype=float)
        out = np.empty(g.size)
        nz = g != 0
        if np.any(~nz):
            out[~nz] = self.zeta1(0.0)
        if np.any(nz):
            L = self.loop
            P = np.linalg.eigvals(L.A0[None] + g[nz, None, None] * L.A1[None])
            out[nz] = first_mode_damping_rows(P, L.dt, self.region)
        return out

    @property
    def region(self) -> tuple[float, float]:
        rho = math.sqrt(self.w2 / self.w1) if math.isfinite(self.w2) else 3.0
        return self.w1 / rho, self.w1 * rho


def first_mode_damping(poles: np.ndarray, T: float, region: tuple[float, float]) -> float:
    """Smallest damping ratio among poles with natural frequency in ``region`` (rad/s)."""
    wn, zeta, _ = _damping(poles, T)
    sel = (wn >= region[0]) & (wn <= region[1])
    return float(zeta[sel].min()) if np.any(sel) else 1.0


def first_mode_damping_rows(poles: np.ndarray, T: float, region: tuple[float, float]) -> np.ndarray:
    """:func:`first_mode_damping` of every row of a (k, n) array of poles."""
    wn, zeta, _ = _damping(poles, T)
    sel = (wn >= region[0]) & (wn <= region[1])
    z = np.where(sel, zeta, np.inf).min(axis=1)
    return np.where(np.any(sel, axis=1), z, 1.0)


@dataclass(frozen=True)
class GainSpec:
    """Constraint set for K_s (see module docstring)."""
    damping_floor: float = 0.005
    gm_db: float = 6.0
    pm_deg: float = 45.0
    vc_fraction: float = 0.5
    velocity_limit: float = math.inf
    manoeuvre_rad: float = 0.5
    accel_limit: float = math.inf       # rad/s^2, (F - gravity torque)/J_rig from design
    settle_s: float = 1.0
    sweep_points: int = 400
    certified_bound: float = math.inf   # |K_s| < this when --certified
    well_damped: float = 0.3            # worst open-loop zeta_1 >= this: K_s = 0 (not needed)


@dataclass
class GainResult:
    gain: float
    sign: int
    worst_damping: float
    feasible_max: float
    binding: str
    sweep_best_gain: float
    sweep_best_damping: float
    evaluations: int
    per_payload: list
    sweep_gains: np.ndarray
    sweep_damping: np.ndarray
    warnings: list


def _vc_peak(case: LoopCase, gain: float, spec: GainSpec) -> float:
    """Peak |v_c| for the reference manoeuvre on the discrete linear closed loop."""
    if not math.isfinite(spec.velocity_limit) or spec.vc_fraction <= 0 or gain == 0:
        return 0.0
    from fltune.stages.design.recursion import forced_response_siso
    T = case.loop.dt
    t, theta_d = manoeuvre(spec.manoeuvre_rad, spec.velocity_limit, spec.accel_limit, T, spec.settle_s)
    if not T:           # continuous loop (T = 0): python-control's simulation
        import control as ct
        cl = case.loop.closed_loop(gain)
        i, o = cl.input_index["theta_d"], cl.output_index["v_c"]
        u = np.zeros((cl.ninputs, len(t)))
        u[i] = theta_d
        return float(np.max(np.abs(ct.forced_response(cl, T=t, U=u).outputs[o])))
    # the discrete closed loop from rest, theta_d the only non-zero input (blocked recursion, as dlsim)
    A, b, c = _vc_channel(case.loop, gain)
    vc = forced_response_siso(A, b, c, 0.0, theta_d)
    return float(np.max(np.abs(vc)))


def _vc_channel(loop, gain: float):
    """``theta_d -> v_c`` of ``loop.closed_loop(gain)`` (A, b, c; no feedthrough) without building the
    python-control system: the v_c row is ``K [D_f C_e, C_f]``, the input column the joint system's
    theta_d column padded with the filter's zero rows (the same numbers as ``closed_loop``)."""
    J = loop.joint.sys
    nj = loop._Aj.shape[0]
    b = np.zeros(loop.n)
    b[:nj] = np.asarray(J.B)[:, J.input_index["theta_d"]]
    c = (gain * np.hstack([loop._Df @ loop._Ce, loop._Cf]))[0]
    return loop.A(gain), b, c


def manoeuvre(distance: float, v_max: float, a_max: float, T: float, settle_s: float):
    """Reference move for the v_c bound: trapezoidal velocity (limit ``v_max`` = V, acceleration limit
    ``a_max``, the rigid-body torque capacity (F - gravity)/J by default) over ``distance`` rad, then
    ``settle_s`` of hold. Returns (t, theta_d) on the grid of period T."""
    A, V, a = float(distance), float(v_max), float(a_max)
    if not math.isfinite(a) or a <= 0:
        a = 1e12
    if A >= V * V / a:
        ta, tf = V / a, (A - V * V / a) / V
        vp = V
    else:
        ta, tf = math.sqrt(A / a), 0.0
        vp = a * ta
    total = 2 * ta + tf
    n = int(math.ceil((total + settle_s) / T)) + 1
    t = np.arange(n) * T
    x = np.where(t < ta, 0.5 * a * t ** 2,
                 np.where(t < ta + tf, 0.5 * a * ta ** 2 + vp * (t - ta),
                          A - 0.5 * a * np.clip(total - t, 0.0, None) ** 2))
    return t, np.where(t >= total, A, x)


def evaluate_gain(case: LoopCase, gain: float, spec: GainSpec, with_vc: bool = True) -> dict:
    """All design figures of one payload at strain gain ``gain`` (signed, (rad/s)/strain)."""
    T = case.loop.dt
    poles = case.poles(gain)
    wn, zeta, stable = _damping(poles, T)
    z1 = case.zeta1(gain)
    m = margins_from_response(-gain * case.L1, case.freq) if gain != 0 else {
        "gm_db": math.inf, "gm_upper_db": math.inf, "gm_lower_db": -math.inf, "pm_deg": math.inf,
        "wpc_rad_s": math.nan, "wgc_rad_s": math.nan}
    out = {"payload_mass_kg": case.payload_mass, "gain": gain, "damping_first_mode": z1,
           "stable": bool(np.all(stable)), "min_damping": float(zeta.min()),
           "gm_db": m["gm_db"], "pm_deg": m["pm_deg"]}
    if with_vc:
        out["vc_peak_rad_s"] = _vc_peak(case, gain, spec) if out["stable"] else math.inf
    return out


def constraint_violation(ev: dict, spec: GainSpec) -> str | None:
    if not ev["stable"]:
        return "stability"
    if ev["min_damping"] < spec.damping_floor:
        return "damping floor (spillover)"
    if ev["gm_db"] < spec.gm_db:
        return "gain margin"
    if ev["pm_deg"] < spec.pm_deg:
        return "phase margin"
    if ev.get("vc_peak_rad_s", 0.0) > spec.vc_fraction * spec.velocity_limit:
        return "v_c peak"
    return None


def _worst(cases, gain) -> float:
    return min(c.zeta1(gain) for c in cases)


def _feasible(cases, gain, spec) -> str | None:
    if abs(gain) >= spec.certified_bound:
        return "small-gain certificate"
    for c in cases:
        # the v_c simulation only when every earlier constraint holds (constraint_violation checks
        # it last, so the first violation is the same)
        ev = evaluate_gain(c, gain, spec, with_vc=False)
        v = constraint_violation(ev, spec)
        if v is None and ev["stable"]:
            ev["vc_peak_rad_s"] = _vc_peak(c, gain, spec)
            v = constraint_violation(ev, spec)
        if v:
            return v
    return None


def choose_strain_gain(cases: list[LoopCase], spec: GainSpec, gain_scale: float) -> GainResult:
    """Find the sign that adds damping, the feasible interval and the optimal K_s.

    Parameters
    ----------
    cases : one :class:`LoopCase` per payload.
    spec : constraints.
    gain_scale : a reference magnitude of K_s (e.g. 1/max|BP G|), used to start the scans.
    """
    from scipy.optimize import minimize_scalar

    warnings: list[str] = []
    # 1. sign: the one whose small positive step raises the worst-case first-mode damping
    z0 = _worst(cases, 0.0)
    d = 1e-2 * gain_scale
    slopes = {s: _worst(cases, s * d) - z0 for s in (+1, -1)}
    sign = +1 if slopes[+1] >= slopes[-1] else -1
    if z0 >= spec.well_damped:
        per = [evaluate_gain(c, 0.0, spec) for c in cases]
        return GainResult(gain=0.0, sign=sign, worst_damping=z0, feasible_max=0.0,
                          binding="none (strain feedback adds no damping)", sweep_best_gain=0.0,
                          sweep_best_damping=z0, evaluations=0, per_payload=per,
                          sweep_gains=np.zeros(1), sweep_damping=np.array([z0]),
                          warnings=[f"the joint loop already damps the first mode (worst zeta = {z0:.3g} "
                                    f">= {spec.well_damped:g}): strain feedback not needed, K_s = 0"])
    if slopes[sign] <= 0:
        raise InfeasibleError(
            "strain feedback of either sign does not add damping to the first mode (is the gauge at a "
            "curvature node?): move strain_gauge.position towards the hub")
    # 2. feasible interval [0, K_feas]: geometric scan then bisection on the first violation
    k_prev, k, binding = 0.0, d, None
    for _ in range(80):
        v = _feasible(cases, sign * k, spec)
        if v:
            binding = v
            break
        k_prev, k = k, k * 1.5
    else:
        warnings.append("no constraint binds up to a very large K_s; check the model")
        k_prev = k
    lo, hi = k_prev, k
    if binding:
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            v = _feasible(cases, sign * mid, spec)
            if v:
                hi, binding = mid, v
            else:
                lo = mid
            if hi - lo < 1e-4 * hi:
                break
    k_feas = lo
    if k_feas <= 0:
        raise InfeasibleError(f"no K_s > 0 meets the constraints (first violated: {binding}): relax "
                              f"--damping-floor/--vc-fraction or fix the joint loop")
    # 3. optimiser
    count = [0]

    def obj(k):
        count[0] += 1
        return -_worst(cases, sign * k)

    res = minimize_scalar(obj, bounds=(0.0, k_feas), method="bounded",
                          options={"xatol": 1e-5 * k_feas})
    k_opt, z_opt = float(res.x), -float(res.fun)
    # endpoints (bounded Brent never evaluates them exactly)
    z_end = _worst(cases, sign * k_feas)
    if z_end > z_opt:
        k_opt, z_opt = k_feas, z_end
    # 4. dense sweep verification
    ks = np.linspace(0.0, k_feas, spec.sweep_points)
    zs = np.min([c.zeta1_many(sign * ks) for c in cases], axis=0)
    i = int(np.argmax(zs))
    if zs[i] > z_opt * 1.01:
        warnings.append(f"bounded optimiser ({z_opt:.4g}) fell short of the dense sweep ({zs[i]:.4g}) by "
                        "more than 1 %: the objective is not unimodal; refined around the sweep optimum")
        a, b = ks[max(i - 1, 0)], ks[min(i + 1, len(ks) - 1)]
        r2 = minimize_scalar(obj, bounds=(a, b), method="bounded", options={"xatol": 1e-6 * k_feas})
        k_opt, z_opt = (float(r2.x), -float(r2.fun)) if -r2.fun > zs[i] else (float(ks[i]), float(zs[i]))
    at_boundary = k_opt >= 0.999 * k_feas
    bind = binding if at_boundary else "none (interior optimum)"
    per = [evaluate_gain(c, sign * k_opt, spec) for c in cases]
    return GainResult(gain=sign * k_opt, sign=sign, worst_damping=z_opt, feasible_max=sign * k_feas,
                      binding=bind, sweep_best_gain=sign * float(ks[i]),
                      sweep_best_damping=float(zs[i]), evaluations=count[0], per_payload=per,
                      sweep_gains=sign * ks, sweep_damping=zs, warnings=warnings)


def root_locus_roots(loop, gains: np.ndarray, sign: int) -> np.ndarray:
    """The closed-loop roots of :func:`root_locus` at every gain, as sets (rows unsorted, no roots at
    infinity): the same polynomial ``den + k num`` of ``-sign BP G`` (python-control's transfer
    function) and the same companion-matrix eigenvalues as ``numpy.roots``, in one stacked call.

    Falls back to :func:`root_locus` when the polynomial's degree or its zero roots change with k."""
    import control as ct

    tf = ct.tf(-sign * loop.loop())
    num = np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den[0][0], dtype=float)
    k = np.atleast_1d(np.asarray(gains, dtype=float))
    if num.size > den.size or den.size < 2 or den[0] == 0:
        return _root_locus_finite(loop, k, sign)
    numz = np.concatenate([np.zeros(den.size - num.size), num])
    P = den[None, :] + k[:, None] * numz[None, :]        # polyadd(den, k num), as poly1d does
    nzr = P != 0
    lead = np.argmax(nzr, axis=1)
    last = P.shape[1] - 1 - np.argmax(nzr[:, ::-1], axis=1)
    if np.any(lead != 0) or np.any(last != last[0]) or last[0] < 1:
        return _root_locus_finite(loop, k, sign)
    Pt = P[:, :last[0] + 1]
    N = Pt.shape[1]
    A = np.zeros((k.size, N - 1, N - 1))
    A[:, np.arange(1, N - 1), np.arange(0, N - 2)] = 1.0
    A[:, 0, :] = -Pt[:, 1:] / Pt[:, :1]
    r = np.linalg.eigvals(A)
    zeros = P.shape[1] - 1 - last[0]
    return np.hstack([r, np.zeros((k.size, zeros), r.dtype)]) if zeros else r


def _root_locus_finite(loop, gains, sign) -> np.ndarray:
    loci, _ = root_locus(loop, gains, sign)
    return np.where(np.isfinite(loci), loci, np.nan)


def root_locus(loop, gains: np.ndarray, sign: int):
    """Root locus over K_s = sign * gains with python-control ``root_locus_map``.

    The strain loop closes with positive feedback (v_c = K_s BP G v_c); ``root_locus_map`` closes
    ``1 + k sys`` so it is given ``sys = -sign * BP G``. Returns (loci (len(gains), n) complex, gains).
    """
    import control as ct
    sys = -sign * loop.loop()
    rl = ct.root_locus_map(sys, np.asarray(gains, float))
    return np.asarray(rl.loci), np.asarray(rl.gains)
