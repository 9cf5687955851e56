"""Runtime files (YAML, JSON, ROS 2), the generated C header, literals and the CLI of ``fltune export``.

References: the hand-written PARAMS fixture itself (values must come back unchanged through a plain
YAML/JSON loader), scipy.signal.butter / sosfreqz (CMSIS coefficients and their recursion), the C
compiler (literals parsed by gcc printed with %a against Python's float.hex), E3's variant_params
(the variant switches). Budget: ~5 s.
"""

from __future__ import annotations

import json
import math
import re
import subprocess

import numpy as np
import pytest
import yaml

from test_export_fixtures import GCC, fixture_params


def _flat_sos(params):
    return [float(v) for row in params["filter"]["sos"] for v in row]


def test_yaml_runtime_reloads_with_plain_loader_and_matches():
    from fltune.stages.export import render_exports
    p = fixture_params()
    text = render_exports(p, ("yaml",))["fltune_params.yaml"]
    d = yaml.safe_load(text)
    assert d["fltune_params"] == 1
    assert d["sample_rate_hz"] == 1000.0 and d["sample_period_s"] == 1.0 / 1000.0
    g = p["vbpsmc"]
    assert (d["kp_nm_per_rad"], d["ki_nm_per_rad_s"], d["kd_nm_s_per_rad"]) == (g["kp"], g["ki"], g["kd"])
    assert d["torque_limit_nm"] == g["torque_limit"]
    assert d["velocity_limit_rad_s"] == g["velocity_limit"]
    assert d["time_constant_s"] == g["time_constant"]
    assert d["strain_gain_rad_s_per_strain"] == p["strain_feedback"]["gain"]
    assert d["gravity_compensation_nm"] == p["gravity_compensation_nm"]
    assert d["actuator_peak_torque_nm"] == p["actuator"]["peak_torque_nm"]
    assert d["filter_sos_scipy"] == _flat_sos(p)  # bit-exact round trip
    assert d["deflection_mode"] == "table"
    assert d["deflection_table_theta_rad"] == p["deflection"]["table"]["theta_rad"]
    assert d["deflection_table_offset_rad"] == p["deflection"]["table"]["offset_rad"]
    assert d["deflection_coefficient_rad"] == p["deflection"]["coefficient_rad"]
    assert d["fltune_version"] and len(d["source_hash"]) == 16 and len(d["params_hash"]) == 16
    # flat: no nested mappings (but the verification block), arrays are flat lists of numbers
    assert d["verification"]["passed"] is False  # no record given
    for k, v in d.items():
        assert not isinstance(v, dict) or k == "verification", k
        if isinstance(v, list):
            assert all(isinstance(x, float) for x in v), k


def test_json_runtime_and_infinity():
    from fltune.stages.export import render_exports
    p = fixture_params()
    d = json.loads(render_exports(p, ("json",), controller="pid")["fltune_params.json"])
    assert d["torque_limit_nm"] == "inf" and d["velocity_limit_rad_s"] == "inf"  # contract: "inf"
    assert d["strain_gain_rad_s_per_strain"] == 0.0 and d["deflection_mode"] == "off"
    y = yaml.safe_load(render_exports(p, ("yaml",), controller="psmc")["fltune_params.yaml"])
    assert y["velocity_limit_rad_s"] == math.inf and y["torque_limit_nm"] == 2.0


def test_cmsis_coefficients_are_scipy_with_feedback_negated():
    """CMSIS {b0,b1,b2,a1,a2} = scipy [b0,b1,b2,1,a1,a2] with a1, a2 negated, and the CMSIS-DSP
    recursion y = b0 x + b1 x1 + b2 x2 + a1 y1 + a2 y2 has scipy's frequency response."""
    import scipy.signal as ss
    from fltune.stages.export import runtime_data
    p = fixture_params(order=2)
    sos = ss.butter(2, [2.5, 12.0], "bandpass", fs=1000.0, output="sos")  # independent recomputation
    d = runtime_data(p)
    cm = np.array(d["filter_sos_cmsis"]).reshape(-1, 5)
    assert d["filter_n_sections"] == 2 and cm.shape == (2, 5)
    np.testing.assert_array_equal(cm[:, :3], sos[:, :3])
    np.testing.assert_array_equal(cm[:, 3:], -sos[:, 4:])
    f = np.array([0.5, 2.5, 5.477, 12.0, 50.0])
    z = np.exp(1j * 2 * np.pi * f / 1000.0)
    h_cmsis = np.prod([(s[0] + s[1] / z + s[2] / z**2) / (1 - s[3] / z - s[4] / z**2) for s in cm], axis=0)
    _, h_scipy = ss.sosfreqz(sos, worN=f, fs=1000.0)
    np.testing.assert_allclose(h_cmsis, h_scipy, rtol=1e-9, atol=1e-12)
    assert abs(abs(h_scipy[2]) - 1.0) < 1e-3  # unity gain, zero phase at the geometric centre


