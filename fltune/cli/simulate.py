"""``fltune simulate``: synthetic strain/motor logs (rehearsal data, test ground truth).

Thin: parse options, call :mod:`fltune.ident.synthetic`, write the CSV atomically. Importing this
module loads click only.
"""

from __future__ import annotations

import pathlib

import click

from fltune.cli.common import handle_errors, verbosity_options, write_output

__all__ = ["command", "MAX_SAMPLE_RATE_HZ", "MAX_ROWS", "MAX_STRAIN_AMPLITUDE", "OPTION_RANGES"]

#: Highest --sample-rate accepted, Hz (1 MHz: above any strain-amplifier or drive log rate).
MAX_SAMPLE_RATE_HZ = 1.0e6
#: Largest log written (rows): 2e6 rows is ~60 MB of CSV.
MAX_ROWS = 2.0e6
#: Largest --amplitude, m/m: 1 % strain is past the yield strain of any link material.
MAX_STRAIN_AMPLITUDE = 1.0e-2
#: Physical ranges of the numeric options (closed intervals, in the option's own unit; the strain
#: offset and drift after the --microstrain scaling): a value outside is an option-named exit 2 before
#: any numerics run (``--snr-db 1e300`` would overflow 10**(SNR/10)).
OPTION_RANGES: dict[str, tuple[float, float, str]] = {
    "--snr-db": (-40.0, 200.0, "dB (200 dB: noise 1e-10 of the signal's RMS)"),
    "--offset": (-1.0e-2, 1.0e-2, "m/m (1 % strain is past yield)"),
    "--drift": (-1.0e-2, 1.0e-2, "m/m per s"),
    "--t-event": (0.0, 600.0, "s"),
    "--torque-amplitude": (0.0, 1.0e5, "N m (when joint.peak_torque is not given)"),
}


@click.command(name="simulate")
@click.argument("model_file", metavar="ROBOT.yaml|MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("--log", "kind", type=click.Choice(["strain", "motor"]), required=True,
              help="strain: joint-held ring-down (time, strain); motor: joint under a multisine "
                   "torque (time, angle, torque).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), required=True,
              help="CSV file to write (atomic).")
@click.option("--snr-db", type=float, default=30.0, show_default=True,
              help="White-noise level, dB: 10 log10(mean signal^2 / noise variance); signal = the "
                   "oscillatory strain (strain log) or the torque (motor log).")
@click.option("--offset", type=float, default=0.0, show_default=True,
              help="Strain log: gauge DC offset (m/m, or microstrain with --microstrain).")
@click.option("--drift", type=float, default=0.0, show_default=True,
              help="Strain log: linear drift per second (same unit as --offset).")
@click.option("--duration", type=click.FloatRange(min=0.1, max=600.0), default=None,
              help="Log length, s [default: 4 (strain), 10 (motor)].")
@click.option("--sample-rate", type=click.FloatRange(min=1.0, max=MAX_SAMPLE_RATE_HZ), default=None,
              help="Hz, above twice the first mode frequency (strain) or twice the band's f_max "
                   "(motor) [default: the robot's controller.sample_rate].")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Noise seed.")
@click.option("--excitation", type=click.Choice(["tap", "release"]), default="tap",
              show_default=True, help="Strain log: tip tap or release of a static tip load.")
@click.option("--amplitude", type=float, default=1e-4, show_default=True,
              help="Strain log: initial first-mode strain amplitude, m/m, in (0, 0.01] (not scaled by "
                   "--microstrain). Motor log: ignored.")
@click.option("--t-event", type=float, default=0.2, show_default=True,
              help="Strain log: time of the tap/release, s.")
@click.option("--microstrain", is_flag=True, help="Strain log: write the strain in microstrain.")
@click.option("--torque-amplitude", type=float, default=None,
              help="Motor log: multisine peak torque, N m, at most joint.peak_torque [default: from "
                   "friction and inertia].")
@click.option("--band", nargs=2, type=float, default=(0.3, 4.0), show_default=True,
              help="Motor log: multisine band f_min f_max, Hz (0 < f_min < f_max < sample rate/2).")
