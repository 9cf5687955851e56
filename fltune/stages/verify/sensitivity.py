"""One-at-a-time sensitivity: which assumption decides this verdict (``fltune verify --sensitivity``).

Each uncertain quantity of the robot (its ``uncertainty`` section or the defaults, fltune.uncertainty) is
swept over its range at :data:`SWEEP_POINTS` evenly spaced values (ends included; whole numbers for the
delay, duplicates dropped), the others nominal. Every point is one short robustness free motion (the
same run as a robustness corner, with the same delay handling) plus its discrete loop analysis, judged
by the same :func:`fltune.stages.verify.robustness.robustness_checks` with the requirements' limits. The
collision and human-push runs are not swept (they triple the cost; their requirements are judged at the
robustness corners, which are the ends of the same ranges).

**Margin** of a check at a point: the signed distance to its limit in the check's own unit, positive
when it passes (``limit - value`` for ``<=`` checks, ``value - limit`` for ``>=``); a pass/fail check
(finite, stable) has margin +1 or -1. **Flip**: where the margin changes sign between two neighbouring
sweep points, the value is interpolated linearly between them (the midpoint for a pass/fail check);
only the first flip of each check is given. Linear interpolation between 5 points: read it as "between
these two sweep points", not as a precise threshold.

JSON (top-level ``sensitivity``): a list of ``{parameter, label, unit, nominal, values,
checks: {name: [margin, ...]}, flips_at: {name: value}}`` (``flips_at`` holds the checks that flip).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["SWEEP_POINTS", "sweep_values", "sensitivity_perturbations", "margin_of", "flip_value",
           "sensitivity_study", "deciding", "tornado_figure"]

#: sweep points per quantity (ends included)
SWEEP_POINTS = 5


def sweep_values(q, robot, points: int = SWEEP_POINTS) -> list[float]:
    """``points`` evenly spaced values over the quantity's range (whole, unique for an integer one)."""
    lo, hi = (float(x) for x in q.bounds(robot))
    vals = np.linspace(lo, hi, int(points)) if hi > lo else np.array([lo])
    if q.integer:
        vals = np.unique(np.round(vals))
    return [float(v) for v in vals]


def sensitivity_perturbations(robot, points: int = SWEEP_POINTS) -> list[dict[str, Any]]:
    """Every sweep point as a perturbation (``kind: sensitivity``, ``parameter``, ``index``), the others
    nominal; keys as the robustness samples' (fltune.stages.verify.robustness)."""
    from .robustness import _nominal, _point, uncertain_quantities
    table = uncertain_quantities(robot)
    nom = _nominal(robot, table)
    out = []
    for q in table:
        for i, v in enumerate(sweep_values(q, robot, points)):
            out.append(_point(robot, {**nom, q.key: v},
                              {"kind": "sensitivity", "parameter": q.key, "index": i}))
    return out


def margin_of(check) -> float:
    """Signed distance to the limit, check's own unit, positive = passes (pass/fail checks: +-1)."""
    v, lim, cmp = check.value, check.limit, check.comparison
    if cmp in ("<=", "<") and _finite(v) and _finite(lim):
        return float(lim) - float(v)
    if cmp in (">=", ">") and _finite(v) and _finite(lim):
        return float(v) - float(lim)
    if cmp in ("<=", "<", ">=", ">"):
        return math.nan if not check.passed else math.inf
    return 1.0 if check.passed else -1.0


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def flip_value(values: list[float], margins: list[float], boolean: bool = False) -> float | None:
    """First value where the margin changes sign, interpolated linearly between sweep points."""
    for (v0, m0), (v1, m1) in zip(zip(values, margins), zip(values[1:], margins[1:])):
        if not (_finite(m0) and _finite(m1)):
            continue
        if (m0 >= 0) != (m1 >= 0):
            if boolean or m0 == m1:
                return 0.5 * (v0 + v1)
            return float(v0 + (v1 - v0) * m0 / (m0 - m1))
    return None


def sensitivity_study(robot, points: list[dict], req, final_error_limit_rad: float) -> list[dict[str, Any]]:
    """The sensitivity list from the sweep runs.

    Parameters
    ----------
    robot : the nominal robot (labels, nominal values, sweep order).
    points : ``{"perturbation", "metrics"}`` of every sweep run (any order).
    req : the requirements (fltune.stages.verify.requirements); every limit from it.
    final_error_limit_rad : converged joint error, rad (fltune.stages.verify.runner.FINAL_ERROR_LIMIT_RAD).
    """
    from fltune.uncertainty import QUANTITIES
    from .robustness import aggregate, robustness_checks, uncertain_quantities
    out = []
    for q in uncertain_quantities(robot):
        runs = sorted((p for p in points if p["perturbation"].get("parameter") == q.key),
                      key=lambda p: p["perturbation"]["index"])
        if not runs:
            continue
        values = [float(p["perturbation"][q.key]) for p in runs]
        checks: dict[str, list[float]] = {}
        kinds: dict[str, bool] = {}
        for j, p in enumerate(runs):
            for c in robustness_checks(aggregate([p]), req, final_error_limit_rad):
                checks.setdefault(c.name, [math.nan] * len(runs))[j] = margin_of(c)
                kinds[c.name] = c.comparison not in ("<=", "<", ">=", ">")
        flips = {}
        for name, ms in checks.items():
            f = flip_value(values, ms, kinds[name])
            if f is not None:
                flips[name] = f
        unit = QUANTITIES[q.key].unit if q.key in QUANTITIES else ""
        out.append({"parameter": q.key, "label": q.label, "unit": unit, "nominal": float(q.nominal(robot)),
                    "values": values, "checks": checks, "flips_at": flips})
    return out


