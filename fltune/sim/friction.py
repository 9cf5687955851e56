"""Joint friction of the plant: viscous + Coulomb (today) and the Stribeck hump (optional).

Pure functions of CasADi (or float) arguments, evaluated inside the plant's ODE at every sub-step.
Reference: bench-models.md, "Friction"::

    tau_f(w) = b w + [F_c + (F_s - F_c) exp(-(w / w_s)^2)] tanh(w / eps)

``sgn`` is regularised by ``tanh(w/eps)`` (``eps`` = the plant's ``v_eps``, raised by the simulator
until the slope ``F/eps`` is resolvable by the step): under a constant torque below F_s the joint
creeps at about ``eps atanh(tau/F_s)`` instead of sticking. Without Stribeck the expression is
exactly today's ``b w + F_c tanh(w/eps)``.
"""

from __future__ import annotations

__all__ = ["friction_torque"]


def friction_torque(omega, b_visc, f_coul, v_eps, f_static=None, v_stribeck=None):
    """Friction torque opposing motion (N m) at speed ``omega`` (rad/s).

    ``f_static``/``v_stribeck`` None: viscous + regularised Coulomb (the bitwise-unchanged form).
    """
    import casadi as ca
    if f_static is None:
        return b_visc * omega + f_coul * ca.tanh(omega / v_eps)
    level = f_coul + (f_static - f_coul) * ca.exp(-(omega / v_stribeck) ** 2)
    return b_visc * omega + level * ca.tanh(omega / v_eps)
