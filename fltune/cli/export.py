"""``fltune export``: design parameters -> runtime YAML/JSON, ROS 2 parameters, C header + runtime."""

from __future__ import annotations

import click

from fltune.cli.common import echo_err, handle_errors, verbosity_options

_DEFAULT_NAMES = {"yaml": "fltune_params.yaml", "json": "fltune_params.json",
                  "ros2": "fltune_params_ros2.yaml", "c": "fltune_c"}
from fltune.control.factory import CONTROLLER_NAMES as _VARIANTS  # noqa: E402  (light: no numpy)


def _verification(params_file, params_sha256: str, record_file) -> tuple[dict, str]:
    """The export's verification block (checked against RECORD, or marked unverified) and a one-line
    note for stderr."""
    from pathlib import Path

    from fltune.errors import InputError
    from fltune.stages.verify.record import accept_record, verification_block
    if record_file is None:
        return verification_block(params_sha256), (f"export: {params_file} is NOT verified (no "
                                                    f"--verified-by): passed false, FLTUNE_VERIFIED 0")
    from fltune.fileio import read_bytes_bounded
    record_bytes = read_bytes_bounded(record_file, what="verification record")
    params_bytes = read_bytes_bounded(params_file, what="parameter set")
    record, block = accept_record(record_bytes, params_bytes, record_source=str(record_file),
                                  params_source=str(params_file))
    if block["params_sha256"] != params_sha256:   # the file changed since it was parsed
        raise InputError("changed while it was being exported; run again", source=str(params_file))
    scope = "" if record.get("complete", True) else \
        " (a partial verify: not every scenario, or a shortened --time-scale; see the record)"
    return block, (f"export: verified by {record_file}: passed, {block['independent_checks_passed']}/"
                   f"{block['independent_checks_total']} independent checks{scope}")


@click.command("export")
@click.argument("params_file", metavar="PARAMS.yaml", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(["yaml", "json", "ros2", "c"]), default="yaml",
              show_default=True, help="Output format (c: a directory with header, params and runtime).")
@click.option("-o", "--output", "output", type=click.Path(), default=None,
              help="Output file (directory for --format c). Default: stdout for yaml/json/ros2, "
                   "./fltune_c for c.")
@click.option("--precision", type=click.Choice(["float", "double"]), default="float", show_default=True,
              help="Default fltune_real of the C header (override with -DFLTUNE_REAL_DOUBLE/FLOAT).")
@click.option("--controller", type=click.Choice(_VARIANTS), default="fl-vb-psmc", show_default=True,
              help="Controller variant to export (ablation baselines share the gains).")
@click.option("--node", default="fltune_controller", show_default=True, help="ROS 2 node name.")
@click.option("--test-vectors", "vectors", type=click.Path(dir_okay=False), default=None,
              help="Also write a CSV of a closed-loop run: every controller input and output "
                   "from the Python reference.")
@click.option("--duration", type=float, default=60.0, show_default=True,
              help="Duration of the test-vector run, s.")
@click.option("--plant", type=click.Choice(["auto", "sim", "rigid"]), default="auto", show_default=True,
              help="Plant of the test-vector run: fltune.sim on the embedded model, or a rigid joint.")
@click.option("--verified-by", "record_file", type=click.Path(dir_okay=False), default=None,
              metavar="RECORD",
              help="Verification record (fltune verify --record, or a metrics.json) that judged "
                   "PARAMS.yaml: its SHA-256 must match and verify must have passed (else exit 2); "
                   "the export is then marked verified. Without it: passed false, FLTUNE_VERIFIED 0.")
@click.option("--json", "as_json", is_flag=True,
              help="Print what was written as JSON on stdout (files, format, verification block); "
                   "the export itself then needs -o (or --format c).")
@verbosity_options
@handle_errors
def command(params_file, fmt, output, precision, controller, node, vectors, duration, plant,
            record_file, as_json=False):
    """Export PARAMS.yaml for a runtime: flat YAML/JSON (fltune_params: 1), ROS 2 parameters, or C
    (fltune_params.h/.c + the reference runtime fltune_controller.h/.c).

    Same input, same bytes: no timestamps. See docs/firmware-integration.md.
    """
    from pathlib import Path

    from fltune.stages.export import render_exports
    from fltune.fileio import atomic_write_text

    from fltune.cli.verify import load_judged_params
    if as_json and output is None and fmt != "c":
        from fltune.errors import InputError
        raise InputError(f"--json prints the list of files written: give -o FILE for --format {fmt} "
                         "(without --json the export goes to stdout)", field="--json")
    params, params_sha256 = load_judged_params(params_file)
    verification, note = _verification(params_file, params_sha256, record_file)
    texts = render_exports(params, (fmt,), precision, controller=controller, node=node,
                           source=str(params_file), verification=verification)
    vec_text = None
    written: list[str] = []
    if vectors is not None:
        from fltune.stages.export.vectors import make_test_vectors, render_csv
        vs = make_test_vectors(params, controller=controller, duration_s=duration, plant=plant,
                               source=str(params_file))
        vec_text = render_csv(vs)
    if fmt == "c":
        out_dir = Path(output or _DEFAULT_NAMES["c"])
        if out_dir.exists() and not out_dir.is_dir():
            from fltune.errors import InputError
            raise InputError(f"must be a directory for --format c, got a file {str(out_dir)!r}",
                             field="--output")
        for rel, text in texts.items():
            atomic_write_text(out_dir / Path(rel).name, text)
            written.append(str(out_dir / Path(rel).name))
    else:
        (text,) = texts.values()
        if output is None:
            click.echo(text, nl=False)
        else:
            atomic_write_text(output, text)
            written.append(str(output))
    if vec_text is not None:
        atomic_write_text(vectors, vec_text)
        written.append(str(vectors))
    # the human summary (the files written) on stdout: the data went to files; the note on stderr
    if as_json:
        from fltune.fileio import dump_json
        click.echo(dump_json({"format": fmt, "files": written, "verification": verification,
                              "params": str(params_file)}), nl=False)
    else:
        show = click.echo if (output is not None or fmt == "c") else echo_err   # stdout holds the data
        for path in written:
            show(f"wrote {path}" + (f" ({vs.n} samples; plant: {vs.plant})"
                                          if vec_text is not None and path == str(vectors) else ""))
    echo_err(note)
