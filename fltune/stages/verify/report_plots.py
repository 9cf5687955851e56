"""The report's verify figures: each shows what a check judged, with the check's limit drawn.

Every builder returns :class:`ReportFigure` objects: a matplotlib figure, a title, a caption (what to
look for, which check it supports) and the names of those checks. Style from :mod:`fltune.plotting`:
the designed controller on top in its reserved colour, baselines lighter, readable names. Every limit
is taken from the check in the result (``Check.limit``) or from the scenario definitions (torque
limits), never recomputed; each drawn limit carries ``gid = "limit:<check name or key>"`` so that tests
can compare it with the JSON. Series are decimated to what a figure shows (min/max per pixel column,
peaks kept). matplotlib is imported inside the functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fltune.plotting import DESIGNED, LIMIT_COLOR, controller_label, controller_style, draw_order

__all__ = ["ReportFigure", "verify_figures", "verify_group_figures", "VERIFY_GROUPS", "decimate",
           "decimate_reference", "detrended", "MAX_POINTS"]

#: points per plotted line (min/max pairs over buckets: a figure 9 in wide at 90 dpi has ~800 columns)
MAX_POINTS = 2000
_DEG = 180.0 / math.pi
_CONTACT = {"color": "#ffcc33", "alpha": 0.3, "zorder": 0}
_JUDGED = {"color": "0.88", "alpha": 0.6, "zorder": 0}


@dataclass
class ReportFigure:
    """One figure of the report: file name, matplotlib figure, title, caption, supporting checks."""
    name: str
    fig: object
    title: str
    caption: str
    checks: list = field(default_factory=list)


def decimate(t, y, n: int = MAX_POINTS):
    """(t, y) reduced to at most ~``n`` points: the min and the max of each bucket, in time order.

    Peaks survive (the plotted maximum equals the series' maximum, the minimum its minimum; NaN is
    skipped as ``numpy.nanargmin`` does, a bucket with no finite value keeps its first sample). Short
    series are returned as given. Vectorised (``ufunc.reduceat`` over the buckets): the same samples
    as the per-bucket loop :func:`decimate_reference`, ~50x faster on a 10^4-sample series.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size <= n:
        return t, y
    idx = _minmax_indices(y, t.size, max(n // 2, 1))
    return t[idx], y[idx]


def _minmax_indices(y, size: int, nb: int):
    """Indices kept by :func:`decimate`: per bucket of ``linspace(0, size, nb + 1)`` its first minimum
    and first maximum (ignoring NaN), in time order, one index when they coincide."""
    edges = np.linspace(0, size, nb + 1).astype(int)
    starts = edges[:-1][edges[1:] > edges[:-1]]            # non-empty buckets
    lengths = np.diff(np.append(starts, size))
    y = y[:size]
    nan = np.isnan(y)
    lo_y, hi_y = np.where(nan, np.inf, y), np.where(nan, -np.inf, y)
    bucket = np.repeat(np.arange(starts.size), lengths)
    pos = np.arange(size)
    i = np.minimum.reduceat(np.where(lo_y == np.minimum.reduceat(lo_y, starts)[bucket], pos, size), starts)
    j = np.minimum.reduceat(np.where(hi_y == np.maximum.reduceat(hi_y, starts)[bucket], pos, size), starts)
    finite = np.add.reduceat(np.isfinite(y).astype(np.int64), starts) > 0
    i, j = np.where(finite, i, starts), np.where(finite, j, starts)
    a, b = np.minimum(i, j), np.maximum(i, j)
    keep = np.column_stack([np.ones(a.size, dtype=bool), b != a]).ravel()
    return np.column_stack([a, b]).ravel()[keep]


def decimate_reference(t, y, n: int = MAX_POINTS):
    """The per-bucket loop :func:`decimate` replaced (same samples; kept as the tests' reference)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size <= n:
        return t, y
    nb = max(n // 2, 1)
    edges = np.linspace(0, t.size, nb + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        seg = y[a:b]
        if not np.any(np.isfinite(seg)):
            idx.append(a)
            continue
        i, j = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        idx.extend(sorted({i, j}))
    idx = np.asarray(idx, dtype=int)
    return t[idx], y[idx]


def detrended(t, x, mask, order: int = 2):
    """``x`` over ``mask`` minus its least-squares polynomial trend, centred on its mid-range.

    The same detrend as :func:`fltune.stages.verify.metrics.residual_vibration`, whose value is the half
    peak-to-peak of this curve: the check passes exactly when the curve stays within +-limit.
    """
    t = np.asarray(t, dtype=float)[mask]
    x = np.asarray(x, dtype=float)[mask]
    if x.size > order + 1:
        tc = t - t.mean()
        scale = max(float(np.max(np.abs(tc))), 1e-12)
        x = x - np.polyval(np.polyfit(tc / scale, x, order), tc / scale)
    if x.size:
        x = x - 0.5 * (np.max(x) + np.min(x))
    return t, x


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _checks(result) -> dict:
    return {c.name: c for c in result.checks}


def _limit(ax, value, gid, label, symmetric=True, ls="--"):
    """Horizontal limit line(s) at +-value (gid names the check), in LIMIT_COLOR."""
    if value is None or not math.isfinite(value):
        return
    for k, sgn in enumerate((1, -1) if symmetric else (1,)):
        ln = ax.axhline(sgn * value, color=LIMIT_COLOR, ls=ls, lw=1.0, zorder=5,
                        label=label if k == 0 else None)
        ln.set_gid(f"limit:{gid}")


def _band(ax, t0, t1, centre, check, label):
    """Dashed recovery band centre +- check.limit between t0 and t1 (angles in deg; gid names the check)."""
    for sgn in (1, -1):
        ln, = ax.plot([t0, t1], [(centre + sgn * check.limit) * _DEG] * 2, color=LIMIT_COLOR, ls="--",
                      lw=1.0, zorder=5, label=label if sgn > 0 else None)
        ln.set_gid(f"limit:{check.name}")


def _lines(ax, runs: dict, fn, scale=1.0):
    for key in draw_order(runs):
        s = runs[key]
        y = fn(s)
        if y is None:
            continue
        tt, yy = decimate(s["t"], np.asarray(y, dtype=float) * scale)
        st = controller_style(key)
        ln, = ax.plot(tt, yy, **st)
        ln.set_gid(f"controller:{key}")


def _panels(n, height=2.3):
    plt = _plt()
    fig, axes = plt.subplots(n, 1, figsize=(9, height * n + 0.5), sharex=True, squeeze=False)
    return fig, list(axes[:, 0])


def _finish(fig, axes, title):
    for ax in axes:
        ax.grid(True, alpha=0.3)
        h, lab = ax.get_legend_handles_labels()
        if h:
            ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()


def _get(s, k):
    return s.get(k)


def _shade(ax, t0, t1, style, label=None):
    if t0 is None or t1 is None or not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        return
    sp = ax.axvspan(t0, t1, label=label, **style)
    sp.set_gid("contact" if style is _CONTACT else "judged")


def _runs(result, scen) -> dict:
    return {k: v for (s, k), v in result.series.items() if s == scen and v}


def _torque_figure(result, params, scen, runs, n_fig_label, limit_nm, limit_text, extra=None):
    fig, axes = _panels(1, 2.8)
    _lines(axes[0], runs, lambda s: s.get("torque_applied"))
    _limit(axes[0], limit_nm, f"{scen}.torque_limit_nm", limit_text)
    act = ((params or {}).get("actuator") or {}).get("peak_torque_nm")
    if act is not None and math.isfinite(float(act)) and float(act) != limit_nm:
        _limit(axes[0], float(act), "actuator.peak_torque_nm", f"actuator peak torque ±{float(act):.3g} N m",
               ls=":")
    if extra:
        extra(axes)
    axes[0].set_ylabel("applied joint torque (N m)")
    _finish(fig, axes, n_fig_label)
    return fig


def _free_motion(result, params, chk) -> list[ReportFigure]:
    from . import metrics as M
    runs = _runs(result, "free_motion")
    if not runs:
        return []
    d = result.definitions.get("free_motion", {})
    fl = f"free_motion.{DESIGNED}"
    windows = [(st["t_end_move_s"] + d.get("settle_s", 0.0), st["t_end_hold_s"]) for st in d.get("steps", [])]
    first = runs.get(DESIGNED) or next(iter(runs.values()))
    out = []

    # joint angle and speed
    fig, ax = _panels(2)
    _lines(ax[0], runs, lambda s: s["theta"], _DEG)
    ln, = ax[0].plot(*decimate(first["t"], first["theta_d"] * _DEG), "k--", lw=0.8, zorder=4,
                     label="commanded θ_d")
    vc = chk.get(f"{fl}.max_joint_velocity_rad_s")
    _lines(ax[1], runs, lambda s: s["theta_dot"])
    V = d.get("velocity_limit_rad_s")
    if V is not None and math.isfinite(V):
        for sgn in (1, -1):
            ax[1].axhline(sgn * V, color="0.4", ls=":", lw=0.9, zorder=4,
                          label=f"V = {V:.3g} rad/s (proxy bound)" if sgn > 0 else None)
    if vc:
        _limit(ax[1], vc.limit, vc.name, f"checked limit V (1 + tolerance) = ±{vc.limit:.3g} rad/s")
    ax[0].set_ylabel("joint angle (deg)")
    ax[1].set_ylabel("joint speed (rad/s)")
    _finish(fig, ax, "Free motion: joint angle and joint speed")
    out.append(ReportFigure("free_motion_joint.png", fig, "Free motion: joint angle and speed",
                            "The joint follows the commanded steps; the speed must stay inside the red dashed "
                            "lines (V times 1 + velocity_tolerance) wherever the command asks for more than V. "
                            "The proxy is bounded at V (grey dotted); the joint overshoots it through the PID "
                            "coupling.", [vc.name] if vc else []))

    # tip error in mm against the band
    tc = chk.get(f"{fl}.tip_error_max_m")
    fig, ax = _panels(1, 3.2)
    for a, b in windows:
        _shade(ax[0], a, b, _JUDGED, "judged (settled holds)" if (a, b) == windows[0] else None)
    _lines(ax[0], runs, lambda s: M.tip_ray_error(s["tip_x"], s["tip_y"], s["theta_d"]), 1e3)
    if tc:
        _limit(ax[0], tc.limit * 1e3, tc.name, f"tip band ±{tc.limit * 1e3:.3g} mm (tip_error_m)")
        lim = max(4 * tc.limit * 1e3, 1.0)
        ax[0].set_ylim(-lim, lim)
    ax[0].set_ylabel("tip error from the commanded ray (mm)")
    _finish(fig, ax, "Free motion: tip error (deflection included)")
    out.append(ReportFigure("free_motion_tip.png", fig, "Free motion: tip error in mm",
                            "Distance of the true tip from the commanded ray, in mm. In the grey windows (each "
                            "hold, after settling) the designed controller must stay inside the red band; "
                            "without deflection compensation the gravity offset shows as a static error.",
                            [tc.name] if tc else []))

    # strain and the residual vibration it is judged by
    rc = chk.get(f"{fl}.residual_vibration_strain")
    fig, ax = _panels(2)
    _lines(ax[0], runs, lambda s: s["strain_true"], 1e6)
    for k, (a, b) in enumerate(windows):
        _shade(ax[0], a, b, _JUDGED, "judged windows" if k == 0 else None)
        _shade(ax[1], a, b, _JUDGED)
    for key in draw_order(runs):
        s = runs[key]
        st = controller_style(key)
        for k, (a, b) in enumerate(windows):
            tt, yy = detrended(s["t"], s["strain_true"], M.window_mask(s["t"], a, b))
            ln, = ax[1].plot(*decimate(tt, yy * 1e6, MAX_POINTS // max(len(windows), 1)),
                             **dict(st, label=st["label"] if k == 0 else None))
            ln.set_gid(f"controller:{key}")
    if rc:
        _limit(ax[1], rc.limit * 1e6, rc.name, f"residual limit ±{rc.limit * 1e6:.3g} µε")
    ax[0].set_ylabel("strain at the gauge (µε)")
    ax[1].set_ylabel("residual strain, detrended (µε)")
    _finish(fig, ax, "Free motion: strain and residual vibration")
    out.append(ReportFigure("free_motion_strain.png", fig, "Free motion: strain and residual vibration",
                            "Top: strain at the gauge. Bottom: in each judged window, the strain minus its "
                            "quadratic trend, centred: its half peak-to-peak is the residual vibration, so the "
                            "designed controller passes when its curve stays inside the red lines.",
                            [rc.name] if rc else []))

    F = result.scenarios["free_motion"].get(DESIGNED, {}).get(
        "torque_limit_nm", float(((params or {}).get("vbpsmc") or {}).get("torque_limit", math.nan)))
    fig = _torque_figure(result, params, "free_motion", runs, "Free motion: applied joint torque", F,
                         f"F = ±{F:.3g} N m (torque limit)")
    out.append(ReportFigure("free_motion_torque.png", fig, "Free motion: joint torque",
                            "The applied torque stays within the controller's torque limit F (red dashed) and "
                            "the actuator's peak torque (red dotted).", []))
    out += _proxy_figure(result, "free_motion", runs)
    return out


def _proxy_figure(result, scen, runs) -> list[ReportFigure]:
    prox = {k: v for k, v in runs.items() if np.any(np.isfinite(v.get("proxy_angle", np.array([np.nan]))))}
    if not prox:
        return []
    fig, ax = _panels(2)
    _lines(ax[0], prox, lambda s: s["proxy_angle"] - s["theta"], _DEG)
    _lines(ax[1], prox, lambda s: s.get("v_c"))
    ax[0].set_ylabel("proxy − joint angle (deg)")
    ax[1].set_ylabel("strain feedback v_c (rad/s)")
    title = f"{_SCEN[scen]}: proxy against joint, strain-feedback velocity"
    _finish(fig, ax, title)
    return [ReportFigure(f"{scen}_proxy.png", fig, title,
                         "The proxy leads the joint through the PID coupling (eq. 8); v_c is the strain "
                         "feedback's velocity command (eq. 32), zero for the controllers without it.", [])]


_SCEN = {"free_motion": "Free motion", "collision": "Collision", "human_push": "Human push"}


def _collision(result, params, chk) -> list[ReportFigure]:
    runs = _runs(result, "collision")
    if not runs:
        return []
    d = result.definitions.get("collision", {})
    m = result.scenarios["collision"].get(DESIGNED, {})
    fl = f"collision.{DESIGNED}"
    t_c, t_e = m.get("first_contact_s"), m.get("contact_end_s")
    t_rel = d.get("t_release_s")
    out = []

    def contact(axes):
        for k, a in enumerate(axes):
            _shade(a, t_c, t_e, _CONTACT, "contact (FL-VB-PSMC)" if k == 0 else None)
            if t_rel is not None:
                a.axvline(t_rel, color="0.3", lw=0.8, ls="-.", zorder=4,
                          label="obstacle removed" if k == 0 else None)

    fig, ax = _panels(2)
    contact(ax)
    _lines(ax[0], runs, lambda s: s["theta"], _DEG)
    if d.get("obstacle_rad") is not None:
        ax[0].axhline(d["obstacle_rad"] * _DEG, color="0.3", lw=0.8, ls=":", label="obstacle (load cell), tip angle")
    oc = chk.get(f"{fl}.recovery_overshoot_rad")
    fin = m.get("final_angle_rad")
    if oc and fin is not None and t_rel is not None:
        t_end = float(runs[next(iter(runs))]["t"][-1])
        _band(ax[0], t_rel, t_end, fin, oc, f"recovery band: final angle ±{oc.limit * _DEG:.3g} deg")
    _lines(ax[1], runs, lambda s: s["theta_dot"])
    vc = chk.get(f"{fl}.max_free_joint_velocity_rad_s")
    if vc:
        _limit(ax[1], vc.limit, vc.name, f"checked limit V (1 + tolerance) = ±{vc.limit:.3g} rad/s (outside contact)")
    ax[0].set_ylabel("joint angle (deg)")
    ax[1].set_ylabel("joint speed (rad/s)")
    _finish(fig, ax, "Collision: joint angle and speed")
    out.append(ReportFigure("collision_joint.png", fig, "Collision: joint angle and speed",
                            "Yellow: the designed controller's contact with the load cell. Outside it, its joint "
                            "speed must stay inside the red dashed lines; after the obstacle is removed its "
                            "angle must stay in the recovery band. PSMC and PD, torque-limited have no velocity "
                            "bound and approach faster.", [c.name for c in (vc, oc) if c]))

    fig, ax = _panels(1, 3.0)
    contact(ax)
    _lines(ax[0], runs, lambda s: s.get("contact_force_filtered", s.get("contact_force")))
    fc = chk.get(f"{fl}.peak_contact_force_n")
    if fc:
        _limit(ax[0], fc.limit, fc.name, f"max contact force {fc.limit:.3g} N", symmetric=False)
    bw = m.get("load_cell_bandwidth_hz", d.get("load_cell_bandwidth_hz"))
    ax[0].set_ylabel(f"contact force, load cell {bw:g} Hz (N)" if bw else "contact force (N)")
    _finish(fig, ax, "Collision: contact force as the load cell measures it")
    out.append(ReportFigure("collision_force.png", fig, "Collision: contact force",
                            "Contact force through the load cell's low-pass (the paper's measurement, Fig. 6c). "
                            "The paper reports a lower force for FL-VB-PSMC than for PD, torque-limited.",
                            [fc.name] if fc else []))

    fig, ax = _panels(1, 3.0)
    contact(ax)
    _lines(ax[0], runs, lambda s: s["strain_true"], 1e6)
    ax[0].set_ylabel("strain at the gauge (µε)")
    _finish(fig, ax, "Collision: strain at the gauge")
    out.append(ReportFigure("collision_strain.png", fig, "Collision: link deformation",
                            "Static strain in contact (paper Fig. 6d): lower means the link is bent less "
                            "against the obstacle.", []))

    F = d.get("torque_limit_nm", m.get("torque_limit_nm"))
    fig = _torque_figure(result, params, "collision", runs, "Collision: applied joint torque", F,
                         f"collision torque limit ±{F:.3g} N m (every controller)", contact)
    out.append(ReportFigure("collision_torque.png", fig, "Collision: joint torque",
                            "Every controller runs with the collision torque limit (red dashed, the paper's "
                            "2 N m by default); the torque saturates against the obstacle.", []))
    out += _tip_position(runs, "collision", contact)
    out += _proxy_figure(result, "collision", runs)
    return out


def _tip_position(runs, scen, extra=None) -> list[ReportFigure]:
    fig, ax = _panels(2)
    if extra:
        extra(ax)
    _lines(ax[0], runs, lambda s: s["tip_y"])
    _lines(ax[1], runs, lambda s: s["tip_x"])
    ax[0].set_ylabel("tip height y (m)")
    ax[1].set_ylabel("tip x (m)")
    title = f"{_SCEN[scen]}: true tip position (deflection included)"
    _finish(fig, ax, title)
    return [ReportFigure(f"{scen}_tip.png", fig, title,
                         "Position of the true tip (rigid motion plus deflection) in the joint's frame.", [])]


def _human_push(result, params, chk) -> list[ReportFigure]:
    from . import evaluate as E
    from . import metrics as M
    runs = _runs(result, "human_push")
    if not runs:
        return []
    d = result.definitions.get("human_push", {})
    fl = f"human_push.{DESIGNED}"
    lp = d.get("large_push", {})
    pushes = [tuple(x) for x in d.get("small_pushes_t_s", [])]
    if lp:
        pushes.append((lp["t_on_s"], lp["t_release_s"]))
    if d.get("cyclic_t_s"):
        pushes.append(tuple(d["cyclic_t_s"]))
    out = []

    def shade(axes):
        for k, a in enumerate(axes):
            for j, (t0, t1) in enumerate(pushes):
                _shade(a, t0, t1, _CONTACT, "pushed" if (k == 0 and j == 0) else None)

    fig, ax = _panels(2)
    shade(ax)
    _lines(ax[0], runs, lambda s: s["theta"], _DEG)
    if d.get("theta_ref_rad") is not None:
        ax[0].axhline(d["theta_ref_rad"] * _DEG, color="k", ls="--", lw=0.8, label="commanded θ_d")
    oc = chk.get(f"{fl}.recovery_overshoot_rad")
    s0 = runs.get(DESIGNED)
    if oc and s0 is not None and lp and d.get("cyclic_t_s"):
        t_cyc = d["cyclic_t_s"][0]
        target = E.final_value(s0["t"], s0["theta"], 0.5, t_cyc)
        _band(ax[0], lp["t_release_s"], t_cyc, target, oc, f"recovery band ±{oc.limit * _DEG:.3g} deg")
    _lines(ax[1], runs, lambda s: s["theta_dot"])
    vc = chk.get(f"{fl}.max_recovery_velocity_rad_s")
    if vc:
        _limit(ax[1], vc.limit, vc.name, f"checked limit V (1 + tolerance) = ±{vc.limit:.3g} rad/s (recovery)")
    ax[0].set_ylabel("joint angle (deg)")
    ax[1].set_ylabel("joint speed (rad/s)")
    _finish(fig, ax, "Human push: joint angle and speed")
    out.append(ReportFigure("human_push_joint.png", fig, "Human push: joint angle and speed",
                            "Yellow: a person pushes the link (two moderate pushes, the large push, the cyclic "
                            "push). After the large push the designed controller must return inside the red "
                            "recovery band without overshoot, at a speed inside the red dashed lines (judged "
                            "from the turning point after the release).", [c.name for c in (oc, vc) if c]))

    rc = chk.get(f"{fl}.residual_vibration_strain")
    wins = []
    if d.get("vibration_window_s"):
        wins.append(tuple(d["vibration_window_s"]))
    if d.get("cyclic_t_s") and s0 is not None:
        wins.append((d["cyclic_t_s"][1] + d.get("settle_s", 1.5), float(s0["t"][-1])))
    fig, ax = _panels(2)
    shade(ax[:1])
    _lines(ax[0], runs, lambda s: s["strain_true"], 1e6)
    for k, (a, b) in enumerate(wins):
        _shade(ax[0], a, b, _JUDGED, "judged windows" if k == 0 else None)
        _shade(ax[1], a, b, _JUDGED)
    for key in draw_order(runs):
        s = runs[key]
        st = controller_style(key)
        for k, (a, b) in enumerate(wins):
            tt, yy = detrended(s["t"], s["strain_true"], M.window_mask(s["t"], a, b))
            ln, = ax[1].plot(*decimate(tt, yy * 1e6, MAX_POINTS // 2), **dict(st, label=st["label"] if k == 0 else None))
            ln.set_gid(f"controller:{key}")
    if rc:
        _limit(ax[1], rc.limit * 1e6, rc.name, f"residual limit ±{rc.limit * 1e6:.3g} µε")
    ax[0].set_ylabel("strain at the gauge (µε)")
    ax[1].set_ylabel("residual strain, detrended (µε)")
    _finish(fig, ax, "Human push: strain and residual vibration")
    out.append(ReportFigure("human_push_strain.png", fig, "Human push: strain and residual vibration",
                            "Bottom: the strain minus its quadratic trend in the judged windows (after the large "
                            "push, after the cyclic push), centred: the designed controller passes when its curve "
                            "stays inside the red lines (vibration-free recovery, Fig. 7 region B).",
                            [rc.name] if rc else []))

    fig, ax = _panels(1, 3.0)
    shade(ax)
    _lines(ax[0], runs, lambda s: s.get("external_force"))
    ax[0].set_ylabel("push force (N)")
    _finish(fig, ax, "Human push: push force")
    out.append(ReportFigure("human_push_force.png", fig, "Human push: push force",
                            "The force the simulated person applies (the same pushes for every controller).", []))
    m = result.scenarios["human_push"].get(DESIGNED, {})
    F = m.get("torque_limit_nm", float(((params or {}).get("vbpsmc") or {}).get("torque_limit", math.nan)))
    fig = _torque_figure(result, params, "human_push", runs, "Human push: applied joint torque", F,
                         f"F = ±{F:.3g} N m (torque limit)", shade)
    out.append(ReportFigure("human_push_torque.png", fig, "Human push: joint torque",
                            "The controller yields at its torque limit F (red dashed) while pushed: compliance "
                            "comes from the saturation (paper Sec. II).", []))
    out += _tip_position(runs, "human_push", shade)
    out += _proxy_figure(result, "human_push", runs)
    return out


#: robustness metric -> (check name, axis label, scale)
_ROBUST_METRICS = (("tip_error_max_m", "robustness.tip_error_max_m", "max tip error (mm)", 1e3),
                   ("max_joint_velocity_rad_s", "robustness.max_joint_velocity_rad_s", "max joint speed (rad/s)", 1.0),
                   ("residual_vibration_strain", "robustness.residual_vibration_strain",
                    "residual vibration (µε)", 1e6))
_PARAM_LABELS = {"payload_mass_kg": "payload (kg)", "youngs_factor": "Young's modulus factor (1)",
                 "damping_factor": "structural damping factor (1)", "friction_factor": "joint friction factor (1)",
                 "delay_samples": "torque delay (samples)"}


def _robustness(result, chk) -> list[ReportFigure]:
    from fltune.plotting import DESIGNED_COLOR
    rb = result.scenarios.get("robustness")
    if not rb or not rb.get("samples"):
        return []
    samples = rb["samples"]
    keys = [k for k in _PARAM_LABELS
            if len({round(float(s["perturbation"].get(k, 0.0)), 12) for s in samples}) > 1]
    if not keys:
        keys = ["payload_mass_kg"]
    plt = _plt()
    nr, nc = len(_ROBUST_METRICS), len(keys)
    fig, axes = plt.subplots(nr, nc, figsize=(2.6 * nc + 1.2, 2.3 * nr + 0.8), squeeze=False, sharey="row")
    corner = np.array([s["perturbation"].get("kind") == "corner" for s in samples])
    names = []
    for i, (mk, cname, lab, sc) in enumerate(_ROBUST_METRICS):
        y = np.array([float(s["metrics"].get(mk, math.nan)) * sc for s in samples])
        c = chk.get(cname)
        if c:
            names.append(c.name)
        for j, pk in enumerate(keys):
            ax = axes[i, j]
            x = np.array([float(s["perturbation"].get(pk, math.nan)) for s in samples])
            ax.plot(x[~corner], y[~corner], "o", ms=3.5, color="#9e9e9e", zorder=3,
                    label="Monte Carlo sample" if (i == 0 and j == 0) else None)
            ax.plot(x[corner], y[corner], "s", ms=5, color=DESIGNED_COLOR, zorder=10,
                    label="corner (one parameter at an end)" if (i == 0 and j == 0) else None)
            if c:
                ln = ax.axhline(c.limit * sc, color=LIMIT_COLOR, ls="--", lw=1.0, zorder=5,
                                label="check limit" if (i == 0 and j == 0) else None)
                ln.set_gid(f"limit:{c.name}")
            ax.set_ylabel(lab, fontsize=8 if j else 10)
            if i == nr - 1:
                ax.set_xlabel(_PARAM_LABELS.get(pk, pk))
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Robustness: {len(samples)} FL-VB-PSMC runs, one column per uncertain parameter", fontsize=10)
    fig.tight_layout()
    return [ReportFigure("robustness_samples.png", fig, "Robustness: each figure against each uncertain parameter",
                         "Each column plots every corner (squares: one parameter at an end of its range) and Monte "
                         "Carlo sample (dots: all parameters drawn at once) against one uncertain parameter. Every "
                         "point must lie below the red line; a trend across a column names the parameter that "
                         "drives a failure.", names)]


#: corner scenario check -> (scenario, metric, axis label, scale)
_CORNER_CHECKS = (("robustness.collision.max_free_joint_velocity_rad_s", "collision", "max_free_joint_velocity_rad_s",
                   "collision: speed outside contact (rad/s)", 1.0),
                  ("robustness.collision.recovery_overshoot_rad", "collision", "recovery_overshoot_rad",
                   "collision: recovery overshoot (deg)", _DEG),
                  ("robustness.human_push.max_recovery_velocity_rad_s", "human_push", "max_recovery_velocity_rad_s",
                   "push: recovery speed (rad/s)", 1.0),
                  ("robustness.human_push.recovery_overshoot_rad", "human_push", "recovery_overshoot_rad",
                   "push: recovery overshoot (deg)", _DEG),
                  ("robustness.human_push.residual_vibration_strain", "human_push", "residual_vibration_strain",
                   "push: residual vibration (µε)", 1e6))


def _corners(result, chk) -> list[ReportFigure]:
    from fltune.plotting import DESIGNED_COLOR
    corners = (result.scenarios.get("robustness") or {}).get("corners") or {}
    rows = [(c, chk[c[0]]) for c in _CORNER_CHECKS if c[1] in corners and c[0] in chk]
    if not rows:
        return []
    plt = _plt()
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 1.9 * len(rows) + 1.6), sharex=True, squeeze=False)
    axes = list(axes[:, 0])
    names = None
    for ax, ((cname, scen, mk, lab, sc), c) in zip(axes, rows):
        runs = corners[scen]["runs"]
        names = [r["perturbation"].get("corner") or str(r["perturbation"].get("index")) for r in runs]
        y = [float(r["metrics"].get(mk, math.nan)) * sc for r in runs]
        ax.plot(range(len(y)), y, "s", ms=5, color=DESIGNED_COLOR, zorder=10)
        ln = ax.axhline(c.limit * sc, color=LIMIT_COLOR, ls="--", lw=1.0, zorder=5, label="check limit")
        ln.set_gid(f"limit:{c.name}")
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xticks(range(len(names)), [n.replace("_", " ") for n in names], rotation=30, ha="right",
                        fontsize=7)
    axes[-1].set_xlabel("robustness corner (one uncertain parameter at an end of its range)")
    fig.suptitle("Robustness corners: collision and human push, FL-VB-PSMC", fontsize=10)
    fig.tight_layout()
    return [ReportFigure("robustness_corners.png", fig, "Robustness corners: collision and human push",
                         "The collision and the push requirements at every corner of the uncertainty: each square "
                         "must lie below its red line; the corner that crosses it names the parameter and the end "
                         "that break the requirement.", [r[1].name for r in rows])]


#: the verify figures in report order, by group (a group can be drawn in another process: tune)
VERIFY_GROUPS = ("free_motion", "collision", "human_push", "robustness", "corners")


def verify_group_figures(result, params: dict | None, group: str) -> list[ReportFigure]:
    """The verify figures of one group of :data:`VERIFY_GROUPS` (in report order within the group)."""
    import matplotlib
    chk = _checks(result)
    build = {"free_motion": lambda: _free_motion(result, params, chk),
             "collision": lambda: _collision(result, params, chk),
             "human_push": lambda: _human_push(result, params, chk),
             "robustness": lambda: _robustness(result, chk),
             "corners": lambda: _corners(result, chk)}[group]
    with matplotlib.rc_context({"figure.max_open_warning": 0}):   # ~25 figures, closed by the caller
        return build()


def verify_figures(result, params: dict | None = None) -> list[ReportFigure]:
    """Every verify figure the result supports, in report order (free motion, collision, human push,
    robustness). ``params``: the judged set (torque limits, actuator); optional."""
    return [f for g in VERIFY_GROUPS for f in verify_group_figures(result, params, g)]
