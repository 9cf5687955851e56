"""One sweep point through identify -> design -> verify, as one flat result row.

:func:`run_point` is the task the engine ships to the workers: a pure function of its
:class:`PointTask` (the point's full robot dict, the stage and its options), so its row does not
depend on where or when it runs.

Row columns (docs/sweep.md): the axis paths, then ``status`` (``ok`` | ``refused`` | ``failed``),
``reason``, ``stage_reached``, the model figures (``first_mode_hz``, ...), the design figures
(``strain_gain`` = K_s, ``damping_ratio`` = closed-loop zeta1, ``damping_ratio_open``, the
certificates and margins) and for the verify stage ``passed``, ``n_checks``, ``n_failed``,
``failed_checks`` and one ``check.<name>`` column per verify check (its measured value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["PointTask", "run_point", "point_hash", "failed_row", "timed_out_row", "BASE_COLUMNS",
           "TEST_FAULT_ENV", "test_faults"]

#: TEST-ONLY hook (not a CLI option, not a sweep-file key): ``FLTUNE_TEST_SWEEP_FAULT="1:hang,3:crash"``
#: in the environment of the process that runs ``fltune sweep`` makes the points of those indices (point
#: order, from 0) misbehave: ``hang`` sleeps forever (GIL released), ``hang-gil`` runs a regular
#: expression that never ends while holding the GIL (the worker's event loop blocks too), ``crash``
#: raises RuntimeError. The fault travels inside the point's task (:attr:`PointTask.test_fault`, not
#: part of the point's hash), so it acts the same on every scheduler. Used by tests/test_sweep_timeout.py.
TEST_FAULT_ENV = "FLTUNE_TEST_SWEEP_FAULT"
_FAULTS = ("hang", "hang-gil", "crash")

#: Columns every row has, in this order after the axis columns.
BASE_COLUMNS = ("status", "reason", "stage_reached", "first_mode_hz", "second_mode_hz",
                "first_mode_damping_ratio_structural", "first_mode_pinned_hub_hz",
                "rigid_inertia_kg_m2", "static_tip_deflection_m", "strain_gain", "damping_ratio",
                "damping_ratio_open", "worst_damping_ratio", "small_gain_bound", "small_gain_certified",
                "circle_certified", "circle_discrete_certified", "filter_center_hz",
                "joint_gm_db", "joint_pm_deg", "joint_speed_peak_ratio_rigid", "passed", "n_checks",
                "n_failed", "failed_checks", "paper_claims_reappeared")


@dataclass(frozen=True)
class PointTask:
    """Everything one point needs (picklable)."""
    index: int
    values: dict
    robot: dict                    # the base robot dict with the point's values set
    stage: str
    modes: int = 3
    design: dict = field(default_factory=dict)
    verify: dict = field(default_factory=dict)
    source: str = "<sweep>"
    test_fault: str | None = None  # TEST-ONLY (TEST_FAULT_ENV); never part of the point's identity


def point_hash(task: PointTask) -> str:
    """Hash of everything the row depends on (the cache key): robot, stage, options, fltune version."""
    from fltune import __version__
    from fltune.fileio import canonical_hash
    return canonical_hash({"robot": task.robot, "stage": task.stage, "modes": task.modes,
                           "design": task.design if task.stage != "identify" else {},
                           "verify": task.verify if task.stage == "verify" else {},
                           "fltune_version": __version__})


def _row(task: PointTask) -> dict[str, Any]:
    row: dict[str, Any] = dict(task.values)
    row.update({c: None for c in BASE_COLUMNS})
    return row


def failed_row(task: PointTask, reason: str) -> dict[str, Any]:
    """The row of a point that crashed, timed out or lost its workers."""
    row = _row(task)
    row.update(status="failed", reason=reason)
    return row


def timed_out_row(task: PointTask, timeout_s: float) -> dict[str, Any]:
    """The row of a point that ran out of time (the same row on every scheduler)."""
    return failed_row(task, f"timed out after {timeout_s:g} s (time limit per point: timeout_s / --timeout)")


def test_faults(environ=None) -> dict[int, str]:
    """TEST-ONLY: ``{point index: fault}`` from :data:`TEST_FAULT_ENV` (empty when unset)."""
    import os
    text = (os.environ if environ is None else environ).get(TEST_FAULT_ENV, "").strip()
    out: dict[int, str] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        idx, _, kind = part.partition(":")
        if not idx.strip().isdigit() or kind.strip() not in _FAULTS:
            raise ValueError(f"{TEST_FAULT_ENV}: expected INDEX:{'|'.join(_FAULTS)}, got {part!r}")
        out[int(idx)] = kind.strip()
    return out


def _inject_test_fault(kind: str) -> None:
    """TEST-ONLY: misbehave as :data:`TEST_FAULT_ENV` asks."""
    import time
    if kind == "crash":
        raise RuntimeError(f"test fault injected ({TEST_FAULT_ENV})")
    if kind == "hang-gil":
        import re
        re.match(r"(a+)+$", "a" * 64 + "b")   # catastrophic backtracking in C, the GIL held: ~2^64 steps
    while True:                               # "hang" (and the end of "hang-gil", never reached)
        time.sleep(1.0)


def _f(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else (None if math.isnan(v) else v)


def _model_columns(row: dict, model) -> None:
    b = model.basis
    row["first_mode_hz"] = float(b[0].frequency_hz)
    row["second_mode_hz"] = float(b[1].frequency_hz) if len(b) > 1 else None
    row["first_mode_damping_ratio_structural"] = float(b[0].damping_ratio)
    row["first_mode_pinned_hub_hz"] = _f(b[0].pinned_hub_frequency_hz)
    row["rigid_inertia_kg_m2"] = float(model.rigid.inertia_kg_m2)
    row["static_tip_deflection_m"] = float(model.gravity.tip_deflection_m)


def _design_columns(row: dict, p: dict) -> None:
    sf = p["strain_feedback"]
    cert = p.get("certificates") or {}
    marg = (p.get("margins") or {}).get("joint_loop") or {}
    row.update(strain_gain=_f(sf.get("gain")), damping_ratio=_f(sf.get("damping_ratio")),
               damping_ratio_open=_f(sf.get("damping_ratio_open")),
               worst_damping_ratio=_f(sf.get("worst_damping_ratio")),
               small_gain_bound=_f(sf.get("small_gain_bound")),
               small_gain_certified=bool(sf.get("certified")),
               circle_certified=(cert.get("circle") or {}).get("certified"),
               circle_discrete_certified=(cert.get("circle_discrete") or {}).get("certified"),
               filter_center_hz=_f(p["filter"].get("center_hz")),
               joint_gm_db=_f(marg.get("gm_db")), joint_pm_deg=_f(marg.get("pm_deg")),
               joint_speed_peak_ratio_rigid=_f((p.get("checks") or {}).get("joint_speed_peak_ratio_rigid")))


def _verify_columns(row: dict, result) -> None:
    failed = [c.name for c in result.checks if not c.passed]
    row.update(passed=bool(result.passed), n_checks=len(result.checks), n_failed=len(failed),
               failed_checks=";".join(failed),
               paper_claims_reappeared=sum(1 for e in result.paper_comparison if e["reappeared"]))
    for c in result.checks:
        row[f"check.{c.name}"] = _f(c.value)


def run_point(task: PointTask) -> dict[str, Any]:
    """Run one point up to its stage; never raises for a refused or a crashed point.

    Returns
    -------
    dict
        The row: ``status`` ``ok`` (``passed`` holds verify's verdict), ``refused`` (a stage refused
        the input, the exit-2 class: bad robot value, infeasible design; ``reason`` says which and
        why) or ``failed`` (an unexpected exception; ``reason`` has its type and message).
    """
    from fltune.errors import FltuneError

    row = _row(task)
    stage = "robot"
    try:
        if task.test_fault:
            _inject_test_fault(task.test_fault)
        from fltune.robot import robot_from_dict
        robot = robot_from_dict(task.robot, task.source)
        stage = "identify"
        from fltune.model import build_model
        model = build_model(robot, n_modes=int(task.modes))
        _model_columns(row, model)
        row["stage_reached"] = "identify"
        if task.stage != "identify":
            stage = "design"
            from fltune.stages.design import design_parameters
            params = design_parameters(model, **task.design)
            _design_columns(row, params)
            row["stage_reached"] = "design"
            if task.stage == "verify":
                stage = "verify"
                from fltune.stages.verify import run_verify
                v = task.verify
                result = run_verify(params, scenarios=v.get("scenarios"),
                                    monte_carlo=int(v.get("monte_carlo", 0)), jobs=1,
                                    seed=int(v.get("seed", 0)), time_scale=float(v.get("time_scale", 1.0)),
                                    requirements=v.get("requirements"))
                _verify_columns(row, result)
                row["stage_reached"] = "verify"
        row.update(status="ok", reason="")
    except FltuneError as exc:          # InputError, InfeasibleError: the exit-2 class
        row.update(status="refused", reason=f"{stage}: {' '.join(str(exc).split())}")
    except Exception as exc:            # noqa: BLE001 - a crash is a row, not a dead sweep
        msg = " ".join(str(exc).split())[:300]
        row.update(status="failed", reason=f"{stage}: {type(exc).__name__}: {msg}")
    return row
