"""``fltune identify``: robot description (+ measured logs) -> modal model file.

Thin: parse options, call :func:`fltune.model.build_model` (and
:func:`fltune.ident.identify_from_logs` when logs are given), write the model, print a summary on
stderr. Importing this module loads click only.
"""

from __future__ import annotations

import click

from fltune.cli.common import echo_err, handle_errors, verbosity_options, write_output

__all__ = ["command", "summary_lines"]


def summary_lines(model) -> list[str]:
    """Readable summary of a model (for stderr)."""
    r = model.robot
    g = model.gravity
    rb = model.rigid
    hub = {m.index: m for m in model.hub_modes}
    lines = [
        f"fltune identify: {r.name or r.source or 'robot'}  (boundary {model.boundary}, "
        f"{model.n_modes} modes, input hash {model.input_hash})",
        "",
        " mode  f clamped Hz  f pinned-hub Hz   zeta    strain/eta 1/(sqrt(kg) m)  k_dyn strain/rad"
        "  FE diff   source",
    ]
    for m in model.basis:
        h = hub.get(m.index)
        fh = f"{h.frequency_hz:15.4f}" if h is not None else f"{'-':>15}"
        lines.append(f" {m.index + 1:4d}  {m.frequency_hz:12.4f}  {fh}  {m.damping_ratio:7.4f}"
                     f"  {m.strain_per_modal_coordinate:+26.5e}  {m.k_dyn:+16.4e}"
                     f"  {m.fe_relative_difference:8.1e}   {m.source}")
    lines += [
        "",
        f" rigid inertia about the joint   {rb.inertia_kg_m2:.6g} kg m^2 "
        f"(hub {rb.hub_inertia_kg_m2:.4g} + rotor J_m N^2 {rb.reflected_rotor_inertia_kg_m2:.4g} + "
        f"link {rb.link_inertia_kg_m2:.4g} + payload {rb.payload_inertia_kg_m2:.4g})",
        f" gravity torque tau_gc(0)       {rb.gravity_torque_nm:.6g} N m  (tau_gc = c cos theta)",
        f" static tip deflection w_L(0)   {g.tip_deflection_m * 1e3:+.4f} mm  "
        f"(through {model.n_modes} modes: {g.modal_tip_deflection_m * 1e3:+.4f} mm)",
        f" static tip slope w'_L(0)       {g.tip_slope_rad:+.6g} rad",
        f" static strain at gauge eps(0)  {g.static_strain_at_gauge * 1e6:+.3f} microstrain",
        f" joint offset theta_e(0)        {g.joint_offset_rad:+.6g} rad  "
        f"(first order c = {g.coefficient_rad:+.6g} rad, max error "
        f"{g.first_order_max_error_rad:.2e} rad over {len(g.table_theta_rad)} table points)",
    ]
    warnings = list(model.extra.get("warnings", []))
    if warnings:
        lines.append("")
        lines += [f" warning: {w}" for w in warnings]
    return lines


@click.command(name="identify")
@click.argument("robot_file", metavar="ROBOT.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "output", type=click.Path(dir_okay=False), default=None,
              help="Write the model here (atomic; JSON if the name ends in .json, else YAML). "
                   "Without -o (and without --json) the YAML goes to stdout.")
@click.option("--json", "as_json", is_flag=True, help="Print the model as JSON on stdout (no "
              "summary).")
@click.option("--modes", "n_modes", type=click.IntRange(1, 10), default=3, show_default=True,
              help="Number of modes (1-10).")
@click.option("--strain-log", type=click.Path(dir_okay=False), default=None,
              help="Measured strain ring-down: CSV (',' ';' or tab, decimal commas and a "
                   "metadata block allowed) or MATLAB .mat, with columns time (s), strain (m/m; "
                   "microstrain with --microstrain), uniformly sampled, >= 100 rows: calibrate "
                   "frequencies and damping.")
@click.option("--motor-log", type=click.Path(dir_okay=False), default=None,
              help="Measured motor log (CSV or .mat, as --strain-log) with columns time (s), "
                   "angle (rad, joint side) and torque (N m, joint side) or current (A, times "
                   "joint.torque_constant x gear_ratio), >= 200 rows: identify joint inertia and "
                   "friction.")
@click.option("--time-column", default=None, metavar="NAME[unit]",
              help="Column (or .mat variable) holding the time in the logs, e.g. 'Zeit[ms]' or "
                   "'#1[ms]' (column number). Units: s, ms, us, ns. Default: time.")
@click.option("--strain-column", default=None, metavar="NAME[unit]",
              help="Strain column, e.g. 'MAIN.fStrain[ue]'. Units: m/m, mm/m, ue. Default: strain.")
@click.option("--angle-column", default=None, metavar="NAME[unit]",
              help="Joint angle column of the motor log, e.g. 'pos[deg]'. Units: rad, mrad, deg, "
                   "rev. Default: angle.")
