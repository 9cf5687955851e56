"""The robot description: schema, defaults, validation, built-in materials.

A robot file (YAML) describes one flexible link on a rotary joint: the link (length, material,
cross-section, damping), the payload at the tip, the joint/motor, the strain gauge, gravity, the hub
boundary condition and the controller settings of the paper's bench (sample rate, F, V, H, PID gains,
K_s). :func:`load_robot` reads and validates a file, :func:`robot_from_dict` validates an already
parsed mapping and :meth:`Robot.to_dict` writes the normalised description back (plain SI numbers,
reloads to an equal :class:`Robot`). The reference of every key is ``docs/robot-description.md``.

Conventions (SI inside, everywhere):
- ``theta`` is the joint angle from the horizontal, positive counter-clockwise; gravity acts along -y.
- ``w(x)`` is the link's transverse deflection in the frame rotating with the hub, positive in the
  direction of increasing theta.
- strain ``eps = (h/2) * w''(x_s)`` (dimensionless, m/m): the surface strain of the face at y = -h/2
  (the face on the side of decreasing theta), stretched (eps > 0) under a positive-curvature bend.
  Under gravity at theta = 0 the link sags, w''(x_s) < 0, that (lower) face is compressed and eps is
  negative.

Every bad value raises :class:`fltune.errors.InputError` with a one-line message
``FILE: dotted.field: what was expected, got VALUE``.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from typing import Any

from fltune.errors import InputError
from fltune.fileio import format_float
from fltune.limits import ROBOT_RANGES, range_problem, relative_problems

__all__ = [
    "Section", "Link", "Payload", "Joint", "StrainGauge", "ControllerSpec", "PIDGains", "Robot",
    "MATERIALS", "MATERIAL_NOTES", "MATERIAL_ALIASES", "canonical_material", "load_robot",
    "robot_from_dict", "rectangle_section", "tube_section", "explicit_section", "SCHEMA",
    "schema_paths", "parse_quantity", "BOUNDARIES", "BRIDGES", "SECTION_SHAPES",
    "DEFAULT_DAMPING_RATIO", "SAG_LIMIT_FRACTION", "static_tip_sag_m", "LINK_LENGTH_BOUNDS_M",
    "YOUNGS_MODULUS_BOUNDS_PA", "DENSITY_BOUNDS_KG_M3", "SLENDERNESS_MIN", "SECTION_DIMENSION_MIN_M",
    "MAX_SAMPLE_RATE_HZ",
]

BOUNDARIES = ("clamped", "pinned-hub")
BRIDGES = ("quarter", "half", "full")
SECTION_SHAPES = ("rectangle", "tube", "explicit")
DEFAULT_DAMPING_RATIO = 0.01
_MAX_ENCODER_COUNTS = 2 ** 32
#: largest static gravity sag of the tip accepted, as a fraction of the link length
SAG_LIMIT_FRACTION = 0.1
#: highest controller.sample_rate accepted, Hz
MAX_SAMPLE_RATE_HZ = 1.0e5
_INF = float("inf")


# ----------------------------------------------------------------------------------------------
# dataclasses (contract)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Section:
    """Cross-section of the link (bending about the axis normal to the motion plane)."""
    area_m2: float
    second_moment_m4: float
    outer_fiber_m: float          # h/2: distance from the neutral axis to the gauge surface
    shape: str = "explicit"       # "rectangle" | "tube" | "explicit"
    width_m: float | None = None
    thickness_m: float | None = None       # rectangle depth h in the bending plane
    outer_diameter_m: float | None = None
    wall_thickness_m: float | None = None


@dataclass(frozen=True)
class Link:
    length_m: float
    youngs_modulus_pa: float
    density_kg_m3: float
    section: Section
    damping_ratio: tuple[float, ...]   # per mode; a scalar in the file applies to every mode (last repeats)
    material: str | None = None

    @property
    def mass_per_length_kg_m(self) -> float:
        return self.density_kg_m3 * self.section.area_m2

    @property
    def bending_stiffness_n_m2(self) -> float:
        return self.youngs_modulus_pa * self.section.second_moment_m4

    @property
    def mass_kg(self) -> float:
        return self.mass_per_length_kg_m * self.length_m

    def damping_for_mode(self, j: int) -> float:
        """Damping ratio of mode ``j`` (0-based); the last given value repeats."""
        d = self.damping_ratio
        return d[min(j, len(d) - 1)]


@dataclass(frozen=True)
class Payload:
    mass_kg: float = 0.0
    inertia_kg_m2: float = 0.0                        # rotary inertia about the attachment point (tip)
    mass_range_kg: tuple[float, float] | None = None  # [min, max], contains mass_kg


@dataclass(frozen=True)
class Joint:
    hub_inertia_kg_m2: float = 0.0
    rotor_inertia_kg_m2: float = 0.0     # motor side; reflected = rotor_inertia * gear_ratio**2
    gear_ratio: float = 1.0
    peak_torque_nm: float = float("inf")  # joint side (after the gearbox)
    max_speed_rad_s: float = float("inf") # joint side
    viscous_friction_nm_s_rad: float = 0.0  # joint side
    coulomb_friction_nm: float = 0.0        # joint side
    encoder_counts: int | None = None       # counts per motor revolution (quadrature-decoded)
    torque_constant_nm_a: float | None = None  # motor side, for current logs
    range_rad: tuple[float, float] = (-3.141592653589793, 3.141592653589793)  # joint travel
    # bench effects (issue 12; all optional, absent = ideal motor as before; docs/robot-description.md)
    supply_voltage_v: float | None = None          # U, V (envelope from motor constants)
    resistance_ohm: float | None = None            # terminal resistance R, ohm
    current_loop_bandwidth_hz: float | None = None  # first-order current-loop lag, Hz
    static_friction_nm: float | None = None        # F_s (Stribeck breakaway), N m joint side
    stribeck_velocity_rad_s: float | None = None   # w_s, rad/s joint side
    backlash_rad: float | None = None              # total play 2 beta at the joint, rad
    end_stop_stiffness_nm_rad: float | None = None  # stop spring, N m/rad (default 1e4)
    end_stop_damping_nm_s_rad: float | None = None  # stop damper, N m s/rad (default zeta 0.3)

    @property
    def reflected_rotor_inertia_kg_m2(self) -> float:
        return self.rotor_inertia_kg_m2 * self.gear_ratio ** 2

    @property
    def encoder_resolution_rad(self) -> float | None:
        """Joint-side angle per encoder count, rad (None when no encoder is given)."""
        if not self.encoder_counts:
            return None
        return 2.0 * math.pi / (self.encoder_counts * self.gear_ratio)


@dataclass(frozen=True)
class StrainGauge:
    position_m: float                 # from the hub along the link
    gauge_factor: float = 2.0
    bridge: str = "quarter"           # "quarter" | "half" | "full"
    signal: Any = None                # fltune.strain_signal.StrainSignal (strain_gauge.signal) or None


@dataclass(frozen=True)
class PIDGains:
    kp: float   # N m / rad
    ki: float   # N m / (rad s)
    kd: float   # N m s / rad


@dataclass(frozen=True)
class ControllerSpec:
    sample_rate_hz: float
    torque_limit_nm: float            # F (the paper's T)
    velocity_limit_rad_s: float       # V
    time_constant_s: float            # H
    pid: PIDGains | None = None       # None: design suggests gains
    strain_gain: float | None = None  # K_s, (rad/s) per unit strain; None: design chooses
    delay_samples: int = 1            # computation delay of the real loop, samples (issue 12)
    derivative_filter_hz: float | None = None  # PID derivative low-pass corner, Hz; None: none
    strain_gain_unit: str = "strain"  # unit strain_gain is given in (strain_gauge.signal units)


@dataclass(frozen=True)
class Robot:
    link: Link
    payload: Payload
    joint: Joint
    strain_gauge: StrainGauge
    controller: ControllerSpec
    gravity_m_s2: float = 9.81
    boundary: str = "clamped"         # "clamped" | "pinned-hub"
    requirements: dict[str, Any] = field(default_factory=dict, hash=False)  # free mapping
    name: str | None = None
    # file it was loaded from (for messages); not part of the description, so not compared
    source: str | None = field(default=None, compare=False)
    description: str | None = None    # free text (added field)
    uncertainty: tuple | None = None  # fltune.uncertainty entries; None: the defaults (issue 12)

    def with_payload_mass(self, mass_kg: float) -> "Robot":
        """Copy with another payload mass (for payload-range sweeps)."""
        import dataclasses
        return dataclasses.replace(self, payload=dataclasses.replace(self.payload, mass_kg=mass_kg))

    def to_dict(self) -> dict[str, Any]:
        """Normalised description in the file's own schema (plain SI numbers), reloadable.

        ``robot_from_dict(robot.to_dict()) == robot``. The material name (if any) is kept together
        with the explicit ``youngs_modulus`` and ``density`` actually used (explicit values override
        the material's, so the reload is exact). Infinite limits stay ``float('inf')`` (``.inf`` in
        YAML, ``"inf"`` through :func:`fltune.fileio.dump_json`; both reload).
        """
        return _robot_to_dict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> "Robot":
        """Alias of :func:`robot_from_dict`."""
        return robot_from_dict(data, source)


# ----------------------------------------------------------------------------------------------
# materials
# ----------------------------------------------------------------------------------------------

#: Built-in materials, canonical names and aliases (aliases map to the same dict). Values are
#: typical handbook / datasheet figures; see MATERIAL_NOTES and docs/robot-description.md.
MATERIALS: dict[str, dict[str, float]] = {}

#: Grade and source of each canonical material's values.
MATERIAL_NOTES: dict[str, str] = {}

#: alias -> canonical name
MATERIAL_ALIASES: dict[str, str] = {}


def _material(name: str, e_pa: float, rho: float, note: str, aliases: tuple[str, ...] = ()) -> None:
    entry = {"youngs_modulus_pa": float(e_pa), "density_kg_m3": float(rho)}
    MATERIALS[name] = entry
    MATERIAL_NOTES[name] = note
    MATERIAL_ALIASES[name] = name
    for a in aliases:
        MATERIALS[a] = entry
        MATERIAL_ALIASES[a] = name


_material("aluminium", 70e9, 2700.0,
          "wrought Al-Mg-Si alloy (EN AW-6060/6063/6082), handbook E = 69-70 GPa, rho = 2700 kg/m^3",
          ("aluminum", "al"))
_material("aluminium-6061-t6", 68.9e9, 2700.0,
          "EN AW-6061-T6 (ASM/MatWeb typical): E = 68.9 GPa, rho = 2700 kg/m^3",
          ("aluminum-6061-t6", "6061-t6"))
_material("aluminium-7075-t6", 71.7e9, 2810.0,
          "EN AW-7075-T6 (ASM/MatWeb typical): E = 71.7 GPa, rho = 2810 kg/m^3",
          ("aluminum-7075-t6", "7075-t6"))
_material("steel", 210e9, 7850.0,
          "carbon / structural steel (EN 1993-1-1: E = 210 GPa; rho = 7850 kg/m^3)",
          ("carbon-steel", "structural-steel"))
_material("spring-steel", 206e9, 7850.0,
          "cold-rolled spring steel strip C75S (EN 10132-4, typical E = 206 GPa, rho = 7850 kg/m^3)",
          ())
_material("stainless-steel", 193e9, 8000.0,
          "austenitic stainless 1.4301 / AISI 304 (ASM typical: E = 193 GPa, rho = 8000 kg/m^3)",
          ("stainless", "inox", "aisi-304", "1.4301"))
_material("titanium", 113.8e9, 4430.0,
          "Ti-6Al-4V grade 5 annealed (ASM typical: E = 113.8 GPa, rho = 4430 kg/m^3)",
          ("ti-6al-4v", "titanium-grade-5"))
_material("carbon-fibre", 55e9, 1550.0,
          "CFRP quasi-isotropic laminate [0/+-45/90]s, standard-modulus fibre (T300/T700 class), "
          "epoxy, fibre volume ~55 %: E = 50-60 GPa, rho = 1550 kg/m^3 (roll-wrapped tubes)",
          ("carbon-fiber", "cfrp", "cfrp-qi", "carbon-fibre-qi", "carbon-fiber-qi"))
_material("carbon-fibre-ud", 130e9, 1550.0,
          "CFRP unidirectional along the link (pultruded rod/tube/strip), standard-modulus fibre "
          "(T300/T700 class), epoxy, fibre volume ~60 %: axial E = 125-135 GPa, rho = 1550 kg/m^3",
          ("carbon-fiber-ud", "cfrp-ud"))
_material("glass-fibre", 40e9, 2000.0,
          "GFRP unidirectional E-glass/epoxy (pultruded rod/strip), fibre volume ~55 %: axial "
          "E = 38-45 GPa, rho = 2000 kg/m^3 (pultruded profiles to EN 13706 grade E23: ~23 GPa)",
          ("glass-fiber", "gfrp"))
_material("brass", 110e9, 8440.0,
          "brass CuZn37 (CW508L, C27400), typical E = 110 GPa, rho = 8440 kg/m^3",
          ("cuzn37",))


def _material_key(name: str) -> str:
    return re.sub(r"[\s_]+", "-", name.strip().lower())


def canonical_material(name: str) -> str | None:
    """Canonical built-in material name for ``name`` (case, ``_`` and spaces ignored), or None."""
    return MATERIAL_ALIASES.get(_material_key(name))


# ----------------------------------------------------------------------------------------------
# sections (pure functions)
# ----------------------------------------------------------------------------------------------

def rectangle_section(width_m: float, thickness_m: float) -> Section:
    """Solid rectangle, bending in the plane of ``thickness`` (the depth h).

    ``A = w h``, ``I = w h^3 / 12``, outer fibre ``h / 2``.
    """
    w, h = float(width_m), float(thickness_m)
    return Section(area_m2=w * h, second_moment_m4=w * h ** 3 / 12.0, outer_fiber_m=h / 2.0,
                   shape="rectangle", width_m=w, thickness_m=h)


def tube_section(outer_diameter_m: float, wall_thickness_m: float) -> Section:
    """Circular tube, outer diameter D, wall t, inner diameter ``d = D - 2t``.

    ``A = pi (D^2 - d^2) / 4``, ``I = pi (D^4 - d^4) / 64``, outer fibre ``D / 2``.
    """
    big, t = float(outer_diameter_m), float(wall_thickness_m)
    d = big - 2.0 * t
    return Section(area_m2=math.pi * (big ** 2 - d ** 2) / 4.0,
                   second_moment_m4=math.pi * (big ** 4 - d ** 4) / 64.0,
                   outer_fiber_m=big / 2.0, shape="tube",
                   outer_diameter_m=big, wall_thickness_m=t)


def explicit_section(area_m2: float, second_moment_m4: float, outer_fiber_m: float) -> Section:
    """Section given by its area, second moment of area and gauge-surface distance."""
    return Section(area_m2=float(area_m2), second_moment_m4=float(second_moment_m4),
                   outer_fiber_m=float(outer_fiber_m), shape="explicit")


# ----------------------------------------------------------------------------------------------
# units (numeric fields accept "12 mm", "70 GPa", "1 kHz", ...; plain numbers are SI)
# ----------------------------------------------------------------------------------------------

# The grammar and the (case-sensitive) unit tables live in fltune.units; parse_quantity is kept
# importable from here.
from fltune.units import UNITS as _UNITS, parse_quantity  # noqa: E402


# ----------------------------------------------------------------------------------------------
# schema: every key, what it is, required or default
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Q:
    """What a numeric field holds: noun and unit for the messages, unit-table kind, constraints."""
    noun: str
    unit: str = ""
    kind: str = ""
    sign: str = "positive"   # "positive" | "nonneg" | "any"
    allow_inf: bool = False
    bounds: tuple[float, float] | None = None   # plausibility range (catches unit mistakes)


_LENGTH = _Q("length", "m", "length")
#: plausibility bounds: anything outside is a unit mistake (GPa typed as Pa, mm typed as m, ...)
LINK_LENGTH_BOUNDS_M = (0.01, 50.0)
YOUNGS_MODULUS_BOUNDS_PA = (1e6, 1.5e12)      # soft elastomer .. diamond
DENSITY_BOUNDS_KG_M3 = (10.0, 25000.0)        # foams .. osmium
SLENDERNESS_MIN = 10.0                        # link.length / bending depth (Euler-Bernoulli)
SECTION_DIMENSION_MIN_M = 1e-5               # 10 um: thinner is a foil, or a unit mistake
_SEC = _Q("length", "m", "length", bounds=(SECTION_DIMENSION_MIN_M, math.inf))
_Q_FIELDS: dict[str, _Q] = {
    "link.length": _Q("length", "m", "length", bounds=LINK_LENGTH_BOUNDS_M),
    "link.youngs_modulus": _Q("Young's modulus", "Pa", "pressure", bounds=YOUNGS_MODULUS_BOUNDS_PA),
    "link.density": _Q("density", "kg/m^3", "density", bounds=DENSITY_BOUNDS_KG_M3),
    "link.section.width": _SEC,
    "link.section.thickness": _SEC,
    "link.section.outer_diameter": _SEC,
    "link.section.wall_thickness": _SEC,
    "link.section.area": _Q("area", "m^2", "area", bounds=(SECTION_DIMENSION_MIN_M ** 2, math.inf)),
    "link.section.second_moment": _Q("second moment of area", "m^4", "second_moment",
                                     bounds=(SECTION_DIMENSION_MIN_M ** 4 / 12.0, math.inf)),
    "link.section.outer_fiber": _Q("length", "m", "length",
                                   bounds=(SECTION_DIMENSION_MIN_M / 2.0, math.inf)),
    "payload.mass": _Q("mass", "kg", "mass", "nonneg"),
    "payload.inertia": _Q("rotary inertia", "kg m^2", "inertia", "nonneg"),
    "payload.mass_range": _Q("mass", "kg", "mass", "nonneg"),
    "joint.hub_inertia": _Q("rotary inertia", "kg m^2", "inertia", "nonneg"),
    "joint.rotor_inertia": _Q("rotary inertia", "kg m^2", "inertia", "nonneg"),
    "joint.gear_ratio": _Q("gear ratio"),
    "joint.peak_torque": _Q("torque", "N m", "torque", allow_inf=True),
    "joint.max_speed": _Q("speed", "rad/s", "speed", allow_inf=True),
    "joint.viscous_friction": _Q("viscous friction", "N m s/rad", "viscous", "nonneg"),
    "joint.coulomb_friction": _Q("Coulomb friction torque", "N m", "torque", "nonneg"),
    "joint.torque_constant": _Q("torque constant", "N m/A", "torque_constant"),
    "joint.range": _Q("angle", "rad", "angle", "any"),
    "joint.supply_voltage": _Q("voltage", "V"),
    "joint.resistance": _Q("resistance", "ohm"),
    "joint.current_loop_bandwidth_hz": _Q("frequency", "Hz", "frequency"),
    "joint.static_friction": _Q("static friction torque", "N m", "torque", "nonneg"),
    "joint.stribeck_velocity": _Q("speed", "rad/s", "speed"),
    "joint.backlash_rad": _Q("angle", "rad", "angle", "nonneg"),
    "joint.end_stop_stiffness": _Q("stiffness", "N m/rad"),
    "joint.end_stop_damping": _Q("damping", "N m s/rad", "viscous", "nonneg"),
    "controller.derivative_filter_hz": _Q("frequency", "Hz", "frequency"),
    "strain_gauge.position": _LENGTH,
    "strain_gauge.gauge_factor": _Q("gauge factor"),
    "gravity": _Q("gravitational acceleration", "m/s^2", "acceleration", "nonneg"),
    "controller.sample_rate": _Q("frequency", "Hz", "frequency"),
    "controller.torque_limit": _Q("torque", "N m", "torque", allow_inf=True),
    "controller.velocity_limit": _Q("speed", "rad/s", "speed", allow_inf=True),
    "controller.time_constant": _Q("time", "s", "time"),
    "controller.pid.kp": _Q("gain", "N m/rad", "kp"),
    "controller.pid.ki": _Q("gain", "N m/(rad s)", "ki", "nonneg"),
    "controller.pid.kd": _Q("gain", "N m s/rad", "kd", "nonneg"),
    "controller.strain_gain": _Q("strain gain", "(rad/s) per unit strain", "", "any"),
}

#: Keys of every mapping of the robot file ("" is the top level). Order = to_dict/docs order.
SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "link", "payload", "joint", "strain_gauge", "gravity", "boundary",
         "controller", "requirements", "uncertainty"),
    "link": ("length", "material", "youngs_modulus", "density", "section", "damping_ratio"),
    "link.section": ("shape", "width", "thickness", "outer_diameter", "wall_thickness", "area",
                     "second_moment", "outer_fiber"),
    "payload": ("mass", "inertia", "mass_range"),
    "joint": ("hub_inertia", "rotor_inertia", "gear_ratio", "peak_torque", "max_speed",
              "viscous_friction", "coulomb_friction", "encoder_counts", "torque_constant", "range",
              "supply_voltage", "resistance", "current_loop_bandwidth_hz", "static_friction",
              "stribeck_velocity", "backlash_rad", "end_stop_stiffness", "end_stop_damping"),
    "strain_gauge": ("position", "gauge_factor", "bridge", "signal"),
    "strain_gauge.signal": ("unit", "bridge", "gauge_factor", "excitation_v", "amplifier_gain",
                            "adc_bits", "adc_range_v", "offset", "sign", "noise_rms",
                            "noise_density_v_per_sqrt_hz", "anti_alias_hz"),  # fltune.strain_signal
    "controller": ("sample_rate", "torque_limit", "velocity_limit", "time_constant", "pid",
                   "strain_gain", "strain_gain_unit", "delay_samples", "derivative_filter_hz"),
    "controller.pid": ("kp", "ki", "kd"),
}

_SECTION_KEYS = {
    "rectangle": ("width", "thickness"),
    "tube": ("outer_diameter", "wall_thickness"),
    "explicit": ("area", "second_moment", "outer_fiber"),
}


def schema_paths() -> list[str]:
    """Every dotted field path the robot schema knows (mappings and leaves)."""
    out: list[str] = []
    for parent, keys in SCHEMA.items():
        for k in keys:
            out.append(f"{parent}.{k}" if parent else k)
    return out


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------

def _fmt(value: Any) -> str:
    """Short, YAML-flavoured rendering of a bad value for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return format_float(value)
    if isinstance(value, int):
        if abs(value) < 10 ** 30:
            return str(value)
        return f"{'-' if value < 0 else ''}~1e{int(math.log10(abs(value)))}"
    try:
        if isinstance(value, str):
            s = repr(value)
        elif isinstance(value, dict):
            s = repr(value)
        elif isinstance(value, (list, tuple)):
            s = repr(list(value))
        else:
            s = f"{type(value).__name__} {value!r}"
    except ValueError:  # e.g. an integer too long to print
        s = f"a {type(value).__name__}"
    s = s.replace("\n", " ")
    return s if len(s) <= 60 else s[:57] + "..."


