"""The robot file's ``uncertainty`` section: which quantities are uncertain, over which range.

Each entry names a quantity by its robot-file path, with ``factor: [lo, hi]`` (relative to the file's
value) or ``range: [lo, hi]`` (absolute, SI), and optionally ``distribution`` (``uniform``, the default;
``normal``: mean at the middle, sigma a quarter of the range, clipped to it; ``log-uniform``)::

    uncertainty:
      joint.rotor_inertia: {factor: [0.7, 1.3]}
      payload.mass: {range: [0.0, 0.05]}
      controller.delay_samples: {range: [0, 2]}

Without the section the defaults of :func:`default_uncertainty` apply (docs/robot-description.md,
"uncertainty"). The value of a quantity in a perturbation is always absolute (SI, the file's unit);
``link.damping_ratio`` is a list, so its value is the first mode's ratio (every mode scaled by the same
factor). The strain-gauge scale (``strain_gauge.gauge_factor`` or ``strain_gauge.signal.gauge_factor``)
is the true gauge's: the firmware keeps converting with the file's value, so the strain the controller
sees is scaled by ``true / nominal`` (:func:`strain_scale`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

__all__ = ["UncertaintyEntry", "QUANTITIES", "read_uncertainty", "uncertainty_to_dict", "default_uncertainty",
           "entries_of", "strain_scale", "GAUGE_PATHS", "DISTRIBUTIONS"]

DISTRIBUTIONS = ("uniform", "normal", "log-uniform")
GAUGE_PATHS = ("strain_gauge.gauge_factor", "strain_gauge.signal.gauge_factor")


def _rj(r, **kw):
    return dataclasses.replace(r, joint=dataclasses.replace(r.joint, **kw))


def _rl(r, **kw):
    return dataclasses.replace(r, link=dataclasses.replace(r.link, **kw))


def _rp(r, **kw):
    return dataclasses.replace(r, payload=dataclasses.replace(r.payload, **kw))


def _damping_set(r, v):
    z0 = tuple(r.link.damping_ratio)
    f = v / z0[0] if z0 and z0[0] > 0 else 1.0
    return _rl(r, damping_ratio=tuple(z * f for z in z0))


def _gauge_nominal(r):
    sig = getattr(r.strain_gauge, "signal", None)
    return float(sig.gauge_factor) if sig is not None else float(r.strain_gauge.gauge_factor)


@dataclass(frozen=True)
class Quantity:
    """One quantity the uncertainty section may name: nominal value (robot -> float, SI), setter
    ((robot, value) -> robot; identity for the gauge scale, applied to the model), words, unit."""
    label: str
    unit: str
    nominal: Callable
    apply: Callable
    integer: bool = False


#: robot-file path -> Quantity (every path the uncertainty section accepts)
QUANTITIES: dict[str, Quantity] = {
    "joint.rotor_inertia": Quantity("rotor inertia (motor side)", "kg m^2",
                                    lambda r: r.joint.rotor_inertia_kg_m2,
                                    lambda r, v: _rj(r, rotor_inertia_kg_m2=v)),
    "joint.hub_inertia": Quantity("hub inertia", "kg m^2", lambda r: r.joint.hub_inertia_kg_m2,
                                  lambda r, v: _rj(r, hub_inertia_kg_m2=v)),
    "payload.mass": Quantity("payload mass", "kg", lambda r: r.payload.mass_kg, lambda r, v: _rp(r, mass_kg=v)),
    "payload.inertia": Quantity("payload inertia", "kg m^2", lambda r: r.payload.inertia_kg_m2,
                                lambda r, v: _rp(r, inertia_kg_m2=v)),
    "link.youngs_modulus": Quantity("Young's modulus", "Pa", lambda r: r.link.youngs_modulus_pa,
                                    lambda r, v: _rl(r, youngs_modulus_pa=v)),
    "link.density": Quantity("density", "kg/m^3", lambda r: r.link.density_kg_m3,
                             lambda r, v: _rl(r, density_kg_m3=v)),
    "link.damping_ratio": Quantity("modal damping (mode 1; all modes scaled alike)", "1",
                                   lambda r: (r.link.damping_ratio[0] if r.link.damping_ratio else 0.0),
                                   _damping_set),
    "joint.viscous_friction": Quantity("viscous friction", "N m s/rad", lambda r: r.joint.viscous_friction_nm_s_rad,
                                       lambda r, v: _rj(r, viscous_friction_nm_s_rad=v)),
    "joint.coulomb_friction": Quantity("Coulomb friction", "N m", lambda r: r.joint.coulomb_friction_nm,
                                       lambda r, v: _rj(r, coulomb_friction_nm=v)),
    "joint.static_friction": Quantity("static (breakaway) friction", "N m",
                                      lambda r: r.joint.static_friction_nm or 0.0,
                                      lambda r, v: _rj(r, static_friction_nm=v)),
    "joint.stribeck_velocity": Quantity("Stribeck velocity", "rad/s", lambda r: r.joint.stribeck_velocity_rad_s or 0.0,
                                        lambda r, v: _rj(r, stribeck_velocity_rad_s=v)),
    "controller.delay_samples": Quantity("computation delay", "samples", lambda r: r.controller.delay_samples,
                                         lambda r, v: r, integer=True),   # the scenario's delay, not the robot
    "strain_gauge.gauge_factor": Quantity("strain-gauge scale (gauge factor)", "1", _gauge_nominal, lambda r, v: r),
    "strain_gauge.signal.gauge_factor": Quantity("strain-gauge scale (gauge factor)", "1", _gauge_nominal,
                                                 lambda r, v: r),
}


@dataclass(frozen=True)
class UncertaintyEntry:
    """One uncertain quantity: ``path``, ``kind`` (``factor`` | ``range``), ``lo``, ``hi``, ``distribution``."""
    path: str
    kind: str
    lo: float
    hi: float
    distribution: str = "uniform"

    def bounds(self, robot) -> tuple[float, float]:
        """(low, high) absolute values (SI) for ``robot``'s nominal value."""
        if self.kind == "range":
            return float(self.lo), float(self.hi)
        v = float(QUANTITIES[self.path].nominal(robot))
        return v * float(self.lo), v * float(self.hi)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {self.kind: [float(self.lo), float(self.hi)]}
        if self.kind == "range" and QUANTITIES[self.path].integer:
            d[self.kind] = [int(self.lo), int(self.hi)]
        if self.distribution != "uniform":
            d["distribution"] = self.distribution
        return d


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def read_uncertainty(value: Any, robot, fail: Callable) -> tuple[UncertaintyEntry, ...]:
    """Validate the ``uncertainty`` mapping of a robot file.

    Parameters
    ----------
    value : the parsed section (mapping path -> {factor | range, distribution}).
    robot : the robot read so far (for the nominal values a factor multiplies).
    fail : ``fail(field, message) -> InputError`` (fltune.robot's context: names the file).
    """
    if not isinstance(value, dict):
        raise fail("uncertainty", f"must be a mapping of robot-file paths, got {value!r}")
    out = []
    for path, spec in value.items():
        f = f"uncertainty.{path}"
        if path not in QUANTITIES:
            raise fail(f, f"unknown uncertain quantity {path!r}; expected one of {', '.join(QUANTITIES)}")
        if not isinstance(spec, dict):
            raise fail(f, f"must be a mapping with factor: [lo, hi] or range: [lo, hi], got {spec!r}")
        extra = set(spec) - {"factor", "range", "distribution"}
        if extra:
            raise fail(f"{f}.{sorted(map(str, extra))[0]}", "unknown key; expected factor, range or distribution")
        kinds = [k for k in ("factor", "range") if spec.get(k) is not None]
        if len(kinds) != 1:
            raise fail(f, "give exactly one of factor: [lo, hi] (relative) or range: [lo, hi] (absolute), got "
                          + ("both" if kinds else "neither"))
        kind = kinds[0]
        pair = spec[kind]
        fk = f"{f}.{kind}"
        if not (isinstance(pair, (list, tuple)) and len(pair) == 2 and all(_is_num(x) for x in pair)):
            raise fail(fk, f"must be two finite numbers [lo, hi], got {pair!r}")
        lo, hi = float(pair[0]), float(pair[1])
        if lo > hi:
            raise fail(fk, f"needs lo <= hi, got [{pair[0]}, {pair[1]}]")
        q = QUANTITIES[path]
        if lo < 0:
            raise fail(fk, f"must be non-negative, got [{pair[0]}, {pair[1]}]")
        if q.integer and kind == "range" and not (float(lo).is_integer() and float(hi).is_integer()):
            raise fail(fk, f"must be whole numbers of samples, got [{pair[0]}, {pair[1]}]")
        if q.integer and kind == "factor":
            raise fail(fk, "a whole number of samples: give range: [lo, hi]")
        if path in GAUGE_PATHS and (path == GAUGE_PATHS[1]) != (getattr(robot.strain_gauge, "signal", None) is not None):
            other = GAUGE_PATHS[0] if path == GAUGE_PATHS[1] else GAUGE_PATHS[1]
            raise fail(f, f"the file's gauge factor is at {other} (strain_gauge.signal "
                          f"{'absent' if path == GAUGE_PATHS[1] else 'given'})")
        dist = spec.get("distribution", "uniform")
        if dist not in DISTRIBUTIONS:
            raise fail(f"{f}.distribution", f"expected one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
        if dist == "log-uniform" and not lo > 0:
            raise fail(f"{f}.distribution", "log-uniform needs lo > 0")
        out.append(UncertaintyEntry(str(path), kind, lo, hi, dist))
    return tuple(out)


def uncertainty_to_dict(entries) -> dict[str, Any]:
    """The section as in the file (reloads to the same entries)."""
    return {e.path: e.to_dict() for e in entries}


#: default relative ranges (docs/robot-description.md, "uncertainty"; each an [assumption] there)
DEFAULT_FACTORS = {"joint.rotor_inertia": (0.7, 1.3), "link.youngs_modulus": (0.95, 1.05),
                   "link.damping_ratio": (0.5, 2.0), "joint.viscous_friction": (0.5, 1.5),
                   "joint.coulomb_friction": (0.5, 1.5), "joint.static_friction": (0.5, 1.5),
                   "gauge": (0.95, 1.05)}
DEFAULT_DELAY_RANGE = (0, 2)


def default_uncertainty(robot) -> tuple[UncertaintyEntry, ...]:
    """The uncertainty when the file has no section: rotor inertia x [0.7, 1.3]; payload mass over
    ``payload.mass_range`` (when given); E x [0.95, 1.05]; modal damping x [0.5, 2] (log-uniform); each
    friction term the file gives (> 0) x [0.5, 1.5]; delay 0-2 samples; the gauge scale x [0.95, 1.05]."""
    F = DEFAULT_FACTORS
    out = []
    if robot.joint.rotor_inertia_kg_m2 > 0:
        out.append(UncertaintyEntry("joint.rotor_inertia", "factor", *F["joint.rotor_inertia"]))
    if robot.payload.mass_range_kg:
        out.append(UncertaintyEntry("payload.mass", "range", *map(float, robot.payload.mass_range_kg)))
    out.append(UncertaintyEntry("link.youngs_modulus", "factor", *F["link.youngs_modulus"]))
    if robot.link.damping_ratio and robot.link.damping_ratio[0] > 0:
        out.append(UncertaintyEntry("link.damping_ratio", "factor", *F["link.damping_ratio"], "log-uniform"))
    for p in ("joint.viscous_friction", "joint.coulomb_friction", "joint.static_friction"):
        if QUANTITIES[p].nominal(robot) > 0:
            out.append(UncertaintyEntry(p, "factor", *F[p]))
    out.append(UncertaintyEntry("controller.delay_samples", "range", *map(float, DEFAULT_DELAY_RANGE)))
    g = GAUGE_PATHS[1] if getattr(robot.strain_gauge, "signal", None) is not None else GAUGE_PATHS[0]
    out.append(UncertaintyEntry(g, "factor", *F["gauge"]))
    return tuple(out)


def entries_of(robot) -> tuple[UncertaintyEntry, ...]:
    """The robot's uncertainty: its ``uncertainty`` section, or :func:`default_uncertainty`."""
    u = getattr(robot, "uncertainty", None)
    return tuple(u) if u is not None else default_uncertainty(robot)


def strain_scale(robot, pert: dict | None) -> float:
    """True gauge scale over the one the firmware converts with (1: none), from a perturbation."""
    if not pert:
        return 1.0
    for p in GAUGE_PATHS:
        if pert.get(p) is not None:
            n = _gauge_nominal(robot)
            return float(pert[p]) / n if n > 0 else 1.0
    return 1.0


def scale_model_strain(model, s: float):
    """The model with every mode's gauge strain per modal coordinate multiplied by ``s`` (a gauge whose
    sensitivity differs from the file's by ``s``; the strain the controller and the metrics see)."""
    if s == 1.0:
        return model

    done: dict = {}

    def sc(modes):      # a set shared by two fields (modes is clamped_modes when clamped): scaled once
        if id(modes) not in done:
            done[id(modes)] = tuple(dataclasses.replace(m, strain_per_modal_coordinate=m.strain_per_modal_coordinate * s)
                                    for m in modes)
        return done[id(modes)]
    return dataclasses.replace(model, modes=sc(model.modes), clamped_modes=sc(model.clamped_modes),
                               hub_modes=sc(model.hub_modes))
