"""The verify report: ``report.html`` (self-contained, printable), ``metrics.json`` and PNG plots.

The HTML opens with the verdict, then the designed parameters (units, sources, the paper's settings),
the checks grouped by kind, the paper comparison (the paper's figure beside fltune's), and the figures:
the design plots of the judged set (:mod:`fltune.stages.verify.report_design`) and the verify figures
(:mod:`fltune.stages.verify.report_plots`), each numbered, with a caption saying what to look for and which
checks it supports. Every PNG is embedded as a base64 data URI (one file to mail or archive) and also
written beside it. A print stylesheet gives a clean PDF from a browser. Output is deterministic: no
timestamps, PNG metadata stripped (:func:`fltune.plotting.png_bytes`).

Tables come from :mod:`fltune.stages.verify.report_tables`, the page template from
:mod:`fltune.stages.verify.report_template`.
"""

from __future__ import annotations

import base64
import math
import os
from pathlib import Path

from .report_tables import COMPARISON_COLUMNS, check_groups_of, fmt as _fmt  # noqa: F401 (re-exported)

__all__ = ["write_report", "render_html", "make_plots", "report_figures", "figure_group", "FIGURE_GROUPS",
           "COMPARISON_COLUMNS", "check_groups_of", "robust_requirement_rows", "ROBUST_REQUIREMENT_CHECKS", "DESIGN_CAPTIONS"]

#: PNG resolution of the report's figures, dots per inch
DPI = 90

#: design plot file -> (title, caption, checks it supports)
DESIGN_CAPTIONS = {
    "bode.png": ("Design: strain-loop Bode plot with the margins",
                 "Look for the gain margin below 0 dB at the -180 deg crossing and the phase margin at the 0 dB "
                 "crossover, at the nominal payload and at the payload where the K_s constraint binds.",
                 ["linear.strain_gain_margin_db", "linear.strain_phase_margin_deg"]),
    "nyquist.png": ("Design: Nyquist plot of the strain loop",
                    "The loop must not encircle -1 (the open loop is stable); the distance to -1 is the margin.",
                    ["linear.stable"]),
    "root_locus.png": ("Design: root locus over K_s",
                       "The closed-loop poles as K_s grows, per payload: x is the chosen K_s, o the sweep optimum, "
                       "the square the largest K_s that meets every constraint.",
                       ["linear.first_mode_damping_ratio", "linear.min_damping_ratio"]),
    "damping_vs_gain.png": ("Design: first-mode damping versus K_s",
                            "The worst-case first-mode damping over the payloads; the red line is the binding "
                            "constraint that limits K_s, the dashed line the chosen K_s.",
                            ["linear.first_mode_damping_ratio"]),
    "joint_sensitivity.png": ("Design: joint-loop sensitivity |S| and |T|",
                              "Peaks of |S| and |T| of the joint loop with the strain feedback closed; the title "
                              "gives the gain, phase and delay margins.",
                              ["linear.joint_gain_margin_db", "linear.joint_phase_margin_deg"]),
    "filter_bode.png": ("Design: the strain band-pass",
                        "The band-pass (eq. 32) must pass the first mode and stop the human band below it.",
                        ["linear.filter_band_contains_first_mode"]),
    "offset_map.png": ("Design: deflection compensation map",
                       "The joint offset that puts the gravity-deflected tip on the commanded ray (eq. 15); grey: "
                       "the payload schedule's rows.", ["free_motion.fl-vb-psmc.tip_error_max_m"]),
}

#: docs pages the report links to (relative to the repository, docs/*.md)
DOCS_PAGES = {"verify": "verify.md", "design": "design.md", "contracts": "contracts.md",
              "firmware": "firmware-integration.md"}


def _docs_links(report_dir) -> dict:
    """page -> href: relative to ``report_dir`` when the package sits in a repository checkout with its
    docs/, else the repository path ``docs/<page>``."""
    import fltune
    root = Path(fltune.__file__).resolve().parent.parent / "docs"
    out = {}
    for key, page in DOCS_PAGES.items():
        f = root / page
        if report_dir is not None and f.is_file():
            out[key] = os.path.relpath(f, Path(report_dir).resolve()).replace(os.sep, "/")
        else:
            out[key] = f"docs/{page}"
    return out


