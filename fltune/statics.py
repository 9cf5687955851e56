"""Quasi-static gravity deflection of the link and the joint offset map (eqs. 13-15).

Conventions (``fltune.robot``): ``theta`` from the horizontal, counter-clockwise positive, gravity
along -y; ``w(x)`` in the frame rotating with the hub, positive towards increasing theta; strain
``eps = (h/2) w''(x_s)``. At ``theta = 0`` gravity bends the link down: ``w < 0``, ``w'' < 0``,
``eps < 0``.

The link is clamped at the hub at angle theta. The load normal to the link is
``q = rhoA g cos(theta)`` (per length, towards -w) plus the payload force ``P = M g cos(theta)`` at
the tip. The bending moment of eq. 14 is ``M_b(x) = -(q (L - x)^2 / 2 + P (L - x))`` and eq. 13
``w'' = M_b / EI`` integrated twice with ``w(0) = w'(0) = 0`` gives

    w(x)  = -[ q x^2 (6 L^2 - 4 L x + x^2) / (24 EI) + P x^2 (3 L - x) / (6 EI) ]
    w'(x) = -[ q (3 L^2 x - 3 L x^2 + x^3) / (6 EI) + P (2 L x - x^2) / (2 EI) ]

so ``w_L(theta) = w_L(0) cos(theta)``. Small deflections: no axial foreshortening, the axial
component of gravity is ignored (it only stretches the link).

Joint offset (eq. 15): the deflected tip sits, in the rotating frame, at ``(L, w_L(theta))``, i.e.
at polar angle ``theta + atan(w_L(theta) / L)``. The exact offset ``theta_e`` for a commanded tip
angle ``theta_d`` solves

    F(e) = e + atan(w_L(0) cos(theta_d + e) / L) = 0,      theta_tilde_d = theta_d + theta_e,

solved by Newton (fixed-point fallback). First order: ``theta_e ~ c cos(theta_d)`` with
``c = -atan(w_L(0) / L)``; the difference is ``c^2 sin(theta_d) cos(theta_d) + O(c^3)`` (at most
``c^2 / 2``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "StaticBeam", "static_deflection", "static_slope", "static_curvature", "bending_moment",
    "tip_deflection", "tip_slope", "static_strain", "joint_offset", "first_order_coefficient",
    "offset_table", "modal_static_coordinates", "modal_static_deflection", "TABLE_POINTS",
]

TABLE_POINTS = 73  # 5 degree steps over a full turn


@dataclass(frozen=True)
class StaticBeam:
    """Data of the static problem (SI).

    Parameters
    ----------
    length_m, ei_n_m2, rho_a_kg_m : float
        L (m), EI (N m^2), rhoA (kg/m).
    tip_mass_kg : float
        Payload mass M at the tip, kg.
    gravity_m_s2 : float
        g, m/s^2 (0: horizontal arm).
    """

    length_m: float
    ei_n_m2: float
    rho_a_kg_m: float
    tip_mass_kg: float
    gravity_m_s2: float

    @classmethod
    def from_robot(cls, robot) -> "StaticBeam":
        link = robot.link
        return cls(float(link.length_m), float(link.bending_stiffness_n_m2),
                   float(link.mass_per_length_kg_m), float(robot.payload.mass_kg),
                   float(robot.gravity_m_s2))

    def loads(self, theta: float = 0.0) -> tuple[float, float]:
        """(q, P): distributed load (N/m) and tip force (N) normal to the link, towards -w."""
        c = math.cos(theta)
        return self.rho_a_kg_m * self.gravity_m_s2 * c, self.tip_mass_kg * self.gravity_m_s2 * c


def bending_moment(beam: StaticBeam, x, theta: float = 0.0) -> np.ndarray:
    """Internal bending moment ``M_b(x)`` of eq. 14, N m (negative at theta = 0).

    Eq. 14 with ``F_g = rhoA g L`` and ``F_PL = M g``:
    ``-(F_g L/2 + F_PL L) cos + (F_g + F_PL) x cos - F_g x^2/(2L) cos``.
    """
    x = np.asarray(x, dtype=float)
    L = beam.length_m
    fg = beam.rho_a_kg_m * beam.gravity_m_s2 * L
    fpl = beam.tip_mass_kg * beam.gravity_m_s2
    c = math.cos(theta)
    return (-(fg * L / 2 + fpl * L) + (fg + fpl) * x - fg * x ** 2 / (2 * L)) * c + 0.0


def static_deflection(beam: StaticBeam, x, theta: float = 0.0) -> np.ndarray:
    """Static deflection ``w(x; theta)``, m (closed-form double integral of eq. 13)."""
    x = np.asarray(x, dtype=float)
    q, p = beam.loads(theta)
    L, EI = beam.length_m, beam.ei_n_m2
    return 0.0 - (q * x ** 2 * (6 * L ** 2 - 4 * L * x + x ** 2) / (24 * EI)
                  + p * x ** 2 * (3 * L - x) / (6 * EI))  # (0.0 - ...: no -0.0 at g = 0)


def static_slope(beam: StaticBeam, x, theta: float = 0.0) -> np.ndarray:
    """Static slope ``w'(x; theta)``, rad."""
    x = np.asarray(x, dtype=float)
    q, p = beam.loads(theta)
    L, EI = beam.length_m, beam.ei_n_m2
    return 0.0 - (q * (3 * L ** 2 * x - 3 * L * x ** 2 + x ** 3) / (6 * EI)
                  + p * (2 * L * x - x ** 2) / (2 * EI))


