"""The report's tables as plain rows: the designed parameters, the checks by kind, the controller
comparison, the paper comparison. Pure functions of a :class:`~fltune.stages.verify.runner.VerifyResult` and
the judged parameter set; no HTML here (:mod:`fltune.stages.verify.report` renders them).

Numbers are written for a reader, never in Python's spelling: booleans as yes/no, an infinite settling
time as "not settled", other infinities as the sign ∞, a figure that could not be computed as
"not computed" (:func:`fmt`).
"""

from __future__ import annotations

import math
from typing import Any

from fltune.plotting import controller_label

__all__ = ["fmt", "fmt_time", "parameter_rows", "check_groups_of", "comparison_tables", "paper_rows",
           "PAPER_SETTINGS", "COMPARISON_COLUMNS", "KIND_TITLES"]

#: the paper's settings (Sec. IV, "Experimental setup"): parameter key -> value, same unit as the table
PAPER_SETTINGS = {"vbpsmc.kp": 150.0, "vbpsmc.ki": 15.0, "vbpsmc.kd": 6.5, "vbpsmc.torque_limit": 7.9,
                  "vbpsmc.velocity_limit": 3.0, "vbpsmc.time_constant": 0.1,
                  "strain_feedback.gain": 3500.0, "sample_rate_hz": 1000.0, "filter.order": 2}

#: scenario -> [(metric key, column title, scale, unit)] for the comparison tables
COMPARISON_COLUMNS = {
    "free_motion": [
        ("tip_error_max_m", "tip error max", 1e3, "mm"), ("tip_error_static_m", "tip error static", 1e3, "mm"),
        ("residual_vibration_strain", "residual vibration", 1e6, "µε"),
        ("max_joint_velocity_rad_s", "max joint speed", 1.0, "rad/s"),
        ("max_proxy_velocity_rad_s", "max proxy speed", 1.0, "rad/s"),
        ("overshoot_rad", "tip overshoot", 180 / math.pi, "deg"), ("peak_torque_nm", "peak torque", 1.0, "N m"),
        ("tip_settling_time_s", "tip settling", 1.0, "s")],
    "collision": [
        ("velocity_limit_rad_s", "V", 1.0, "rad/s"),
        ("max_approach_velocity_rad_s", "max speed before release", 1.0, "rad/s"),
        ("peak_contact_force_n", "peak contact force", 1.0, "N"),
        ("mean_contact_force_n", "mean contact force", 1.0, "N"),
        ("contact_strain_max", "max strain in contact", 1e6, "µε"),
        ("joint_angle_reached_rad", "joint angle reached", 180 / math.pi, "deg"),
        ("recovery_overshoot_rad", "recovery overshoot", 180 / math.pi, "deg"),
        ("recovery_oscillations", "crossings", 1.0, ""),
        ("max_recovery_velocity_rad_s", "max recovery speed", 1.0, "rad/s"),
        ("recovery_settling_time_s", "recovery settling", 1.0, "s")],
    "human_push": [
        ("max_displacement_rad", "max displacement", 180 / math.pi, "deg"),
        ("recovery_overshoot_rad", "recovery overshoot", 180 / math.pi, "deg"),
        ("recovery_oscillations", "crossings", 1.0, ""),
        ("max_recovery_velocity_rad_s", "max recovery speed", 1.0, "rad/s"),
        ("residual_vibration_strain", "residual vibration", 1e6, "µε"),
        ("small_push_displacement_rad", "small-push displacement", 180 / math.pi, "deg"),
        ("peak_push_force_n", "peak push force", 1.0, "N")],
}

_SCENARIO_TITLES = {"free_motion": "free_motion (free motion, Figs. 4-5)",
                    "collision": "collision (the tip hits a load cell, Fig. 6)",
                    "human_push": "human_push (a person pushes the link, Fig. 7)"}
