"""Property-based fuzzing of the robot file: a valid Robot or a one-line InputError naming a field.

Mutations of the bundled recipes (delete keys, replace values by random types / NaN / inf /
negatives / strings / lists / mappings, add random keys) must give either a Robot that round-trips
through ``to_dict`` or an InputError whose field path exists in the mutated input or in the schema,
never another exception. The CLI test drives ``fltune identify`` through click's CliRunner.

Budget (all tests/test_robot_*.py together): 40 s on an idle machine; this module takes ~10 s.
"""

from __future__ import annotations

import copy
import importlib.util
import math
import os
import re
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, assume
from hypothesis import strategies as st

from fltune.errors import InputError
from fltune.fileio import dump_yaml, read_yaml
from fltune.robot import Robot, robot_from_dict, schema_paths

RECIPES = Path(__file__).resolve().parents[1] / "recipes"
BASES = [read_yaml(p) for p in sorted(RECIPES.glob("*.yaml")) if not p.name.startswith("sweep-")]  # robot files
SCHEMA_PATHS = set(schema_paths())

_keys = st.sampled_from(sorted({p.rsplit(".", 1)[-1] for p in SCHEMA_PATHS})) | st.text(
    alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=10)

_scalars = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-10 ** 6, max_value=10 ** 6), st.integers(min_value=10 ** 300),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.sampled_from([0, 0.0, -0.0, 1, -1, 1e-300, 1e300, float("nan"), float("inf"),
                     float("-inf"), "", "12 mm", "-3 kg", ".inf", "inf", "nan", "1e999", "70 GPa",
                     "1 kHz", "rectangle", "tube", "explicit", "pinned-hub", "half", "steel",
                     "aluminium", "0.5", "abc"]),
    st.text(max_size=8),
)
_values = st.recursive(
    _scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(_keys, inner, max_size=3),
    max_leaves=6,
)


def _slots(node, path=""):
    """Every (container, key, dotted path) below node."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            p = f"{path}.{k}" if path else str(k)
            out.append((node, k, p))
            out += _slots(v, p)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            p = f"{path}[{i}]"
            out.append((node, i, p))
            out += _slots(v, p)
    return out


def _mappings(node, path=""):
    out = [(node, path)] if isinstance(node, dict) else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _mappings(v, f"{path}.{k}" if path else str(k))
    return out


@st.composite
def mutated_recipes(draw):
    d = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        action = draw(st.sampled_from(["delete", "replace", "replace", "add"]))
        if action == "add":
            node, _ = draw(st.sampled_from(_mappings(d)))
            node[draw(_keys)] = draw(_values)
            continue
        slots = _slots(d)
        if not slots:
            break
        node, key, _ = draw(st.sampled_from(slots))
        if action == "delete":
            del node[key]
        else:
            node[key] = draw(_values)
    return d


def _input_paths(node, path=""):
    out = set()
    if isinstance(node, dict):
        for k, v in node.items():
            p = f"{path}.{k}" if path else str(k)
            out.add(p)
            out |= _input_paths(v, p)
    elif isinstance(node, list):
        for v in node:
            out |= _input_paths(v, path)
    return out


def _check_error(err: InputError, data: dict) -> None:
    assert err.field, f"no field named: {err}"
    msg = str(err)
    assert "\n" not in msg
    assert msg.startswith(f"fuzz.yaml: {err.field}: "), msg
    bare = re.sub(r"\[\d+\]", "", err.field)
    assert bare in SCHEMA_PATHS or bare in _input_paths(data), \
        f"field {err.field!r} is neither in the schema nor in the input: {msg}"


@settings(max_examples=400, suppress_health_check=[HealthCheck.too_slow,
                                                   HealthCheck.filter_too_much])
@given(mutated_recipes())
def test_fuzz_valid_robot_or_input_error(data):
    snapshot = copy.deepcopy(data)
    try:
        robot = robot_from_dict(data, "fuzz.yaml")
    except InputError as err:
        _check_error(err, data)
        return
    assert isinstance(robot, Robot)
    # validated invariants hold on everything that is accepted
    assert 0 < robot.strain_gauge.position_m < robot.link.length_m
    assert robot.link.bending_stiffness_n_m2 > 0 and math.isfinite(robot.link.mass_kg)
    assert all(0 <= z < 1 for z in robot.link.damping_ratio)
    if robot.payload.mass_range_kg is not None:
        lo, hi = robot.payload.mass_range_kg
        assert 0 <= lo <= robot.payload.mass_kg <= hi
    assert robot.joint.range_rad[0] < robot.joint.range_rad[1]
    assert robot.controller.torque_limit_nm <= robot.joint.peak_torque_nm
    # the input is not modified, and the normalised form reloads to an equal robot
    assert repr(data) == repr(snapshot)
    assert robot_from_dict(robot.to_dict(), "again") == robot


@settings(max_examples=150)
@given(st.sampled_from(BASES), st.sampled_from(sorted(SCHEMA_PATHS)), _values)
def test_fuzz_single_field(base, path, value):
    """Set one schema field (creating its parents) to a random value."""
    d = copy.deepcopy(base)
    node = d
    keys = path.split(".")
    for k in keys[:-1]:
        if not isinstance(node.get(k), dict):
            node[k] = {}
        node = node[k]
    node[keys[-1]] = value
    try:
        robot_from_dict(d, "fuzz.yaml")
    except InputError as err:
        _check_error(err, d)


_HAS_IDENTIFY = importlib.util.find_spec("fltune.cli.identify") is not None


@pytest.mark.skipif(not _HAS_IDENTIFY, reason="fltune/cli/identify.py (E2) not there yet")
@settings(max_examples=30, deadline=None)
@given(mutated_recipes())
def test_fuzz_cli_identify_exit_2_no_traceback(data):
    from click.testing import CliRunner

    from fltune.cli.main import main

    try:
        robot_from_dict(data, "fuzz.yaml")
    except InputError as err:
        expected_field = err.field
    else:
        assume(False)   # valid robots are the modal tests' business (and slower)
    try:
        text = dump_yaml(data)
    except Exception:     # noqa: BLE001 - values yaml cannot represent: not a file a user can write
        assume(False)
    reparsed = yaml.safe_load(text)
    try:
        robot_from_dict(reparsed, "fuzz.yaml")
        assume(False)
    except InputError as err:
        expected_field = err.field
    with tempfile.TemporaryDirectory() as tmp:
        robot = os.path.join(tmp, "fuzz.yaml")
        out = os.path.join(tmp, "model.yaml")
        with open(robot, "w", encoding="utf-8") as fh:
            fh.write(text)
        res = CliRunner().invoke(main, ["identify", robot, "-o", out])
        assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
        combined = res.output + (res.stderr if hasattr(res, "stderr") else "")
        assert "Traceback" not in combined
        assert expected_field in combined
        assert f"{robot}: {expected_field}: " in combined
        assert not os.path.exists(out), "no output file may be written on bad input"
