"""The verify report's content: figures that show the verdict, a parameter table equal to the set,
limits equal to the checks' limits, readable names, nothing printed in Python's spelling.

One short verify of the paper recipe's design (every scenario, two Monte Carlo samples, time scale
0.3) feeds every test. The figures are inspected as matplotlib objects (lines carry ``gid``s:
``controller:<id>`` and ``limit:<check name>``), the HTML as text, and the page in headless Chromium
(skipped where Chromium is not installed). Budget: ~40 s on a loaded 2-core machine.
"""

from __future__ import annotations

import copy
import json
import math
import re
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest

from fltune.plotting import CONTROLLER_LABELS, DESIGNED, DESIGNED_COLOR, LIMIT_COLOR

TS = 0.3


@pytest.fixture(scope="module")
def judged():
    from fltune.stages.verify import run_verify
    from verify_sabotage_sets import base_params
    params = base_params()
    return params, run_verify(params, monte_carlo=2, time_scale=TS)


@pytest.fixture(scope="module")
def report(judged, tmp_path_factory):
    from fltune.stages.verify.report import write_report
    _, result = judged
    out = tmp_path_factory.mktemp("rep") / "report"
    write_report(result, out)
    return out


@pytest.fixture(scope="module")
def figures(judged):
    from fltune.stages.verify.report_plots import verify_figures
    params, result = judged
    figs = verify_figures(result, params)
    yield figs
    import matplotlib.pyplot as plt
    for f in figs:
        plt.close(f.fig)


class _Text(HTMLParser):
    """Visible text of a page (style and script left out), and the parameter table's rows."""

    def __init__(self):
        super().__init__()
        self.parts, self.skip, self.rows, self._row, self.imgs = [], False, [], None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.skip = tag in ("style", "script")
        if tag == "tr" and "data-key" in a:
            self._row = {"key": a["data-key"], "value": a.get("data-value"), "scale": a.get("data-scale"),
                         "cells": []}
            self.rows.append(self._row)
        if tag == "img":
            self.imgs.append(a.get("src", ""))

    def handle_endtag(self, tag):
        self.skip = False
        if tag == "tr":
            self._row = None

    def handle_data(self, data):
        if not self.skip:
            self.parts.append(data)
            if self._row is not None and data.strip():
                self._row["cells"].append(data.strip())


def _parse(html: str) -> _Text:
    p = _Text()
    p.feed(html)
    return p


def _path(d: dict, key: str):
    for k in key.split("."):
        d = d[k]
    return d


def _controller_lines(ax):
    return [ln for ln in ax.get_lines() if str(ln.get_gid() or "").startswith("controller:")]


# ------------------------------------------------------------------------------------------ figures
def test_every_figure_has_units_on_its_axes_and_a_caption(figures, judged):
    from fltune.design_plots import design_figures
    from fltune.stages.verify.report import DESIGN_CAPTIONS
    from fltune.stages.verify.report_design import design_view
    assert len(figures) >= 15
    unit = re.compile(r"\(.+\)")
    for f in figures:
        assert len(f.caption) > 60 and f.title, f.name
        for ax in f.fig.axes:
            if not ax.has_data():
                continue
            assert unit.search(ax.get_ylabel()), (f.name, ax.get_ylabel())
        bottom = [ax for ax in f.fig.axes if ax.has_data()][-1]
        assert unit.search(bottom.get_xlabel()), (f.name, bottom.get_xlabel())
    dfigs = design_figures(design_view(judged[0]))
    assert set(dfigs) == set(DESIGN_CAPTIONS)          # every design plot has a report caption
    import matplotlib.pyplot as plt
    for name, fig in dfigs.items():
        axes = [ax for ax in fig.axes if ax.has_data()]
        for ax in axes:
            assert unit.search(ax.get_ylabel()), name
        assert unit.search(axes[-1].get_xlabel()), name
        plt.close(fig)


