"""Bad input to ``fltune identify``, ``fltune design`` and ``fltune simulate`` (QA regression tests).

Every case must end with exit code 2, one line ``fltune: error: FILE: field: what was expected, got
VALUE`` on stderr naming the file and/or the field, no traceback, and no output file at all (not
even a partial one). Budget ~40 s: design is run to completion only on the cheapest recipe.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "recipes" / "paper-al-beam.yaml"
CHEAP = REPO / "recipes" / "steel-strip-long.yaml"      # gravity-free: the fastest design
RINGDOWN = REPO / "recipes" / "logs" / "paper-al-beam-ringdown.csv"


def _invoke(args):
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_bad(args, outputs, *needles):
    """Exit 2, one ``fltune: error:`` line containing every needle, no traceback, no outputs."""
    for p in outputs:
        assert not Path(p).exists()
    res = _invoke(args)
    text = res.stderr + res.stdout
    assert res.exit_code == 2, text
    assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit), \
        repr(res.exception)
    assert "Traceback" not in text
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith("fltune: error: ")
    for n in needles:
        assert str(n) in lines[0], (n, lines[0])
    for p in outputs:
        p = Path(p)
        assert not p.exists(), f"{p} was written"
        if p.parent.is_dir():
            assert not [q for q in p.parent.iterdir() if q.name.startswith(f".{p.name}.")], \
                "temporary file left behind"
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Model files (built through the library, not the CLI under test) and broken variants."""
    from fltune.fileio import dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot

    d = tmp_path_factory.mktemp("bad")
    paper = build_model(load_robot(PAPER)).to_dict()
    cheap = build_model(load_robot(CHEAP)).to_dict()
    (d / "model.yaml").write_text(dump_yaml(paper))
    (d / "cheap-model.yaml").write_text(dump_yaml(cheap))

    def variant(name, edit, base=paper):
        m = copy.deepcopy(base)
        edit(m)
        (d / name).write_text(dump_yaml(m))

    variant("tampered.yaml", lambda m: m["robot"]["link"].update(length=0.6))
    variant("wrong-schema.yaml", lambda m: m.update(schema="fltune-model/9"))
    variant("no-schema.yaml", lambda m: m.pop("schema"))
    variant("nan-mode.yaml", lambda m: m["modes"][0].update(frequency_hz=float("nan")))
    variant("text-mode.yaml", lambda m: m["modes"][1].update(strain_per_modal_coordinate="big"))
    variant("neg-damping.yaml", lambda m: m["modes"][0].update(damping_ratio=-0.01))
    variant("edited-freq.yaml", lambda m: m["modes"][0].update(frequency_hz=6.2))
    variant("bad-coeffs.yaml", lambda m: m["modes"][0].update(coefficients=[1, "x", 2, 3]))
    variant("zero-inertia.yaml", lambda m: m["rigid"].update(inertia_kg_m2=0.0))
    variant("bad-human-band.yaml", lambda m: m["robot"]["requirements"].update(human_band_hz="x"),
            base=cheap)
    (d / "params.yaml").write_text(dump_yaml({"schema": "fltune-params/1", "model": paper}))
    (d / "empty.yaml").write_text("")
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "invalid.yaml").write_text("link: [1, 2\n  x: : :\n")
    (d / "adir").mkdir()
    lines = RINGDOWN.read_text().splitlines()
    (d / "nocol.csv").write_text("\n".join(["time,volts"] + lines[1:]))
    nan = list(lines)
    nan[100] = nan[100].split(",")[0] + ",nan"
    (d / "nan.csv").write_text("\n".join(nan))
    swapped = list(lines)
    swapped[50], swapped[51] = swapped[51], swapped[50]
    (d / "nonmono.csv").write_text("\n".join(swapped))
    (d / "short.csv").write_text("\n".join(lines[:6]))
    comma = list(lines)
    comma[100] = comma[100].replace(".", ",")      # a decimal comma shifts the columns
    (d / "comma.csv").write_text("\n".join(comma))
    return d


# ---------------------------------------------------------------------------------------------
# files that are not what the command expects
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("cmd", ["identify", "design", "simulate"])
@pytest.mark.parametrize("name, needle", [
    ("missing.yaml", "file not found"),
    ("empty.yaml", "YAML mapping"),
    ("list.yaml", "got list"),
    ("invalid.yaml", "not valid YAML at line 2"),
])
def test_unreadable_files(files, tmp_path, cmd, name, needle):
    out = tmp_path / "out.yaml"
    extra = ["--log", "strain"] if cmd == "simulate" else []
    assert_bad([cmd, files / name, "-o", out, *extra], [out], name, needle)


@pytest.mark.parametrize("name, needle", [("model.yaml", "'fltune-model/1'"),
                                          ("params.yaml", "'fltune-params/1'"),
                                          ("no-schema.yaml", "schema")])
def test_identify_rejects_model_and_params_files(files, tmp_path, name, needle):
    out = tmp_path / "m.yaml"
    line = assert_bad(["identify", files / name, "-o", out], [out], name, "schema:", needle)
    assert "robot" in line


