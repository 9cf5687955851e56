"""The verification record (``fltune verify --record``, ``--report DIR/metrics.json``): its hash is the
SHA-256 of the judged file's bytes, its counts and verdict are those of its checks, and a malformed or
edited record is refused with one line naming the file and the key.

References the record code did not compute: the FIPS 180-2 SHA-256 test vector, ``hashlib`` over the
file bytes, the checks of the same run counted here. Budget: ~15 s (one design, three short verifies).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import fltune
from fltune.cli.main import main
from fltune.errors import InputError
from fltune.stages.verify.record import (BLOCK_KEYS, RECORD_SCHEMA, build_record, count_checks, metrics_with_record,
                                  parse_record, sha256_hex, validate_record, verification_block)

RECIPE = Path(fltune.__file__).parent / "recipes" / "carbon-tube-heavy.yaml"


def _check(name, passed, kind=None):
    c = {"name": name, "value": 1.0, "limit": 2.0, "passed": passed}
    if kind is not None:
        c["kind"] = kind
    return c


def _verify_dict(checks, passed=None, scenarios=("free_motion", "collision", "human_push", "robustness"),
                 time_scale=1.0):
    return {"schema": "fltune-verify/1", "fltune_version": "9.9.9", "name": "x",
            "passed": all(c["passed"] for c in checks) if passed is None else passed, "checks": checks,
            "settings": {"scenarios": list(scenarios), "monte_carlo": 0, "jobs": 1, "seed": 0,
                         "time_scale": time_scale}}


def test_sha256_is_the_fips_test_vector():
    assert sha256_hex(b"abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"


def test_counts_leave_restated_checks_out_of_the_evidence():
    checks = [_check("a", True, "simulation"), _check("b", False, "linear"), _check("c", True),
              _check("d", False, "restated"), _check("e", True, "restated")]
    n = count_checks(checks)
    # a, b, c are independent (no kind = independent); d, e restate design constraints
    assert n == {"independent_checks_passed": 2, "independent_checks_total": 3,
                 "restated_checks_passed": 1, "restated_checks_total": 2}
    rec = build_record(_verify_dict(checks), "0" * 64)
    assert rec["passed"] is False and rec["independent_checks_total"] == 3
    # a failed restated check still fails the set (a hand-edited file), even with all evidence passing
    rec = build_record(_verify_dict([_check("a", True, "simulation"), _check("d", False, "restated")]), "0" * 64)
    assert rec["passed"] is False and rec["independent_checks_passed"] == rec["independent_checks_total"] == 1


def test_record_contract_keys_and_scope():
    checks = [_check("a", True), _check("b", True)]
    rec = build_record(_verify_dict(checks), "ab" * 32, params_file="p.yaml",
                       requirement_overrides={"tip_error_m": 0.001})
    for key in ("schema", "params_sha256", "passed", "independent_checks_passed", "independent_checks_total",
                "checks", "fltune_version", "verify_settings"):
        assert key in rec, key
    assert rec["schema"] == RECORD_SCHEMA == "fltune-verification/1"
    # a --require override can loosen a limit: the run is not complete (not a verification to flash)
    assert rec["passed"] is True and rec["complete"] is False and rec["fltune_version"] == "9.9.9"
    assert rec["verify_settings"]["requirement_overrides"] == {"tip_error_m": 0.001}
    assert validate_record(json.loads(json.dumps(rec))) == rec
    full = [_check(f"{p}x", True) for p in ("linear.", "free_motion.", "collision.", "human_push.", "robustness.")]
    whole = build_record(_verify_dict(full), "ab" * 32)
    assert whole["complete"] is True and validate_record(json.loads(json.dumps(whole))) == whole
    # "complete" with the checks of one scenario only: an edited or forged record
    forged = dict(whole, checks=full[:1], independent_checks_passed=1, independent_checks_total=1)
    with pytest.raises(InputError, match="no free_motion, collision"):
        validate_record(json.loads(json.dumps(forged)))
    with pytest.raises(InputError, match="name"):
        validate_record(json.loads(json.dumps(dict(whole, checks=[{"passed": True}] * 5))))
    partial = build_record(_verify_dict(checks, scenarios=("free_motion",)), "ab" * 32)
    short = build_record(_verify_dict(checks, time_scale=0.3), "ab" * 32)
    assert partial["complete"] is False and short["complete"] is False
    # verify said passed with no checks at all: not a pass
    assert build_record(_verify_dict([], passed=True), "ab" * 32)["passed"] is False
    with pytest.raises(ValueError):
        build_record(_verify_dict(checks), "not-a-hash")


def test_block_without_record_is_unverified():
    b = verification_block("cd" * 32)
    assert tuple(b) == BLOCK_KEYS
    assert b == {"passed": False, "independent_checks_passed": None, "independent_checks_total": None,
                 "params_sha256": "cd" * 32, "record_sha256": None, "fltune_version": None}


@pytest.mark.parametrize("edit, key", [
    (lambda r: r.update(schema="fltune-verify/1", record_schema="fltune-verify/1"), "schema"),
    (lambda r: r.update(params_sha256="ABC"), "params_sha256"),
    (lambda r: r.update(passed="yes"), "passed"),
    (lambda r: r.update(independent_checks_passed=1), "independent_checks_passed"),
    (lambda r: r.update(independent_checks_total=True), "independent_checks_total"),
    # counts edited to match, verdict still "pass" with a failed check
    (lambda r: (r["checks"][1].update(passed=False), r.update(independent_checks_passed=1)), "passed"),
    (lambda r: r.update(checks={"a": 1}), "checks"),
    (lambda r: r.pop("fltune_version"), "fltune_version"),
])
def test_malformed_or_edited_record_is_refused(edit, key):
    rec = json.loads(json.dumps(build_record(_verify_dict([_check("a", True), _check("b", True)]), "ef" * 32)))
    edit(rec)
    with pytest.raises(InputError) as e:
        validate_record(rec, "R.json")
    assert str(e.value).startswith(f"R.json: {key}:") and RECORD_SCHEMA in str(e.value)


def test_non_json_record_is_refused():
    for raw in (b"\xff\xfe", b"{not json", b"[1, 2]"):
        with pytest.raises(InputError) as e:
            parse_record(raw, "R.json")
        assert "R.json" in str(e.value) and "\n" not in str(e.value)


# --------------------------------------------------------------------------- the CLI writes records
@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    from fltune.stages.design import design_parameters
    from fltune.fileio import atomic_write_text, dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot
    p = tmp_path_factory.mktemp("record") / "params.yaml"
    atomic_write_text(p, dump_yaml(design_parameters(build_model(load_robot(RECIPE)), payload_points=2,
                                                     circle=False)))
    return p


def _verify(args):
    return CliRunner().invoke(main, ["verify", *map(str, args)], catch_exceptions=False)


def test_verify_record_and_metrics_json(params_file, tmp_path):
    rec_path, rep = tmp_path / "rec.json", tmp_path / "rep"
    r = _verify([params_file, "--scenario", "free_motion", "--record", rec_path, "--report", rep, "--json"])
    assert r.exit_code in (0, 1), r.output
    out = json.loads(r.stdout)
    rec = json.loads(rec_path.read_text())
    assert rec["params_sha256"] == hashlib.sha256(params_file.read_bytes()).hexdigest()
    assert rec["passed"] is (r.exit_code == 0) is out["passed"]
    assert [c["name"] for c in rec["checks"]] == [c["name"] for c in out["checks"]]
    ind = [c for c in out["checks"] if c.get("kind") != "restated"]
    assert rec["independent_checks_total"] == len(ind)
    assert rec["independent_checks_passed"] == sum(c["passed"] for c in ind)
    assert rec["verify_settings"]["scenarios"] == ["free_motion"] and rec["complete"] is False
    # metrics.json: today's keys (schema fltune-verify/1, scenarios, ...) with the record's beside them
    m = json.loads((rep / "metrics.json").read_text())
    assert m["schema"] == "fltune-verify/1" and m["record_schema"] == RECORD_SCHEMA
    assert set(out) <= set(m) and m["scenarios"] == out["scenarios"]
    for k in rec:
        if k != "schema":
            assert m[k] == rec[k], k
    assert validate_record(m, "metrics.json")["params_sha256"] == rec["params_sha256"]
    assert metrics_with_record(out, rec) == m


def test_failing_verify_writes_a_failed_record(params_file, tmp_path):
    rec_path = tmp_path / "rec.json"
    # a tip-error requirement no arm meets (1 nm): the run fails, and its record says so
    r = _verify([params_file, "--scenario", "free_motion", "--require", "tip_error_m=1e-9", "--record", rec_path])
    assert r.exit_code == 1, r.output
    rec = validate_record(json.loads(rec_path.read_text()))
    assert rec["passed"] is False
    tip = [c for c in rec["checks"] if c["name"].endswith("tip_error_max_m")]
    assert tip and not tip[0]["passed"] and tip[0]["limit"] == 1e-9
    assert rec["independent_checks_passed"] < rec["independent_checks_total"]
    assert rec["verify_settings"]["requirement_overrides"] == {"tip_error_m": 1e-9}


def test_record_option_bad_paths_exit_2(params_file, tmp_path):
    r = _verify([params_file, "--scenario", "free_motion", "--record", tmp_path])
    assert r.exit_code == 2 and "--record" in r.stderr and "Traceback" not in r.output
    r = _verify([tmp_path / "missing.yaml", "--record", tmp_path / "r.json"])
    assert r.exit_code == 2 and "missing.yaml" in r.stderr
    assert not (tmp_path / "r.json").exists()
