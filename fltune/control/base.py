"""The controller interface shared by every fltune controller, fault bits and small helpers.

Every controller is a small state machine stepped once per control sample:

- ``reset(theta)``: initialise at the measured joint angle ``theta`` (rad), clear faults;
- ``step(theta_d, theta, strain) -> torque``: one sample, returns the joint torque command (N m) after
  the actuator clamp;
- ``signals``: dict of internal signals after the last step (see :data:`SIGNAL_NAMES`);
- ``name``, ``params`` (the effective :class:`fltune.params.ControllerParams`).

The per-step code uses plain Python floats and the ``math`` module only (no numpy): the simulator's
reference loop calls it 1000 times per simulated second.
"""

from __future__ import annotations

import math

__all__ = ["Controller", "FAULT_THETA", "FAULT_STRAIN", "FAULT_REFERENCE", "FAULT_NUMERIC",
           "FAULT_NAMES", "SIGNAL_NAMES", "clamp", "fault_names", "check_reset_angle"]

#: Fault bits of ``signals["fault"]`` (latched until reset) and ``signals["fault_now"]`` (this sample).
FAULT_THETA = 1        # measured joint angle not finite
FAULT_STRAIN = 2       # measured strain not finite (or the filtered strain overflowed)
FAULT_REFERENCE = 4    # desired angle not finite
FAULT_NUMERIC = 8      # the new state would not be finite (overflow from absurd but finite inputs)
FAULT_NAMES = {FAULT_THETA: "THETA", FAULT_STRAIN: "STRAIN", FAULT_REFERENCE: "REFERENCE",
               FAULT_NUMERIC: "NUMERIC"}

#: Keys present in every controller's ``signals`` after a step (NaN where a variant has no such
#: signal, e.g. the proxy of PD-sat).
SIGNAL_NAMES = ("proxy_angle", "proxy_velocity", "coupling_error", "integral", "v_c",
                "theta_d_compensated", "torque_star", "torque_vb", "torque_gc", "torque_unclamped",
                "saturated", "actuator_saturated", "fault", "fault_now")


def clamp(x: float, lo: float, hi: float) -> float:
    """``min(max(x, lo), hi)`` for floats (``lo <= hi``); infinite bounds are no-ops."""
    return lo if x < lo else hi if x > hi else x


def fault_names(bits: int) -> list[str]:
    """Names of the fault bits set in ``bits`` (e.g. ``['THETA', 'STRAIN']``)."""
    return [n for b, n in FAULT_NAMES.items() if bits & b]


def check_reset_angle(theta: float) -> float:
    """Reset needs a valid joint angle: return it as float or raise InputError."""
    from fltune.errors import InputError

    t = float(theta)
    if not math.isfinite(t):
        raise InputError(f"reset needs a finite joint angle, got {theta!r}", field="theta")
    return t


class Controller:
    """Base class: name, params, signals; subclasses implement ``reset``, ``step`` and ``state``."""

    name: str = "controller"

    def __init__(self, params, name: str | None = None):
        self.params = params
        if name is not None:
            self.name = name
        self.signals: dict = {}

    def reset(self, theta: float) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def step(self, theta_d: float, theta: float, strain: float) -> float:  # pragma: no cover
        raise NotImplementedError

    def set_payload(self, mass_kg: float) -> bool:
        """Tell the controller the payload it carries (kg); a controller without a payload-scheduled
        deflection map ignores it and returns False."""
        return False

    def state(self) -> tuple:  # pragma: no cover - interface
        """Every internal state variable, as a flat tuple of floats/ints (for tests and mirrors)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"
