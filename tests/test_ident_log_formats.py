"""Logs as benches write them (issue 17, item 6): every format against the same synthetic truth.

The example files in ``recipes/logs/`` hold the samples of the plain CSVs (``fltune simulate`` of
the paper's arm) in other formats, units and layouts; each must read into the same SI arrays as
the plain CSV (to the rounding of the digits written) and give the same identification. Unit
conversions are checked against hand values, and every ambiguous input is refused with one line
naming the file, the column and what was expected. Budget: ~15 s.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from fltune.errors import InputError
from fltune.ident.logs import read_log_columns, read_motor_log, read_strain_log

ROOT = Path(__file__).resolve().parents[1]
LOGS = ROOT / "recipes" / "logs"
PAPER = ROOT / "recipes" / "paper-al-beam.yaml"
RING = LOGS / "paper-al-beam-ringdown.csv"
MOTOR = LOGS / "paper-al-beam-motor.csv"
HAS_H5PY = importlib.util.find_spec("h5py") is not None

STRAIN_FORMATS = [
    ("paper-al-beam-ringdown-scope.csv", None),                      # ';', decimal comma, units row
    ("paper-al-beam-ringdown-twincat.txt", {"time": "Time[ms]", "strain": "MAIN.fStrain"}),
    ("paper-al-beam-ringdown-v5.mat", None),                         # variables
    ("paper-al-beam-ringdown-v7.mat", None),                         # Simulink structure with time
    pytest.param("paper-al-beam-ringdown-v73.mat", None,
                 marks=pytest.mark.skipif(not HAS_H5PY, reason="h5py not installed "
                                          "(the refusal is tested below)")),
]
MOTOR_FORMATS = [
    ("paper-al-beam-motor-v7.mat", None),                            # matrix + names, angle [deg]
    ("paper-al-beam-motor-scope.csv", {"time": "t", "angle": "pos", "torque": "tau"}),
]


def _one_line(exc, *words):
    msg = str(exc)
    assert "\n" not in msg, msg
    for w in words:
        assert w in msg, (w, msg)
    return msg


@pytest.fixture(scope="module")
def ring_ref():
    return read_strain_log(RING)


@pytest.fixture(scope="module")
def motor_ref():
    return read_motor_log(MOTOR)


# ------------------------------------------------------------------ same arrays


@pytest.mark.parametrize("name, columns", STRAIN_FORMATS)
def test_strain_formats_read_the_same_arrays_as_the_plain_csv(name, columns, ring_ref):
    log = read_strain_log(LOGS / name, columns=columns)
    assert log.n_samples == ring_ref.n_samples == 4000
    # the digits written: 10 significant in the plain CSV, repr in the others (so ~1 ulp apart
    # after the ms/ue conversions)
    np.testing.assert_allclose(log.t, ring_ref.t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.strain, ring_ref.strain, rtol=1e-12, atol=1e-20)
    print(f"{name}: arrays vs plain CSV: max difference relative to the largest value "
          f"{max(_rel(log.t, ring_ref.t), _rel(log.strain, ring_ref.strain)):.2g} (limit 1e-12)")
    assert log.sample_rate_hz == pytest.approx(1000.0, rel=1e-9)


@pytest.mark.parametrize("name, columns", MOTOR_FORMATS)
def test_motor_formats_read_the_same_arrays_as_the_plain_csv(name, columns, motor_ref):
    log = read_motor_log(LOGS / name, columns=columns)
    assert log.units["angle"] == "deg"
    np.testing.assert_allclose(log.t, motor_ref.t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.angle, motor_ref.angle, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(log.torque, motor_ref.torque, rtol=1e-12, atol=1e-18)
    print(f"{name}: arrays vs plain CSV: max difference relative to the largest value "
          f"{max(_rel(log.t, motor_ref.t), _rel(log.angle, motor_ref.angle), _rel(log.torque, motor_ref.torque)):.2g}"
          f" (limit 1e-12)")


def _rel(a, b) -> float:
    """max |a - b| / max |b|: the difference of two readings of one column, for the printout."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ------------------------------------------------------------------ same identification


@pytest.fixture(scope="module")
def geometry():
    from fltune.model import build_model
    from fltune.robot import load_robot
    robot = load_robot(PAPER)
    return robot, build_model(robot, 3)


def _strain_fit(geometry, log):
    from fltune.ident import identify_from_logs
    robot, model = geometry
    _, rep = identify_from_logs(robot, model, strain_log=log)
    return [(m["frequency_hz"], m["damping_ratio"]) for m in rep["strain_log"]["fit"]["modes"]]


