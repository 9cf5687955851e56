"""Test helpers for the simulator tests (no tests here): an independent cantilever model fixture
(closed-form clamped / tip-mass modes, numerically normalised) and stand-in controllers.

The fixture builds ``fltune.model.Model`` objects from ``fltune.robot`` dataclasses without
``fltune.model.build_model`` so the simulator is tested on modes it did not compute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from fltune.model import GravityDeflection, Mode, Model, RigidBody
from fltune.robot import ControllerSpec, Joint, Link, Payload, Robot, Section, StrainGauge


def _freq_eq(lam, mu):
    # clamped, tip mass (beam-reference.md), divided by cosh(lam) to stay finite
    c, s, ch, sh = math.cos(lam), math.sin(lam), math.cosh(lam), math.sinh(lam)
    return (1.0 + c * ch + mu * lam * (c * sh - s * ch)) / ch


def clamped_tip_mass_lambdas(mu: float, n: int) -> list[float]:
    grid = np.linspace(0.3, (n + 1.5) * math.pi, 4000)
    vals = [_freq_eq(x, mu) for x in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if fa * fb < 0:
            roots.append(brentq(_freq_eq, a, b, args=(mu,), xtol=1e-14))
        if len(roots) == n:
            break
    return roots


def cantilever_model(n_modes=3, *, length=0.5, E=70e9, rho=2700.0, width=0.02, thickness=0.002,
                     payload=0.0, hub=2e-3, zeta=0.0, gravity=9.81, gauge=0.05, viscous=0.0,
                     coulomb=0.0, peak=math.inf, encoder_counts=None, sample_rate=1000.0):
    """Model of a uniform link clamped at the hub with a tip point mass (no rotary inertia)."""
    area, second = width * thickness, width * thickness ** 3 / 12.0
    rho_a, ei = rho * area, E * second
    mu = payload / (rho_a * length)
    lams = clamped_tip_mass_lambdas(mu, n_modes)
    xg, wg = np.polynomial.legendre.leggauss(200)
    xq, wq = 0.5 * length * (xg + 1), 0.5 * length * wg
    modes = []
    for j, lam in enumerate(lams):
        beta = lam / length
        sigma = (math.cos(lam) + math.cosh(lam)) / (math.sin(lam) + math.sinh(lam))
        coef = np.array([-1.0, sigma, 1.0, -sigma])
        probe = Mode(index=j, lam=lam, beta_per_m=beta, omega_rad_s=1.0, frequency_hz=1.0,
                     damping_ratio=zeta, coefficients=tuple(coef), modal_mass_kg=1.0,
                     participation=0.0, gravity_load_factor=0.0, strain_per_modal_coordinate=0.0,
                     tip_displacement_per_modal_coordinate=0.0, tip_slope_per_modal_coordinate=0.0,
                     fe_relative_difference=0.0)
        phi = probe.shape(xq)
        mm = float(np.sum(wq * rho_a * phi ** 2) + payload * probe.shape(length) ** 2)
        scale = 1.0 / math.sqrt(mm)
        if probe.shape(length) < 0:
            scale = -scale
        coef = coef * scale
        omega = lam ** 2 * math.sqrt(ei / (rho_a * length ** 4))
        m = Mode(index=j, lam=lam, beta_per_m=beta, omega_rad_s=omega, frequency_hz=omega / 2 / math.pi,
                 damping_ratio=zeta, coefficients=tuple(coef), modal_mass_kg=mm,
                 participation=0.0, gravity_load_factor=0.0, strain_per_modal_coordinate=0.0,
                 tip_displacement_per_modal_coordinate=0.0, tip_slope_per_modal_coordinate=0.0,
                 fe_relative_difference=0.0)
        m = Mode(**{**m.__dict__, "strain_per_modal_coordinate": thickness / 2 * float(m.curvature(gauge)),
                    "tip_displacement_per_modal_coordinate": float(m.shape(length)),
                    "tip_slope_per_modal_coordinate": float(m.slope(length))})
        modes.append(m)
    robot = Robot(
        link=Link(length_m=length, youngs_modulus_pa=E, density_kg_m3=rho,
                  section=Section(area_m2=area, second_moment_m4=second, outer_fiber_m=thickness / 2,
                                  shape="rectangle", width_m=width, thickness_m=thickness),
                  damping_ratio=(zeta,)),
        payload=Payload(mass_kg=payload),
        joint=Joint(hub_inertia_kg_m2=hub, peak_torque_nm=peak, viscous_friction_nm_s_rad=viscous,
                    coulomb_friction_nm=coulomb, encoder_counts=encoder_counts),
        strain_gauge=StrainGauge(position_m=gauge),
        controller=ControllerSpec(sample_rate_hz=sample_rate, torque_limit_nm=math.inf,
                                  velocity_limit_rad_s=math.inf, time_constant_s=0.1),
        gravity_m_s2=gravity)
    c = (rho_a * length / 2 + payload) * length * gravity
    rigid = RigidBody(inertia_kg_m2=hub + rho_a * length ** 3 / 3 + payload * length ** 2,
                      gravity_torque_nm=c, link_inertia_kg_m2=rho_a * length ** 3 / 3,
                      reflected_rotor_inertia_kg_m2=0.0)
    q, P = rho_a * gravity, payload * gravity
    grav = GravityDeflection(tip_deflection_m=-(q * length ** 4 / (8 * ei) + P * length ** 3 / (3 * ei)),
                             tip_slope_rad=0.0, static_strain_at_gauge=0.0, joint_offset_rad=0.0,
                             coefficient_rad=0.0, first_order_max_error_rad=0.0,
                             table_theta_rad=(), table_offset_rad=())
    return Model(robot=robot, modes=tuple(modes), rigid=rigid, gravity=grav, boundary="clamped",
                 clamped_modes=tuple(modes))


def model_for_robot(robot, n_modes=3):
    """Fixture model for a loaded Robot (tip point mass; the payload rotary inertia is ignored by the
    modes). Used only while fltune.model.build_model is unavailable: a square section of the robot's
    area with E scaled so that EI is the robot's."""
    import dataclasses
    link = robot.link
    area, second, h2 = link.section.area_m2, link.section.second_moment_m4, link.section.outer_fiber_m
    m = cantilever_model(n_modes, length=link.length_m, E=link.youngs_modulus_pa * second / (area ** 2 / 12),
                         rho=link.density_kg_m3, width=area / math.sqrt(area) , thickness=math.sqrt(area),
                         payload=robot.payload.mass_kg, gravity=robot.gravity_m_s2,
                         gauge=robot.strain_gauge.position_m)
    modes = []
    for j, md in enumerate(m.basis):
        modes.append(dataclasses.replace(
            md, damping_ratio=link.damping_for_mode(j),
            strain_per_modal_coordinate=h2 * float(md.curvature(robot.strain_gauge.position_m))))
    rigid = dataclasses.replace(
        m.rigid, inertia_kg_m2=robot.joint.hub_inertia_kg_m2 + robot.joint.reflected_rotor_inertia_kg_m2
        + link.mass_per_length_kg_m * link.length_m ** 3 / 3 + robot.payload.mass_kg * link.length_m ** 2
        + robot.payload.inertia_kg_m2)
    return Model(robot=robot, modes=tuple(modes), rigid=rigid, gravity=m.gravity, boundary="clamped",
                 clamped_modes=tuple(modes))