_SCENARIO_NOTES = {"free_motion": "Same gains for every controller (one parameter set): the ablations of Fig. 4.",
                   "collision": "Every controller with the same torque limit (Fig. 6).",
                   "human_push": "Pushes at seeded random positions (Fig. 7)."}

KIND_TITLES = {"simulation": "Simulation (independent)", "linear": "Linear, independent route",
               "certificate": "Certificates (independent)",
               "restated": "Design constraints re-checked (restated, not independent)"}


def fmt(v: Any, scale: float = 1.0, digits: int = 4) -> str:
    """A number for a reader: yes/no for booleans, ∞ for infinities, "not computed" for NaN.

    Examples
    --------
    >>> fmt(True), fmt(float("inf")), fmt(0.0021, 1e3), fmt(None)
    ('yes', '∞', '2.1', '—')
    """
    if isinstance(v, bool):
        return "yes" if v else "no"
    if v is None:
        return "—"
    try:
        x = float(v) * scale
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "not computed"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        m, e = f"{x:.{digits - 1}e}".split("e")
        return f"{m}×10^{int(e)}"
    return f"{x:.{digits}g}"


def fmt_time(v: Any) -> str:
    """A settling time in s: "not settled" when it never settled (inf)."""
    try:
        if math.isinf(float(v)):
            return "not settled"
    except (TypeError, ValueError):
        pass
    return fmt(v)


def _row(group, key, name, value, unit, source, scale=1.0, digits=5) -> dict:
    raw = value
    paper = PAPER_SETTINGS.get(key)
    return {"group": group, "key": key, "name": name, "raw": raw, "scale": scale,
            "value": fmt(raw, scale, digits) if not isinstance(raw, str) else raw, "unit": unit,
            "source": source, "paper": fmt(paper) if paper is not None else ""}


def _pid_source(v: dict) -> str:
    src = str(v.get("pid_source") or "")
    if src.startswith("auto"):
        return "design (--pid auto): " + src[len("auto:"):].strip()
    return src or "robot file"