def test_identification_is_the_same_on_every_strain_format(geometry, ring_ref):
    ref = _strain_fit(geometry, ring_ref)
    assert ref[0][0] == pytest.approx(6.5, rel=0.1)          # the paper arm's first mode
    worst_f = worst_z = 0.0
    for p in STRAIN_FORMATS:
        name, columns = p.values if hasattr(p, "values") else p
        if name.endswith("v73.mat") and not HAS_H5PY:
            continue
        got = _strain_fit(geometry, read_strain_log(LOGS / name, columns=columns))
        assert len(got) == len(ref), name
        for (f, z), (f0, z0) in zip(got, ref):
            worst_f, worst_z = max(worst_f, abs(f / f0 - 1)), max(worst_z, abs(z / z0 - 1))
            assert f == pytest.approx(f0, rel=1e-7), name
            assert z == pytest.approx(z0, rel=1e-5), name
    print(f"strain formats vs plain CSV: fitted frequencies agree to {worst_f:.2g} relative "
          f"(limit 1e-7), damping to {worst_z:.2g} (limit 1e-5)")


def test_identification_is_the_same_on_every_motor_format(geometry, motor_ref):
    from fltune.ident.motor_fit import fit_motor
    robot, model = geometry

    def fit(log):
        f = fit_motor(log.t, log.angle, log.torque, gravity_term=robot.gravity_m_s2 != 0.0)
        return f.inertia_kg_m2, f.viscous_nm_s_rad, f.coulomb_nm

    ref = fit(motor_ref)
    worst = 0.0
    for name, columns in MOTOR_FORMATS:
        got = fit(read_motor_log(LOGS / name, columns=columns))
        for a, b in zip(got, ref):
            worst = max(worst, abs(a / b - 1))
            assert a == pytest.approx(b, rel=1e-6, abs=1e-9), name
    print(f"motor formats vs plain CSV: J, b, Fc agree to {worst:.2g} relative (limit 1e-6)")


def test_cli_identify_on_the_twincat_export_with_column_options(tmp_path):
    from fltune.cli.main import main as cli
    import yaml
    r = CliRunner()
    a = r.invoke(cli, ["identify", str(PAPER), "--strain-log", str(RING), "-o",
                       str(tmp_path / "a.yaml")])
    b = r.invoke(cli, ["identify", str(PAPER), "--strain-log",
                       str(LOGS / "paper-al-beam-ringdown-twincat.txt"), "--time-column",
                       "Time[ms]", "--strain-column", "MAIN.fStrain", "-o", str(tmp_path / "b.yaml")])
    assert a.exit_code == 0 and b.exit_code == 0, (a.output, b.output)
    ma = yaml.safe_load((tmp_path / "a.yaml").read_text())
    mb = yaml.safe_load((tmp_path / "b.yaml").read_text())
    fa = [m["frequency_hz"] for m in ma["modes"]]
    fb = [m["frequency_hz"] for m in mb["modes"]]
    np.testing.assert_allclose(fb, fa, rtol=1e-7)


# ------------------------------------------------------------------ v7.3


def test_v73_without_h5py_is_refused_naming_the_file(monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)          # import h5py -> ImportError
    p = LOGS / "paper-al-beam-ringdown-v73.mat"
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "v7.3", "h5py", "-v7")


def test_v73_refusal_is_exit_2_in_the_cli(monkeypatch):
    from fltune.cli.main import main as cli
    monkeypatch.setitem(sys.modules, "h5py", None)
    p = LOGS / "paper-al-beam-ringdown-v73.mat"
    res = CliRunner().invoke(cli, ["identify", str(PAPER), "--strain-log", str(p)])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines[-1].startswith("fltune: error:") and str(p) in lines[-1] and "h5py" in lines[-1]


