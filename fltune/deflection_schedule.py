"""Payload-scheduled deflection compensation (beyond the paper): theta_e(theta_d, m) over payload mass.

Eq. 15 compensates the gravity sag for ONE payload: ``theta_e`` solves
``e + atan(w_L(0; m) cos(theta_d + e) / L) = 0`` (fltune.statics.joint_offset), and the static tip
deflection ``w_L(0; m)`` grows with the payload mass ``m``. A cell that knows what it picked up tells
the runtime ``m`` (``set_payload``); the runtime then interpolates linearly, in ``m``, between rows of
a table over ``theta_d x m``. ``w_L(0; m)`` is affine in ``m`` (Euler-Bernoulli cantilever with a tip
mass), so the offset is ``-atan(a(m) cos(...))`` with ``a`` affine in ``m``: nearly linear, and a
few payload rows suffice. The row count is chosen by the accuracy: rows are doubled until the
interpolation error at every mid-point, against the exact offset, is below ``tolerance_rad``.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

__all__ = ["exact_offset", "payload_schedule", "interpolate_row", "DEFAULT_TOLERANCE_RAD"]

#: interpolation error allowed in the scheduled offset, rad (1 urad = 0.5 um at the tip of 0.5 m)
DEFAULT_TOLERANCE_RAD = 1e-6


def _tip_deflection(robot, mass_kg: float) -> float:
    from fltune import statics as st
    return float(st.tip_deflection(st.StaticBeam.from_robot(robot.with_payload_mass(mass_kg)), 0.0))


def exact_offset(robot, theta_d, mass_kg: float) -> np.ndarray:
    """The exact eq.-15 offset theta_e(theta_d) with payload ``mass_kg`` (fltune.statics), rad."""
    from fltune import statics as st
    return st.joint_offset(theta_d, _tip_deflection(robot, mass_kg), float(robot.link.length_m))


def interpolate_row(mass_kg: float, payloads, rows):
    """Offset row at ``mass_kg``: linear in mass between the bracketing rows, clamped at the ends.

    ``rows[i] + (m - m_i) * (rows[i+1] - rows[i]) / (m_{i+1} - m_i)`` (this arithmetic order; the C
    runtime's fltune_set_payload follows it)."""
    ms = payloads
    if mass_kg <= ms[0]:
        return list(rows[0])
    if mass_kg >= ms[-1]:
        return list(rows[-1])
    i = bisect.bisect_right(ms, mass_kg) - 1
    t = (mass_kg - ms[i]) / (ms[i + 1] - ms[i])
    return [a + t * (b - a) for a, b in zip(rows[i], rows[i + 1])]


def payload_schedule(robot, theta_rad, points: int = 3, tolerance_rad: float = DEFAULT_TOLERANCE_RAD,
                     max_rows: int = 65) -> dict | None:
    """Rows of the exact offset over ``payload.mass_range`` at the commanded angles ``theta_rad``.

    Returns None without a payload range (nothing to schedule). Otherwise ``payload_kg`` (rows, kg),
    ``offset_rad`` (one row per payload, over ``theta_rad``), ``coefficient_rad`` (the first-order
    ``c(m)``), ``max_interpolation_error_rad`` (checked at every mid-point) and ``nominal_payload_kg``.
    """
    from fltune import statics as st

    rng = robot.payload.mass_range_kg
    if not rng or not rng[1] > rng[0] or float(robot.gravity_m_s2) == 0.0:
        return None
    th = np.asarray(theta_rad, float)
    L = float(robot.link.length_m)
    n = max(2, int(points))
    while True:
        ms = np.linspace(float(rng[0]), float(rng[1]), n)
        rows = [exact_offset(robot, th, m) for m in ms]
        mids = 0.5 * (ms[:-1] + ms[1:])
        err = max(float(np.max(np.abs(np.asarray(interpolate_row(m, list(ms), rows))
                                      - exact_offset(robot, th, m)))) for m in mids)
        if err <= tolerance_rad or n >= max_rows:
            break
        n = 2 * n - 1
    return {"payload_kg": [float(m) for m in ms],
            "offset_rad": [[float(v) for v in r] for r in rows],
            "coefficient_rad": [float(st.first_order_coefficient(_tip_deflection(robot, m), L))
                                for m in ms],
            "max_interpolation_error_rad": err, "tolerance_rad": float(tolerance_rad),
            "nominal_payload_kg": float(robot.payload.mass_kg)}
