"""Scenario-level metrics: one :class:`~fltune.sim.SimResult` + its :class:`ScenarioSpec` meta -> dict.

Thin assembly of the pure functions of :mod:`fltune.stages.verify.metrics`; the definitions are documented
there and in docs/verify.md. All values are plain floats (SI units named in the keys).
"""

from __future__ import annotations

import math

import numpy as np

from . import metrics as M

__all__ = ["joint_range_exceeded", "free_motion_metrics", "collision_metrics", "free_joint_speed", "human_push_metrics", "robustness_metrics",
           "final_value", "SERIES_FIELDS", "series_of"]

#: SimResult arrays kept for plots and the report.
SERIES_FIELDS = ("t", "theta", "theta_dot", "theta_d", "tip_x", "tip_y", "tip_angle", "strain",
                 "strain_true", "torque_cmd", "torque_applied", "contact_force", "external_force",
                 "proxy_angle", "v_c", "contact_force_filtered", "contact_impulse")


def series_of(res) -> dict[str, np.ndarray]:
    """The report's time series of a SimResult (float arrays)."""
    return {k: np.asarray(getattr(res, k), dtype=float) for k in SERIES_FIELDS
            if getattr(res, k, None) is not None}


def final_value(t, y, window_s: float = 0.5, t_end: float | None = None) -> float:
    """Mean of ``y`` over the last ``window_s`` before ``t_end`` (default: the end), same unit."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    te = float(t[-1]) if t_end is None else float(t_end)
    m = M.window_mask(t, te - window_s, te)
    return float(np.mean(y[m])) if m.any() else float(y[-1])


def _finite(res) -> bool:
    return bool(np.all(np.isfinite(res.theta)) and np.all(np.isfinite(res.strain_true)))


def _proxy_speed(res) -> float:
    pv = getattr(res, "signals", {}).get("proxy_velocity") if hasattr(res, "signals") else None
    return M.max_abs(pv) if pv is not None else math.nan


def joint_range_exceeded(theta, joint_range) -> float:
    """How far the joint left ``joint.range`` (rad, >= 0; 0 when it stayed inside).

    With end stops in the plant (fltune/sim/endstop.py) this is the stop's penetration: any value
    > 0 means the arm hit a stop. NaN angles are ignored (a non-finite run fails ``finite``).
    """
    lo, hi = (float(v) for v in joint_range)
    th = np.asarray(theta, dtype=float)
    return float(max(0.0, np.nanmax(th) - hi, lo - np.nanmin(th)))


def free_joint_speed(t, theta_dot, first_contact_s: float, t_release_s: float) -> float:
    """Max joint speed outside the contact phase: before the first contact and from the release on, rad/s.

    This is the speed the velocity bound V governs in the collision scenario (the approach and the
    recovery). From the first touch of the load cell to the release the joint speed is not the
    controller's: when the tip is stopped by a stiff stop, a link whose hub is light compared with
    the link pivots about a point near the tip and the hub speeds up for a few milliseconds (on the
    steel-strip recipe 2.50 rad/s, 17 ms after the impact, while the approach ran at V = 2 rad/s and
    the proxy at 2.06 rad/s). No torque-limited controller can prevent that transient, so it is
    reported (``max_joint_velocity_rad_s``) but not checked against V. Without contact the whole run
    counts.

    Parameters
    ----------
    t, theta_dot : arrays, s and rad/s.
    first_contact_s : start of the first control period with a positive contact force at a sub-step,
        s (NaN: no contact).
    t_release_s : removal of the obstacle, s.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(theta_dot, dtype=float)
    if math.isfinite(first_contact_s):
        free = (t < first_contact_s - 1e-12) | (t >= t_release_s - 1e-12)
    else:
        free = np.ones(t.shape, dtype=bool)
    return M.max_abs(v, free)