# ------------------------------------------------------------------ units against hand values


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_units_in_the_header_and_in_options_against_hand_values(tmp_path):
    p = _write(tmp_path, "u.csv", "info;hand values\n\nt [ms];eps [µε];phi (deg);tau[mNm];i[mA]\n"
               "0;250;90;1500;-2000\n2;-1,5;180;0,5;10\n4;0;-45;0;0\n")
    c = read_log_columns(p, required=("time", "strain", "angle", "torque", "current"),
                         columns={"time": "t", "strain": "eps", "angle": "phi", "torque": "tau",
                                  "current": "i"})
    a = c.arrays
    np.testing.assert_allclose(a["time"], [0.0, 0.002, 0.004], rtol=1e-15)
    np.testing.assert_allclose(a["strain"], [2.5e-4, -1.5e-6, 0.0], rtol=1e-15)
    np.testing.assert_allclose(a["angle"], [1.5707963267948966, 3.141592653589793,
                                            -0.7853981633974483], rtol=1e-15)
    np.testing.assert_allclose(a["torque"], [1.5, 5e-4, 0.0], rtol=1e-15)
    np.testing.assert_allclose(a["current"], [-2.0, 0.01, 0.0], rtol=1e-15)
    assert c.units == {"time": "ms", "strain": "µε", "angle": "deg", "torque": "mNm",
                       "current": "mA"}


def test_option_unit_overrides_the_header_and_us_time(tmp_path):
    p = _write(tmp_path, "o.csv", "time [s]\tstrain [m/m]\n0\t1\n250\t2\n500\t3\n")
    c = read_log_columns(p, required=("time", "strain"),
                         columns={"time": "time[us]", "strain": "strain[ue]"})
    np.testing.assert_allclose(c.arrays["time"], [0.0, 2.5e-4, 5e-4], rtol=1e-15)
    np.testing.assert_allclose(c.arrays["strain"], [1e-6, 2e-6, 3e-6], rtol=1e-15)


def test_microstrain_flag_is_the_ue_unit_and_refuses_a_contradiction(tmp_path, ring_ref):
    t, y = ring_ref.t.tolist(), ring_ref.strain.tolist()
    body = "".join(f"{a!r},{b * 1e6!r}\n" for a, b in zip(t, y))
    flag = read_strain_log(_write(tmp_path, "a.csv", "time,strain\n" + body), microstrain=True)
    unit = read_strain_log(_write(tmp_path, "b.csv", "time,strain [ue]\n" + body))
    np.testing.assert_allclose(flag.strain, ring_ref.strain, rtol=1e-12)
    np.testing.assert_array_equal(flag.strain, unit.strain)
    with pytest.raises(InputError) as e:
        read_strain_log(_write(tmp_path, "c.csv", "time,strain [m/m]\n" + body), microstrain=True)
    _one_line(e.value, "c.csv", "--microstrain", "m/m")
    with pytest.raises(InputError) as e:
        read_strain_log(tmp_path / "a.csv", microstrain=True, columns={"strain": "strain[mm/m]"})
    _one_line(e.value, "--microstrain", "strain[mm/m]")


def test_unknown_unit_is_refused_with_the_accepted_ones(tmp_path):
    p = _write(tmp_path, "v.csv", "time,strain [V]\n0,1\n0.001,2\n0.002,3\n")
    with pytest.raises(InputError) as e:
        read_log_columns(p, required=("time", "strain"))
    _one_line(e.value, str(p), "strain [V]", "'V'", "ue", "m/m")


# ------------------------------------------------------------------ time in ms / us


def test_time_in_ms_without_unit_is_refused_with_the_fix(tmp_path, ring_ref):
    ms = np.rint(ring_ref.t * 1e3).astype(int)
    p = _write(tmp_path, "ms.csv", "time;strain\n" + "".join(
        f"{k};{str(v).replace('.', ',')}\n" for k, v in zip(ms, ring_ref.strain)))
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "time", "1 Hz read as seconds", "1000 Hz read as ms",
              "--time-column 'time[ms]'")
    # the explicit unit is obeyed
    log = read_strain_log(p, columns={"time": "time[ms]"})
    assert log.sample_rate_hz == pytest.approx(1000.0, rel=1e-12)
    np.testing.assert_allclose(log.t, ring_ref.t, rtol=1e-12, atol=1e-15)


def test_time_in_us_without_unit_is_refused(tmp_path, ring_ref):
    us = np.rint(ring_ref.t * 1e6).astype(int)
    p = _write(tmp_path, "us.csv", "time,strain\n" + "".join(
        f"{k},{v!r}\n" for k, v in zip(us, ring_ref.strain.tolist())))
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, "time", "1000 Hz read as us", "--time-column 'time[us]'")


def test_a_stated_seconds_unit_is_obeyed_and_then_fails_the_rate_range(tmp_path, ring_ref):
    ms = np.rint(ring_ref.t * 1e3).astype(int)
    p = _write(tmp_path, "s.csv", "time [s],strain\n" + "".join(
        f"{k},{v!r}\n" for k, v in zip(ms, ring_ref.strain.tolist())))
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    msg = _one_line(e.value, "time [s]", "1 Hz", "outside")
    assert "read as ms" not in msg


