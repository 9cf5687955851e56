"""Automatic comparison with the paper's qualitative results (Sec. V, Figs. 4-7).

Each claim is evaluated on the simulated metrics with a fixed, documented criterion (docs/verify.md).
The outcome is recorded whatever it is; when a claim does not reappear, the entry carries the
model-side explanation of why (what in the simulation differs from the bench), never a tweak of the
scenario. A claim whose scenario was not run is ``None`` (not evaluated).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["paper_comparison"]


def _get(scen: dict, name: str, key: str, metric: str) -> float:
    try:
        return float(scen[name][key][metric])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _entry(claim: str, paper: str, observed: str, ok, why_not: str = "") -> dict[str, Any]:
    return {"claim": claim, "paper": paper, "observed": observed,
            "reappeared": None if ok is None else bool(ok),
            "explanation": "" if ok in (None, True) else why_not}


def paper_comparison(scen: dict, req, velocity_limit: float,
                     predicted_speed_ratio: float | None = None) -> list[dict[str, Any]]:
    """The paper's qualitative claims, each with what the simulation shows.

    Parameters
    ----------
    scen : the ``scenarios`` dict of the verify result (metrics per scenario and controller).
    req : resolved Requirements (tolerances used as the criteria's thresholds).
    velocity_limit : V, rad/s.
    predicted_speed_ratio : design's ``checks.joint_speed_peak_ratio_rigid`` (the PID coupling's
        joint-speed peak over V for a proxy velocity step, rigid model), quoted in the explanation.
    """
    out = []
    # the criteria use the requirement thresholds; a disabled requirement falls back to its default
    tol = req["velocity_tolerance"] if req["velocity_tolerance"] is not None else 0.05
    vlim = velocity_limit * (1.0 + tol)
    band = req["recovery_overshoot_rad"] if req["recovery_overshoot_rad"] is not None else math.radians(1.0)
    tip_lim = req["tip_error_m"] if req["tip_error_m"] is not None else 0.002
    fm = "free_motion" in scen
    co = "collision" in scen
    hp = "human_push" in scen

    # 1. Fig. 5: velocity bounded at V in free motion when the reference asks for more
    if fm:
        v = _get(scen, "free_motion", "fl-vb-psmc", "max_joint_velocity_rad_s")
        vp = _get(scen, "free_motion", "fl-vb-psmc", "max_proxy_velocity_rad_s")
        v_nosf = _get(scen, "free_motion", "vb-psmc", "max_joint_velocity_rad_s")
        vd = _get(scen, "free_motion", "fl-vb-psmc", "max_demanded_velocity_rad_s")
        ok = v <= vlim
        out.append(_entry(
            "Free motion: the joint speed stays at V when the reference asks for more (Fig. 5)",
            f"velocity constrained at V = {velocity_limit:g} rad/s",
            f"max joint speed {v:.3f} rad/s (proxy {vp:.3f} rad/s; vb-psmc without strain feedback "
            f"{v_nosf:.3f} rad/s) for a demanded {vd:.3f} rad/s (V + {100 * tol:g} % = {vlim:.3f})",
            ok, f"The proxy velocity is bounded by V exactly (eq. 6: {vp:.3f} rad/s here); the joint follows "
                "the proxy through the PID coupling, whose zero (K_d s + K_p) makes the joint overshoot a "
                "velocity step of the proxy (the same without strain feedback, so it is the coupling, not "
                "the vibration loop)."
                + (f" Design predicts this from the linear rigid-joint coupling: a peak of "
                   f"{predicted_speed_ratio:.3g} V for a proxy velocity step (checks.joint_speed_peak_ratio_rigid);"
                   f" it depends on the joint inertia, which the paper does not give (the recipe's gearmotor"
                   f" is an assumption) and on K_d."
                   if predicted_speed_ratio is not None else "")
                + " The bench's Fig. 5 shows an encoder-derived, filtered velocity, which hides part of "
                  "such a transient."))
    else:
        out.append(_entry("Free motion: the joint speed stays at V (Fig. 5)", "", "not run", None))

    # 2. Fig. 4: tip error within 2 mm with deflection compensation, clearly more without
    if fm:
        e_fl = _get(scen, "free_motion", "fl-vb-psmc", "tip_error_max_m")
        e_nd = _get(scen, "free_motion", "vb-psmc-no-deflection", "tip_error_static_m")
        ok = e_fl <= tip_lim and e_nd > max(2.0 * e_fl, tip_lim)
        out.append(_entry(
            "Tip error within 2 mm with deflection compensation, clearly more without (Fig. 4a)",
            "max error 2 mm with FL-VB-PSMC; a static gravity error without compensation",
            f"fl-vb-psmc {1e3 * e_fl:.3f} mm; vb-psmc-no-deflection static {1e3 * e_nd:.3f} mm "
            f"(limit {1e3 * tip_lim:g} mm)",
            ok, "The static deflection of this robot is small compared to the tip-error requirement, "
                "or the residual vibration/settling keeps the compensated tip outside it within the "
                "settling window."))
    else:
        out.append(_entry("Tip error within 2 mm with deflection compensation (Fig. 4a)", "", "not run", None))

    # 3. Fig. 4b: vibration control suppresses oscillations
    if fm:
        r_fl = _get(scen, "free_motion", "fl-vb-psmc", "residual_vibration_strain")
        r_vb = _get(scen, "free_motion", "vb-psmc", "residual_vibration_strain")
        ok = r_vb > 2.0 * r_fl
        out.append(_entry(
            "Strain feedback suppresses the residual vibration (Fig. 4b)",
            "oscillations suppressed with vibration control, ringing without",
            f"residual strain amplitude fl-vb-psmc {r_fl:.3g}, vb-psmc (no strain feedback) {r_vb:.3g}",
            ok, "With K_s from design the first mode's closed-loop damping is not much above the "
                "structural damping, so the ringing after a step decays at a similar rate."))
    else:
        out.append(_entry("Strain feedback suppresses the residual vibration (Fig. 4b)", "", "not run", None))

    if co:
        # 4. Fig. 6b: FL-VB-PSMC bounded at V while PSMC and PD-sat exceed it on the same move
        v_fl = _get(scen, "collision", "fl-vb-psmc", "max_approach_velocity_rad_s")
        v_ps = _get(scen, "collision", "psmc", "max_approach_velocity_rad_s")
        v_pd = _get(scen, "collision", "pd-sat", "max_approach_velocity_rad_s")
        ok = v_fl <= vlim and v_ps > vlim and v_pd > vlim
        out.append(_entry(
            "Collision move: FL-VB-PSMC keeps the joint speed at V, PSMC and PD-sat exceed it (Fig. 6b)",
            "3 rad/s for FL-VB-PSMC (V = 3), 5.3 rad/s for PSMC and PD-sat",
            f"fl-vb-psmc {v_fl:.3f}, psmc {v_ps:.3f}, pd-sat {v_pd:.3f} rad/s (V + {100 * tol:g} % = {vlim:.3f})",
            ok, "The proxy is bounded at V (eq. 6) but the joint overshoots it through the PID coupling "
                "(see the free-motion entry)" if v_fl > vlim else
                "With this robot's collision torque limit and inertia, PSMC/PD-sat do not accelerate "
                "above V before the obstacle."))
        # 5. Fig. 6c: lower peak contact force for FL-VB-PSMC (design V) than PD-sat, paper -32 %
        f_fl = _get(scen, "collision", "fl-vb-psmc", "peak_contact_force_n")
        f_pd = _get(scen, "collision", "pd-sat", "peak_contact_force_n")
        f_hi = _get(scen, "collision", "fl-vb-psmc-high-v", "peak_contact_force_n")
        f_ps = _get(scen, "collision", "psmc", "peak_contact_force_n")
        m_fl = _get(scen, "collision", "fl-vb-psmc", "mean_contact_force_n")
        m_pd = _get(scen, "collision", "pd-sat", "mean_contact_force_n")
        red = 1.0 - f_fl / f_pd if f_pd > 0 else math.nan
        red_m = 1.0 - m_fl / m_pd if m_pd > 0 else math.nan
        out.append(_entry(
            "Lower contact force for FL-VB-PSMC at the design V than for PD-sat (Fig. 6c)",
            "32 % lower normal contact force",
            f"peak {f_fl:.2f} N vs {f_pd:.2f} N ({100 * red:.0f} % lower); mean in contact {m_fl:.2f} N vs "
            f"{m_pd:.2f} N ({100 * red_m:.0f} % lower); peaks of the other runs: high V {f_hi:.2f} N, "
            f"psmc {f_ps:.2f} N (impact peaks on a stiff load cell are sensitive to the impact instant)",
            red > 0, "In the model the quasi-static contact force is set by the torque limit that all "
                     "controllers share (F/L at the tip), so only the impact transient can differ."))
        # 6. Fig. 6a/d: less link deformation with FL-VB-PSMC than PSMC / PD-sat; less with lower V
        s_fl = _get(scen, "collision", "fl-vb-psmc", "contact_strain_max")
        s_hi = _get(scen, "collision", "fl-vb-psmc-high-v", "contact_strain_max")
        s_ps = _get(scen, "collision", "psmc", "contact_strain_max")
        s_pd = _get(scen, "collision", "pd-sat", "contact_strain_max")
        out.append(_entry(
            "Less link deformation in contact with FL-VB-PSMC than with PSMC and PD-sat (Fig. 6d)",
            "FL-VB-PSMC deforms the link least",
            f"max |strain| in contact: fl-vb-psmc {s_fl:.3g}, psmc {s_ps:.3g}, pd-sat {s_pd:.3g}",
            s_fl < s_ps and s_fl < s_pd,
            "The peak strain in contact is set by the impact and by the shared torque limit; in the "
            "model the strain feedback does not lower it for this geometry."))
        out.append(_entry(
            "Lowering V lowers the link deformation in contact (Fig. 6d)",
            "FL-VB-PSMC with V = 3 deforms the link less than with V = 5",
            f"max |strain| in contact: V design {s_fl:.4g}, higher V {s_hi:.4g} "
            f"(criterion: at least 1 % lower)",
            s_fl < 0.99 * s_hi,
            "In the model the largest strain in contact is the quasi-static bend under the shared torque "
            "limit (the tip held by the load cell, the joint pushed with F), the same for both V; the "
            "approach speed changes the impact force, not this bend."))
        # 7. after release: overdamped PSMC and FL-VB-PSMC, oscillatory PD-sat
        def od(key):
            o = _get(scen, "collision", key, "recovery_overshoot_rad")
            n = _get(scen, "collision", key, "recovery_oscillations")
            return o, n, (o <= band and n == 0)
        o_fl, n_fl, od_fl = od("fl-vb-psmc")
        o_ps, n_ps, od_ps = od("psmc")
        o_pd, n_pd, od_pd = od("pd-sat")
        ok = od_fl and od_ps and not od_pd
        why = []
        if not od_fl:
            vc = _get(scen, "collision", "fl-vb-psmc", "recovery_max_v_c_rad_s")
            sat = _get(scen, "collision", "fl-vb-psmc", "recovery_saturated_fraction")
            sc = _get(scen, "collision", "fl-vb-psmc", "contact_strain_static")
            why.append(f"FL-VB-PSMC: the link, bent by the load cell (strain {sc:.3g} at the gauge), springs "
                       f"back at the release and the band-passed strain drives the proxy (max |v_c| "
                       f"{vc:.3g} rad/s{', beyond V: clipped by the velocity bound' if vc > velocity_limit else ''}; "
                       f"VB torque at the collision limit {100 * sat:.0f} % of the recovery), so the joint "
                       f"moves with the link's first mode while damping it and passes its final angle; "
                       f"PSMC has no strain feedback and does not")
        if not od_ps:
            why.append("PSMC overshoots: the release transient of the flexible link excites the joint")
        if od_pd:
            why.append("PD-sat does not overshoot here: the distance left after the release is small "
                       "compared with K_p/K_d dynamics at this torque limit")
        out.append(_entry(
            "After the release: overdamped recovery for PSMC and FL-VB-PSMC, oscillatory for PD-sat (Fig. 6a)",
            "PSMC and FL-VB-PSMC overdamped, PD-sat aggressive and oscillatory",
            f"overshoot / crossings: fl-vb-psmc {math.degrees(o_fl):.2f} deg / {n_fl:.0f}, psmc "
            f"{math.degrees(o_ps):.2f} deg / {n_ps:.0f}, pd-sat {math.degrees(o_pd):.2f} deg / {n_pd:.0f} "
            f"(overdamped: overshoot <= {math.degrees(band):.2f} deg and no crossing)",
            ok, "; ".join(why)))
    else:
        for c in ("Collision move: speed bounded at V (Fig. 6b)", "Lower contact force (Fig. 6c)",
                  "Less link deformation (Fig. 6d)", "Overdamped recovery after the release (Fig. 6a)"):
            out.append(_entry(c, "", "not run", None))

    if hp:
        d = _get(scen, "human_push", "fl-vb-psmc", "max_displacement_rad")
        o = _get(scen, "human_push", "fl-vb-psmc", "recovery_overshoot_rad")
        n = _get(scen, "human_push", "fl-vb-psmc", "recovery_oscillations")
        r = _get(scen, "human_push", "fl-vb-psmc", "residual_vibration_strain")
        lim = req["residual_vibration_strain"]
        ok = o <= band and n == 0 and (lim is None or r <= lim)
        out.append(_entry(
            "Smooth, overdamped, vibration-free recovery from a large push (Fig. 7, region B)",
            "recovery from up to 144 deg error, overdamped and vibration-free",
            f"displaced {math.degrees(d):.0f} deg; overshoot {math.degrees(o):.2f} deg, {n:.0f} crossings, "
            f"residual strain {r:.3g}",
            ok, "While the proxy sits on the velocity bound during the recovery, v_c is clipped with it "
                "(the strain feedback enters before the saturation, eq. 17), so the link vibration "
                "excited by the stop at the turning point is not damped until the proxy leaves the bound; "
                "or the joint passes the reference."))
    else:
        out.append(_entry("Overdamped recovery from a large push (Fig. 7)", "", "not run", None))
    return out
