"""The verify report: ``report.html`` (self-contained), ``metrics.json`` and PNG plots.

The HTML embeds every PNG as a base64 data URI, so the one file can be mailed or archived. It holds
the verdict, the checks table, controller comparison tables like the paper's, the automatic paper
comparison, the linear analysis per payload, the robustness worst case and the requirements used.
Output is deterministic (no timestamps; PNG metadata stripped).
"""

from __future__ import annotations

import base64
import math
from pathlib import Path

import numpy as np

__all__ = ["write_report", "render_html", "make_plots", "COMPARISON_COLUMNS"]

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

_COLORS = {"fl-vb-psmc": "tab:blue", "vb-psmc-no-deflection": "tab:green", "vb-psmc": "tab:orange",
           "psmc": "tab:purple", "pd-sat": "tab:red", "fl-vb-psmc-high-v": "tab:cyan"}


def _fig_bytes(fig) -> bytes:
    from fltune.plotting import png_bytes
    return png_bytes(fig, dpi=90)


def _panels(series: dict, keys: list[str], panels: list[tuple], title: str, extra=None) -> bytes:
    """Stacked time plots: panels = [(field or callable(s), ylabel, scale)]."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.4 * len(panels) + 0.6), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax, (fld, ylabel, scale) in zip(axes, panels):
        for k in keys:
            s = series.get(k)
            if not s:
                continue
            y = fld(s) if callable(fld) else s.get(fld)
            if y is None:
                continue
            ax.plot(s["t"], np.asarray(y) * scale, lw=1.0, color=_COLORS.get(k), label=k)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    if extra:
        extra(axes)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return _fig_bytes(fig)


def make_plots(result) -> dict[str, bytes]:
    """PNG bytes per file name for every scenario that ran."""
    out: dict[str, bytes] = {}
    deg = 180.0 / math.pi
    for scen in ("free_motion", "collision", "human_push"):
        runs = {k: v for (s, k), v in result.series.items() if s == scen and v}
        if not runs:
            continue
        keys = list(runs)
        first = runs[keys[0]]
        V = result.scenarios[scen][keys[0]].get("velocity_limit_rad_s", math.nan)

        def ref_lines(axes, first=first, V=V):
            axes[0].plot(first["t"], first["theta_d"] * deg, "k--", lw=0.8, label="theta_d")
            if math.isfinite(V):
                for sgn in (1, -1):
                    axes[1].axhline(sgn * V, color="r", ls="--", lw=0.8)
        out[f"{scen}_joint.png"] = _panels(runs, keys, [("theta", "joint angle (deg)", deg),
                                                         ("theta_dot", "joint speed (rad/s)", 1.0)],
                                           f"{scen}: joint angle and speed (V dashed red)", ref_lines)

        def tip_ref(axes, first=first):
            r = np.hypot(first["tip_x"], first["tip_y"])
            axes[0].plot(first["t"], np.median(r) * np.sin(first["theta_d"]), "k--", lw=0.8, label="desired")
        out[f"{scen}_tip.png"] = _panels(runs, keys, [("tip_y", "tip height (m)", 1.0),
                                                       ("tip_x", "tip x (m)", 1.0)],
                                         f"{scen}: true tip position (deflection included)", tip_ref)
        out[f"{scen}_strain.png"] = _panels(runs, keys, [("strain_true", "strain (µε)", 1e6)],
                                            f"{scen}: strain at the gauge")
        out[f"{scen}_torque.png"] = _panels(runs, keys, [("torque_applied", "torque (N m)", 1.0)],
                                            f"{scen}: applied joint torque")
        if scen != "free_motion":
            fld = "contact_force" if scen == "collision" else "external_force"
            out[f"{scen}_force.png"] = _panels(runs, keys, [(fld, "force (N)", 1.0)],
                                               f"{scen}: {'contact force (load cell)' if scen == 'collision' else 'push force'}")
        prox = [k for k in keys if np.any(np.isfinite(runs[k].get("proxy_angle", np.array([np.nan]))))]
        if prox:
            out[f"{scen}_proxy.png"] = _panels(
                runs, prox, [(lambda s: s["proxy_angle"] - s["theta"], "proxy - joint (deg)", deg),
                             ("v_c", "v_c (rad/s)", 1.0)],
                f"{scen}: proxy against joint, strain-feedback velocity")
    rb = result.scenarios.get("robustness")
    if rb and rb.get("samples"):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        s = rb["samples"]
        m = np.array([x["perturbation"]["payload_mass_kg"] for x in s])
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.2))
        for a, (k, lab, sc) in zip(ax, [("tip_error_max_m", "tip error (mm)", 1e3),
                                        ("max_joint_velocity_rad_s", "max joint speed (rad/s)", 1.0),
                                        ("residual_vibration_strain", "residual vibration (µε)", 1e6)]):
            a.plot(m, [x["metrics"][k] * sc for x in s], "o", ms=4)
            a.set_xlabel("payload (kg)")
            a.set_ylabel(lab)
            a.grid(True, alpha=0.3)
        fig.suptitle("robustness: every sample (one-sample delay included)")
        fig.tight_layout()
        out["robustness_samples.png"] = _fig_bytes(fig)
    return out


def _fmt(v, scale=1.0) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if v is None:
        return "—"
    try:
        x = float(v) * scale
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        return f"{x:.3e}"
    return f"{x:.4g}"


_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>fltune verify: {{ name }}</title>
<style>
body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}
th,td{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}
td.l,th.l{text-align:left}.pass{color:#070;font-weight:bold}.fail{color:#b00;font-weight:bold}
.na{color:#777}img{max-width:100%;border:1px solid #ddd;margin:0.3em 0}
</style></head><body>
<h1>fltune verify: {{ name }}</h1>
<p>Verdict: {% if passed %}<span class="pass">PASSED</span>{% else %}<span class="fail">FAILED</span>{% endif %}
({{ n_pass }}/{{ n_checks }} checks). <b>{{ verdict }}</b>. fltune {{ version }}, parameter set {{ params_hash }}.
Settings: scenarios {{ settings.scenarios|join(', ') }}; Monte Carlo {{ settings.monte_carlo }}; seed {{ settings.seed }}.</p>
{% if warnings %}<h2>Warnings</h2><ul>{% for w in warnings %}<li>{{ w }}</li>{% endfor %}</ul>{% endif %}

<h2>Checks</h2>
<p>Grouped by kind (docs/verify.md, "Check kinds"). Only the first three groups are independent
evidence; the last re-evaluates design's own constraints on the same model (it still fails a
hand-edited set).</p>
{% for g in check_groups %}<h3>{{ g.title }}: {{ g.n_pass }}/{{ g.checks|length }} pass</h3>
<table><tr><th class="l">check</th><th>value</th><th></th><th>limit</th><th>unit</th><th>result</th><th class="l">detail</th></tr>
{% for c in g.checks %}<tr><td class="l">{{ c.name }}</td><td>{{ fmt(c.value) }}</td><td>{{ c.comparison }}</td>
<td>{{ fmt(c.limit) }}</td><td>{{ c.unit }}</td>
<td>{% if c.passed %}<span class="pass">pass</span>{% else %}<span class="fail">FAIL</span>{% endif %}</td>
<td class="l">{{ c.detail }}</td></tr>{% endfor %}</table>{% endfor %}

{% if robust_reqs %}<h2>Requirements over the uncertainty</h2>
<p>Each requirement below applies at every robustness corner (nominal, then each uncertain quantity at
each end of its range, one at a time) and every Monte Carlo sample, unless the robot file marks it
<code>nominal_only: true</code>.</p>
<table><tr><th class="l">requirement</th><th>limit</th><th class="l">check</th><th>worst</th><th>result</th><th class="l">where / note</th></tr>
{% for r in robust_reqs %}<tr><td class="l">{{ r.key }}</td><td>{{ r.limit }}</td><td class="l">{{ r.check }}</td><td>{{ r.value }}</td>
<td>{% if r.passed is none %}<span class="na">{{ r.status }}</span>{% elif r.passed %}<span class="pass">holds</span>{% else %}<span class="fail">FAILED</span>{% endif %}</td>
<td class="l">{{ r.note }}</td></tr>{% endfor %}</table>{% endif %}

<h2>Paper comparison</h2>
<p>Each qualitative claim of the paper (Sec. V, Figs. 4-7) evaluated on this simulation with a fixed
criterion (docs/verify.md). Where the model disagrees, the explanation column says why.</p>
<table><tr><th class="l">claim</th><th class="l">paper</th><th class="l">simulation</th><th>reappeared</th><th class="l">why not</th></tr>
{% for e in comparison %}<tr><td class="l">{{ e.claim }}</td><td class="l">{{ e.paper }}</td><td class="l">{{ e.observed }}</td>
<td>{% if e.reappeared is none %}<span class="na">not run</span>{% elif e.reappeared %}<span class="pass">yes</span>{% else %}<span class="fail">no</span>{% endif %}</td>
<td class="l">{{ e.explanation }}</td></tr>{% endfor %}</table>

{% for t in tables %}<h2>{{ t.title }}</h2>
<table><tr><th class="l">controller</th>{% for h in t.header %}<th>{{ h }}</th>{% endfor %}</tr>
{% for row in t.rows %}<tr><td class="l">{{ row[0] }}</td>{% for v in row[1:] %}<td>{{ v }}</td>{% endfor %}</tr>{% endfor %}
</table>{% if t.note %}<p>{{ t.note }}</p>{% endif %}{% endfor %}

{% if linear_rows %}<h2>Linear analysis (discrete closed loop) per payload</h2>
<table><tr>{% for h in linear_header %}<th>{{ h }}</th>{% endfor %}</tr>
{% for row in linear_rows %}<tr>{% for v in row %}<td>{{ v }}</td>{% endfor %}</tr>{% endfor %}</table>
<p>Small-gain certificate (design): bound {{ fmt(small_gain.bound) }} vs |K_s| = {{ fmt(small_gain.gain) }}: certified = {{ fmt(small_gain.certified) }}.
Circle criterion (design): {{ circle }}</p>{% endif %}

{% if robust %}<h2>Robustness: worst case over {{ robust.n_samples }} samples</h2>
<table><tr><th class="l">metric</th><th>worst</th><th class="l">sample</th></tr>
{% for k, v in robust.rows %}<tr><td class="l">{{ k }}</td><td>{{ v[0] }}</td><td class="l">{{ v[1] }}</td></tr>{% endfor %}</table>{% endif %}

<h2>Plots</h2>
{% for name, uri in images %}<h3>{{ name }}</h3><img alt="{{ name }}" src="{{ uri }}">{% endfor %}

<h2>Requirements used</h2>
<table><tr><th class="l">key</th><th>value</th><th>unit</th><th class="l">source</th><th class="l">scope</th></tr>
{% for k, v in requirements.items() %}<tr><td class="l">{{ k }}</td><td>{{ fmt(v.value) }}</td><td>{{ v.unit }}</td><td class="l">{{ v.source }}</td>
<td class="l">{% if v.nominal_only is not defined %}nominal{% elif v.nominal_only %}<b>nominal only</b> (robot file): not checked over the uncertainty{% else %}nominal and every corner/sample{% endif %}</td></tr>{% endfor %}</table>
</body></html>
"""