#: the report's figure groups in order: the design plots, the verify groups
#: (fltune.stages.verify.report_plots.VERIFY_GROUPS), the sensitivity study
FIGURE_GROUPS = ("design", "free_motion", "collision", "human_push", "robustness", "corners", "sensitivity")


def figure_group(group: str, result, params: dict | None = None, design_result=None) -> tuple[list[dict], str]:
    """The rendered figures of one group of :data:`FIGURE_GROUPS` (PNG bytes, unnumbered) and, for
    ``"design"``, the note why the design plots are left out ("" otherwise).

    Each group depends on ``result`` and ``params`` only, so groups can be drawn in separate
    processes and put together by :func:`report_figures` (``fltune tune`` does).
    """
    from fltune.plotting import png_bytes

    params = params if params is not None else getattr(result, "params", None)
    figs: list[dict] = []
    if group == "design":
        from .report_design import design_pngs
        dp, note = design_pngs(params, design_result, dpi=DPI)
        for name, png in dp.items():
            title, cap, chk = DESIGN_CAPTIONS.get(name, (name, "Design plot.", []))
            figs.append({"name": f"design_{name}", "png": png, "title": title, "caption": cap, "checks": chk,
                         "section": "Design of the judged parameter set"})
        return figs, note
    if group == "sensitivity":
        sens = getattr(result, "sensitivity", None)
        if sens:
            try:
                from .sensitivity import tornado_figure
            except ImportError:
                tornado_figure = None
            if tornado_figure is not None:
                figs.append({"name": "sensitivity_tornado.png", "png": png_bytes(tornado_figure(sens), dpi=DPI),
                             "title": "Sensitivity: which parameter moves each check's margin",
                             "caption": "Per check, the range of its margin over each parameter's sweep (widest on "
                                        "top); left of zero the check fails. 'flips at' names the value where it "
                                        "changes verdict.", "checks": [], "section": "Sensitivity"})
        return figs, ""
    from .report_plots import verify_group_figures
    for f in verify_group_figures(result, params, group):
        figs.append({"name": f.name, "png": png_bytes(f.fig, dpi=DPI), "title": f.title, "caption": f.caption,
                     "checks": list(f.checks), "section": "Verification"})
    return figs, ""


def report_figures(result, params: dict | None = None, design_result=None,
                   rendered: dict | None = None) -> tuple[list[dict], str]:
    """Every figure of the report, numbered in order: the design plots, then the verify figures, then
    the sensitivity study when the result carries one.

    Parameters
    ----------
    rendered : dict, optional
        group -> :func:`figure_group`'s ``(figures, note)`` already drawn (elsewhere); the other groups
        are drawn here.

    Returns
    -------
    (figures, note)
        ``figures``: dicts ``name``, ``png`` (bytes), ``number``, ``title``, ``caption``, ``checks``,
        ``section``; ``note``: why the design plots are left out ("" when they are in).
    """
    figs: list[dict] = []
    note = ""
    for g in FIGURE_GROUPS:
        got, n = (rendered or {}).get(g) or figure_group(g, result, params, design_result)
        figs += [dict(f) for f in got]
        note = note or n
    for i, f in enumerate(figs, 1):
        f["number"] = i
    return figs, note


def make_plots(result, params: dict | None = None, design_result=None) -> dict[str, bytes]:
    """PNG bytes per file name of every figure of the report."""
    return {f["name"]: f["png"] for f in report_figures(result, params, design_result)[0]}


def _check_rows(checks, fig_of: dict) -> list:
    from .report_tables import check_value_text
    groups = check_groups_of(checks)
    for g in groups:
        rows = []
        for c in g["checks"]:
            val, lim = check_value_text(c)
            rows.append({"name": c.name, "value_text": val, "limit_text": lim, "passed": c.passed,
                         "cmp": {"<=": "≤", ">=": "≥", "is": "is"}.get(c.comparison, c.comparison),
                         "unit_text": "" if c.unit in ("1", "bool") else c.unit, "detail": c.detail,
                         "figures": fig_of.get(c.name, [])})
        g["checks"] = rows
    return groups