def deciding(sensitivity: list[dict], check: str) -> list[tuple[str, float, float]]:
    """(parameter, min margin, max margin) of ``check`` over each sweep, widest span first."""
    rows = []
    for s in sensitivity:
        ms = [m for m in s["checks"].get(check, []) if _finite(m)]
        if ms:
            rows.append((s["parameter"], min(ms), max(ms)))
    return sorted(rows, key=lambda r: -(r[2] - r[1]))


def tornado_figure(sensitivity: list[dict], checks: list[str] | None = None, max_checks: int = 4):
    """Tornado plot: per check, each parameter's margin range over its sweep (widest on top), the
    zero line (the limit) and, dashed, the nominal margin. Default checks: the ``max_checks`` with the
    smallest margin anywhere. Returns a matplotlib Figure."""
    from matplotlib.figure import Figure
    if checks is None:
        lowest: dict[str, float] = {}
        for s in sensitivity:
            for name, ms in s["checks"].items():
                ms = [m for m in ms if _finite(m)]
                if ms and not all(abs(m) == 1.0 for m in ms):
                    lowest[name] = min(lowest.get(name, math.inf), min(ms))
        checks = sorted(lowest, key=lambda n: lowest[n])[:max_checks]
    n = max(1, len(checks))
    fig = Figure(figsize=(7.5, 1.2 + 0.45 * max(3, len(sensitivity)) * n))
    axes = fig.subplots(n, 1, squeeze=False)
    for ax, name in zip(axes[:, 0], checks):
        rows = deciding(sensitivity, name)[::-1]
        for y, (par, lo, hi) in enumerate(rows):
            ax.barh(y, hi - lo, left=lo, color="tab:red" if lo < 0 else "tab:blue", alpha=0.75)
            s = next(x for x in sensitivity if x["parameter"] == par)
            if name in s["flips_at"]:
                ax.annotate(f"flips at {s['flips_at'][name]:.4g}", (hi, y), fontsize=7, va="center",
                            ha="left")
        ax.set_yticks(range(len(rows)), [r[0] for r in rows], fontsize=8)
        ax.axvline(0.0, color="k", lw=1)
        ax.set_title(f"{name}: margin to the limit over each range (others nominal)", fontsize=9)
        ax.set_xlabel("margin (check's unit; > 0 passes)", fontsize=8)
    if not checks:
        axes[0, 0].text(0.5, 0.5, "no sensitivity data", ha="center", transform=axes[0, 0].transAxes)
    fig.suptitle("Which assumption decides this verdict", fontsize=10)
    fig.tight_layout()
    return fig


def sensitivity_html(sensitivity: list[dict]) -> str:
    """The sensitivity table for the HTML report: per parameter, its range, and per check the margin
    at the low end, the nominal-side middle and the high end, and where the verdict flips."""
    from html import escape

    def f(x):
        return "—" if x is None or not _finite(x) else f"{float(x):.4g}"
    rows = []
    for s in sensitivity:
        for name, ms in s["checks"].items():
            if all(_finite(m) and abs(m) == 1.0 for m in ms) and name not in s["flips_at"]:
                continue          # a pass/fail check that never changes: nothing to read
            flip = s["flips_at"].get(name)
            rows.append(f"<tr><td class=\"l\">{escape(s['parameter'])}</td><td>{f(s['values'][0])} … "
                        f"{f(s['values'][-1])} {escape(s.get('unit', ''))}</td><td class=\"l\">{escape(name)}</td>"
                        f"<td>{' / '.join(f(m) for m in ms)}</td>"
                        f"<td>{'—' if flip is None else f(flip) + ' (interpolated)'}</td></tr>")
    return ("<h2>Sensitivity: which assumption decides this verdict</h2>"
            f"<p>Each uncertain quantity swept over its range at {SWEEP_POINTS} points, the others nominal "
            "(short robustness free motion per point). Margin: signed distance to the check's limit in its "
            "own unit, &gt; 0 passes.</p><table><tr><th class=\"l\">parameter</th><th>range</th>"
            "<th class=\"l\">check</th><th>margin at each point</th><th>verdict flips at</th></tr>"
            + "".join(rows) + "</table>")