@dataclass
class StandinParams:
    sample_rate_hz: float = 1000.0


class ConstantTorque:
    """Open-loop torque (N m), optionally a function of the sample index."""
    name = "constant-torque"

    def __init__(self, torque=0.0, sample_rate_hz=1000.0):
        self.torque = torque
        self.params = StandinParams(sample_rate_hz)
        self.signals = {}

    def reset(self, theta):
        self.k = 0

    def step(self, theta_d, theta, strain):
        u = self.torque(self.k) if callable(self.torque) else self.torque
        self.k += 1
        return float(u)


class PDStandin:
    """Torque-limited PD with rigid gravity compensation (stand-in for fltune.control)."""
    name = "pd-standin"

    def __init__(self, kp=20.0, kd=1.0, limit=2.0, gc=0.0, sample_rate_hz=1000.0):
        self.kp, self.kd, self.limit, self.gc = kp, kd, limit, gc
        self.params = StandinParams(sample_rate_hz)
        self.T = 1.0 / sample_rate_hz
        self.signals = {}

    def reset(self, theta):
        self.prev = None

    def step(self, theta_d, theta, strain):
        e = theta_d - theta
        de = 0.0 if self.prev is None else (e - self.prev) / self.T
        self.prev = e
        u = self.kp * e + self.kd * de
        u = min(max(u, -self.limit), self.limit) + self.gc * math.cos(theta)
        self.signals = {"torque_unclamped": u, "coupling_error": e}
        return u