def test_ros2_parameter_file_types():
    from fltune.stages.export import render_exports
    p = fixture_params()
    text = render_exports(p, ("ros2",), controller="psmc", node="arm_joint")["fltune_params_ros2.yaml"]
    d = yaml.safe_load(text)
    assert list(d) == ["arm_joint"] and list(d["arm_joint"]) == ["ros__parameters"]
    r = d["arm_joint"]["ros__parameters"]
    from fltune.stages.export.ros2 import ROS2_INT_KEYS
    for k, v in r.items():
        assert not isinstance(v, dict) or k == "verification", k
        if k == "verification":
            continue
        if isinstance(v, list):
            assert v and all(type(x) is float for x in v), k  # flat, homogeneous doubles
        elif k in ROS2_INT_KEYS:
            assert type(v) is int, k
        elif not isinstance(v, (str, bool)):
            assert type(v) is float, (k, v)  # integers in PARAMS (kp: 30) still come back as doubles
    assert r["kp_nm_per_rad"] == 30.0 and r["velocity_limit_rad_s"] == math.inf
    assert r["filter_sos_scipy"] == _flat_sos(p)
    # every double is written with a decimal point (ROS 2 would otherwise infer an integer)
    num = re.compile(r"^-?(\d+\.\d*(e[-+]?\d+)?|\.inf|\.nan)$")
    for line in text.splitlines()[4:]:
        if line.strip() == "verification:":
            break  # the verification block (typed in test_export_gating) closes the file
        key, val = line.strip().split(": ", 1)
        if key in ROS2_INT_KEYS or val.startswith('"') or val in ("true", "false"):
            continue
        items = val.strip("[]").split(", ") if val.startswith("[") else [val]
        assert all(num.match(x) for x in items), line


def test_ros2_small_numbers_stay_doubles():
    """1e-05 is a string to a YAML 1.1 loader; the writer must emit 1.0e-05."""
    from fltune.stages.export.ros2 import render_ros2
    text = render_ros2({"fltune_params": 1, "controller": "x", "tiny": 1e-05, "big": 1e20, "n": 3})
    r = yaml.safe_load(text)["fltune_controller"]["ros__parameters"]
    assert r["tiny"] == 1e-05 and r["big"] == 1e20 and r["n"] == 3.0 and type(r["n"]) is float


def test_reexport_is_byte_identical_and_hash_tracks_content(tmp_path):
    from fltune.stages.export import write_exports
    p = fixture_params()
    a = write_exports(p, tmp_path / "a")
    b = write_exports(fixture_params(), tmp_path / "b")
    assert [x.relative_to(tmp_path / "a") for x in a] == [x.relative_to(tmp_path / "b") for x in b]
    assert len(a) == 7
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes(), x.name
    q = fixture_params()
    q["vbpsmc"]["kp"] = 31.0
    c = write_exports(q, tmp_path / "c", formats=("c",))
    h_a = (tmp_path / "a" / "c" / "fltune_params.h").read_text()
    h_c = c[0].read_text()
    mac = re.compile(r'#define FLTUNE_PARAMS_HASH "([0-9a-f]{16})"')
    assert mac.search(h_a).group(1) != mac.search(h_c).group(1)
    assert not re.search(r"20\d\d-\d\d-\d\d", h_a)  # no date stamps


def test_header_conventions():
    from fltune.stages.export import render_exports
    files = render_exports(fixture_params(), ("c",))
    h = files["c/fltune_params.h"]
    src = files["c/fltune_params.c"]
    assert h.count("#ifndef FLTUNE_PARAMS_H") == 1 and "#endif /* FLTUNE_PARAMS_H */" in h
    assert 'extern "C"' in h and "extern const fltune_params FLTUNE_PARAMS;" in h
    for m in ("FLTUNE_PARAMS_SCHEMA_VERSION 1", "FLTUNE_PARAMS_HASH", "FLTUNE_SOURCE_HASH", "FLTUNE_VERSION"):
        assert f"#define {m}" in h
    assert "fltune export PARAMS.yaml --format c" in h and "backward Euler" in h and "N m" in h
    float_block = src.split("#else", 1)[1]
    lits = re.findall(r"(?<![\w.])-?(?:\d+\.\d*|\.\d+)(?:e[-+]?\d+)?f?(?![\w.])", float_block)
    assert lits and all(x.endswith("f") for x in lits), [x for x in lits if not x.endswith("f")][:5]
    double_block = src.split("#else", 1)[0]
    assert not re.search(r"\d\.\d*f\b", double_block)


def _shortest_digits(x32: np.float32) -> int:
    for d in range(1, 10):
        if np.float32(float(f"{float(x32):.{d - 1}e}")) == x32:
            return d
    return 9


