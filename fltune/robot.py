"""The robot description: schema, defaults, validation, built-in materials.

STUB WRITTEN BY THE LEAD: the dataclasses below are the contract other modules code against.
The loader/validator (``load_robot``, ``robot_from_dict``, ``Robot.to_dict``) is being filled in.

Conventions (SI inside, everywhere):
- ``theta`` is the joint angle from the horizontal, positive counter-clockwise; gravity acts along -y.
- ``w(x)`` is the link's transverse deflection in the frame rotating with the hub, positive in the
  direction of increasing theta.
- strain ``eps = (h/2) * w''(x_s)`` (dimensionless, m/m): the surface strain on the face at -h/2
  (compression under a positive-curvature bend). Under gravity at theta = 0 it is negative.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "Section", "Link", "Payload", "Joint", "StrainGauge", "ControllerSpec", "PIDGains", "Robot",
    "MATERIALS", "load_robot", "robot_from_dict",
]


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

    @property
    def reflected_rotor_inertia_kg_m2(self) -> float:
        return self.rotor_inertia_kg_m2 * self.gear_ratio ** 2

    @property
    def encoder_resolution_rad(self) -> float | None:
        """Joint-side angle per encoder count, rad (None when no encoder is given)."""
        import math
        if not self.encoder_counts:
            return None
        return 2.0 * math.pi / (self.encoder_counts * self.gear_ratio)


@dataclass(frozen=True)
class StrainGauge:
    position_m: float                 # from the hub along the link
    gauge_factor: float = 2.0
    bridge: str = "quarter"           # "quarter" | "half" | "full"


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


@dataclass(frozen=True)
class Robot:
    link: Link
    payload: Payload
    joint: Joint
    strain_gauge: StrainGauge
    controller: ControllerSpec
    gravity_m_s2: float = 9.81
    boundary: str = "clamped"         # "clamped" | "pinned-hub"
    requirements: dict[str, Any] = field(default_factory=dict)
    name: str | None = None
    source: str | None = None         # file it was loaded from (for messages)

    def with_payload_mass(self, mass_kg: float) -> "Robot":
        """Copy with another payload mass (for payload-range sweeps)."""
        import dataclasses
        return dataclasses.replace(self, payload=dataclasses.replace(self.payload, mass_kg=mass_kg))

    def to_dict(self) -> dict[str, Any]:
        """Normalised description in the file's own schema (plain SI numbers), reloadable."""
        raise NotImplementedError


MATERIALS: dict[str, dict[str, float]] = {}


def robot_from_dict(data: dict[str, Any], source: str = "<dict>") -> Robot:
    """Validate a parsed robot description and build a :class:`Robot`. Raises InputError."""
    raise NotImplementedError


def load_robot(path) -> Robot:
    """Read and validate a robot YAML file. Raises InputError (one line, field named)."""
    raise NotImplementedError
