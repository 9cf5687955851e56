"""Automatic comparison with the paper's claims (Sec. V, Figs. 4-7).

Each claim is evaluated on the simulated metrics with a fixed, documented rule (docs/verify.md,
"Paper claims"), fixed before the run:

- a claim whose premise does not hold for this parameter set or run (V = inf, no deflection
  compensation, no strain feedback, no contact, a move that never asks for more than V) is
  ``"applicable": false`` with ``"reappeared": null``;
  a claim whose scenario was not run has ``"applicable": null`` and ``"reappeared": null``;
- every claim compares like with like: the same statistic with and without the feature;
- a comparison "A is lower than B" reappears only when ``1 - A/B >= claim_margin`` (requirements,
  default 0.10), the same rule for every such claim; a bound "A stays within B" reappears when
  ``A <= B`` within the tolerance of the requirement that states the bound (``velocity_tolerance`` for
  V, ``tip_error_m`` for the tip);
- the paper's figure is shown beside fltune's (``paper_value``, ``fltune_value``);
- an explanation of a claim that does not reappear is built from the metrics of the run that produced
  it; every number it quotes is listed in ``evidence`` as ``{"scenario", "run", "metric", "value"}``
  (tests check each against the metrics and the text).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["paper_comparison", "claim_features", "PAPER_FORCE_REDUCTION"]

#: Fig. 6(c): the normal contact force of FL-VB-PSMC (V = 3 rad/s) relative to PD-sat, "32 % reduction".
PAPER_FORCE_REDUCTION = 0.32


def _get(scen: dict, name: str, key: str, metric: str) -> float:
    try:
        return float(scen[name][key][metric])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _req(req, key: str, default: float) -> float:
    try:
        v = req[key]
    except (KeyError, TypeError):
        v = None
    return float(v) if v is not None else float(default)


def reduction(a: float, b: float) -> float:
    """``1 - a/b``: the fraction by which ``a`` is lower than ``b`` (NaN unless b > 0 and both finite)."""
    if not (math.isfinite(a) and math.isfinite(b)) or b <= 0:
        return math.nan
    return 1.0 - a / b


def claim_features(params: dict | None) -> dict:
    """The premises a parameter set gives the claims: deflection compensation and strain feedback on."""
    if not params:
        return {"deflection_compensation": True, "strain_feedback": True}
    mode = str((params.get("deflection") or {}).get("mode", "off"))
    d = params.get("deflection") or {}
    offsets = (d.get("table") or {}).get("offset_rad") or []
    coef = float(d.get("coefficient_rad") or 0.0)
    if mode == "table":
        comp = any(abs(float(v)) > 0 for v in offsets)
    elif mode == "first-order":
        comp = coef != 0.0
    else:
        comp = False
    k_s = float((params.get("strain_feedback") or {}).get("gain") or 0.0)
    return {"deflection_compensation": bool(comp), "strain_feedback": k_s != 0.0}


class _Evidence:
    """Numbers quoted by an explanation, each traced to the metric it came from."""

    def __init__(self, scen: dict, name: str):
        self.scen, self.name, self.items = scen, name, []

    def __call__(self, run: str, metric: str, fmt: str = ".3g", scale: float = 1.0) -> str:
        v = _get(self.scen, self.name, run, metric)
        self.items.append({"scenario": self.name, "run": run, "metric": metric, "value": v,
                           "scale": scale, "format": fmt})
        return format(v * scale, fmt)


def _entry(claim: str, paper: str, observed: str, ok, why_not: str = "", *, applicable=True,
           paper_value=None, fltune_value=None, margin=None, rule: str = "", statistic: str = "",
           evidence=None) -> dict[str, Any]:
    reappeared = None if (applicable is not True or ok is None) else bool(ok)
    return {"claim": claim, "paper": paper, "observed": observed,
            "reappeared": reappeared,
            "explanation": why_not if reappeared is False else "",
            "applicable": applicable, "statistic": statistic, "paper_value": paper_value,
            "fltune_value": fltune_value, "margin": margin, "rule": rule,
            "evidence": list(evidence.items) if (evidence is not None and reappeared is False) else []}


def _not_run(claim: str) -> dict[str, Any]:
    return _entry(claim, "", "not run", None, applicable=None)


def _not_applicable(claim: str, paper: str, why: str) -> dict[str, Any]:
    return _entry(claim, paper, f"not applicable: {why}", None, applicable=False)


def _lower_rule(margin: float) -> str:
    return f"reappears when 1 - A/B >= claim_margin = {margin:g}"


def _fig5_claim(scen, velocity_limit, tol, predicted_speed_ratio):
    """Fig. 5: the joint speed stays at V when the reference asks for more."""
    c5 = "Free motion: the joint speed stays at V when the reference asks for more (Fig. 5)"
    vd = _get(scen, "free_motion", "fl-vb-psmc", "max_demanded_velocity_rad_s")
    if not math.isfinite(velocity_limit):
        return _not_applicable(c5, "velocity constrained at V", "V = inf: no velocity bound")
    elif not vd > velocity_limit:
        return _not_applicable(c5, "velocity constrained at V",
                               f"the reference never asks for more than V ({vd:.3f} rad/s)")
    else:
        ev = _Evidence(scen, "free_motion")
        vlim = velocity_limit * (1.0 + tol)
        v = _get(scen, "free_motion", "fl-vb-psmc", "max_joint_velocity_rad_s")
        vp = _get(scen, "free_motion", "fl-vb-psmc", "max_proxy_velocity_rad_s")
        v_nosf = _get(scen, "free_motion", "vb-psmc", "max_joint_velocity_rad_s")
        same = math.isfinite(v_nosf) and abs(v_nosf - v) <= tol * velocity_limit
        why = (f"The proxy velocity is bounded by V (eq. 6): {ev('fl-vb-psmc', 'max_proxy_velocity_rad_s')} "
               f"rad/s here. The joint follows the proxy through the PID coupling, whose zero (K_d s + K_p) "
               f"makes the joint overshoot a velocity step of the proxy: "
               f"{ev('fl-vb-psmc', 'max_joint_velocity_rad_s')} rad/s with strain feedback, "
               f"{ev('vb-psmc', 'max_joint_velocity_rad_s')} rad/s without (vb-psmc)"
               + (", so it is the coupling, not the vibration loop." if same else
                  ", so the vibration loop changes it too."))
        if predicted_speed_ratio is not None:
            why += (f" Design predicts it from the linear rigid-joint coupling: a peak of "
                    f"{predicted_speed_ratio:.3g} V for a proxy velocity step "
                    f"(checks.joint_speed_peak_ratio_rigid); it depends on the joint inertia and on K_d.")
        return _entry(
            c5, f"velocity constrained at V = {velocity_limit:g} rad/s",
            f"max joint speed {v:.3f} rad/s (proxy {vp:.3f} rad/s; vb-psmc without strain feedback "
            f"{v_nosf:.3f} rad/s) for a demanded {vd:.3f} rad/s (V + {100 * tol:g} % = {vlim:.3f})",
            v <= vlim, why, paper_value=velocity_limit, fltune_value=v, margin=tol,
            rule="bound: reappears when max joint speed <= V (1 + velocity_tolerance)",
            statistic="max |joint speed| in free motion, rad/s", evidence=ev)


def _fig4a_claim(scen, tip_lim, margin, feats):
    """Fig. 4a: tip error within the requirement with deflection compensation, clearly more without."""
    c4 = "Tip error within 2 mm with deflection compensation, clearly more without (Fig. 4a)"
    if not feats["deflection_compensation"]:
        return _not_applicable(c4, "max error 2 mm with FL-VB-PSMC",
                               "the parameter set has no deflection compensation")
    else:
        ev = _Evidence(scen, "free_motion")
        e_fl = _get(scen, "free_motion", "fl-vb-psmc", "tip_error_max_m")
        e_nd = _get(scen, "free_motion", "vb-psmc-no-deflection", "tip_error_max_m")
        s_fl = _get(scen, "free_motion", "fl-vb-psmc", "tip_error_static_m")
        s_nd = _get(scen, "free_motion", "vb-psmc-no-deflection", "tip_error_static_m")
        red = reduction(e_fl, e_nd)
        ok = e_fl <= tip_lim and red >= margin
        why = (f"Max tip error after settling {ev('fl-vb-psmc', 'tip_error_max_m', '.3f', 1e3)} mm with "
               f"compensation against {ev('vb-psmc-no-deflection', 'tip_error_max_m', '.3f', 1e3)} mm "
               f"without (static parts {ev('fl-vb-psmc', 'tip_error_static_m', '.3f', 1e3)} mm and "
               f"{ev('vb-psmc-no-deflection', 'tip_error_static_m', '.3f', 1e3)} mm): "
               + ("the compensated error exceeds the tip-error requirement"
                  if not e_fl <= tip_lim else
                  "without compensation the static part is only "
                  f"{100 * s_nd / e_nd if e_nd > 0 else math.nan:.0f} % of the max error; the rest, which "
                  "compensation does not remove, keeps the maximum within the margin"))
        return _entry(
            c4, "max error 2 mm with FL-VB-PSMC; a visible static gravity error without compensation",
            f"max tip error fl-vb-psmc {1e3 * e_fl:.3f} mm vs vb-psmc-no-deflection {1e3 * e_nd:.3f} mm "
            f"({100 * red:.0f} % lower; static {1e3 * s_fl:.3f} vs {1e3 * s_nd:.3f} mm; limit "
            f"{1e3 * tip_lim:g} mm)",
            ok, why, paper_value=0.002, fltune_value=e_fl, margin=margin,
            rule=f"max error <= tip_error_m and {_lower_rule(margin)} (A: with, B: without compensation)",
            statistic="max tip error after settling, every hold, m", evidence=ev)


def _fig4b_claim(scen, margin, feats, resid_lim):
    """Fig. 4b: strain feedback suppresses the residual vibration."""
    c4b = "Strain feedback suppresses the residual vibration (Fig. 4b)"
    if not feats["strain_feedback"]:
        return _not_applicable(c4b, "oscillations suppressed with vibration control",
                               "the parameter set has no strain feedback (K_s = 0)")
    else:
        ev = _Evidence(scen, "free_motion")
        r_fl = _get(scen, "free_motion", "fl-vb-psmc", "residual_vibration_strain")
        r_vb = _get(scen, "free_motion", "vb-psmc", "residual_vibration_strain")
        red = reduction(r_fl, r_vb)
        why = (f"Residual strain amplitude {ev('fl-vb-psmc', 'residual_vibration_strain')} with strain "
               f"feedback against {ev('vb-psmc', 'residual_vibration_strain')} without ({100 * red:.0f} % "
               f"lower, margin {100 * margin:g} %)"
               + (f"; both are below the residual-vibration requirement {resid_lim:.3g}: the steps leave "
                  f"little ringing to suppress." if resid_lim is not None and max(r_fl, r_vb) <= resid_lim
                  else "."))
        return _entry(
            c4b, "oscillations suppressed with vibration control, ringing without",
            f"residual strain amplitude fl-vb-psmc {r_fl:.3g}, vb-psmc (no strain feedback) {r_vb:.3g} "
            f"({100 * red:.0f} % lower)",
            red >= margin, why, paper_value=None, fltune_value=red, margin=margin,
            rule=_lower_rule(margin) + " (A: with, B: without strain feedback)",
            statistic="residual strain half peak-to-peak after settling (detrended)", evidence=ev)


def _free_motion_claims(scen, velocity_limit, tol, tip_lim, margin, feats, predicted_speed_ratio,
                        resid_lim=None):
    return [_fig5_claim(scen, velocity_limit, tol, predicted_speed_ratio),
            _fig4a_claim(scen, tip_lim, margin, feats),
            _fig4b_claim(scen, margin, feats, resid_lim)]


def _force_claim(scen, margin, velocity_limit):
    claim = "Lower contact force for FL-VB-PSMC at the design V than for PD-sat (Fig. 6c)"
    paper = "32 % lower normal contact force (FL-VB-PSMC V = 3 vs PD-sat), load-cell measurement"
    ev = _Evidence(scen, "collision")
    f_fl = _get(scen, "collision", "fl-vb-psmc", "peak_contact_force_n")
    f_pd = _get(scen, "collision", "pd-sat", "peak_contact_force_n")
    j_fl = _get(scen, "collision", "fl-vb-psmc", "contact_impulse_n_s")
    j_pd = _get(scen, "collision", "pd-sat", "contact_impulse_n_s")
    if not math.isfinite(velocity_limit):
        return _not_applicable(claim, paper, "V = inf: the paper attributes the lower force to the velocity "
                                             "boundary layer, which this set does not have")
    if not (j_fl > 0 and j_pd > 0):
        return _not_applicable(claim, paper, "no contact in one of the runs")
    bw = _get(scen, "collision", "fl-vb-psmc", "load_cell_bandwidth_hz")
    r_pk, r_j = reduction(f_fl, f_pd), reduction(j_fl, j_pd)
    q_fl = _get(scen, "collision", "fl-vb-psmc", "quasi_static_contact_force_n")
    q_pd = _get(scen, "collision", "pd-sat", "quasi_static_contact_force_n")
    raw_fl = _get(scen, "collision", "fl-vb-psmc", "raw_peak_contact_force_n")
    raw_pd = _get(scen, "collision", "pd-sat", "raw_peak_contact_force_n")
    ok = r_pk >= margin and r_j >= margin
    parts = []
    if not r_pk >= margin:
        parts.append(f"the {bw:g} Hz load-cell peak is {ev('fl-vb-psmc', 'peak_contact_force_n')} N vs "
                     f"{ev('pd-sat', 'peak_contact_force_n')} N (impact speeds "
                     f"{ev('fl-vb-psmc', 'impact_velocity_rad_s')} vs {ev('pd-sat', 'impact_velocity_rad_s')} "
                     f"rad/s)")
    if not r_j >= margin:
        r_q = reduction(q_fl, q_pd)
        same = math.isfinite(r_q) and abs(r_q) < margin
        parts.append(f"the impulse over the contact is {ev('fl-vb-psmc', 'contact_impulse_n_s')} N s vs "
                     f"{ev('pd-sat', 'contact_impulse_n_s')} N s; most of it is the quasi-static force "
                     f"{ev('fl-vb-psmc', 'quasi_static_contact_force_n')} N vs "
                     f"{ev('pd-sat', 'quasi_static_contact_force_n')} N ({100 * abs(r_q):.1f} % apart)"
                     + (f", which the shared collision torque limit "
                        f"{ev('fl-vb-psmc', 'torque_limit_nm')} N m holds against the load cell for both"
                        if same else ""))
    v_app = _get(scen, "collision", "fl-vb-psmc", "max_pre_contact_velocity_rad_s")
    if parts and v_app < velocity_limit:
        parts.append(f"V never binds before the contact (fl-vb-psmc approaches at "
                     f"{ev('fl-vb-psmc', 'max_pre_contact_velocity_rad_s')} rad/s, below V = "
                     f"{velocity_limit:g} rad/s): the collision torque limit, not V, sets the impact speed")
    why = "In the model " + "; ".join(parts) + "." if parts else ""
    return _entry(
        claim, paper,
        f"load cell ({bw:g} Hz) peak {f_fl:.2f} N vs {f_pd:.2f} N ({100 * r_pk:.0f} % lower); impulse "
        f"{j_fl:.3g} N s vs {j_pd:.3g} N s ({100 * r_j:.0f} % lower); paper 32 % lower. Quasi-static "
        f"{q_fl:.2f} N vs {q_pd:.2f} N; raw sub-step peaks {raw_fl:.1f} N vs {raw_pd:.1f} N",
        ok, why, paper_value=PAPER_FORCE_REDUCTION, fltune_value={"peak": r_pk, "impulse": r_j},
        margin=margin, rule=_lower_rule(margin) + " for the load-cell peak and for the impulse "
                            "(A: fl-vb-psmc, B: pd-sat)",
        statistic="reduction of the load-cell peak and of the contact impulse vs pd-sat", evidence=ev)


def _strain_claims(scen, margin, velocity_limit, v_high):
    out = []
    s = {k: _get(scen, "collision", k, "contact_strain_static")
         for k in ("fl-vb-psmc", "fl-vb-psmc-high-v", "psmc", "pd-sat")}
    c1 = "Less static link deformation in contact with FL-VB-PSMC than with PSMC and PD-sat (Fig. 6d)"
    p1 = "FL-VB-PSMC deforms the link least (Fig. 6(d), static strain)"
    if not math.isfinite(velocity_limit):
        out.append(_not_applicable(c1, p1, "V = inf: the paper attributes the lower deformation to the "
                                           "velocity boundary layer, which this set does not have"))
    elif not all(math.isfinite(s[k]) for k in ("fl-vb-psmc", "psmc", "pd-sat")):
        out.append(_not_applicable(c1, p1, "no quasi-static contact in one of the runs"))
    else:
        ev = _Evidence(scen, "collision")
        q = {k: _get(scen, "collision", k, "quasi_static_contact_force_n") for k in s}
        r_ps, r_pd = reduction(s["fl-vb-psmc"], s["psmc"]), reduction(s["fl-vb-psmc"], s["pd-sat"])
        why = (f"Static strain at the gauge {ev('fl-vb-psmc', 'contact_strain_static')} (fl-vb-psmc), "
               f"{ev('psmc', 'contact_strain_static')} (psmc), {ev('pd-sat', 'contact_strain_static')} "
               f"(pd-sat), under quasi-static forces {ev('fl-vb-psmc', 'quasi_static_contact_force_n', '.2f')}, "
               f"{ev('psmc', 'quasi_static_contact_force_n', '.2f')}, "
               f"{ev('pd-sat', 'quasi_static_contact_force_n', '.2f')} N"
               + (": the forces are within the margin of each other (the shared torque limit holds the tip "
                  "on the load cell whatever the controller), and so is the static bend."
                  if all(abs(reduction(q[a], q[b])) < margin for a, b in (("fl-vb-psmc", "psmc"),
                                                                         ("fl-vb-psmc", "pd-sat")))
                  else "."))
        out.append(_entry(
            c1, p1,
            f"static strain in contact: fl-vb-psmc {s['fl-vb-psmc']:.4g}, psmc {s['psmc']:.4g} "
            f"({100 * r_ps:.1f} % lower), pd-sat {s['pd-sat']:.4g} ({100 * r_pd:.1f} % lower)",
            r_ps >= margin and r_pd >= margin, why, paper_value=None,
            fltune_value={"vs_psmc": r_ps, "vs_pd_sat": r_pd}, margin=margin,
            rule=_lower_rule(margin) + " against each of psmc and pd-sat",
            statistic="mean |strain| over the quasi-static contact window", evidence=ev))
    c2 = "Lowering V lowers the static link deformation in contact (Fig. 6d)"
    p2 = "FL-VB-PSMC with V = 3 deforms the link less than with V = 5 (static strain)"
    if not (math.isfinite(velocity_limit) and math.isfinite(v_high) and v_high > velocity_limit):
        out.append(_not_applicable(c2, p2, "V = inf: the two runs have the same (no) bound"))
    elif not (math.isfinite(s["fl-vb-psmc"]) and math.isfinite(s["fl-vb-psmc-high-v"])):
        out.append(_not_applicable(c2, p2, "no quasi-static contact in one of the runs"))
    elif not _get(scen, "collision", "fl-vb-psmc-high-v", "max_pre_contact_velocity_rad_s") > velocity_limit:
        v_hi_run = _get(scen, "collision", "fl-vb-psmc-high-v", "max_pre_contact_velocity_rad_s")
        out.append(_not_applicable(c2, p2, f"the high-V run approaches at {v_hi_run:.3f} rad/s, never above "
                                           f"the design V = {velocity_limit:g} rad/s: the two runs do not "
                                           f"differ in V"))
    else:
        ev = _Evidence(scen, "collision")
        r = reduction(s["fl-vb-psmc"], s["fl-vb-psmc-high-v"])
        why = (f"Static strain {ev('fl-vb-psmc', 'contact_strain_static', '.4g')} at V = "
               f"{velocity_limit:g} rad/s and {ev('fl-vb-psmc-high-v', 'contact_strain_static', '.4g')} at "
               f"V = {v_high:g} rad/s, under quasi-static forces "
               f"{ev('fl-vb-psmc', 'quasi_static_contact_force_n', '.2f')} N and "
               f"{ev('fl-vb-psmc-high-v', 'quasi_static_contact_force_n', '.2f')} N"
               + (": once the proxy has stopped against the obstacle V no longer enters the torque, so "
                  "the same force holds the same static bend; V changes the approach (impact speeds "
                  f"{ev('fl-vb-psmc', 'impact_velocity_rad_s')} and "
                  f"{ev('fl-vb-psmc-high-v', 'impact_velocity_rad_s')} rad/s)."
                  if abs(reduction(_get(scen, 'collision', 'fl-vb-psmc', 'quasi_static_contact_force_n'),
                                   _get(scen, 'collision', 'fl-vb-psmc-high-v',
                                        'quasi_static_contact_force_n'))) < margin
                  else ": the static bend does not follow the quasi-static force here."))
        out.append(_entry(
            c2, p2,
            f"static strain in contact: V = {velocity_limit:g} {s['fl-vb-psmc']:.4g}, V = {v_high:g} "
            f"{s['fl-vb-psmc-high-v']:.4g} ({100 * r:.1f} % lower)",
            r >= margin, why, paper_value=None, fltune_value=r, margin=margin,
            rule=_lower_rule(margin) + " (A: design V, B: higher V)",
            statistic="mean |strain| over the quasi-static contact window", evidence=ev))
    return out


def _recovery_claim(scen, band, velocity_limit):
    claim = "After the release: overdamped recovery for PSMC and FL-VB-PSMC, oscillatory for PD-sat (Fig. 6a)"
    paper = "PSMC and FL-VB-PSMC overdamped, PD-sat aggressive and oscillatory"
    if not all(_get(scen, "collision", k, "contact_impulse_n_s") > 0 for k in ("fl-vb-psmc", "psmc", "pd-sat")):
        return _not_applicable(claim, paper, "no contact in one of the runs: nothing to recover from")
    ev = _Evidence(scen, "collision")

    def od(key):
        o = _get(scen, "collision", key, "recovery_overshoot_rad")
        n = _get(scen, "collision", key, "recovery_oscillations")
        return o, n, (o <= band and n == 0)
    o_fl, n_fl, od_fl = od("fl-vb-psmc")
    o_ps, n_ps, od_ps = od("psmc")
    o_pd, n_pd, od_pd = od("pd-sat")
    why = []
    deg = 180 / math.pi
    if not od_fl:
        vc = _get(scen, "collision", "fl-vb-psmc", "recovery_max_v_c_rad_s")
        txt = (f"FL-VB-PSMC passes its final angle by {ev('fl-vb-psmc', 'recovery_overshoot_rad', '.2f', deg)} "
               f"deg with {ev('fl-vb-psmc', 'recovery_oscillations', '.0f')} crossing(s): the link, bent by the "
               f"load cell (static strain {ev('fl-vb-psmc', 'contact_strain_static')} at the gauge), springs "
               f"back at the release (joint speed {ev('fl-vb-psmc', 'springback_max_joint_velocity_rad_s')} "
               f"rad/s within half a first-mode period)")
        if vc > 1e-6:
            txt += (f" and the band-passed strain drives the proxy (max |v_c| "
                    f"{ev('fl-vb-psmc', 'recovery_max_v_c_rad_s')} rad/s"
                    f"{', beyond V: clipped by the velocity bound' if vc > velocity_limit else ''}; VB torque "
                    f"at the collision limit {ev('fl-vb-psmc', 'recovery_saturated_fraction', '.0f', 100)} % "
                    f"of the recovery)")
        else:
            txt += " (no strain feedback acts: v_c stays 0)"
        why.append(txt)
    if not od_ps:
        why.append(f"PSMC passes its final angle by {ev('psmc', 'recovery_overshoot_rad', '.2f', deg)} deg with "
                   f"{ev('psmc', 'recovery_oscillations', '.0f')} crossing(s) after the spring-back "
                   f"({ev('psmc', 'springback_max_joint_velocity_rad_s')} rad/s)")
    if od_pd:
        why.append(f"PD-sat recovers from {ev('pd-sat', 'recovery_initial_error_rad', '.2f', deg)} deg without "
                   f"passing its final angle by more than the band "
                   f"({ev('pd-sat', 'recovery_overshoot_rad', '.2f', deg)} deg, "
                   f"{ev('pd-sat', 'recovery_oscillations', '.0f')} crossings)")
    return _entry(
        claim, paper,
        f"overshoot / crossings: fl-vb-psmc {math.degrees(o_fl):.2f} deg / {n_fl:.0f}, psmc "
        f"{math.degrees(o_ps):.2f} deg / {n_ps:.0f}, pd-sat {math.degrees(o_pd):.2f} deg / {n_pd:.0f} "
        f"(overdamped: overshoot <= {math.degrees(band):.2f} deg and no crossing)",
        od_fl and od_ps and not od_pd, "; ".join(why), paper_value=None,
        fltune_value={"fl-vb-psmc": o_fl, "psmc": o_ps, "pd-sat": o_pd}, margin=band,
        rule="overdamped: overshoot <= recovery_overshoot_rad and no target crossing",
        statistic="overshoot past the final angle after the release, rad", evidence=ev)


def _collision_speed_claim(scen, velocity_limit, tol, margin):
    claim = "Collision move: FL-VB-PSMC keeps the joint speed at V, PSMC and PD-sat exceed it (Fig. 6b)"
    paper = "3 rad/s for FL-VB-PSMC (V = 3), 5.3 rad/s for PSMC and PD-sat"
    if not math.isfinite(velocity_limit):
        return _not_applicable(claim, paper, "V = inf: no velocity bound")
    ev = _Evidence(scen, "collision")
    vlim = velocity_limit * (1.0 + tol)
    key = "max_pre_contact_velocity_rad_s"
    v_fl, v_ps, v_pd = (_get(scen, "collision", k, key) for k in ("fl-vb-psmc", "psmc", "pd-sat"))
    if not math.isfinite(v_fl):     # older metrics without the pre-contact speed
        key = "max_approach_velocity_rad_s"
        v_fl, v_ps, v_pd = (_get(scen, "collision", k, key) for k in ("fl-vb-psmc", "psmc", "pd-sat"))
    if not max(v_ps, v_pd) > velocity_limit:
        return _not_applicable(claim, paper, f"the move never asks for more than V under the collision torque "
                                             f"limit: psmc {v_ps:.3f}, pd-sat {v_pd:.3f} rad/s before the "
                                             f"contact, V = {velocity_limit:g} rad/s")
    v_exceed = velocity_limit * (1.0 + margin)
    ok = v_fl <= vlim and v_ps >= v_exceed and v_pd >= v_exceed
    if v_fl > vlim:
        why = (f"The proxy is bounded at V (eq. 6) but the joint reaches {ev('fl-vb-psmc', key)} rad/s before "
               f"the contact: it overshoots the proxy through the PID coupling (see the free-motion entry)")
    else:
        why = (f"Before the contact PSMC reaches {ev('psmc', key)} rad/s and PD-sat {ev('pd-sat', key)} "
               f"rad/s: with this robot's collision torque limit and inertia they do not accelerate far "
               f"enough above V before the obstacle")
    return _entry(
        claim, paper,
        f"max joint speed before the contact: fl-vb-psmc {v_fl:.3f}, psmc {v_ps:.3f}, pd-sat {v_pd:.3f} "
        f"rad/s (V + {100 * tol:g} % = {vlim:.3f}; exceeding: >= V (1 + claim_margin) = {v_exceed:.3f})",
        ok, why, paper_value={"fl-vb-psmc": 3.0, "psmc": 5.3, "pd-sat": 5.3},
        fltune_value={"fl-vb-psmc": v_fl, "psmc": v_ps, "pd-sat": v_pd}, margin=margin,
        rule="fl-vb-psmc <= V (1 + velocity_tolerance); psmc and pd-sat >= V (1 + claim_margin)",
        statistic="max |joint speed| before the first contact, rad/s", evidence=ev)


def _push_claim(scen, req, band, velocity_limit, feats):
    """Fig. 7 region B: smooth, overdamped, vibration-free recovery from a large push."""
    c7 = "Smooth, overdamped, vibration-free recovery from a large push (Fig. 7, region B)"
    ev = _Evidence(scen, "human_push")
    d = _get(scen, "human_push", "fl-vb-psmc", "max_displacement_rad")
    o = _get(scen, "human_push", "fl-vb-psmc", "recovery_overshoot_rad")
    n = _get(scen, "human_push", "fl-vb-psmc", "recovery_oscillations")
    r = _get(scen, "human_push", "fl-vb-psmc", "residual_vibration_strain")
    try:
        lim = req["residual_vibration_strain"]
    except (KeyError, TypeError):
        lim = None
    ok = o <= band and n == 0 and (lim is None or r <= lim)
    failed = []
    if not o <= band:
        failed.append(f"overshoot {ev('fl-vb-psmc', 'recovery_overshoot_rad', '.2f', 180 / math.pi)} deg > "
                      f"{math.degrees(band):.2f} deg")
    if not n == 0:
        failed.append(f"{ev('fl-vb-psmc', 'recovery_oscillations', '.0f')} crossing(s)")
    if lim is not None and not r <= lim:
        failed.append(f"residual strain {ev('fl-vb-psmc', 'residual_vibration_strain')} > requirement "
                      f"{lim:.3g}")
    why = ("Not met: " + ", ".join(failed) + f"; the recovery ran at up to "
           f"{ev('fl-vb-psmc', 'max_recovery_velocity_rad_s')} rad/s (V = {velocity_limit:g} rad/s)"
           + ("; the set has no strain feedback (K_s = 0) to damp the vibration the push excites."
              if not feats["strain_feedback"] else "."))
    return _entry(
        c7, "recovery from up to 144 deg error, overdamped and vibration-free",
        f"displaced {math.degrees(d):.0f} deg; overshoot {math.degrees(o):.2f} deg, {n:.0f} crossings, "
        f"residual strain {r:.3g}",
        ok, why, paper_value=math.radians(144.0), fltune_value=o, margin=band,
        rule="overdamped: overshoot <= recovery_overshoot_rad, no crossing, residual strain <= "
             "residual_vibration_strain",
        statistic="overshoot after the large push's release, rad", evidence=ev)


def paper_comparison(scen: dict, req, velocity_limit: float,
                     predicted_speed_ratio: float | None = None,
                     params: dict | None = None) -> list[dict[str, Any]]:
    """The paper's claims, each with what the simulation shows.

    Parameters
    ----------
    scen : the ``scenarios`` dict of the verify result (metrics per scenario and controller).
    req : resolved Requirements (``claim_margin``, ``velocity_tolerance``, ``tip_error_m``,
        ``recovery_overshoot_rad``, ``residual_vibration_strain``; a disabled one falls back to its
        default).
    velocity_limit : V, rad/s.
    predicted_speed_ratio : design's ``checks.joint_speed_peak_ratio_rigid`` (quoted in the Fig. 5
        explanation).
    params : the PARAMS dict (premises: deflection compensation, strain feedback); default: both on.

    Returns
    -------
    list of dict with ``claim``, ``paper``, ``observed``, ``reappeared`` (True / False / None),
    ``explanation``, ``applicable`` (True / False / None = not run), ``statistic``, ``paper_value``,
    ``fltune_value``, ``margin``, ``rule``, ``evidence``.
    """
    tol = _req(req, "velocity_tolerance", 0.05)
    band = _req(req, "recovery_overshoot_rad", math.radians(1.0))
    tip_lim = _req(req, "tip_error_m", 0.002)
    margin = _req(req, "claim_margin", 0.10)
    feats = claim_features(params)
    out = []
    if "free_motion" in scen:
        try:
            resid_lim = req["residual_vibration_strain"]
        except (KeyError, TypeError):
            resid_lim = None
        out += _free_motion_claims(scen, velocity_limit, tol, tip_lim, margin, feats, predicted_speed_ratio,
                                   resid_lim)
    else:
        out += [_not_run("Free motion: the joint speed stays at V (Fig. 5)"),
                _not_run("Tip error within 2 mm with deflection compensation (Fig. 4a)"),
                _not_run("Strain feedback suppresses the residual vibration (Fig. 4b)")]
    if "collision" in scen:
        v_high = _get(scen, "collision", "fl-vb-psmc-high-v", "velocity_limit_rad_s")
        if not math.isfinite(v_high):
            try:
                v_high = float(req["collision_high_velocity_rad_s"])
            except (KeyError, TypeError, ValueError):
                v_high = velocity_limit * 5.0 / 3.0
        out.append(_collision_speed_claim(scen, velocity_limit, tol, margin))
        out.append(_force_claim(scen, margin, velocity_limit))
        out += _strain_claims(scen, margin, velocity_limit, v_high)
        out.append(_recovery_claim(scen, band, velocity_limit))
    else:
        for c in ("Collision move: speed bounded at V (Fig. 6b)", "Lower contact force (Fig. 6c)",
                  "Less link deformation (Fig. 6d)", "Lowering V lowers the link deformation (Fig. 6d)",
                  "Overdamped recovery after the release (Fig. 6a)"):
            out.append(_not_run(c))
    out.append(_push_claim(scen, req, band, velocity_limit, feats) if "human_push" in scen
               else _not_run("Overdamped recovery from a large push (Fig. 7)"))
    return out