def render_html(result, images: dict[str, bytes]) -> str:
    """The self-contained HTML report (PNG images embedded as data URIs)."""
    import jinja2
    from fltune import __version__
    d = result.to_dict()
    tables = []
    for scen, cols in COMPARISON_COLUMNS.items():
        if scen not in result.scenarios:
            continue
        rows = []
        for key, m in result.scenarios[scen].items():
            rows.append([key] + [_fmt(m.get(k), sc) for k, _, sc, _ in cols])
        tables.append({"title": f"Controller comparison: {scen}",
                       "header": [f"{t} ({u})" if u else t for _, t, _, u in cols], "rows": rows,
                       "note": {"free_motion": "Same gains for every controller (one parameter set); the "
                                              "ablations of Fig. 4.",
                                "collision": "Every controller with the same torque limit (Fig. 6).",
                                "human_push": "Pushes at seeded random positions (Fig. 7)."}[scen]})
    lin = result.linear or {}
    linear_header = ["payload (kg)", "stable", "max |z|", "min ζ (all poles)", "f1 open (Hz)", "ζ1 open",
                     "ζ1 closed", "in band", "joint GM (dB)", "joint PM (deg)", "strain GM (dB)",
                     "strain PM (deg)"]
    linear_rows = [[_fmt(c["payload_mass_kg"]), _fmt(c["stable"]), f"{c['spectral_radius']:.6f}",
                    _fmt(c["min_damping_ratio"]), _fmt(c["first_mode_open_hz"]),
                    _fmt(c["first_mode_damping_ratio_open"]), _fmt(c["first_mode_damping_ratio"]),
                    _fmt(c["in_band"]), _fmt(c["joint_margins"]["gm_db"]), _fmt(c["joint_margins"]["pm_deg"]),
                    _fmt(c["strain_margins"]["gm_db"]), _fmt(c["strain_margins"]["pm_deg"])]
                   for c in lin.get("cases", [])]
    circle = lin.get("circle_criterion")
    circle_txt = circle.get("detail", str(circle)) if isinstance(circle, dict) else ("not reported" if circle is None else str(circle))
    robust = None
    rb = result.scenarios.get("robustness")
    if rb:
        rows = []
        for k, v in rb["worst"].items():
            if isinstance(v, dict):
                p = v["sample"]
                rows.append((k, (_fmt(v["value"]), f"{p.get('corner') or p['kind'] + ' #' + str(p['index'])}: payload {p['payload_mass_kg']:.4g} kg, "
                                 f"E x{p['youngs_factor']:.3f}, damping x{p['damping_factor']:.3f}, friction "
                                 f"x{p['friction_factor']:.3f}, delay {p['delay_samples']}")))
            else:
                rows.append((k, (_fmt(v), "")))
        robust = {"n_samples": rb["n_samples"], "rows": rows}
    check_groups = check_groups_of(result.checks)
    robust_reqs = robust_requirement_rows(result) if rb else []
    uris = [(n, "data:image/png;base64," + base64.b64encode(b).decode("ascii")) for n, b in images.items()]
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    tpl = env.from_string(_TEMPLATE)
    n_pass = sum(1 for c in result.checks if c.passed)
    return tpl.render(name=d.get("name") or "parameter set", passed=result.passed, n_pass=n_pass,
                      n_checks=len(result.checks), version=__version__, params_hash=d.get("params_input_hash"),
                      settings=result.settings, warnings=result.warnings, checks=result.checks, fmt=_fmt,
                      comparison=result.paper_comparison, tables=tables, linear_header=linear_header,
                      linear_rows=linear_rows, small_gain=lin.get("small_gain", {}), circle=circle_txt,
                      robust=robust, images=uris, requirements=result.requirements.to_dict(),
                      verdict=result.verdict, check_groups=check_groups, robust_reqs=robust_reqs)


