"""Joint-side inertia, viscous and Coulomb friction from a motor log.

Model (joint side, rigid joint; the ``D_r`` and rigid-inertia part of eq. 3 of the paper)::

    J theta'' + b theta' + Fc sgn(theta') [+ c cos(theta)] = tau

with ``J, b, Fc >= 0`` (and the gravity coefficient ``c``, free in sign, when the log was taken in
a vertical plane with the link attached: ``gravity_term=True``).

Method
------
1. Torque alignment: a drive applies the logged torque ``tau_k`` from ``t_k`` to ``t_{k+1}``
   (zero-order hold, ``torque_hold="zoh"``, the default); the torque acting around ``t_k`` is then
   ``(tau_{k-1} + tau_k)/2`` (half-sample delay removed). ``torque_hold="sample"`` takes the
   logged value as instantaneous (a sampled current sensor).
2. Filtering, stated: one zero-phase low-pass ``F`` (4th-order Butterworth, forward-backward,
   ``scipy.signal.sosfiltfilt``) with cut-off ``f_c`` is applied to *every* term: the angle, the
   torque, ``sgn(theta'_F)`` and ``cos(theta)``. Because ``F`` is linear and time invariant it
   commutes with differentiation, so the filtered equation
   ``J (F theta)'' + b (F theta)' + Fc F[sgn] + c F[cos] = F tau`` holds exactly: the filter
   removes encoder/torque noise without biasing the parameters. ``f_c`` defaults to
   ``min(0.1 fs, max(5 f_99, 2 Hz))`` with ``f_99`` the frequency below which 99 % of the torque
   excitation's power lies. Derivatives of ``F theta`` by second-order central differences
   (``numpy.gradient``; relative error ``(2 pi f T)**2 / 12``, < 1e-4 below ``0.1 fs/ (2 pi)``).
3. Sample selection, stated: the first and last ``3/f_c`` s (filter start-up) are dropped, and so
   are samples whose filtered speed is below ``v_min = max(0.05 max|theta'_F|, 10 x the speed
   noise)`` and their neighbours within ``1/(2 f_c)`` s: near zero speed the sign is ill defined
   and stiction is not modelled.
4. Constrained linear least squares in cvxpy (Clarabel), columns scaled to unit RMS. The motion
   must reverse (both signs of speed among the used samples) and the scaled regressor must be
   well conditioned (condition number <= 1e6), else InputError: the excitation does not separate
   the parameters.
5. Confidence intervals (linearised): the residuals are low-pass, hence correlated; the covariance
   is the Newey-West (HAC, Bartlett weights, lag ``2 fs/f_c``) sandwich of the unconstrained least
   squares, Student-t/normal quantile for the level. A parameter on its bound (0) has its lower
   limit clipped at 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fltune.errors import InputError

__all__ = ["MotorFit", "fit_motor", "filter_cutoff_hz"]


@dataclass(frozen=True)
class MotorFit:
    """Result of :func:`fit_motor` (SI units, joint side)."""
    inertia_kg_m2: float
    viscous_nm_s_rad: float
    coulomb_nm: float
    gravity_torque_nm: float | None
    std: dict[str, float]
    ci: dict[str, tuple[float, float]]
    confidence: float
    cutoff_hz: float
    velocity_threshold_rad_s: float
    torque_hold: str
    n_samples: int
    n_used: int
    residual_rms_nm: float
    r_squared: float
    solver: str
    t: np.ndarray = field(repr=False, compare=False, default=None)
    torque_filtered: np.ndarray = field(repr=False, compare=False, default=None)
    torque_model: np.ndarray = field(repr=False, compare=False, default=None)
    velocity: np.ndarray = field(repr=False, compare=False, default=None)
    acceleration: np.ndarray = field(repr=False, compare=False, default=None)
    used: np.ndarray = field(repr=False, compare=False, default=None)
    friction_measured: np.ndarray = field(repr=False, compare=False, default=None)
    method: str = ("zero-phase Butterworth low-pass on every term + central differences; "
                   "non-negative least squares in cvxpy; Newey-West linearised intervals")

    def to_dict(self) -> dict[str, Any]:
        d = {
            "method": self.method,
            "inertia_kg_m2": self.inertia_kg_m2,
            "viscous_friction_nm_s_rad": self.viscous_nm_s_rad,
            "coulomb_friction_nm": self.coulomb_nm,
        }
        if self.gravity_torque_nm is not None:
            d["gravity_torque_nm"] = self.gravity_torque_nm
        d.update({
            "std": dict(self.std),
            "ci": {k: list(v) for k, v in self.ci.items()},
            "confidence": self.confidence,
            "filter_cutoff_hz": self.cutoff_hz,
            "velocity_threshold_rad_s": self.velocity_threshold_rad_s,
            "torque_hold": self.torque_hold,
            "n_samples": self.n_samples,
            "n_used": self.n_used,
            "residual_rms_nm": self.residual_rms_nm,
            "r_squared": self.r_squared,
            "solver": self.solver,
        })
        return d


def filter_cutoff_hz(torque: np.ndarray, fs: float) -> float:
    """Default low-pass cut-off: ``min(0.1 fs, max(5 f_99, 2 Hz))`` (see module docstring)."""
    x = torque - np.mean(torque)
    p = np.abs(np.fft.rfft(x * np.hanning(x.size))) ** 2
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    c = np.cumsum(p)
    if c[-1] <= 0:
        return 0.1 * fs
    f99 = float(f[int(np.searchsorted(c, 0.99 * c[-1]))])
    return float(min(0.1 * fs, max(5.0 * f99, 2.0)))


def _hac_cov(A: np.ndarray, r: np.ndarray, lag: int) -> np.ndarray:
    """Newey-West covariance of OLS coefficients, Bartlett weights up to ``lag``."""
    n = A.shape[0]
    G = np.linalg.inv(A.T @ A)
    U = A * r[:, None]
    S = U.T @ U
    for l in range(1, lag + 1):
        w = 1.0 - l / (lag + 1.0)
        Gam = U[l:].T @ U[:-l]
        S += w * (Gam + Gam.T)
    dof = n / max(n - A.shape[1], 1)
    return dof * G @ S @ G


def fit_motor(t, angle, torque, *, cutoff_hz: float | None = None, torque_hold: str = "zoh",
              gravity_term: bool = False, velocity_threshold: float | None = None,
              confidence: float = 0.95, source: str = "<motor log>") -> MotorFit:
    """Fit ``J, b, Fc`` (and optionally ``c``) of the rigid joint model to a motor log.

    Parameters
    ----------
    t : array_like
        Uniform time samples, s.
    angle : array_like
        Joint angle, rad (joint side).
    torque : array_like
        Joint torque, N m (joint side).
    cutoff_hz : float, optional
        Low-pass cut-off applied to every term (default: see :func:`filter_cutoff_hz`).
    torque_hold : {"zoh", "sample"}
        How the logged torque was applied (see module docstring, step 1).
    gravity_term : bool
        Also fit ``c`` in ``c cos(theta)`` (vertical plane, link attached).
    velocity_threshold : float, optional
        Speed below which samples are dropped, rad/s (default: see module docstring).
    confidence : float
        Level of the intervals.
    source : str
        Name for messages.

    Returns
    -------
    MotorFit

    Raises
    ------
    InputError
        Not enough moving samples, or an excitation that does not separate the parameters.
    """
    import cvxpy as cp
    from scipy import signal, stats

    t = np.asarray(t, dtype=float)
    th = np.asarray(angle, dtype=float)
    tau = np.asarray(torque, dtype=float)
    dt = float(np.median(np.diff(t)))
    fs = 1.0 / dt
    if torque_hold == "zoh":
        tau_a = np.concatenate([[tau[0]], 0.5 * (tau[:-1] + tau[1:])])
    elif torque_hold == "sample":
        tau_a = tau.copy()
    else:
        raise InputError(f"must be 'zoh' or 'sample', got {torque_hold!r}", field="torque_hold")
    fc = float(cutoff_hz) if cutoff_hz else filter_cutoff_hz(tau, fs)
    if not (0.0 < fc < 0.5 * fs):
        raise InputError(f"must be between 0 and the Nyquist frequency {0.5 * fs:g} Hz, got {fc:g}",
                         field="cutoff_hz", source=source)
    sos = signal.butter(4, fc, btype="low", fs=fs, output="sos")

    def F(x):
        return signal.sosfiltfilt(sos, x)

    thf = F(th)
    vel = np.gradient(thf, dt)
    acc = np.gradient(vel, dt)
    tauf = F(tau_a)
    sgn_f = F(np.sign(vel))
    cos_f = F(np.cos(th))
    vmax = float(np.max(np.abs(vel)))
    resid_th = th - thf
    sig_th = float(np.std(resid_th))
    # angle noise = what F removes; white noise sigma -> speed noise after F: sigma * sqrt(2 fc / fs) * 2 pi fc / sqrt(3)
    noise_v = sig_th * math.sqrt(2.0 * fc / fs) * 2.0 * math.pi * fc / math.sqrt(3.0)
    vmin = float(velocity_threshold) if velocity_threshold is not None else max(0.05 * vmax,
                                                                                  10.0 * noise_v)
    n = t.size
    edge = int(math.ceil(3.0 * fs / fc))
    use = np.ones(n, dtype=bool)
    use[:edge] = False
    use[n - edge:] = False
    slow = np.abs(vel) < vmin
    half = int(math.ceil(0.5 * fs / fc))
    if slow.any():
        kernel = np.ones(2 * half + 1)
        near = np.convolve(slow.astype(float), kernel, mode="same") > 0
        use &= ~near
    n_used = int(use.sum())
    n_par = 4 if gravity_term else 3
    if n_used < max(50, 10 * n_par):
        raise InputError(f"only {n_used} usable samples (speed above {vmin:.3g} rad/s, away from the "
                         "ends): excite the joint longer or harder", field="angle", source=source)
    cols = [acc, vel, sgn_f] + ([cos_f] if gravity_term else [])
    A = np.column_stack(cols)[use]
    y = tauf[use]
    scale = np.sqrt(np.mean(A ** 2, axis=0))
    reverses = bool(np.any(vel[use] > 0) and np.any(vel[use] < 0))
    if np.any(scale <= 0) or not reverses or np.linalg.cond(A / scale) > 1e6:
        raise InputError("the excitation does not separate inertia and friction (rank deficient): "
                         "use a multisine or chirp torque that reverses the motion",
                         field="torque", source=source)
    As = A / scale
    x = cp.Variable(n_par)
    cons = [x[:3] >= 0]
    prob = cp.Problem(cp.Minimize(cp.sum_squares(As @ x - y)), cons)
    prob.solve(solver=cp.CLARABEL)
    if prob.status not in ("optimal",) or x.value is None:
        raise InputError(f"least-squares fit failed (solver status {prob.status})", source=source)
    p = np.asarray(x.value, dtype=float) / scale
    p[:3] = np.maximum(p[:3], 0.0)
    model = np.column_stack(cols) @ p
    friction = tauf - p[0] * acc - (p[3] * cos_f if gravity_term else 0.0)
    r = y - A @ p
    lag = int(math.ceil(2.0 * fs / fc))
    cov = _hac_cov(As, r, lag) / np.outer(scale, scale)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    q = float(stats.norm.ppf(0.5 + confidence / 2.0))
    names = ["inertia_kg_m2", "viscous_friction_nm_s_rad", "coulomb_friction_nm",
             "gravity_torque_nm"][:n_par]
    ci = {}
    for k, nm in enumerate(names):
        lo, hi = p[k] - q * sd[k], p[k] + q * sd[k]
        if k < 3:
            lo = max(lo, 0.0)
        ci[nm] = (float(lo), float(hi))
    tss = float(np.sum((y - y.mean()) ** 2))
    return MotorFit(
        inertia_kg_m2=float(p[0]), viscous_nm_s_rad=float(p[1]), coulomb_nm=float(p[2]),
        gravity_torque_nm=float(p[3]) if gravity_term else None,
        std={nm: float(sd[k]) for k, nm in enumerate(names)}, ci=ci, confidence=confidence,
        cutoff_hz=fc, velocity_threshold_rad_s=vmin, torque_hold=torque_hold, n_samples=n,
        n_used=n_used, residual_rms_nm=float(math.sqrt(np.mean(r ** 2))),
        r_squared=1.0 - float(r @ r) / tss if tss > 0 else 0.0, solver="CLARABEL",
        t=t, torque_filtered=tauf, torque_model=model, velocity=vel, acceleration=acc, used=use,
        friction_measured=friction)
