"""``verify --runtime c``: the scenarios run with the exported C runtime (the flashed code) as the
controller, beside the Python reference, and the two runs compared leaf by leaf.

Both runs use the reference loop (:func:`fltune.sim.simulate` with ``method="reference"``: the same
plant step, sensors and sub-step scheme), so the controller is the only difference. Python stays the
reference: the result is the C run's, its ``passed`` is true only when both runs pass, and its
``runtime_comparison`` block lists every metric and check value that differs (docs/verify.md).

With double precision and encoder quantisation off the two agree to rounding (1e-9 relative is the
tested bound). With quantisation on, a rounding difference of 4e-13 rad can move the measured angle by one
encoder count, which the loop then sees (0.135 N m through K_d/T on the paper arm): the block lists such
differences, and the verdicts must agree. A float build differs by binary32 rounding throughout.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from fltune.errors import InputError

__all__ = ["run_verify_c", "compare_results", "numeric_leaves", "task_controller_and_scenario",
           "RUNTIMES", "PRECISIONS"]

RUNTIMES = ("python", "c")
PRECISIONS = ("double", "float")


def task_controller_and_scenario(task, controller_params, ctrl, scen):
    """The controller and scenario of one verify task under its runtime options ``task.runtime``.

    ``runtime == "c"``: the C runtime of the task's variant, built from the export's files with the
    task's overrides applied; ``quantise_encoder`` (when given) replaces the scenario's setting.
    """
    ropt = task.runtime or {}
    if ropt.get("quantise_encoder") is not None:
        scen = dataclasses.replace(scen, sensors=dataclasses.replace(
            scen.sensors, quantise_encoder=bool(ropt["quantise_encoder"])))
    if ropt.get("runtime") == "c":
        from fltune.stages.export.c_controller import c_runtime_controller
        ctrl = c_runtime_controller(task.params, task.run.controller, controller_params,
                                    ropt.get("precision", "double"))
    return ctrl, scen


def numeric_leaves(tree: Any, prefix: str = "") -> dict[str, float]:
    """Every number (bools as 0/1) of a nested dict/list, keyed by its dotted path."""
    out: dict[str, float] = {}
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.update(numeric_leaves(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(tree, (list, tuple)):
        for i, v in enumerate(tree):
            out.update(numeric_leaves(v, f"{prefix}[{i}]"))
    elif isinstance(tree, (bool, int, float)) and not isinstance(tree, str):
        out[prefix] = float(tree)
    return out


def _diff(a: float, b: float) -> tuple[float, float]:
    """(|a - b|, |a - b| / max(|a|, |b|)); NaN == NaN and inf == inf count as 0."""
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0, 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf, math.inf
    d = abs(a - b)
    return d, d / max(abs(a), abs(b))


def compare_results(ref, other) -> dict[str, Any]:
    """The ``runtime_comparison`` block of two verify results (reference first).

    Returns
    -------
    dict
        ``verdict_python``, ``verdict_c``, ``verdicts_agree``, ``max_relative_difference`` (over every
        metric and check value), ``n_compared``, ``n_different``, ``checks`` (each check's two values
        and differences, and whether both passed alike) and ``metrics`` (every scenario metric that
        differs: dotted path, both values, absolute and relative difference), largest first.
    """
    ra, ca = numeric_leaves(ref.scenarios), numeric_leaves(other.scenarios)
    metrics = []
    worst = 0.0
    for key in sorted(set(ra) | set(ca)):
        a, b = ra.get(key, math.nan), ca.get(key, math.nan)
        d, r = _diff(a, b)
        if key not in ra or key not in ca:
            d = r = math.inf
        worst = max(worst, r)
        if r > 0:
            metrics.append({"metric": key, "python": a, "c": b, "abs_diff": d, "rel_diff": r})
    metrics.sort(key=lambda m: -m["rel_diff"])
    cb = {c.name: c for c in other.checks}
    checks = []
    for c in ref.checks:
        o = cb.get(c.name)
        v2 = float(o.value) if o is not None else math.nan
        d, r = _diff(float(c.value), v2)
        if o is None:
            d = r = math.inf
        worst = max(worst, r)
        checks.append({"name": c.name, "python": float(c.value), "c": v2, "abs_diff": d, "rel_diff": r,
                       "passed_python": bool(c.passed), "passed_c": bool(o.passed) if o else None,
                       "same_outcome": o is not None and bool(o.passed) == bool(c.passed)})
    return {"reference": "python", "n_compared": len(set(ra) | set(ca)) + len(checks),
            "n_different": len(metrics) + sum(1 for c in checks if c["rel_diff"] > 0),
            "max_relative_difference": worst,
            "verdict_python": bool(ref.passed), "verdict_c": bool(other.passed),
            "verdicts_agree": bool(ref.passed) == bool(other.passed),
            "checks": checks, "metrics": metrics}


def run_verify_c(params: dict, *, runtime: str = "c", precision: str = "double",
                 quantise_encoder: bool | None = None, report_dir=None,
                 progress: Callable | None = None, **kw):
    """:func:`fltune.stages.verify.run_verify` with the C runtime as the controller, compared with Python.

    Parameters
    ----------
    params : dict
        The PARAMS content.
    runtime : {"c"}
    precision : {"double", "float"}
        ``fltune_real`` of the C build.
    quantise_encoder : bool, optional
        Override the encoder quantisation of every scenario (both runs).
    report_dir, progress, **kw
        As :func:`fltune.stages.verify.run_verify` (the report is written once, for the C run, with the
        comparison).

    Returns
    -------
    VerifyResult
        The C run: checks and metrics of the flashed code, ``runtime_comparison`` against the Python
        run, ``passed`` only when both runs pass.

    Raises
    ------
    InputError
        Unknown runtime or precision; no C compiler (exit 2, one line).
    """
    from fltune.stages.export.c_build import require_c_compiler

    from .runner import run_verify
    if runtime not in RUNTIMES or runtime == "python":
        raise InputError(f"must be one of {', '.join(RUNTIMES)}, got {runtime!r}", field="--runtime")
    if precision not in PRECISIONS:
        raise InputError(f"must be one of {', '.join(PRECISIONS)}, got {precision!r}", field="--precision")
    require_c_compiler()
    base = {"method": "reference"}
    if quantise_encoder is not None:
        base["quantise_encoder"] = bool(quantise_encoder)
    ref = run_verify(params, _task_runtime={**base, "runtime": "python"}, **kw)
    res = run_verify(params, progress=progress,
                     _task_runtime={**base, "runtime": "c", "precision": precision}, **kw)
    block = compare_results(ref, res)
    block.update({"runtime": "c", "precision": precision, "loop": "reference",
                  "quantise_encoder": quantise_encoder})
    res.runtime_comparison = block
    res.settings = {**res.settings, "runtime": "c", "precision": precision,
                    **({"quantise_encoder": bool(quantise_encoder)} if quantise_encoder is not None else {})}
    if not block["verdicts_agree"]:
        res.warnings.append(f"runtime c: the C runtime's verdict ({'pass' if res.passed else 'FAIL'}) differs "
                            f"from the Python reference's ({'pass' if ref.passed else 'FAIL'}); "
                            f"verify fails (runtime_comparison)")
    elif block["n_different"]:
        res.warnings.append(f"runtime c ({precision}): {block['n_different']} of {block['n_compared']} metric "
                            f"and check values differ from Python, largest relative difference "
                            f"{block['max_relative_difference']:.3g} (runtime_comparison)")
    res.passed = bool(res.passed and ref.passed)
    if report_dir is not None:
        from .report import write_report
        res.report_files = write_report(res, report_dir)
    return res
