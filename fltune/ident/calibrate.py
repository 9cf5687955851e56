"""Calibrate the geometric model with measured logs (what ``fltune identify --strain-log`` does).

Strain log -> effective bending stiffness and measured damping
-------------------------------------------------------------
For the link clamped at the hub (joint held) with the payload at the tip, the frequency equation
(beam-reference.md) involves only ``lambda``, ``mu = M/(rho A L)`` and ``J/(rho A L**3)``, so
``omega_j = lambda_j**2 sqrt(EI / (rho A L**4))`` with ``lambda_j`` independent of ``EI``: every
clamped frequency scales with ``sqrt(EI)``. A measured first frequency therefore fixes an
effective bending stiffness

    EI_eff = EI (f_meas / f_geo)**2        (E_eff = E (f_meas / f_geo)**2, section kept)

which absorbs clamp compliance and section/material tolerance. The robot is copied with
``link.youngs_modulus = E_eff`` (``dataclasses.replace``) and the model is rebuilt with
:func:`fltune.model.build_model`, so the other modes scale by the same ``sqrt(EI_eff/EI)``,
the strain gains (``(h/2) phi''``, independent of ``E`` for mass-normalised shapes) and the statics
(deflection ``~ 1/EI``) stay consistent with the measurement.

- ``joint_held=True`` (default): the log is a ring-down with the joint held (brake, locked
  servo, or stiff position loop): it is compared with the clamped-payload modes (``model.basis``).
- ``joint_held=False``: the joint was free (motor off): compared with the pinned-hub modes
  (``model.hub_modes``, whose ``lambda`` depends on the hub inertia but not on ``EI`` either),
  the measured damping is then applied to the same mode index of the clamped basis (an
  approximation: state it). Prefer a joint-held ring-down.

Measured modes are matched to model modes in frequency order: the lowest measured mode is mode 1;
each further one goes to the nearest unmatched calibrated model mode within 25 %. The measured
damping ratio replaces the robot's ``link.damping_ratio`` entry of each matched mode (the model
carries both: ``Mode.source = "measured"``, ``Mode.geometry_frequency_hz`` (the uncalibrated
geometric value) and ``Mode.measured`` (frequency, damping, intervals)). A first-mode mismatch
geometry vs measurement above 15 % (or a higher mode off its calibrated value by more than 15 %)
is a warning naming the usual causes.

Motor log -> friction (replaced), inertia (reported)
----------------------------------------------------
The fitted joint-side viscous and Coulomb friction replace ``joint.viscous_friction`` and
``joint.coulomb_friction``. The fitted inertia is reported and compared with
``model.rigid.inertia_kg_m2`` when the log was taken with the link attached
(``motor_link_attached=True``, default) or with ``hub_inertia + rotor_inertia N**2`` otherwise;
with ``update_inertia=True`` the hub inertia is adjusted by the difference (kept >= 0).
With the link attached in a vertical plane (``gravity != 0``) the gravity term ``c cos(theta)`` is
fitted too and compared with ``model.rigid.gravity_torque_nm``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from fltune.errors import InputError

__all__ = ["identify_from_logs", "report_lines", "MISMATCH_WARN", "MATCH_TOLERANCE"]

MISMATCH_WARN = 0.15
MATCH_TOLERANCE = 0.25
INFLATION_WARN = 2.0     # ring-down residual long-run variance ratio above which the fit is suspect
MOTOR_R2_WARN = 0.95     # motor fit R^2 below which the rigid-joint model is suspect
STRAIN_PLAUSIBLE = 5e-3  # m/m: above the yield strain of aluminium/steel links: a unit mistake

_CAUSES_FREQ = ("usual causes: clamp compliance at the hub (softer than a perfect clamp lowers "
                "f1), wrong section dimensions or material (f ~ h for a rectangle), wrong payload "
                "mass or rotary inertia, a loose gauge or cable mass; check the robot file")
_CAUSES_INERTIA = ("usual causes: rotor inertia or gear ratio in the robot file (J_m N^2 "
                   "dominates), torque constant or current scaling of the log, hub parts "
                   "missing, the log taken with/without the link (motor_link_attached)")


def _plain(x):
    from fltune.fileio import to_plain
    return to_plain(x)


def identify_from_logs(robot, model, *, strain_log=None, motor_log=None, plots_dir=None,
                       microstrain: bool = False, n_modes: int | None = None,
                       joint_held: bool = True, fit_modes: int | None = None,
                       motor_link_attached: bool = True, torque_hold: str = "zoh",
                       gravity_term: bool | None = None, update_inertia: bool = False,
                       confidence: float = 0.95, strain_excitation: str = "ringdown",
                       accept_poor_fit: bool = False, columns: dict | None = None):
    """Calibrate ``model`` from a strain log and/or a motor log.

    Parameters
    ----------
    robot : fltune.robot.Robot or None
        The robot description (``None``: ``model.robot``).
    model : fltune.model.Model
        The geometric model built from ``robot``.
    strain_log : str, Path or StrainLog, optional
        Ring-down CSV (``time``, ``strain``), see :mod:`fltune.ident.logs`.
    motor_log : str, Path or MotorLog, optional
        Motor CSV (``time``, ``angle``, ``torque`` or ``current``).
    plots_dir : str or Path, optional
        Directory for ``strain-fit.png`` and ``motor-fit.png``.
    microstrain : bool
        The strain column is in microstrain.
    n_modes : int, optional
        Modes of the rebuilt model (default: as many as ``model``).
    joint_held : bool
        The strain log was taken with the joint held (clamped; default) or free (pinned hub).
    fit_modes : int, optional
        Fit only the lowest ``fit_modes`` visible modes (default: every visible mode).
    motor_link_attached : bool
        The motor log was taken with the link mounted (default) or with the bare joint.
    torque_hold : {"zoh", "sample"}
        How the logged torque was applied (see :mod:`fltune.ident.motor_fit`).
    gravity_term : bool, optional
        Fit ``c cos(theta)`` (default: link attached and ``robot.gravity != 0``).
    update_inertia : bool
        Adjust ``joint.hub_inertia`` so the rigid inertia matches the fitted one.
    confidence : float
        Level of the intervals (default 0.95).
    strain_excitation : {"ringdown", "ambient"}
        The strain log is a free decay after a tap/release (default) or a long record under
        continuous broadband excitation (see :mod:`fltune.ident.modal_fit`).

    accept_poor_fit : bool
        Use a fit that fails a quality gate (:mod:`fltune.ident.gates`) anyway, with a warning;
        by default such a fit raises :class:`fltune.ident.gates.PoorFitError` (exit 2).
    columns : dict, optional
        Column specs by quantity for both logs (``{"time": "Zeit[ms]", "strain": "#2[ue]"}``,
        see :mod:`fltune.ident.columns`); the strain spec is optional in a motor log.

    Returns
    -------
    (Model, dict)
        The calibrated model (``model.extra["identification"]`` holds the report) and the report
        (plain types): ``strain_log``, ``calibration``, ``modes`` (geometry vs measurement per
        mode), ``unmatched_modes``, ``motor_log``, ``warnings``, ``plots``.

    Raises
    ------
    InputError
        Bad log (see :mod:`fltune.ident.logs`), no oscillation found, not enough excitation.
    """
    from fltune.model import build_model

    from fltune.ident.logs import MotorLog, StrainLog, read_motor_log, read_strain_log

    robot = robot if robot is not None else model.robot
    n_model = int(n_modes) if n_modes else len(model.modes)
    report: dict[str, Any] = {"warnings": [], "plots": []}
    warnings: list[str] = report["warnings"]
    pdir = Path(plots_dir) if plots_dir else None
    if strain_log is None and motor_log is None:
        raise InputError("give a strain log and/or a motor log", field="strain_log/motor_log")

    new_joint = robot.joint
    # ---------------------------------------------------------------- motor log
    if motor_log is not None:
        from fltune.ident.motor_fit import fit_motor
        mlog = motor_log if isinstance(motor_log, MotorLog) else read_motor_log(
            motor_log, robot, columns=columns,
            require_strain=bool(columns and columns.get("strain") and strain_log is None))
        g_term = (bool(motor_link_attached and robot.gravity_m_s2 != 0.0)
                  if gravity_term is None else bool(gravity_term))
        mfit = fit_motor(mlog.t, mlog.angle, mlog.torque, torque_hold=torque_hold,
                         gravity_term=g_term, confidence=confidence, source=mlog.source)
        j = robot.joint
        if motor_link_attached:
            j_model = model.rigid.inertia_kg_m2
            compared = "model.rigid.inertia_kg_m2 (hub + J_m N^2 + link + payload)"
        else:
            j_model = j.hub_inertia_kg_m2 + j.reflected_rotor_inertia_kg_m2
            compared = "joint.hub_inertia + joint.rotor_inertia * gear_ratio^2 (link removed)"
        mis = (mfit.inertia_kg_m2 - j_model) / j_model if j_model > 0 else float("inf")
        mrep: dict[str, Any] = {
            "file": mlog.source, "n_samples": mlog.n_samples, "sample_rate_hz": mlog.sample_rate_hz,
            "torque_from": mlog.torque_from,
            "torque_conversion": ("current * joint.torque_constant * joint.gear_ratio (gearbox "
                                  "efficiency not modelled)" if mlog.torque_from == "current"
                                  else "logged joint torque"),
            "link_attached": bool(motor_link_attached), "fit": mfit.to_dict(),
            "replaced": {
                "joint.viscous_friction": {"before": j.viscous_friction_nm_s_rad,
                                           "after": mfit.viscous_nm_s_rad},
                "joint.coulomb_friction": {"before": j.coulomb_friction_nm,
                                           "after": mfit.coulomb_nm},
            },
            "inertia": {"measured_kg_m2": mfit.inertia_kg_m2, "ci_kg_m2": list(mfit.ci["inertia_kg_m2"]),
                        "model_kg_m2": j_model, "compared_with": compared, "mismatch": mis},
        }
        if mfit.gravity_torque_nm is not None and motor_link_attached:
            gm = model.rigid.gravity_torque_nm
            gmis = (mfit.gravity_torque_nm - gm) / gm if gm else None
            mrep["gravity_torque"] = {"measured_nm": mfit.gravity_torque_nm, "model_nm": gm,
                                      "mismatch": gmis}
            if gmis is not None and abs(gmis) > MISMATCH_WARN:
                warnings.append(f"motor log: fitted gravity torque {mfit.gravity_torque_nm:.4g} N m "
                                f"differs from the model's {gm:.4g} N m by {100 * gmis:+.1f} % "
                                f"(> {100 * MISMATCH_WARN:.0f} %): payload or link mass, the angle "
                                "zero not at the horizontal, or torque scaling")
        if mlog.strain is not None:
            if motor_link_attached:
                from fltune.ident.strain_check import SLOPE_SCALE_WARN, check_strain_sign
                chk = check_strain_sign(model, mlog.t, mlog.angle, mlog.strain)
                mrep["strain_sign_check"] = chk.to_dict()
                if chk.reversed:
                    warnings.append(
                        f"motor log: the logged strain has the opposite sign of the model's "
                        f"(slope {chk.slope:+.3g} against the strain predicted from the joint motion; "
                        f"fltune's convention is eps = (h/2) w''): the gauge or bridge polarity is "
                        "reversed. Negate the strain in the firmware (or swap the bridge leads) before "
                        "flashing: with a reversed strain, K_s removes damping")
                elif abs(chk.slope - 1.0) > SLOPE_SCALE_WARN:
                    warnings.append(
                        f"motor log: the logged strain is {chk.slope:.3g} x the strain predicted from "
                        "the joint motion (> 25 % off): check the gauge factor, the bridge type, the "
                        "amplifier gain and strain_gauge.position; K_s acts on the measured scale")
            else:
                mrep["strain_sign_check"] = None
                warnings.append("motor log: strain column ignored (the sign/scale check needs the link "
                                "attached)")
        if mfit.r_squared < MOTOR_R2_WARN:
            warnings.append(f"motor log: the rigid-joint model explains only R^2 = "
                            f"{mfit.r_squared:.3f} of the filtered torque (< {MOTOR_R2_WARN:g}): "
                            "stiction, cogging, backlash, or excitation near the first flexible "
                            "mode; check the plot")
        if abs(mis) > MISMATCH_WARN:
            warnings.append(f"motor log: fitted joint inertia {mfit.inertia_kg_m2:.4g} kg m^2 differs "
                            f"from the model's {j_model:.4g} kg m^2 by {100 * mis:+.1f} % "
                            f"(> {100 * MISMATCH_WARN:.0f} %); {_CAUSES_INERTIA}")
        from fltune.ident.gates import enforce, motor_gates
        enforce(motor_gates(mfit, j_model, j.viscous_friction_nm_s_rad, j.coulomb_friction_nm,
                            mlog.source), accept_poor_fit, warnings)
        updates = {"viscous_friction_nm_s_rad": mfit.viscous_nm_s_rad,
                   "coulomb_friction_nm": mfit.coulomb_nm}
        if update_inertia:
            hub_new = j.hub_inertia_kg_m2 + (mfit.inertia_kg_m2 - j_model)
            if hub_new < 0:
                warnings.append(f"motor log: update_inertia would make the hub inertia negative "
                                f"({hub_new:.4g} kg m^2); inertia left unchanged")
            else:
                updates["hub_inertia_kg_m2"] = hub_new
                mrep["replaced"]["joint.hub_inertia"] = {"before": j.hub_inertia_kg_m2,
                                                         "after": hub_new}
        new_joint = dataclasses.replace(j, **updates)
        if pdir is not None:
            from fltune.ident.plots import plot_motor_fit
            p = plot_motor_fit(mfit, pdir / "motor-fit.png", title=Path(mlog.source).name)
            report["plots"].append(str(p))
        report["motor_log"] = mrep

    robot1 = dataclasses.replace(robot, joint=new_joint)
    geo = model
    if new_joint.hub_inertia_kg_m2 != robot.joint.hub_inertia_kg_m2 or n_model != len(model.modes):
        geo = build_model(robot1, n_model)

    # ---------------------------------------------------------------- strain log
    link = robot.link
    new_link = link
    matched: dict[int, Any] = {}
    if strain_log is not None:
        from fltune.ident.modal_fit import fit_modes as _fit_modes
        slog = (strain_log if isinstance(strain_log, StrainLog)
                else read_strain_log(strain_log, microstrain=microstrain, columns=columns))
        peak = float(max(abs(slog.strain.max()), abs(slog.strain.min())))
        if peak > STRAIN_PLAUSIBLE:
            warnings.append(f"strain log: peak |strain| {peak:.3g} m/m is beyond what a metal link "
                            f"survives (> {STRAIN_PLAUSIBLE:g}): is the log in microstrain? "
                            "(--microstrain); frequencies and damping do not depend on the unit")
        sfit = _fit_modes(slog.t, slog.strain, n_modes=fit_modes, confidence=confidence,
                          source=slog.source, excitation=strain_excitation)
        ref_set = geo.basis if joint_held else geo.hub_modes
        boundary = "clamped" if joint_held else "pinned-hub"
        f_geo = ref_set[0].frequency_hz
        f_meas = sfit.modes[0].frequency_hz
        from fltune.ident.gates import enforce, strain_gates
        enforce(strain_gates(sfit, f_geo, slog.source), accept_poor_fit, warnings)
        ratio = (f_meas / f_geo) ** 2
        e_eff = link.youngs_modulus_pa * ratio
        # matching (calibrated frequencies = geometric * sqrt(ratio))
        cal = [m.frequency_hz * math.sqrt(ratio) for m in ref_set]
        matched = {0: sfit.modes[0]}
        unmatched = []
        for me in sfit.modes[1:]:
            best, bd = None, None
            for k in range(1, len(cal)):
                if k in matched:
                    continue
                d = abs(me.frequency_hz - cal[k]) / cal[k]
                if bd is None or d < bd:
                    best, bd = k, d
            if best is not None and bd <= MATCH_TOLERANCE:
                matched[best] = me
            else:
                unmatched.append(me.to_dict())
                warnings.append(f"strain log: measured mode at {me.frequency_hz:.4g} Hz matches no "
                                f"{boundary} bending mode of the model within "
                                f"{100 * MATCH_TOLERANCE:.0f} % (an out-of-plane/torsional mode, "
                                "the clamp, or a mode beyond the model's n_modes)")
        damping = tuple(matched[k].damping_ratio if k in matched else link.damping_for_mode(k)
                        for k in range(n_model))
        new_link = dataclasses.replace(link, youngs_modulus_pa=e_eff, damping_ratio=damping)
        first_mis = (f_meas - f_geo) / f_geo
        if abs(first_mis) > MISMATCH_WARN:
            warnings.append(f"strain log: measured first frequency {f_meas:.4g} Hz differs from the "
                            f"geometric {f_geo:.4g} Hz ({boundary}) by {100 * first_mis:+.1f} % "
                            f"(> {100 * MISMATCH_WARN:.0f} %); the model is calibrated to the "
                            f"measurement (EI x {ratio:.3f}), but {_CAUSES_FREQ}")
        for k, me in matched.items():
            if k == 0:
                continue
            d = (me.frequency_hz - cal[k]) / cal[k]
            if abs(d) > MISMATCH_WARN:
                warnings.append(f"strain log: mode {k + 1} measured at {me.frequency_hz:.4g} Hz is "
                                f"{100 * d:+.1f} % off the calibrated model ({cal[k]:.4g} Hz): the "
                                f"frequency ratios do not match the geometry; {_CAUSES_FREQ}")
        if sfit.truncated_at_s is not None:
            warnings.append(f"strain log: a second event (tap) at t = {sfit.truncated_at_s:.4g} s; "
                            f"the fit uses the free decay from {sfit.t_start_s:.4g} s up to it")
        if sfit.variance_inflation > INFLATION_WARN:
            warnings.append(f"strain log: the fit residual is strongly correlated (variance "
                            f"inflation x{sfit.variance_inflation:.1f} > {INFLATION_WARN:g}): the "
                            "log may not be one free decay (a second tap, the joint moving, "
                            "amplitude-dependent damping, an unmodelled mode); the intervals were "
                            "widened accordingly; check the plot")
        report["strain_log"] = {
            "file": slog.source, "n_samples": slog.n_samples, "sample_rate_hz": slog.sample_rate_hz,
            "unit": ("microstrain" if microstrain else
                     (getattr(slog, "units", None) or {}).get("strain", "SI").replace("SI", "m/m")),
            "joint_held": bool(joint_held), "columns_read_in": getattr(slog, "units", None),
            "compared_with": f"{boundary} modes", "fit": sfit.to_dict()}
        report["calibration"] = {
            "method": "EI_eff = EI (f_meas/f_geo)^2 from mode 1; model rebuilt (build_model)",
            "boundary": boundary,
            "geometry_first_frequency_hz": f_geo, "measured_first_frequency_hz": f_meas,
            "bending_stiffness_ratio": ratio, "frequency_ratio": math.sqrt(ratio),
            "youngs_modulus_pa": {"geometry": link.youngs_modulus_pa, "effective": e_eff},
            "bending_stiffness_n_m2": {"geometry": link.bending_stiffness_n_m2,
                                       "effective": e_eff * link.section.second_moment_m4},
        }
        report["unmatched_modes"] = unmatched
        if pdir is not None:
            from fltune.ident.plots import plot_modal_fit
            p = plot_modal_fit(sfit, pdir / "strain-fit.png", title=Path(slog.source).name)
            report["plots"].append(str(p))

    robot2 = dataclasses.replace(robot1, link=new_link)
    if robot2 == robot and n_model == len(model.modes):
        new_model = model
    elif robot2 == robot1 and geo is not model:
        new_model = geo
    else:
        new_model = build_model(robot2, n_model)

    # ---------------------------------------------------------------- mode bookkeeping
    geo_by_set = {"clamped": {m.index: m for m in geo.basis},
                  "pinned-hub": {m.index: m for m in geo.hub_modes}}

    def mark(modes, bnd):
        out = []
        for m in modes:
            g = geo_by_set[bnd].get(m.index)
            kw: dict[str, Any] = {"geometry_frequency_hz": g.frequency_hz if g else None}
            me = matched.get(m.index)
            if me is not None:
                kw["source"] = "measured"
                kw["measured"] = _plain({
                    "frequency_hz": me.frequency_hz, "frequency_ci_hz": list(me.frequency_ci_hz),
                    "damping_ratio": me.damping_ratio, "damping_ci": list(me.damping_ci),
                    "confidence": confidence, "snr_db": me.snr_db,
                    "boundary": "clamped" if joint_held else "pinned-hub",
                    "log": report["strain_log"]["file"]})
            out.append(dataclasses.replace(m, **kw))
        return tuple(out)

    clamped = mark(new_model.basis, "clamped")
    hub = mark(new_model.hub_modes, "pinned-hub")
    modes = clamped if new_model.boundary == "clamped" else hub

    rows = []
    if strain_log is not None:
        ref_geo = geo.basis if joint_held else geo.hub_modes
        ref_new = clamped if joint_held else hub
        for k, m in enumerate(ref_new):
            me = matched.get(k)
            g = ref_geo[k] if k < len(ref_geo) else None
            rows.append(_plain({
                "mode": k + 1,
                "geometry_frequency_hz": g.frequency_hz if g else None,
                "calibrated_frequency_hz": m.frequency_hz,
                "measured_frequency_hz": me.frequency_hz if me else None,
                "measured_frequency_ci_hz": list(me.frequency_ci_hz) if me else None,
                "mismatch_geometry": ((me.frequency_hz - g.frequency_hz) / g.frequency_hz
                                      if (me and g) else None),
                "geometry_damping_ratio": link.damping_for_mode(k),
                "measured_damping_ratio": me.damping_ratio if me else None,
                "measured_damping_ci": list(me.damping_ci) if me else None,
                "damping_ratio_used": m.damping_ratio,
                "source": m.source,
            }))
    report["modes"] = rows
    extra = dict(new_model.extra)
    extra["warnings"] = list(extra.get("warnings", [])) + list(warnings)
    report = _plain(report)
    extra["identification"] = report
    out = dataclasses.replace(new_model, modes=modes, clamped_modes=clamped, hub_modes=hub,
                              extra=extra)
    return out, report


def report_lines(report: dict) -> list[str]:
    """Readable geometry-vs-measurement summary of an identification report (for stderr)."""
    lines = []
    if report.get("modes"):
        cal = report.get("calibration", {})
        lines.append(f" identification ({cal.get('boundary', '?')} modes): EI_eff/EI = "
                     f"{cal.get('bending_stiffness_ratio', float('nan')):.4f}")
        lines.append(" mode  f geometry Hz  f measured Hz (CI)              mismatch  "
                     "zeta geometry  zeta measured (CI)          source")
        for r in report["modes"]:
            fm = r["measured_frequency_hz"]
            if fm is not None:
                lo, hi = r["measured_frequency_ci_hz"]
                zlo, zhi = r["measured_damping_ci"]
                meas = f"{fm:9.4f} ({lo:.4f}..{hi:.4f})"
                mis = f"{100 * r['mismatch_geometry']:+7.1f} %"
                zm = f"{r['measured_damping_ratio']:.5f} ({zlo:.5f}..{zhi:.5f})"
            else:
                meas, mis, zm = f"{'-':>9}", f"{'-':>9}", "-"
            lines.append(f" {r['mode']:4d}  {r['geometry_frequency_hz']:13.4f}  {meas:<30}  {mis}  "
                         f"{r['geometry_damping_ratio']:13.4f}  {zm:<26}  {r['source']}")
        fit = report["strain_log"]["fit"]
        lines.append(f" strain fit ({fit.get('excitation', 'ringdown')}): {fit['n_samples']} samples "
                     f"from t = {fit['t_start_s']:.4g} s, "
                     f"residual RMS {fit['residual_rms']:.3g}, SNR {fit['snr_db']:.1f} dB, "
                     f"R^2 {fit['r_squared']:.4f}")
    if report.get("motor_log"):
        m = report["motor_log"]
        f = m["fit"]
        inn = m["inertia"]
        lines.append(f" motor fit: J = {f['inertia_kg_m2']:.5g} kg m^2 (model {inn['model_kg_m2']:.5g},"
                     f" {100 * inn['mismatch']:+.1f} %), b = {f['viscous_friction_nm_s_rad']:.4g} "
                     f"N m s/rad, Fc = {f['coulomb_friction_nm']:.4g} N m (friction replaced), "
                     f"R^2 {f['r_squared']:.4f}")
        sc = m.get("strain_sign_check")
        if sc:
            lines.append(f" strain gauge check: measured = {sc['slope']:+.3f} x predicted from the joint "
                         f"motion (95 % {sc['slope_ci'][0]:+.3f}..{sc['slope_ci'][1]:+.3f}, R^2 "
                         f"{sc['r_squared']:.3f}; +1 expected"
                         f"{', REVERSED' if sc['reversed'] else ''})")
    for w in report.get("warnings", []):
        lines.append(f" warning: {w}")
    return lines