def test_time_in_ms_in_a_mat_file_is_refused(tmp_path, ring_ref):
    from scipy.io import savemat
    p = tmp_path / "ms.mat"
    savemat(p, {"time": ring_ref.t * 1e3, "strain": ring_ref.strain})
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "time", "read as ms")


def test_cli_ms_refusal_is_one_error_line_and_exit_2(tmp_path):
    from fltune.cli.main import main as cli
    p = LOGS / "paper-al-beam-ringdown-twincat.txt"
    res = CliRunner().invoke(cli, ["identify", str(PAPER), "--strain-log", str(p),
                                   "--strain-column", "MAIN.fStrain"])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fltune: error:"), res.output
    assert str(p) in lines[0] and "--time-column 'Time[ms]'" in lines[0]


# ------------------------------------------------------------------ ambiguity and missing columns


def test_decimal_comma_with_comma_separator_is_refused(tmp_path):
    rows = "".join(f"0,{k:03d},0,{k % 7}\n" for k in range(1, 300))
    p = _write(tmp_path, "dc.csv", "time,strain\n" + rows)
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "decimal comma", "ambiguous", "';' or tab")
    q = _write(tmp_path, "dq.csv", "time,strain\n" + "".join(
        f'"0,{k:03d}","0,5"\n' for k in range(1, 300)))
    with pytest.raises(InputError) as e:
        read_strain_log(q)
    _one_line(e.value, str(q), "time", "decimal comma", "ambiguous", "line 2")


def test_mixed_decimal_marks_are_refused(tmp_path):
    rows = [f"{k / 1000:.3f};0,5".replace(".", ",") for k in range(300)]
    rows[50] = "0.050;0,5"
    p = _write(tmp_path, "mx.csv", "time;strain\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "line 52", "'.' as decimal mark", "','")


@pytest.mark.parametrize("name, option, available", [
    ("paper-al-beam-ringdown-scope.csv", "Dehnung", ("'Time'", "'Strain'")),
    ("paper-al-beam-ringdown-v5.mat", "eps", ("'time'", "'strain'")),
    ("paper-al-beam-ringdown-v7.mat", "eps", ("'strain_log.time'", "'strain_log.signals.values'")),
])
def test_a_column_option_naming_a_missing_column_lists_the_available_ones(name, option, available):
    p = LOGS / name
    with pytest.raises(InputError) as e:
        read_strain_log(p, columns={"strain": option})
    _one_line(e.value, str(p), "--strain-column", f"missing column '{option}'", *available)


def test_cli_missing_column_option_exit_2(tmp_path):
    from fltune.cli.main import main as cli
    res = CliRunner().invoke(cli, ["identify", str(PAPER), "--motor-log", str(MOTOR),
                                   "--angle-column", "pos[deg]"])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fltune: error:")
    for w in (str(MOTOR), "--angle-column", "'pos[deg]'", "'time'", "'angle'", "'torque'"):
        assert w in lines[0], (w, lines[0])


def test_repeated_header_names_are_refused_and_column_numbers_work(tmp_path, ring_ref):
    body = "".join(f"{a!r}\t{b!r}\t{a!r}\t{2 * b!r}\n" for a, b in zip(ring_ref.t.tolist(),
                                                                      ring_ref.strain.tolist()))
    p = _write(tmp_path, "dup.txt", "Scope\tx\n\nTime\tValue\tTime\tValue\n" + body)
    with pytest.raises(InputError) as e:
        read_strain_log(p, columns={"strain": "Value"})
    _one_line(e.value, str(p), "'time' matches 2 columns", "'Time' #1", "'Time' #3")
    with pytest.raises(InputError) as e:
        read_strain_log(p, columns={"time": "#1", "strain": "Value"})
    _one_line(e.value, str(p), "'Value' matches 2 columns", "--strain-column '#4'")
    log = read_strain_log(p, columns={"time": "#3", "strain": "#4[m/m]"})
    np.testing.assert_allclose(log.strain, 2 * ring_ref.strain, rtol=1e-15)


def test_lines_are_file_lines_after_a_metadata_block(tmp_path):
    text = (LOGS / "paper-al-beam-ringdown-scope.csv").read_text().splitlines()
    k = 100                                     # file line 101 (1-based)
    text[k] = text[k].split(";")[0] + ";nan"
    p = _write(tmp_path, "nan.csv", "\n".join(text) + "\n")
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "Strain", "must be finite", "line 101")


