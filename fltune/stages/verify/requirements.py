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
    "max_joint_speed_rad_s": (None, "rad/s", "the joint-speed requirement V_req: every checked joint speed "
                              "<= V_req (1 + velocity_tolerance); default: the robot file's "
                              "controller.velocity_limit (not checked when that is infinite), never the V "
                              "of the parameter set being judged"),
    "recovery_overshoot_rad": (math.radians(1.0), "rad", "max overshoot past the reference after a "
                               "release (paper: overdamped recovery), 1 deg"),
    "residual_vibration_strain": (None, "1", "max strain half peak-to-peak after settling; default: "
                                  "the first-mode strain whose tip amplitude is tip_error_m / 2"),
    "min_damping_ratio": (None, "1", "min damping ratio of every closed-loop pole of the discrete "
                          "loop; default: half the smallest structural damping ratio of the link"),
    "min_damping_ratio_relative": (0.5, "1", "min damping ratio of every closed-loop pole divided by the "
                                   "smallest structural damping ratio of the same (perturbed) plant, "
                                   "every robustness sample and corner"),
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
    "robust_tip_error_m": (None, "m", "max tip error over the robustness samples and corners; "
                           "default: tip_error_m (null disables; nominal_only on tip_error_m skips it)"),
    "joint_range_exceeded_rad": (0.0, "rad", "largest excursion of the joint beyond joint.range (end-stop "
                                 "penetration) in each nominal scenario; 0: the joint stays in range"),
    "load_cell_bandwidth_hz": (30.0, "Hz", "bandwidth of the load cell + DAQ that the collision's "
                               "contact force is read through (second-order low-pass, damping 0.7); "
                               "default 30 Hz: bench DAQ chains filter at 10-100 Hz, well below a "
                               "strain-gauge load cell's own 0.5-5 kHz resonance"),
    "claim_margin": (0.10, "1", "a paper claim 'A is lower than B' reappears only when A is at least "
                     "this fraction below B (the same rule for every such claim)"),
}


#: keys of the shared ``requirements`` section read by other stages (not warned about)
OTHER_STAGE_KEYS = frozenset({"human_band_hz"})

#: requirements that hold over the declared uncertainty (every robustness sample and corner) unless
#: the robot file marks them ``{value: ..., nominal_only: true}``
ROBUST_KEYS = ("tip_error_m", "max_joint_speed_rad_s", "velocity_tolerance", "residual_vibration_strain",
               "min_damping_ratio", "min_damping_ratio_relative", "recovery_overshoot_rad")


def _split_marked(given: dict, src: str) -> tuple[dict, set]:
    """``key: {value: v, nominal_only: b}`` entries -> ``key: v`` and the set of nominal-only keys."""
    out, nominal = {}, set()
    for key, v in given.items():
        if isinstance(v, dict) and key in REQUIREMENT_KEYS:
            extra = set(v) - {"value", "nominal_only"}
            if extra or "value" not in v:
                raise InputError("a marked requirement is {value: NUMBER, nominal_only: true|false}, got "
                                 f"keys {sorted(v)}", field=f"requirements.{key}", source=src)
            flag = v.get("nominal_only", False)
            if not isinstance(flag, bool):
                raise InputError(f"nominal_only must be true or false, got {flag!r}",
                                 field=f"requirements.{key}.nominal_only", source=src)
            if flag and key not in ROBUST_KEYS:
                raise InputError(f"nominal_only applies to {', '.join(ROBUST_KEYS)} only",
                                 field=f"requirements.{key}.nominal_only", source=src)
            if flag:
                nominal.add(key)
            out[key] = v["value"]
        else:
            out[key] = v
    return out, nominal


@dataclass(frozen=True)
class Requirements:
    """Resolved thresholds.

    Attributes
    ----------
    values : key -> threshold (float, or None when the check is disabled).
    sources : key -> ``"robot file"`` | ``"--require"`` | ``"default"`` | ``"derived"``.
    warnings : unknown keys (with hints).
    nominal_only : keys the robot file marks ``nominal_only: true`` (checked at the nominal point only).
    """
    values: dict[str, float | None]
    sources: dict[str, str]
    warnings: tuple[str, ...] = field(default_factory=tuple)
    nominal_only: frozenset = field(default_factory=frozenset)

    def __getitem__(self, key: str) -> float | None:
        return self.values[key]

    def robust(self, key: str) -> bool:
        """True when requirement ``key`` applies over the declared uncertainty (not nominal-only)."""
        return key in ROBUST_KEYS and key not in self.nominal_only

    def to_dict(self) -> dict[str, Any]:
        return {k: {"value": self.values[k], "source": self.sources[k],
                    "unit": REQUIREMENT_KEYS[k][1],
                    **({"nominal_only": k in self.nominal_only} if k in ROBUST_KEYS else {})}
                for k in REQUIREMENT_KEYS}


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
    velocity_limit_rad_s : ignored (kept for callers): no requirement derives from the parameter set
        being judged; the joint-speed requirement and the collision's higher V derive from the robot
        file's ``controller.velocity_limit``.
    overrides : key -> value applied over the robot file's section (``fltune verify --require``);
        their source is ``"--require"``.

    Raises
    ------
    InputError
        A known key whose value is not a finite positive number (``null`` disables a check).
    """
    src = source or getattr(robot, "source", None) or "<robot>"
    given, nominal_only = _split_marked(dict(getattr(robot, "requirements", None) or {}), src)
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
    v_robot = float(robot.controller.velocity_limit_rad_s)
    if values["max_joint_speed_rad_s"] is None and sources["max_joint_speed_rad_s"] == "default" \
            and math.isfinite(v_robot):
        values["max_joint_speed_rad_s"] = v_robot
        sources["max_joint_speed_rad_s"] = "derived"
    if values["collision_high_velocity_rad_s"] is None and sources["collision_high_velocity_rad_s"] == "default":
        values["collision_high_velocity_rad_s"] = v_robot * 5.0 / 3.0
        sources["collision_high_velocity_rad_s"] = "derived"
    if values["robust_tip_error_m"] is None and sources["robust_tip_error_m"] == "default":
        values["robust_tip_error_m"] = values["tip_error_m"]
        sources["robust_tip_error_m"] = "derived"
    return Requirements(values, sources, tuple(warnings), frozenset(nominal_only))
