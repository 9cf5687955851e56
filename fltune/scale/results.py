"""Sweep results: the column set, CSV, JSON and (with pyarrow) Parquet writers, and the plot.

Every file is written atomically. CSV cells: numbers as ``repr`` (round-trip), ``inf``/``-inf``,
booleans ``true``/``false``, missing values empty, lists as JSON. The JSON file holds the same rows
(non-finite numbers as the strings ``"inf"``/``"nan"``, as every fltune JSON) plus the sweep's
settings.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["columns_of", "write_csv", "write_json", "write_parquet", "plot_sweep", "output_paths",
           "SWEEP_SCHEMA", "read_csv_rows"]

SWEEP_SCHEMA = "fltune-sweep/1"


def output_paths(output) -> dict[str, Path]:
    """``RESULTS.csv`` -> the csv, json, parquet, png paths and the default cache directory."""
    p = Path(output)
    stem = p.with_suffix("") if p.suffix.lower() in (".csv", ".json", ".parquet", ".png") else p
    return {"csv": stem.with_name(stem.name + ".csv"), "json": stem.with_name(stem.name + ".json"),
            "parquet": stem.with_name(stem.name + ".parquet"), "png": stem.with_name(stem.name + ".png"),
            "cache": stem.with_name(stem.name + ".cache")}


def columns_of(rows: list[dict], axis_paths: list[str]) -> list[str]:
    """Axis columns, the base columns, then every other column in first-seen (point) order."""
    from .points import BASE_COLUMNS
    cols = list(axis_paths) + [c for c in BASE_COLUMNS if c not in axis_paths]
    seen = set(cols)
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return cols


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


def csv_text(rows: list[dict], columns: list[str]) -> str:
    """The CSV text (header row, one row per point)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
    return buf.getvalue()


def write_csv(path, rows: list[dict], columns: list[str]) -> Path:
    from fltune.fileio import atomic_write_text
    atomic_write_text(path, csv_text(rows, columns))
    return Path(path)


def read_csv_rows(path) -> list[dict[str, str]]:
    """The CSV rows as dicts of strings (for tests and tools)."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def write_json(path, rows: list[dict], columns: list[str], meta: dict) -> Path:
    from fltune.fileio import atomic_write_text, dump_json
    atomic_write_text(path, dump_json({"schema": SWEEP_SCHEMA, **meta, "columns": columns,
                                       "rows": [{c: r.get(c) for c in columns} for r in rows]}))
    return Path(path)


def write_parquet(path, rows: list[dict], columns: list[str]) -> Path | None:
    """Parquet when pyarrow is importable (None otherwise). Mixed-type columns become strings."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    data = {}
    for c in columns:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} or kinds <= {bool} or kinds <= {str}:
            data[c] = vals
        else:
            data[c] = [None if v is None else _cell(v) for v in vals]
    buf = pa.BufferOutputStream()
    pq.write_table(pa.table(data), buf)
    from fltune.fileio import atomic_write_bytes
    atomic_write_bytes(path, buf.getvalue().to_pybytes())
    return Path(path)


def _numeric(vals: list) -> tuple[list[float], list[str] | None]:
    try:
        return [float(v) for v in vals], None
    except (TypeError, ValueError):
        cats = list(dict.fromkeys(str(v) for v in vals))
        return [float(cats.index(str(v))) for v in vals], cats


def _verdict(r: dict) -> str:
    if r.get("status") != "ok":
        return str(r.get("status"))
    if r.get("passed") is None:
        return "ok"
    return "passed" if r["passed"] else "checks failed"


_STYLE = {"passed": ("tab:green", "o"), "ok": ("tab:blue", "o"), "checks failed": ("tab:red", "X"),
          "refused": ("0.5", "s"), "failed": ("k", "^")}


def plot_sweep(path, rows: list[dict], axes: list[str], metric: str, title: str = "") -> Path | None:
    """Two panels over one or two axes: the verdict of every point, and ``metric`` as colour.

    With more axes than plotted, the points of the other axes are overlaid (the verdict panel counts
    them: ``k/n`` passed at each location). Returns None when no row has an axis value to plot.
    """
    if not rows or not axes:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fltune.plotting import save_png
    x, xcats = _numeric([r[axes[0]] for r in rows])
    if len(axes) > 1:
        y, ycats = _numeric([r[axes[1]] for r in rows])
    else:
        y, ycats = [0.0] * len(rows), None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    verdicts = [_verdict(r) for r in rows]
    for v in _STYLE:
        idx = [i for i, w in enumerate(verdicts) if w == v]
        if idx:
            col, mk = _STYLE[v]
            a1.scatter([x[i] for i in idx], [y[i] for i in idx], c=col, marker=mk, s=70, label=v)
    groups: dict[tuple, list[int]] = {}
    for i in range(len(rows)):
        groups.setdefault((x[i], y[i]), []).append(i)
    if any(len(g) > 1 for g in groups.values()):
        for (gx, gy), idx in groups.items():
            k = sum(verdicts[i] in ("passed", "ok") for i in idx)
            a1.annotate(f"{k}/{len(idx)}", (gx, gy), textcoords="offset points", xytext=(6, 6), fontsize=7)
    a1.legend(fontsize=8, loc="best")
    a1.set_title("verdict per point")
    vals = []
    for r in rows:
        v = r.get(metric)
        vals.append(float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan)
    ok = [i for i, v in enumerate(vals) if math.isfinite(v)]
    if ok:
        sc = a2.scatter([x[i] for i in ok], [y[i] for i in ok], c=[vals[i] for i in ok], cmap="viridis",
                        s=90, marker="s")
        fig.colorbar(sc, ax=a2, label=metric)
        if len(ok) <= 60:
            for i in ok:
                a2.annotate(f"{vals[i]:.3g}", (x[i], y[i]), textcoords="offset points", xytext=(6, 6), fontsize=7)
    overlaid = any(len(g) > 1 for g in groups.values())
    a2.set_title(metric + (" (points of the other axes overlaid)" if overlaid else ""))
    for a in (a1, a2):
        a.set_xlabel(axes[0])
        if xcats:
            a.set_xticks(range(len(xcats)), xcats)
        if len(axes) > 1:
            a.set_ylabel(axes[1])
            if ycats:
                a.set_yticks(range(len(ycats)), ycats)
        else:
            a.set_yticks([])
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    save_png(fig, path)
    return Path(path)
