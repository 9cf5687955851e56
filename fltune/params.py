"""The runtime parameter set of the FL-VB-PSMC family: what design produces, what controllers,
verify and export consume.

STUB WRITTEN BY THE LEAD: the dataclass is the contract. ``from_design_dict`` (PARAMS.yaml, the design
issue's output) and ``from_robot`` (robot file's ``controller`` section, before design exists) are
being filled in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["ControllerParams"]


@dataclass(frozen=True)
class ControllerParams:
    """Every constant one discrete-time controller step needs (see discrete-controllers notes).

    Attributes
    ----------
    sample_rate_hz : control rate, Hz (sample period T = 1/sample_rate_hz).
    kp, ki, kd : PID virtual-coupling gains, N m/rad, N m/(rad s), N m s/rad (eq. 8).
    torque_limit_nm : F, the sliding-mode torque limit (the paper's T, eq. 5), N m. ``inf`` allowed.
    velocity_limit_rad_s : V, proxy velocity bound (eq. 6), rad/s. ``inf`` gives PSMC.
    time_constant_s : H, sliding-manifold time constant (eq. 7), s.
    strain_gain : K_s, (rad/s) per unit strain (eq. 32). 0 switches strain feedback off.
    filter_sos : band-pass second-order sections, scipy order, shape (n, 6) rows [b0 b1 b2 1 a1 a2].
    deflection_mode : "table" (linear interpolation of the table), "first-order" (c cos theta_d), "off".
    deflection_coefficient_rad : c in theta_e ~ c cos(theta_d) (eq. 15 first-order form), rad.
    deflection_table_theta_rad, deflection_table_offset_rad : sampled exact offset map theta_e(theta_d).
    gravity_compensation_nm : coefficient c of tau_gc = c cos(theta), N m (0 switches it off).
    actuator_peak_torque_nm : final clamp on the output torque, N m.
    """
    sample_rate_hz: float
    kp: float
    ki: float
    kd: float
    torque_limit_nm: float
    velocity_limit_rad_s: float
    time_constant_s: float
    strain_gain: float = 0.0
    filter_sos: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    deflection_mode: str = "off"
    deflection_coefficient_rad: float = 0.0
    deflection_table_theta_rad: tuple[float, ...] = ()
    deflection_table_offset_rad: tuple[float, ...] = ()
    gravity_compensation_nm: float = 0.0
    actuator_peak_torque_nm: float = math.inf

    @property
    def sample_period_s(self) -> float:
        return 1.0 / self.sample_rate_hz

    def replace(self, **changes) -> "ControllerParams":
        return replace(self, **changes)
