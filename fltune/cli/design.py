"""``fltune design``: model (or robot file) -> PARAMS.yaml. Thin: parse, call fltune.stages.design, print."""

from __future__ import annotations

import click

from fltune.cli.common import echo_err, handle_errors, verbosity, verbosity_options, write_output

__all__ = ["command"]


@click.command("design")
@click.argument("model_file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the parameter set (YAML, or JSON with --json) to this file.")
@click.option("--json", "as_json", is_flag=True,
              help="JSON instead of YAML, on stdout (and in the -o file when given).")
@click.option("--plots", type=click.Path(file_okay=False), default=None,
              help="Write PNG plots (root locus, damping vs K_s, Bode, offset map) to this directory.")
@click.option("--certified", is_flag=True, help="Restrict K_s to the small-gain certified range.")
@click.option("--filter-order", type=int, default=2, show_default=True,
              help="Band-pass order (even, 2..8; 2 = one biquad).")
@click.option("--human-band-hz", type=float, default=None,
              help="Upper edge of the human-interaction band, Hz [default: requirements.human_band_hz "
                   "or 2.3].")
@click.option("--band-ratio", type=float, default=2.0, show_default=True,
              help="Preferred half-band ratio r > 1 of the band-pass (edges f_c/r, f_c*r).")
@click.option("--payload-points", type=int, default=5, show_default=True,
              help="Payloads sampled over payload.mass_range (nominal always included).")
@click.option("--modes", "n_modes", type=int, default=None,
              help="Use only the first N modes of the model (1..modes in the model) [default: all].")
@click.option("--delay/--no-delay", default=None,
              help="One-sample torque delay in the discrete design model [default: the recipe's "
                   "controller.delay_samples, 1 if absent].")
@click.option("--damping-floor", type=float, default=None,
              help="Minimum damping ratio of every closed-loop pole, in [0, 1) [default: half the smallest "
                   "open-loop one, at most 0.005].")
@click.option("--vc-fraction", type=float, default=0.5, show_default=True,
              help="Peak |v_c| allowed during the reference manoeuvre, as a fraction of V, in (0, 1].")
@click.option("--keep-strain-gain", is_flag=True,
              help="Use the robot file's controller.strain_gain as given (checked, not optimised).")
@click.option("--pid", "pid_mode", type=click.Choice(["keep", "auto"]), default=None,
              help="keep: the robot file's controller.pid; auto: gains whose rigid coupling holds V "
                   "(overshoot <= requirements.velocity_tolerance), PM >= 45 deg, GM >= 6 dB with "
                   "the delay [default: keep when the file gives gains, else auto].")
@click.option("--no-circle", is_flag=True, help="Skip the circle-criterion LMI.")
@verbosity_options
@handle_errors
def command(model_file, output, as_json, plots, certified, filter_order, human_band_hz, band_ratio,
            payload_points, n_modes, delay, damping_floor, vc_fraction, keep_strain_gain, pid_mode,
            no_circle):
    """Model -> band-pass, strain gain K_s, deflection map, VB-PSMC parameters.

    MODEL_FILE is a model file from `fltune identify` or a robot file (identified on the fly).
    Without -o the YAML (JSON with --json) goes to stdout and the summary table to stderr; with -o the
    set goes to the file and the summary to stdout (--json still prints the JSON on stdout). The set
    is validated (fltune.params.validate_params) before anything is written: a set design cannot
    validate is exit 2 with the reason. Each design step prints a line on stderr as it starts and as
    it ends, with its time (-q silences them, -v describes each step's result); bad input is refused
    before the first of them, with one error line.
    """
    from fltune.cli.progress import StepProgress
    from fltune.stages.design import design
    from fltune.fileio import dump_json, dump_yaml
    from fltune.model import load_model

    model = load_model(model_file)
    # outputs proved writable before any work, so a bad path is one error line and nothing else
    if output:
        _probe_file(output, "--output")
    if plots:
        _probe_dir(plots, "--plots")
    progress = StepProgress("design", enabled=verbosity() >= 0, verbose=verbosity() >= 1)
    t0 = progress.clock()
    res = design(model, progress=progress, order=filter_order, human_band_hz=human_band_hz,
                 band_ratio=band_ratio, certified=certified, payload_points=payload_points,
                 n_modes=n_modes, delay=delay, damping_floor=damping_floor, vc_fraction=vc_fraction,
                 keep_strain_gain=keep_strain_gain, pid=pid_mode, circle=not no_circle)
    params = res.params
    from fltune.params import validate_params
    validate_params(params, source=f"{output or '<stdout>'} (designed from {model_file})")
    text = dump_json(params) if as_json else dump_yaml(params)
    if plots:
        from fltune.stages.design import write_plots
        with progress.step("plots"):
            _guard(lambda: write_plots(res, plots), plots, "--plots")
    if output:
        _guard(lambda: write_output(output, text), output, "--output")
    progress.line(f"finished: {len(progress.timings)} steps in {progress.clock() - t0:.1f} s")
    if as_json or not output:
        click.echo(text, nl=False)
    # the summary on stdout when the set went to a file, else on stderr; warnings always on stderr
    show = click.echo if (output and not as_json) else echo_err
    show(summary({**params, "warnings": []}))
    for w in params.get("warnings", []):
        echo_err(f"  warning: {w}")


def _probe_file(path, option: str) -> None:
    """InputError (exit 2) unless a file can be created beside ``path`` (nothing is left behind)."""
    import tempfile
    from pathlib import Path

    from fltune.errors import InputError
    p = Path(path)
    if p.is_dir():
        raise InputError("is a directory; give a file name", field=option, source=str(path))
    try:
        with tempfile.TemporaryFile(dir=p.parent if str(p.parent) else "."):
            pass
    except OSError as exc:
        raise InputError(f"cannot write ({exc.strerror or exc})", field=option,
                         source=str(path)) from None


def _probe_dir(path, option: str) -> None:
    """InputError (exit 2) unless ``path`` is, or can be created as, a writable directory (not created
    here: a design that fails leaves no empty directory)."""
    import tempfile
    from pathlib import Path

    from fltune.errors import InputError
    p = Path(path).absolute()
    while not p.exists() and p.parent != p:
        p = p.parent
    try:
        if not p.is_dir():
            raise NotADirectoryError(20, "Not a directory")
        with tempfile.TemporaryFile(dir=p):
            pass
    except OSError as exc:
        raise InputError(f"cannot write ({exc.strerror or exc})", field=option,
                         source=str(path)) from None


def _guard(write, path, option: str) -> None:
    """Run ``write()``; an unwritable path is bad input (exit 2), never a traceback."""
    try:
        write()
    except OSError as exc:
        from fltune.errors import InputError
        raise InputError(f"cannot write ({exc.strerror or exc})", field=option,
                         source=str(path)) from None


def summary(p: dict) -> str:
    """Human summary table (stderr); built by :func:`fltune.stages.design.summary.design_summary`."""
    from fltune.stages.design.summary import design_summary
    return design_summary(p)