_KIND_TITLES = {"simulation": "Simulation (independent)", "linear": "Linear, independent route",
                "certificate": "Certificates (independent)",
                "restated": "Design constraints re-checked (restated, not independent)"}


def check_groups_of(checks) -> list[dict]:
    """Checks grouped by kind, in the order of :data:`fltune.verify.checks.KINDS` (empty groups left out)."""
    from .checks import KINDS
    out = []
    for k in KINDS:
        sel = [c for c in checks if c.kind == k]
        if sel:
            out.append({"kind": k, "title": _KIND_TITLES[k], "checks": sel,
                        "n_pass": sum(1 for c in sel if c.passed)})
    return out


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


def write_report(result, report_dir) -> list[Path]:
    """Write report.html, metrics.json and the PNG plots into ``report_dir``; return the paths."""
    from fltune.fileio import atomic_write_bytes, atomic_write_text, dump_json
    out = Path(report_dir)
    out.mkdir(parents=True, exist_ok=True)
    images = make_plots(result)
    if getattr(result, "sensitivity", None):        # issue 12: tornado plot and table (fltune.verify.sensitivity)
        from fltune.plotting import png_bytes
        from .sensitivity import tornado_figure
        images["sensitivity_tornado.png"] = png_bytes(tornado_figure(result.sensitivity))
    paths = []
    for name, data in images.items():
        atomic_write_bytes(out / name, data)
        paths.append(out / name)
    atomic_write_text(out / "metrics.json", dump_json(result.to_dict()))
    paths.append(out / "metrics.json")
    html = render_html(result, images)
    if getattr(result, "sensitivity", None):
        from .sensitivity import sensitivity_html
        html = html.replace("<h2>Plots</h2>", sensitivity_html(result.sensitivity) + "\n<h2>Plots</h2>", 1)
    atomic_write_text(out / "report.html", html)
    paths.append(out / "report.html")
    return paths
