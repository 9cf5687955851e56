"""Strain-gauge sign and scale check from a motor log that also records the strain.

A reversed bridge (or amplifier) flips the sign of the measured strain, and with it the effect of
K_s: the strain feedback then removes damping instead of adding it. A wrong gauge factor, bridge type
or amplifier gain scales it. Neither shows in a ring-down fit (frequency and damping do not depend on
the sign or the scale). A motor log with the link attached does show them: the joint acceleration
drives the clamped modes through the participation factors (eq. 12's k_dyn term, rotating frame)

    eta_j'' + 2 zeta_j omega_j eta_j' + omega_j^2 eta_j = -p_j theta'' - g k_stat_j cos(theta)

so the model predicts the strain ``eps_pred = sum_j eps_j eta_j`` from the measured angle alone. The
measured strain regressed on it, ``eps_meas ~ s eps_pred + c0 + c1 t`` (offset: bridge tare; drift),
gives the slope ``s``: +1 for a gauge wired and scaled as the model assumes (``eps = (h/2) w''``, see
fltune/robot.py), -1 for a reversed polarity, other magnitudes for a scale error.

Both signals go through the same zero-phase low-pass below the first flexible mode (Butterworth,
order 4, cut-off ``0.5 f_1`` by default) so the comparison uses the quasi-static, well-predicted part;
the angle is filtered before it is differentiated twice (``numpy.gradient``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["StrainSignCheck", "check_strain_sign", "predicted_strain", "SLOPE_SCALE_WARN"]

#: |s - 1| above this is reported as a strain-scale warning (gauge factor, bridge, gain, position).
SLOPE_SCALE_WARN = 0.25


@dataclass(frozen=True)
class StrainSignCheck:
    """Result of :func:`check_strain_sign`.

    Attributes
    ----------
    slope : float
        ``s`` in ``eps_meas ~ s eps_pred + c0 + c1 t`` (dimensionless; +1 expected).
    slope_ci : tuple of float
        Approximate 95 % interval of ``s`` (white-residual least squares: indicative only).
    r_squared : float
        Fraction of the filtered measured strain explained by the regression.
    cutoff_hz : float
        Low-pass cut-off applied to both signals, Hz.
    predicted_rms : float
        RMS of the (filtered, detrended) predicted strain, m/m: the excitation the check saw.
    """
    slope: float
    slope_ci: tuple[float, float]
    r_squared: float
    cutoff_hz: float
    predicted_rms: float

    @property
    def reversed(self) -> bool:
        """True when the measured strain has the opposite sign of the model's (``s < 0``)."""
        return self.slope < 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"slope": self.slope, "slope_ci": list(self.slope_ci), "r_squared": self.r_squared,
                "cutoff_hz": self.cutoff_hz, "predicted_rms": self.predicted_rms,
                "reversed": self.reversed}


def _lowpass(y: np.ndarray, fs: float, cutoff_hz: float) -> np.ndarray:
    from scipy import signal

    sos = signal.butter(4, cutoff_hz, fs=fs, output="sos")
    return signal.sosfiltfilt(sos, y)


def predicted_strain(model, t, theta, theta_ddot) -> np.ndarray:
    """Strain at the gauge the linear modal model predicts from a joint motion, m/m.

    Parameters
    ----------
    model : fltune.model.Model
        Uses ``model.basis`` (clamped modes: omega, damping, participation, gravity load factor,
        strain per modal coordinate) and ``model.robot.gravity_m_s2``.
    t : array_like
        Uniform time base, s.
    theta, theta_ddot : array_like
        Joint angle (rad) and acceleration (rad/s^2) on ``t``.

    Returns
    -------
    ndarray
        ``sum_j eps_j eta_j`` with each mode started at its static equilibrium (ZOH-exact
        discretisation per mode, ``scipy.signal.cont2discrete``).
    """
    from scipy import signal

    t = np.asarray(t, dtype=float)
    th = np.asarray(theta, dtype=float)
    acc = np.asarray(theta_ddot, dtype=float)
    dt = float(np.median(np.diff(t)))
    g = float(model.robot.gravity_m_s2)
    out = np.zeros_like(t)
    for m in model.basis:
        w, z = float(m.omega_rad_s), float(m.damping_ratio)
        u = -float(m.participation) * acc - g * float(m.gravity_load_factor) * np.cos(th)
        num, den, _ = signal.cont2discrete(([1.0], [1.0, 2.0 * z * w, w * w]), dt, method="zoh")
        # start at the static equilibrium of the first input; the rest is the deviation response
        eta = u[0] / (w * w) + signal.lfilter(np.ravel(num), den, u - u[0])
        out += float(m.strain_per_modal_coordinate) * eta
    return out


def check_strain_sign(model, t, angle, strain, *, cutoff_hz: float | None = None,
                      trim_fraction: float = 0.1) -> StrainSignCheck:
    """Compare a measured strain with the strain the model predicts from the measured joint motion.

    Parameters
    ----------
    model : fltune.model.Model
        The (possibly calibrated) model of the arm the log was taken on, link attached.
    t : array_like
        Uniform time base, s.
    angle : array_like
        Joint angle, rad (encoder).
    strain : array_like
        Measured strain at the gauge, m/m, same samples.
    cutoff_hz : float, optional
        Low-pass cut-off for both signals, Hz (default ``0.5 f_1``, at most a fifth of the sample
        rate).
    trim_fraction : float
        Fraction of the record dropped at each end (filter and initial-condition transients).

    Returns
    -------
    StrainSignCheck
    """
    t = np.asarray(t, dtype=float)
    fs = 1.0 / float(np.median(np.diff(t)))
    f1 = float(model.basis[0].frequency_hz)
    fc = float(cutoff_hz) if cutoff_hz is not None else min(0.5 * f1, 0.2 * fs)
    th = _lowpass(np.asarray(angle, dtype=float), fs, fc)
    acc = np.gradient(np.gradient(th, t), t)
    pred = _lowpass(predicted_strain(model, t, th, acc), fs, fc)
    meas = _lowpass(np.asarray(strain, dtype=float), fs, fc)
    k0 = int(trim_fraction * t.size)
    sl = slice(k0, t.size - k0)
    X = np.column_stack([pred[sl], np.ones(t.size)[sl], t[sl] - t[sl].mean()])
    y = meas[sl]
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    res = y - X @ coef
    dof = max(y.size - X.shape[1], 1)
    cov = np.linalg.pinv(X.T @ X) * float(res @ res) / dof
    half = 1.96 * math.sqrt(max(cov[0, 0], 0.0))
    yc = y - y.mean()
    r2 = 1.0 - float(res @ res) / float(yc @ yc) if float(yc @ yc) > 0 else 0.0
    pc = pred[sl] - pred[sl].mean()
    s = float(coef[0])
    return StrainSignCheck(slope=s, slope_ci=(s - half, s + half), r_squared=r2, cutoff_hz=fc,
                           predicted_rms=float(np.sqrt(np.mean(pc * pc))))