@pytest.mark.parametrize("cmd", ["design", "simulate"])
@pytest.mark.parametrize("name, field, needle", [
    ("tampered.yaml", "input_hash", "re-run fltune identify"),
    ("wrong-schema.yaml", "schema", "'fltune-model/9'"),
    ("no-schema.yaml", "schema", "fltune-model/1"),
    ("params.yaml", "schema", "'fltune-params/1'"),
    ("nan-mode.yaml", "modes[0].frequency_hz", "finite"),
    ("text-mode.yaml", "modes[1].strain_per_modal_coordinate", "'big'"),
    ("neg-damping.yaml", "modes[0].damping_ratio", "-0.01"),
    ("edited-freq.yaml", "modes[0].frequency_hz", "omega_rad_s / (2 pi)"),
    ("bad-coeffs.yaml", "modes[0].coefficients", "numbers"),
    ("zero-inertia.yaml", "rigid.inertia_kg_m2", "positive"),
])
def test_bad_model_files(files, tmp_path, cmd, name, field, needle):
    out = tmp_path / "out.yaml"
    extra = ["--log", "strain"] if cmd == "simulate" else []
    assert_bad([cmd, files / name, "-o", out, *extra], [out], name, f"{field}:", needle)


# ---------------------------------------------------------------------------------------------
# unwritable outputs
# ---------------------------------------------------------------------------------------------

def test_identify_unwritable_output(files):
    out = files / "empty.yaml" / "m.yaml"          # parent is a regular file
    assert_bad(["identify", PAPER, "-o", out], [out], "--output", "cannot write")


def test_design_unwritable_output(files):
    out = files / "list.yaml" / "p.yaml"
    assert_bad(["design", files / "cheap-model.yaml", "-o", out], [out], "--output", "cannot write")


def test_simulate_unwritable_truth_leaves_no_log(files, tmp_path):
    out = tmp_path / "log.csv"
    truth = files / "empty.yaml" / "t.yaml"
    assert_bad(["simulate", PAPER, "--log", "strain", "-o", out, "--truth", truth], [out, truth],
               "--truth", "cannot write")


# ---------------------------------------------------------------------------------------------
# measured logs
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, field, needle", [
    ("missing.csv", "", "file not found"),
    ("nocol.csv", "strain:", "missing column"),
    ("nan.csv", "strain:", "line 101"),
    ("nonmono.csv", "time:", "got 0.049 after 0.05 at line 52"),
    ("short.csv", "time:", "at least 100"),
    ("comma.csv", "row:", "decimal comma"),
])
def test_identify_bad_strain_log(files, tmp_path, name, field, needle):
    out = tmp_path / "m.yaml"
    assert_bad(["identify", PAPER, "--strain-log", files / name, "-o", out], [out], name, field,
               needle)


# ---------------------------------------------------------------------------------------------
# options
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("opts, field, needle", [
    (["--filter-order", "40"], "--filter-order", "2..8"),
    (["--band-ratio", "1"], "--band-ratio", "> 1"),
    (["--band-ratio", "nan"], "--band-ratio", "nan"),
    (["--human-band-hz", "0"], "--human-band-hz", "positive"),
    (["--human-band-hz", "nan"], "--human-band-hz", "nan"),
    (["--damping-floor", "2"], "--damping-floor", "[0, 1)"),
    (["--vc-fraction", "nan"], "--vc-fraction", "(0, 1]"),
    (["--modes", "0"], "--modes", "between 1 and 3"),
    (["--modes", "11"], "--modes", "between 1 and 3"),
])
def test_design_bad_options(files, tmp_path, opts, field, needle):
    out = tmp_path / "p.yaml"
    assert_bad(["design", files / "model.yaml", "-o", out, *opts], [out], f"{field}:", needle)


def test_design_bad_requirement_in_robot(files, tmp_path):
    out = tmp_path / "p.yaml"
    assert_bad(["design", files / "bad-human-band.yaml", "-o", out], [out],
               "requirements.human_band_hz:", "'x'")


@pytest.mark.parametrize("opts, field, needle", [
    (["--log", "strain", "--sample-rate", "nan"], "--sample-rate", "finite"),
    (["--log", "strain", "--sample-rate", "5"], "--sample-rate", "twice the first mode"),
    (["--log", "strain", "--amplitude", "nan"], "--amplitude", "finite"),
    (["--log", "strain", "--amplitude", "0"], "--amplitude", "(0, 0.01]"),
    (["--log", "strain", "--offset", "inf"], "--offset", "finite"),
    (["--log", "strain", "--drift", "nan"], "--drift", "finite"),
    (["--log", "strain", "--snr-db", "nan"], "--snr-db", "finite"),
    (["--log", "strain", "--duration", "nan"], "--duration", "finite"),
    (["--log", "strain", "--t-event", "9"], "--t-event", "inside the log"),
    (["--log", "strain", "--duration", "600", "--sample-rate", "1e5"], "--sample-rate", "rows"),
    (["--log", "motor", "--torque-amplitude", "1e6"], "--torque-amplitude", "peak_torque"),
    (["--log", "motor", "--torque-amplitude", "-1"], "--torque-amplitude", "peak_torque"),
    (["--log", "motor", "--band", "0.3", "900"], "--band", "sample rate / 2"),
    (["--log", "motor", "--band", "0.3", "inf"], "--band", "finite"),
])
def test_simulate_bad_options(tmp_path, opts, field, needle):
    out = tmp_path / "log.csv"
    assert_bad(["simulate", PAPER, "-o", out, *opts], [out], f"{field}:", needle)


