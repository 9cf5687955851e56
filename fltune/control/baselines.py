"""Baseline controllers the paper compares against: torque-limited PD (PD-sat).

PSMC and PID are cases of :class:`fltune.control.vbpsmc.VBPSMC` (see ``factory``). PD-sat, per sample::

    err    = theta_d(k) - theta(k)
    tau*   = Kp*err + Kd*(err - err_prev)/T
    tau_pd = clamp(tau*, -F, F)
    tau    = clamp(tau_pd + c_gc*cos(theta(k)), -tau_max, tau_max)

The first step after a reset takes zero derivative of the reference: ``err_prev = theta_d(k) -
theta_reset``. PD-sat uses neither strain feedback nor deflection compensation (its effective
parameters have ``K_s = 0``, deflection "off"). Fault semantics are those of VB-PSMC (docs).
"""

from __future__ import annotations

import math

from fltune.control.base import FAULT_REFERENCE, FAULT_STRAIN, FAULT_THETA, Controller, check_reset_angle

__all__ = ["PDSat"]

_NAN = math.nan


class PDSat(Controller):
    """Torque-limited PD with rigid gravity compensation and actuator clamp.

    Parameters
    ----------
    params : fltune.params.ControllerParams
        Uses ``kp``, ``kd``, ``torque_limit_nm`` (F), ``gravity_compensation_nm``,
        ``actuator_peak_torque_nm``, ``sample_rate_hz``.
    name : str
        Reported name.
    """

    def __init__(self, params, name: str = "pd-sat"):
        super().__init__(params, name)
        self._T = params.sample_period_s
        self.reset(0.0)

    def reset(self, theta: float) -> None:
        """Initialise at the measured angle; the next step takes zero reference derivative."""
        th = check_reset_angle(theta)
        self._err = 0.0
        self._thd = th
        self._theta = th
        self._first = True
        self._fault = 0
        self._dk = 0.0          # filtered derivative d(k-1), N m (derivative filter only)
        tgc = self.params.gravity_compensation_nm * math.cos(th)
        self.signals = self._signals(_NAN, 0.0, 0.0, tgc, tgc, False, False, 0)

    def state(self) -> tuple:
        """``(err_prev, thd_prev, theta_last, first, fault)``."""
        return (self._err, self._thd, self._theta, self._first, self._fault)

    def _signals(self, thd, tau_star, tau_pd, tgc, tau_u, sat, asat, now):
        return {"proxy_angle": _NAN, "proxy_velocity": _NAN, "sliding_velocity": _NAN,
                "coupling_error": _NAN, "integral": _NAN, "v_c": 0.0, "theta_d_compensated": thd,
                "torque_star": tau_star, "torque_vb": tau_pd, "torque_gc": tgc, "torque_unclamped": tau_u,
                "saturated": sat, "actuator_saturated": asat, "fault": self._fault, "fault_now": now}

    def step(self, theta_d: float, theta: float, strain: float) -> float:
        """One sample; returns the torque command after the actuator clamp, N m."""
        p = self.params
        tmax = p.actuator_peak_torque_nm
        theta_d, theta, strain = float(theta_d), float(theta), float(strain)
        now = 0
        if not math.isfinite(theta):
            now = FAULT_THETA
        if not math.isfinite(strain):
            now |= FAULT_STRAIN
        if not math.isfinite(theta_d):
            now |= FAULT_REFERENCE
        if now & FAULT_THETA:
            self._fault |= now
            tgc = p.gravity_compensation_nm * math.cos(self._theta)
            tau = min(max(tgc, -tmax), tmax)
            self.signals = self._signals(_NAN if self._first else self._thd, 0.0, 0.0, tgc, tgc, False,
                                         tau != tgc, now)
            return tau
        thd = (self._theta if self._first else self._thd) if now & FAULT_REFERENCE else theta_d
        T = self._T
        err = thd - theta
        err_prev = (thd - self._theta) if self._first else self._err
        tf = p.derivative_time_constant_s
        if tf is None:
            tau_star = p.kp * err + p.kd * (err - err_prev) / T
        else:   # d_k = (T_f d_(k-1) + K_d (err_k - err_(k-1))) / (T_f + T)
            self._dk = (tf * self._dk + p.kd * (err - err_prev)) / (tf + T)
            tau_star = p.kp * err + self._dk
        F = p.torque_limit_nm
        tau_pd = F if tau_star > F else -F if tau_star < -F else tau_star
        tgc = p.gravity_compensation_nm * math.cos(theta)
        tau_u = tau_pd + tgc
        tau = tmax if tau_u > tmax else -tmax if tau_u < -tmax else tau_u
        self._err = err
        self._thd = thd
        self._theta = theta
        self._first = False
        self._fault |= now
        self.signals = self._signals(thd, tau_star, tau_pd, tgc, tau_u, tau_pd != tau_star, tau != tau_u, now)
        return tau
