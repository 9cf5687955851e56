"""FL-VB-PSMC, the discrete-time joint law with strain feedback and deflection compensation.

One class, :class:`VBPSMC`, implements the whole family (fl-vb-psmc, vb-psmc-no-deflection, vb-psmc,
psmc, pid): the variants differ only in their parameter set (``factory.variant_params``) and, for
``pid``, in where the proxy starts after a reset. The algorithm (backward Euler, massless proxy,
the set-valued ``sgn`` of eq. 5 solved exactly by Kikuuwe's clamp lemma) is, per sample ``k``
(``T`` sample period, ``F`` torque limit, ``V`` velocity bound, ``H`` time constant)::

    0a  v_c   = K_s * BP(eps(k))                                    (eq. 32; filter first)
    0b  thd   = theta_d(k) + theta_e(theta_d(k))                    (eq. 15)
    1   Psi   = thd - thp + H * ((thd - thd_prev) / T + v_c)        (eqs. 7, 17)
    2   w     = clamp(Psi / (H + T), -V, V)                         (eqs. 6, 16)
    3   e*    = thp + T * w - theta(k)
    4   tau*  = Kp*e* + Ki*(a + T*e*) + Kd*(e* - e_prev)/T           (eqs. 8-10)
    5   tau_vb = clamp(tau*, -F, F)                                 (eqs. 5, 11)
    6   e     = e* if not saturated else
                (tau_vb - Ki*a + (Kd/T)*e_prev) / (Kp + Ki*T + Kd/T)
    7   a     = a + T*e ;  thp = theta(k) + e ;  e_prev = e ;  thd_prev = thd
    8   tau   = clamp(tau_vb + c_gc*cos(theta(k)), -tau_max, tau_max)

with ``thp, a, e_prev, thd_prev`` the values of the previous sample. The expressions are evaluated
in exactly this order and grouping (the CasADi mirror and the C runtime follow it). See
docs/theory-controllers.md for the derivation, special cases and fault semantics.
"""

from __future__ import annotations

import math

from fltune.control.bandpass import BiquadCascade
from fltune.control.base import (FAULT_NUMERIC, FAULT_REFERENCE, FAULT_STRAIN, FAULT_THETA, Controller,
                                 check_reset_angle)
from fltune.control.deflection import DeflectionCompensator

__all__ = ["VBPSMC", "PROXY_START_MEASUREMENT", "PROXY_START_REFERENCE"]

PROXY_START_MEASUREMENT = "measurement"  # reset: theta_p = theta (PSMC family)
PROXY_START_REFERENCE = "reference"      # reset: proxy placed on the first reference (pid)

_isfinite = math.isfinite
_cos = math.cos
_NAN = math.nan


