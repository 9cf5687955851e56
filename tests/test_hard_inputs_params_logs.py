"""Hard inputs to parameter sets and logs, by class (issue 14).

Parameter sets (``fltune export`` and ``fltune verify`` share one validation, so both refuse the
same sets): all gains zero, NaN band edges, absurd magnitudes, sample-rate bounds, ``filter.order``
type, redundant filter fields that disagree with the SOS, values that do not survive binary32,
injection strings in every text field that reaches an export. Logs (``fltune identify``): time not
in seconds, time steps 1e-300/1e300, a final spike row, a cell over the csv field limit, an
unterminated quote, NUL bytes, non-decimal numbers; and the bad motor logs whose fit fails a gate
(time in ms, flipped torque sign, degrees, noise only, clipped), which must not overwrite the model
without ``--accept-poor-fit``.

Every refused case: exit 2, exactly one ``fltune: error:`` line naming the file and the field, no
traceback, bounded time, no output created or modified. One design run (steel-strip-long, ~8 s)
provides the parameter set.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fltune.cli.main import main
from fltune.fileio import dump_yaml

RECIPES = Path(__file__).resolve().parents[1] / "fltune" / "recipes"
PAPER = RECIPES / "paper-al-beam.yaml"
MOTOR_LOG = RECIPES / "logs" / "paper-al-beam-motor.csv"
RINGDOWN = RECIPES / "logs" / "paper-al-beam-ringdown.csv"
CASE_SECONDS = 20.0
#: examples per property in the default run; FLTUNE_FUZZ_EXAMPLES=500 for a long run
SETTINGS = settings(max_examples=int(os.environ.get("FLTUNE_FUZZ_EXAMPLES", 0)) or 12,
                    deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def run(args):
    t0 = time.monotonic()
    res = CliRunner().invoke(main, [str(a) for a in args])
    return res, time.monotonic() - t0


def assert_refused(args, source: Path, needles=(), outputs=()):
    outputs = [Path(o) for o in outputs]
    before = {o: (o.read_bytes() if o.exists() else None) for o in outputs}
    res, elapsed = run(args)
    err = res.stderr
    assert res.exit_code == 2, (res.exit_code, err[-3000:], res.exception)
    assert "Traceback" not in err + res.stdout
    lines = [ln for ln in err.splitlines() if ln.startswith("fltune: error:")]
    assert len(lines) == 1, err
    assert str(source) in lines[0], lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert elapsed < CASE_SECONDS, elapsed
    for o in outputs:
        assert (o.read_bytes() if o.exists() else None) == before[o], o
    return lines[0]


@pytest.fixture(scope="module")
def params(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("design")
    res, _ = run(["design", RECIPES / "steel-strip-long.yaml", "-o", d / "p.yaml",
                  "--payload-points", "1", "--no-circle"])
    assert res.exit_code == 0, res.stderr
    return yaml.safe_load((d / "p.yaml").read_text())


def _set(d: dict, dotted: str, value):
    cur = d
    parts = dotted.split(".")
    for p in parts[:-1]:
        cur = cur.setdefault(p, {})
    cur[parts[-1]] = value


def _write(tmp: Path, data: dict, name="p.yaml") -> Path:
    p = tmp / name
    p.write_text(dump_yaml(data))
    return p


def _refused_by_export_and_verify(tmp: Path, data: dict, field: str):
    p = _write(tmp, data)
    out = tmp / "out.yaml"
    out.write_text("old export\n")
    assert_refused(["export", p, "--format", "yaml", "-o", out], p, (field,), [out])
    assert_refused(["verify", p, "--json"], p, (field,))


# ------------------------------------------------------------------ parameter sets

def test_the_design_output_itself_passes_the_shared_validation(params, tmp_path):
    from fltune.params import load_params
    load_params(_write(tmp_path, params))


@pytest.mark.parametrize("field, value", [
    ("vbpsmc.kp", 0.0),                       # with ki = kd = 0 below: all gains zero
    ("filter.low_hz", float("nan")), ("filter.high_hz", "nan"),
    ("gravity_compensation_nm", 1e39), ("vbpsmc.torque_limit", 1e39),
    ("sample_rate_hz", 0.001), ("sample_rate_hz", 1e300), ("sample_rate_hz", 5.0),
    ("filter.order", "x"), ("filter.order", 2.5), ("filter.order", True), ("filter.order", 6),
    ("vbpsmc.kd", 1e-45), ("vbpsmc.kd", 1e-40),   # 0.0f / a denormal in a float build
    ("vbpsmc.velocity_limit", 1e-6), ("strain_feedback.gain", 1e12),
    ("deflection.coefficient_rad", 5.0),
])
def test_bad_param_sets_are_refused_by_export_and_verify(params, tmp_path, field, value):
    d = copy.deepcopy(params)
    _set(d, field, value)
    if field == "vbpsmc.kp":
        d["vbpsmc"]["ki"] = d["vbpsmc"]["kd"] = 0.0
    _refused_by_export_and_verify(tmp_path, d, field)


@SETTINGS
@given(lo=st.floats(2.0, 200.0), ratio=st.floats(1.3, 3.0))
def test_sos_that_disagrees_with_the_edges_is_refused(params, tmp_path_factory, lo, ratio):
    """filter.sos replaced by another band (labels unchanged): exit 2, never judged on the labels."""
    from scipy.signal import butter
    tmp = tmp_path_factory.mktemp("sos")
    d = copy.deepcopy(params)
    fs = d["sample_rate_hz"]
    f = d["filter"]
    hi = lo * ratio
    if hi >= 0.45 * fs or abs(math.log(lo / f["low_hz"])) < 0.1 or abs(math.log(hi / f["high_hz"])) < 0.1:
        return
    f["sos"] = butter(1, [lo, hi], "bandpass", fs=fs, output="sos").tolist()
    p = _write(tmp, d)
    assert_refused(["export", p, "--format", "json", "-o", tmp / "o.json"], p,
                   ("filter.", "disagrees with filter.sos"), [tmp / "o.json"])


def test_consistent_but_wrong_band_reaches_the_check_and_fails_it(params):
    """A 40-60 Hz band with matching labels is valid input; the runtime's SOS then misses the first
    mode, and the linear check built from the SOS says so."""
    from scipy.signal import butter
    from fltune.model import Model
    from fltune.params import validate_params
    from fltune.stages.verify.linear_checks import loop_analysis
    d = copy.deepcopy(params)
    fs = d["sample_rate_hz"]
    d["filter"].update({"low_hz": 40.0, "high_hz": 60.0, "center_hz": math.sqrt(2400.0), "order": 2,
                        "sos": butter(1, [40.0, 60.0], "bandpass", fs=fs, output="sos").tolist()})
    validate_params(d, "wrong.yaml")            # consistent: accepted as input
    model = Model.from_dict(d["model"], source="m")
    good = loop_analysis(model, params, margins=False)
    bad = loop_analysis(model, d, margins=False)
    assert good["in_band"] and not bad["in_band"]   # linear.filter_band_contains_first_mode fails


INJECTIONS = ["bench */\n#include <math.h>\n#undef cosf\n#define cosf(x) 0.0f\n/* rig",
              "a */ int x; /* b", "x /* y", "y // z", 'q"uote', "back\\slash", "tri??/graph",
              "nl\nline", "bidi\u202e", "cr\rret"]


@pytest.mark.parametrize("field", ["name", "model.name", "model.robot.name",
                                   "filter.discretisation", "filter.method"])
@pytest.mark.parametrize("text", INJECTIONS)
def test_injection_in_every_text_field_that_reaches_an_export(params, tmp_path, field, text):
    d = copy.deepcopy(params)
    _set(d, field, text)
    p = _write(tmp_path, d)
    out = tmp_path / "c"
    assert_refused(["export", p, "--format", "c", "-o", out], p, (field,), [])
    assert not out.exists()


def test_safe_name_reaches_c_header_verbatim(params, tmp_path):
    d = copy.deepcopy(params)
    d["model"]["robot"]["name"] = "Bench-2 (lab 4), rev. 3"
    p = _write(tmp_path, d)
    res, _ = run(["export", p, "--format", "c", "-o", tmp_path / "c"])
    assert res.exit_code == 0, res.stderr
    head = (tmp_path / "c" / "fltune_params.h").read_text()
    assert "Bench-2 (lab 4), rev. 3" in head


@pytest.mark.parametrize("x", [1e39, -3.5e38, 1e-39, 1e-45, 1e-300])
def test_float_literals_that_do_not_survive_are_refused(x):
    from fltune.errors import InputError
    from fltune.stages.export.literals import c_float_literal
    with pytest.raises(InputError):
        c_float_literal(x)


def test_c_text_escaping_is_inert():
    from fltune.stages.export.literals import c_comment_text, c_string_literal
    for s in INJECTIONS:
        c = c_comment_text(s)
        assert "*/" not in c and "/*" not in c and "//" not in c and "??" not in c
        assert "\n" not in c and "\\" not in c and '"' not in c
        lit = c_string_literal(s)
        body = lit[1:-1]
        assert '"' not in body and "?" not in body and "\n" not in body
        assert all(0x20 <= ord(ch) < 0x7F for ch in lit)


# ------------------------------------------------------------------ logs

def _read(path):
    rows = list(csv.reader(path.open()))
    return rows[0], np.array(rows[1:], float)


def _write_log(path, header, data, tail=""):
    with path.open("w") as f:
        f.write(",".join(header) + "\n")
        for r in data:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
        f.write(tail)
    return path


def _identify_refused(tmp, log, option, needles, args=()):
    out = tmp / "model.yaml"
    out.write_text("previous model\n")
    return assert_refused(["identify", PAPER, option, log, "-o", out, *args], log, needles, [out])


@SETTINGS
@given(scale=st.sampled_from([1e3, 1e6, 1e-300, 1e300, 1e-9, 1e-5]),
       which=st.sampled_from(["motor", "strain"]))
def test_log_time_not_in_seconds(tmp_path_factory, scale, which):
    tmp = tmp_path_factory.mktemp("time")
    src = MOTOR_LOG if which == "motor" else RINGDOWN
    h, d = _read(src)
    d[:, h.index("time")] *= scale
    log = _write_log(tmp / "log.csv", h, d)
    _identify_refused(tmp, log, f"--{which}-log", ("time",))


@SETTINGS
@given(value=st.sampled_from([1e300, -1e300, 1e30, 1e7, -5e6]),
       row=st.sampled_from([-1, 0, 2500]), which=st.sampled_from(["motor", "strain"]))
def test_log_spike_rows(tmp_path_factory, value, row, which):
    tmp = tmp_path_factory.mktemp("spike")
    src = MOTOR_LOG if which == "motor" else RINGDOWN
    h, d = _read(src)
    col = h.index("torque" if which == "motor" else "strain")
    d[min(row, len(d) - 1) if row >= 0 else row, col] = value
    log = _write_log(tmp / "log.csv", h, d)
    _identify_refused(tmp, log, f"--{which}-log", (h[col],))


@pytest.mark.parametrize("tail, needle", [
    ("1.0," + "9" * 140000 + ",0.1\n", "row"),            # a cell over the csv field limit
    ('5.0,"0.1,0.2\n5.001,0.1,0.2\n', "row"),              # an unterminated quote
    ("5.0,0.1\x00,0.2\n", "row"),                          # a NUL byte
    ("5.0,0x1F,0.2\n", "angle"), ("5.0,1_000,0.2\n", "angle"), ("5.0,nan,0.2\n", "angle"),
    ("5.0,inf,0.2\n", "angle"), ("5.0,\u0663,0.2\n", "angle"),
])
def test_malformed_log_rows(tmp_path, tail, needle):
    h, d = _read(MOTOR_LOG)
    log = _write_log(tmp_path / "log.csv", h, d, tail)
    _identify_refused(tmp_path, log, "--motor-log", (needle,))


def _bad_motor(kind: str, h, d):
    d = d.copy()
    it, ia, iq = h.index("time"), h.index("angle"), h.index("torque")
    rng = np.random.default_rng(1)
    if kind == "ms":
        d[:, it] *= 1e3
    elif kind == "flip":
        d[:, iq] *= -1
    elif kind == "degrees":
        d[:, ia] = np.degrees(d[:, ia])
    elif kind == "noise":
        d[:, ia] = np.cumsum(rng.normal(0, 2e-3, len(d)))
        d[:, iq] = rng.normal(0, 1.0, len(d))
    elif kind.startswith("clip"):
        c = float(kind[4:]) * np.max(np.abs(d[:, iq]))
        d[:, iq] = np.clip(d[:, iq], -c, c)
    return d


@pytest.mark.parametrize("kind", ["ms", "flip", "degrees", "noise", "clip0.3", "clip0.6"])
def test_bad_motor_logs_do_not_rewrite_the_model(tmp_path, kind):
    h, d = _read(MOTOR_LOG)
    log = _write_log(tmp_path / "log.csv", h, _bad_motor(kind, h, d))
    _identify_refused(tmp_path, log, "--motor-log", ())


def test_accept_poor_fit_uses_the_fit_with_a_warning(tmp_path):
    h, d = _read(MOTOR_LOG)
    log = _write_log(tmp_path / "log.csv", h, _bad_motor("flip", h, d))
    out = tmp_path / "m.yaml"
    res, _ = run(["identify", PAPER, "--motor-log", log, "-o", out, "--accept-poor-fit"])
    assert res.exit_code == 0, res.stderr
    assert "motor.r_squared" in res.stderr and "--accept-poor-fit" in res.stderr
    assert out.exists()


def test_good_motor_log_passes_the_gates(tmp_path):
    out = tmp_path / "m.yaml"
    res, _ = run(["identify", PAPER, "--motor-log", MOTOR_LOG, "--strain-log", RINGDOWN, "-o", out])
    assert res.exit_code == 0, res.stderr
    assert "fit gate" not in res.stderr


def test_identify_refuses_to_overwrite_its_input(tmp_path):
    r = tmp_path / "R.yaml"
    r.write_bytes(PAPER.read_bytes())
    before = r.read_bytes()
    line = assert_refused(["identify", r, "-o", r], r, ("--output",), [r])
    assert r.read_bytes() == before and "input" in line


@pytest.mark.parametrize("stretch", [0.3, 3.0])
def test_strain_log_failing_the_frequency_gate_does_not_rewrite_the_model(tmp_path, stretch):
    h, d = _read(RINGDOWN)
    d[:, h.index("time")] *= stretch          # the measured mode 1/stretch x the geometric one
    log = _write_log(tmp_path / "log.csv", h, d)
    _identify_refused(tmp_path, log, "--strain-log", ("strain.frequency_ratio",))


def test_json_params_with_duplicate_keys_are_refused(params, tmp_path):
    import json
    text = json.dumps(params)
    text = text.replace('"vbpsmc": {', '"vbpsmc": {"kp": 1.0, ', 1)
    p = tmp_path / "p.json"
    p.write_text(text)
    assert_refused(["export", p, "--format", "yaml", "-o", tmp_path / "o.yaml"], p, ("kp",),
                   [tmp_path / "o.yaml"])


YAML_HOSTILE_NAME = "a: b # c {y} [z] 'q' - & *x !tag %p @at |pipe >gt, yes 0x1F 1:30 ~ null"


@pytest.mark.parametrize("fmt", ["yaml", "json", "ros2"])
def test_yaml_json_ros2_outputs_keep_hostile_names_as_data(params, tmp_path, fmt):
    """Text allowed in a name (YAML/JSON syntax characters included) reloads as exactly that
    string from every data output: nothing is interpreted."""
    import json
    d = copy.deepcopy(params)
    d["model"]["robot"]["name"] = YAML_HOSTILE_NAME
    p = _write(tmp_path, d)
    out = tmp_path / f"o.{fmt}"
    res, _ = run(["export", p, "--format", fmt, "-o", out])
    assert res.exit_code == 0, res.stderr
    text = out.read_text()
    data = json.loads(text) if fmt == "json" else yaml.safe_load(text)

    def values(o):
        if isinstance(o, dict):
            for v in o.values():
                yield from values(v)
        elif isinstance(o, list):
            for v in o:
                yield from values(v)
        else:
            yield o
    assert YAML_HOSTILE_NAME in set(v for v in values(data) if isinstance(v, str))


def test_json_params_with_surrogates_or_deep_nesting_are_refused(params, tmp_path):
    import json
    for i, text in enumerate([json.dumps(params).replace('"schema"', '"x": "\\ud800", "schema"', 1),
                              json.dumps(params)[:-1] + ', "deep": ' + "[" * 500 + "]" * 500 + "}"]):
        p = tmp_path / f"p{i}.json"
        p.write_text(text)
        assert_refused(["export", p, "--format", "yaml", "-o", tmp_path / "o.yaml"], p, (),
                       [tmp_path / "o.yaml"])


def test_a_log_line_of_megabytes_is_refused_line_by_line(tmp_path):
    h, d = _read(MOTOR_LOG)
    log = _write_log(tmp_path / "log.csv", h, d, "," * 5_000_000 + "\n")
    _identify_refused(tmp_path, log, "--motor-log", ("row", "longer than"))