def test_mat_columns_of_different_length_and_a_non_mat_file(tmp_path):
    from scipy.io import savemat
    p = tmp_path / "len.mat"
    savemat(p, {"time": np.arange(500) / 1e3, "strain": np.zeros(499)})
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "differ in length", "500", "499")
    q = _write(tmp_path, "text.mat", "time,strain\n0,1\n")
    with pytest.raises(InputError) as e:
        read_strain_log(q)
    _one_line(e.value, str(q), "MATLAB")


def test_mat_ambiguous_short_name_is_refused(tmp_path, ring_ref):
    from scipy.io import savemat
    p = tmp_path / "two.mat"
    savemat(p, {"a": {"time": ring_ref.t, "strain": ring_ref.strain},
                "b": {"time": ring_ref.t, "strain": ring_ref.strain}})
    with pytest.raises(InputError) as e:
        read_strain_log(p)
    _one_line(e.value, str(p), "matches 2 columns", "'a.time'", "'b.time'")
    log = read_strain_log(p, columns={"time": "b.time", "strain": "b.strain"})
    np.testing.assert_array_equal(log.strain, ring_ref.strain)


def test_unit_tables_against_hand_values():
    from fltune.ident.columns import unit_factor
    assert unit_factor("angle", "deg") * 180.0 == pytest.approx(math.pi, rel=1e-15)
    assert unit_factor("angle", "rev") == pytest.approx(2 * math.pi, rel=1e-15)
    assert unit_factor("strain", "µε") == unit_factor("strain", "ue") == 1e-6
    assert unit_factor("time", "µs") == 1e-6 and unit_factor("time", "ms") == 1e-3
    assert unit_factor("torque", "N m") == 1.0 and unit_factor("torque", "mNm") == 1e-3
    assert unit_factor("strain", "V") is None


def test_a_text_column_and_twincat_eof_tag_are_read(tmp_path, ring_ref):
    rows = "".join(f"{a!r};{b!r};OK\n".replace(".", ",")
                   for a, b in zip(ring_ref.t.tolist(), ring_ref.strain.tolist()))
    p = _write(tmp_path, "txt.csv", "Gain;1;2\nOffset;0;0\n\ntime;strain;status\n" + rows + "EOF\n")
    log = read_strain_log(p)
    np.testing.assert_allclose(log.strain, ring_ref.strain, rtol=1e-15)
    assert log.n_samples == ring_ref.n_samples


@pytest.mark.skipif(not HAS_H5PY, reason="h5py not installed")
def test_v73_simulink_struct_array_of_references(tmp_path, motor_ref):
    """Simulink 'Structure With Time' with two signals saved -v7.3: fields hold HDF5 references."""
    import h5py
    p = tmp_path / "sl.mat"
    with h5py.File(p, "w", userblock_size=512) as f:
        g = f.create_group("mlog")
        g.attrs["MATLAB_class"] = np.bytes_("struct")
        g.create_dataset("time", data=motor_ref.t[None, :]).attrs["MATLAB_class"] = np.bytes_("double")
        s = g.create_group("signals")
        s.attrs["MATLAB_class"] = np.bytes_("struct")
        refs = f.create_group("#refs#")
        vals, labs = [], []
        for i, (lab, arr) in enumerate((("angle [deg]", np.degrees(motor_ref.angle)),
                                        ("torque", motor_ref.torque))):
            dv = refs.create_dataset(f"v{i}", data=arr[None, :])
            dv.attrs["MATLAB_class"] = np.bytes_("double")
            dl = refs.create_dataset(f"l{i}", data=np.array([[ord(c) for c in lab]], np.uint16).T)
            dl.attrs["MATLAB_class"] = np.bytes_("char")
            vals.append(dv.ref)
            labs.append(dl.ref)
        s.create_dataset("values", data=np.array([vals], dtype=h5py.ref_dtype).T)
        s.create_dataset("label", data=np.array([labs], dtype=h5py.ref_dtype).T)
    with open(p, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file".ljust(128))
    log = read_motor_log(p)
    np.testing.assert_allclose(log.angle, motor_ref.angle, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(log.torque, motor_ref.torque)


def test_a_strain_column_option_with_only_a_motor_log_must_be_found():
    from fltune.cli.main import main as cli
    res = CliRunner().invoke(cli, ["identify", str(PAPER), "--motor-log", str(MOTOR),
                                   "--strain-column", "gauge[ue]"])
    assert res.exit_code == 2
    assert "missing column 'gauge[ue]' (from --strain-column)" in res.output