def _linear_rows(lin: dict) -> tuple[list, list, str]:
    header = ["payload (kg)", "stable", "max |z|", "min ζ (all poles)", "f1 open (Hz)", "ζ1 open", "ζ1 closed",
              "in band", "joint GM (dB)", "joint PM (deg)", "strain GM (dB)", "strain PM (deg)"]
    rows = [[_fmt(c["payload_mass_kg"]), _fmt(c["stable"]), f"{c['spectral_radius']:.6f}",
             _fmt(c["min_damping_ratio"]), _fmt(c["first_mode_open_hz"]), _fmt(c["first_mode_damping_ratio_open"]),
             _fmt(c["first_mode_damping_ratio"]), _fmt(c["in_band"]), _fmt(c["joint_margins"]["gm_db"]),
             _fmt(c["joint_margins"]["pm_deg"]), _fmt(c["strain_margins"]["gm_db"]),
             _fmt(c["strain_margins"]["pm_deg"])] for c in lin.get("cases", [])]
    circle = lin.get("circle_criterion")
    if isinstance(circle, dict):
        txt = circle.get("detail") or f"certified: {_fmt(circle.get('certified'))}"
    else:
        txt = "not reported" if circle is None else _fmt(circle)
    return header, rows, txt


def _robust_worst(rb: dict) -> dict:
    rows = []
    for k, v in rb["worst"].items():
        if isinstance(v, dict):
            p = v["sample"]
            where = p.get("corner") or f"{p['kind']} #{p['index']}"
            if k == "tip_error_max_m_nominal_payload" and rb.get("nominal_payload", "all") != "all":
                where = f"over the corners and sensitivity points only (not run per Monte Carlo sample), {where}"
            rows.append((k, (_fmt(v["value"]), f"{where}: payload {_fmt(p['payload_mass_kg'])} kg, E x"
                             f"{_fmt(p['youngs_factor'])}, damping x{_fmt(p['damping_factor'])}, friction "
                             f"x{_fmt(p['friction_factor'])}, delay {p['delay_samples']} sample(s)")))
        else:
            rows.append((k, (_fmt(v), "")))
    return {"n_samples": rb["n_samples"], "rows": rows}


def _figure_list(images) -> list[dict]:
    """Figures from :func:`report_figures` (list of dicts) or a plain ``{name: PNG bytes}``."""
    if isinstance(images, dict):
        out = []
        for i, (name, png) in enumerate(images.items(), 1):
            title, cap, chk = DESIGN_CAPTIONS.get(name.removeprefix("design_"), (name, "", []))
            out.append({"name": name, "png": png, "number": i, "title": title, "caption": cap, "checks": chk,
                        "section": "Figures"})
        return out
    return list(images)


def render_html(result, images, *, params: dict | None = None, design_note: str = "",
                report_dir=None) -> str:
    """The self-contained HTML report (PNG images embedded as data URIs).

    Parameters
    ----------
    result : VerifyResult
    images : list of dict or dict
        The figures of :func:`report_figures`, or ``{file name: PNG bytes}``.
    params : dict, optional
        The judged parameter set (the parameter table); default ``result.params``.
    design_note : str
        Why the design plots are left out, shown in the figures section.
    report_dir : path, optional
        Where the report is written (the docs links are made relative to it).
    """
    import jinja2
    from fltune import __version__

    from .report_tables import comparison_tables, paper_rows, parameter_rows
    from .report_template import TEMPLATE

    d = result.to_dict()
    params = params if params is not None else getattr(result, "params", None)
    figs = _figure_list(images)
    fig_of: dict = {}
    sections: list = []
    for f in figs:
        f["uri"] = "data:image/png;base64," + base64.b64encode(f["png"]).decode("ascii")
        for c in f["checks"]:
            fig_of.setdefault(c, []).append(f["number"])
        if not sections or sections[-1][0] != f["section"]:
            sections.append((f["section"], []))
        sections[-1][1].append(f)
    prow = parameter_rows(params)
    for r in prow:
        raw = r["raw"]
        r["num"] = (repr(float(raw)) if isinstance(raw, (int, float)) and not isinstance(raw, bool)
                    and math.isfinite(float(raw)) else None)
    groups: list = []
    for r in prow:
        if not groups or groups[-1][0] != r["group"]:
            groups.append((r["group"], []))
        groups[-1][1].append(r)
    lin = result.linear or {}
    linear_header, linear_rows, circle_txt = _linear_rows(lin)
    rb = result.scenarios.get("robustness")
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    return env.from_string(TEMPLATE).render(
        name=d.get("name") or "parameter set", passed=result.passed, version=__version__,
        params_hash=d.get("params_input_hash"), settings=result.settings, warnings=result.warnings, fmt=_fmt,
        verdict=result.verdict, param_rows=prow, param_groups=groups,
        check_groups=_check_rows(result.checks, fig_of), comparison=paper_rows(result.paper_comparison),
        robust_reqs=robust_requirement_rows(result) if rb else [], tables=comparison_tables(result),
        linear_header=linear_header, linear_rows=linear_rows, small_gain=lin.get("small_gain", {}),
        circle=circle_txt, robust=_robust_worst(rb) if rb else None, figure_sections=sections,
        design_note=design_note, requirements=result.requirements.to_dict(), docs=_docs_links(report_dir),
        rc=getattr(result, "runtime_comparison", None))