class _Ctx:
    """Source name for messages."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, message: str) -> InputError:
        return InputError(message, field=path or None, source=self.source)


def _expect(q: _Q) -> str:
    qual = {"positive": "positive ", "nonneg": "non-negative ", "any": "finite "}[q.sign]
    unit = f" in {q.unit}" if q.unit else ""
    inf = " (or .inf)" if q.allow_inf else ""
    return f"{qual}{q.noun}{unit}{inf}"


def _article(words: str) -> str:
    return ("an " if words[:1].lower() in "aeiou" else "a ") + words


def _number(ctx: _Ctx, value: Any, path: str, q: _Q) -> float:
    """Validate one numeric leaf: type, finiteness, sign. Unit strings are converted to SI."""
    what = _article(_expect(q))
    bad = ctx.fail(path, f"must be {what}, got {_fmt(value)}")
    if isinstance(value, bool) or value is None:
        raise bad
    if isinstance(value, str):
        if True:   # one grammar for every numeric string (fltune.units): no "1_000", no "nan"
            try:
                x = parse_quantity(value, q.kind)
            except ValueError as exc:
                if "unknown unit" in str(exc):
                    known = ", ".join(_UNITS.get(q.kind, {})) or "none (SI number only)"
                    raise ctx.fail(path, f"must be {what}, got {_fmt(value)} "
                                         f"({exc}; known: {known})") from None
                raise bad from None
    elif isinstance(value, (int, float)):
        try:
            x = float(value)
        except OverflowError:
            raise bad from None
    else:
        try:  # numpy scalars
            import numbers
            if not isinstance(value, numbers.Real):
                raise TypeError
            x = float(value)
        except (TypeError, ValueError, OverflowError):
            raise bad from None
    if math.isnan(x):
        raise bad
    if math.isinf(x) and not (q.allow_inf and x > 0):
        raise bad
    if q.sign == "positive" and not x > 0:
        raise bad
    if q.sign == "nonneg" and not x >= 0:
        raise bad
    if q.bounds is not None and not q.bounds[0] <= x <= q.bounds[1]:
        lo, hi = q.bounds
        rng = f"at least {lo:g} {q.unit}" if math.isinf(hi) else f"between {lo:g} and {hi:g} {q.unit}"
        raise ctx.fail(path, f"must be {_article(q.noun)} {rng} "
                             f"(plausibility bound: check the unit), got {_fmt(value)}")
    problem = range_problem(ROBOT_RANGES, path, x)   # the physical ranges table (fltune.limits)
    if problem is not None:
        raise ctx.fail(path, problem)
    return x


def _unknown_key_error(ctx: _Ctx, parent: str, key: Any, allowed: tuple[str, ...],
                       hint_extra: str = "") -> InputError:
    k = key if isinstance(key, str) else _fmt(key)
    path = f"{parent}.{k}" if parent else k
    close = difflib.get_close_matches(k.lower(), allowed, n=1, cutoff=0.6)
    if not close and len(k) >= 3:   # a truncated or extended name: "gear" -> "gear_ratio"
        close = [a for a in allowed if a.startswith(k.lower()) or k.lower().startswith(a)][:1]
    hint = f"; did you mean '{close[0]}'?" if close else ""
    where = f"'{parent}'" if parent else "the top level"
    return ctx.fail(path, f"unknown key{hint_extra} in {where}{hint} "
                          f"(allowed: {', '.join(allowed)})")


def _mapping(ctx: _Ctx, value: Any, path: str, allowed: tuple[str, ...],
             required: tuple[str, ...] = (), what: str = "") -> dict[str, Any]:
    """Check a mapping: a dict, string keys, no unknown keys, required keys present (not null)."""
    if not isinstance(value, dict):
        raise ctx.fail(path, f"must be a mapping{what}, got {_fmt(value)}")
    for k in value:
        if not isinstance(k, str) or k not in allowed:
            raise _unknown_key_error(ctx, path, k, allowed)
    for k in required:
        if value.get(k) is None:
            p = f"{path}.{k}" if path else k
            q = _Q_FIELDS.get(p.split("[")[0])
            expect = f" ({_article(_expect(q))})" if q else ""
            raise ctx.fail(p, f"required key is missing{expect}")
    return value


def _opt(d: dict[str, Any], key: str) -> Any:
    """Value of an optional key; null means not given."""
    return d.get(key)


def _num_field(ctx: _Ctx, d: dict[str, Any], parent: str, key: str, default: Any = None) -> Any:
    v = _opt(d, key)
    path = f"{parent}.{key}" if parent else key
    if v is None:
        return default
    return _number(ctx, v, path, _Q_FIELDS[path])


def _pair(ctx: _Ctx, value: Any, path: str, q: _Q) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ctx.fail(path, f"must be a list [min, max] of two {_expect(q)} values, got {_fmt(value)}")
    lo = _number(ctx, value[0], f"{path}[0]", q)
    hi = _number(ctx, value[1], f"{path}[1]", q)
    return lo, hi


#: longest free-text field accepted (description), characters
MAX_TEXT_CHARS = 2000


def _string(ctx: _Ctx, value: Any, path: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ctx.fail(path, f"must be a non-empty string, got {_fmt(value)}")
    if len(value) > MAX_TEXT_CHARS:
        raise ctx.fail(path, f"must be at most {MAX_TEXT_CHARS} characters, got {len(value)}")
    from fltune.safetext import name_problem, text_problem   # names reach generated C comments
    problem = name_problem(value) if path == "name" else text_problem(value)
    if problem is not None:
        raise ctx.fail(path, problem)
    return value


def _choice(ctx: _Ctx, value: Any, path: str, choices: tuple[str, ...]) -> str:
    opts = ", ".join(choices)
    if not isinstance(value, str):
        raise ctx.fail(path, f"must be one of {opts}, got {_fmt(value)}")
    v = value.strip().lower()
    if v not in choices:
        close = difflib.get_close_matches(v, choices, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ctx.fail(path, f"must be one of {opts}, got {_fmt(value)}{hint}")
    return v


# ----------------------------------------------------------------------------------------------
# the sections of the file
# ----------------------------------------------------------------------------------------------

def _check_slender(ctx: _Ctx, path: str, key: str, raw: Any, depth: float, length: float) -> None:
    """Euler-Bernoulli needs a slender link: bending depth <= length / SLENDERNESS_MIN."""
    if not depth * SLENDERNESS_MIN <= length:
        what = "2 * outer_fiber" if key == "outer_fiber" else "bending depth"
        raise ctx.fail(f"{path}.{key}",
                       f"must make a slender link ({what} <= link.length / {SLENDERNESS_MIN:g} = "
                       f"{_fmt(length / SLENDERNESS_MIN)} m, Euler-Bernoulli), got {_fmt(raw)}")


def _read_section(ctx: _Ctx, value: Any, length: float) -> Section:
    path = "link.section"
    d = _mapping(ctx, value, path, SCHEMA[path])
    shape = _opt(d, "shape")
    if shape is None:
        present = [s for s, keys in _SECTION_KEYS.items() if any(d.get(k) is not None for k in keys)]
        if len(present) != 1:
            raise ctx.fail(f"{path}.shape", "required key is missing (one of rectangle, tube, "
                                            "explicit; it can be left out only when the keys make "
                                            "the shape unambiguous)")
        shape = present[0]
    else:
        shape = _choice(ctx, shape, f"{path}.shape", SECTION_SHAPES)
    allowed = ("shape",) + _SECTION_KEYS[shape]
    for k, v in d.items():
        if k not in allowed and v is not None:
            raise _unknown_key_error(ctx, path, k, allowed, hint_extra=f" for shape {shape}")
    _mapping(ctx, d, path, SCHEMA[path], required=_SECTION_KEYS[shape])
    vals = {k: _num_field(ctx, d, path, k) for k in _SECTION_KEYS[shape]}
    depth_key = {"rectangle": "thickness", "tube": "outer_diameter", "explicit": "outer_fiber"}[shape]
    depth = vals[depth_key] * (2.0 if shape == "explicit" else 1.0)
    _check_slender(ctx, path, depth_key, d[depth_key], depth, length)
    if shape == "rectangle" and not vals["width"] <= length:
        raise ctx.fail(f"{path}.width", f"must not exceed link.length ({_fmt(length)} m), "
                                        f"got {_fmt(d['width'])}")
    if shape == "rectangle":
        return rectangle_section(vals["width"], vals["thickness"])
    if shape == "tube":
        big, t = vals["outer_diameter"], vals["wall_thickness"]
        if not t < big / 2.0:
            raise ctx.fail(f"{path}.wall_thickness",
                           f"must be less than half the outer diameter ({_fmt(big / 2.0)} m), "
                           f"got {_fmt(t)}")
        sec = tube_section(big, t)
        if not (sec.area_m2 > 0 and sec.second_moment_m4 > 0):   # underflow guard
            raise ctx.fail(f"{path}.wall_thickness", f"gives a zero section area, got {_fmt(t)}")
        return sec
    sec = explicit_section(vals["area"], vals["second_moment"], vals["outer_fiber"])
    return sec


def _read_damping(ctx: _Ctx, value: Any) -> tuple[float, ...]:
    path = "link.damping_ratio"
    msg = "must be a damping ratio in [0, 1) (or a non-empty list of them, one per mode)"
    if value is None:
        return (DEFAULT_DAMPING_RATIO,)
    items = value if isinstance(value, (list, tuple)) else [value]
    if isinstance(value, (list, tuple)) and not value:
        raise ctx.fail(path, f"{msg}, got {_fmt(value)}")
    out = []
    for i, v in enumerate(items):
        p = f"{path}[{i}]" if isinstance(value, (list, tuple)) else path
        x = _number(ctx, v, p, _Q("damping ratio", "", "", "nonneg"))
        if not x < 1.0:
            raise ctx.fail(p, f"must be a damping ratio in [0, 1), got {_fmt(v)}")
        out.append(x)
    return tuple(out)


def _read_link(ctx: _Ctx, value: Any) -> Link:
    path = "link"
    d = _mapping(ctx, value, path, SCHEMA[path], required=("length", "section"))
    length = _num_field(ctx, d, path, "length")
    mat_name = None
    e_pa = rho = None
    if _opt(d, "material") is not None:
        raw = d["material"]
        if not isinstance(raw, str) or canonical_material(raw) is None:
            known = sorted(MATERIAL_NOTES)
            close = difflib.get_close_matches(_material_key(raw), list(MATERIAL_ALIASES), n=1,
                                              cutoff=0.6) if isinstance(raw, str) else []
            hint = f"; did you mean '{MATERIAL_ALIASES[close[0]]}'?" if close else ""
            raise ctx.fail(f"{path}.material",
                           f"must be a built-in material ({', '.join(known)}) or left out with "
                           f"youngs_modulus and density given, got {_fmt(raw)}{hint}")
        mat_name = canonical_material(raw)
        e_pa = MATERIALS[mat_name]["youngs_modulus_pa"]
        rho = MATERIALS[mat_name]["density_kg_m3"]
    else:
        for k in ("youngs_modulus", "density"):
            if _opt(d, k) is None:
                q = _Q_FIELDS[f"{path}.{k}"]
                raise ctx.fail(f"{path}.{k}", f"required key is missing ({_article(_expect(q))}; "
                                              f"or give link.material)")
    # explicit values override the material's (e.g. a measured modulus)
    e_pa = _num_field(ctx, d, path, "youngs_modulus", e_pa)
    rho = _num_field(ctx, d, path, "density", rho)
    section = _read_section(ctx, d["section"], length)
    damping = _read_damping(ctx, _opt(d, "damping_ratio"))
    # derived quantities must stay finite and positive (guards overflow/underflow of products)
    if not (math.isfinite(e_pa * section.second_moment_m4) and e_pa * section.second_moment_m4 > 0
            and math.isfinite(rho * section.area_m2) and rho * section.area_m2 > 0
            and math.isfinite(rho * section.area_m2 * length)):
        raise ctx.fail(f"{path}.section", "gives a bending stiffness or mass per length that is "
                                          "not a finite positive number")
    return Link(length_m=length, youngs_modulus_pa=e_pa, density_kg_m3=rho, section=section,
                damping_ratio=damping, material=mat_name)


def _read_payload(ctx: _Ctx, value: Any) -> Payload:
    path = "payload"
    if value is None:
        return Payload()
    d = _mapping(ctx, value, path, SCHEMA[path])
    mass = _num_field(ctx, d, path, "mass", 0.0)
    inertia = _num_field(ctx, d, path, "inertia", 0.0)
    rng = None
    if _opt(d, "mass_range") is not None:
        p = f"{path}.mass_range"
        lo, hi = _pair(ctx, d["mass_range"], p, _Q_FIELDS[p])
        if not lo <= hi:
            raise ctx.fail(p, f"must be [min, max] with min <= max, got {_fmt(d['mass_range'])}")
        if not lo <= mass <= hi:
            raise ctx.fail(p, f"must contain payload.mass ({_fmt(mass)} kg), "
                              f"got {_fmt(d['mass_range'])}")
        rng = (lo, hi)
    return Payload(mass_kg=mass, inertia_kg_m2=inertia, mass_range_kg=rng)


def _read_joint(ctx: _Ctx, value: Any) -> Joint:
    path = "joint"
    if value is None:
        return Joint()
    d = _mapping(ctx, value, path, SCHEMA[path])
    base = Joint()
    counts = None
    if _opt(d, "encoder_counts") is not None:
        v = d["encoder_counts"]
        p = f"{path}.encoder_counts"
        bad = ctx.fail(p, f"must be a positive integer up to 2^32 (counts per motor revolution), "
                          f"got {_fmt(v)}")
        if isinstance(v, bool):
            raise bad
        if isinstance(v, float) and math.isfinite(v) and v.is_integer():
            v = int(v)
        if not isinstance(v, int) or not 0 < v <= _MAX_ENCODER_COUNTS:
            raise bad
        counts = int(v)
    rng = base.range_rad
    if _opt(d, "range") is not None:
        p = f"{path}.range"
        lo, hi = _pair(ctx, d["range"], p, _Q_FIELDS[p])
        if not lo < hi:
            raise ctx.fail(p, f"must be [min, max] in rad with min < max, got {_fmt(d['range'])}")
        rng = (lo, hi)
    return Joint(
        hub_inertia_kg_m2=_num_field(ctx, d, path, "hub_inertia", base.hub_inertia_kg_m2),
        rotor_inertia_kg_m2=_num_field(ctx, d, path, "rotor_inertia", base.rotor_inertia_kg_m2),
        gear_ratio=_num_field(ctx, d, path, "gear_ratio", base.gear_ratio),
        peak_torque_nm=_num_field(ctx, d, path, "peak_torque", base.peak_torque_nm),
        max_speed_rad_s=_num_field(ctx, d, path, "max_speed", base.max_speed_rad_s),
        viscous_friction_nm_s_rad=_num_field(ctx, d, path, "viscous_friction",
                                             base.viscous_friction_nm_s_rad),
        coulomb_friction_nm=_num_field(ctx, d, path, "coulomb_friction", base.coulomb_friction_nm),
        encoder_counts=counts,
        torque_constant_nm_a=_num_field(ctx, d, path, "torque_constant", None),
        range_rad=rng,
        **_read_joint_bench(ctx, d, path),
    )


def _read_joint_bench(ctx: _Ctx, d: dict[str, Any], path: str) -> dict[str, Any]:
    """The optional bench-effect fields of ``joint`` (issue 12), as Joint keyword arguments."""
    out = {"supply_voltage_v": _num_field(ctx, d, path, "supply_voltage"),
           "resistance_ohm": _num_field(ctx, d, path, "resistance"),
           "current_loop_bandwidth_hz": _num_field(ctx, d, path, "current_loop_bandwidth_hz"),
           "static_friction_nm": _num_field(ctx, d, path, "static_friction"),
           "stribeck_velocity_rad_s": _num_field(ctx, d, path, "stribeck_velocity"),
           "backlash_rad": _num_field(ctx, d, path, "backlash_rad"),
           "end_stop_stiffness_nm_rad": _num_field(ctx, d, path, "end_stop_stiffness"),
           "end_stop_damping_nm_s_rad": _num_field(ctx, d, path, "end_stop_damping")}
    fs = out["static_friction_nm"]
    # F_s below F_c is accepted (friction rising to F_c with speed): identify updates coulomb_friction
    # from a log and must not turn a valid file invalid
    if out["stribeck_velocity_rad_s"] is not None and fs is None:
        raise ctx.fail(f"{path}.stribeck_velocity", "needs joint.static_friction (the Stribeck level)")
    if (out["supply_voltage_v"] is None) != (out["resistance_ohm"] is None):
        given = "supply_voltage" if out["resistance_ohm"] is None else "resistance"
        raise ctx.fail(f"{path}.{given}", "needs both joint.supply_voltage and joint.resistance "
                                          "(and joint.torque_constant) for the torque-speed envelope")
    if out["supply_voltage_v"] is not None and _opt(d, "torque_constant") is None:
        raise ctx.fail(f"{path}.supply_voltage", "needs joint.torque_constant for the torque-speed "
                                                 "envelope")
    return out


def _read_gauge(ctx: _Ctx, value: Any, length: float) -> StrainGauge:
    path = "strain_gauge"
    d = _mapping(ctx, value, path, SCHEMA[path], required=("position",))
    pos = _num_field(ctx, d, path, "position")
    if not pos < length:
        raise ctx.fail(f"{path}.position", f"must lie inside the link (0 < position < "
                                           f"link.length = {_fmt(length)} m), got {_fmt(d['position'])}")
    if _opt(d, "signal") is not None:
        # strain_gauge.signal replaces the legacy gauge_factor/bridge keys (aliases while it is absent)
        from fltune.strain_signal import signal_from_mapping
        for legacy in ("gauge_factor", "bridge"):
            if _opt(d, legacy) is not None:
                raise ctx.fail(f"{path}.{legacy}", f"give it in {path}.signal.{legacy} only (both "
                                                   f"{path}.{legacy} and {path}.signal are given)")
        sig = signal_from_mapping(d["signal"], ctx.fail, f"{path}.signal")
        return StrainGauge(position_m=pos, gauge_factor=sig.gauge_factor, bridge=sig.bridge, signal=sig)
    gf = _num_field(ctx, d, path, "gauge_factor", 2.0)
    bridge = "quarter"
    if _opt(d, "bridge") is not None:
        bridge = _choice(ctx, d["bridge"], f"{path}.bridge", BRIDGES)
    return StrainGauge(position_m=pos, gauge_factor=gf, bridge=bridge)


def _read_controller(ctx: _Ctx, value: Any) -> ControllerSpec:
    path = "controller"
    d = _mapping(ctx, value, path, SCHEMA[path],
                 required=("sample_rate", "torque_limit", "velocity_limit", "time_constant"))
    fs = _num_field(ctx, d, path, "sample_rate")
    if not fs <= MAX_SAMPLE_RATE_HZ:
        raise ctx.fail(f"{path}.sample_rate",
                       f"must be at most {_fmt(MAX_SAMPLE_RATE_HZ)} Hz (a position loop sampled "
                       f"faster gains nothing and makes the discrete design ill-conditioned), got "
                       f"{_fmt(d['sample_rate'])}")
    f_lim = _num_field(ctx, d, path, "torque_limit")
    v_lim = _num_field(ctx, d, path, "velocity_limit")
    h = _num_field(ctx, d, path, "time_constant")
    if not h * fs >= 1.0 - 1e-12:
        raise ctx.fail(f"{path}.time_constant",
                       f"must be at least one sample period (1/sample_rate = {_fmt(1.0 / fs)} s), "
                       f"got {_fmt(d['time_constant'])}")
    pid = None
    if _opt(d, "pid") is not None:
        pp = f"{path}.pid"
        g = _mapping(ctx, d["pid"], pp, SCHEMA[pp], required=("kp", "ki", "kd"))
        pid = PIDGains(kp=_num_field(ctx, g, pp, "kp"), ki=_num_field(ctx, g, pp, "ki"),
                       kd=_num_field(ctx, g, pp, "kd"))
    ks = _num_field(ctx, d, path, "strain_gain", None)
    delay = 1
    if _opt(d, "delay_samples") is not None:
        v = d["delay_samples"]
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 100:
            raise ctx.fail(f"{path}.delay_samples", f"must be an integer number of samples in "
                                                    f"[0, 100], got {_fmt(v)}")
        delay = int(v)
    fd = _num_field(ctx, d, path, "derivative_filter_hz", None)
    if fd is not None and not fd < 0.5 * fs:
        raise ctx.fail(f"{path}.derivative_filter_hz", f"must be below the Nyquist frequency "
                                                       f"({_fmt(0.5 * fs)} Hz), got {_fmt(d['derivative_filter_hz'])}")
    ks_unit = "strain"
    if _opt(d, "strain_gain_unit") is not None:
        from fltune.strain_signal import SIGNAL_UNITS
        ks_unit = _choice(ctx, d["strain_gain_unit"], f"{path}.strain_gain_unit", SIGNAL_UNITS)
    return ControllerSpec(sample_rate_hz=fs, torque_limit_nm=f_lim, velocity_limit_rad_s=v_lim,
                          time_constant_s=h, pid=pid, strain_gain=ks, delay_samples=delay,
                          derivative_filter_hz=fd, strain_gain_unit=ks_unit)


_MAX_FREE_DEPTH = 32


def _plain_copy(ctx: _Ctx, value: Any, path: str) -> Any:
    """Deep copy of a free YAML value (requirements); keys must be strings."""
    if path.count(".") + path.count("[") > _MAX_FREE_DEPTH:   # cyclic or absurdly nested data
        raise ctx.fail(path, f"nests deeper than {_MAX_FREE_DEPTH} levels (or refers to itself)")
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ctx.fail(f"{path}.{k}", f"keys must be strings, got {_fmt(k)}")
            out[k] = _plain_copy(ctx, v, f"{path}.{k}")
        return out
    if isinstance(value, (list, tuple)):
        return [_plain_copy(ctx, v, f"{path}[{i}]") for i, v in enumerate(value)]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise ctx.fail(path, f"must be plain YAML data (numbers, strings, lists, mappings), "
                         f"got {_fmt(value)}")


def _finite_positive(*values: float) -> bool:
    return all(math.isfinite(v) and v > 0 for v in values)


def static_tip_sag_m(link: Link, payload_mass_kg: float, gravity_m_s2: float) -> float:
    """Magnitude of the static tip deflection of the horizontal clamped link under gravity, m.

    ``|w_L| = q L^4 / (8 EI) + P L^3 / (3 EI)`` with ``q = rho A g`` and ``P = M g``
    (beam-reference.md, statics; the paper's eq. 13-14 at theta = 0).
    """
    L, ei = link.length_m, link.bending_stiffness_n_m2
    q = link.mass_per_length_kg_m * gravity_m_s2
    p = payload_mass_kg * gravity_m_s2
    try:
        return q * L ** 4 / (8.0 * ei) + p * L ** 3 / (3.0 * ei)
    except (OverflowError, ZeroDivisionError):
        return math.inf


def _check_derived(ctx: _Ctx, link: Link, payload: Payload, joint: Joint, gravity: float) -> None:
    """The quantities the model is built from must not overflow or underflow.

    Each field is valid on its own but products such as ``J_m N^2``, ``rho A L^3`` or the frequency
    scale ``EI / (rho A L^4)`` can leave the floating-point range for absurd inputs.
    """
    L = link.length_m
    rho_a = link.mass_per_length_kg_m
    try:
        scale = link.bending_stiffness_n_m2 / (rho_a * L ** 4)
        link_inertia = rho_a * L ** 3 / 3.0
    except (OverflowError, ZeroDivisionError):
        scale = link_inertia = math.inf
    if not _finite_positive(scale, link_inertia, L ** 2):
        raise ctx.fail("link.length", f"gives a frequency scale EI/(rho A L^4) or link inertia "
                                      f"outside the floating-point range, got {_fmt(L)}")
    try:
        reflected = joint.rotor_inertia_kg_m2 * joint.gear_ratio ** 2
    except OverflowError:
        reflected = math.inf
    if not math.isfinite(reflected):
        raise ctx.fail("joint.gear_ratio", f"gives an infinite reflected rotor inertia J_m N^2, "
                                           f"got {_fmt(joint.gear_ratio)}")
    total = joint.hub_inertia_kg_m2 + reflected + link_inertia + payload.mass_kg * L ** 2 \
        + payload.inertia_kg_m2
    if not math.isfinite(total):
        raise ctx.fail("payload.mass", f"gives an infinite rigid inertia about the joint, "
                                       f"got {_fmt(payload.mass_kg)}")
    for fld, msg in relative_problems(link_inertia, joint.hub_inertia_kg_m2 + reflected,
                                      payload.mass_kg * L ** 2 + payload.inertia_kg_m2, total,
                                      joint.viscous_friction_nm_s_rad):
        raise ctx.fail(fld, msg)
    # small-deflection (linear Euler-Bernoulli) model: gravity sag at theta = 0 with the heaviest
    # payload, w_L = q L^4/(8 EI) + P L^3/(3 EI) (beam-reference.md, statics), must stay small
    m_max = payload.mass_range_kg[1] if payload.mass_range_kg is not None else payload.mass_kg
    sag = static_tip_sag_m(link, m_max, gravity)
    if not sag <= SAG_LIMIT_FRACTION * L:
        raise ctx.fail("link.section",
                       f"must be stiff enough for the small-deflection model (gravity sag of the tip "
                       f"<= {SAG_LIMIT_FRACTION:g} * link.length = {_fmt(SAG_LIMIT_FRACTION * L)} m "
                       f"with payload {_fmt(m_max)} kg; or gravity 0 for a horizontal arm), "
                       f"got a sag of {sag:.4g} m")


def robot_from_dict(data: dict[str, Any], source: str = "<dict>") -> Robot:
    """Validate a parsed robot description and build a :class:`Robot`.

    Parameters
    ----------
    data : dict
        The parsed YAML mapping (schema in ``docs/robot-description.md``). Plain numbers are SI;
        numeric fields also accept unit strings (``"12 mm"``, ``"70 GPa"``).
    source : str
        File name used in messages.

    Returns
    -------
    Robot

    Raises
    ------
    InputError
        One line ``SOURCE: dotted.field: what was expected, got VALUE`` for the first bad field.
    """
    ctx = _Ctx(source)
    if (isinstance(data, dict) and "link" not in data
            and {"schema", "modes", "input_hash", "robot"} & set(data)):
        raise InputError("expected a robot description (a link section, no schema key), got a "
                         f"{data.get('schema', 'model')!r} file; pass the robot YAML "
                         "(e.g. recipes/paper-al-beam.yaml)", field="schema", source=source)
    d = _mapping(ctx, data, "", SCHEMA[""], required=("link", "strain_gauge", "controller"),
                 what=" at the top level")
    name = _string(ctx, d["name"], "name") if _opt(d, "name") is not None else None
    desc = _string(ctx, d["description"], "description") if _opt(d, "description") is not None \
        else None
    link = _read_link(ctx, d["link"])
    payload = _read_payload(ctx, _opt(d, "payload"))
    joint = _read_joint(ctx, _opt(d, "joint"))
    gauge = _read_gauge(ctx, d["strain_gauge"], link.length_m)
    gravity = _num_field(ctx, d, "", "gravity", 9.81)
    boundary = "clamped"
    if _opt(d, "boundary") is not None:
        boundary = _choice(ctx, d["boundary"], "boundary", BOUNDARIES)
    controller = _read_controller(ctx, d["controller"])
    if controller.torque_limit_nm > joint.peak_torque_nm:
        raise ctx.fail("controller.torque_limit",
                       f"must not exceed joint.peak_torque ({_fmt(joint.peak_torque_nm)} N m), "
                       f"got {_fmt(d['controller']['torque_limit'])}")
    # V above joint.max_speed is allowed here: `fltune design` warns with the numbers (the
    # velocity bound then never acts before the motor's own limit).
    _check_derived(ctx, link, payload, joint, gravity)
    req = {}
    if _opt(d, "requirements") is not None:
        if not isinstance(d["requirements"], dict):
            raise ctx.fail("requirements", f"must be a mapping, got {_fmt(d['requirements'])}")
        req = _plain_copy(ctx, d["requirements"], "requirements")
    robot = Robot(link=link, payload=payload, joint=joint, strain_gauge=gauge,
                  controller=controller, gravity_m_s2=gravity, boundary=boundary,
                  requirements=req, name=name, source=source, description=desc)
    if _opt(d, "uncertainty") is not None:      # issue 12: fltune.uncertainty
        import dataclasses
        from fltune.uncertainty import read_uncertainty
        robot = dataclasses.replace(robot, uncertainty=read_uncertainty(d["uncertainty"], robot, ctx.fail))
    return robot


def load_robot(path) -> Robot:
    """Read and validate a robot YAML file. Raises InputError (one line, field named).

    Parameters
    ----------
    path : str or os.PathLike
        The robot file.
    """
    from fltune.fileio import read_yaml_with_nulls
    from fltune.yamlsafe import note_explicit_nulls
    data, nulls = read_yaml_with_nulls(path)
    robot = robot_from_dict(data, str(path))
    note_explicit_nulls(str(path), nulls, "the default applies (under requirements: the "
                                          "requirement is disabled)")
    return robot


# ----------------------------------------------------------------------------------------------
# serialisation
# ----------------------------------------------------------------------------------------------

def _robot_to_dict(r: Robot) -> dict[str, Any]:
    import copy
    s = r.link.section
    if s.shape == "rectangle":
        sec = {"shape": "rectangle", "width": float(s.width_m), "thickness": float(s.thickness_m)}
    elif s.shape == "tube":
        sec = {"shape": "tube", "outer_diameter": float(s.outer_diameter_m),
               "wall_thickness": float(s.wall_thickness_m)}
    else:
        sec = {"shape": "explicit", "area": float(s.area_m2),
               "second_moment": float(s.second_moment_m4), "outer_fiber": float(s.outer_fiber_m)}
    link: dict[str, Any] = {"length": float(r.link.length_m)}
    if r.link.material is not None:
        link["material"] = r.link.material
    link.update({"youngs_modulus": float(r.link.youngs_modulus_pa),
                 "density": float(r.link.density_kg_m3), "section": sec,
                 "damping_ratio": [float(x) for x in r.link.damping_ratio]})
    p = r.payload
    payload: dict[str, Any] = {"mass": float(p.mass_kg), "inertia": float(p.inertia_kg_m2)}
    if p.mass_range_kg is not None:
        payload["mass_range"] = [float(p.mass_range_kg[0]), float(p.mass_range_kg[1])]
    j = r.joint
    joint: dict[str, Any] = {
        "hub_inertia": float(j.hub_inertia_kg_m2), "rotor_inertia": float(j.rotor_inertia_kg_m2),
        "gear_ratio": float(j.gear_ratio), "peak_torque": float(j.peak_torque_nm),
        "max_speed": float(j.max_speed_rad_s), "viscous_friction": float(j.viscous_friction_nm_s_rad),
        "coulomb_friction": float(j.coulomb_friction_nm)}
    if j.encoder_counts is not None:
        joint["encoder_counts"] = int(j.encoder_counts)
    if j.torque_constant_nm_a is not None:
        joint["torque_constant"] = float(j.torque_constant_nm_a)
    joint["range"] = [float(j.range_rad[0]), float(j.range_rad[1])]
    for key, attr in (("supply_voltage", "supply_voltage_v"), ("resistance", "resistance_ohm"),
                      ("current_loop_bandwidth_hz", "current_loop_bandwidth_hz"),
                      ("static_friction", "static_friction_nm"),
                      ("stribeck_velocity", "stribeck_velocity_rad_s"), ("backlash_rad", "backlash_rad"),
                      ("end_stop_stiffness", "end_stop_stiffness_nm_rad"),
                      ("end_stop_damping", "end_stop_damping_nm_s_rad")):
        if getattr(j, attr) is not None:
            joint[key] = float(getattr(j, attr))
    g = r.strain_gauge
    gauge = {"position": float(g.position_m), "gauge_factor": float(g.gauge_factor),
             "bridge": g.bridge}
    if getattr(g, "signal", None) is not None:
        gauge = {"position": float(g.position_m), "signal": g.signal.to_dict()}
    c = r.controller
    ctrl: dict[str, Any] = {"sample_rate": float(c.sample_rate_hz),
                            "torque_limit": float(c.torque_limit_nm),
                            "velocity_limit": float(c.velocity_limit_rad_s),
                            "time_constant": float(c.time_constant_s)}
    if c.pid is not None:
        ctrl["pid"] = {"kp": float(c.pid.kp), "ki": float(c.pid.ki), "kd": float(c.pid.kd)}
    if c.strain_gain is not None:
        ctrl["strain_gain"] = float(c.strain_gain)
    if c.delay_samples != 1:     # the default is left out (model input hashes stay as before)
        ctrl["delay_samples"] = int(c.delay_samples)
    if c.derivative_filter_hz is not None:
        ctrl["derivative_filter_hz"] = float(c.derivative_filter_hz)
    if getattr(c, "strain_gain_unit", "strain") != "strain":
        ctrl["strain_gain_unit"] = c.strain_gain_unit
    out: dict[str, Any] = {}
    if r.name is not None:
        out["name"] = r.name
    if r.description is not None:
        out["description"] = r.description
    out.update({"link": link, "payload": payload, "joint": joint, "strain_gauge": gauge,
                "gravity": float(r.gravity_m_s2), "boundary": r.boundary, "controller": ctrl,
                "requirements": copy.deepcopy(dict(r.requirements))})
    if getattr(r, "uncertainty", None) is not None:   # only when given: model input hashes stay
        from fltune.uncertainty import uncertainty_to_dict
        out["uncertainty"] = uncertainty_to_dict(r.uncertainty)
    return out
