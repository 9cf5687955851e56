"""Global checks of a design: actuator headroom, recovery (H), deceleration budget, rigid coupling."""

from __future__ import annotations

import math

import numpy as np

from fltune.joint_gains import coupling_velocity_peak_ratio

__all__ = ["recovery_deceleration_budget", "global_checks"]


def recovery_deceleration_budget(velocity_limit: float, time_constant: float, torque_limit: float,
                                 gravity_torque: float, inertia: float,
                                 max_error_rad: float) -> tuple[float, float, float]:
    """Deceleration the sliding-mode recovery asks for versus what the torque limit provides.

    On the (velocity-bounded) sliding manifold of eqs. 6-7 the proxy approaches the reference at
    ``min(V, e/H)`` and then exponentially with time constant H; a joint that follows it must
    decelerate at up to ``min(V, e_max/H)/H``. The torque limit F, less the largest gravity torque,
    gives at most ``(F - tau_g)/J`` (rigid joint, friction neglected: it only helps). When the need
    exceeds the budget the joint cannot stay with the proxy and overshoots after a large error
    (the overdamped recovery of PSMC is lost). An estimate, not a certificate.

    Parameters
    ----------
    velocity_limit : float
        V, rad/s (inf for PSMC).
    time_constant : float
        H, s.
    torque_limit : float
        F, N m.
    gravity_torque : float
        Largest rigid gravity torque c (tau_gc = c cos theta), N m.
    inertia : float
        Rigid joint inertia J, kg m^2.
    max_error_rad : float
        Largest error to recover from (the joint range), rad.

    Returns
    -------
    needed_rad_s2, available_rad_s2, h_min_s : float
        The deceleration needed, the one available, and the smallest H that meets the budget
        (``min(V/a, sqrt(e_max/a))`` with ``a`` the available deceleration).

    Examples
    --------
    >>> recovery_deceleration_budget(3.0, 0.1, 7.9, 0.0, 0.1, 6.0)[:2]
    (30.0, 79.0)
    """
    need = min(velocity_limit, max_error_rad / time_constant) / time_constant
    have = max(torque_limit - gravity_torque, 0.0) / inertia
    if have <= 0.0:
        return need, have, math.inf
    return need, have, min(velocity_limit / have, math.sqrt(max_error_rad / have))



def global_checks(model, ps, g, md, F: float, V: float, H: float) -> tuple[dict, list]:
    """Headroom, recovery and coupling figures (``checks`` of PARAMS) and their warnings."""
    robot = model.robot
    pds, i_nom = ps.plants, ps.i_nom
    kp, ki, kd = g.kp, g.ki, g.kd
    joints_c = md.joints_c
    f1 = md.f1_hz
    warnings: list = []
    joint = robot.joint
    grav = float(model.rigid.gravity_torque_nm)
    peak = float(joint.peak_torque_nm)
    # an unlimited actuator (.inf in the robot file) has infinite headroom, even against V = inf
    # (inf - inf would write NaN into the parameter file)
    vmax = float(joint.max_speed_rad_s)
    checks = {"torque_headroom_nm": math.inf if peak == math.inf else peak - grav - F,
              "velocity_headroom_rad_s": math.inf if vmax == math.inf else vmax - V}
    if F > peak - grav:
        warnings.append(f"torque_limit F = {F:g} N m exceeds the actuator peak {peak:g} N m minus the "
                        f"largest gravity torque {grav:.4g} N m (= {peak - grav:.4g} N m): the actuator "
                        f"clamp, not the proxy, will limit the torque near the horizontal")
    if V > float(joint.max_speed_rad_s):
        warnings.append(f"velocity_limit V = {V:g} rad/s exceeds the motor's max speed "
                        f"{joint.max_speed_rad_s:g} rad/s: lower controller.velocity_limit")
    # H: errors below V*H recover exponentially (time constant H), larger ones at speed V
    pj = joints_c[i_nom].poles()
    slow = np.abs(pj[(np.abs(pj) > 1e-9)])
    w_joint = float(np.min(slow)) if slow.size else math.nan
    checks.update({"linear_recovery_range_rad": V * H, "recovery_time_constant_s": H,
                   "recovery_time_1rad_s": (max(1.0 - V * H, 0.0) / V + 4 * H)})
    w_rigid = math.sqrt(kp / pds[i_nom].inertia)
    checks["joint_natural_frequency_hz"] = w_rigid / (2 * math.pi)
    if H * w_rigid < 1.0:
        warnings.append(f"time_constant H = {H:g} s is shorter than the PID loop's time scale "
                        f"1/sqrt(kp/J) = {1 / w_rigid:.3g} s: the proxy recovers faster than the joint can "
                        f"follow; raise H")
    if 4 * H > 2.0:
        warnings.append(f"time_constant H = {H:g} s implies a slow recovery (~{4 * H:.3g} s to settle "
                        "after a large error)")
    a_need, a_have, h_min = recovery_deceleration_budget(
        V, H, F, grav, pds[i_nom].inertia, float(joint.range_rad[1] - joint.range_rad[0]))
    checks.update({"recovery_deceleration_needed_rad_s2": a_need,
                   "recovery_deceleration_available_rad_s2": a_have,
                   "time_constant_min_s": h_min})
    if a_need > a_have:
        fix = f"raise H to >= {h_min:.3g} s"
        if math.isfinite(V):
            fix += f" or lower V to <= {a_have * H:.3g} rad/s"
        warnings.append(f"recovery deceleration budget exceeded: on the sliding manifold the joint must "
                        f"decelerate at up to min(V, e/H)/H = {a_need:.4g} rad/s^2 (errors up to the joint "
                        f"range), the torque limit gives (F - tau_g)/J = {a_have:.4g} rad/s^2: expect "
                        f"overshoot after large errors instead of PSMC's overdamped recovery; {fix}")
    ratio = coupling_velocity_peak_ratio(pds[i_nom].inertia, pds[i_nom].viscous, kp, ki, kd)
    checks["joint_speed_peak_ratio_rigid"] = ratio
    # the proxy bound that would keep the (rigid) joint itself within the requested V
    checks["velocity_limit_for_joint_bound_rad_s"] = V / ratio if ratio > 1.0 else V
    if math.isfinite(V) and ratio > 1.05:
        warnings.append(f"the PID coupling overshoots the proxy's velocity: for a proxy velocity step "
                        f"to V the rigid joint peaks at {ratio:.3g} V = {ratio * V:.3g} rad/s (rigid "
                        f"model, J = {pds[i_nom].inertia:.4g} kg m^2); the bound V holds for the proxy, "
                        f"not the joint. Raise kd (--pid auto chooses gains that hold V), or lower V to "
                        f"{V / ratio:.3g} rad/s for a joint-speed bound of {V:g} rad/s")
    if f1 and w_rigid / (2 * math.pi) > min(f1) / 2:
        i1 = min(range(len(f1)), key=f1.__getitem__)   # the payload of the lowest first mode (named)
        warnings.append(f"joint bandwidth ~{w_rigid / (2 * math.pi):.3g} Hz is not well below the first "
                        f"flexible mode {f1[i1]:.3g} Hz at payload {pds[i1].payload_mass:g} kg, the lowest "
                        f"over payload.mass_range (want a factor >= 2)")

    return checks, warnings
