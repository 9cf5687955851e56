"""``fltune tune [ROBOT.yaml] [--out-dir DIR]``: identify -> design -> verify -> export in one go.

With no argument it runs the bundled paper recipe (``fltune/recipes/paper-al-beam.yaml``). Every
artefact goes into DIR (default ``./fltune-out``; ``--out`` is the older name): ``model.yaml``,
``params.yaml``, ``verify/`` (report.html, metrics.json, plots), ``verification.json`` (the
verification record of params.yaml), ``export/`` (every format, marked verified by that record),
``design/`` (with ``--plots``) and ``tune-summary.json``. The summary table goes to stdout (the JSON
summary with ``--json``); progress, warnings and the export gate's note go to stderr (``-q`` silences
them). Exit 0 when verify passed, 1 when a check failed, 2 on bad input, 130 interrupted.

The whole set is staged in a hidden sibling of DIR and switched in at the end (an interrupted or
failed run leaves the earlier run untouched, never a mix of two runs); DIR is tune's own: a non-empty
DIR that holds no earlier tune run is refused.

Gains: when the robot file gives ``controller.pid``, tune designs with the recipe's gains and with
fltune's (``--pid auto``), verifies the adopted set fully and the other one with a cheap second pass
(the nominal scenarios only, no robustness samples), and prints both side by side. The adopted set
(the recipe's by default, fltune's with ``--pid auto``) is the one written, verified and exported.
When verify failed, NO export is written (a stale ``export/`` is removed) unless
``--allow-unverified`` is given; the exports are then marked ``passed: false`` /
``FLTUNE_VERIFIED 0``.

Default run time: about a minute on 2 cores (docs/verify.md, "fltune tune"): two designs, the four
scenarios at full length with ``--monte-carlo 16`` samples, the second set's nominal scenarios,
in-process (``--jobs 1``: a spawned worker pays several seconds of imports and CasADi set-up, which only
pays off for large Monte Carlo runs). With ``--jobs 1`` the work that does not wait for the adopted
verify (the other gains' design and verify, the design plots, half of the report, half of the
simulations) runs in forked children on the second core, with the same numbers
(:mod:`fltune.cli.tune_parallel`; ``FLTUNE_TUNE_PARALLEL=0``: the serial route).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from fltune.cli.common import (MONTE_CARLO_DEFAULT, echo_err, handle_errors, verbosity,
                               verbosity_options)

DEFAULT_RECIPE = "paper-al-beam.yaml"


def bundled_recipe() -> Path:
    """Path of the bundled paper recipe."""
    import fltune
    return Path(fltune.__file__).parent / "recipes" / DEFAULT_RECIPE


@click.command("tune")
@click.argument("robot_file", metavar="[ROBOT.yaml]", required=False, type=click.Path(dir_okay=False))
@click.option("--out-dir", "--out", "out_dir", type=click.Path(file_okay=False), default="fltune-out",
              show_default=True, help="Directory for every artefact (--out: the older name).")
@click.option("--monte-carlo", "monte_carlo", type=click.IntRange(min=0), default=MONTE_CARLO_DEFAULT,
              show_default=True,
              help="Monte Carlo samples in verify's robustness scenario (the same default as fltune verify).")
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
@click.option("--json", "as_json", is_flag=True,
              help="Print the summary as JSON (tune-summary.json) on stdout instead of the table.")
@click.option("--plots", is_flag=True,
              help="Also write the design plots (PNG: root locus, damping vs K_s, Bode, ...) into DIR/design.")
@click.option("--certified", is_flag=True, help="Restrict K_s to the small-gain certified range (design).")
@click.option("--keep-strain-gain", is_flag=True,
              help="Use the robot file's controller.strain_gain as given (checked, not optimised).")
@click.option("--pid", "pid_mode", type=click.Choice(["keep", "auto"]), default=None,
              help="Joint gains adopted: keep the robot file's controller.pid, or auto (fltune's, "
                   "which hold V) [default: keep when the file gives gains, else auto].")
@click.option("--require", "require", multiple=True, metavar="KEY=VALUE",
              help="Override a verify requirement (docs/verify.md keys), e.g. --require tip_error_m=0.001; "
                   "VALUE 'null' disables the check.")
@verbosity_options
@handle_errors
def command(robot_file, out_dir, monte_carlo, jobs, seed, modes, strict, allow_unverified, time_scale,
            scheduler="local", runtime="python", sensitivity=True, as_json=False, plots=False,
            certified=False, keep_strain_gain=False, pid_mode=None, require=()):
    """Robot description -> model -> FL-VB-PSMC parameters -> verification -> firmware exports.

    Without ROBOT.yaml the bundled paper recipe (paper-al-beam) is used. With a recipe that gives
    controller.pid, the recipe's gains and fltune's are shown side by side, each with its verify
    verdict; --pid auto adopts fltune's.
    """
    from fltune.cli.progress import StepProgress
    from fltune.cli.verify import parse_requirements
    from fltune.errors import InputError

    if strict and allow_unverified:
        raise InputError("--strict and --allow-unverified contradict each other; give one",
                         field="--allow-unverified")
    if runtime == "c":     # no compiler: exit 2 before anything runs
        from fltune.stages.export.c_build import require_c_compiler
        require_c_compiler()
    overrides = parse_requirements(require)
    path = Path(robot_file) if robot_file else bundled_recipe()
    out = Path(out_dir)
    stage = stage_dir(out, path)
    try:
        progress = StepProgress("tune", enabled=verbosity() >= 0, verbose=verbosity() >= 1)
        passed = _run(path, out, stage, progress, overrides, as_json=as_json, monte_carlo=monte_carlo,
                      jobs=jobs, seed=seed, modes=modes, allow_unverified=allow_unverified,
                      time_scale=time_scale, scheduler=scheduler, plots=plots, runtime=runtime,
                      sensitivity=sensitivity, design_options={"certified": certified, "keep_strain_gain": keep_strain_gain,
                                      "pid": pid_mode})
        switch_in(stage, out)
    finally:
        import shutil
        shutil.rmtree(stage, ignore_errors=True)
    sys.exit(0 if passed else 1)


def _designs(model, options: dict, progress, background=None):
    """(adopted DesignResult, adopted name, the other set's params or None).

    The recipe's gains are adopted unless ``--pid auto`` (or the file gives no controller.pid). With
    ``background`` (a list), the other set is designed in a forked child beside the adopted one
    (fltune.cli.tune_parallel) and the child is appended to the list."""
    from fltune.stages.design import design, design_parameters

    has_pid = model.robot.controller.pid is not None
    mode = options.get("pid") or ("keep" if has_pid else "auto")
    adopted_name = "recipe" if mode == "keep" else "fltune"
    other_mode = "auto" if mode == "keep" else "keep"
    what = f"{'fltune (auto)' if other_mode == 'auto' else 'recipe'} gains, for the side-by-side"
    child = None
    from fltune.cli.tune_parallel import single_threaded
    if has_pid and background is not None and single_threaded():   # Clarabel's pool: not after a fork
        from fltune.cli.tune_parallel import Background
        progress.line(f"design (other gains) ... ({what}; in parallel)")
        child = Background(design_parameters, model, **{**options, "pid": other_mode})
        background.append(child)
    with progress.step("design", f"{'recipe' if mode == 'keep' else 'fltune (auto)'} gains"):
        res = design(model, **{**options, "pid": mode})
    other = None
    if child is not None:
        other = child.result()
        progress.timings["design (other gains)"] = child.seconds
        progress.line(f"design (other gains) done ({child.seconds:.1f} s, in parallel)")
    elif has_pid:
        with progress.step("design (other gains)", what):
            other = design_parameters(model, **{**options, "pid": other_mode})
    return res, adopted_name, other


def _side_work(other, params, verify_kw: dict) -> dict:
    """The forked child's share while the adopted set is verified: the other gains' nominal verify
    (verdict line, passed) and the adopted set's design plots (the report's first figure group)."""
    from fltune.stages.verify import run_verify
    from fltune.stages.verify.report import figure_group
    from fltune.tune_summary import NOMINAL_SCENARIOS
    out: dict = {"verify": None, "verify_s": None}
    if other is not None:
        import time
        t0 = time.perf_counter()
        r = run_verify(other, scenarios=list(NOMINAL_SCENARIOS), monte_carlo=0, **verify_kw)
        out["verify"], out["verify_s"] = (r.verdict, bool(r.passed)), time.perf_counter() - t0
    out["design"] = figure_group("design", None, params)
    return out


def _figure_groups(result, params, groups) -> dict:
    """``{group: figure_group(...)}`` (a forked child draws its half of the report)."""
    from fltune.stages.verify.report import figure_group
    return {g: figure_group(g, result, params) for g in groups}


#: the report's figure groups the parent draws after the verdict; a child draws the others
PARENT_GROUPS = ("free_motion", "collision", "corners")
CHILD_GROUPS = ("human_push", "robustness", "sensitivity")


def _verify_parallel(params, other, verify_kw: dict, report_dir, progress, background: list, *,
                     monte_carlo, adopted, runtime, sensitivity):
    """The adopted verify with the other gains' verify and the design plots beside it, then the report
    drawn on both cores. Returns (result, (other verdict line, other passed) or None)."""
    from fltune.cli.tune_parallel import Background, shared_map
    from fltune.stages.verify import run_verify
    from fltune.stages.verify.report import figure_group, write_report

    if other is not None:
        progress.line(f"verify (other gains) ... ({'fltune' if adopted == 'recipe' else 'recipe'} gains, "
                      "nominal scenarios only; in parallel)")
    side = Background(_side_work, other, params, verify_kw)
    background.append(side)
    with progress.step("verify", f"{adopted} gains; {monte_carlo} Monte Carlo samples"):
        result = run_verify(params, monte_carlo=monte_carlo, progress=progress, runtime=runtime,
                            sensitivity=sensitivity, _map=shared_map, **verify_kw)
    with progress.step("report", "figures on both cores"):
        half = Background(_figure_groups, result, params, CHILD_GROUPS)
        background.append(half)
        rendered = {g: figure_group(g, result, params) for g in PARENT_GROUPS}
        rendered.update(half.result())
        side_out = side.result()
        rendered["design"] = side_out["design"]
        result.report_files = write_report(result, report_dir, rendered=rendered)
    if other is not None:
        progress.timings["verify (other gains)"] = side_out["verify_s"]
        progress.line(f"verify (other gains) done ({side_out['verify_s']:.1f} s, in parallel)")
    return result, side_out["verify"]


def _run(path, out, stage, progress, overrides, *, as_json, monte_carlo, jobs, seed, modes,
         allow_unverified, time_scale, scheduler, plots, design_options, runtime="python",
         sensitivity=True) -> bool:
    """The pipeline into ``stage``; prints the summary; returns whether verify passed.

    On both cores when fork is available (fltune.cli.tune_parallel; ``FLTUNE_TUNE_PARALLEL=0``: the
    serial route), with the same numbers either way."""
    from fltune.cli.tune_parallel import parallel_enabled
    from fltune.model import build_model
    from fltune.robot import load_robot

    with progress.step("identify"):
        robot = load_robot(path)
        model = build_model(robot, n_modes=modes)
    progress.line(f"{robot.name or path.name} ({path})")
    parallel = parallel_enabled(jobs, scheduler)
    background: list = []           # forked children (fltune.cli.tune_parallel), stopped on failure
    try:
        return _pipeline(path, out, stage, progress, overrides, robot, model, background if parallel else None,
                         as_json=as_json, monte_carlo=monte_carlo, jobs=jobs, seed=seed,
                         allow_unverified=allow_unverified, time_scale=time_scale, scheduler=scheduler,
                         plots=plots, design_options=design_options, runtime=runtime, sensitivity=sensitivity)
    finally:
        for child in background:
            child.cancel()


def _pipeline(path, out, stage, progress, overrides, robot, model, background, *, as_json, monte_carlo, jobs,
              seed, allow_unverified, time_scale, scheduler, plots, design_options, runtime, sensitivity) -> bool:
    """design -> verify -> export -> summary (``background``: a list for forked children, or None for
    the serial route)."""
    from fltune.cli.verify import write_record
    from fltune.stages.design.compare import GainComparison
    from fltune.fileio import atomic_write_text, dump_json, dump_yaml
    from fltune.params import validate_params
    from fltune.scale.engine import use_scheduler
    from fltune.tune_summary import (NOMINAL_SCENARIOS, gains_table, nominal_checks_of, summary_text,
                                     tune_summary)
    from fltune.stages.verify import run_verify
    from fltune.stages.verify.checks import verdict_line
    from fltune.stages.verify.record import RECORD_FILE, sha256_hex

    res, adopted, other = _designs(model, design_options, progress, background)
    params = res.params
    validate_params(params, source=f"{out / 'params.yaml'} (designed)")
    atomic_write_text(stage / "model.yaml", dump_yaml(model.to_dict()))
    params_bytes = dump_yaml(params).encode("utf-8")
    atomic_write_text(stage / "params.yaml", params_bytes.decode("utf-8"))
    if plots:
        from fltune.stages.design import write_plots
        with progress.step("design plots"):
            write_plots(res, stage / "design")
    verify_kw = dict(seed=seed, time_scale=time_scale, requirements=overrides, jobs=jobs)
    other_verdict = None            # (verdict line, passed) of the other gains' nominal verify
    if background is not None:
        result, other_verdict = _verify_parallel(params, other, verify_kw, stage / "verify", progress,
                                                 background, monte_carlo=monte_carlo, adopted=adopted,
                                                 runtime=runtime, sensitivity=sensitivity)
    else:
        shared: dict = {}           # simulations of equal content run once over both verifies
        with use_scheduler(scheduler):
            with progress.step("verify", f"{adopted} gains; {monte_carlo} Monte Carlo samples"):
                result = run_verify(params, monte_carlo=monte_carlo, report_dir=stage / "verify",
                                    progress=progress, runtime=runtime, sensitivity=sensitivity,
                                    _sim_cache=shared, **verify_kw)
            if other is not None:
                with progress.step("verify (other gains)", f"{'fltune' if adopted == 'recipe' else 'recipe'} "
                                                           "gains, nominal scenarios only"):
                    r2 = run_verify(other, scenarios=list(NOMINAL_SCENARIOS), monte_carlo=0,
                                    progress=progress, _sim_cache=shared, **verify_kw)
                other_verdict = (r2.verdict, bool(r2.passed))
    with progress.step("export"):
        record, record_bytes = write_record(result, sha256_hex(params_bytes), params_file="params.yaml",
                                            overrides=overrides, record_path=stage / RECORD_FILE,
                                            report_dir=stage / "verify", field="--out-dir")
        exported, gate_note = export_stage(params, params_bytes, record, record_bytes, stage / "export",
                                           allow_unverified=allow_unverified, shown_dir=out / "export")
    comparison = None
    if other is not None:
        nominal = nominal_checks_of(result.checks)
        sides = {adopted: (params, verdict_line(nominal), verdict_line(result.checks, result.passed),
                           all(c.passed for c in nominal)),
                 ("fltune" if adopted == "recipe" else "recipe"):
                     (other, other_verdict[0], None, other_verdict[1])}
        cmp = GainComparison(recipe=sides["recipe"][0], fltune=sides["fltune"][0])
        comparison = cmp.to_dict({k: v[3] for k, v in sides.items()})
        for k, (_, nominal_line, full_line, _) in sides.items():
            comparison[k]["verdict_nominal"] = nominal_line
            comparison[k]["verdict_full"] = full_line
        comparison["adopted"] = adopted
        comparison["second_pass_scenarios"] = list(NOMINAL_SCENARIOS)
    timings = {k: v for k, v in progress.timings.items()}
    summary, rows = tune_summary(robot=robot, path=path, model=model, params=params, result=result,
                                 out=out, exported=[p.relative_to(stage) for p in exported],
                                 timings=timings, comparison=comparison, record=record,
                                 adopted=adopted, gate_note=gate_note)
    atomic_write_text(stage / "tune-summary.json", dump_json(summary))
    for w in result.warnings:
        echo_err(f"warning: {w}")
    if as_json:
        click.echo(dump_json(summary), nl=False)
    else:
        lines = summary_text(rows)
        if comparison is not None:
            lines += [""] + gains_table(comparison, adopted)
        for line in lines:
            click.echo(line)
        if not result.passed:
            click.echo("verify FAILED: do not flash these parameters before the failed checks are "
                       "understood (see the report)")
    if gate_note:
        echo_err(gate_note)
    return bool(result.passed)


def stage_dir(out: Path, robot_path: Path) -> Path:
    """A fresh hidden sibling of ``out`` to stage the run in (InputError when ``out`` cannot be tune's).

    ``out`` must be new, empty, or an earlier tune run (it holds ``tune-summary.json``, ``params.yaml``
    or ``model.yaml``); it must not be (or contain) the working directory or the robot file: the
    switch-in replaces it as a whole.
    """
    import os
    import tempfile

    from fltune.errors import InputError

    if out.exists() and not out.is_dir():
        raise InputError("must be a directory, got a file", field="--out-dir", source=str(out))
    absolute = Path(os.path.abspath(out))
    for inside, what in ((Path.cwd(), "the working directory"),
                         (Path(os.path.abspath(robot_path)), f"the robot file {robot_path}")):
        if inside == absolute or absolute in inside.parents:
            raise InputError(f"contains {what}: tune replaces its output directory as a whole; "
                             "choose another --out-dir", field="--out-dir", source=str(out))
    if out.is_dir() and any(out.iterdir()) and not any(
            (out / name).exists() for name in ("tune-summary.json", "params.yaml", "model.yaml")):
        raise InputError("is not empty and holds no earlier tune run: tune replaces its output "
                         "directory as a whole; choose a new or empty --out-dir",
                         field="--out-dir", source=str(out))
    try:
        absolute.parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f".{absolute.name}.tune-", dir=absolute.parent))
    except OSError as exc:
        raise InputError(f"cannot write into this directory ({exc.strerror or exc})",
                         field="--out-dir", source=str(out)) from None


def switch_in(stage: Path, out: Path) -> None:
    """Replace ``out`` by ``stage`` as a whole (two renames, SIGINT/SIGTERM held off in between)."""
    import os
    import shutil
    import signal
    import tempfile

    absolute = Path(os.path.abspath(out))
    masked = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, masked)
    old = None
    try:
        if absolute.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{absolute.name}.old-", dir=absolute.parent))
            os.rename(absolute, old / absolute.name)
        os.rename(stage, absolute)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def export_stage(params: dict, params_bytes: bytes, record: dict, record_bytes: bytes, export_dir,
                 *, allow_unverified: bool = False, shown_dir=None) -> tuple[list[Path], str]:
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
    shown_dir : path, optional
        The directory named in the note (the final place when ``export_dir`` is staged).

    Returns
    -------
    (files, note)
        The files written (empty when gated) and a one-line note for stderr ("" when verified).
    """
    from fltune.stages.export import remove_export_set, write_export_set
    from fltune.stages.verify.record import failed_check_count, sha256_hex, verification_block

    block = verification_block(sha256_hex(params_bytes), record, sha256_hex(record_bytes))
    n_fail, n_all = failed_check_count(record), len(record.get("checks", []))
    if record["passed"] and record.get("complete", False):
        return write_export_set(params, export_dir, source="params.yaml", verification=block), ""
    why = (f"verify failed ({n_fail} of {n_all} checks)" if not record["passed"] else
           "verify passed but was partial (a scenario subset, --time-scale below 1 or --require "
           "overrides): not a verification for flashing")
    if allow_unverified:
        files = write_export_set(params, export_dir, source="params.yaml", verification=block)
        return files, (f"tune: {why}: exports written UNVERIFIED "
                       f"(--allow-unverified; passed: false, FLTUNE_VERIFIED 0) in {shown_dir or export_dir}")
    stale = remove_export_set(export_dir)
    return [], (f"tune: {why}: NO export written"
                f"{f' (removed {len(stale)} stale export files)' if stale else ''}; "
                f"--allow-unverified writes them marked unverified")