def free_motion_metrics(res, meta: dict, tip_band_m: float) -> dict:
    """Fig. 4-5 metrics of one run.

    Returns keys ``tip_error_max_m`` (max |tip ray error| over the settled windows of every hold),
    ``tip_error_static_m`` (max over holds of |mean error| in the window), ``residual_vibration_strain``
    (max over holds of :func:`~fltune.stages.verify.metrics.residual_vibration` of the true strain in the window), ``max_joint_velocity_rad_s``,
    ``max_proxy_velocity_rad_s`` (the controller's proxy, bounded by V in eq. 6),
    ``velocity_limit_rad_s``, ``max_demanded_velocity_rad_s``, ``overshoot_rad`` (tip polar angle past
    the commanded angle, max over steps), ``peak_torque_nm``, ``tip_settling_time_s`` (max over steps,
    into ``tip_band_m``), ``steps`` (per-step figures), ``finite``.
    """
    t = res.t
    err = M.tip_ray_error(res.tip_x, res.tip_y, res.theta_d)
    r_tip = float(np.median(np.hypot(res.tip_x, res.tip_y)))
    steps = []
    for st in meta["steps"]:
        w = M.window_mask(t, st["t_end_move_s"] + meta["settle_s"], st["t_end_hold_s"])
        mv = M.window_mask(t, st["t_start_s"], st["t_end_hold_s"])
        steps.append({
            "to_rad": st["to_rad"],
            "demanded_peak_rad_s": st["demanded_peak_rad_s"],
            "tip_error_max_m": M.max_abs(err, w),
            "tip_error_mean_m": float(np.mean(err[w])) if w.any() else math.nan,
            "residual_vibration_strain": M.residual_vibration(t, res.strain_true, w),
            "overshoot_rad": M.step_overshoot(res.tip_angle[mv], st["from_rad"], st["to_rad"]),
            "max_joint_velocity_rad_s": M.max_abs(res.theta_dot, mv),
            "tip_settling_time_s": M.settling_time(t[mv], err[mv], 0.0, tip_band_m, st["t_end_move_s"])
            if mv.any() else math.nan,
        })
    return {
        "tip_error_max_m": max(s["tip_error_max_m"] for s in steps),
        "tip_error_static_m": max(abs(s["tip_error_mean_m"]) for s in steps),
        "residual_vibration_strain": max(s["residual_vibration_strain"] for s in steps),
        "max_joint_velocity_rad_s": M.max_abs(res.theta_dot),
        "max_proxy_velocity_rad_s": _proxy_speed(res),
        "velocity_limit_rad_s": float(meta["velocity_limit_rad_s"]),
        "max_demanded_velocity_rad_s": float(max(meta["demanded_peak_speeds_rad_s"])),
        "overshoot_rad": max(s["overshoot_rad"] for s in steps),
        "peak_torque_nm": M.max_abs(res.torque_applied),
        "tip_settling_time_s": max(s["tip_settling_time_s"] for s in steps),
        "tip_radius_m": r_tip,
        "steps": steps,
        "finite": _finite(res),
    }


def _load_cell_arrays(res) -> dict:
    """The simulator's load-cell arrays (zeros when a result carries none)."""
    z = np.zeros(np.asarray(res.t).shape)
    out = {}
    for key, attr in (("substep_max", "contact_force_substep_max"),
                      ("filtered_substep_max", "contact_force_filtered_substep_max"),
                      ("impulse", "contact_impulse")):
        v = getattr(res, attr, None)
        out[key] = z if v is None else np.asarray(v, dtype=float)
    return out


