"""Certificates: H-infinity norms (bounded-real lemma SDP), the small-gain bound on K_s (eqs. 32-35) and
the circle criterion for the joint loop with the torque saturation (Clarabel, on conic data written by
:mod:`fltune.lmi`; ``SDP_BACKEND = "cvxpy"`` selects the previous cvxpy formulations).

Numerics (numerics-notes): the LMIs are solved on a BALANCED realisation (Gramians from
``scipy.linalg.solve_continuous_lyapunov``, square-root balancing, states with Hankel singular values
below ``1e-11 sigma_max`` truncated = the non-minimal part removed) and with the output scaled by the
sweep estimate (split as a square root over B and C, which keeps it balanced) so that the optimal
gamma is about 1. A solver status other than ``optimal`` raises
:class:`fltune.errors.FltuneError`, and every SDP norm is cross-checked against a dense frequency sweep
(relative 1e-3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fltune.errors import FltuneError

__all__ = ["balanced_realization", "hinf_norm_sweep", "hinf_norm_sdp", "hinf_norm_sdp_discrete", "hinf_norm", "HinfResult",
           "small_gain_bounds", "circle_criterion", "CircleResult"]


def _abcd(sys):
    return (np.asarray(sys.A, float), np.asarray(sys.B, float), np.asarray(sys.C, float),
            np.asarray(sys.D, float))


def balanced_realization(A, B, C, D, tol: float = 1e-11, discrete: bool = False):
    """Square-root balanced realisation of a stable continuous (or, ``discrete=True``, discrete-time)
    system (scipy only).

    Returns (Ab, Bb, Cb, D, hsv) with the states of Hankel singular value < tol * max removed.
    """
    from scipy.linalg import solve_continuous_lyapunov, solve_discrete_lyapunov, eigh, svd

    ev = np.linalg.eigvals(A)
    if (np.max(np.abs(ev)) >= 1.0) if discrete else (np.max(ev.real) >= 0):
        raise FltuneError("balanced realisation needs a stable system")
    if discrete:
        Wc = solve_discrete_lyapunov(A, B @ B.T)
        Wo = solve_discrete_lyapunov(A.T, C.T @ C)
    else:
        Wc = solve_continuous_lyapunov(A, -B @ B.T)
        Wo = solve_continuous_lyapunov(A.T, -C.T @ C)

    def sqrtm_psd(W):
        W = 0.5 * (W + W.T)
        lam, U = eigh(W)
        lam = np.clip(lam, 0.0, None)
        return U * np.sqrt(lam)

    Lc, Lo = sqrtm_psd(Wc), sqrtm_psd(Wo)
    U, s, Vt = svd(Lo.T @ Lc)
    keep = s > tol * s[0]
    U, s, V = U[:, keep], s[keep], Vt[keep].T
    Sih = np.diag(1.0 / np.sqrt(s))
    Tm = Lc @ V @ Sih           # x = Tm xb
    Ti = Sih @ U.T @ Lo.T       # xb = Ti x
    return Ti @ A @ Tm, Ti @ B, C @ Tm, D, s


def hinf_norm_sweep(sys, n: int = 4000, refine: bool = True) -> tuple[float, float]:
    """Peak gain (largest singular value) over a dense log grid + local refinement (continuous SISO or
    MIMO). Returns (norm, frequency rad/s)."""
    from scipy.optimize import minimize_scalar
    A, B, C, D = _abcd(sys)
    T = _dt(sys)
    ev = np.linalg.eigvals(A)
    if T:
        evs = np.log(ev[np.abs(ev) > 1e-12].astype(complex)) / T
    else:
        evs = ev
    wn = np.abs(evs[np.abs(evs) > 0])
    lo = max(wn.min() / 100.0 if wn.size else 1e-3, 1e-6)
    hi = (wn.max() * 100.0) if wn.size else 1e3
    if T:
        hi = math.pi / T
    w = np.logspace(math.log10(lo), math.log10(hi), n)
    w = np.unique(np.concatenate([w, np.abs(evs.imag[(evs.imag > 0) & (np.abs(evs.imag) <= hi)])]))
    I = np.eye(A.shape[0])

    def zof(om):
        return np.exp(1j * om * T) if T else 1j * om

    def gain(om):
        H = C @ np.linalg.solve(zof(om) * I - A, B) + D
        return float(abs(H[0, 0])) if H.shape == (1, 1) else float(np.linalg.svd(H, compute_uv=False)[0])

    g = _grid_gain(A, B, C, D, w, T)
    if g is None:
        g = np.array([gain(om) for om in w])
    i = int(np.argmax(g))
    best, wbest = g[i], w[i]
    if refine:
        a, b = w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]
        r = minimize_scalar(lambda om: -gain(om), bounds=(a, b), method="bounded",
                            options={"xatol": 1e-10 * b})
        if -r.fun > best:
            best, wbest = -float(r.fun), float(r.x)
    best = max(best, float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0)
    return float(best), float(wbest)


def _dt(sys) -> float:
    dt = getattr(sys, "dt", 0)
    # identity tests for None/True: ``1.0 in (None, True, 0)`` is True, which took dt = 1 s for continuous
    return 0.0 if dt is None or dt is True or dt == 0 else float(dt)


def _grid_gain(A, B, C, D, w, T: float = 0.0):
    """Largest singular value on a grid through one eigendecomposition (None if ill-conditioned)."""
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e8:
        return None
    Bt = np.linalg.solve(V, B)
    Ct = C @ V
    z = np.exp(1j * w * T) if T else 1j * w
    H = np.einsum("ik,wk,kj->wij", Ct, 1.0 / (z[:, None] - lam[None, :]), Bt) + D[None]
    if H.shape[1:] == (1, 1):           # SISO: the singular value is the modulus
        return np.abs(H[:, 0, 0])
    return np.linalg.svd(H, compute_uv=False)[:, 0]


#: "clarabel": the LMIs written in Clarabel's conic form directly (:mod:`fltune.lmi`, the default);
#: "cvxpy": the previous cvxpy formulations (kept for the comparison tests and the benchmark).
SDP_BACKEND = "clarabel"


def _solve(prob) -> None:
    """Clarabel solve; cvxpy's "may be inaccurate" UserWarning is silenced because every caller
    checks ``prob.status`` itself (and the norms are cross-checked against a sweep)."""
    import warnings

    import cvxpy as cp

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
        prob.solve(solver=cp.CLARABEL)


def _solve_brl_cvxpy(M, P, t, scale: float, accept_inaccurate: bool, what: str) -> float:
    """min t s.t. sym(M) <= 0, P >= 0 with Clarabel; ``sqrt(t) * scale`` or FltuneError."""
    import cvxpy as cp

    prob = cp.Problem(cp.Minimize(t), [0.5 * (M + M.T) << 0, P >> 0])
    try:
        _solve(prob)
    except cp.error.SolverError as exc:
        raise FltuneError(f"{what}: Clarabel failed ({exc})") from None
    if prob.status != cp.OPTIMAL and not (accept_inaccurate and prob.status == cp.OPTIMAL_INACCURATE
                                          and t.value is not None):
        raise FltuneError(f"{what}: solver status {prob.status!r}, not optimal")
    return float(math.sqrt(max(t.value, 0.0))) * scale


def _lyap_operator(A, B, discrete: bool) -> np.ndarray:
    """``[[A'E + EA, EB], [B'E, 0]]`` (continuous) or ``[A B]' E [A B] - diag(E, 0)`` (discrete) for
    every basis matrix E of :func:`fltune.lmi.sym_basis`: shape (n(n+1)/2, n+m, n+m)."""
    from fltune.lmi import sym_basis

    n, m = B.shape
    E = sym_basis(n)
    out = np.zeros((E.shape[0], n + m, n + m))
    if discrete:
        AB = np.hstack([A, B])
        out[:] = np.einsum("ji,kjl,lm->kim", AB, E, AB, optimize=True)
        out[:, :n, :n] -= E
    else:
        EA = E @ A
        out[:, :n, :n] = EA + EA.transpose(0, 2, 1)
        EB = E @ B
        out[:, :n, n:] = EB
        out[:, n:, :n] = EB.transpose(0, 2, 1)
    return out


def _brl_clarabel(A, B, C, D, scale, accept_inaccurate, discrete: bool, what: str) -> float:
    """The bounded-real LMI of :func:`hinf_norm_sdp` / :func:`hinf_norm_sdp_discrete` in Clarabel's
    form (variables ``svec(P)``, t): ``-M(P, t) >= 0``, ``P >= 0``, minimise t."""
    from fltune.lmi import solve_conic, sym_basis

    n, m = B.shape
    N = n * (n + 1) // 2
    CD = np.hstack([C, D])
    F0 = -(CD.T @ CD)
    F = np.zeros((N + 1, n + m, n + m))
    F[:N] = -_lyap_operator(A, B, discrete)
    F[N, n:, n:] = np.eye(m)                 # + t I in -M
    Fp = np.zeros((N + 1, n, n))
    Fp[:N] = sym_basis(n)
    q = np.zeros(N + 1)
    q[N] = 1.0
    status, x = solve_conic(q, [(F0, F), (np.zeros((n, n)), Fp)])
    if status == "solver_error":
        raise FltuneError(f"{what}: Clarabel failed (solver status {status!r})")
    if status != "optimal" and not (accept_inaccurate and status == "optimal_inaccurate"
                                    and x is not None):
        raise FltuneError(f"{what}: solver status {status!r}, not optimal")
    return float(math.sqrt(max(x[N], 0.0))) * scale


def hinf_norm_sdp_discrete(A, B, C, D, scale: float = 1.0, accept_inaccurate: bool = False) -> float:
    """Discrete bounded-real lemma: min t s.t.
    ``[[A'PA - P + C'C, A'PB + C'D], [B'PA + D'C, B'PB + D'D - t I]] <= 0``, ``P >= 0``."""
    # G/scale with the scale split sqrt/sqrt over B and C: a balanced realisation stays balanced
    # (Gramians hsv/scale ~ 1). Scaling C alone unbalances it by 1/scale^2 and Clarabel then fails
    # on small-gain systems (a gauge near the tip: ||G|| ~ 1e-6, 'optimal_inaccurate', 17 % off).
    r = math.sqrt(scale)
    B, Cs, Ds = B / r, C / r, D / scale
    what = "discrete bounded-real-lemma SDP"
    if SDP_BACKEND != "cvxpy":
        return _brl_clarabel(A, B, Cs, Ds, scale, accept_inaccurate, True, what)
    import cvxpy as cp

    n, m = B.shape
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    M = cp.bmat([[A.T @ P @ A - P + Cs.T @ Cs, A.T @ P @ B + Cs.T @ Ds],
                 [B.T @ P @ A + Ds.T @ Cs, B.T @ P @ B + Ds.T @ Ds - t * np.eye(m)]])
    return _solve_brl_cvxpy(M, P, t, scale, accept_inaccurate, what)


def hinf_norm_sdp(A, B, C, D, scale: float = 1.0, accept_inaccurate: bool = False) -> float:
    """H-infinity norm by the bounded-real lemma: min t s.t.
    ``[[A'P + PA + C'C, PB + C'D], [B'P + D'C, D'D - t I]] <= 0``, ``P >= 0``; norm = sqrt(t).

    The realisation should be balanced; ``B`` and ``C`` are divided by ``sqrt(scale)`` and ``D``
    by ``scale`` before solving (the system divided by ``scale``, still balanced).
    ``accept_inaccurate`` also returns Clarabel's ``optimal_inaccurate`` value (the caller must
    cross-check it, as :func:`hinf_norm` does against the frequency sweep). Solved by Clarabel on
    the conic data written directly (:mod:`fltune.lmi`; ``SDP_BACKEND = "cvxpy"``: through cvxpy).
    """
    # G/scale with the scale split sqrt/sqrt over B and C: a balanced realisation stays balanced
    # (Gramians hsv/scale ~ 1). Scaling C alone unbalances it by 1/scale^2 and Clarabel then fails
    # on small-gain systems (a gauge near the tip: ||G|| ~ 1e-6, 'optimal_inaccurate', 17 % off).
    r = math.sqrt(scale)
    B, Cs, Ds = B / r, C / r, D / scale
    what = "bounded-real-lemma SDP"
    if SDP_BACKEND != "cvxpy":
        return _brl_clarabel(A, B, Cs, Ds, scale, accept_inaccurate, False, what)
    import cvxpy as cp

    n, m = B.shape
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    M = cp.bmat([[A.T @ P + P @ A + Cs.T @ Cs, P @ B + Cs.T @ Ds],
                 [B.T @ P + Ds.T @ Cs, Ds.T @ Ds - t * np.eye(m)]])
    return _solve_brl_cvxpy(M, P, t, scale, accept_inaccurate, what)


@dataclass(frozen=True)
class HinfResult:
    norm: float          # SDP value
    sweep: float         # dense-sweep value
    peak_rad_s: float
    rel_diff: float
    states: int          # states kept by the balanced realisation

    def to_dict(self) -> dict:
        return {"norm": self.norm, "sweep": self.sweep, "peak_hz": self.peak_rad_s / (2 * math.pi),
                "relative_difference": self.rel_diff, "states": self.states}


_REMEDY = ("retry with fewer modes (--modes 3); if identify warned that the strain gauge sits near a "
           "curvature node, move strain_gauge.position towards the hub")

#: Relative Hankel-singular-value cuts tried in turn when the SDP on the full balanced model fails
#: (each only while the truncation bound 2 sum(dropped HSV) stays below rtol/4 of the norm).
RETRY_HSV_TOLS = (1e-6, 1e-5, 1e-4, 1e-3)


def hinf_norm(sys, rtol: float = 1e-3) -> HinfResult:
    """H-infinity norm of a stable continuous or discrete system by the (continuous / discrete) BRL SDP
    on a balanced realisation,
    cross-checked against :func:`hinf_norm_sweep`. Raises FltuneError if they differ by > rtol.

    If the SDP fails on the full balanced model it is retried on balanced truncations at
    ``RETRY_HSV_TOLS`` with the error bound ``2 sum(dropped HSV)`` added (still an upper bound of the
    full norm), as long as that bound stays below ``rtol/4`` of the norm."""
    A, B, C, D = _abcd(sys)
    T = _dt(sys)
    sweep, wpk = hinf_norm_sweep(sys)
    Ab, Bb, Cb, Db, hsv = balanced_realization(A, B, C, D, discrete=bool(T))
    solve = hinf_norm_sdp_discrete if T else hinf_norm_sdp
    scale = sweep if sweep > 0 else 1.0
    try:
        # an 'optimal_inaccurate' SDP value is kept only if it passes the sweep cross-check below
        val = solve(Ab, Bb, Cb, Db, scale=scale, accept_inaccurate=True)
    except FltuneError as exc:
        first = str(exc)
        val = None
    if val is None:
        # retry on a balanced truncation (states below RETRY_HSV_TOL * sigma_max dropped: the nearly
        # uncontrollable/unobservable states that make the LMI ill-conditioned with many modes) and
        # add the truncation error bound 2 * sum(dropped HSV) (Glover; the same bound holds in
        # discrete time), so that the value stays an upper bound of the norm of the full system
        kept = len(hsv)
        for tol in RETRY_HSV_TOLS:
            Ar, Br, Cr, Dr, hsv_r = balanced_realization(A, B, C, D, tol=tol, discrete=bool(T))
            tail = 2.0 * float(np.sum(hsv[len(hsv_r):]))
            if len(hsv_r) == kept:
                continue
            if tail > 0.25 * rtol * scale:      # the bound would blur the sweep cross-check
                break
            kept = len(hsv_r)
            try:
                val = solve(Ar, Br, Cr, Dr, scale=scale, accept_inaccurate=True) + tail
            except FltuneError:
                continue
            hsv = hsv_r
            break
    if val is None:
        raise FltuneError(f"{first} on a {len(hsv)}-state balanced model (H-infinity norm, sweep "
                          f"{sweep:.6g}); the certificate cannot be computed: {_REMEDY}")
    rel = abs(val - sweep) / max(sweep, 1e-300)
    if rel > rtol:
        raise FltuneError(f"H-infinity norm: SDP {val:.6g} and frequency sweep {sweep:.6g} differ by "
                          f"{rel:.2e} (> {rtol:g}) on a {len(hsv)}-state balanced model; the "
                          f"certificate cannot be computed: {_REMEDY}")
    return HinfResult(val, sweep, wpk, rel, len(hsv))


def small_gain_bounds(bp_ss, G_ss, norm_bp: HinfResult | None = None) -> dict:
    """Small-gain bounds on |K_s| (eqs. 33-35): ``1/||BP G||inf`` and the looser
    ``1/(||BP||inf ||G||inf)``; both systems stable, both continuous or both discrete (same dt).

    ``norm_bp``: ``hinf_norm(bp_ss)`` when the caller already has it (one filter, many payloads)."""
    nbg = hinf_norm(bp_ss * G_ss)
    nb = hinf_norm(bp_ss) if norm_bp is None else norm_bp
    ng = hinf_norm(G_ss)
    return {"bound": 1.0 / nbg.norm, "bound_loose": 1.0 / (nb.norm * ng.norm),
            "norm_bp_g": nbg.to_dict(), "norm_bp": nb.to_dict(), "norm_g": ng.to_dict()}


@dataclass(frozen=True)
class CircleResult:
    certified: bool            # absolute stability for the full sector [0, 1] (global)
    sector_lower: float        # smallest k1 for which [k1, 1] is certified (nan if none)
    torque_bound_nm: float     # F / k1: demands up to this stay in the certified sector
    detail: str

    def to_dict(self) -> dict:
        return {"certified": self.certified, "sector_lower": self.sector_lower,
                "torque_demand_bound_nm": self.torque_bound_nm, "detail": self.detail}


def _circle_lmi(A, B, C, k: float, discrete: bool = False) -> float:
    """Margin s of the S-procedure LMI for ``x' = A x + B w`` (``x+`` when ``discrete``), ``y = C x``,
    ``w`` in sector [0, k] (``w (w - k y) <= 0``), ``P >= s I``, trace(P) + lam = 1, with

    - continuous: ``[[A'P + PA, PB + lam k C'/2], [., -lam]] + s I <= 0``;
    - discrete:   ``[[A'PA - P, A'PB + lam k C'/2], [., B'PB - lam]] + s I <= 0``.

    Feasible (certified) when the optimal s > 0; by the KYP lemma iff A is Hurwitz (Schur) and
    ``Re C (jw I - A)^-1 B < 1/k`` on the imaginary axis (``C (zI - A)^-1 B`` on the unit circle)."""
    what = "discrete circle-criterion LMI" if discrete else "circle-criterion LMI"
    if SDP_BACKEND == "cvxpy":
        return _circle_lmi_cvxpy(A, B, C, k, discrete)
    from fltune.lmi import solve_conic, sym_basis

    n = A.shape[0]
    N = n * (n + 1) // 2
    ip, il, i_s = slice(0, N), N, N + 1          # x = [svec(P), lam, s]
    # -(M + s I) >= 0
    F = np.zeros((N + 2, n + 1, n + 1))
    F[ip] = -_lyap_operator(A, B, discrete)
    off = (k / 2.0) * np.asarray(C, float).reshape(-1)
    F[il, :n, n] = F[il, n, :n] = -off
    F[il, n, n] = 1.0
    F[i_s] = -np.eye(n + 1)
    # P - s I >= 0
    Fp = np.zeros((N + 2, n, n))
    Fp[ip] = sym_basis(n)
    Fp[i_s] = -np.eye(n)
    # trace(P) + lam = 1; s <= 1, lam >= 0
    Aeq = np.zeros((1, N + 2))
    Aeq[0, ip] = np.trace(sym_basis(n), axis1=1, axis2=2)
    Aeq[0, il] = 1.0
    G = np.zeros((2, N + 2))
    G[0, i_s] = 1.0
    G[1, il] = -1.0
    q = np.zeros(N + 2)
    q[i_s] = -1.0
    status, x = solve_conic(q, [(np.zeros((n + 1, n + 1)), F), (np.zeros((n, n)), Fp)],
                            zero=(Aeq, [1.0]), nonneg=(G, [1.0, 0.0]))
    if status == "solver_error":
        raise FltuneError(f"{what}: Clarabel failed (solver status {status!r})")
    if status != "optimal":
        raise FltuneError(f"{what}: solver status {status!r}, not optimal")
    return float(x[i_s])


def _circle_lmi_cvxpy(A, B, C, k: float, discrete: bool = False) -> float:
    """Margin s of the S-procedure LMI for ``x' = A x + B w`` (``x+`` when ``discrete``), ``y = C x``,
    ``w`` in sector [0, k] (``w (w - k y) <= 0``), ``P >= s I``, trace(P) + lam = 1, with

    - continuous: ``[[A'P + PA, PB + lam k C'/2], [., -lam]] + s I <= 0``;
    - discrete:   ``[[A'PA - P, A'PB + lam k C'/2], [., B'PB - lam]] + s I <= 0``.

    Feasible (certified) when the optimal s > 0; by the KYP lemma iff A is Hurwitz (Schur) and
    ``Re C (jw I - A)^-1 B < 1/k`` on the imaginary axis (``C (zI - A)^-1 B`` on the unit circle)."""
    import cvxpy as cp

    n = A.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    lam = cp.Variable(nonneg=True)
    s = cp.Variable()
    lam11 = cp.reshape(lam, (1, 1), order="C")
    if discrete:
        off = A.T @ P @ B + (k / 2.0) * lam * C.T
        M = cp.bmat([[A.T @ P @ A - P, off], [off.T, B.T @ P @ B - lam11]])
    else:
        off = P @ B + (k / 2.0) * lam * C.T
        M = cp.bmat([[A.T @ P + P @ A, off], [off.T, -lam11]])
    Ms = 0.5 * (M + M.T)
    cons = [Ms + s * np.eye(n + 1) << 0, P - s * np.eye(n) >> 0, cp.trace(P) + lam == 1, s <= 1]
    prob = cp.Problem(cp.Maximize(s), cons)
    what = "discrete circle-criterion LMI" if discrete else "circle-criterion LMI"
    try:
        _solve(prob)
    except cp.error.SolverError as exc:
        raise FltuneError(f"{what}: Clarabel failed ({exc})") from None
    if prob.status not in (cp.OPTIMAL,):
        raise FltuneError(f"{what}: solver status {prob.status!r}, not optimal")
    return float(s.value)


def circle_criterion(loop_ss, torque_limit: float, tol: float = 1e-9) -> CircleResult:
    """Absolute stability of the joint loop with the torque saturation (circle criterion, KYP LMI).

    ``loop_ss`` is the negative-feedback loop transfer broken at the torque (``tau -> -tau_c``, see
    :func:`fltune.linear.joint_loop`). With ``u = -L tau`` the demand and ``tau = sat_F(u)``, the
    saturation lies in the sector [k1, 1] for demands ``|u| <= F/k1``. For each k1 the loop is
    transformed (``tau = k1 u + w'``, ``w'`` in [0, 1 - k1]) and the LMI is solved on a balanced
    realisation. ``certified`` is the global sector [0, 1] (needs a Hurwitz open loop; a PID on a
    free joint has integrators, so it is not); ``sector_lower`` the smallest k1 found by bisection.
    A discrete ``loop_ss`` (``dt > 0``: ZOH plant, exact discrete controller) uses the discrete
    KYP LMI and Schur stability instead.
    """
    A, B, Cl, Dl = _abcd(loop_ss)
    if abs(Dl).max() > 0:
        return CircleResult(False, math.nan, math.nan, "loop has feedthrough; not handled")
    C = -Cl                       # u = C x (demand seen by the saturation)
    dt = getattr(loop_ss, "dt", 0)
    discrete = dt not in (None, 0)  # python-control: 0 continuous, True or T > 0 discrete

    def stable(M) -> bool:
        ev = np.linalg.eigvals(M)
        return bool(np.max(np.abs(ev)) < 1.0 - 1e-12) if discrete else bool(np.max(ev.real) < -1e-9)

    lmi_cache: dict = {}

    def certified_lmi(k1: float) -> bool:
        """The LMI decides: sector [k1, 1] certified (margin > tol)."""
        if k1 not in lmi_cache:
            Ak = A + k1 * B @ C
            if not stable(Ak):
                lmi_cache[k1] = False
            else:
                Ab, Bb, Cb, _, _ = balanced_realization(Ak, B, C, np.zeros((1, 1)), discrete=discrete)
                lmi_cache[k1] = _circle_lmi(Ab, Bb, Cb, 1.0 - k1, discrete=discrete) > tol
        return lmi_cache[k1]

    stable_open = stable(A)
    if SDP_BACKEND == "cvxpy":
        outcome, _ = _sector_search(certified_lmi, stable_open)
    else:
        outcome = _sector_search_screened(certified_lmi, _circle_frequency_test(A, B, C, dt, stable),
                                          stable_open)
    kind, k1 = outcome
    if kind == "global":
        return CircleResult(True, 0.0, math.inf, "sector [0, 1] certified (global)")
    if kind == "none":
        return CircleResult(False, math.nan, math.nan, "not certified for any sector [k1, 1]")
    return CircleResult(False, k1, torque_limit / k1,
                        f"sector [{k1:.3g}, 1] certified: absolutely stable while the torque demand "
                        f"stays below {torque_limit / k1:.4g} N m; not for the full sector [0, 1]")


#: Upper end of the sector search: k1 = 1 - 1e-6 (the sector [k1, 1] nearly the identity).
_K1_TOP = 1.0 - 1e-6


def _sector_search(certified, stable_open: bool):
    """The circle criterion's search for the smallest certified k1 (bisection in log10 k1 on
    (1e-8, 1), to 0.05 decades), given the predicate ``certified(k1)``.

    Returns ``((kind, k1), (lo, hi))``: kind "global" (sector [0, 1]), "none", or "sector" with
    ``k1 = 10**hi``; ``lo``/``hi`` the final bracket in log10 k1 (``certified(10**lo)`` False unless
    ``lo == hi``)."""
    if stable_open and certified(0.0):
        return ("global", 0.0), None
    if not certified(_K1_TOP):
        return ("none", math.nan), None
    lo, hi = -8.0, math.log10(_K1_TOP)
    if certified(10 ** lo):
        hi = lo
    else:
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if certified(10 ** mid):
                hi = mid
            else:
                lo = mid
            if hi - lo < 0.05:
                break
    return ("sector", 10 ** hi), (lo, hi)


def _sector_search_screened(certified_lmi, screen, stable_open: bool):
    """:func:`_sector_search` steered by the cheap frequency-domain ``screen`` and then confirmed
    by the LMI where the outcome rests: the certified end of the final bracket (the certificate
    itself), its uncertified end, and k1 = 0 / k1 = 1 - 1e-6 when the outcome is decided there.

    The LMI's verdict is monotone in k1 (a certified sector [k1, 1] contains every [k1', 1] with
    k1' > k1), so when both ends of the final bracket agree with the LMI every decision of the
    bisection does, and the outcome is the one the LMI-only search gives. On any disagreement the
    search is redone with the LMI alone (:func:`_sector_search`)."""
    outcome, bracket = _sector_search(screen, stable_open)
    kind = outcome[0]
    if kind == "global":
        ok = certified_lmi(0.0)
    elif kind == "none":
        ok = not certified_lmi(_K1_TOP) and not (stable_open and certified_lmi(0.0))
    else:
        lo, hi = bracket
        ok = certified_lmi(10 ** hi)
        if ok and lo != hi:
            ok = not certified_lmi(10 ** lo)
        elif ok:             # certified at 1e-8: the global sector must still be refused
            ok = not (stable_open and certified_lmi(0.0))
    if ok:
        return outcome
    return _sector_search(certified_lmi, stable_open)[0]


def _circle_frequency_test(A, B, C, dt, stable, n: int = 3000):
    """Frequency-domain screen of the circle criterion: sector [k1, 1] passes when
    ``A + k1 B C`` is stable and ``Re C (jw I - A_k)^-1 B < 1/(1 - k1)`` (unit circle when discrete)
    on a dense grid. Only steers :func:`_sector_search_screened`; the LMI decides."""
    T = 0.0 if dt in (None, True, 0) else float(dt)

    def test(k1: float) -> bool:
        Ak = A + k1 * B @ C
        if not stable(Ak):
            return False
        lam = np.linalg.eigvals(Ak)
        s = np.log(lam[np.abs(lam) > 1e-12].astype(complex)) / T if T else lam
        wn = np.abs(s[np.abs(s) > 0])
        if T:
            w = np.linspace(0.0, math.pi / T, n)
        else:
            lo = max(wn.min() / 100.0 if wn.size else 1e-3, 1e-6)
            hi = wn.max() * 100.0 if wn.size else 1e3
            w = np.concatenate([[0.0], np.logspace(math.log10(lo), math.log10(hi), n)])
        w = np.unique(np.concatenate([w, np.abs(s.imag)]))
        if T:
            w = w[w <= math.pi / T]
        z = np.exp(1j * w * T) if T else 1j * w
        from fltune.freqresp import response_schur
        g = response_schur(Ak, B, C, np.zeros((1, 1)), z)
        return bool(np.max(g.real) < 1.0 / (1.0 - k1))

    return test
