"""``fltune tune [ROBOT.yaml] [--out DIR]``: identify -> design -> verify -> export in one go.

With no argument it runs the bundled paper recipe (``fltune/recipes/paper-al-beam.yaml``). Every
artefact goes into DIR (default ``./fltune-out``): ``model.yaml``, ``params.yaml``, ``verify/``
(report.html, metrics.json, plots), ``verification.json`` (the verification record of params.yaml),
``export/`` (every format, marked verified by that record) and ``tune-summary.json``; a summary table
goes to stderr. Exit 0 when verify passed, 1 when a check failed, 2 on bad input. When verify failed,
NO export is written (a stale ``export/`` is removed) unless ``--allow-unverified`` is given; the
exports are then marked ``passed: false`` / ``FLTUNE_VERIFIED 0``. The export set is staged and renamed
into place as a whole.

Default run time: a few minutes at most on 2 cores (docs/verify.md, "fltune tune"): design, the four
scenarios at full length and ``--monte-carlo 16`` samples in-process (``--jobs 1``: a spawned worker
pays several seconds of imports and CasADi set-up, which only pays off for large Monte Carlo runs).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from fltune.cli.common import echo_err, ensure_output_dir, handle_errors

DEFAULT_RECIPE = "paper-al-beam.yaml"


def bundled_recipe() -> Path:
    """Path of the bundled paper recipe."""
    import fltune
    return Path(fltune.__file__).parent / "recipes" / DEFAULT_RECIPE


@click.command("tune")
@click.argument("robot_file", metavar="[ROBOT.yaml]", required=False, type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="fltune-out", show_default=True,
              help="Directory for every artefact.")
@click.option("--monte-carlo", "monte_carlo", type=click.IntRange(min=0), default=16, show_default=True,
              help="Monte Carlo samples in verify's robustness scenario.")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Worker processes for the verify simulations (each pays a few seconds of start-up; "
                   "worth it for a large --monte-carlo); a local Dask cluster of that many workers.")
@click.option("--scheduler", default="local", show_default=True, metavar="local|ADDRESS",
              callback=lambda c, p, v: __import__("fltune.scale.engine", fromlist=["_"]).scheduler_option(c, p, v),
              help="Run verify's simulations on a running Dask scheduler, e.g. tcp://host:8786.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed for verify.")
@click.option("--modes", type=click.IntRange(min=1, max=10), default=3, show_default=True,
              help="Flexible modes in the model.")
@click.option("--strict", is_flag=True,
              help="Skip the export when a verify check fails (the default now; kept for scripts).")
@click.option("--allow-unverified", "allow_unverified", is_flag=True,
              help="Write the exports even when verify failed, marked unverified (passed: false, "
                   "FLTUNE_VERIFIED 0: the C header then builds only with -DFLTUNE_ALLOW_UNVERIFIED).")
@click.option("--time-scale", type=click.FloatRange(min=0.05, max=10.0), default=1.0, show_default=True,
              help="Scale verify's hold/contact/recovery durations.")
@click.option("--runtime", type=click.Choice(("python", "c")), default="python", show_default=True,
              help="Controller code in verify: the Python reference, or the exported C runtime compared "
                   "with it (docs/verify.md).")
@click.option("--sensitivity/--no-sensitivity", "sensitivity", default=True, show_default=True,
              help="Verify's one-at-a-time sensitivity study over the robot's uncertainty (docs/verify.md).")
@handle_errors
def command(robot_file, out_dir, monte_carlo, jobs, seed, modes, strict, allow_unverified, time_scale,
            scheduler="local", runtime="python", sensitivity=True):
    """Robot description -> model -> FL-VB-PSMC parameters -> verification -> firmware exports.

    Without ROBOT.yaml the bundled paper recipe (paper-al-beam) is used.
    """
    from fltune.cli.verify import Progress, summary_lines, write_record
    from fltune.design import design_parameters
    from fltune.fileio import atomic_write_text, dump_json, dump_yaml
    from fltune.verify.record import RECORD_FILE, sha256_hex
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.verify import run_verify

    if strict and allow_unverified:
        from fltune.errors import InputError
        raise InputError("--strict and --allow-unverified contradict each other; give one",
                         field="--allow-unverified")
    if runtime == "c":     # no compiler: exit 2 before anything runs
        from fltune.export.c_build import require_c_compiler
        require_c_compiler()
    path = Path(robot_file) if robot_file else bundled_recipe()
    out = Path(out_dir)
    ensure_output_dir(out, "--out")
    t0 = time.perf_counter()
    timings = {}
    robot = load_robot(path)
    echo_err(f"tune: {robot.name or path.name} ({path})")
    model = build_model(robot, n_modes=modes)
    t1 = time.perf_counter()
    timings["identify_s"] = t1 - t0
    params = design_parameters(model)
    t2 = time.perf_counter()
    timings["design_s"] = t2 - t1
    # write model and params only after both succeeded (no half-written run on bad input)
    atomic_write_text(out / "model.yaml", dump_yaml(model.to_dict()))
    params_bytes = dump_yaml(params).encode("utf-8")
    atomic_write_text(out / "params.yaml", params_bytes.decode("utf-8"))
    bar = Progress(enabled=sys.stderr.isatty())
    from fltune.scale.engine import use_scheduler
    with use_scheduler(scheduler):
        result = run_verify(params, monte_carlo=monte_carlo, jobs=jobs, seed=seed, report_dir=out / "verify",
                            progress=bar, time_scale=time_scale, runtime=runtime, sensitivity=sensitivity)
    t3 = time.perf_counter()
    timings["verify_s"] = t3 - t2
    record, record_bytes = write_record(result, sha256_hex(params_bytes), params_file="params.yaml",
                                        record_path=out / RECORD_FILE, report_dir=out / "verify",
                                        field="--out")
    exported, gate_note = export_stage(params, params_bytes, record, record_bytes, out / "export",
                                       allow_unverified=allow_unverified)
    t4 = time.perf_counter()
    timings["export_s"] = t4 - t3
    for w in result.warnings:
        echo_err(f"warning: {w}")
    for line in summary_lines(result):
        echo_err(line)
    sf, vb, fl = params["strain_feedback"], params["vbpsmc"], params["filter"]
    rows = [
        ("robot", robot.name or path.name),
        ("first clamped mode", f"{model.basis[0].frequency_hz:.3f} Hz"),
        ("PID kp / ki / kd", f"{vb['kp']:g} / {vb['ki']:g} / {vb['kd']:g}"),
        ("F / V / H", f"{vb['torque_limit']:g} N m / {vb['velocity_limit']:g} rad/s / {vb['time_constant']:g} s"),
        ("band-pass", f"{fl['low_hz']:.3f}-{fl['high_hz']:.3f} Hz (order {fl['order']})"),
        ("K_s", f"{sf['gain']:.6g} (zeta1 {sf['damping_ratio_open']:.4f} -> {sf['damping_ratio']:.4f}, "
                f"small-gain certified: {sf['certified']})"),
        ("verify", f"{'PASSED' if result.passed else 'FAILED'} "
                   f"({sum(c.passed for c in result.checks)}/{len(result.checks)} checks)"),
        ("paper claims reappeared", f"{sum(1 for e in result.paper_comparison if e['reappeared'])}/"
                                    f"{sum(1 for e in result.paper_comparison if e['reappeared'] is not None)}"),
        ("model", str(out / "model.yaml")),
        ("parameters", str(out / "params.yaml")),
        ("report", str(out / "verify" / "report.html")),
        ("verification record", str(out / RECORD_FILE)),
        ("exports", (f"{len(exported)} files in {out / 'export'}"
                     f"{'' if record['passed'] else ' (UNVERIFIED: FLTUNE_VERIFIED 0)'}")
         if exported else "none (verify failed; --allow-unverified writes them marked unverified)"),
        ("time", " ".join(f"{k[:-2]} {v:.1f}s" for k, v in timings.items())),
    ]
    summary = {"robot": str(path), "passed": result.passed, "artefacts": {
        "model": "model.yaml", "params": "params.yaml", "report": "verify/report.html",
        "metrics": "verify/metrics.json", "verification_record": RECORD_FILE,
        "exports": [str(p.relative_to(out)) for p in exported]},
        "exports_verified": bool(exported) and bool(record["passed"]),
        "failed_checks": [c.name for c in result.checks if not c.passed],
        "paper_comparison": [{"claim": e["claim"], "reappeared": e["reappeared"]} for e in result.paper_comparison]}
    atomic_write_text(out / "tune-summary.json", dump_json(summary))
    echo_err("")
    echo_err("tune summary")
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        echo_err(f"  {k:<{w}}  {v}")
    if not result.passed:
        echo_err("verify FAILED: do not flash these parameters before the failed checks are understood "
                 "(see the report)")
    if gate_note:
        echo_err(gate_note)
    sys.exit(0 if result.passed else 1)


def export_stage(params: dict, params_bytes: bytes, record: dict, record_bytes: bytes, export_dir,
                 *, allow_unverified: bool = False) -> tuple[list[Path], str]:
    """Tune's export gate: the export set of ``params`` verified by ``record``, or none.

    Parameters
    ----------
    params : dict
        The parameter set, whose file bytes are ``params_bytes`` (what verify judged).
    params_bytes, record_bytes : bytes
        Bytes of ``params.yaml`` and of the record file tune wrote (their SHA-256 go into the exports).
    record : dict
        The verification record of ``params_bytes``.
    export_dir : path
        ``DIR/export``: replaced as a whole (staged, then renamed).
    allow_unverified : bool
        Write the set even when the record did not pass (marked ``passed: false``).

    Returns
    -------
    (files, note)
        The files written (empty when gated) and a one-line note for stderr ("" when verified).
    """
    from fltune.export import remove_export_set, write_export_set
    from fltune.verify.record import failed_check_count, sha256_hex, verification_block

    block = verification_block(sha256_hex(params_bytes), record, sha256_hex(record_bytes))
    n_fail, n_all = failed_check_count(record), len(record.get("checks", []))
    if record["passed"]:
        return write_export_set(params, export_dir, source="params.yaml", verification=block), ""
    if allow_unverified:
        files = write_export_set(params, export_dir, source="params.yaml", verification=block)
        return files, (f"tune: verify failed ({n_fail} of {n_all} checks): exports written UNVERIFIED "
                       f"(--allow-unverified; passed: false, FLTUNE_VERIFIED 0) in {export_dir}")
    stale = remove_export_set(export_dir)
    return [], (f"tune: verify failed ({n_fail} of {n_all} checks): NO export written"
                f"{f' (removed {len(stale)} stale export files)' if stale else ''}; "
                f"--allow-unverified writes them marked unverified")
