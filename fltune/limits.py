"""Physical ranges of every numeric input, in one table (robot file and parameter set).

A value outside its range is refused up front (exit 2, the field, the range and the reason), so that
no numerical routine ever sees an absurd magnitude: ``joint.rotor_inertia: 1e300`` used to reach
ARPACK, ``controller.velocity_limit: 1e-6`` asked for a 52 GiB manoeuvre grid, ``sample_rate_hz:
0.001`` grew a simulation to 24 GB. The ranges are generous (every bench arm and most industrial
single-link arms sit well inside them); they exist to catch unit mistakes and garbage, not to judge
a design. The relative bounds (inertias against the link's own) live in :func:`relative_problems`.

Documented in ``docs/robot-description.md`` (section "Limits").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Range", "ROBOT_RANGES", "PARAMS_RANGES", "range_problem", "INERTIA_RATIO_MAX",
           "FRICTION_RATE_MAX_PER_S", "relative_problems", "field_key"]


@dataclass(frozen=True)
class Range:
    """Closed interval ``[lo, hi]`` in SI, the unit for messages and why the bounds are where they are.

    ``inf`` itself is governed by the field (``.inf`` where documented), not by ``hi``.
    """
    lo: float
    hi: float
    unit: str
    reason: str


#: dotted robot-file field -> range (list items such as ``joint.range[0]`` use the list's entry)
ROBOT_RANGES: dict[str, Range] = {
    "payload.mass": Range(0.0, 1e3, "kg", "a tool heavier than 1 t is not carried by a flexible link"),
    "payload.mass_range": Range(0.0, 1e3, "kg", "as payload.mass"),
    "payload.inertia": Range(0.0, 1e3, "kg m^2", "1e3 kg m^2 is a 1 t mass at 1 m"),
    "joint.hub_inertia": Range(0.0, 1e3, "kg m^2", "as payload.inertia"),
    "joint.rotor_inertia": Range(0.0, 10.0, "kg m^2",
                                 "motor side: a 100 kW servo motor's rotor is ~0.1 kg m^2"),
    "joint.gear_ratio": Range(1e-2, 1e4, "", "harmonic drives reach ~160, multi-stage gearheads "
                                            "~5000"),
    "joint.peak_torque": Range(0.0, 1e6, "N m", "joint side; the largest robot joints are ~1e4 N m"),
    "joint.max_speed": Range(0.0, 1e4, "rad/s", "joint side; ~100000 rpm"),
    "joint.viscous_friction": Range(0.0, 1e5, "N m s/rad", "joint side; see also the relative bound"),
    "joint.coulomb_friction": Range(0.0, 1e6, "N m", "as joint.peak_torque"),
    "joint.torque_constant": Range(0.0, 100.0, "N m/A", "motor side; large torque motors are ~10"),
    "joint.range": Range(-100.0, 100.0, "rad", "about 16 turns each way; the gravity offset map is "
                                              "tabulated over the range"),
    "strain_gauge.gauge_factor": Range(0.0, 300.0, "", "metal foil ~2, semiconductor up to ~200"),
    "gravity": Range(0.0, 30.0, "m/s^2", "about 3 g; 0 for a horizontal arm"),
    "controller.sample_rate": Range(10.0, 1e5, "Hz",
                                    "10 Hz is below any flexible mode worth damping; above 100 kHz "
                                    "the discrete design is ill-conditioned"),
    "controller.torque_limit": Range(0.0, 1e6, "N m", "as joint.peak_torque"),
    "controller.velocity_limit": Range(0.1, 1e4, "rad/s",
                                       "the design manoeuvre and verify's free-motion scenario move "
                                       "about 1 rad at V: below 0.1 rad/s their sample arrays grow "
                                       "beyond 1e6 samples per rad at 100 kHz"),
    "controller.time_constant": Range(0.0, 100.0, "s", "H is a recovery time constant: 100 s "
                                                      "means no recovery"),
    "controller.pid.kp": Range(0.0, 1e7, "N m/rad", "1e7 N m/rad is a rigid coupling for a 1e4 "
                                                    "kg m^2 arm at 5 Hz"),
    "controller.pid.ki": Range(0.0, 1e9, "N m/(rad s)", "as kp, integral time >= 10 ms"),
    "controller.pid.kd": Range(0.0, 1e6, "N m s/rad", "as kp"),
    "controller.strain_gain": Range(-1e9, 1e9, "(rad/s) per unit strain",
                                    "strain is ~1e-4 at the gauge: 1e9 would ask 1e5 rad/s"),
    "link.section.area": Range(0.0, 1.0, "m^2", "a 1 m x 1 m section is not a flexible link"),
    "link.section.second_moment": Range(0.0, 1.0, "m^4", "as link.section.area"),
}

#: dotted parameter-set key -> range (the runtime quantities of docs/contracts.md)
PARAMS_RANGES: dict[str, Range] = {
    "sample_rate_hz": ROBOT_RANGES["controller.sample_rate"],
    "vbpsmc.kp": ROBOT_RANGES["controller.pid.kp"],
    "vbpsmc.ki": ROBOT_RANGES["controller.pid.ki"],
    "vbpsmc.kd": ROBOT_RANGES["controller.pid.kd"],
    "vbpsmc.torque_limit": ROBOT_RANGES["controller.torque_limit"],
    "vbpsmc.velocity_limit": ROBOT_RANGES["controller.velocity_limit"],
    "vbpsmc.time_constant": ROBOT_RANGES["controller.time_constant"],
    "strain_feedback.gain": ROBOT_RANGES["controller.strain_gain"],
    "gravity_compensation_nm": Range(-1e6, 1e6, "N m", "as joint.peak_torque"),
    "actuator.peak_torque_nm": ROBOT_RANGES["joint.peak_torque"],
    "deflection.coefficient_rad": Range(-1.0, 1.0, "rad", "a static deflection offset of 1 rad is "
                                                         "far outside the small-deflection model"),
    "deflection.table.theta_rad": ROBOT_RANGES["joint.range"],
    "deflection.table.offset_rad": Range(-1.0, 1.0, "rad", "as deflection.coefficient_rad"),
    "filter.low_hz": Range(0.0, 5e4, "Hz", "below Nyquist of the highest sample rate"),
    "filter.high_hz": Range(0.0, 5e4, "Hz", "as filter.low_hz"),
    "filter.center_hz": Range(0.0, 5e4, "Hz", "as filter.low_hz"),
}

#: rigid inertia about the joint (hub + reflected rotor + payload) over the link's own rho A L^3 / 3
INERTIA_RATIO_MAX = 1e6
#: joint viscous friction over the total rigid inertia, 1/s (a friction pole beyond 1e6 rad/s)
FRICTION_RATE_MAX_PER_S = 1e6


def field_key(path: str) -> str:
    """``joint.range[1]`` -> ``joint.range``: the table entry of a list item."""
    return path.split("[", 1)[0]


def range_problem(table: dict[str, Range], path: str, x: float) -> str | None:
    """None when ``x`` lies in the range of ``path`` (or the field has none), else the message.

    Infinite values are left to the caller (fields document whether ``.inf`` is allowed).
    """
    r = table.get(field_key(path))
    if r is None or not math.isfinite(x) or r.lo <= x <= r.hi:
        return None
    unit = f" {r.unit}" if r.unit else ""
    return (f"must be between {r.lo:g} and {r.hi:g}{unit} (physical range: {r.reason}), "
            f"got {x:.6g}")


def relative_problems(link_inertia: float, joint_inertia: float, payload_inertia: float,
                      total_inertia: float, viscous: float) -> list[tuple[str, str]]:
    """Relative bounds of the rigid joint, as (field, message) pairs (empty when all hold).

    Parameters
    ----------
    link_inertia : float
        The link's own inertia about the joint, ``rho A L^3 / 3``, kg m^2.
    joint_inertia : float
        Hub plus reflected rotor inertia ``J_h + J_m N^2``, kg m^2.
    payload_inertia : float
        ``M L^2 + J_p``, kg m^2.
    total_inertia : float
        Sum of all rigid inertias about the joint, kg m^2.
    viscous : float
        Joint viscous friction, N m s/rad.
    """
    out = []
    if joint_inertia > INERTIA_RATIO_MAX * link_inertia:
        out.append(("joint.rotor_inertia",
                    f"gives a hub + reflected rotor inertia J_h + J_m N^2 = {joint_inertia:.4g} kg m^2, "
                    f"more than {INERTIA_RATIO_MAX:g} times the link's own rho A L^3/3 = "
                    f"{link_inertia:.4g} kg m^2 (the link would not move the motor: check the unit "
                    "and joint.gear_ratio)"))
    if payload_inertia > INERTIA_RATIO_MAX * link_inertia:
        out.append(("payload.mass",
                    f"gives a payload inertia M L^2 + J_p = {payload_inertia:.4g} kg m^2, more than "
                    f"{INERTIA_RATIO_MAX:g} times the link's own {link_inertia:.4g} kg m^2"))
    if total_inertia > 0 and viscous > FRICTION_RATE_MAX_PER_S * total_inertia:
        out.append(("joint.viscous_friction",
                    f"gives a friction rate b/J = {viscous / total_inertia:.4g} 1/s, above "
                    f"{FRICTION_RATE_MAX_PER_S:g} 1/s (J = {total_inertia:.4g} kg m^2): check the unit"))
    return out