def test_designed_controller_on_top_in_its_reserved_colour(figures):
    import matplotlib.colors as mc
    n_axes = 0
    for f in figures:
        for ax in f.fig.axes:
            lines = _controller_lines(ax)
            if not lines:
                continue
            n_axes += 1
            designed = [ln for ln in lines if ln.get_gid() == f"controller:{DESIGNED}"]
            assert designed, (f.name, "designed controller missing")
            others = [ln for ln in lines if ln not in designed]
            # drawn last among the controllers and above every other line
            order = ax.get_lines()
            assert min(order.index(d) for d in designed) > max((order.index(o) for o in others), default=-1)
            assert min(d.get_zorder() for d in designed) > max((ln.get_zorder() for ln in order
                                                                if ln not in designed), default=-math.inf)
            for ln in designed:
                assert mc.to_hex(ln.get_color()) == mc.to_hex(DESIGNED_COLOR)
            # the colour is reserved: no other line or limit uses it
            for ln in ax.get_lines():
                if ln not in designed:
                    assert mc.to_hex(ln.get_color()) != mc.to_hex(DESIGNED_COLOR), (f.name, ln.get_gid())
            # legends show the readable names, never the run ids
            leg = ax.get_legend()
            if leg is not None:
                texts = [t.get_text() for t in leg.get_texts()]
                assert not set(texts) & set(CONTROLLER_LABELS), texts
                assert CONTROLLER_LABELS[DESIGNED] in texts
    assert n_axes >= 15


#: check-name suffix -> plotted scale (the unit of the axis the limit is drawn on)
_SCALES = {"tip_error_max_m": 1e3, "residual_vibration_strain": 1e6, "recovery_overshoot_rad": 180 / math.pi}


def test_limits_drawn_equal_the_check_limits_in_the_json(figures, judged):
    _, result = judged
    limits = {c["name"]: c["limit"] for c in json.loads(json.dumps(result.to_dict()))["checks"]}
    drawn = 0
    for f in figures:
        gids = set()
        for ax in f.fig.axes:
            for ln in ax.get_lines():
                gid = str(ln.get_gid() or "")
                if not gid.startswith("limit:"):
                    continue
                name = gid[len("limit:"):]
                gids.add(name)
                if name not in limits:         # torque limits: from the scenario definitions
                    continue
                drawn += 1
                scale = next((s for k, s in _SCALES.items() if name.endswith(k)), 1.0)
                y = np.asarray(ln.get_ydata(), dtype=float)
                if list(ln.get_xdata()) != [0, 1]:     # not an axhline: the recovery band (below)
                    continue
                np.testing.assert_allclose(np.abs(y), limits[name] * scale, rtol=1e-12, err_msg=name)
                assert ln.get_color() == LIMIT_COLOR
            # the recovery band: two lines, final angle +- the limit
            bands = [ln for ln in ax.get_lines() if str(ln.get_gid()).endswith("recovery_overshoot_rad")
                     and list(ln.get_xdata()) != [0, 1]]
            if bands:
                name = bands[0].get_gid()[len("limit:"):]
                hi, lo = (float(np.asarray(b.get_ydata())[0]) for b in bands)
                assert (hi - lo) / 2 == pytest.approx(limits[name] * 180 / math.pi, rel=1e-12)
        # every check a figure says it supports has its limit drawn in it
        for c in f.checks:
            assert c in gids, (f.name, c)
    assert drawn >= 10
    # torque limits from the scenario definitions: the collision's 2 N m and F
    co = [f for f in figures if f.name == "collision_torque.png"][0]
    ys = {round(abs(float(np.asarray(ln.get_ydata())[0])), 9) for ax in co.fig.axes for ln in ax.get_lines()
          if ln.get_gid() == "limit:collision.torque_limit_nm"}
    assert ys == {round(result.definitions["collision"]["torque_limit_nm"], 9)} == {2.0}


def test_contact_interval_shaded_where_the_load_cell_saw_force(figures, judged):
    _, result = judged
    m = result.scenarios["collision"][DESIGNED]
    f = [f for f in figures if f.name == "collision_joint.png"][0]
    spans = [p for ax in f.fig.axes for p in ax.patches if p.get_gid() == "contact"]
    assert spans
    for p in spans:
        if hasattr(p, "get_width"):           # matplotlib >= 3.9: a Rectangle
            x = [p.get_x(), p.get_x() + p.get_width()]
        else:                                 # older: a Polygon
            x = np.asarray(p.get_xy())[:, 0]
        assert min(x) == pytest.approx(m["first_contact_s"]) and max(x) == pytest.approx(m["contact_end_s"])
    # the force the shaded interval frames is positive inside it and zero outside
    s = result.series[("collision", DESIGNED)]
    inside = (s["t"] >= m["first_contact_s"]) & (s["t"] < m["contact_end_s"])
    assert np.max(s["contact_force"][inside]) > 0 and np.max(s["contact_force"][s["t"] < m["first_contact_s"]]) == 0


