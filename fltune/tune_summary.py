"""``fltune tune``'s summary: one builder for ``tune-summary.json`` and the stderr table, so the JSON and
the text come from one place (the CLI only prints and writes what this returns)."""

from __future__ import annotations

__all__ = ["tune_summary", "summary_text"]


def tune_summary(*, robot, path, model, params, result, out, exported, timings,
                 comparison: dict | None = None) -> tuple[dict, list[tuple[str, str]]]:
    """(JSON dict, table rows) of a tune run.

    Parameters
    ----------
    robot, path, model, params : the robot, its file, the model and the adopted design (PARAMS dict).
    result : fltune.verify result (``passed``, ``checks``, ``paper_comparison``).
    out : pathlib.Path, the output directory; ``exported``: list of written export paths.
    timings : dict stage_s -> seconds.
    comparison : optional :meth:`fltune.design.compare.GainComparison.to_dict` (recipe vs fltune gains).
    """
    sf, vb, fl = params["strain_feedback"], params["vbpsmc"], params["filter"]
    ks = (f"{sf['gain']:.6g} (zeta1 {sf['damping_ratio_open']:.4f} -> {sf['damping_ratio']:.4f}, "
          f"small-gain certified: {sf['certified']}; source: {sf.get('source', 'optimiser')})")
    if sf.get("signal_unit", "strain") != "strain":
        ks += f"; {sf['gain_signal']:.6g} (rad/s)/{sf['signal_unit']}"
    rows = [
        ("robot", robot.name or path.name),
        ("first clamped mode", f"{model.basis[0].frequency_hz:.3f} Hz"),
        ("PID kp / ki / kd", f"{vb['kp']:g} / {vb['ki']:g} / {vb['kd']:g} ({vb.get('pid_mode', 'keep')})"),
        ("F / V / H", f"{vb['torque_limit']:g} N m / {vb['velocity_limit']:g} rad/s / {vb['time_constant']:g} s"),
        ("band-pass", f"{fl['low_hz']:.3f}-{fl['high_hz']:.3f} Hz (order {fl['order']})"),
        ("K_s", ks),
        ("verify", f"{'PASSED' if result.passed else 'FAILED'} "
                   f"({sum(c.passed for c in result.checks)}/{len(result.checks)} checks)"),
        ("paper claims reappeared", f"{sum(1 for e in result.paper_comparison if e['reappeared'])}/"
                                    f"{sum(1 for e in result.paper_comparison if e['reappeared'] is not None)}"),
        ("model", str(out / "model.yaml")),
        ("parameters", str(out / "params.yaml")),
        ("report", str(out / "verify" / "report.html")),
        ("exports", f"{len(exported)} files in {out / 'export'}" if exported else "skipped (--strict, verify failed)"),
        ("time", " ".join(f"{k[:-2]} {v:.1f}s" for k, v in timings.items())),
    ]
    summary = {"robot": str(path), "passed": result.passed, "artefacts": {
        "model": "model.yaml", "params": "params.yaml", "report": "verify/report.html",
        "metrics": "verify/metrics.json", "exports": [str(p.relative_to(out)) for p in exported]},
        "failed_checks": [c.name for c in result.checks if not c.passed],
        "paper_comparison": [{"claim": e["claim"], "reappeared": e["reappeared"]}
                             for e in result.paper_comparison],
        "gains": {"pid_mode": vb.get("pid_mode"), "kp": vb["kp"], "ki": vb["ki"], "kd": vb["kd"],
                  "strain_gain": sf["gain"], "strain_gain_source": sf.get("source"),
                  "strain_gain_signal": sf.get("gain_signal"), "signal_unit": sf.get("signal_unit")}}
    if comparison is not None:
        summary["gain_comparison"] = comparison
    return summary, rows


def summary_text(rows: list[tuple[str, str]]) -> list[str]:
    """The stderr table lines of :func:`tune_summary`'s rows."""
    w = max(len(k) for k, _ in rows)
    return ["tune summary"] + [f"  {k:<{w}}  {v}" for k, v in rows]