def collision_metrics(res, meta: dict, band_rad: float) -> dict:
    """Fig. 6 metrics of one run; windows from ``meta`` (:func:`fltune.stages.verify.scenarios.collision_windows`).

    Contact force as the load cell measures it (:func:`fltune.stages.verify.metrics.contact_metrics` on the
    sub-step arrays): ``peak_contact_force_n`` (peak of the load-cell output, low-pass at
    ``meta['load_cell_bandwidth_hz']``), ``contact_impulse_n_s`` (integral of the force over the
    contact), ``quasi_static_contact_force_n`` (mean force after the impact transient),
    ``raw_peak_contact_force_n`` (unfiltered, every sub-step), ``sampled_peak_contact_force_n`` (the
    largest control-instant sample: what a 1 kHz read of the unfiltered force shows; phase-dependent),
    ``mean_contact_force_n`` (mean of the positive control-instant samples), ``contact_duration_s``,
    ``first_contact_s``, ``contact_end_s``, ``quasi_static_start_s``.

    Speeds: ``impact_velocity_rad_s`` (|theta_dot| at the start of the first contact period),
    ``max_pre_contact_velocity_rad_s`` (before the first contact), ``max_approach_velocity_rad_s``
    (before the release, impact transient included), ``max_free_joint_velocity_rad_s`` (the checked
    speed: before the first contact and from the release on, :func:`free_joint_speed`),
    ``springback_max_joint_velocity_rad_s`` (the first ``meta['springback_s']`` after the release: the
    bent link relaxing), ``max_joint_velocity_rad_s`` (whole run), ``max_proxy_velocity_rad_s``.

    Deformation: ``contact_strain_max`` (max |true strain| while the force is > 0 at a control
    instant), ``contact_strain_static`` (mean |true strain| over the quasi-static window, paper Fig.
    6(d)), ``joint_angle_reached_rad`` (mean theta there).

    After the release (:func:`fltune.stages.verify.metrics.recovery_metrics` against the joint's final value):
    ``recovery_overshoot_rad``, ``max_recovery_velocity_rad_s``, ``recovery_oscillations``,
    ``recovery_settling_time_s``, ``recovery_initial_error_rad``, ``recovery_max_v_c_rad_s`` (max
    |v_c| after the release), ``recovery_saturated_fraction`` (share of samples after the release with
    the VB torque at its limit); ``peak_torque_nm``.
    """
    t = res.t
    tr = float(meta["t_release_s"])
    during = t < tr
    lc = _load_cell_arrays(res)
    cm = M.contact_metrics(t, res.contact_force, during, transient_s=float(meta.get("impact_transient_s", 0.0)),
                           **lc)
    t_c = cm["first_contact_s"]
    if math.isfinite(cm["quasi_static_start_s"]):
        late = M.window_mask(t, cm["quasi_static_start_s"], cm["contact_end_s"]) & (t < cm["contact_end_s"] - 1e-12)
    else:
        late = np.zeros(t.shape, dtype=bool)
    k_imp = int(np.searchsorted(t, t_c - 1e-12)) if math.isfinite(t_c) else None
    pre = (t < t_c - 1e-12) if math.isfinite(t_c) else during
    spring = M.window_mask(t, tr, tr + float(meta.get("springback_s", 0.0)))
    target = final_value(t, res.theta)
    rec = M.recovery_metrics(t, res.theta, res.theta_dot, target, tr, band_rad)
    after = t >= tr
    sig = getattr(res, "signals", {}) or {}
    sat = sig.get("saturated")
    return {
        "peak_contact_force_n": cm["filtered_peak_n"],
        "contact_impulse_n_s": cm["impulse_n_s"],
        "quasi_static_contact_force_n": cm["quasi_static_n"],
        "raw_peak_contact_force_n": cm["raw_peak_n"],
        "sampled_peak_contact_force_n": cm["peak_n"],
        "mean_contact_force_n": cm["mean_n"],
        "contact_duration_s": cm["duration_s"],
        "first_contact_s": t_c,
        "contact_end_s": cm["contact_end_s"],
        "quasi_static_start_s": cm["quasi_static_start_s"],
        "load_cell_bandwidth_hz": float(meta.get("load_cell_bandwidth_hz", math.nan)),
        "impact_velocity_rad_s": float(abs(res.theta_dot[k_imp])) if k_imp is not None else math.nan,
        "max_pre_contact_velocity_rad_s": M.max_abs(res.theta_dot, pre),
        "max_approach_velocity_rad_s": M.max_abs(res.theta_dot, during),
        "max_free_joint_velocity_rad_s": free_joint_speed(t, res.theta_dot, t_c, tr),
        "springback_max_joint_velocity_rad_s": M.max_abs(res.theta_dot, spring),
        "max_proxy_velocity_rad_s": _proxy_speed(res),
        "contact_strain_max": M.max_abs(res.strain_true, during & (res.contact_force > 0)),
        "contact_strain_static": float(np.mean(np.abs(res.strain_true[late]))) if late.any() else math.nan,
        "joint_angle_reached_rad": float(np.mean(res.theta[late])) if late.any() else math.nan,
        "recovery_overshoot_rad": rec["overshoot_rad"],
        "max_recovery_velocity_rad_s": rec["max_velocity_rad_s"],
        "recovery_oscillations": rec["oscillations"],
        "recovery_settling_time_s": rec["settling_time_s"],
        "recovery_initial_error_rad": rec["initial_error_rad"],
        "recovery_max_v_c_rad_s": M.max_abs(res.v_c, after),
        "recovery_saturated_fraction": float(np.mean(np.asarray(sat, dtype=float)[after]))
        if sat is not None and after.any() else math.nan,
        "final_angle_rad": target,
        "max_joint_velocity_rad_s": M.max_abs(res.theta_dot),
        "peak_torque_nm": M.max_abs(res.torque_applied),
        "torque_limit_nm": float(meta["torque_limit_nm"]),
        "finite": _finite(res),
    }