def test_tip_error_in_mm_reaches_the_checked_value(figures, judged):
    _, result = judged
    f = [f for f in figures if f.name == "free_motion_tip.png"][0]
    ax = f.fig.axes[0]
    assert "mm" in ax.get_ylabel()
    ln = [ln for ln in ax.get_lines() if ln.get_gid() == f"controller:{DESIGNED}"][0]
    t, y = (np.asarray(v, dtype=float) for v in ln.get_data())
    d = result.definitions["free_motion"]
    judged_max = 0.0
    for st in d["steps"]:
        w = (t >= st["t_end_move_s"] + d["settle_s"]) & (t <= st["t_end_hold_s"])
        judged_max = max(judged_max, float(np.max(np.abs(y[w]))))
    # the decimated curve keeps the peak the check judged (mm)
    assert judged_max == pytest.approx(result.scenarios["free_motion"][DESIGNED]["tip_error_max_m"] * 1e3, rel=1e-9)


def test_decimation_keeps_extremes_and_the_residual_curve_is_the_metric(judged):
    from fltune.stages.verify import metrics as M
    from fltune.stages.verify.report_plots import MAX_POINTS, decimate, detrended
    _, result = judged
    s = result.series[("human_push", DESIGNED)]
    t, y = decimate(s["t"], s["strain_true"])
    assert len(t) <= MAX_POINTS + 2 < len(s["t"])
    assert y.max() == s["strain_true"].max() and y.min() == s["strain_true"].min()
    assert np.all(np.diff(t) > 0)
    d = result.definitions["human_push"]
    w = M.window_mask(s["t"], *d["vibration_window_s"])
    _, r = detrended(s["t"], s["strain_true"], w)
    # the plotted curve's half peak-to-peak is the residual vibration the check judges
    assert 0.5 * (r.max() - r.min()) == pytest.approx(M.residual_vibration(s["t"], s["strain_true"], w), rel=1e-9)
    assert abs(r.max() + r.min()) < 1e-15


def test_robustness_plot_has_a_column_per_uncertain_parameter(figures, judged):
    _, result = judged
    f = [f for f in figures if f.name == "robustness_samples.png"][0]
    xl = {ax.get_xlabel() for ax in f.fig.axes if ax.get_xlabel()}
    assert {"payload (kg)", "Young's modulus factor (1)", "structural damping factor (1)",
            "joint friction factor (1)"} <= xl
    n = result.scenarios["robustness"]["n_samples"]
    ax = f.fig.axes[0]
    assert sum(len(ln.get_xdata()) for ln in ax.get_lines() if ln.get_marker() in ("o", "s")) == n


# ------------------------------------------------------------------------------------------ the page
def test_report_order_parameter_table_and_links(report, judged):
    params, _ = judged
    html = (report / "report.html").read_text(encoding="utf-8")
    pos = [html.index(s) for s in ('class="verdict', 'id="parameters"', 'id="checks"', 'id="paper"',
                                   'id="figures"')]
    assert pos == sorted(pos)
    assert "@media print" in html
    p = _parse(html)
    rows = {r["key"]: r for r in p.rows}
    for key in ("vbpsmc.kp", "vbpsmc.ki", "vbpsmc.kd", "vbpsmc.torque_limit", "vbpsmc.velocity_limit",
                "vbpsmc.time_constant", "filter.low_hz", "filter.high_hz", "strain_feedback.gain",
                "strain_feedback.gain_signal", "strain_feedback.small_gain_bound", "deflection.coefficient_rad"):
        r = rows[key]
        assert float(r["value"]) == float(_path(params, key)), key           # exact, machine-readable
        shown = float(r["cells"][1].replace("×10^", "e"))
        assert shown == pytest.approx(float(_path(params, key)) * float(r["scale"]), rel=5e-5), key
    assert rows["strain_feedback.certified"]["cells"][1] == ("yes" if params["strain_feedback"]["certified"] else "no")
    # the signal unit is named beside K_s in the firmware's unit
    assert params["strain_feedback"]["signal_unit"] in rows["strain_feedback.gain_signal"]["cells"][2]
    # docs links resolve from the report directory to the repository's docs
    for href in re.findall(r'href="([^"#][^"]*\.md)"', html):
        assert (report / href).resolve().is_file(), href


def test_no_python_spelling_in_the_text(report):
    html = (report / "report.html").read_text(encoding="utf-8")
    text = " ".join(_parse(html).parts)
    bad = re.findall(r"\b(?:inf|nan|True|False|None)\b", text)
    assert not bad, bad
    # readable controller names in the comparison tables
    for label in ("FL-VB-PSMC (designed)", "VB-PSMC without deflection compensation", "PD, torque-limited"):
        assert label in text


