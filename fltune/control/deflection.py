"""Gravity-deflection compensation of the reference (paper eq. 15): ``theta~_d = theta_d + theta_e(theta_d)``.

Three forms, selected by ``ControllerParams.deflection_mode``:

- ``"table"``: linear interpolation in the sampled exact offset map (``deflection_table_theta_rad``,
  ``deflection_table_offset_rad``, from fltune.statics), clamped at the table ends (outside the table
  the end value is held);
- ``"first-order"``: ``theta_e = c cos(theta_d)`` with ``c = deflection_coefficient_rad``;
- ``"off"``: ``theta_e = 0`` (the reference is passed through bit for bit).
"""

from __future__ import annotations

import bisect
import math

__all__ = ["DeflectionCompensator", "table_offset"]


def table_offset(theta_d: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Linear interpolation of ``ys(xs)`` at ``theta_d``, clamped at the ends.

    Between ``xs[i] <= theta_d <= xs[i+1]``:
    ``ys[i] + (theta_d - xs[i]) * (ys[i+1] - ys[i]) / (xs[i+1] - xs[i])`` (this arithmetic order).
    """
    if theta_d <= xs[0]:
        return ys[0]
    if theta_d >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, theta_d) - 1
    x0 = xs[i]
    y0 = ys[i]
    return y0 + (theta_d - x0) * (ys[i + 1] - y0) / (xs[i + 1] - x0)


class DeflectionCompensator:
    """``theta_d -> theta_d + theta_e(theta_d)`` for one parameter set (stateless)."""

    __slots__ = ("mode", "_c", "_xs", "_ys", "_ms", "_rows", "_cs")

    def __init__(self, params):
        self.mode = params.deflection_mode
        self._c = float(params.deflection_coefficient_rad)
        self._xs = tuple(params.deflection_table_theta_rad)
        self._ys = tuple(params.deflection_table_offset_rad)
        self._ms = tuple(getattr(params, "deflection_schedule_payload_kg", ()))
        self._rows = tuple(getattr(params, "deflection_schedule_offset_rad", ()))
        self._cs = tuple(getattr(params, "deflection_schedule_coefficient_rad", ()))

    @property
    def scheduled(self) -> bool:
        """True when the parameter set carries a payload schedule."""
        return bool(self._ms)

    def set_payload(self, mass_kg: float) -> bool:
        """Switch the offset map to payload ``mass_kg`` (kg): the table row (and the first-order
        coefficient) interpolated linearly in mass between the schedule's rows, clamped at its ends
        (fltune.deflection_schedule.interpolate_row). Returns False (nothing changed) without a
        schedule or for a non-finite mass."""
        from fltune.deflection_schedule import interpolate_row

        m = float(mass_kg)
        if len(self._ms) < 2 or not math.isfinite(m):
            return False
        self._ys = tuple(interpolate_row(m, self._ms, self._rows))
        if self._cs:
            self._c = interpolate_row(m, self._ms, [(c,) for c in self._cs])[0]
        return True

    def offset(self, theta_d: float) -> float:
        """``theta_e(theta_d)``, rad."""
        if self.mode == "table":
            return table_offset(theta_d, self._xs, self._ys)
        if self.mode == "first-order":
            return self._c * math.cos(theta_d)
        return 0.0

    def __call__(self, theta_d: float) -> float:
        """Compensated reference ``theta_d + theta_e(theta_d)``, rad (eq. 15)."""
        if self.mode == "off":
            return theta_d
        return theta_d + self.offset(theta_d)
