"""End stops of the joint travel (``joint.range``): a stiff penalty spring-damper beyond each limit.

Reference: bench-models.md, "End stops"::

    beyond theta_max (pen = theta - theta_max > 0):  tau_stop = -max(0, k pen + c theta_dot)
    below  theta_min (pen = theta_min - theta > 0):  tau_stop = +max(0, k pen - c theta_dot)

The damper acts only while the stop presses, so the stop never pulls. One rigid mass J hitting at
omega_i: peak penetration ``omega_i sqrt(J/k)`` (undamped), restitution ``exp(-zeta pi/sqrt(1-zeta^2))``
with ``zeta = c / (2 sqrt(k J))`` (tests/test_sim_bench_plant.py).
"""

from __future__ import annotations

__all__ = ["end_stop_torque", "DEFAULT_END_STOP_STIFFNESS_NM_RAD", "DEFAULT_END_STOP_DAMPING_RATIO"]

#: Default stop stiffness, N m/rad: an elastomer bumper on the output flange; a 0.13 kg m^2 arm
#: arriving at 3 rad/s stops within ~0.011 rad (0.6 deg). [assumption, documented in simulator.md]
DEFAULT_END_STOP_STIFFNESS_NM_RAD = 1.0e4
#: Default damping ratio of the arm (joint-axis inertia of the plant) on the stop spring; the
#: default damping is ``2 zeta sqrt(k J)`` (restitution ~0.37 at zeta = 0.3).
DEFAULT_END_STOP_DAMPING_RATIO = 0.3


def end_stop_torque(theta, theta_dot, theta_min, theta_max, k, c):
    """Torque of the two stops on the joint (N m), 0 inside the range."""
    import casadi as ca
    pen_hi = theta - theta_max
    pen_lo = theta_min - theta
    hi = ca.if_else(pen_hi > 0, ca.fmax(0, k * pen_hi + c * theta_dot), 0)
    lo = ca.if_else(pen_lo > 0, ca.fmax(0, k * pen_lo - c * theta_dot), 0)
    return lo - hi