def test_unsettled_time_reads_not_settled(judged):
    from fltune.stages.verify.report import render_html
    _, result = judged
    r = copy.copy(result)
    r.scenarios = copy.deepcopy(result.scenarios)
    r.scenarios["free_motion"][DESIGNED]["tip_settling_time_s"] = math.inf
    text = " ".join(_parse(render_html(r, {})).parts)
    assert "not settled" in text and not re.search(r"\binf\b", text)


def test_every_image_embedded_and_written(report):
    import base64
    html = (report / "report.html").read_text(encoding="utf-8")
    p = _parse(html)
    pngs = sorted(x.name for x in report.glob("*.png"))
    assert len(p.imgs) == len(pngs) >= 20
    assert any(n.startswith("design_") for n in pngs)
    on_disk = {(report / n).read_bytes() for n in pngs}
    for src in p.imgs:
        assert base64.b64decode(src.split(",", 1)[1]) in on_disk
    # every figure numbered with a caption
    caps = re.findall(r"<figcaption><b>Figure (\d+)\.</b>", html)
    assert [int(c) for c in caps] == list(range(1, len(p.imgs) + 1))


def test_same_input_same_bytes(report, judged, tmp_path):
    from fltune.stages.verify.report import write_report
    _, result = judged
    again = tmp_path / "report"
    write_report(result, again)
    names = sorted(x.name for x in report.iterdir())
    assert names == sorted(x.name for x in again.iterdir())
    for n in names:
        if n == "report.html":     # docs links are relative to the directory: compare without them
            a, b = ((d / n).read_text(encoding="utf-8") for d in (report, again))
            strip = re.compile(r'href="[^"#]*"')
            assert strip.sub("", a) == strip.sub("", b)
        else:
            assert (report / n).read_bytes() == (again / n).read_bytes(), n


def test_design_view_rebuilds_the_design_margins_and_follows_an_edit(judged):
    from fltune.stages.verify.report_design import design_view
    params, _ = judged
    v = design_view(params)
    jl = params["margins"]["joint_loop"]
    assert v.params["margins"]["joint_loop"]["pm_deg"] == pytest.approx(jl["pm_deg"], rel=1e-9)
    assert v.params["margins"]["joint_loop"]["gm_db"] == pytest.approx(jl["gm_db"], rel=1e-9)
    edited = copy.deepcopy(params)
    edited["vbpsmc"]["kd"] *= 2.0
    w = design_view(edited)
    assert abs(w.params["margins"]["joint_loop"]["pm_deg"] - jl["pm_deg"]) > 1.0   # plots show the judged set


# ------------------------------------------------------------------------------------------ browser
def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed")
def test_every_image_loads_in_chromium(report, tmp_path):
    html = (report / "report.html").read_text(encoding="utf-8")
    probe = ("<script>window.addEventListener('load', function () {var i = Array.prototype.slice.call("
             "document.images); document.title = 'IMAGES ' + i.length + ' BROKEN ' + i.filter(function (x) {"
             "return !x.complete || x.naturalWidth === 0;}).length;});</script>")
    page = tmp_path / "probe.html"
    page.write_text(html.replace("</body>", probe + "</body>"), encoding="utf-8")
    prof = tmp_path / "profile"
    prof.mkdir()
    r = subprocess.run([_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        "--virtual-time-budget=5000", f"--user-data-dir={prof}", "--dump-dom", page.as_uri()],
                       capture_output=True, text=True, timeout=120)
    m = re.search(r"<title>IMAGES (\d+) BROKEN (\d+)</title>", r.stdout)
    assert m, r.stderr[-300:]
    assert int(m.group(1)) == len(re.findall(r"<img\b", html)) and int(m.group(2)) == 0


def test_design_plots_left_out_with_the_reason_when_the_loops_cannot_be_rebuilt(judged):
    from fltune.stages.verify.report import render_html, report_figures
    params, full = judged
    result = copy.copy(full)                  # free motion only: fewer figures to draw
    result.series = {k: v for k, v in full.series.items() if k[0] == "free_motion"}
    result.scenarios = {"free_motion": full.scenarios["free_motion"]}
    broken = copy.deepcopy(params)
    broken["vbpsmc"]["kd"] = -50.0            # the joint loop is unstable: design's modes step refuses it
    figs, note = report_figures(result, broken)
    assert not any(f["name"].startswith("design_") for f in figs) and "left out" in note
    assert any(f["name"] == "free_motion_tip.png" for f in figs)     # the verify figures are still there
    html = render_html(result, figs, params=broken, design_note=note)
    assert "left out" in html
