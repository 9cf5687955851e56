"""Modal frequencies and damping from a strain log (ring-down with the joint held).

Method
------
Signal model on the fit window ``t >= t0`` (``tau = t - t0``)::

    y(t) = c0 + c1 tau + sum_k exp(-sigma_k tau) (a_k cos(w_dk tau) + b_k sin(w_dk tau)) + e(t)

(free decay of the modes of eq. 12 of the paper with theta held, plus the gauge's DC offset and a
linear thermal drift), ``w_k = sqrt(sigma_k**2 + w_dk**2)`` the undamped natural frequency and
``zeta_k = sigma_k / w_k``.

1. Start of the free decay (``start="auto"``): sliding standard deviation over windows of
   ``N/50`` samples; the fit starts one window after the first window whose deviation exceeds half
   the largest one (never before a tap or a release, at the price of up to two windows of data).
2. Initialisation by the matrix pencil method (Hua & Sarkar 1990) on the linearly detrended data
   (pencil parameter ``L = min(N/3, 120)``; at most 2500 samples). Model order selection by the
   singular values: those above ``2 (1 + sqrt(L/(N-L)))`` times the median of the lower half (the
   white-noise edge of a Hankel matrix, Marchenko-Pastur; and above 1e-7 of the largest, the
   round-off floor of the Gram-matrix eigenvalues used for them). Poles -> (sigma, w_d); kept when
   ``2/T < f < 0.45 fs`` and ``0 < zeta < 0.5``; amplitudes by linear least squares; a mode is
   *visible* when its energy over the window exceeds ``VISIBILITY_SNR_DB`` (10 dB) above the noise
   energy a matched filter sees (2 noise variances) and its amplitude is above 1e-4 of the
   strongest component's; the strongest ``n_modes`` (default all visible, at most ``max_modes``)
   are kept and reported in frequency order.
3. Refinement by nonlinear least squares (``scipy.optimize.least_squares``, Levenberg-Marquardt,
   analytic Jacobian) of all ``4 n + 2`` parameters. Components the refined fit does not support
   (matched-filter SNR below 10 dB, not decaying, or within 3 % in frequency of a stronger one:
   a split of one mode) are dropped one at a time, weakest first, and the fit is redone.
4. Confidence intervals (linearised): ``cov = s**2 (J^T J)^-1`` with ``s**2 = RSS / (N - p)``,
   inflated by the residual's long-run variance ratio ``1 + 2 sum_k rho_k`` (Bartlett window up to
   the first non-positive autocorrelation, never below 1) so that coloured noise or a small
   unmodelled mode does not make the intervals optimistic; propagated to ``f`` and ``zeta`` by
   the delta method; Student-t quantile for the level (default 95 %).
5. Fit quality: residual RMS, ``SNR_dB = 10 log10(mean(s_fit**2) / mean(r**2))`` (``s_fit`` the
   fitted modal part without offset and drift, over the fit window), ``R^2 = 1 - RSS/TSS`` of the
   detrended data.

Ambient (``excitation="ambient"``)
----------------------------------
For a continuous broadband excitation with the joint held (shaker, hand rubbing, fan), the
autocorrelation of the response to white-noise forcing is a sum of damped sinusoids with the same
``sigma_k, w_dk`` as the free decay (natural excitation technique, NExT). The detrended log is cut
into ``segments`` (8) equal parts; the mean unbiased autocorrelation over lags ``1 .. L/4`` (lag 0,
which carries the white measurement noise, is dropped) is fitted exactly as a ring-down (steps
2-3, also dropping components within 15 % in frequency of a mode with less than 1 % of its
energy: leakage of the estimated correlation); the intervals come from the spread of the per-segment fits (standard error of the mean,
Student t with ``segments - 1`` dof). Needs long records (lags of a few decay times
``1/(zeta w)`` per segment): about 100 s for the paper bench.

Raises :class:`fltune.errors.InputError` ("no oscillation found") when no mode is visible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fltune.errors import InputError

__all__ = ["ModeEstimate", "ModalFit", "fit_modes", "matrix_pencil", "ringdown_start",
           "autocorrelation", "VISIBILITY_SNR_DB", "MAX_MODES", "AMBIENT_SEGMENTS"]

VISIBILITY_SNR_DB = 10.0
AMBIENT_SEGMENTS = 8
ENVELOPE_JUMP = 1.5         # ring-down: a window 1.5x stronger than the previous one is a new event
MERGE_RELATIVE = 0.03       # two components closer than 3 % in frequency: keep the stronger one
SIDELOBE_RELATIVE = 0.15    # ambient: a component within 15 % of a mode ...
SIDELOBE_ENERGY = 0.01      # ... with < 1 % of its energy (10 % amplitude) is leakage, dropped
RELATIVE_ENERGY = 1e-8      # a component below 1e-4 of the strongest one's amplitude is dropped
MAX_MODES = 6


@dataclass(frozen=True)
class ModeEstimate:
    """One identified mode.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency ``w / (2 pi)``, Hz.
    damping_ratio : float
        ``zeta = sigma / w``.
    damped_frequency_hz : float
        ``w_d / (2 pi)``, Hz.
    amplitude : float
        Initial amplitude of the component ``sqrt(a**2 + b**2)`` at the fit start (m/m).
    frequency_std_hz, damping_std : float
        Standard deviations (linearised, see module docstring).
    frequency_ci_hz, damping_ci : tuple of float
        Confidence intervals at ``ModalFit.confidence``.
    snr_db : float
        Energy of this component over the window vs residual energy, dB.
    """
    frequency_hz: float
    damping_ratio: float
    damped_frequency_hz: float
    amplitude: float
    frequency_std_hz: float
    damping_std: float
    frequency_ci_hz: tuple[float, float]
    damping_ci: tuple[float, float]
    snr_db: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "frequency_hz": float(self.frequency_hz),
            "frequency_ci_hz": [float(v) for v in self.frequency_ci_hz],
            "frequency_std_hz": float(self.frequency_std_hz),
            "damping_ratio": float(self.damping_ratio),
            "damping_ci": [float(v) for v in self.damping_ci],
            "damping_std": float(self.damping_std),
            "damped_frequency_hz": float(self.damped_frequency_hz),
            "amplitude": float(self.amplitude),
            "snr_db": float(self.snr_db),
        }


@dataclass(frozen=True)
class ModalFit:
    """Result of :func:`fit_modes` (modes sorted by frequency)."""
    modes: tuple[ModeEstimate, ...]
    offset: float                 # c0 at the fit start, strain units
    drift_per_s: float            # c1, strain units per s
    t_start_s: float
    n_samples: int                # samples in the fit window
    sample_rate_hz: float
    residual_rms: float
    snr_db: float
    r_squared: float
    confidence: float
    model_order: int              # singular values kept by the pencil
    singular_values: tuple[float, ...]  # leading singular values (normalised to the first)
    variance_inflation: float     # long-run variance ratio applied to the covariance
    t: np.ndarray = field(repr=False, compare=False, default=None)
    y: np.ndarray = field(repr=False, compare=False, default=None)
    y_fit: np.ndarray = field(repr=False, compare=False, default=None)
    method: str = ("matrix pencil (order by singular values) + Levenberg-Marquardt least squares; "
                   "linearised covariance with long-run variance inflation")
    excitation: str = "ringdown"  # "ringdown" | "ambient" (then t, y are lags and autocorrelation)
    truncated_at_s: float | None = None  # a second event found here: the fit ends before it
    segments: int = 0             # ambient: segments whose spread gives the intervals

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "excitation": self.excitation,
            "modes": [m.to_dict() for m in self.modes],
            "offset": self.offset,
            "drift_per_s": self.drift_per_s,
            "t_start_s": self.t_start_s,
            "truncated_at_s": self.truncated_at_s,
            "n_samples": self.n_samples,
            "sample_rate_hz": self.sample_rate_hz,
            "residual_rms": self.residual_rms,
            "snr_db": self.snr_db,
            "r_squared": self.r_squared,
            "confidence": self.confidence,
            "model_order": self.model_order,
            "variance_inflation": self.variance_inflation,
            **({"segments": self.segments} if self.excitation == "ambient" else {}),
        }


def ringdown_start(y: np.ndarray) -> int:
    """Index where the free decay surely has started (see module docstring, step 1)."""
    n = y.size
    w = max(5, n // 50)
    m = n // w
    if m < 4:
        return 0
    seg = y[: m * w].reshape(m, w)
    s = seg.std(axis=1)
    if not s.max() > 0:
        return 0
    first = int(np.flatnonzero(s > 0.5 * s.max())[0])
    if first == 0:
        return 0
    return min((first + 1) * w, n - 1)


def ringdown_end(y: np.ndarray) -> int:
    """End (exclusive index) of the free decay, before a second event (a tap).

    A later window whose standard deviation exceeds ``ENVELOPE_JUMP`` (1.5) times the smallest
    of the earlier windows and 20 % of the largest marks a new event; the decay ends at the start
    of the window before it. Windows span at least two periods of the dominant spectral peak.
    """
    n = y.size
    x = np.arange(n)
    yd = y - np.polyval(np.polyfit(x, y, 1), x)
    spec = np.abs(np.fft.rfft(yd * np.hanning(n)))
    k = int(np.argmax(spec[1:]) + 1) if spec.size > 2 else 1
    w = max(5, n // 50, int(math.ceil(2.0 * n / k)))
    m = n // w
    if m < 3:
        return n
    sd = yd[: m * w].reshape(m, w).std(axis=1)
    top = float(sd.max())
    low = float(sd[0])
    for i in range(1, m):
        if sd[i] > ENVELOPE_JUMP * low and sd[i] > 0.2 * top:
            return max((i - 1) * w, w)   # the event may lie in the previous window
        low = min(low, float(sd[i]))
    return n


def matrix_pencil(y: np.ndarray, dt: float, max_order: int, pencil: int | None = None):
    """Poles of a sum of damped exponentials by the matrix pencil method.

    Parameters
    ----------
    y : ndarray
        Uniformly sampled, detrended signal.
    dt : float
        Sample time, s.
    max_order : int
        Upper bound of the model order (number of complex exponentials).
    pencil : int, optional
        Pencil parameter L (default ``min(N/3, 120)``).

    Returns
    -------
    s : ndarray of complex
        Continuous-time poles ``ln(z)/dt``, 1/s.
    order : int
        Selected order (singular values above the noise edge).
    sv : ndarray
        Singular values normalised to the largest.
    """
    n = y.size
    L = pencil or max(2, min(n // 3, 120))
    rows = n - L
    from numpy.lib.stride_tricks import sliding_window_view
    Y = sliding_window_view(y, L + 1)[:rows]           # rows x (L+1) Hankel
    # right singular vectors and singular values from the (L+1)^2 Gram matrix: one GEMM and a
    # small symmetric eigenproblem (much cheaper than an SVD of the tall Hankel matrix; the
    # squared conditioning limits the resolved singular values to ~1e-7 of the largest)
    lam, vec = np.linalg.eigh(Y.T @ Y)
    order_idx = np.argsort(lam)[::-1]
    sv = np.sqrt(np.maximum(lam[order_idx], 0.0))
    vh = vec[:, order_idx].T
    if sv[0] <= 0:
        return np.array([], dtype=complex), 0, sv
    tail = sv[sv.size // 2:]
    edge = max(2.0 * (1.0 + math.sqrt((L + 1) / rows)) * float(np.median(tail)),
               1e-7 * float(sv[0]))           # round-off floor for noise-free data
    order = int(np.sum(sv > edge))
    order = min(order, max_order, sv.size - 2)
    if order == 0:
        return np.array([], dtype=complex), 0, sv / sv[0]
    V = vh[:order].T                                    # (L+1) x order
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(z.astype(complex)) / dt
    return s, order, sv / sv[0]


def _design(tau, params, n):
    """Model value and Jacobian. params = [c0, c1, (sigma, wd, a, b) * n]."""
    c0, c1 = params[0], params[1]
    y = c0 + c1 * tau
    J = np.empty((tau.size, params.size))
    J[:, 0] = 1.0
    J[:, 1] = tau
    for k in range(n):
        sg, wd, a, b = params[2 + 4 * k: 6 + 4 * k]
        e = np.exp(-sg * tau)
        c = np.cos(wd * tau)
        s = np.sin(wd * tau)
        comp = e * (a * c + b * s)
        y = y + comp
        J[:, 2 + 4 * k] = -tau * comp
        J[:, 3 + 4 * k] = e * tau * (-a * s + b * c)
        J[:, 4 + 4 * k] = e * c
        J[:, 5 + 4 * k] = e * s
    return y, J


def _linear_amplitudes(tau, y, poles):
    """Least-squares c0, c1, a_k, b_k for fixed (sigma_k, w_dk)."""
    cols = [np.ones_like(tau), tau]
    for sg, wd in poles:
        e = np.exp(-sg * tau)
        cols += [e * np.cos(wd * tau), e * np.sin(wd * tau)]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return coef


def _long_run_variance_ratio(r: np.ndarray, max_lag: int) -> float:
    """1 + 2 sum_k (1 - k/(K+1)) rho_k up to the first non-positive rho_k (>= 1)."""
    r = r - r.mean()
    n = r.size
    f = np.fft.rfft(r, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[: max_lag + 1]
    if ac[0] <= 0:
        return 1.0
    rho = ac / ac[0]
    K = 0
    for k in range(1, max_lag + 1):
        if rho[k] <= 0:
            break
        K = k
    if K == 0:
        return 1.0
    k = np.arange(1, K + 1)
    return max(1.0, 1.0 + 2.0 * float(np.sum((1.0 - k / (K + 1)) * rho[1:K + 1])))


def fit_modes(t, y, *, n_modes: int | None = None, max_modes: int = MAX_MODES,
              confidence: float = 0.95, start="auto", source: str = "<strain log>",
              excitation: str = "ringdown", segments: int = AMBIENT_SEGMENTS) -> ModalFit:
    """Identify frequency and damping of the visible modes of a ring-down.

    Parameters
    ----------
    t : array_like
        Uniform time samples, s.
    y : array_like
        Strain, m/m (any unit works; amplitudes come back in it).
    n_modes : int, optional
        Number of modes to fit (the strongest visible ones, reported in frequency order);
        default: every visible mode (up to ``max_modes``).
    max_modes : int
        Upper bound for the automatic selection.
    confidence : float
        Level of the confidence intervals (0 < level < 1).
    start : "auto" or float
        Time (s) from which the signal is a free decay; ``"auto"`` detects the tap/release.
    source : str
        Name for messages.
    excitation : {"ringdown", "ambient"}
        ``"ringdown"``: free decay after a tap/release (default). ``"ambient"``: continuous
        broadband excitation with the joint held (see the module docstring, "Ambient").
    segments : int
        Ambient only: number of segments whose spread gives the intervals (default 8).

    Returns
    -------
    ModalFit

    Raises
    ------
    InputError
        No oscillation found (no visible mode, or fewer than 2 cycles of any mode in the log).
    """
    import dataclasses

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if excitation not in ("ringdown", "ambient"):
        raise InputError(f"must be 'ringdown' or 'ambient', got {excitation!r}", field="excitation")
    if t.size != y.size or t.size < 2 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise InputError("time and strain must be finite arrays of the same length",
                         field="strain", source=source)
    # work on a signal scaled to unit peak (no overflow/underflow whatever the unit)
    scale = float(np.max(np.abs(y - np.median(y))))
    if not (math.isfinite(scale) and scale > 0.0):
        raise InputError("constant signal: no oscillation found", field="strain", source=source)
    with np.errstate(over="raise", invalid="ignore", divide="ignore"):
        yn = y / scale
    if excitation == "ambient":
        fit = _fit_ambient(t, yn, n_modes=n_modes, max_modes=max_modes, confidence=confidence,
                           source=source, segments=segments)
        k = scale * scale      # autocorrelation scales with the square
    else:
        fit = _fit_decay(t, yn, n_modes=n_modes, max_modes=max_modes, confidence=confidence,
                         start=start, source=source)
        k = scale
    modes = tuple(dataclasses.replace(m, amplitude=m.amplitude * k) for m in fit.modes)
    return dataclasses.replace(fit, modes=modes, offset=fit.offset * k,
                               drift_per_s=fit.drift_per_s * k, residual_rms=fit.residual_rms * k,
                               y=fit.y * k, y_fit=fit.y_fit * k)


def _fit_decay(t, y, *, n_modes, max_modes, confidence, start, source,
               sidelobes: bool = False, initial=None) -> ModalFit:
    from scipy import stats
    from scipy.optimize import least_squares

    dt = float(np.median(np.diff(t)))
    fs = 1.0 / dt
    i1 = y.size
    if start == "auto":
        i0 = ringdown_start(y)
        i1 = i0 + ringdown_end(y[i0:])
    else:
        i0 = int(np.searchsorted(t, float(start)))
    tt, yy = t[i0:i1], y[i0:i1]
    n = yy.size
    if n < 50:
        raise InputError(f"no oscillation found: only {n} samples after the start of the decay",
                         field="strain", source=source)
    tau = tt - tt[0]
    T = tau[-1]
    # ---- initialisation: matrix pencil on the detrended data --------------------------------
    p = np.polyfit(tau, yy, 1)
    yd = yy - np.polyval(p, tau)
    if initial is not None:           # start from given poles (ambient segments): no pencil
        kept = sorted((abs(wd), sg, 0.0, 0.0) for sg, wd in initial)
        order, sv = 0, np.array([1.0])
    else:
        nmp = min(n, 2500)
        s_poles, order, sv = matrix_pencil(yd[:nmp], dt, max_order=2 * max_modes + 4)
        cand = []
        for s in s_poles:
            if not np.isfinite(s) or s.imag <= 0:
                continue
            wd = s.imag
            sg = -s.real
            w = math.hypot(sg, wd)
            f = w / (2 * math.pi)
            z = sg / w
            if f < 2.0 / T or f > 0.45 * fs or not (0.0 < z < 0.5):
                continue
            cand.append((sg, wd))
        if not cand:
            raise InputError("no oscillation found: no damped mode above the noise (check the gauge, "
                             "the amplifier gain and that the log contains the ring-down)",
                             field="strain", source=source)
        coef = _linear_amplitudes(tau, yy, cand)
        # visibility: component energy vs noise energy in the record
        resid0 = yy - _design(tau, _pack(coef, cand), len(cand))[0]
        noise_var = float(np.mean(resid0 ** 2))
        kept = []
        for k, (sg, wd) in enumerate(cand):
            a, b = coef[2 + 2 * k], coef[3 + 2 * k]
            e = np.exp(-sg * tau)
            comp = e * (a * np.cos(wd * tau) + b * np.sin(wd * tau))
            energy = float(np.sum(comp ** 2))
            # noise energy seen by a matched filter of this component ~ noise variance * 2 (2 dof)
            snr = 10 * math.log10(energy / max(noise_var * 2.0, 1e-300))
            kept.append((energy, snr, wd, sg, a, b))
        e_max = max(k[0] for k in kept)
        kept = [k for k in kept if k[1] >= VISIBILITY_SNR_DB and k[0] >= RELATIVE_ENERGY * e_max]
        if not kept:
            raise InputError("no oscillation found: no mode rises 10 dB above the noise",
                             field="strain", source=source)
        kept.sort(reverse=True)                  # strongest first
        kept = kept[: int(n_modes) if n_modes is not None else max_modes]
        kept = sorted((wd, sg, a, b) for _, _, wd, sg, a, b in kept)
    modes0 = [(sg, wd) for wd, sg, _, _ in kept]
    # refine; then prune components that the refined fit no longer supports (matched-filter SNR
    # below the visibility threshold, or a near-duplicate of a stronger one within MERGE_RELATIVE
    # in frequency: a split of one mode) and refit without them
    while True:
        nm = len(modes0)
        coef = _linear_amplitudes(tau, yy, modes0)
        x0 = _pack(coef, modes0)

        def fun(x, nm=nm):
            return _design(tau, x, nm)[0] - yy

        def jac(x, nm=nm):
            return _design(tau, x, nm)[1]

        sol = least_squares(fun, x0, jac=jac, method="lm", x_scale="jac",
                            max_nfev=200 * (x0.size + 1))
        if nm == 1:
            break
        var = float(np.mean(sol.fun ** 2))
        info = []
        for k in range(nm):
            sg, wd, a, b = sol.x[2 + 4 * k: 6 + 4 * k]
            comp = np.exp(-sg * tau) * (a * np.cos(wd * tau) + b * np.sin(wd * tau))
            en = float(np.sum(comp ** 2))
            info.append((en, 10 * math.log10(max(en, 1e-300) / max(2.0 * var, 1e-300)),
                         abs(wd), sg))
        drop = None
        for k, (en, snr, wd, sg) in enumerate(info):
            weak = snr < VISIBILITY_SNR_DB or sg <= 0
            dup = any(j != k and info[j][0] > en and abs(info[j][2] / wd - 1) < MERGE_RELATIVE
                      for j in range(nm))
            if sidelobes:   # ambient: leakage of a strong mode into weak neighbours
                dup = dup or any(j != k and en < SIDELOBE_ENERGY * info[j][0]
                                 and abs(info[j][2] / wd - 1) < SIDELOBE_RELATIVE
                                 for j in range(nm))
            if (weak or dup) and (drop is None or en < info[drop][0]):
                drop = k
        if drop is None:
            break
        modes0 = [(i[3], i[2]) for k, i in enumerate(info) if k != drop]
    x = sol.x
    r = sol.fun
    dof = max(n - x.size, 1)
    s2 = float(r @ r) / dof
    Jm = sol.jac
    # pseudo-inverse of J^T J through the SVD of J (well conditioned with x_scale)
    U, S, Vt = np.linalg.svd(Jm, full_matrices=False)
    Sinv2 = np.where(S > S[0] * 1e-12, 1.0 / S ** 2, 0.0)
    cov = (Vt.T * Sinv2) @ Vt * s2
    infl = _long_run_variance_ratio(r, max_lag=min(n // 4, int(5 * fs / max(
        x[3 + 4 * k] / (2 * math.pi) for k in range(nm)))))
    cov *= infl
    q = float(stats.t.ppf(0.5 + confidence / 2.0, dof))
    y_fit = yy + r
    modal = y_fit - (x[0] + x[1] * tau)
    res_pow = float(np.mean(r ** 2))
    out = []
    for k in range(nm):
        sg, wd, a, b = x[2 + 4 * k: 6 + 4 * k]
        wd = abs(wd)
        w = math.hypot(sg, wd)
        z = sg / w
        if not (z > 0.0):
            continue  # growing or undamped fit: not a physical free decay
        g_w = np.zeros(x.size)
        g_z = np.zeros(x.size)
        g_w[2 + 4 * k] = sg / w
        g_w[3 + 4 * k] = wd / w
        g_z[2 + 4 * k] = wd * wd / w ** 3
        g_z[3 + 4 * k] = -sg * wd / w ** 3
        sw = math.sqrt(max(float(g_w @ cov @ g_w), 0.0))
        sz = math.sqrt(max(float(g_z @ cov @ g_z), 0.0))
        f = w / (2 * math.pi)
        sf = sw / (2 * math.pi)
        e = np.exp(-sg * tau)
        comp = e * (a * np.cos(wd * tau) + b * np.sin(wd * tau))
        snr_k = 10 * math.log10(max(float(np.mean(comp ** 2)), 1e-300) / max(res_pow, 1e-300))
        out.append(ModeEstimate(
            frequency_hz=float(f), damping_ratio=float(z), damped_frequency_hz=float(wd / (2 * math.pi)),
            amplitude=float(math.hypot(a, b)), frequency_std_hz=sf, damping_std=sz,
            frequency_ci_hz=(f - q * sf, f + q * sf), damping_ci=(z - q * sz, z + q * sz),
            snr_db=snr_k))
    if not out:
        raise InputError("the oscillation does not decay like a free ring-down (sustained or "
                         "growing: the joint moving, a continuous excitation (use the ambient "
                         "option) or repeated taps)", field="strain", source=source)
    out.sort(key=lambda m: m.frequency_hz)
    tss = float(np.sum(yd ** 2))
    return ModalFit(
        modes=tuple(out), offset=float(x[0]), drift_per_s=float(x[1]), t_start_s=float(tt[0]),
        n_samples=n, sample_rate_hz=fs, residual_rms=math.sqrt(res_pow),
        snr_db=10 * math.log10(max(float(np.mean(modal ** 2)), 1e-300) / max(res_pow, 1e-300)),
        r_squared=1.0 - float(r @ r) / tss if tss > 0 else 0.0, confidence=confidence,
        model_order=order, singular_values=tuple(float(v) for v in sv[: min(sv.size, 16)]),
        variance_inflation=infl, t=tt, y=yy, y_fit=y_fit,
        truncated_at_s=float(t[i1]) if i1 < t.size else None)


def _pack(coef, poles):
    x = [coef[0], coef[1]]
    for k, (sg, wd) in enumerate(poles):
        x += [sg, wd, coef[2 + 2 * k], coef[3 + 2 * k]]
    return np.asarray(x, dtype=float)


def autocorrelation(y: np.ndarray, max_lag: int) -> np.ndarray:
    """Unbiased autocorrelation ``R[k] = sum_i y_i y_(i+k) / (N - k)``, ``k = 0..max_lag`` (FFT)."""
    n = y.size
    f = np.fft.rfft(y, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[: max_lag + 1]
    return ac / (n - np.arange(max_lag + 1))


def _fit_ambient(t, y, *, n_modes, max_modes, confidence, source, segments) -> ModalFit:
    """NExT: the autocorrelation of a broadband-driven response decays like a free response."""
    from scipy import stats

    dt = float(np.median(np.diff(t)))
    n = y.size
    x = np.arange(n) * dt
    yd = y - np.polyval(np.polyfit(x, y, 1), x)
    seg_len = n // max(int(segments), 2)
    lag = seg_len // 4
    if lag < 50:
        raise InputError(f"too short for an ambient fit: {n} samples give {segments} segments of "
                         f"{seg_len} (need lags of at least 50 samples)", field="strain",
                         source=source)
    lags = np.arange(1, lag + 1) * dt        # lag 0 (carries the white measurement noise) dropped
    segs = [yd[i * seg_len:(i + 1) * seg_len] for i in range(int(segments))]
    r_mean = np.mean([autocorrelation(sgm - sgm.mean(), lag)[1:] for sgm in segs], axis=0)
    full = _fit_decay(lags, r_mean, n_modes=n_modes, max_modes=max_modes, confidence=confidence,
                      start=0.0, source=source, sidelobes=True)
    per = []
    init = [(2 * math.pi * m.frequency_hz * m.damping_ratio, 2 * math.pi * m.damped_frequency_hz)
            for m in full.modes]
    for sgm in segs:
        r = autocorrelation(sgm - sgm.mean(), lag)[1:]
        try:
            per.append(_fit_decay(lags, r, n_modes=None, max_modes=max_modes,
                                  confidence=confidence, start=0.0, source=source,
                                  sidelobes=True, initial=init))
        except InputError:
            continue
    q = float(stats.t.ppf(0.5 + confidence / 2.0, max(len(per) - 1, 1)))
    modes = []
    for m in full.modes:
        fs_, zs_ = [], []
        for pf in per:
            near = min(pf.modes, key=lambda e: abs(e.frequency_hz - m.frequency_hz))
            if abs(near.frequency_hz / m.frequency_hz - 1) < 0.05:
                fs_.append(near.frequency_hz)
                zs_.append(near.damping_ratio)
        if len(fs_) >= 3:
            sf = float(np.std(fs_, ddof=1) / math.sqrt(len(fs_)))
            sz = float(np.std(zs_, ddof=1) / math.sqrt(len(zs_)))
        else:
            sf, sz = float("inf"), float("inf")
        modes.append(ModeEstimate(
            frequency_hz=m.frequency_hz, damping_ratio=m.damping_ratio,
            damped_frequency_hz=m.damped_frequency_hz, amplitude=m.amplitude,
            frequency_std_hz=sf, damping_std=sz,
            frequency_ci_hz=(m.frequency_hz - q * sf, m.frequency_hz + q * sf),
            damping_ci=(m.damping_ratio - q * sz, m.damping_ratio + q * sz), snr_db=m.snr_db))
    import dataclasses
    return dataclasses.replace(
        full, modes=tuple(modes), excitation="ambient", segments=len(per),
        t_start_s=float(t[0]),
        method=("NExT: mean unbiased autocorrelation of %d segments (lags 1..%d), fitted as a free "
                "decay (matrix pencil + Levenberg-Marquardt); intervals from the spread of the "
                "per-segment fits (Student t)" % (len(segs), lag)))