@pytest.mark.parametrize("args, option", [
    (["identify", PAPER, "--modes", "0"], "--modes"),
    (["identify", PAPER, "--modes", "11"], "--modes"),
    (["identify", PAPER, "--modes", "-1"], "--modes"),
    (["identify", PAPER, "--modes", "x"], "--modes"),
    (["design", PAPER, "--modes", "x"], "--modes"),
    (["simulate", PAPER, "--log", "strain", "--seed", "-1"], "--seed"),
    (["simulate", PAPER, "--log", "strain", "--sample-rate", "inf"], "--sample-rate"),
])
def test_option_parsing_errors(tmp_path, args, option):
    """click's own usage errors: exit 2, the option named, no traceback, no output file.

    (These print click's usage block, not the one-line format; see the QA report.)
    """
    out = tmp_path / "out"
    res = _invoke([*args, "-o", out])
    assert res.exit_code == 2
    assert "Traceback" not in res.stderr + res.stdout
    assert option in res.stderr
    assert not out.exists()


def test_directory_instead_of_file(files, tmp_path):
    out = tmp_path / "m.yaml"
    for cmd in ("identify", "design"):
        res = _invoke([cmd, files / "adir", "-o", out])
        assert res.exit_code == 2 and "is a directory" in res.stderr
        assert "Traceback" not in res.stderr
        assert not out.exists()


def _robot_variant(tmp_path, name, edit):
    d = yaml.safe_load(PAPER.read_text())
    edit(d)
    f = tmp_path / name
    f.write_text(yaml.safe_dump(d))
    return f


def test_identify_absurd_sample_rate(tmp_path):
    f = _robot_variant(tmp_path, "fast.yaml", lambda d: d["controller"].update(sample_rate=1e308))
    out = tmp_path / "m.yaml"
    assert_bad(["identify", f, "-o", out], [out], "fast.yaml", "controller.sample_rate:", "100000")


def test_design_gauge_near_the_tip_succeeds(tmp_path):
    """x_s = 0.49 m of 0.5 m: ||G|| ~ 2e-6. The small-gain SDP used to end in 'optimal_inaccurate'
    (exit 2); now it is solved and agrees with the sweep, and the gauge warning is given."""
    f = _robot_variant(tmp_path, "tip.yaml", lambda d: d["strain_gauge"].update(position=0.49))
    out = tmp_path / "p.yaml"
    res = _invoke(["design", f, "-o", out])
    assert res.exit_code == 0, res.stderr
    p = yaml.safe_load(out.read_text())
    assert 0 < p["strain_feedback"]["small_gain_bound"] < float("inf")
    for row in p["certificates"]["small_gain"]:          # SDP vs dense sweep, every payload
        for part in ("continuous", "discrete"):
            assert row[part]["norm_bp_g"]["relative_difference"] < 1e-3
    assert "curvature node" in res.stderr


def test_design_unlimited_actuator_writes_no_nan(tmp_path):
    """pinned-hub-explicit has peak_torque = max_speed = V = .inf: the headrooms are inf, not
    inf - inf = NaN (a NaN in a parameter file is a silent nonsense number)."""
    out = tmp_path / "p.yaml"
    res = _invoke(["design", REPO / "recipes" / "pinned-hub-explicit.yaml", "-o", out])
    assert res.exit_code == 0, res.stderr
    p = yaml.safe_load(out.read_text())
    assert p["checks"]["velocity_headroom_rad_s"] == float("inf")
    assert p["checks"]["torque_headroom_nm"] == float("inf")
    assert ".nan" not in out.read_text()


# --- unwritable outputs of the long-running commands: exit 2, one line, before any work ---------

@pytest.mark.parametrize("args", [
    ["tune", "--out", "/proc/fltune-out"],
    ["verify", "PARAMS", "--report", "/proc/fltune-report"],
    ["export", "PARAMS", "--format", "yaml", "-o", "/proc/fltune.yaml"],
])
def test_unwritable_output_of_tune_verify_export(args, tmp_path):
    from click.testing import CliRunner

    from fltune.cli.main import main

    if "PARAMS" in args:  # a valid parameter set (quick design), so that only the output is bad
        res = CliRunner().invoke(main, ["design", str(PAPER), "--no-circle", "--payload-points", "1",
                                        "-o", str(tmp_path / "p.yaml")])
        assert res.exit_code == 0, res.output
        params = tmp_path / "p.yaml"
        args = [str(params) if a == "PARAMS" else a for a in args]
    res = CliRunner().invoke(main, args)
    text = res.output
    assert res.exit_code == 2, text
    assert "Traceback" not in text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fltune: error: /proc/fltune"), lines
