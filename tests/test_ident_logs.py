"""Log format contract and every bad-data case (issue 8). Budget: ~3 s.

Each bad log must raise InputError with a one-line message naming the file, the column and (where
it applies) the line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fltune.errors import InputError
from fltune.ident.logs import (MIN_MOTOR_SAMPLES, MIN_STRAIN_SAMPLES, TIME_TOLERANCE,
                               read_motor_log, read_strain_log)
from fltune.ident.modal_fit import fit_modes
from fltune.ident.synthetic import ModeTruth, add_noise, damped_modes, format_csv

FS = 1000.0


def _ring(n=2000, snr=30.0, seed=0):
    t = np.arange(n) / FS
    y = damped_modes(t, [ModeTruth(6.5, 0.01, 0.0, 1e-4)], t_event=0.0)
    y, _ = add_noise(y, t, snr_db=snr, offset=1e-4, seed=seed)
    return t, y


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _strain_csv(tmp_path, t, y, name="s.csv", header="time,strain"):
    return _write(tmp_path, name, format_csv(dict(zip(header.split(","), [t, y]))))


def _one_line(exc: InputError, *words):
    msg = str(exc)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_good_strain_log_extra_columns_and_case(tmp_path):
    t, y = _ring()
    text = "Time , STRAIN,temperature\n" + "".join(
        f"{float(a)!r},{float(b)!r},{20.0 + a}\n" for a, b in zip(t, y))
    log = read_strain_log(_write(tmp_path, "ok.csv", text))
    assert log.n_samples == t.size
    assert log.sample_rate_hz == pytest.approx(FS, rel=1e-9)
    np.testing.assert_array_equal(log.strain, y)


def test_microstrain_option_scales_by_1e_minus_6(tmp_path):
    t, y = _ring()
    p = _strain_csv(tmp_path, t, y * 1e6)
    log = read_strain_log(p, microstrain=True)
    np.testing.assert_allclose(log.strain, y, rtol=1e-9)


@pytest.mark.parametrize("header,missing", [("time,strian", "strain"), ("t,strain", "time")])
def test_missing_column(tmp_path, header, missing):
    t, y = _ring(200)
    p = _strain_csv(tmp_path, t, y, header=header)
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), missing, "missing column")


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "abc", ""])
def test_non_finite_or_unparsable_value_names_line(tmp_path, bad):
    t, y = _ring(300)
    rows = [f"{float(a)!r},{float(b)!r}" for a, b in zip(t, y)]
    rows[41] = f"{float(t[41])!r},{bad}"          # data row 42 -> file line 43
    p = _write(tmp_path, "nan.csv", "time,strain\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "strain", "line 43")


def test_non_monotonic_time(tmp_path):
    t, y = _ring(300)
    t = t.copy()
    t[100] = t[98]
    p = _strain_csv(tmp_path, t, y)
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, "time", "increase strictly", "line 102")


def test_irregular_time_states_tolerance(tmp_path):
    t, y = _ring(300)
    t = t.copy()
    t[150:] += 0.3e-3                       # one step 30 % long: a dropped/late sample
    p = _strain_csv(tmp_path, t, y)
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, "time", "irregular sampling", f"{TIME_TOLERANCE:.0%}", "line 152")


def test_small_jitter_below_tolerance_is_accepted(tmp_path):
    t, y = _ring(300)
    t = t + np.random.default_rng(1).uniform(-1, 1, t.size) * 0.2 * TIME_TOLERANCE / FS
    read_strain_log(_strain_csv(tmp_path, t, y))


def test_too_short_states_minimum(tmp_path):
    t, y = _ring(MIN_STRAIN_SAMPLES - 1)
    p = _strain_csv(tmp_path, t, y)
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, "too short", str(MIN_STRAIN_SAMPLES), str(MIN_STRAIN_SAMPLES - 1))


def test_clipped_sensor(tmp_path):
    t, y = _ring(3000, snr=40)
    hi = np.quantile(y, 0.97)
    p = _strain_csv(tmp_path, t, np.minimum(y, hi))   # amplifier saturating at the top
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, "strain", "clipped sensor", "maximum")


def test_quantised_but_unclipped_signal_is_not_called_clipped(tmp_path):
    t, y = _ring(3000, snr=40)
    q = (y.max() - y.min()) / 200.0         # an 8-bit-ish quantiser over the range
    read_strain_log(_strain_csv(tmp_path, t, np.round(y / q) * q))


@pytest.mark.parametrize("kind", ["noise", "constant", "drift"])
def test_no_oscillation_found(tmp_path, kind):
    rng = np.random.default_rng(2)
    t = np.arange(3000) / FS
    if kind == "noise":
        y = 1e-4 + 1e-6 * rng.standard_normal(t.size)
    elif kind == "drift":
        y = 1e-4 + 2e-5 * t + 1e-7 * rng.standard_normal(t.size)
    else:
        y = np.full(t.size, 1e-4)
    p = _strain_csv(tmp_path, t, y)
    with pytest.raises(InputError) as e:
        log = read_strain_log(p)
        fit_modes(log.t, log.strain, source=log.source)
    _one_line(e.value, "strain", "no oscillation found")


def test_empty_and_missing_file(tmp_path):
    with pytest.raises(InputError) as e:
        read_strain_log(_write(tmp_path, "empty.csv", ""))
    _one_line(e.value, "empty file")
    with pytest.raises(InputError) as e:
        read_strain_log(tmp_path / "nope.csv")
    _one_line(e.value, "file not found")


# ---------------------------------------------------------------- motor logs

def _motor_rows(n=MIN_MOTOR_SAMPLES + 100):
    t = np.arange(n) / FS
    ang = 0.3 * np.sin(2 * np.pi * 1.0 * t)
    cur = 0.5 * np.cos(2 * np.pi * 1.0 * t)
    return t, ang, cur


class _Joint:
    torque_constant_nm_a = 0.0335
    gear_ratio = 74.0


class _Robot:
    joint = _Joint()


def test_current_log_converted_with_torque_constant_and_gear_ratio(tmp_path):
    t, ang, cur = _motor_rows()
    p = _write(tmp_path, "m.csv", format_csv({"time": t, "angle": ang, "current": cur}))
    log = read_motor_log(p, robot=_Robot())
    assert log.torque_from == "current"
    np.testing.assert_allclose(log.torque, cur * 0.0335 * 74.0, rtol=1e-9)


def test_current_log_without_torque_constant(tmp_path):
    t, ang, cur = _motor_rows()
    p = _write(tmp_path, "m.csv", format_csv({"time": t, "angle": ang, "current": cur}))
    with pytest.raises(InputError) as e:
        read_motor_log(p, robot=None)
    _one_line(e.value, "joint.torque_constant", str(p))


def test_motor_log_missing_torque_and_current(tmp_path):
    t, ang, _ = _motor_rows()
    p = _write(tmp_path, "m.csv", format_csv({"time": t, "angle": ang, "speed": ang}))
    with pytest.raises(InputError) as e:
        read_motor_log(p)
    _one_line(e.value, "torque or current", "missing column")


def test_motor_log_too_short_and_not_moving(tmp_path):
    t, ang, cur = _motor_rows(MIN_MOTOR_SAMPLES - 1)
    p = _write(tmp_path, "m.csv", format_csv({"time": t, "angle": ang, "torque": cur}))
    with pytest.raises(InputError) as e:
        read_motor_log(p)
    _one_line(e.value, "too short", str(MIN_MOTOR_SAMPLES))
    t, ang, cur = _motor_rows()
    p = _write(tmp_path, "m2.csv", format_csv({"time": t, "angle": 0 * ang + 0.1, "torque": cur}))
    with pytest.raises(InputError) as e:
        read_motor_log(p)
    _one_line(e.value, "angle", "does not move")


def test_motor_log_nan_angle(tmp_path):
    t, ang, cur = _motor_rows()
    rows = [f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(t, ang, cur)]
    rows[9] = f"{float(t[9])!r},nan,{float(cur[9])!r}"
    p = _write(tmp_path, "m.csv", "time,angle,torque\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError) as e:
        read_motor_log(p)
    _one_line(e.value, "angle", "line 11", "finite")


def test_release_plateau_at_the_start_is_not_clipping(tmp_path):
    """Noise-free release: the held value is the global maximum for the whole hold."""
    t = np.arange(2000) / FS
    z = 0.01
    y = damped_modes(t, [ModeTruth(6.5, z, 1e-4, 1e-4 * z / np.sqrt(1 - z * z))], t_event=0.3)
    y = np.where(t < 0.3, 1e-4, y)
    log = read_strain_log(_strain_csv(tmp_path, t, y))
    fit = fit_modes(log.t, log.strain)
    assert fit.t_start_s >= 0.3
    assert abs(fit.modes[0].frequency_hz / 6.5 - 1) < 1e-6