def test_literals_shortest_and_round_trip_through_the_compiler(tmp_path):
    from fltune.stages.export.literals import c_double_literal, c_float_literal
    rng = np.random.default_rng(7)
    xs = list(rng.standard_normal(150) * 10.0 ** rng.integers(-12, 12, 150))
    xs += [0.1, 1.0, 1000.0, 0.001, 1 / 3, 2.0 ** -20, 123456789.0, -0.0, 3.4e38, 1e-30]
    for x in xs:
        lit = c_float_literal(x)
        digits = len(re.sub(r"[^0-9]", "", lit.split("e")[0].lstrip("-0.").rstrip("f")).rstrip("0")) or 1
        if x != 0:
            assert digits <= _shortest_digits(np.float32(x)), (x, lit)
        assert float(c_double_literal(x)) == x
    if GCC is None:
        pytest.skip("gcc not installed: compiler round trip not checked (CI installs gcc)")
    body = "\n".join(f'    printf("%a %a\\n", (double){c_float_literal(x)}, {c_double_literal(x)});'
                     for x in xs)
    (tmp_path / "lit.c").write_text(f"#include <stdio.h>\nint main(void)\n{{\n{body}\n    return 0;\n}}\n")
    exe = tmp_path / "lit"
    subprocess.run([GCC, "-std=c99", "-Wall", "-Werror", "-pedantic", str(tmp_path / "lit.c"), "-o",
                    str(exe)], check=True, capture_output=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split("\n")
    for x, line in zip(xs, out):
        f_hex, d_hex = line.split()
        assert float.fromhex(f_hex) == float(np.float32(x)), (x, line)
        assert float.fromhex(d_hex) == x, (x, line)


def test_variant_switches_match_the_python_controllers():
    from fltune.control import CONTROLLER_NAMES, variant_params
    from fltune.stages.export import CONTROLLER_VARIANTS, runtime_data
    from fltune.params import ControllerParams
    assert tuple(CONTROLLER_VARIANTS) == tuple(CONTROLLER_NAMES)
    p = fixture_params()
    full = ControllerParams.from_design_dict(p)
    for name in CONTROLLER_NAMES:
        d = runtime_data(p, controller=name)
        eff = variant_params(name, full)
        assert d["strain_gain_rad_s_per_strain"] == eff.strain_gain, name
        assert d["velocity_limit_rad_s"] == eff.velocity_limit_rad_s, name
        assert d["torque_limit_nm"] == eff.torque_limit_nm, name
        assert d["deflection_mode"] == eff.deflection_mode, name
        assert d["gravity_compensation_nm"] == 1.2 and d["actuator_peak_torque_nm"] == 3.0
        assert d["control_law"] == ("pd-sat" if name == "pd-sat" else "psmc")


@pytest.mark.parametrize("edit, field", [
    (lambda p: p["vbpsmc"].pop("kp"), "vbpsmc.kp"),
    (lambda p: p.__setitem__("schema", "fltune-model/1"), "schema"),
    (lambda p: p["vbpsmc"].__setitem__("time_constant", -1.0), "vbpsmc.time_constant"),
    (lambda p: p["deflection"]["table"]["offset_rad"].pop(), "deflection.table.offset_rad"),
])
def test_bad_params_raise_one_line_input_error(edit, field):
    from fltune.errors import InputError
    from fltune.stages.export import render_exports
    p = fixture_params()
    edit(p)
    with pytest.raises(InputError) as exc:
        render_exports(p, ("yaml",), source="P.yaml")
    assert field in str(exc.value) and "P.yaml" in str(exc.value) and "\n" not in str(exc.value)


def test_cli(tmp_path):
    from click.testing import CliRunner
    from fltune.cli.export import command
    from fltune.fileio import dump_yaml
    pf = tmp_path / "PARAMS.yaml"
    pf.write_text(dump_yaml(fixture_params()))
    r = CliRunner()
    res = r.invoke(command, [str(pf)])
    assert res.exit_code == 0 and yaml.safe_load(res.stdout)["fltune_params"] == 1
    res = r.invoke(command, [str(pf), "--format", "c", "-o", str(tmp_path / "fw"), "--precision", "double",
                             "--test-vectors", str(tmp_path / "v.csv"), "--duration", "0.5",
                             "--plant", "rigid"])
    assert res.exit_code == 0, res.output
    assert sorted(x.name for x in (tmp_path / "fw").iterdir()) == [
        "fltune_controller.c", "fltune_controller.h", "fltune_params.c", "fltune_params.h"]
    assert "#define FLTUNE_REAL_DOUBLE 1" in (tmp_path / "fw" / "fltune_params.h").read_text()
    head = (tmp_path / "v.csv").read_text().splitlines()[:8]
    assert any(h.startswith("# plant: rigid joint") for h in head)
    res = r.invoke(command, [str(tmp_path / "missing.yaml"), "--format", "json"])
    assert res.exit_code == 2 and "missing.yaml" in res.output and "Traceback" not in res.output
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: fltune-params/1\nsample_rate_hz: 1000\n")
    out = tmp_path / "never.json"
    res = r.invoke(command, [str(bad), "--format", "json", "-o", str(out)])
    assert res.exit_code == 2 and not out.exists()
