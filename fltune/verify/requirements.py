"""Verification thresholds: the robot file's ``requirements`` section over documented defaults.

One place resolves every threshold (explicit robot-file value -> built-in default); docs/verify.md
lists the keys. Values are SI numbers. Keys fltune does not know are reported as warnings with a
"did you mean" hint (the section is shared with other stages, so they are not errors); a known key
with a value that is not a finite, positive number is an :class:`~fltune.errors.InputError`.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from fltune.errors import InputError

__all__ = ["REQUIREMENT_KEYS", "Requirements", "resolve_requirements"]

#: key -> (default, unit, meaning). A default of None is derived from the robot (see resolve_requirements).
REQUIREMENT_KEYS: dict[str, tuple[Any, str, str]] = {
    "tip_error_m": (0.002, "m", "max tip distance from the commanded ray after settling, nominal "
                    "payload, with deflection compensation (paper Fig. 4: 2 mm)"),
    "velocity_tolerance": (0.05, "1", "max joint speed may exceed V by this fraction (eq. 6 bound)"),
    "recovery_overshoot_rad": (math.radians(1.0), "rad", "max overshoot past the reference after a "
                               "release (paper: overdamped recovery), 1 deg"),
    "residual_vibration_strain": (None, "1", "max strain half peak-to-peak after settling; default: "
                                  "the first-mode strain whose tip amplitude is tip_error_m / 2"),
    "min_damping_ratio": (None, "1", "min damping ratio of every closed-loop pole of the discrete "
                          "loop; default: half the smallest structural damping ratio of the link"),
    "first_mode_damping_ratio": (None, "1", "min closed-loop damping of the first flexible mode, "
                                 "every payload; default: twice the link's structural first-mode "
                                 "damping ratio (the strain feedback must at least double it)"),
    "joint_gain_margin_db": (6.0, "dB", "min gain margin of the joint loop (flexible modes in it)"),
    "joint_phase_margin_deg": (30.0, "deg", "min phase margin of the joint loop"),
    "strain_gain_margin_db": (6.0, "dB", "min gain margin of the strain loop (design constraint)"),
    "strain_phase_margin_deg": (45.0, "deg", "min phase margin of the strain loop"),
    "collision_torque_limit_nm": (2.0, "N m", "torque limit shared by every controller in the "
                                  "collision scenario (paper: 2 N m)"),
    "collision_high_velocity_rad_s": (None, "rad/s", "the higher V of the collision scenario; "
                                      "default V * 5/3 (paper: 5 rad/s for V = 3)"),
    "max_contact_force_n": (None, "N", "max peak contact force of fl-vb-psmc in the collision "
                            "scenario; default: not checked"),
    "robust_tip_error_m": (None, "m", "max tip error over the robustness samples; default: not "
                           "checked (payload mismatch moves the static deflection by design)"),
    "load_cell_bandwidth_hz": (30.0, "Hz", "bandwidth of the load cell + DAQ that the collision's "
                               "contact force is read through (second-order low-pass, damping 0.7); "
                               "default 30 Hz: bench DAQ chains filter at 10-100 Hz, well below a "
                               "strain-gauge load cell's own 0.5-5 kHz resonance"),
    "claim_margin": (0.10, "1", "a paper claim 'A is lower than B' reappears only when A is at least "
                     "this fraction below B (the same rule for every such claim)"),
}


#: keys of the shared ``requirements`` section read by other stages (not warned about)
OTHER_STAGE_KEYS = frozenset({"human_band_hz"})


@dataclass(frozen=True)
class Requirements:
    """Resolved thresholds.

    Attributes
    ----------
    values : key -> threshold (float, or None when the check is disabled).
    sources : key -> ``"robot file"`` | ``"--require"`` | ``"default"`` | ``"derived"``.
    warnings : unknown keys (with hints).
    """
    values: dict[str, float | None]
    sources: dict[str, str]
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def __getitem__(self, key: str) -> float | None:
        return self.values[key]

    def to_dict(self) -> dict[str, Any]:
        return {k: {"value": self.values[k], "source": self.sources[k],
                    "unit": REQUIREMENT_KEYS[k][1]} for k in REQUIREMENT_KEYS}


def _first_mode_strain_per_tip(model) -> float:
    """|strain at the gauge| per m of tip displacement in the first clamped mode (1/m)."""
    m0 = model.basis[0]
    tip = abs(m0.tip_displacement_per_modal_coordinate)
    return abs(m0.strain_per_modal_coordinate) / tip if tip > 0 else math.nan


def resolve_requirements(robot, model=None, source: str | None = None,
                         velocity_limit_rad_s: float | None = None,
                         overrides: dict | None = None) -> Requirements:
    """Resolve thresholds from ``robot.requirements`` over the defaults of :data:`REQUIREMENT_KEYS`.

    Parameters
    ----------
    robot : fltune.robot.Robot (its ``requirements`` mapping is read).
    model : fltune.model.Model, optional; needed for the derived residual-vibration default.
    source : file name for error messages.
    velocity_limit_rad_s : the parameter set's V (default: the robot file's), rad/s.
    overrides : key -> value applied over the robot file's section (``fltune verify --require``);
        their source is ``"--require"``.

    Raises
    ------
    InputError
        A known key whose value is not a finite positive number (``null`` disables a check).
    """
    given = dict(getattr(robot, "requirements", None) or {})
    src = source or getattr(robot, "source", None) or "<robot>"
    overrides = dict(overrides or {})
    for key in overrides:
        if key not in REQUIREMENT_KEYS:
            hint = difflib.get_close_matches(key, list(REQUIREMENT_KEYS), n=1)
            raise InputError("not a verify requirement" + (f" (did you mean '{hint[0]}'?)" if hint else ""),
                             field=f"requirements.{key}", source="--require")
    given.update(overrides)
    values: dict[str, float | None] = {}
    sources: dict[str, str] = {}
    warnings: list[str] = []
    for key in given:
        if key not in REQUIREMENT_KEYS and key not in OTHER_STAGE_KEYS:
            hint = difflib.get_close_matches(key, list(REQUIREMENT_KEYS), n=1)
            warnings.append(f"requirements.{key}: not a verify requirement"
                            + (f" (did you mean '{hint[0]}'?)" if hint else ""))
    for key, (default, unit, _) in REQUIREMENT_KEYS.items():
        if key in given:
            v = given[key]
            if v is None:
                values[key], sources[key] = None, "--require" if key in overrides else "robot file"
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) \
                    or float(v) <= 0.0:
                raise InputError(f"must be a finite positive number in {unit} (or null to disable), "
                                 f"got {v!r}", field=f"requirements.{key}",
                                 source="--require" if key in overrides else src)
            values[key], sources[key] = float(v), "--require" if key in overrides else "robot file"
        else:
            values[key], sources[key] = default, "default"
    if values["residual_vibration_strain"] is None and sources["residual_vibration_strain"] == "default" \
            and model is not None:
        tip = values["tip_error_m"] if values["tip_error_m"] is not None else REQUIREMENT_KEYS["tip_error_m"][0]
        values["residual_vibration_strain"] = 0.5 * tip * _first_mode_strain_per_tip(model)
        sources["residual_vibration_strain"] = "derived"
    if values["min_damping_ratio"] is None and sources["min_damping_ratio"] == "default":
        zetas = [z for z in robot.link.damping_ratio if z > 0]
        values["min_damping_ratio"] = 0.5 * min(zetas) if zetas else 1e-4
        sources["min_damping_ratio"] = "derived"
    if values["first_mode_damping_ratio"] is None and sources["first_mode_damping_ratio"] == "default":
        values["first_mode_damping_ratio"] = 2.0 * float(robot.link.damping_for_mode(0))
        sources["first_mode_damping_ratio"] = "derived"
    if values["collision_high_velocity_rad_s"] is None and sources["collision_high_velocity_rad_s"] == "default":
        v = velocity_limit_rad_s if velocity_limit_rad_s is not None else robot.controller.velocity_limit_rad_s
        values["collision_high_velocity_rad_s"] = float(v) * 5.0 / 3.0
        sources["collision_high_velocity_rad_s"] = "derived"
    return Requirements(values, sources, tuple(warnings))
