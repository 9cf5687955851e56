"""Hard inputs to the robot file, by class (issue 14): every case is exit 2 with exactly one
``fltune: error:`` line naming the file and the field, no traceback, bounded time, and the output
file neither created nor modified.

Classes: nesting depth, alias bombs, self-referencing aliases, huge integers, lone surrogates,
absurd magnitudes per numeric field (the ranges table), duplicate keys at any level, case-sensitive
unit prefixes, YAML 1.1 number forms, injection strings in the name. In-process (click's CliRunner);
each case fails at load time, so the module runs in a few seconds.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fltune.cli.main import main
from fltune.limits import ROBOT_RANGES

RECIPES = Path(__file__).resolve().parents[1] / "fltune" / "recipes"
PAPER = RECIPES / "paper-al-beam.yaml"
BASE = yaml.safe_load(PAPER.read_text())
CASE_SECONDS = 10.0
#: examples per property in the default run; FLTUNE_FUZZ_EXAMPLES=500 for a long run
SETTINGS = settings(max_examples=int(os.environ.get("FLTUNE_FUZZ_EXAMPLES", 0)) or 15,
                    deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def _scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return ".inf" if v == math.inf else ("-.inf" if v == -math.inf else repr(v))
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise TypeError(v)


def emit(d: dict, indent: int = 0, path: str = "", raw: dict | None = None,
         dup: tuple[str, str, str] | None = None) -> list[str]:
    """Block YAML of ``d``; ``raw`` maps dotted paths to literal YAML text for their value;
    ``dup = (mapping path, key, literal)`` appends a duplicate key to that mapping."""
    raw = raw or {}
    out = []
    for k, v in d.items():
        p = f"{path}.{k}" if path else k
        pad = " " * indent
        if p in raw:
            out.append(f"{pad}{k}: {raw[p]}")
        elif isinstance(v, dict):
            out.append(f"{pad}{k}:")
            out += emit(v, indent + 2, p, raw, dup)
        else:
            out.append(f"{pad}{k}: {_scalar(v)}")
    for p, lit in raw.items():     # raw values of keys the base does not have are added
        parent, _, key = p.rpartition(".")
        if parent == path and key not in d:
            out.append(f"{' ' * indent}{key}: {lit}")
    if dup is not None and dup[0] == path:
        out.append(f"{' ' * indent}{dup[1]}: {dup[2]}")
    return out


def text_of(raw=None, dup=None, base=None) -> str:
    return "\n".join(emit(base or BASE, raw=raw, dup=dup)) + "\n"


def _mappings(d, path=""):
    out = [(path, d)]
    for k, v in d.items():
        if isinstance(v, dict):
            out += _mappings(v, f"{path}.{k}" if path else k)
    return out


MAPPINGS = [(p, m) for p, m in _mappings(BASE) if m]


def _get(d, dotted):
    cur = d
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


NUMERIC_PATHS = sorted(p for p in ROBOT_RANGES if isinstance(_get(BASE, p), (int, float))
                       and not isinstance(_get(BASE, p), bool))
LEAF_PATHS = sorted({f"{p}.{k}" if p else k for p, m in MAPPINGS for k, v in m.items()
                     if not isinstance(v, dict)})


def assert_refused(tmp_path: Path, text: str, *needles: str, args=(), keep_existing=True):
    """identify on ``text``: exit 2, one error line with the file and every needle, no traceback,
    bounded time, and an existing output file left byte-identical."""
    robot = tmp_path / "robot.yaml"
    robot.write_text(text, encoding="utf-8", errors="surrogatepass")
    out = tmp_path / "model.yaml"
    if keep_existing:
        out.write_text("previous model\n")
    before = out.read_bytes() if out.exists() else None
    t0 = time.monotonic()
    res = CliRunner().invoke(main, ["identify", str(robot), "-o", str(out), *args])
    elapsed = time.monotonic() - t0
    err = res.stderr
    assert res.exit_code == 2, (res.exit_code, err[-2000:], res.exception)
    assert "Traceback" not in err + res.stdout
    lines = [ln for ln in err.splitlines() if ln.startswith("fltune: error:")]
    assert len(lines) == 1, err
    assert str(robot) in lines[0], lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert elapsed < CASE_SECONDS, elapsed
    assert (out.read_bytes() if out.exists() else None) == before
    return lines[0]


# ------------------------------------------------------------------ structure

@SETTINGS
@given(depth=st.integers(65, 700), where=st.sampled_from(LEAF_PATHS), flow=st.booleans())
def test_deep_nesting_anywhere(tmp_path_factory, depth, where, flow):
    tmp = tmp_path_factory.mktemp("deep")
    if flow:
        lit = "[" * depth + "1" + "]" * depth
    else:
        lit = "{" + "".join("a: {" for _ in range(depth - 1)) + "a: 1" + "}" * depth
    assert_refused(tmp, text_of(raw={where: lit}), "deeper than", f"{where}")


@SETTINGS
@given(width=st.integers(6, 10), levels=st.integers(7, 9))
def test_alias_bomb_is_refused_before_expansion(tmp_path_factory, width, levels):
    tmp = tmp_path_factory.mktemp("bomb")
    names = [f"l{i}" for i in range(levels + 1)]
    lines = [f"{names[0]}: &{names[0]} [" + ", ".join(["x"] * width) + "]"]
    for a, b in zip(names, names[1:]):
        lines.append(f"{b}: &{b} [" + ", ".join([f"*{a}"] * width) + "]")
    # the bomb replaces the recipe's requirements mapping
    text = text_of(base={k: v for k, v in BASE.items() if k != "requirements"}) + \
        "requirements:\n" + "".join(f"  {ln}\n" for ln in lines)
    assert width ** levels > 200_000  # every drawn case expands beyond the limit
    assert_refused(tmp, text, "alias")


@SETTINGS
@given(where=st.sampled_from(["requirements", "requirements.loop", "link.section",
                              "joint.range"]), kind=st.sampled_from(["seq", "map"]))
def test_self_referencing_alias(tmp_path_factory, where, kind):
    tmp = tmp_path_factory.mktemp("selfref")
    lit = "&a [*a]" if kind == "seq" else "&a {x: *a}"
    base = dict(BASE)
    if where == "requirements.loop":
        base = {**BASE, "requirements": {**BASE["requirements"], "loop": 0}}
    assert_refused(tmp, text_of(raw={where: lit}, base=base), "self-referencing")


@SETTINGS
@given(where=st.sampled_from(NUMERIC_PATHS + ["joint.encoder_counts"]),
       digits=st.integers(310, 6000))
def test_huge_integers(tmp_path_factory, where, digits):
    tmp = tmp_path_factory.mktemp("hugeint")
    assert_refused(tmp, text_of(raw={where: "9" * digits}), where)


@SETTINGS
@given(where=st.sampled_from(["name", "description"]), code=st.integers(0xD800, 0xDFFF))
def test_lone_surrogates(tmp_path_factory, where, code):
    tmp = tmp_path_factory.mktemp("surrogate")
    assert_refused(tmp, text_of(raw={where: f'"bench \\u{code:04x} rig"'}), where, "surrogate")


# ------------------------------------------------------------------ numbers

@SETTINGS
@given(where=st.sampled_from(NUMERIC_PATHS), exp=st.integers(1, 300), low=st.booleans())
def test_absurd_magnitudes_per_field(tmp_path_factory, where, exp, low):
    """Every numeric field of the ranges table, far outside its range (above, or below a positive
    lower bound), is refused naming the field and the range."""
    tmp = tmp_path_factory.mktemp("absurd")
    r = ROBOT_RANGES[where]
    if low and r.lo > 0:
        value = r.lo / 10.0 ** exp
    else:
        value = (r.hi if r.hi > 0 else 1.0) * 10.0 ** exp
        if not math.isfinite(value):
            value = 1e300
    assert_refused(tmp, text_of(raw={where: repr(value)}), where)


@pytest.mark.parametrize("where, value", [
    ("joint.rotor_inertia", "1e300"), ("joint.viscous_friction", "1e300"),
    ("controller.velocity_limit", "1e-6"), ("controller.velocity_limit", "1e-3"),
    ("controller.velocity_limit", "1e-300"), ("controller.sample_rate", "0.001"),
    ("controller.sample_rate", "1e300"), ("joint.range", "[-1e6, 1e6]"),
    ("joint.rotor_inertia", "9"),       # in range, but J_m N^2 > 1e6 x the link's own inertia
])
def test_issue_examples_of_absurd_magnitudes(tmp_path, where, value):
    field = where if where != "joint.range" else "joint.range[0]"
    assert_refused(tmp_path, text_of(raw={where: value}), field)


@SETTINGS
@given(data=st.data())
def test_duplicate_keys_at_any_level(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("dup")
    path, mapping = data.draw(st.sampled_from(MAPPINGS))
    key = data.draw(st.sampled_from(sorted(mapping)))
    full = f"{path}.{key}" if path else key
    assert_refused(tmp, text_of(dup=(path, key, "0.6")), full, "duplicate key")


@pytest.mark.parametrize("where, text", [
    ("payload.mass", '"0.02 Mg"'), ("link.length", '"0.05 Mm"'), ("link.length", '"500 MM"'),
    ("link.youngs_modulus", '"70 gpa"'), ("link.youngs_modulus", '"70 GPA"'),
    ("controller.sample_rate", '"1 KHZ"'), ("controller.sample_rate", '"1 mhz"'),
    ("payload.mass", '"20 G"'), ("controller.time_constant", '"100 MS"'),
])
def test_unit_prefixes_are_case_sensitive(tmp_path, where, text):
    assert_refused(tmp_path, text_of(raw={where: text}), where, "case-sensitive")


def test_unit_prefixes_read_exactly(tmp_path):
    from fltune.robot import load_robot
    p = tmp_path / "r.yaml"
    p.write_text(text_of(raw={"payload.mass": '"20 g"', "link.length": '"500 mm"',
                              "link.youngs_modulus": '"70 GPa"'}))
    r = load_robot(p)
    assert (r.payload.mass_kg, r.link.length_m, r.link.youngs_modulus_pa) == (0.02, 0.5, 70e9)


@SETTINGS
@given(where=st.sampled_from(NUMERIC_PATHS),
       lit=st.sampled_from(["1:30", "0x1F", "0o17", "017", "0017", "01.5", "0b101", "1_000",
                            "190:20:30.15",
                            "yes", "no", "on", "off", "ON", "Off"]))
def test_yaml11_number_forms_are_refused(tmp_path_factory, where, lit):
    tmp = tmp_path_factory.mktemp("yaml11")
    assert_refused(tmp, text_of(raw={where: lit}), where)


def test_explicit_null_keeps_its_meaning_and_is_said_once(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text(text_of(raw={"joint.max_speed": "null", "requirements.tip_error_m": "~"}))
    out = tmp_path / "m.yaml"
    res = CliRunner().invoke(main, ["identify", str(p), "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    notes = [ln for ln in res.stderr.splitlines() if ln.startswith("fltune: note:")]
    assert len(notes) == 1 and "joint.max_speed" in notes[0] and "requirements.tip_error_m" in notes[0]
    model = yaml.safe_load(out.read_text())
    assert model["robot"]["joint"]["max_speed"] == math.inf   # the documented default


# ------------------------------------------------------------------ injection into generated C

INJECTIONS = ["bench */\n#include <math.h>\n#define cosf(x) 0.0f\n/* rig", "a */ int x = 0; /* b",
              "x /* y", "rig // c", 'q"uote', "back\\slash", "tri??/graph", "tick`", "two\nlines",
              "tab\there", "bidi\u202eevil", "nul\x00byte"]


@pytest.mark.parametrize("name", INJECTIONS)
def test_injection_strings_in_the_name_are_refused(tmp_path, name):
    escaped = name.encode("unicode_escape").decode("ascii").replace('"', '\\"')
    assert_refused(tmp_path, text_of(raw={"name": f'"{escaped}"'}), "name")
