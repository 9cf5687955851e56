"""``fltune tune``'s summary: one builder for ``tune-summary.json`` and the stdout table, so the JSON and
the text come from one place (the CLI only prints and writes what this returns).

Conventions (docs/contracts.md, "CLI conventions"): booleans print as yes/no, the verdict is verify's
verdict line (independent checks and re-checked design constraints counted apart), paths are joined
with :class:`pathlib.Path` (never ``dir//file``).
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["tune_summary", "summary_text", "gains_table", "nominal_checks_of", "NOMINAL_SCENARIOS"]

#: the scenarios of tune's cheap second verify pass (the set not adopted): no robustness samples
NOMINAL_SCENARIOS = ("free_motion", "collision", "human_push")


def _yes_no(v) -> str:
    return "n/a" if v is None else ("yes" if v else "no")


def nominal_checks_of(checks) -> list:
    """The checks of a full verify that the nominal-scenarios pass also runs (every check but
    ``robustness.*``), so the two gain sets are compared on the same evidence."""
    return [c for c in checks if not c.name.startswith("robustness.")]


def _verdict(checks, passed) -> str:
    from fltune.stages.verify.checks import verdict_line
    checks = list(checks)
    if checks and all(hasattr(c, "kind") for c in checks):
        return verdict_line(checks, passed).removeprefix("verify: ")
    return f"{'PASSED' if passed else 'FAILED'} ({sum(c.passed for c in checks)}/{len(checks)} checks)"


def tune_summary(*, robot, path, model, params, result, out, exported, timings,
                 comparison: dict | None = None, record: dict | None = None,
                 adopted: str | None = None, gate_note: str = "") -> tuple[dict, list[tuple[str, str]]]:
    """(JSON dict, table rows) of a tune run.

    Parameters
    ----------
    robot, path, model, params : the robot, its file, the model and the adopted design (PARAMS dict).
    result : fltune.stages.verify result of ``params`` (``passed``, ``checks``, ``paper_comparison``).
    out : pathlib.Path, the output directory; ``exported``: export paths relative to ``out``.
    timings : dict step -> seconds (keys ending in ``_s`` print without it).
    comparison : optional :meth:`fltune.stages.design.compare.GainComparison.to_dict` with verdicts (recipe
        vs fltune gains).
    record : the verification record tune wrote (its ``passed`` marks the exports verified or not).
    adopted : ``"recipe"`` or ``"fltune"``: whose joint gains ``params`` holds.
    gate_note : the export gate's one line ("" when the exports are verified).
    """
    out = Path(out)
    sf, vb, fl = params["strain_feedback"], params["vbpsmc"], params["filter"]
    ks = (f"{sf['gain']:.6g} (zeta1 {sf['damping_ratio_open']:.4f} -> {sf['damping_ratio']:.4f}, "
          f"small-gain certified: {_yes_no(sf['certified'])}; source: {sf.get('source', 'optimiser')})")
    if sf.get("signal_unit", "strain") != "strain":
        ks += f"; {sf['gain_signal']:.6g} (rad/s)/{sf['signal_unit']}"
    exported = [str(p) for p in exported]
    verified = bool(exported) and bool(record["passed"] if record is not None else result.passed)
    if exported:
        exports = f"{len(exported)} files in {out / 'export'}" + ("" if verified else
                                                                  " (UNVERIFIED: FLTUNE_VERIFIED 0)")
    else:
        exports = "none (verify failed; --allow-unverified writes them marked unverified)"
    verdict = _verdict(result.checks, result.passed)
    nominal_payload = robot.payload.mass_kg if getattr(robot, "payload", None) is not None else None
    mode_label = "first clamped mode" + (f" (nominal payload {nominal_payload:g} kg)"
                                         if nominal_payload is not None else "")
    pid_from = str(vb.get("pid_source", vb.get("pid_mode", "keep")))
    pid_from = "auto" if pid_from.startswith("auto") else pid_from   # the rule in full: the JSON
    rows = [
        ("robot", robot.name or Path(path).name),
        (mode_label, f"{model.basis[0].frequency_hz:.3f} Hz"),
        ("PID kp / ki / kd", f"{vb['kp']:g} / {vb['ki']:g} / {vb['kd']:g} ({pid_from})"),
        ("F / V / H", f"{vb['torque_limit']:g} N m / {vb['velocity_limit']:g} rad/s / {vb['time_constant']:g} s"),
        ("band-pass", f"{fl['low_hz']:.3f}-{fl['high_hz']:.3f} Hz (order {fl['order']})"),
        ("K_s", ks),
        ("verify", verdict),
        ("paper claims reappeared", f"{sum(1 for e in result.paper_comparison if e['reappeared'])}/"
                                    f"{sum(1 for e in result.paper_comparison if e['reappeared'] is not None)}"),
        ("model", str(out / "model.yaml")),
        ("parameters", str(out / "params.yaml")),
        ("report", str(out / "verify" / "report.html")),
        ("verification record", str(out / "verification.json")),
        ("exports", exports),
        ("time", ", ".join(f"{k.removesuffix('_s')} {v:.1f} s" for k, v in timings.items())),
    ]
    summary = {"robot": str(path), "passed": result.passed, "verdict": f"verify: {verdict}",
               "artefacts": {
                   "model": "model.yaml", "params": "params.yaml", "report": "verify/report.html",
                   "metrics": "verify/metrics.json", "verification_record": "verification.json",
                   "exports": exported},
               "exports_verified": verified,
               "failed_checks": [c.name for c in result.checks if not c.passed],
               "paper_comparison": [{"claim": e["claim"], "reappeared": e["reappeared"],
                                     "applicable": e.get("applicable")}
                                    for e in result.paper_comparison],
               "adopted_gains": adopted,
               "gains": {"pid_mode": vb.get("pid_mode"), "pid_source": vb.get("pid_source"),
                         "kp": vb["kp"], "ki": vb["ki"], "kd": vb["kd"],
                         "strain_gain": sf["gain"], "strain_gain_source": sf.get("source"),
                         "strain_gain_signal": sf.get("gain_signal"), "signal_unit": sf.get("signal_unit")},
               "timings_s": {k.removesuffix("_s"): float(v) for k, v in timings.items()}}
    if gate_note:
        summary["export_gate"] = gate_note
    if comparison is not None:
        summary["gain_comparison"] = comparison
    return summary, rows


def gains_table(comparison: dict, adopted: str) -> list[str]:
    """The recipe's joint gains beside fltune's (auto), each with its verify verdict.

    Parameters
    ----------
    comparison : dict
        :meth:`fltune.stages.design.compare.GainComparison.to_dict` where each side carries, beside
        ``verify_passed`` (the nominal-scenarios verdict, the same evidence for both), ``verdict_nominal``
        (its verdict line) and, for the adopted side, ``verdict_full`` (the full verify's line).
    adopted : ``"recipe"`` or ``"fltune"``.
    """
    rec, flt = comparison.get("recipe"), comparison["fltune"]

    def num(side, key, fmt):
        v = None if side is None else side.get(key)
        if v is None:
            return "-"
        if isinstance(v, bool):
            return _yes_no(v)
        return fmt.format(v) if isinstance(v, (int, float)) and math.isfinite(v) else str(v)

    def verdict(side, key):
        v = None if side is None else side.get(key)
        return "-" if not v else v.removeprefix("verify: ").split(" (")[0]
    rows = [("kp (N m/rad)", num(rec, "kp", "{:.4g}"), num(flt, "kp", "{:.4g}")),
            ("ki (N m/(rad s))", num(rec, "ki", "{:.4g}"), num(flt, "ki", "{:.4g}")),
            ("kd (N m s/rad)", num(rec, "kd", "{:.4g}"), num(flt, "kd", "{:.4g}")),
            ("joint speed / V (rigid)", num(rec, "joint_speed_peak_ratio_rigid", "{:.3f}"),
             num(flt, "joint_speed_peak_ratio_rigid", "{:.3f}")),
            ("K_s ((rad/s)/strain)", num(rec, "strain_gain", "{:.5g}"), num(flt, "strain_gain", "{:.5g}")),
            ("joint PM (deg)", num(rec, "joint_pm_deg", "{:.3g}"), num(flt, "joint_pm_deg", "{:.3g}")),
            ("joint GM (dB)", num(rec, "joint_gm_db", "{:.3g}"), num(flt, "joint_gm_db", "{:.3g}")),
            ("verify, nominal scenarios", verdict(rec, "verdict_nominal"), verdict(flt, "verdict_nominal")),
            ("verify, full (adopted set)", verdict(rec, "verdict_full"), verdict(flt, "verdict_full"))]
    heads = ("recipe" + (" *" if adopted == "recipe" else ""),
             "fltune (auto)" + (" *" if adopted == "fltune" else ""))
    w = max(len(r[0]) for r in rows)
    lines = ["joint gains: the recipe's beside fltune's (* adopted; --pid auto adopts fltune's)",
             f"  {'':<{w}}  {heads[0]:>14}  {heads[1]:>15}"]
    lines += [f"  {a:<{w}}  {b:>14}  {c:>15}" for a, b, c in rows]
    for side, name in ((rec, "recipe"), (flt, "fltune")):
        for key in ("verdict_nominal", "verdict_full"):
            if side is not None and side.get(key):
                lines.append(f"  {name}, {'nominal scenarios' if key == 'verdict_nominal' else 'full'}: "
                             f"{side[key]}")
    return lines


def summary_text(rows: list[tuple[str, str]]) -> list[str]:
    """The table lines of :func:`tune_summary`'s rows."""
    w = max(len(k) for k, _ in rows)
    return ["tune summary"] + [f"  {k:<{w}}  {v}" for k, v in rows]
