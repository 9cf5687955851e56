"""``fltune simulate``: synthetic strain/motor logs (rehearsal data, test ground truth).

Thin: parse options, call :mod:`fltune.ident.synthetic`, write the CSV atomically. Importing this
module loads click only.
"""

from __future__ import annotations

import click

from fltune.cli.common import echo_err, handle_errors, write_output

__all__ = ["command"]


@click.command(name="simulate")
@click.argument("model_file", metavar="ROBOT.yaml|MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("--log", "kind", type=click.Choice(["strain", "motor"]), required=True,
              help="strain: joint-held ring-down (time, strain); motor: joint under a multisine "
                   "torque (time, angle, torque).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), required=True,
              help="CSV file to write (atomic).")
@click.option("--snr-db", type=float, default=30.0, show_default=True,
              help="White-noise level: 10 log10(mean signal^2 / noise variance); signal = the "
                   "oscillatory strain (strain log) or the torque (motor log).")
@click.option("--offset", type=float, default=0.0, show_default=True,
              help="Strain log: gauge DC offset (m/m, or microstrain with --microstrain).")
@click.option("--drift", type=float, default=0.0, show_default=True,
              help="Strain log: linear drift per second (same unit as --offset).")
@click.option("--duration", type=click.FloatRange(min=0.1, max=600.0), default=None,
              help="Log length, s [default: 4 (strain), 10 (motor)].")
@click.option("--sample-rate", type=click.FloatRange(min=1.0, min_open=False), default=None,
              help="Hz [default: the robot's controller.sample_rate].")
@click.option("--seed", type=int, default=0, show_default=True, help="Noise seed.")
@click.option("--excitation", type=click.Choice(["tap", "release"]), default="tap",
              show_default=True, help="Strain log: tip tap or release of a static tip load.")
@click.option("--amplitude", type=float, default=1e-4, show_default=True,
              help="Strain log: initial first-mode strain amplitude, m/m. Motor log: ignored.")
@click.option("--t-event", type=float, default=0.2, show_default=True,
              help="Strain log: time of the tap/release, s.")
@click.option("--microstrain", is_flag=True, help="Strain log: write the strain in microstrain.")
@click.option("--torque-amplitude", type=float, default=None,
              help="Motor log: multisine peak torque, N m [default: from friction and inertia].")
@click.option("--band", nargs=2, type=float, default=(0.3, 4.0), show_default=True,
              help="Motor log: multisine band f_min f_max, Hz.")
@click.option("--link-removed", is_flag=True,
              help="Motor log: bare joint (inertia hub + J_m N^2, no gravity torque).")
@click.option("--engine", type=click.Choice(["closed-form", "sim"]), default="closed-form",
              show_default=True,
              help="closed-form: exact modal sums / rigid-joint ODE (fltune.ident.synthetic); sim: "
                   "the nonlinear simulator fltune.sim (eq. 3): joint locked by a huge hub "
                   "inertia for strain logs, flexible link attached for motor logs.")
@click.option("--truth", "truth_file", type=click.Path(dir_okay=False), default=None,
              help="Also write the truth the log was generated from (YAML).")
@handle_errors
def command(model_file, kind, output, snr_db, offset, drift, duration, sample_rate, seed,
            excitation, amplitude, t_event, microstrain, torque_amplitude, band, link_removed,
            engine, truth_file):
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

    model = load_model(model_file)
    if not math.isfinite(snr_db):
        raise InputError(f"must be a finite number of dB, got {snr_db}", field="--snr-db")
    if kind == "strain":
        scale = 1e-6 if microstrain else 1.0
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
        if not (0.0 < band[0] < band[1]):
            raise InputError(f"must satisfy 0 < f_min < f_max, got {band[0]} {band[1]}",
                             field="--band")
        common = dict(duration_s=duration or 10.0, amplitude_nm=torque_amplitude,
                      f_min_hz=band[0], f_max_hz=band[1], snr_db=snr_db, seed=seed)
        if engine == "sim":
            _no_rate(sample_rate)
            if link_removed:
                raise InputError("the simulator always has the link attached; use --engine "
                                 "closed-form for a bare-joint log", field="--link-removed")
            log = syn.make_motor_log_sim(model, **common)
        else:
            log = syn.make_motor_log(model, sample_rate_hz=sample_rate,
                                     link_attached=not link_removed, **common)
    write_output(output, syn.format_csv(log.columns))
    if truth_file:
        write_output(truth_file, dump_yaml({"generator": f"fltune simulate --engine {engine}",
                                            "log": kind, "truth": log.truth}))
    n = len(next(iter(log.columns.values())))
    echo_err(f"fltune simulate: wrote {output} ({n} rows, {kind} log, SNR {snr_db:g} dB, "
             f"seed {seed})")


def _no_rate(sample_rate):
    from fltune.errors import InputError
    if sample_rate is not None:
        raise InputError("the simulator runs at the robot's controller.sample_rate; drop "
                         "--sample-rate or use --engine closed-form", field="--sample-rate")