@click.option("--link-removed", is_flag=True,
              help="Motor log: bare joint (inertia hub + J_m N^2, no gravity torque).")
@click.option("--engine", type=click.Choice(["closed-form", "sim"]), default="closed-form",
              show_default=True,
              help="closed-form: exact modal sums / rigid-joint ODE (fltune.ident.synthetic); sim: "
                   "the nonlinear simulator fltune.sim (eq. 3): joint locked by a huge hub "
                   "inertia for strain logs, flexible link attached for motor logs.")
@click.option("--with-strain", "with_strain", is_flag=True,
              help="Motor log, --engine sim: add the simulated gauge strain as a 'strain' column (m/m) "
                   "for the gauge sign and scale check of `fltune identify --motor-log`.")
@click.option("--strain-noise", "strain_noise", type=click.FloatRange(min=0.0, max=1e-2), default=0.0,
              show_default=True, help="With --with-strain: white strain noise, std in m/m.")
@click.option("--truth", "truth_file", type=click.Path(dir_okay=False), default=None,
              help="Also write the truth the log was generated from (YAML).")
@click.option("--json", "as_json", is_flag=True,
              help="Print what was written as JSON on stdout (files, rows, log kind, the truth).")
@verbosity_options
@handle_errors
def command(model_file, kind, output, snr_db, offset, drift, duration, sample_rate, seed,
            excitation, amplitude, t_event, microstrain, torque_amplitude, band, link_removed,
            engine, with_strain, strain_noise, truth_file, as_json=False):
    """Synthetic strain or motor log from a robot or model file.

    Closed-form truth (fltune.ident.synthetic): a strain ring-down of the clamped-payload modes
    (joint held) after a tip tap or release, with white noise at --snr-db, a DC offset and a
    linear drift; or a rigid-joint motor log (J th'' + b th' + Fc sgn th' + c cos th = tau) under
    a multisine torque held per sample, encoder-quantised angle, torque noise. --engine sim runs
    the nonlinear simulator (fltune.sim) instead, as an independent second source.

    \b
    Examples:
      fltune simulate recipes/paper-al-beam.yaml --log strain --snr-db 20 \\
          --offset 2e-4 --drift 1e-5 -o ringdown.csv
      fltune simulate model.yaml --log motor --seed 3 -o motor.csv
      fltune identify recipes/paper-al-beam.yaml --strain-log ringdown.csv -o model.yaml
    """
    import math

    from fltune.errors import InputError
    from fltune.fileio import dump_yaml
    from fltune.ident import synthetic as syn
    from fltune.model import load_model

    for name, value in (("--snr-db", snr_db), ("--offset", offset), ("--drift", drift),
                        ("--duration", duration), ("--sample-rate", sample_rate),
                        ("--amplitude", amplitude), ("--t-event", t_event),
                        ("--torque-amplitude", torque_amplitude), ("--band", band[0]),
                        ("--band", band[1])):
        if value is not None and not math.isfinite(value):
            raise InputError(f"must be a finite number, got {value}", field=name)
    scale_in = 1e-6 if microstrain else 1.0
    for name, value in (("--snr-db", snr_db), ("--offset", offset * scale_in), ("--drift", drift * scale_in),
                        ("--t-event", t_event)):
        lo, hi, unit = OPTION_RANGES[name]
        if value is not None and not lo <= value <= hi:
            raise InputError(f"must be within [{lo:g}, {hi:g}] {unit}, got {value:g}", field=name)
    model = load_model(model_file)
    fs = sample_rate or model.robot.controller.sample_rate_hz
    n_rows = (duration or (4.0 if kind == "strain" else 10.0)) * fs
    if n_rows > MAX_ROWS:
        raise InputError(f"duration x sample rate must stay below {MAX_ROWS:.0e} rows, got "
                         f"{n_rows:.3g}; shorten --duration or lower --sample-rate",
                         field="--sample-rate" if sample_rate else "--duration")
    if kind == "strain":
        scale = 1e-6 if microstrain else 1.0
        if not 0.0 < amplitude <= MAX_STRAIN_AMPLITUDE:
            raise InputError(f"must be a strain amplitude in (0, {MAX_STRAIN_AMPLITUDE:g}] m/m, got "
                             f"{amplitude}", field="--amplitude")
        f1 = model.basis[0].frequency_hz
        if not fs > 2.0 * f1:
            raise InputError(f"must be above twice the first mode frequency ({2.0 * f1:.4g} Hz) to "
                             f"sample the ring-down, got {fs:g} Hz",
                             field="--sample-rate" if sample_rate else "controller.sample_rate")
        if not (t_event >= 0.0 and t_event < (duration or 4.0)):
            raise InputError(f"must be inside the log (0 .. duration), got {t_event}",
                             field="--t-event")
        common = dict(duration_s=duration or 4.0, excitation=excitation, amplitude=amplitude,
                      t_event_s=t_event, snr_db=snr_db, offset=offset * scale,
                      drift_per_s=drift * scale, seed=seed, microstrain=microstrain)
        if engine == "sim":
            _no_rate(sample_rate)
            log = syn.make_strain_log_sim(model, **common)
        else:
            log = syn.make_strain_log(model, sample_rate_hz=sample_rate, **common)
    else:
        if not (0.0 < band[0] < band[1] < fs / 2.0):
            raise InputError(f"must satisfy 0 < f_min < f_max < sample rate / 2 = {fs / 2.0:g} Hz, "
                             f"got {band[0]} {band[1]}", field="--band")
        peak = model.robot.joint.peak_torque_nm
        if torque_amplitude is not None and not 0.0 < torque_amplitude <= peak:
            raise InputError(f"must be a torque in (0, joint.peak_torque = {peak:g}] N m, got "
                             f"{torque_amplitude}", field="--torque-amplitude")
        t_hi = OPTION_RANGES["--torque-amplitude"][1]
        if torque_amplitude is not None and torque_amplitude > t_hi:   # peak_torque absent (inf)
            raise InputError(f"must be within (0, {t_hi:g}] N m (joint.peak_torque is not given), got "
                             f"{torque_amplitude:g}", field="--torque-amplitude")
        common = dict(duration_s=duration or 10.0, amplitude_nm=torque_amplitude,
                      f_min_hz=band[0], f_max_hz=band[1], snr_db=snr_db, seed=seed)
        if engine == "sim":
            _no_rate(sample_rate)
            if link_removed:
                raise InputError("the simulator always has the link attached; use --engine "
                                 "closed-form for a bare-joint log", field="--link-removed")
            log = syn.make_motor_log_sim(model, with_strain=with_strain,
                                         strain_noise_std=strain_noise, **common)
        else:
            if with_strain:
                raise InputError("a strain column needs the flexible link: use --engine sim",
                                 field="--with-strain")
            log = syn.make_motor_log(model, sample_rate_hz=sample_rate,
                                     link_attached=not link_removed, **common)
    csv_text = syn.format_csv(log.columns)
    truth_text = dump_yaml({"generator": f"fltune simulate --engine {engine}", "log": kind,
                            "truth": log.truth}) if truth_file else None
    _write(output, csv_text, "--output")
    if truth_file:
        try:
            _write(truth_file, truth_text, "--truth")
        except InputError:
            pathlib.Path(output).unlink(missing_ok=True)   # both files or neither
            raise
    n = len(next(iter(log.columns.values())))
    if as_json:   # the data went to files: stdout carries the result (docs/contracts.md)
        from fltune.fileio import dump_json
        click.echo(dump_json({"output": str(output), "truth_file": str(truth_file) if truth_file else None,
                              "log": kind, "rows": n, "snr_db": snr_db, "seed": seed, "engine": engine,
                              "truth": log.truth}), nl=False)
    else:
        click.echo(f"fltune simulate: wrote {output} ({n} rows, {kind} log, SNR {snr_db:g} dB, "
                   f"seed {seed})")


def _write(path, text: str, option: str) -> None:
    """Atomic write; an unwritable path is bad input (exit 2), not a traceback."""
    write_output(path, text, field=option)


def _no_rate(sample_rate):
    from fltune.errors import InputError
    if sample_rate is not None:
        raise InputError("the simulator runs at the robot's controller.sample_rate; drop "
                         "--sample-rate or use --engine closed-form", field="--sample-rate")