def human_push_metrics(res, meta: dict, band_rad: float) -> dict:
    """Fig. 7 metrics of one run.

    Large push: ``max_displacement_rad`` (max |theta - theta_ref| from the push to the cyclic push),
    recovery after its release against the joint's value just before the cyclic push:
    ``recovery_overshoot_rad``, ``max_recovery_velocity_rad_s``, ``recovery_oscillations``,
    ``recovery_settling_time_s``. ``small_push_displacement_rad`` (max over the two moderate pushes),
    ``residual_vibration_strain`` (:func:`~fltune.stages.verify.metrics.residual_vibration` of the true strain
    from 1.5 s after the large push's release to the cyclic push, and from 1.5 s after the cyclic push
    to the end, the larger), ``peak_push_force_n``, ``peak_torque_nm``.
    """
    t = res.t
    lp = meta["large_push"]
    t_cyc0, _ = meta["cyclic_t_s"]
    th_ref = float(meta["theta_ref_rad"])
    sel = t < t_cyc0
    target = final_value(t, res.theta, 0.5, t_cyc0)
    rec = M.recovery_metrics(t[sel], res.theta[sel], res.theta_dot[sel], target, lp["t_release_s"],
                             band_rad)
    big = M.window_mask(t, lp["t_on_s"], t_cyc0)
    small = [M.max_abs(res.theta - th_ref, M.window_mask(t, a, b + 1.0)) for a, b in meta["small_pushes_t_s"]]
    w1 = M.window_mask(t, *meta["vibration_window_s"])
    w2 = M.window_mask(t, meta["cyclic_t_s"][1] + meta.get("settle_s", 1.5), float(t[-1]))
    return {
        "max_displacement_rad": M.max_abs(res.theta - th_ref, big),
        "recovery_overshoot_rad": rec["overshoot_rad"],
        "max_recovery_velocity_rad_s": rec["max_velocity_rad_s"],
        "recovery_oscillations": rec["oscillations"],
        "recovery_settling_time_s": rec["settling_time_s"],
        "recovery_initial_error_rad": rec["initial_error_rad"],
        "small_push_displacement_rad": max(small),
        "residual_vibration_strain": max(M.residual_vibration(t, res.strain_true, w1),
                                         M.residual_vibration(t, res.strain_true, w2)),
        "peak_push_force_n": M.max_abs(res.external_force),
        "max_joint_velocity_rad_s": M.max_abs(res.theta_dot),
        "peak_torque_nm": M.max_abs(res.torque_applied),
        "finite": _finite(res),
    }


def robustness_metrics(res, meta: dict, tip_band_m: float) -> dict:
    """Per-sample robustness figures (the free-motion subset + ``finite``, ``final_error_rad``).

    The same numbers as the keys of :func:`free_motion_metrics` they are named after (the same
    functions on the same windows), without the figures a sample does not report (settling time,
    mean error, tip radius, proxy speed)."""
    t = res.t
    err = M.tip_ray_error(res.tip_x, res.tip_y, res.theta_d)
    tip, vib, over = [], [], []
    for st in meta["steps"]:
        w = M.window_mask(t, st["t_end_move_s"] + meta["settle_s"], st["t_end_hold_s"])
        mv = M.window_mask(t, st["t_start_s"], st["t_end_hold_s"])
        tip.append(M.max_abs(err, w))
        vib.append(M.residual_vibration(t, res.strain_true, w))
        over.append(M.step_overshoot(res.tip_angle[mv], st["from_rad"], st["to_rad"]))
    finite = _finite(res)
    return {"tip_error_max_m": max(tip), "residual_vibration_strain": max(vib),
            "max_joint_velocity_rad_s": M.max_abs(res.theta_dot), "overshoot_rad": max(over),
            "peak_torque_nm": M.max_abs(res.torque_applied), "finite": finite,
            "final_error_rad": float(abs(res.theta_d[-1] - res.theta[-1])) if finite else math.inf}
