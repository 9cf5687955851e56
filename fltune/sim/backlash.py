"""Gear backlash between the motor and the link: a dead zone of width 2 beta, then the gear stiffness.

Reference: bench-models.md, "Gear backlash". With backlash the plant carries the motor-side angle
and speed (joint-side scale, ``theta_mot = theta_m / N``) as two extra states; the reflected rotor
inertia sits on the motor side, the motor torque and the joint friction act there, and the encoder
(on the motor) reads ``theta_mot``. The coupling torque on the link::

    delta = theta_mot - theta
    tau_g = k_g dz(delta) + c_g delta_dot [|delta| > beta],   dz(d) = d - beta sgn(d) for |d| > beta, else 0
"""

from __future__ import annotations

__all__ = ["gear_torque", "DEFAULT_GEAR_STIFFNESS_NM_RAD", "DEFAULT_GEAR_DAMPING_RATIO"]

#: Torsional stiffness of a small planetary gearhead at the output, N m/rad (catalogue figures of
#: 42 mm planetary heads are 1e3-1e4 N m/rad). [assumption]
DEFAULT_GEAR_STIFFNESS_NM_RAD = 5.0e3
#: Damping ratio of the motor-side inertia on the gear spring (c_g = 2 zeta sqrt(k_g J_m)).
DEFAULT_GEAR_DAMPING_RATIO = 0.1


def gear_torque(delta, delta_dot, beta, k_g, c_g):
    """Torque transmitted by the gear to the link (N m) for the angle difference ``delta`` (rad)."""
    import casadi as ca
    dz = ca.if_else(delta > beta, delta - beta, ca.if_else(delta < -beta, delta + beta, 0))
    engaged = ca.fabs(delta) > beta
    return k_g * dz + ca.if_else(engaged, c_g * delta_dot, 0)


def gear_energy(delta, beta, k_g):
    """Potential energy in the gear spring, J."""
    import casadi as ca
    dz = ca.if_else(delta > beta, delta - beta, ca.if_else(delta < -beta, delta + beta, 0))
    return 0.5 * k_g * dz ** 2