def parameter_rows(params: dict | None) -> list[dict]:
    """The designed parameters with units and sources, in the order of the controller's equations.

    Each row: ``group``, ``key`` (dotted path into the parameter set), ``name``, ``raw`` (the value in
    the parameter set, SI), ``scale`` (display = raw x scale), ``value`` (text), ``unit``, ``source``,
    ``paper`` (the paper's setting, Sec. IV, when it states one). Empty without a parameter set.
    """
    if not params:
        return []
    v, sf, flt = params.get("vbpsmc", {}), params.get("strain_feedback", {}), params.get("filter", {})
    rows = [_row("sampling", "sample_rate_hz", "controller sample rate", params.get("sample_rate_hz"), "Hz",
                 "robot file (controller.sample_rate)")]
    src = _pid_source(v)
    rows += [_row("PID coupling (eq. 8)", "vbpsmc.kp", "K_p", v.get("kp"), "N m/rad", src),
             _row("PID coupling (eq. 8)", "vbpsmc.ki", "K_i", v.get("ki"), "N m/(rad s)", src),
             _row("PID coupling (eq. 8)", "vbpsmc.kd", "K_d", v.get("kd"), "N m s/rad", src)]
    rows += [_row("sliding mode (eqs. 5-7)", "vbpsmc.torque_limit", "F, torque limit", v.get("torque_limit"),
                  "N m", "robot file (controller.torque_limit)"),
             _row("sliding mode (eqs. 5-7)", "vbpsmc.velocity_limit", "V, velocity bound",
                  v.get("velocity_limit"), "rad/s", "robot file (controller.velocity_limit)"),
             _row("sliding mode (eqs. 5-7)", "vbpsmc.time_constant", "H, time constant", v.get("time_constant"),
                  "s", "robot file (controller.time_constant)")]
    band_src = "design (eq. 32: around the first modes, above the human band)"
    rows += [_row("strain band-pass (eq. 32)", "filter.low_hz", "lower edge", flt.get("low_hz"), "Hz", band_src),
             _row("strain band-pass (eq. 32)", "filter.high_hz", "upper edge", flt.get("high_hz"), "Hz", band_src),
             _row("strain band-pass (eq. 32)", "filter.order", "order (Butterworth)", flt.get("order"), "1",
                  "design option --filter-order")]
    ks_src = str(sf.get("source") or "design")
    ks_src = "design (root locus optimum over the payload range)" if ks_src == "optimiser" else ks_src
    unit = str(sf.get("signal_unit") or "strain")
    rows += [_row("strain feedback K_s (eq. 32)", "strain_feedback.gain", "K_s in strain units", sf.get("gain"),
                  "(rad/s) per m/m", ks_src),
             _row("strain feedback K_s (eq. 32)", "strain_feedback.gain_signal", "K_s in the firmware's unit",
                  sf.get("gain_signal"), f"(rad/s) per {unit}", "design: K_s / signal_per_strain"),
             _row("strain feedback K_s (eq. 32)", "strain_feedback.signal_per_strain", "signal per unit strain",
                  sf.get("signal_per_strain"), f"{unit} per m/m", "robot file (strain_gauge.signal)")]
    user = sf.get("user_gain") or {}
    if user.get("gain") is not None:
        verdict = "kept" if sf.get("source", "").startswith("robot file") else "replaced"
        viol = ", ".join(user.get("violations") or []) or "none"
        rows.append(_row("strain feedback K_s (eq. 32)", "strain_feedback.user_gain.gain",
                         f"K_s in the robot file ({verdict}; constraints violated: {viol})", user.get("gain"),
                         "(rad/s) per m/m", "robot file (controller.strain_gain)"))
    rows += [_row("certificates", "strain_feedback.small_gain_bound", "small-gain bound on |K_s| (eqs. 33-35)",
                  sf.get("small_gain_bound"), "(rad/s) per m/m", "design"),
             _row("certificates", "strain_feedback.certified", "K_s certified by the small-gain theorem",
                  sf.get("certified"), "", "design")]
    cert = params.get("certificates") or {}
    for k, what in (("circle", "continuous"), ("circle_discrete", "discrete")):
        c = cert.get(k)
        if isinstance(c, dict) and "certified" in c:
            rows.append(_row("certificates", f"certificates.{k}.certified",
                             f"circle criterion for the torque saturation ({what} loop)", c.get("certified"), "",
                             "design (KYP LMI)"))
    mg = params.get("margins") or {}
    jl, sl = mg.get("joint_loop") or {}, mg.get("strain_loop") or {}
    rows += [_row("margins (design)", "margins.joint_loop.gm_db", "joint loop gain margin", jl.get("gm_db"), "dB",
                  "design (nominal payload)"),
             _row("margins (design)", "margins.joint_loop.pm_deg", "joint loop phase margin", jl.get("pm_deg"), "deg",
                  "design (nominal payload)"),
             _row("margins (design)", "margins.joint_loop.delay_margin_ms", "joint loop delay margin",
                  jl.get("delay_margin_ms"), "ms", "design (PM / crossover)"),
             _row("margins (design)", "margins.strain_loop.gm_db", "strain loop gain margin", sl.get("gm_db"), "dB",
                  "design (nominal payload)"),
             _row("margins (design)", "margins.strain_loop.pm_deg", "strain loop phase margin", sl.get("pm_deg"),
                  "deg", "design (nominal payload)")]
    d = params.get("deflection") or {}
    rows += [_row("deflection compensation (eq. 15)", "deflection.mode", "mode", str(d.get("mode", "off")), "",
                  "design"),
             _row("deflection compensation (eq. 15)", "deflection.coefficient_rad", "first-order coefficient c",
                  d.get("coefficient_rad"), "deg", "design (statics, nominal payload)", scale=180 / math.pi)]
    tab = (d.get("table") or {}).get("theta_rad") or []
    if tab:
        rows.append(_row("deflection compensation (eq. 15)", "deflection.table", "offset table",
                         f"{len(tab)} angles over {fmt(min(tab), 180 / math.pi)} to {fmt(max(tab), 180 / math.pi)}",
                         "deg", "design (exact statics)"))
    sch = d.get("payload_schedule")
    if sch and sch.get("payload_kg"):
        pk = sch["payload_kg"]
        rows.append(_row("deflection compensation (eq. 15)", "deflection.payload_schedule", "payload schedule",
                         f"{len(pk)} rows, {fmt(pk[0])} to {fmt(pk[-1])}", "kg",
                         "design (fltune_set_payload interpolates)"))
    if params.get("gravity_compensation_nm") is not None:
        rows.append(_row("deflection compensation (eq. 15)", "gravity_compensation_nm", "gravity torque",
                         params.get("gravity_compensation_nm"), "N m", "design (statics)"))
    return rows


