"""Actuator terms of the plant: the motor's four-quadrant torque-speed envelope and the current-loop lag.

Pure functions of CasADi (or float) arguments, called inside the plant's ODE at every integrator
sub-step (fltune/sim/dynamics.py). Reference: /work/shared/reference/bench-models.md, "DC / EC motor
through a gearhead". Joint-side quantities throughout (torque after the gearhead, joint speed).

Envelope (supply ``U``, winding resistance ``R``, torque constant ``k_t = k_e``, gear ratio ``N``)::

    tau_hi(w) = min(tau_peak,  tau_stall (1 - w / w_0))      tau_stall = N k_t U / R
    tau_lo(w) = max(-tau_peak, -tau_stall (1 + w / w_0))     w_0 = U / (k_e N)   (no-load speed)
    tau       = clamp(tau_cmd, tau_lo(w), tau_hi(w))

With only ``joint.max_speed`` and ``joint.peak_torque`` given, ``w_0 = max_speed`` and
``tau_stall = tau_peak``: the motoring line through (0, tau_peak) and (w_0, 0), the current limit
tau_peak for braking (``tau_lo`` stays at -tau_peak for w >= 0). Above w_0 the back-EMF exceeds the
supply and even the full command brakes (``tau_hi < 0``), which bounds the joint speed.

Current loop: ``d tau_m / dt = omega_c (tau_cmd - tau_m)``, ``omega_c = 2 pi f_c``.
"""

from __future__ import annotations

import math

__all__ = ["torque_limits", "envelope_torque", "current_loop_rate", "envelope_constants"]


def _fmin(a, b):
    import casadi as ca
    return ca.fmin(a, b)


def _fmax(a, b):
    import casadi as ca
    return ca.fmax(a, b)


def torque_limits(omega, tau_peak, tau_stall, omega_0):
    """Available joint torque ``(tau_lo, tau_hi)`` at joint speed ``omega`` (N m; rad/s).

    Parameters
    ----------
    omega : joint (motor-side over N) speed, rad/s.
    tau_peak : current-limit torque, N m.
    tau_stall : voltage-limited stall torque ``N k_t U / R``, N m.
    omega_0 : no-load speed ``U / (k_e N)``, rad/s.
    """
    r = omega / omega_0
    hi = _fmax(-tau_peak, _fmin(tau_peak, tau_stall * (1.0 - r)))
    lo = _fmin(tau_peak, _fmax(-tau_peak, -tau_stall * (1.0 + r)))
    return lo, hi


def envelope_torque(tau_cmd, omega, tau_peak, tau_stall, omega_0):
    """Delivered joint torque: the command clamped to the envelope at ``omega`` (N m)."""
    lo, hi = torque_limits(omega, tau_peak, tau_stall, omega_0)
    return _fmin(hi, _fmax(lo, tau_cmd))


def current_loop_rate(tau_m, tau_cmd, omega_c):
    """``d tau_m / dt`` of the first-order current loop (N m/s); ``omega_c`` in rad/s."""
    return omega_c * (tau_cmd - tau_m)


def envelope_constants(joint) -> tuple[float, float] | None:
    """``(tau_stall, omega_0)`` of a :class:`fltune.robot.Joint`, or None (no envelope: ideal motor).

    From ``supply_voltage``, ``torque_constant`` and ``resistance`` when all three are given
    (``omega_0 = U / (k_t N)``, ``tau_stall = N k_t U / R``), else from ``max_speed`` (finite) with
    ``tau_stall = peak_torque``.
    """
    u = getattr(joint, "supply_voltage_v", None)
    kt = getattr(joint, "torque_constant_nm_a", None)
    r = getattr(joint, "resistance_ohm", None)
    n = float(joint.gear_ratio)
    if u and kt and r:
        return n * kt * u / r, u / (kt * n)
    w0 = float(joint.max_speed_rad_s)
    if math.isfinite(w0):
        tp = float(joint.peak_torque_nm)
        return (tp if math.isfinite(tp) else 1e300), w0
    return None
