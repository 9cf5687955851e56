"""``fltune verify PARAMS.yaml``: linear checks + the paper's scenarios in simulation, pass/fail.

Exit codes: 0 every check passed, 1 a check failed, 2 bad input. Thin: parses, calls
:func:`fltune.stages.verify.run_verify`, prints. Heavy imports happen inside the callback.
"""

from __future__ import annotations

import sys

import click

from fltune.cli.common import (MONTE_CARLO_DEFAULT, echo_err, handle_errors, ensure_output_dir,
                               verbosity, verbosity_options, yes_no)

SCENARIOS = ("free_motion", "collision", "human_push", "robustness")


class Progress:
    """A minimal progress bar on stderr (``progress(total=N)``, then ``progress(1, label)``)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.total = 0
        self.done = 0

    def __call__(self, n: int = 0, label: str = "", total: int | None = None) -> None:
        if total is not None:
            self.total = int(total)
            return
        self.done += int(n)
        if not self.enabled or not self.total:
            return
        width = 30
        filled = int(width * self.done / self.total)
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} {label:<40.40}")
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def parse_requirements(items) -> dict:
    """``KEY=VALUE`` strings -> dict (VALUE a float, or ``null``/``none`` for None)."""
    from fltune.errors import InputError
    out = {}
    for it in items:
        key, sep, val = it.partition("=")
        if not sep or not key.strip():
            raise InputError(f"must be KEY=VALUE, got {it!r}", field="--require")
        val = val.strip()
        if val.lower() in ("null", "none"):
            out[key.strip()] = None
            continue
        try:
            out[key.strip()] = float(val)
        except ValueError:
            raise InputError(f"must be a number or null, got {val!r}", field=f"--require {key.strip()}") from None
    return out


def summary_lines(result) -> list[str]:
    """Readable summary: checks and the paper comparison (for stderr)."""
    lines = [f"{'check':<52} {'value':>12} {'':>2} {'limit':>12}  result"]
    for c in result.checks:
        if c.comparison == "is":   # a boolean check: yes/no, never 1/0 or True/False
            value, limit = yes_no(c.value == 1.0), yes_no(c.limit == 1.0)
        else:
            value, limit = f"{c.value:.5g}", f"{c.limit:.5g}"
        lines.append(f"{c.name:<52} {value:>12} {c.comparison:>2} {limit:>12}  "
                     f"{'pass' if c.passed else 'FAIL'}")
    lines.append("")
    lines.append("paper comparison:")
    for e in result.paper_comparison:
        tag = claim_tag(e)
        lines.append(f"  [{tag:>7}] {e['claim']}")
        if e["observed"] and e["reappeared"] is not None:
            lines.append(f"            {e['observed']}")
    lines.append("")
    lines.append(result.verdict)   # independent checks and re-checked design constraints counted apart
    return lines


def claim_tag(entry: dict) -> str:
    """A paper claim's tag: ``yes``/``NO`` when judged, ``n/a`` when it does not apply to this set
    (``applicable: false``), ``not run`` when its scenario did not run."""
    if entry.get("reappeared") is not None:
        return "yes" if entry["reappeared"] else "NO"
    return "n/a" if entry.get("applicable") is False else "not run"


def load_judged_params(path) -> tuple[dict, str]:
    """(params, SHA-256 of the file's bytes): the bytes judged are the bytes hashed.

    The file is hashed before and after parsing; a file that changed in between is bad input (exit 2)
    rather than a record naming bytes that were never judged.
    """
    import hashlib
    from pathlib import Path

    from fltune.errors import InputError
    from fltune.params import load_params

    from fltune.fileio import MAX_YAML_BYTES, check_input_file

    def digest():
        from fltune.fileio import read_bytes_bounded
        return hashlib.sha256(read_bytes_bounded(path, what="parameter set")).hexdigest()
    before = digest()
    params = load_params(path)
    if digest() != before:
        raise InputError("changed while it was being read; run again on a file that is not being "
                         "written", source=str(path))
    return params, before


def write_record(result, params_sha256: str, *, params_file: str, overrides: dict | None = None,
                 record_path=None, report_dir=None, field: str = "--record") -> tuple[dict, bytes]:
    """Build the verification record of ``result`` and write it: to ``record_path`` (when given) and
    merged into ``report_dir/metrics.json`` (when given). Returns (record, record file bytes)."""
    from pathlib import Path

    from fltune.cli.common import write_output
    from fltune.fileio import dump_json
    from fltune.stages.verify.record import build_record, metrics_with_record

    verify = result.to_dict()
    record = build_record(verify, params_sha256, params_file=str(params_file),
                          requirement_overrides=overrides)
    text = dump_json(record)
    if report_dir is not None:
        write_output(Path(report_dir) / "metrics.json", dump_json(metrics_with_record(verify, record)),
                     field="--report")
    if record_path is not None:
        write_output(record_path, text, field=field)
    return record, text.encode("utf-8")


@click.command("verify")
@click.argument("params_file", metavar="PARAMS.yaml", type=click.Path(dir_okay=False))
@click.option("--scenario", "scenarios", multiple=True, type=click.Choice(SCENARIOS),
              help="Run only these scenarios (repeatable; default: all).")
@click.option("--out-dir", "--report", "report_dir", type=click.Path(file_okay=False),
              help="Write report.html, metrics.json and PNG plots into this directory (--report: "
                   "the older name).")
@click.option("--record", "record_file", type=click.Path(dir_okay=False), default=None,
              help="Write the verification record (JSON, fltune-verification/1: SHA-256 of PARAMS, "
                   "verdict, checks) to this file, for fltune export --verified-by.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON on stdout.")
@click.option("--monte-carlo", "monte_carlo", type=click.IntRange(min=0), default=MONTE_CARLO_DEFAULT,
              show_default=True,
              help="Monte Carlo samples in the robustness scenario, beside the payload corners (0: the "
                   "corners only; the same default as fltune tune).")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Worker processes for the simulations (a local Dask cluster of that many workers).")
@click.option("--scheduler", default="local", show_default=True, metavar="local|ADDRESS",
              callback=lambda c, p, v: __import__("fltune.scale.engine", fromlist=["_"]).scheduler_option(c, p, v),
              help="Run the simulations on a running Dask scheduler, e.g. tcp://host:8786 (docs/sweep.md).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the Monte Carlo samples and the push positions.")
@click.option("--time-scale", type=click.FloatRange(min=0.05, max=10.0), default=1.0, show_default=True,
              help="Scale hold/contact/recovery durations (short runs for quick checks).")
@click.option("--require", "require", multiple=True, metavar="KEY=VALUE",
              help="Override a requirement (docs/verify.md keys), e.g. --require tip_error_m=0.001; "
                   "VALUE 'null' disables the check.")
@click.option("--runtime", type=click.Choice(("python", "c")), default="python", show_default=True,
              help="Controller code in the scenarios: the Python reference, or the exported C runtime "
                   "compiled with the system C compiler and compared with Python (docs/verify.md).")
@click.option("--precision", type=click.Choice(("double", "float")), default="double", show_default=True,
              help="fltune_real of the C runtime (--runtime c).")
@click.option("--sensitivity/--no-sensitivity", "sensitivity", default=False, show_default=True,
              help="One-at-a-time sensitivity study over the robot's uncertainty (docs/verify.md).")
@click.option("-o", "--output", "output", type=click.Path(dir_okay=False), default=None,
              help="Write the result as JSON (the --json document) to this file; the summary then goes "
                   "to stdout.")
@verbosity_options
@handle_errors
def command(params_file, scenarios, report_dir, record_file, as_json, monte_carlo, jobs, seed, time_scale,
            require, scheduler="local", runtime="python", precision="double", sensitivity=False,
            output=None):
    """Verify a parameter set: discrete closed-loop poles and margins, the paper's free-motion,
    collision and human-push experiments and robustness in nonlinear simulation; pass/fail checks.

    The summary (checks, paper comparison, verdict) goes to stdout, or the JSON result with --json;
    warnings and progress go to stderr (-q silences them).
    Exit code 0 when every check passes, 1 when any fails, 2 on bad input, 130 interrupted.
    """
    from pathlib import Path

    from fltune.cli.common import write_output
    from fltune.cli.progress import StepProgress
    from fltune.fileio import dump_json
    from fltune.stages.verify import run_verify

    overrides = parse_requirements(require)
    if runtime == "c":     # no compiler: one exit-2 line before anything runs
        from fltune.stages.export.c_build import require_c_compiler
        require_c_compiler()
    params, params_sha256 = load_judged_params(params_file)
    if report_dir:
        ensure_output_dir(report_dir, "--report")
    if record_file:
        if Path(record_file).is_dir():
            from fltune.errors import InputError
            raise InputError("must be a file, got a directory", field="--record", source=str(record_file))
        ensure_output_dir(Path(record_file).parent, "--record")
    if output:
        ensure_output_dir(Path(output).parent, "--output")
    bar = StepProgress("verify", enabled=verbosity() >= 0, verbose=verbosity() >= 1)
    from fltune.scale.engine import use_scheduler
    with use_scheduler(scheduler), bar.step("checks and scenarios",
                                            f"{monte_carlo} Monte Carlo samples{'; report' if report_dir else ''}"):
        result = run_verify(params, scenarios=list(scenarios) or None, monte_carlo=monte_carlo, jobs=jobs,
                            seed=seed, report_dir=report_dir, progress=bar, time_scale=time_scale,
                            requirements=overrides, runtime=runtime, precision=precision, sensitivity=sensitivity)
    if record_file or report_dir:
        write_record(result, params_sha256, params_file=params_file, overrides=overrides,
                     record_path=record_file, report_dir=report_dir)
    if output:
        write_output(output, dump_json(result.to_dict()), field="--output")
    for w in result.warnings:
        echo_err(f"warning: {w}")
    if as_json:
        click.echo(dump_json(result.to_dict()), nl=False)
    else:
        for line in summary_lines(result):
            click.echo(line)
        if report_dir:
            click.echo(f"report: {Path(report_dir) / 'report.html'}")
        if record_file:
            click.echo(f"record: {record_file} (params sha256 {params_sha256})")
        if output:
            click.echo(f"result: {output}")
    sys.exit(0 if result.passed else 1)