def static_curvature(beam: StaticBeam, x, theta: float = 0.0) -> np.ndarray:
    """Static curvature ``w''(x; theta) = M_b(x) / EI`` (eq. 13), 1/m."""
    return bending_moment(beam, x, theta) / beam.ei_n_m2


def tip_deflection(beam: StaticBeam, theta: float = 0.0) -> float:
    """``w_L(theta) = -(q L^4 / (8 EI) + P L^3 / (3 EI))``, m (signed)."""
    return float(static_deflection(beam, beam.length_m, theta))


def tip_slope(beam: StaticBeam, theta: float = 0.0) -> float:
    """``w'_L(theta) = -(q L^3 / (6 EI) + P L^2 / (2 EI))``, rad (signed)."""
    return float(static_slope(beam, beam.length_m, theta))


def static_strain(beam: StaticBeam, position_m: float, outer_fiber_m: float,
                  theta: float = 0.0) -> float:
    """Static surface strain at the gauge ``eps = (h/2) w''(x_s)`` (m/m, negative at theta = 0)."""
    return float(outer_fiber_m * static_curvature(beam, position_m, theta))


def first_order_coefficient(tip_deflection_0_m: float, length_m: float) -> float:
    """``c = -atan(w_L(0) / L)`` of the first-order map ``theta_e ~ c cos(theta_d)``, rad."""
    return 0.0 - math.atan(tip_deflection_0_m / length_m)


def joint_offset(theta_d, tip_deflection_0_m: float, length_m: float, tol: float = 1e-14,
                 max_iter: int = 50) -> np.ndarray:
    """Exact joint offset ``theta_e(theta_d)`` putting the deflected tip on the commanded ray.

    Solves ``e + atan(w_L(0) cos(theta_d + e) / L) = 0`` by Newton from the first-order guess;
    entries that have not converged fall back to the fixed point ``e <- -atan(a cos(theta_d + e))``
    (a contraction for ``|w_L(0)| < L``).

    Parameters
    ----------
    theta_d : float or array
        Commanded tip angle from the horizontal, rad.
    tip_deflection_0_m : float
        Signed static tip deflection at theta = 0, m.
    length_m : float
        Link length, m.

    Returns
    -------
    ndarray (0-d for a scalar input)
        theta_e, rad (positive when gravity pulls the tip down).

    Raises
    ------
    ValueError
        If ``|w_L(0)| >= L`` (no small-deflection solution) or the iteration fails.
    """
    a = tip_deflection_0_m / length_m
    if not abs(a) < 1.0:
        raise ValueError(f"static tip deflection {tip_deflection_0_m} m is not small against "
                         f"the link length {length_m} m")
    td = np.asarray(theta_d, dtype=float)
    e = -np.arctan(a * np.cos(td))
    done = np.zeros(td.shape, dtype=bool)
    for _ in range(max_iter):
        arg = a * np.cos(td + e)
        f = e + np.arctan(arg)
        fp = 1.0 - a * np.sin(td + e) / (1.0 + arg ** 2)
        step = f / fp
        e = np.where(done, e, e - step)
        done = done | (np.abs(step) <= tol * (1.0 + np.abs(e)))
        if np.all(done):
            break
    if not np.all(done):  # pragma: no cover - Newton converges for |a| < 1; kept as a fallback
        for _ in range(10000):
            e_new = np.where(done, e, -np.arctan(a * np.cos(td + e)))
            if np.all(np.abs(e_new - e) <= tol):
                e = e_new
                break
            e = e_new
        else:
            raise ValueError("joint offset iteration did not converge")
    return e + 0.0


def offset_table(tip_deflection_0_m: float, length_m: float, theta_range_rad=(-math.pi, math.pi),
                 n_points: int = TABLE_POINTS):
    """Sampled exact offset map over the joint range.

    Returns
    -------
    theta, offset : ndarray
        ``n_points`` equally spaced commanded angles over ``theta_range_rad`` (ends included) and
        theta_e at each, rad.
    """
    lo, hi = (float(v) for v in theta_range_rad)
    theta = np.linspace(lo, hi, int(n_points))
    return theta, joint_offset(theta, tip_deflection_0_m, length_m)


def modal_static_coordinates(omegas, gravity_load_factors, gravity_m_s2: float,
                             theta: float = 0.0) -> np.ndarray:
    """Static modal coordinates ``eta_j = -g cos(theta) k_stat_j / omega_j^2``, sqrt(kg) m.

    The gravity generalised force on mode j is ``-g cos(theta) (int rhoA phi_j + M phi_j(L))``
    and the modal stiffness is ``omega_j^2`` (mass-normalised shapes).
    """
    om = np.asarray(omegas, dtype=float)
    k = np.asarray(gravity_load_factors, dtype=float)
    return 0.0 - gravity_m_s2 * math.cos(theta) * k / om ** 2


def modal_static_deflection(modes, x, gravity_m_s2: float, theta: float = 0.0,
                            derivative: int = 0) -> np.ndarray:
    """Static deflection (or its ``derivative``) through the modes: ``sum_j eta_j phi_j(x)``.

    ``modes`` need ``omega_rad_s``, ``gravity_load_factor`` and ``shape/slope/curvature``.
    Converges to :func:`static_deflection` as the number of clamped-payload modes grows.
    """
    eta = modal_static_coordinates([m.omega_rad_s for m in modes],
                                   [m.gravity_load_factor for m in modes], gravity_m_s2, theta)
    fn = ("shape", "slope", "curvature")[derivative]
    return sum(e * getattr(m, fn)(x) for e, m in zip(eta, modes))
