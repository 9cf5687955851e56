"""Quality gates of the fits from logs: a fit that fails one does not replace the model's values.

A gate is a named test of a fit figure against a limit fixed here, before any run: the coefficient
of determination R^2, the relative width of a confidence interval, the physical range of the fitted
value against the robot file's own. :func:`fltune.ident.identify_from_logs` collects the failures;
unless the user accepts a poor fit (``fltune identify --accept-poor-fit``) the first failure is an
:class:`PoorFitError` (exit 2) naming the gate, the value and the limit, and no model is written.
With ``--accept-poor-fit`` each failure is a warning and the fitted values are used.

The gates and their limits (docs/identification.md, "Fit gates"):

- ``motor.r_squared`` >= :data:`MOTOR_R2_MIN`: the rigid-joint model must explain the filtered torque
  (a flipped torque sign gives R^2 ~ 0, a noise-only log R^2 ~ 0, a clipped torque R^2 < 0.9);
- ``motor.inertia_ratio`` fitted / model inertia within [1/:data:`INERTIA_RATIO_MAX`,
  :data:`INERTIA_RATIO_MAX`]: angle in degrees scales it by 1/57, time in ms by 1e6;
- ``motor.inertia_ci`` relative half-width of the inertia interval <= :data:`CI_REL_MAX`;
- ``motor.viscous_friction`` / ``motor.coulomb_friction`` fitted within a factor
  :data:`FRICTION_FACTOR_MAX` of the robot file's value (when that is non-zero): the robot's value
  is the engineer's estimate; a fit 1000x off it (time in ms gave 976x) is a unit mistake;
- ``strain.r_squared`` >= :data:`STRAIN_R2_MIN` (free-decay fit);
- ``strain.frequency_ratio`` measured / geometric first frequency within
  [1/:data:`FREQUENCY_RATIO_MAX`, :data:`FREQUENCY_RATIO_MAX`] (EI off by more than 4x is not
  clamp compliance; it is the wrong log, the wrong unit of time or the wrong robot file);
- ``strain.damping`` first-mode damping ratio in [0, :data:`DAMPING_MAX`) with a finite interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fltune.errors import InputError

__all__ = ["GateFailure", "PoorFitError", "MOTOR_R2_MIN", "STRAIN_R2_MIN", "INERTIA_RATIO_MAX",
           "CI_REL_MAX", "FRICTION_FACTOR_MAX", "FREQUENCY_RATIO_MAX", "DAMPING_MAX",
           "motor_gates", "strain_gates", "enforce"]

MOTOR_R2_MIN = 0.9
STRAIN_R2_MIN = 0.9
INERTIA_RATIO_MAX = 2.0
CI_REL_MAX = 0.5
FRICTION_FACTOR_MAX = 100.0
FREQUENCY_RATIO_MAX = 2.0
DAMPING_MAX = 0.5


@dataclass(frozen=True)
class GateFailure:
    """One failed gate: its name, the figure, the limit (text) and the log file."""
    gate: str
    value: float
    limit: str
    source: str
    hint: str = ""

    def message(self) -> str:
        hint = f": {self.hint}" if self.hint else ""
        return (f"fit gate {self.gate} failed: {self.value:.4g} ({self.limit}){hint}; the model is "
                "not updated (fix the log, or pass --accept-poor-fit to use the fit anyway)")


class PoorFitError(InputError):
    """A fit failed a quality gate (exit 2)."""

    def __init__(self, failure: GateFailure):
        self.failure = failure
        super().__init__(failure.message(), field=failure.gate, source=failure.source)


def _finite(x) -> bool:
    return x is not None and math.isfinite(float(x))


def motor_gates(fit, model_inertia: float, robot_viscous: float, robot_coulomb: float,
                source: str) -> list[GateFailure]:
    """Failed gates of a :class:`fltune.ident.motor_fit.MotorFit` (empty when it passes)."""
    out = []
    if not (_finite(fit.r_squared) and fit.r_squared >= MOTOR_R2_MIN):
        out.append(GateFailure("motor.r_squared", float(fit.r_squared), f"must be >= {MOTOR_R2_MIN:g}",
                               source, "flipped torque sign, noise only, clipped torque or "
                                       "stiction-dominated motion"))
    j = float(fit.inertia_kg_m2)
    ratio = j / model_inertia if model_inertia > 0 else math.inf
    if not (_finite(ratio) and 1.0 / INERTIA_RATIO_MAX <= ratio <= INERTIA_RATIO_MAX):
        out.append(GateFailure("motor.inertia_ratio", ratio,
                               f"fitted/model inertia must lie in [{1 / INERTIA_RATIO_MAX:g}, "
                               f"{INERTIA_RATIO_MAX:g}]", source,
                               "angle in degrees, time in ms, or torque scaling"))
    lo, hi = fit.ci["inertia_kg_m2"]
    rel = 0.5 * (hi - lo) / j if j > 0 else math.inf
    if not (_finite(rel) and rel <= CI_REL_MAX):
        out.append(GateFailure("motor.inertia_ci", rel, f"relative half-width of the "
                               f"{100 * fit.confidence:.0f} % interval must be <= {CI_REL_MAX:g}",
                               source, "too little excitation for the noise"))
    for gate, fitted, given in (("motor.viscous_friction", fit.viscous_nm_s_rad, robot_viscous),
                                ("motor.coulomb_friction", fit.coulomb_nm, robot_coulomb)):
        if given > 0:
            f = float(fitted) / given
            if not (_finite(f) and 1.0 / FRICTION_FACTOR_MAX <= f <= FRICTION_FACTOR_MAX):
                out.append(GateFailure(gate, f, f"fitted/robot-file value must lie within a factor "
                                       f"{FRICTION_FACTOR_MAX:g}", source,
                                       "a unit mistake in the log (ms, degrees) or a wrong sign"))
    return out


def strain_gates(fit, f_geo_hz: float, source: str) -> list[GateFailure]:
    """Failed gates of a :class:`fltune.ident.modal_fit.ModalFit` (empty when it passes)."""
    out = []
    if not (_finite(fit.r_squared) and fit.r_squared >= STRAIN_R2_MIN):
        out.append(GateFailure("strain.r_squared", float(fit.r_squared),
                               f"must be >= {STRAIN_R2_MIN:g}", source,
                               "not a free decay, or noise only"))
    m = fit.modes[0]
    ratio = m.frequency_hz / f_geo_hz if f_geo_hz > 0 else math.inf
    if not (_finite(ratio) and 1.0 / FREQUENCY_RATIO_MAX <= ratio <= FREQUENCY_RATIO_MAX):
        out.append(GateFailure("strain.frequency_ratio", ratio,
                               f"measured/geometric first frequency must lie in "
                               f"[{1 / FREQUENCY_RATIO_MAX:g}, {FREQUENCY_RATIO_MAX:g}]", source,
                               "time column not in s, the wrong log or the wrong robot file"))
    z = float(m.damping_ratio)
    ci_ok = all(_finite(v) for v in m.damping_ci)
    if not (_finite(z) and 0.0 <= z < DAMPING_MAX and ci_ok):
        out.append(GateFailure("strain.damping", z, f"first-mode damping ratio must lie in "
                               f"[0, {DAMPING_MAX:g}) with a finite interval", source,
                               "not a lightly damped bending mode"))
    return out


def enforce(failures: list[GateFailure], accept_poor_fit: bool, warnings: list[str]) -> None:
    """Raise the first failure, or (``accept_poor_fit``) turn every failure into a warning."""
    if not failures:
        return
    if not accept_poor_fit:
        raise PoorFitError(failures[0])
    for f in failures:
        warnings.append(f"{f.source}: fit gate {f.gate} failed ({f.value:.4g}; {f.limit}); used "
                        "anyway (--accept-poor-fit)")