@click.option("--torque-column", default=None, metavar="NAME[unit]",
              help="Joint torque column of the motor log, e.g. 'tau[mNm]'. Units: Nm, mNm. "
                   "Default: torque.")
@click.option("--current-column", default=None, metavar="NAME[unit]",
              help="Motor current column of the motor log (used when there is no torque column, "
                   "or when named), e.g. 'iq[mA]'. Units: A, mA. Default: current.")
@click.option("--microstrain", is_flag=True, help="The strain log's strain column is in "
              "microstrain (1e-6 m/m); the same as --strain-column 'strain[ue]'.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), default=None,
              help="Write fit plots (PNG) into this directory (created; only with logs).")
@click.option("--accept-poor-fit", is_flag=True, help="Use a log fit that fails a quality gate "
              "(R^2, confidence interval, physical range; see docs/identification.md) anyway, "
              "with a warning. Without it such a fit is exit 2 and no model is written.")
@verbosity_options
@handle_errors
def command(robot_file, output, as_json, n_modes, strain_log, motor_log, microstrain, plots_dir,
            accept_poor_fit=False, time_column=None, strain_column=None, angle_column=None,
            torque_column=None, current_column=None):
    """Robot description (+ measured logs) -> modal model.

    Computes the exact Euler-Bernoulli modes of the link clamped at the hub with the payload at
    the tip (and the pinned-hub modes), cross-checks them with finite elements, and adds the rigid
    body data and the gravity deflection / joint offset map (eqs. 13-15). With --strain-log or
    --motor-log the model is calibrated from measurements.

    \b
    Examples:
      fltune identify recipes/paper-al-beam.yaml -o model.yaml
      fltune identify recipes/paper-al-beam.yaml --json --modes 5
      fltune identify recipes/paper-al-beam.yaml -o model.yaml \\
        --strain-log recipes/logs/paper-al-beam-ringdown-twincat.txt \\
        --time-column 'Time[ms]' --strain-column 'MAIN.fStrain'
    """
    from fltune.fileio import dump_json, dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot

    _refuse_overwriting_inputs(output, robot_file, strain_log, motor_log)
    robot = load_robot(robot_file)
    model = build_model(robot, n_modes)
    report = None
    columns = {q: v for q, v in (("time", time_column), ("strain", strain_column),
                                 ("angle", angle_column), ("torque", torque_column),
                                 ("current", current_column)) if v is not None}
    if columns and not (strain_log or motor_log):
        from fltune.errors import InputError
        raise InputError("column options need --strain-log or --motor-log",
                         field="--" + next(iter(columns)) + "-column")
    if strain_log or motor_log:
        model, report = _calibrate(robot, model, strain_log, motor_log, plots_dir, microstrain,
                                   n_modes, accept_poor_fit, columns=columns or None)
    data = model.to_dict()
    if report is not None and "identification" not in data:
        from fltune.fileio import to_plain
        data["identification"] = to_plain(report)
    if output:
        text = dump_json(data) if str(output).lower().endswith(".json") else dump_yaml(data)
        write_output(output, text)   # unwritable path: InputError naming --output (exit 2)
    if as_json:
        click.echo(dump_json(data), nl=False)
        return
    if not output:
        click.echo(dump_yaml(data), nl=False)
    # the human summary: on stdout when the data went to a file (-o), else on stderr beside the data;
    # warnings always on stderr (docs/contracts.md, "CLI conventions")
    show = click.echo if output else echo_err
    lines = summary_lines(model) + (_report_lines(report) if report is not None else [])
    for line in lines:
        (echo_err if line.lstrip().startswith("warning:") else show)(line)
    if output:
        echo_err(f"wrote {output}")


def _refuse_overwriting_inputs(output, *inputs) -> None:
    """``-o`` must not name one of the command's inputs (a model would replace the robot file)."""
    import os
    from fltune.errors import InputError
    if not output or not os.path.exists(output):
        return
    for path in inputs:
        try:
            same = path is not None and os.path.samefile(output, path)
        except OSError:
            same = False
        if same:
            raise InputError(f"is the input file {path}: refusing to replace an input with a model "
                             "(choose another output name)", field="--output", source=str(output))


def _report_lines(report) -> list[str]:
    try:
        from fltune.ident import report_lines
    except ImportError:  # pragma: no cover - older fltune.ident
        return []
    lines = report_lines(report)
    return [""] + list(lines) if lines else []


def _calibrate(robot, model, strain_log, motor_log, plots_dir, microstrain, n_modes,
               accept_poor_fit=False, columns=None):
    from fltune.errors import FltuneError
    try:
        from fltune.ident import identify_from_logs
    except ImportError:
        raise FltuneError("calibration from logs is not available: fltune.ident.identify_from_logs "
                          "is missing from this installation") from None
    return identify_from_logs(robot, model, strain_log=strain_log, motor_log=motor_log,
                              plots_dir=plots_dir, microstrain=microstrain, n_modes=n_modes,
                              accept_poor_fit=accept_poor_fit,
                              **({"columns": columns} if columns else {}))
