"""Scenario metrics: pure functions on the time series of a :class:`fltune.sim.SimResult`.

Every function takes plain numpy arrays (time ``t`` in s on the control grid, angles in rad, strain in
m/m, forces in N) and returns floats or small dicts; none of them knows about the simulator, so each is
tested on synthetic signals with known answers (tests/test_verify_metrics.py).

Definitions (docs/verify.md, "Metrics"):

- tip error: arc-length distance of the true (deflected) tip from the commanded ray,
  ``e = r * wrap(atan2(y_tip, x_tip) - theta_d)`` with ``r = hypot(x_tip, y_tip)``; this is the quantity the
  deflection compensation of eq. 15 drives to zero (tip polar angle = theta_d), and what the paper's
  motion capture measured (Fig. 4a), in m.
- residual vibration: half the peak-to-peak strain in a window after settling, ``(max - min) / 2``, after
  removing a quadratic least-squares trend (the quasi-static strain of a slowly moving joint), m/m.
- overshoot: how far the response goes past its target in the direction of the step, >= 0.
- oscillations: number of crossings of the target by the error, with hysteresis ``band`` (a Schmitt
  trigger: a crossing counts only when the error goes from beyond ``+band`` to beyond ``-band`` or back).
- recovery (after a release at ``t_release``): starts at the largest error after the release (the
  turning point; equal to the release when the arm starts back at once); overshoot past the reference in
  the direction of the recovery, maximum speed, oscillations, settling time.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "window_mask", "wrap_angle", "tip_ray_error", "half_peak_to_peak", "max_abs", "step_overshoot",
    "settling_time", "count_oscillations", "recovery_metrics", "contact_metrics", "sine_amplitude",
    "nanmax_or_nan", "residual_vibration",
]


def window_mask(t, t0: float, t1: float) -> np.ndarray:
    """Boolean mask of the samples with ``t0 <= t <= t1`` (s)."""
    t = np.asarray(t, dtype=float)
    return (t >= t0 - 1e-12) & (t <= t1 + 1e-12)


def wrap_angle(a) -> np.ndarray:
    """Wrap angles to (-pi, pi] (rad)."""
    a = np.asarray(a, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def tip_ray_error(tip_x, tip_y, theta_d) -> np.ndarray:
    """Signed arc-length distance of the tip from the commanded ray, m.

    ``e = r * wrap(atan2(y, x) - theta_d)``, ``r = hypot(x, y)``; positive when the tip is ahead of the
    ray (towards increasing theta). Zero when the tip polar angle equals ``theta_d`` (eq. 15's goal).

    Parameters
    ----------
    tip_x, tip_y : array, m, true tip position in the base frame (deflection included).
    theta_d : array, rad, commanded (uncompensated) joint angle.
    """
    x = np.asarray(tip_x, dtype=float)
    y = np.asarray(tip_y, dtype=float)
    r = np.hypot(x, y)
    return r * wrap_angle(np.arctan2(y, x) - np.asarray(theta_d, dtype=float))


def nanmax_or_nan(x) -> float:
    """Max of a possibly empty array ignoring NaN; NaN when empty or all-NaN."""
    x = np.asarray(x, dtype=float)
    if x.size == 0 or np.all(np.isnan(x)):
        return math.nan
    return float(np.nanmax(x))


def max_abs(x, mask=None) -> float:
    """max |x| over the mask (NaN when the mask is empty)."""
    x = np.asarray(x, dtype=float)
    if mask is not None:
        x = x[np.asarray(mask, dtype=bool)]
    return nanmax_or_nan(np.abs(x))


def half_peak_to_peak(x, mask=None) -> float:
    """``(max - min) / 2`` of ``x`` over the mask: the amplitude of an oscillation (NaN when empty).

    Examples
    --------
    >>> import numpy as np
    >>> round(half_peak_to_peak(3.0 + 2.0 * np.sin(np.linspace(0, 20, 2001))), 6)
    2.0
    """
    x = np.asarray(x, dtype=float)
    if mask is not None:
        x = x[np.asarray(mask, dtype=bool)]
    if x.size == 0:
        return math.nan
    return float(0.5 * (np.nanmax(x) - np.nanmin(x)))


def residual_vibration(t, x, mask=None, detrend_order: int = 2) -> float:
    """Vibration amplitude: half peak-to-peak of ``x`` after removing a polynomial trend, same unit.

    The trend (order ``detrend_order``, least squares over the window) is the quasi-static part: the
    gravity strain changing with a slowly moving joint, a decaying offset. What remains is the
    oscillation. NaN when the window is empty.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        t, x = t[m], x[m]
    if x.size == 0:
        return math.nan
    if x.size > detrend_order + 1:
        tc = t - t.mean()
        scale = max(float(np.max(np.abs(tc))), 1e-12)
        coef = np.polyfit(tc / scale, x, detrend_order)
        x = x - np.polyval(coef, tc / scale)
    return float(0.5 * (np.max(x) - np.min(x)))


def sine_amplitude(t, x, frequency_hz: float) -> float:
    """Amplitude of the ``frequency_hz`` component of ``x`` by least squares (with an offset), same unit.

    A second, independent estimate of vibration amplitude (used in tests and the report).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    w = 2.0 * np.pi * frequency_hz
    a = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(a, x, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


def step_overshoot(y, y_start: float, y_target: float) -> float:
    """Overshoot past ``y_target`` in the direction of the step from ``y_start``, same unit, >= 0.

    For a second-order step with damping ratio zeta this is
    ``|y_target - y_start| * exp(-pi zeta / sqrt(1 - zeta^2))``.
    """
    y = np.asarray(y, dtype=float)
    s = math.copysign(1.0, y_target - y_start) if y_target != y_start else 1.0
    if y.size == 0:
        return math.nan
    return float(max(0.0, np.nanmax(s * (y - y_target))))


def settling_time(t, y, target: float, band: float, t0: float | None = None) -> float:
    """Time from ``t0`` after which ``|y - target| <= band`` for good, s (inf if it never settles).

    For ``y = 1 - exp(-t/tau)`` and a band ``b`` this is ``tau * ln(1/b)``.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t0 is None:
        t0 = float(t[0])
    sel = t >= t0 - 1e-12
    t, y = t[sel], y[sel]
    if t.size == 0:
        return math.nan
    outside = np.abs(y - target) > band
    if not outside.any():
        return 0.0
    last = int(np.nonzero(outside)[0][-1])
    if last == t.size - 1:
        return math.inf
    # linear interpolation of the last exit from the band
    e0, e1 = abs(y[last] - target) - band, abs(y[last + 1] - target) - band
    frac = e0 / (e0 - e1) if e0 != e1 else 0.0
    return float(t[last] + frac * (t[last + 1] - t[last]) - t0)


def count_oscillations(err, band: float) -> int:
    """Number of target crossings of ``err`` with hysteresis ``band`` (Schmitt trigger).

    A crossing counts when ``err`` goes from above ``+band`` to below ``-band`` or back. A monotone
    (overdamped) approach gives 0; an underdamped step with zeta gives about the number of half
    periods whose amplitude exceeds ``band``.
    """
    e = np.asarray(err, dtype=float)
    state = 0
    n = 0
    for v in e:
        if v > band:
            if state == -1:
                n += 1
            state = 1
        elif v < -band:
            if state == 1:
                n += 1
            state = -1
    return n


def recovery_metrics(t, theta, theta_dot, target, t_release: float, band: float) -> dict:
    """Recovery after a release (end of contact or push) at ``t_release`` (s).

    Parameters
    ----------
    t, theta, theta_dot : arrays (s, rad, rad/s).
    target : the angle the joint recovers to, rad (scalar or array; verify uses the joint's final
        value, so that each controller is judged against its own steady state, deflection
        compensation included).
    t_release : release instant, s.
    band : hysteresis / settling band, rad.

    Returns
    -------
    dict with ``start_s`` (turning point: largest |theta - theta_d| after the release),
    ``initial_error_rad`` (signed error target - theta there), ``overshoot_rad`` (past the target in the
    direction of the recovery, >= 0), ``max_velocity_rad_s`` (max |theta_dot| from the turning point on),
    ``oscillations`` (target crossings with hysteresis ``band``), ``settling_time_s`` (from the turning
    point into ``band``).
    """
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.asarray(theta_dot, dtype=float)
    theta_d = np.broadcast_to(np.asarray(target, dtype=float), theta.shape)
    after = t >= t_release - 1e-12
    if not after.any():
        nan = math.nan
        return {"start_s": nan, "initial_error_rad": nan, "overshoot_rad": nan,
                "max_velocity_rad_s": nan, "oscillations": 0, "settling_time_s": nan}
    idx = np.nonzero(after)[0]
    err = theta_d - theta
    k0 = int(idx[np.argmax(np.abs(err[idx]))])
    e0 = float(err[k0])
    s = math.copysign(1.0, e0) if e0 != 0.0 else 1.0
    seg = slice(k0, None)
    # overshoot: error of the opposite sign to the initial one (the joint went past the reference)
    overshoot = float(max(0.0, np.max(-s * err[seg])))
    osc = count_oscillations(err[seg], band)
    # settling of theta - theta_d towards 0 (theta_d may move; use the error)
    ts = settling_time(t[seg], err[seg], 0.0, band)
    return {"start_s": float(t[k0]), "initial_error_rad": e0, "overshoot_rad": overshoot,
            "max_velocity_rad_s": float(np.max(np.abs(theta_dot[seg]))), "oscillations": int(osc),
            "settling_time_s": ts}


def contact_metrics(t, force, mask=None, *, substep_max=None, filtered_substep_max=None, impulse=None,
                    transient_s: float = 0.0) -> dict:
    """Contact force figures over the obstacle's active window ``mask``.

    From the control-instant samples ``force`` (N): ``peak_n`` (the largest sample; a sampling artefact
    for impacts shorter than the period, kept for comparison), ``mean_n`` (mean of the positive
    samples), ``duration_s`` (positive samples times the period), ``first_contact_s`` (the first
    positive sample).

    With the simulator's load-cell arrays (``SimResult.contact_force_substep_max``,
    ``contact_force_filtered_substep_max``, ``contact_impulse``) the contact is found at the sub-steps
    instead: it starts at ``t_k`` of the first period k whose sub-step maximum is > 0 and ends at
    ``t_{j+1}`` of the last such period j inside ``mask`` (``first_contact_s``, ``contact_end_s``;
    ``duration_s`` is their difference), and

    - ``raw_peak_n``: max of the raw force over every sub-step of the contact, N;
    - ``filtered_peak_n``: max of the load-cell output over every sub-step from the first contact to
      the end of the run (the filter lags the force), N;
    - ``impulse_n_s``: ``J(contact_end) - J(first_contact)``, the integral of the force over the
      contact (integrated with the plant; bandwidth-independent), N s;
    - ``quasi_static_n``: mean force over ``[first_contact + transient_s, contact_end]``, computed
      as the impulse over that window divided by its length (sub-step exact), N; NaN when the contact
      is shorter than the transient;
    - ``quasi_static_start_s``: start of that window, s.

    Parameters
    ----------
    t : control instants, s. force : total contact force at ``t``, N.
    mask : bool array, the obstacle's active window (default: the whole run).
    substep_max, filtered_substep_max : per-period maxima of the raw and filtered force over
        ``[t_k, t_k+1]``, N. impulse : ``int_0^t_k F dt``, N s.
    transient_s : length of the impact transient, s (fixed before the run,
        :func:`fltune.stages.verify.scenarios.collision_windows`).
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(force, dtype=float)
    if mask is None:
        mask = np.ones_like(f, dtype=bool)
    mask = np.asarray(mask, dtype=bool)
    fm = f[mask]
    on = fm > 0.0
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    nan = math.nan
    if substep_max is None:
        if not on.any():
            return {"peak_n": 0.0, "mean_n": 0.0, "duration_s": 0.0, "first_contact_s": nan}
        first = float(t[mask][np.argmax(on)])
        return {"peak_n": float(np.max(fm)), "mean_n": float(np.mean(fm[on])),
                "duration_s": float(on.sum() * dt), "first_contact_s": first}
    smax = np.asarray(substep_max, dtype=float)
    fmax = np.asarray(filtered_substep_max, dtype=float)
    J = np.asarray(impulse, dtype=float)
    touching = np.nonzero(mask & (smax > 0.0))[0]
    if touching.size == 0:
        return {"peak_n": 0.0, "mean_n": 0.0, "duration_s": 0.0, "first_contact_s": nan,
                "contact_end_s": nan, "raw_peak_n": 0.0, "filtered_peak_n": 0.0, "impulse_n_s": 0.0,
                "quasi_static_n": nan, "quasi_static_start_s": nan}
    k0, k1 = int(touching[0]), int(min(touching[-1] + 1, t.size - 1))
    t0, t1 = float(t[k0]), float(t[k1])
    kq = int(np.searchsorted(t, t0 + float(transient_s) - 1e-12))
    if kq < k1:
        qs, tq = float((J[k1] - J[kq]) / (t[k1] - t[kq])), float(t[kq])
    else:
        qs, tq = nan, nan
    return {"peak_n": float(np.max(fm)), "mean_n": float(np.mean(fm[on])) if on.any() else 0.0,
            "duration_s": t1 - t0, "first_contact_s": t0, "contact_end_s": t1,
            "raw_peak_n": float(np.max(smax[k0:k1])), "filtered_peak_n": float(np.max(fmax[k0:])),
            "impulse_n_s": float(J[k1] - J[k0]), "quasi_static_n": qs, "quasi_static_start_s": tq}