#: robust requirement -> the robustness checks that judge it over the uncertainty
ROBUST_REQUIREMENT_CHECKS = {
    "tip_error_m": ("robustness.tip_error_max_m",),
    "max_joint_speed_rad_s": ("robustness.max_joint_velocity_rad_s", "robustness.collision.max_free_joint_velocity_rad_s",
                              "robustness.human_push.max_recovery_velocity_rad_s"),
    "residual_vibration_strain": ("robustness.residual_vibration_strain",
                                  "robustness.human_push.residual_vibration_strain"),
    "min_damping_ratio": ("robustness.min_damping_ratio",),
    "min_damping_ratio_relative": ("robustness.min_damping_ratio_relative",),
    "recovery_overshoot_rad": ("robustness.collision.recovery_overshoot_rad",
                               "robustness.human_push.recovery_overshoot_rad"),
}


def robust_requirement_rows(result) -> list[dict]:
    """One line per (robust requirement, check): limit, worst value, where, pass/fail, or why not checked."""
    req = result.requirements
    by_name = {c.name: c for c in result.checks}
    rows = []
    for key, names in ROBUST_REQUIREMENT_CHECKS.items():
        limit_key = "robust_tip_error_m" if key == "tip_error_m" else key
        for nm in names:
            c = by_name.get(nm)
            if c is not None:
                rows.append({"key": key, "limit": _fmt(c.limit), "check": nm, "value": _fmt(c.value),
                             "passed": c.passed, "status": "", "note": c.detail})
                continue
            if key in req.nominal_only or (key == "max_joint_speed_rad_s" and "velocity_tolerance" in req.nominal_only):
                status, note = "nominal only", "marked nominal_only: true in the robot file: checked at the nominal point only"
            elif req[limit_key] is None:
                status, note = "not checked", "requirement disabled or not applicable (e.g. V = inf)"
            else:
                status, note = "not run", "the scenario did not run at the corners"
            rows.append({"key": key, "limit": _fmt(req[limit_key]), "check": nm, "value": "—", "passed": None,
                         "status": status, "note": note})
    return rows


def write_report(result, report_dir, *, params: dict | None = None, design_result=None,
                 rendered: dict | None = None) -> list[Path]:
    """Write report.html, metrics.json and the PNG figures into ``report_dir``; return the paths.

    Parameters
    ----------
    result : VerifyResult
    report_dir : path
    params : dict, optional
        The judged parameter set (default ``result.params``, which :func:`run_verify` sets): the
        parameter table and the design plots, rebuilt from it (:mod:`fltune.stages.verify.report_design`).
    design_result : fltune.stages.design.DesignResult, optional
        The design of this set when the caller has it: its plots are used as they are.
    rendered : dict, optional
        Figure groups already drawn (:func:`report_figures`).
    """
    from fltune.fileio import atomic_write_bytes, atomic_write_text, dump_json
    out = Path(report_dir)
    out.mkdir(parents=True, exist_ok=True)
    params = params if params is not None else getattr(result, "params", None)
    figs, note = report_figures(result, params, design_result, rendered)
    paths = []
    for f in figs:
        atomic_write_bytes(out / f["name"], f["png"])
        paths.append(out / f["name"])
    atomic_write_text(out / "metrics.json", dump_json(result.to_dict()))
    paths.append(out / "metrics.json")
    html = render_html(result, figs, params=params, design_note=note, report_dir=out)
    if getattr(result, "sensitivity", None):        # issue 12: the sensitivity table (fltune.stages.verify.sensitivity)
        from .sensitivity import sensitivity_html
        html = html.replace('<h2 id="figures">', sensitivity_html(result.sensitivity) + '\n<h2 id="figures">', 1)
    atomic_write_text(out / "report.html", html)
    paths.append(out / "report.html")
    return paths