class VBPSMC(Controller):
    """Discrete FL-VB-PSMC (and, by its parameters, VB-PSMC, PSMC and PID).

    Parameters
    ----------
    params : fltune.params.ControllerParams
        Effective parameter set (``F``, ``V`` may be inf; ``K_s = 0`` switches the strain feedback
        off, ``deflection_mode = "off"`` the deflection compensation).
    name : str
        Variant name reported by ``.name``.
    proxy_start : {"measurement", "reference"}
        Where the proxy is after a reset. "measurement" (default): ``theta_p = theta`` at reset, the
        PSMC behaviour (overdamped return to the reference with time constant H). "reference": on the
        first step after a reset the proxy is placed on the (compensated) reference, with
        ``e_prev = thd - theta_reset``; with ``V = F = inf`` and ``K_s = 0`` this makes the law a
        textbook discrete PID on ``theta_d - theta`` for any initial error (used by ``pid``).

    Examples
    --------
    >>> from fltune.params import ControllerParams
    >>> p = ControllerParams(1000.0, kp=50.0, ki=10.0, kd=1.0, torque_limit_nm=2.0,
    ...                      velocity_limit_rad_s=1.0, time_constant_s=0.1)
    >>> c = VBPSMC(p, name="vb-psmc")
    >>> c.reset(0.0)
    >>> abs(c.step(1.0, 0.0, 0.0)) <= 2.0
    True
    """

    def __init__(self, params, name: str = "fl-vb-psmc", proxy_start: str = PROXY_START_MEASUREMENT):
        super().__init__(params, name)
        if proxy_start not in (PROXY_START_MEASUREMENT, PROXY_START_REFERENCE):
            raise ValueError(f"proxy_start must be 'measurement' or 'reference', got {proxy_start!r}")
        self.proxy_start = proxy_start
        p = params
        self._T = p.sample_period_s
        self._kp, self._ki, self._kd = p.kp, p.ki, p.kd
        self._F = p.torque_limit_nm
        self._V = p.velocity_limit_rad_s
        self._H = p.time_constant_s
        self._ks = p.strain_gain
        self._cgc = p.gravity_compensation_nm
        self._tmax = p.actuator_peak_torque_nm
        self._den = p.kp + p.ki * self._T + p.kd / self._T   # step 6 denominator
        self._tf = p.derivative_time_constant_s              # None: unfiltered derivative
        if self._tf is not None:      # filtered derivative: k_p + k_i T + k_d/(T_f + T)
            self._tfT = self._tf + self._T
            self._den = p.kp + p.ki * self._T + p.kd / self._tfT
        self._filter = BiquadCascade(p.filter_sos) if p.strain_gain != 0.0 else None
        self._comp = DeflectionCompensator(p)
        self.reset(0.0)

    # ------------------------------------------------------------------ state
    def reset(self, theta: float) -> None:
        """Initialise at the measured angle: ``theta_p = theta, e = 0, a = 0``, filter zero, faults cleared.

        The next step takes ``thd_prev = thd`` (no desired-velocity kick). Raises InputError if
        ``theta`` is not finite.
        """
        th = check_reset_angle(theta)
        self._thp = th          # theta_p(k-1)
        self._e = 0.0           # e(k-1)
        self._a = 0.0           # a(k-1)
        self._thd = th          # thd(k-1); only used after the first step
        self._theta = th        # last valid measured angle
        self._first = True
        self._fault = 0
        self._dk = 0.0          # filtered derivative term d(k-1), N m (derivative filter only)
        if self._filter is not None:
            self._filter.reset()
        tgc = self._cgc * _cos(th)
        self.signals = {
            "proxy_angle": th, "proxy_velocity": 0.0, "sliding_velocity": 0.0, "coupling_error": 0.0,
            "integral": 0.0, "v_c": 0.0, "theta_d_compensated": _NAN, "torque_star": 0.0,
            "torque_vb": 0.0, "torque_gc": tgc, "torque_unclamped": tgc, "saturated": False,
            "actuator_saturated": False, "fault": 0, "fault_now": 0,
        }

    def state(self) -> tuple:
        """``(theta_p, e, a, thd_prev, theta_last, first, fault, *filter_states)``."""
        z = self._filter.state() if self._filter is not None else ()
        return (self._thp, self._e, self._a, self._thd, self._theta, self._first, self._fault) + z

    # ------------------------------------------------------------------ payload, raw signal
    def set_payload(self, mass_kg: float) -> bool:
        """Payload the arm carries now (kg): the deflection map (eq. 15) switches to it by the
        payload schedule (docs/design.md). Without a schedule, or for a non-finite mass, nothing
        changes and False is returned; without a call the nominal map is used."""
        return self._comp.set_payload(mass_kg)

    def step_signal(self, theta_d: float, theta: float, raw: float) -> float:
        """:meth:`step` with the raw strain reading (``strain_gauge.signal`` unit): the offset is
        subtracted and the sign applied, ``eps = sign (raw - offset) / signal_per_strain``."""
        p = self.params
        return self.step(theta_d, theta,
                         p.strain_signal_sign * (float(raw) - p.strain_signal_offset)
                         / p.strain_signal_per_strain)

    # ------------------------------------------------------------------ one sample
    def step(self, theta_d: float, theta: float, strain: float) -> float:
        """One control sample; returns the joint torque command, N m (after the actuator clamp).

        Parameters
        ----------
        theta_d : float
            Desired joint angle (before deflection compensation), rad.
        theta : float
            Measured joint angle, rad.
        strain : float
            Measured strain at the gauge (m/m).
        """
        theta_d = float(theta_d)
        theta = float(theta)
        strain = float(strain)
        now = 0
        if not _isfinite(theta):
            now = FAULT_THETA
        if not _isfinite(strain):
            now |= FAULT_STRAIN
        if not _isfinite(theta_d):
            now |= FAULT_REFERENCE
        if now & FAULT_THETA:
            return self._hold(now)

        T = self._T
        # 0a. strain feedback (filter first within the sample); committed only if the step commits
        z_new = None
        v_c = 0.0
        if self._filter is not None and not (now & FAULT_STRAIN):
            bp, z_new = self._filter.peek(strain)
            v_c = self._ks * bp
            if not _isfinite(v_c):
                now |= FAULT_STRAIN
                v_c = 0.0
                z_new = None
        # 0b. deflection-compensated reference (eq. 15); a bad reference holds the last valid one
        if now & FAULT_REFERENCE:
            thd = self._thp if self._first else self._thd
        else:
            thd = self._comp(theta_d)
            if not _isfinite(thd):
                now |= FAULT_REFERENCE
                thd = self._thp if self._first else self._thd
        thp = self._thp
        e_prev = self._e
        if self._first:
            thd_prev = thd
            if self.proxy_start == PROXY_START_REFERENCE:
                thp = thd
                e_prev = thd - self._theta
        else:
            thd_prev = self._thd
        a = self._a
        H = self._H
        V = self._V
        F = self._F
        # 1-2. proxy velocity on the velocity-bounded sliding manifold
        psi = thd - thp + H * ((thd - thd_prev) / T + v_c)
        w = psi / (H + T)
        if w > V:
            w = V
        elif w < -V:
            w = -V
        # 3-4. candidate coupling error and PID coupling torque
        e_star = thp + T * w - theta
        tf = self._tf
        if tf is None:
            tau_star = self._kp * e_star + self._ki * (a + T * e_star) + self._kd * (e_star - e_prev) / T
        else:   # d_k = (T_f d_(k-1) + K_d (e_k - e_(k-1))) / (T_f + T)
            tau_star = self._kp * e_star + self._ki * (a + T * e_star) + \
                (tf * self._dk + self._kd * (e_star - e_prev)) / self._tfT
        # 5-6. torque limit F; on saturation pull the proxy back so the coupling torque is +-F
        if tau_star > F:
            tau_vb = F
            sat = True
        elif tau_star < -F:
            tau_vb = -F
            sat = True
        else:
            tau_vb = tau_star
            sat = False
        if sat:
            if tf is None:
                e = (tau_vb - self._ki * a + (self._kd / T) * e_prev) / self._den
            else:
                e = (tau_vb - self._ki * a - (tf * self._dk - self._kd * e_prev) / self._tfT) / self._den
        else:
            e = e_star
        d_new = 0.0 if tf is None else (tf * self._dk + self._kd * (e - e_prev)) / self._tfT
        # 7. state update
        a_new = a + T * e
        thp_new = theta + e
        # 8. gravity compensation on the measured angle, actuator clamp
        tau_gc = self._cgc * _cos(theta)
        tau_u = tau_vb + tau_gc
        if not _isfinite(a_new + thp_new + tau_u + psi + tau_star):
            return self._hold(now | FAULT_NUMERIC)
        tmax = self._tmax
        if tau_u > tmax:
            tau = tmax
        elif tau_u < -tmax:
            tau = -tmax
        else:
            tau = tau_u
        # commit
        if z_new is not None:
            self._filter.commit(z_new)
        self._thp = thp_new
        self._e = e
        self._a = a_new
        self._dk = d_new
        self._thd = thd
        self._theta = theta
        self._first = False
        self._fault |= now
        self.signals = {
            "proxy_angle": thp_new, "proxy_velocity": (thp_new - thp) / T, "sliding_velocity": w,
            "coupling_error": e, "integral": a_new, "v_c": v_c, "theta_d_compensated": thd,
            "torque_star": tau_star, "torque_vb": tau_vb, "torque_gc": tau_gc, "torque_unclamped": tau_u,
            "saturated": sat, "actuator_saturated": tau != tau_u, "fault": self._fault, "fault_now": now,
        }
        return tau

    def _hold(self, now: int) -> float:
        """THETA/NUMERIC fault: state frozen, output gravity compensation at the last valid angle."""
        self._fault |= now
        tau_gc = self._cgc * _cos(self._theta)
        tmax = self._tmax
        tau = tmax if tau_gc > tmax else -tmax if tau_gc < -tmax else tau_gc
        self.signals = {
            "proxy_angle": self._thp, "proxy_velocity": 0.0, "sliding_velocity": 0.0,
            "coupling_error": self._e, "integral": self._a, "v_c": 0.0,
            "theta_d_compensated": self._thd if not self._first else _NAN, "torque_star": 0.0,
            "torque_vb": 0.0, "torque_gc": tau_gc, "torque_unclamped": tau_gc, "saturated": False,
            "actuator_saturated": tau != tau_gc, "fault": self._fault, "fault_now": now,
        }
        return tau
