"""The recipe's joint gains beside fltune's: two designs of one model (``--pid keep`` and ``--pid
auto``) for ``fltune tune``'s side-by-side report (each then gets its own verify verdict)."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["GainComparison", "compare_gains", "side_by_side_lines"]


@dataclass
class GainComparison:
    """Both designs; ``recipe`` is None when the robot file gives no controller.pid."""
    recipe: dict | None
    fltune: dict

    def to_dict(self, verdicts: dict | None = None) -> dict:
        """JSON-ready: the gains, the auto-PID figures and (optionally) each set's verify verdict
        (``verdicts = {"recipe": bool, "fltune": bool}``)."""
        def one(p, key):
            if p is None:
                return None
            vb, sf = p["vbpsmc"], p["strain_feedback"]
            return {"kp": vb["kp"], "ki": vb["ki"], "kd": vb["kd"], "pid_source": vb["pid_source"],
                    "pid_violations": vb.get("pid_violations", []),
                    "joint_speed_peak_ratio_rigid": p["checks"]["joint_speed_peak_ratio_rigid"],
                    "strain_gain": sf["gain"], "strain_gain_signal": sf.get("gain_signal"),
                    "signal_unit": sf.get("signal_unit", "strain"),
                    "joint_pm_deg": p["margins"]["joint_loop"]["pm_deg"],
                    "joint_gm_db": p["margins"]["joint_loop"]["gm_db"],
                    "verify_passed": None if verdicts is None else verdicts.get(key)}
        return {"recipe": one(self.recipe, "recipe"), "fltune": one(self.fltune, "fltune")}


def compare_gains(model, **options) -> GainComparison:
    """Design ``model`` with the recipe's PID (when it has one) and with auto PID; other options as
    :func:`fltune.stages.design.design_parameters` (``pid`` is set here)."""
    from fltune.stages.design import design_parameters

    options = {k: v for k, v in options.items() if k != "pid"}
    recipe = (design_parameters(model, pid="keep", **options)
              if model.robot.controller.pid is not None else None)
    return GainComparison(recipe=recipe, fltune=design_parameters(model, pid="auto", **options))


def side_by_side_lines(cmp: GainComparison, verdicts: dict | None = None) -> list[str]:
    """Text table: recipe's gains | fltune's gains, the rigid overshoot over V, K_s, margins, verdicts."""
    d = cmp.to_dict(verdicts)

    def cell(x, key, fmt):
        if x is None:
            return "-"
        v = x[key]
        if v is None:
            return "-"
        if isinstance(v, bool):
            return "PASSED" if v else "FAILED"
        return fmt.format(v) if isinstance(v, (int, float)) and math.isfinite(v) else str(v)

    rows = [("kp (N m/rad)", "kp", "{:.4g}"), ("ki (N m/(rad s))", "ki", "{:.4g}"),
            ("kd (N m s/rad)", "kd", "{:.4g}"),
            ("joint speed / V (rigid)", "joint_speed_peak_ratio_rigid", "{:.3f}"),
            ("K_s ((rad/s)/strain)", "strain_gain", "{:.5g}"),
            ("joint PM (deg)", "joint_pm_deg", "{:.3g}"), ("joint GM (dB)", "joint_gm_db", "{:.3g}"),
            ("verify", "verify_passed", "{}")]
    w = max(len(r[0]) for r in rows)
    out = [f"  {'':<{w}}  {'recipe':>12}  {'fltune (auto)':>14}"]
    for label, key, fmt in rows:
        out.append(f"  {label:<{w}}  {cell(d['recipe'], key, fmt):>12}  {cell(d['fltune'], key, fmt):>14}")
    return out
