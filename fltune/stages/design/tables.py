"""Per-payload design tables (first mode, margins, root-locus optima) and the pole table."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["per_payload_table", "poles_table", "nominal_damping_warning"]


def per_payload_table(cases, modes1, bp, gres, spec, K) -> tuple[list, list]:
    """One row per payload at the chosen K_s (eq. 32) and the warnings the nominal row raises."""
    from fltune.strain_gain import evaluate_gain, first_mode_damping
    warnings: list = []
    per_payload = []
    for c, (w1, z1) in zip(cases, modes1):
        e0 = evaluate_gain(c, 0.0, spec, with_vc=False)
        e1 = evaluate_gain(c, K, spec)
        zc = (first_mode_damping(c.loop_c.poles(K), 0.0, c.region) if K != 0 else
              first_mode_damping(c.loop_c.joint.poles(), 0.0, c.region))
        g, ph = bp.gain_phase_at(w1 / (2 * math.pi))
        row = {"payload_mass_kg": c.payload_mass, "first_mode_hz": w1 / (2 * math.pi),
               "second_mode_hz": c.w2 / (2 * math.pi) if math.isfinite(c.w2) else math.inf,
               "damping_ratio_open": e0["damping_first_mode"], "damping_ratio": e1["damping_first_mode"],
               "damping_ratio_continuous": zc, "min_damping_all_poles": e1["min_damping"],
               "strain_loop_gm_db": e1["gm_db"], "strain_loop_pm_deg": e1["pm_deg"],
               "vc_peak_rad_s": e1["vc_peak_rad_s"],
               "filter_gain_at_mode": float(g[0]), "filter_phase_at_mode_deg": float(ph[0])}
        if gres.feasible_max != 0:
            # root locus of this payload alone, unconstrained, over 0 < |K| <= 3 |K_feas|:
            # discrete by the eigenvalues of A(K) ...
            rl_gains = np.linspace(0.0, 3.0 * abs(gres.feasible_max), 301)[1:]
            zd = c.zeta1_many(gres.sign * rl_gains)
            i = int(np.argmax(zd))
            row["root_locus_discrete_best_gain"] = float(gres.sign * rl_gains[i])
            row["root_locus_discrete_best_damping"] = float(zd[i])
            # ... continuous by polynomial roots (python-control's root locus; reliable in s, not in z)
            from fltune.strain_gain import root_locus_roots, first_mode_damping_rows
            zl = first_mode_damping_rows(root_locus_roots(c.loop_c, rl_gains, gres.sign), 0.0, c.region)
            i = int(np.argmax(zl))
            row["root_locus_continuous_best_gain"] = float(gres.sign * rl_gains[i])
            row["root_locus_continuous_best_damping"] = float(zl[i])
        if math.isfinite(c.w2):
            row["filter_attenuation_at_second_mode_db"] = float(
                -20 * math.log10(abs(bp.response(c.w2 / (2 * math.pi))[0])))
        per_payload.append(row)
    return per_payload, warnings


def nominal_damping_warning(nom: dict, K: float) -> list:
    """Warn when K_s lowers the nominal first-mode damping while raising the worst case."""
    warnings: list = []
    if K != 0 and nom["damping_ratio"] < nom["damping_ratio_open"]:
        warnings.append(f"K_s = {K:.4g} raises the worst-case first-mode damping but lowers the nominal "
                        f"one ({nom['damping_ratio_open']:.3g} -> {nom['damping_ratio']:.3g}): strain "
                        "feedback at velocity level mostly shifts this mode's frequency; consider a "
                        "narrower payload.mass_range or a gauge closer to the hub")
    return warnings


def poles_table(case, K):
    """Closed-loop poles of the discrete design loop at K_s, as s-plane equivalents (s = ln z / T)."""
    from fltune.linear import damping_of_poles
    T = case.loop.dt
    p = case.loop.poles(K)
    p = p[np.abs(p) > 1e-12]
    wn, z = damping_of_poles(p, T)
    s = np.log(p.astype(complex)) / T
    keep = s.imag >= 0
    rows = sorted(({"frequency_hz": float(a / (2 * math.pi)), "damping_ratio": float(b)}
                   for a, b in zip(wn[keep], z[keep])), key=lambda r: r["frequency_hz"])
    return {"discrete_equivalent_s_plane": rows}


