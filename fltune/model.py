"""The modal model: what ``fltune identify`` computes and writes, what design and sim read.

STUB WRITTEN BY THE LEAD: the dataclasses below are the contract other modules code against.
``build_model``, ``Model.to_dict`` and ``Model.from_dict`` are being filled in (modal.py, statics.py).

Mode shapes are those of the link clamped at the hub (rotating frame) with the payload mass and
rotary inertia at the tip, mass-normalised with the tip-inclusive inner product
``int rhoA phi_i phi_j dx + M phi_i(L) phi_j(L) + J phi_i'(L) phi_j'(L) = delta_ij``, sign fixed by
``phi(L) > 0``. Then the modal stiffness is ``omega_j**2`` and the joint-acceleration coupling is
``participation_j = int rhoA x phi_j dx + M L phi_j(L) + J phi_j'(L)`` (the k_dyn of eq. 12 up to the
strain gain). Modal coordinates eta_j have units sqrt(kg) m.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Mode", "RigidBody", "GravityDeflection", "Model", "build_model", "load_model",
           "MODEL_SCHEMA"]

MODEL_SCHEMA = "fltune-model/1"


@dataclass(frozen=True)
class Mode:
    """One clamped-payload mode (0-based ``index``)."""
    index: int
    lam: float                    # lambda = beta * L (dimensionless)
    beta_per_m: float             # beta = lam / L
    omega_rad_s: float
    frequency_hz: float
    damping_ratio: float
    coefficients: tuple[float, float, float, float]  # phi = C1 cos bx + C2 sin bx + C3 cosh bx + C4 sinh bx (mass-normalised)
    modal_mass_kg: float          # modal mass of the shape scaled to phi(L) = 1
    participation: float          # int rhoA x phi + M L phi(L) + J phi'(L), sqrt(kg) m
    gravity_load_factor: float    # k_stat: int rhoA phi + M phi(L), sqrt(kg)
    strain_per_modal_coordinate: float   # (h/2) phi''(x_s), 1/(sqrt(kg) m)
    tip_displacement_per_modal_coordinate: float  # phi(L)
    tip_slope_per_modal_coordinate: float         # phi'(L)
    fe_relative_difference: float  # |f_exact - f_FE| / f_exact
    pinned_hub_frequency_hz: float | None = None  # same mode with the hub free (inertia J_hub + J_m N^2)

    def shape(self, x) -> np.ndarray:
        """phi(x), mass-normalised, x in m (array or scalar)."""
        b = self.beta_per_m
        x = np.asarray(x, dtype=float)
        c1, c2, c3, c4 = self.coefficients
        return c1 * np.cos(b * x) + c2 * np.sin(b * x) + c3 * np.cosh(b * x) + c4 * np.sinh(b * x)

    def slope(self, x) -> np.ndarray:
        """phi'(x), 1/m units of shape."""
        b = self.beta_per_m
        x = np.asarray(x, dtype=float)
        c1, c2, c3, c4 = self.coefficients
        return b * (-c1 * np.sin(b * x) + c2 * np.cos(b * x) + c3 * np.sinh(b * x) + c4 * np.cosh(b * x))

    def curvature(self, x) -> np.ndarray:
        """phi''(x)."""
        b = self.beta_per_m
        x = np.asarray(x, dtype=float)
        c1, c2, c3, c4 = self.coefficients
        return b * b * (-c1 * np.cos(b * x) - c2 * np.sin(b * x) + c3 * np.cosh(b * x) + c4 * np.sinh(b * x))


@dataclass(frozen=True)
class RigidBody:
    inertia_kg_m2: float          # J_hub + J_m N^2 + rhoA L^3/3 + M L^2 + J_payload, about the joint
    gravity_torque_nm: float      # c in tau_gc = c cos(theta): (m_link L/2 + M L) g
    link_inertia_kg_m2: float
    reflected_rotor_inertia_kg_m2: float


@dataclass(frozen=True)
class GravityDeflection:
    """Quasi-static gravity deflection (eqs. 13-15), at theta = 0 unless stated."""
    tip_deflection_m: float       # signed, negative towards gravity
    tip_slope_rad: float          # signed
    static_strain_at_gauge: float # signed (see robot.py strain convention)
    joint_offset_rad: float       # exact theta_e at theta_d = 0 (tip polar angle = theta_d)
    coefficient_rad: float        # c in the first-order form theta_e ~ c cos(theta_d)
    first_order_max_error_rad: float  # max |exact - first-order| over the table range
    table_theta_rad: tuple[float, ...]
    table_offset_rad: tuple[float, ...]


@dataclass(frozen=True)
class Model:
    robot: Any                    # fltune.robot.Robot
    modes: tuple[Mode, ...]
    rigid: RigidBody
    gravity: GravityDeflection
    boundary: str                 # robot.boundary: "clamped" | "pinned-hub" (which set ``modes`` holds)
    clamped_modes: tuple[Mode, ...] = ()  # always the clamped-payload set: the assumed-mode basis
                                          # (eq. 2) used by design and sim; == modes when clamped
    hub_modes: tuple[Mode, ...] = ()      # pinned-hub (free joint) modes, always computed
    fltune_version: str = ""
    input_hash: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def basis(self) -> tuple[Mode, ...]:
        """The clamped-payload assumed-mode basis (what design and sim use)."""
        return self.clamped_modes or self.modes

    @property
    def n_modes(self) -> int:
        return len(self.modes)

    def to_dict(self) -> dict[str, Any]:
        """The model file content (schema MODEL_SCHEMA, plain Python types)."""
        raise NotImplementedError

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> "Model":
        """Rebuild from :meth:`to_dict` output (re-validates the embedded robot)."""
        raise NotImplementedError


def build_model(robot, n_modes: int = 3) -> Model:
    """Robot description -> modal model (exact EB modes, FE cross-check, statics)."""
    raise NotImplementedError


def load_model(path) -> Model:
    """Read a model file written by ``fltune identify`` (or a robot file, identified on the fly)."""
    raise NotImplementedError
