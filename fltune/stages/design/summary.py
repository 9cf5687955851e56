"""The human summary of a design parameter set (``fltune design`` prints it on stderr)."""

from __future__ import annotations

__all__ = ["design_summary"]


def design_summary(p: dict) -> str:
    """Summary table of a PARAMS dict: band, K_s (both units, optima, source), PID, margins, payloads,
    certificates, warnings (one line each)."""
    sf, f, vb = p["strain_feedback"], p["filter"], p["vbpsmc"]
    mj = p["margins"]["joint_loop"]
    mw = p["margins"].get("joint_loop_worst_payload", mj)
    lines = [
        f"fltune design: {p.get('name') or ''}  (sample rate {p['sample_rate_hz']:g} Hz)",
        f"  band-pass      {f['low_hz']:.3f} - {f['high_hz']:.3f} Hz, centre {f['center_hz']:.3f} Hz, "
        f"order {f['order']}",
        f"  K_s            {sf['gain']:.5g} (rad/s)/strain, sign {sf['sign']:+d}, binding: "
        f"{sf['binding_constraint']}; source: {sf.get('source', '?')}",
        f"  small-gain     |K_s| < {sf['small_gain_bound']:.5g}: "
        f"{'certified' if sf['certified'] else 'NOT certified'}",
        f"  first mode     zeta {sf['damping_ratio_open']:.4f} -> {sf['damping_ratio']:.4f} (nominal), "
        f"worst {sf['worst_damping_ratio']:.4f}",
        f"  PID            kp {vb['kp']:.4g}  ki {vb['ki']:.4g}  kd {vb['kd']:.4g}  ({vb['pid_source']})",
        f"  joint loop     GM {mj['gm_db']:.3g} dB, PM {mj['pm_deg']:.3g} deg (nominal payload); "
        f"worst over the payload range GM {mw['gm_db']:.3g} dB, PM {mw['pm_deg']:.3g} deg",
        "  payload kg   f1 Hz    zeta0    zeta     GM dB   PM deg   |v_c| rad/s",
    ]
    for r in p["per_payload"]:
        lines.append(f"  {r['payload_mass_kg']:<10.4g} {r['first_mode_hz']:<8.4g} "
                     f"{r['damping_ratio_open']:<8.4f} {r['damping_ratio']:<8.4f} "
                     f"{r['strain_loop_gm_db']:<7.3g} {r['strain_loop_pm_deg']:<8.3g} "
                     f"{r['vc_peak_rad_s']:.3g}")
    c = p["certificates"].get("circle")
    if c:
        lines.append(f"  circle         {c['detail']} (continuous)")
    cd = p["certificates"].get("circle_discrete")
    if cd:
        lines.append(f"  circle (disc.) {cd['detail']}")
    if sf.get("signal_unit") not in (None, "strain"):
        lines.insert(3, f"  K_s (signal)   {sf['gain_signal']:.6g} (rad/s)/{sf['signal_unit']} "
                        f"({sf['signal_per_strain']:.6g} {sf['signal_unit']} per strain)")
    on, ow = sf.get("optimum_nominal_payload"), sf.get("optimum_worst_payload")
    if on and ow and ow.get("feasible_max_gain"):
        lines.insert(3, f"  K_s optimum    nominal payload {on['payload_mass_kg']:g} kg: {on['gain']:.5g} "
                        f"(limit {on['limit_constraint']} at {on['feasible_max_gain']:.5g}); payload range: "
                        f"{ow['gain']:.5g} (limit {ow['limit_constraint']} at {ow['feasible_max_gain']:.5g}, "
                        f"payload {ow['binding_payload_mass_kg']} kg)")
    for w in p["warnings"]:
        lines.append(f"  warning: {w}")
    return "\n".join(lines)