def check_groups_of(checks) -> list[dict]:
    """Checks grouped by kind, in the order of :data:`fltune.stages.verify.checks.KINDS` (empty groups left out)."""
    from .checks import KINDS
    out = []
    for k in KINDS:
        sel = [c for c in checks if c.kind == k]
        if sel:
            out.append({"kind": k, "title": KIND_TITLES[k], "checks": sel,
                        "n_pass": sum(1 for c in sel if c.passed)})
    return out


def check_value_text(c) -> tuple[str, str]:
    """(value, limit) of a check as text: yes/no for boolean checks."""
    if c.comparison == "is":
        return ("yes" if c.value == 1.0 else "no"), "yes"
    return fmt(c.value), fmt(c.limit)


def comparison_tables(result) -> list[dict]:
    """The controller comparison tables (rows labelled with the readable controller names)."""
    tables = []
    for scen, cols in COMPARISON_COLUMNS.items():
        if scen not in result.scenarios:
            continue
        rows = []
        for key, m in result.scenarios[scen].items():
            cells = [fmt_time(m.get(k)) if k.endswith("settling_time_s") else fmt(m.get(k), sc)
                     for k, _, sc, _ in cols]
            rows.append({"key": key, "label": controller_label(key), "cells": cells})
        tables.append({"scenario": scen, "title": f"Controller comparison: {_SCENARIO_TITLES[scen]}",
                       "header": [f"{t} ({u})" if u else t for _, t, _, u in cols], "rows": rows,
                       "note": _SCENARIO_NOTES[scen]})
    return tables


def _claim_value(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, dict):
        from fltune.plotting import CONTROLLER_LABELS
        return "; ".join(f"{controller_label(k) if k in CONTROLLER_LABELS else k.replace('_', ' ')}: {fmt(x)}"
                         for k, x in v.items())
    return fmt(v)


def paper_rows(comparison: list[dict]) -> list[dict]:
    """The paper comparison: claim, the paper's figure beside fltune's, outcome (n/a when not
    applicable, "not run" when its scenario did not run)."""
    out = []
    for e in comparison:
        app = e.get("applicable", True)
        if app is False:
            outcome, cls = "n/a", "na"
        elif app is None or e.get("reappeared") is None:
            outcome, cls = "not run", "na"
        elif e["reappeared"]:
            outcome, cls = "yes", "pass"
        else:
            outcome, cls = "no", "fail"
        out.append({"claim": e.get("claim", ""), "paper": e.get("paper", ""), "observed": e.get("observed", ""),
                    "statistic": e.get("statistic", ""),
                    "paper_value": _claim_value(e.get("paper_value")) if app else "n/a",
                    "fltune_value": _claim_value(e.get("fltune_value")) if app else "n/a",
                    "outcome": outcome, "cls": cls, "explanation": e.get("explanation", ""),
                    "rule": e.get("rule", "")})
    return out
