"""Which bench effects the plant includes (structure), and their constants from the robot file.

:class:`PlantEffects` is part of the compiled plant's structure (like the number of modes): with
every flag off the plant is exactly today's (same state vector, same expressions, bitwise-equal
results). ``Scenario.plant_effects`` selects them per run: "robot" (default) switches on every
effect the robot file describes, "ideal" none, a :class:`PlantEffects` the given subset of those.

The effect is available when the robot file gives it:

- ``envelope``: ``joint.max_speed`` finite, or ``supply_voltage`` + ``torque_constant`` + ``resistance``;
- ``current_loop``: ``joint.current_loop_bandwidth_hz``;
- ``stribeck``: ``joint.static_friction`` (with ``joint.stribeck_velocity``);
- ``end_stops``: ``joint.range`` other than the default [-pi, pi];
- ``backlash``: ``joint.backlash_rad`` > 0;
- ``anti_alias`` (sensor): ``SensorOptions.anti_alias_hz`` > 0 (a first-order analogue low-pass of the
  strain signal, integrated with the plant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["PlantEffects", "resolve_effects", "BENCH_SCALARS", "DEFAULT_STRIBECK_VELOCITY_RAD_S"]

#: Stribeck velocity when only ``joint.static_friction`` is given, rad/s (joint side). [assumption]
DEFAULT_STRIBECK_VELOCITY_RAD_S = 0.05

#: Plant-vector scalars of the bench effects (appended after today's entries; unused when off).
BENCH_SCALARS = ("tau_stall", "omega_0", "omega_c", "f_static", "v_stribeck", "stop_lo", "stop_hi",
                 "stop_k", "stop_c", "backlash", "gear_k", "gear_c", "j_motor", "omega_aa")


@dataclass(frozen=True)
class PlantEffects:
    """Structural switches of the bench effects (hashable; part of the compiled-function key)."""
    envelope: bool = False
    current_loop: bool = False
    stribeck: bool = False
    end_stops: bool = False
    backlash: bool = False
    anti_alias: bool = False

    @classmethod
    def all(cls) -> "PlantEffects":
        return cls(*(True for _ in fields(cls)))

    @property
    def any(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self))

    @property
    def n_extra_states(self) -> int:
        """States after ``[q, q_dot]``: tau_m (current loop), theta_mot, omega_mot (backlash),
        strain_aa (anti-alias), in this order."""
        return int(self.current_loop) + 2 * int(self.backlash) + int(self.anti_alias)

    def __and__(self, other: "PlantEffects") -> "PlantEffects":
        return PlantEffects(*(getattr(self, f.name) and getattr(other, f.name) for f in fields(self)))


def available_effects(robot, sensors=None) -> PlantEffects:
    """The effects the robot file (and the scenario's sensor options) describe."""
    from .actuator import envelope_constants
    j = robot.joint
    return PlantEffects(
        envelope=envelope_constants(j) is not None,
        current_loop=bool(getattr(j, "current_loop_bandwidth_hz", None)),
        stribeck=getattr(j, "static_friction_nm", None) is not None,
        end_stops=tuple(float(v) for v in j.range_rad) != (-math.pi, math.pi),
        backlash=bool(getattr(j, "backlash_rad", None)),
        anti_alias=bool(sensors is not None and getattr(sensors, "anti_alias_hz", 0.0)),
    )


def resolve_effects(robot, selection, sensors=None) -> PlantEffects:
    """``Scenario.plant_effects`` -> the structural switches for this run."""
    avail = available_effects(robot, sensors)
    if selection is None or selection == "robot":
        return avail
    if selection == "ideal":
        return PlantEffects()
    if isinstance(selection, PlantEffects):
        return avail & selection
    from fltune.errors import InputError
    raise InputError(f"must be 'robot', 'ideal' or a PlantEffects, got {selection!r}",
                     field="plant_effects")


def bench_constants(robot, pp, effects: PlantEffects, anti_alias_hz: float = 0.0) -> dict:
    """Plant-vector constants of the switched-on effects (a ``dataclasses.replace`` dict for
    :class:`fltune.sim.dynamics.PlantParams` ``pp``, today's ideal plant)."""
    from .actuator import envelope_constants
    from .backlash import DEFAULT_GEAR_DAMPING_RATIO, DEFAULT_GEAR_STIFFNESS_NM_RAD
    from .endstop import DEFAULT_END_STOP_DAMPING_RATIO, DEFAULT_END_STOP_STIFFNESS_NM_RAD
    j = robot.joint
    out: dict = {"effects": effects}
    if effects.envelope:
        out["tau_stall"], out["omega_0"] = envelope_constants(j)
    if effects.current_loop:
        out["omega_c"] = 2.0 * math.pi * float(j.current_loop_bandwidth_hz)
    if effects.stribeck:
        out["f_static"] = float(j.static_friction_nm)
        vs = getattr(j, "stribeck_velocity_rad_s", None)
        out["v_stribeck"] = float(vs) if vs else DEFAULT_STRIBECK_VELOCITY_RAD_S
    if effects.end_stops:
        k = getattr(j, "end_stop_stiffness_nm_rad", None) or DEFAULT_END_STOP_STIFFNESS_NM_RAD
        c = getattr(j, "end_stop_damping_nm_s_rad", None)
        if c is None:
            c = 2.0 * DEFAULT_END_STOP_DAMPING_RATIO * math.sqrt(k * pp.m_rr0)
        out.update(stop_lo=float(j.range_rad[0]), stop_hi=float(j.range_rad[1]), stop_k=float(k),
                   stop_c=float(c))
    if effects.backlash:
        jm = float(j.reflected_rotor_inertia_kg_m2)
        if not jm > 0:
            from fltune.errors import InputError
            raise InputError("backlash needs the motor-side inertia (joint.rotor_inertia > 0)",
                             field="joint.backlash", source=getattr(robot, "source", None) or "<robot>")
        kg = DEFAULT_GEAR_STIFFNESS_NM_RAD
        out.update(backlash=0.5 * float(j.backlash_rad), gear_k=kg,
                   gear_c=2.0 * DEFAULT_GEAR_DAMPING_RATIO * math.sqrt(kg * jm), j_motor=jm,
                   m_rr0=pp.m_rr0 - jm)
    if effects.anti_alias:
        out["omega_aa"] = 2.0 * math.pi * float(anti_alias_hz)
    return out


def bench_rate(pp, omega_h: float, lags: bool = True) -> float:
    """Fastest rate the switched-on effects add (rad/s), for the sub-step count (``omega_max h <=
    omega_h``): stop and gear springs as oscillations; the current-loop and anti-alias lags (real
    poles, resolved to ``omega h <= 1``) scaled by ``omega_h``; the Stribeck slope ``F_s/(eps J)``.
    ``lags=False``: without the two lags (the exponential integrator integrates them exactly)."""
    ef = getattr(pp, "effects", None)
    if ef is None or not ef.any:
        return 0.0
    r = 0.0
    if ef.end_stops:
        r = max(r, math.sqrt(pp.stop_k / pp.m_rr0))
    if ef.backlash:
        r = max(r, math.sqrt(pp.gear_k * (1.0 / pp.j_motor + 1.0 / pp.m_rr0)),
                pp.f_coul / (pp.v_eps * pp.j_motor) + pp.b_visc / pp.j_motor)
    if ef.current_loop and lags:
        r = max(r, pp.omega_c * omega_h)
    if ef.anti_alias and lags:
        r = max(r, pp.omega_aa * omega_h)
    if ef.stribeck:
        r = max(r, pp.f_static / (pp.v_eps * (pp.j_motor if ef.backlash else pp.m_rr0)))
    return r
