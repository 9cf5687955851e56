"""Export gating: every format carries its verification; ``--verified-by`` accepts only a record that
judged these exact bytes and passed; an unverified C header does not build without
FLTUNE_ALLOW_UNVERIFIED; ``fltune tune`` writes no export when verify failed.

References: ``hashlib`` over the files' bytes (the chain params -> record -> export), gcc itself (the
header builds or stops with its #error), records written by real verify runs (the passing one: a complete verify of pinned-hub-explicit
with the bench's torque delay declared as 0-1 samples, see ``BENCH_DELAY``; the failing one with a 1 nm
tip-error requirement). Hand-made records appear only where export's own checks are tested.
Budget: ~60 s (one design, two short verifies, two short tune runs, a few gcc calls).
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

import fltune
from fltune.cli.main import main
from fltune.stages.verify.record import BLOCK_KEYS, RECORD_FILE

from test_export_fixtures import GCC, STRICT

#: the bundled recipe closest to passing a complete verify (every scenario, full length)
RECIPE = Path(fltune.__file__).parent / "recipes" / "pinned-hub-explicit.yaml"
#: appended to RECIPE for the passing record: a bench whose torque delay is known to be 0-1 samples.
#: With the default 0-2 samples the bundled recipe fails robustness.min_damping_ratio (and its
#: relative form) at the 2-sample corner (test_bundled_recipe_fails_only_at_the_two_sample_corner).
BENCH_DELAY = "\nuncertainty:\n  controller.delay_samples: {range: [0, 1]}  # [assumption] a known bench\n"


def _bench_robot(tmp):
    p = tmp / "pinned-hub-known-delay.yaml"
    p.write_text(RECIPE.read_text() + BENCH_DELAY)
    return p
ERROR_TEXT = "this parameter set is NOT verified (FLTUNE_VERIFIED 0)"


def sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _cli(args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A designed params file, a record of a passing verify and one of a failing verify of it."""
    from fltune.stages.design import design_parameters
    from fltune.fileio import atomic_write_text, dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot
    tmp = tmp_path_factory.mktemp("gating")
    params = design_parameters(build_model(load_robot(_bench_robot(tmp))), payload_points=2, circle=False)
    pf = tmp / "params.yaml"
    atomic_write_text(pf, dump_yaml(params))
    good, bad = tmp / "good.json", tmp / "bad.json"
    r = _cli(["verify", pf, "--monte-carlo", "0", "--record", good])
    assert r.exit_code == 0, f"pinned-hub-explicit (delay 0-1) no longer passes a complete verify:\n{r.stderr}"
    r = _cli(["verify", pf, "--scenario", "free_motion", "--require", "tip_error_m=1e-9", "--record", bad])
    assert r.exit_code == 1, r.stderr
    return tmp, params, pf, good, bad


def _blocks(outdir: Path) -> dict:
    """The verification block of every format, read back with plain parsers (C: its macros)."""
    h = (outdir / "c" / "fltune_params.h").read_text()

    def mac(name):
        m = re.search(rf"^#define {name} (.*)$", h, re.M)
        return m.group(1).strip()
    c = {"passed": mac("FLTUNE_VERIFIED") == "1",
         "independent_checks_passed": int(mac("FLTUNE_INDEPENDENT_CHECKS_PASSED")),
         "independent_checks_total": int(mac("FLTUNE_INDEPENDENT_CHECKS_TOTAL")),
         "params_sha256": json.loads(mac("FLTUNE_VERIFICATION_PARAMS_SHA256")) or None,
         "record_sha256": json.loads(mac("FLTUNE_VERIFICATION_RECORD_SHA256")) or None,
         "fltune_version": json.loads(mac("FLTUNE_VERIFICATION_FLTUNE_VERSION")) or None}
    ros = yaml.safe_load((outdir / "fltune_params_ros2.yaml").read_text())
    (node,) = ros.values()
    return {"yaml": yaml.safe_load((outdir / "fltune_params.yaml").read_text())["verification"],
            "json": json.loads((outdir / "fltune_params.json").read_text())["verification"],
            "ros2": node["ros__parameters"]["verification"], "c": c}


def _export_all(pf, outdir: Path, *extra) -> list:
    outdir.mkdir(parents=True, exist_ok=True)
    results = []
    for fmt, name in (("yaml", "fltune_params.yaml"), ("json", "fltune_params.json"),
                      ("ros2", "fltune_params_ros2.yaml"), ("c", "c")):
        results.append(_cli(["export", pf, "--format", fmt, "-o", outdir / name, *extra]))
    return results


def test_passing_record_marks_every_format_verified(setup, tmp_path):
    _, params, pf, good, _ = setup
    rs = _export_all(pf, tmp_path, "--verified-by", good)
    assert all(r.exit_code == 0 for r in rs), [r.stderr for r in rs]
    rec = json.loads(good.read_text())
    ind = [c for c in rec["checks"] if c.get("kind") != "restated"]
    expect = {"passed": True, "independent_checks_passed": sum(c["passed"] for c in ind),
              "independent_checks_total": len(ind), "params_sha256": sha(pf), "record_sha256": sha(good),
              "fltune_version": rec["fltune_version"]}
    for fmt, block in _blocks(tmp_path).items():
        assert block == expect, fmt
        if fmt != "c":
            assert tuple(block) == BLOCK_KEYS, fmt
    ros = yaml.safe_load((tmp_path / "fltune_params_ros2.yaml").read_text())
    vb = ros["fltune_controller"]["ros__parameters"]["verification"]
    assert type(vb["independent_checks_total"]) is int and type(vb["passed"]) is bool  # ROS 2 types
    # the block does not change the parameters' own content hash
    plain = yaml.safe_load(_cli(["export", pf]).stdout)
    assert plain["params_hash"] == yaml.safe_load((tmp_path / "fltune_params.yaml").read_text())["params_hash"]


def test_without_record_every_format_says_unverified(setup, tmp_path):
    _, _, pf, _, _ = setup
    rs = _export_all(pf, tmp_path)
    assert all(r.exit_code == 0 for r in rs) and "NOT verified" in rs[0].stderr
    b = _blocks(tmp_path)
    assert b["yaml"] == b["json"] == {"passed": False, "independent_checks_passed": None,
                                      "independent_checks_total": None, "params_sha256": sha(pf),
                                      "record_sha256": None, "fltune_version": None}
    for fmt in ("ros2", "c"):  # no null there: counts 0, absent hashes ""
        assert b[fmt]["passed"] is False and b[fmt]["independent_checks_total"] == 0
        assert b[fmt]["params_sha256"] == sha(pf) and b[fmt]["record_sha256"] in (None, "")


def test_one_byte_edited_after_verify_is_refused(setup, tmp_path):
    _, _, pf, good, _ = setup
    edited = tmp_path / "params.yaml"
    raw = bytearray(pf.read_bytes())
    i = raw.index(b"kp: ") + 4
    raw[i] = ord("9") if raw[i] != ord("9") else ord("8")   # one digit of K_p changed
    edited.write_bytes(bytes(raw))
    r = _cli(["export", edited, "--verified-by", good, "-o", tmp_path / "out.yaml"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    line = r.stderr.strip()
    assert "\n" not in line and str(edited) in line and str(good) in line
    assert sha(pf) in line and sha(edited) in line
    assert not (tmp_path / "out.yaml").exists()


def test_failed_record_is_refused(setup, tmp_path):
    _, _, pf, _, bad = setup
    r = _cli(["export", pf, "--verified-by", bad, "--format", "c", "-o", tmp_path / "c"])
    assert r.exit_code == 2 and "FAILED" in r.stderr and str(bad) in r.stderr
    assert not (tmp_path / "c").exists()


def test_malformed_records_exit_2(setup, tmp_path):
    _, _, pf, good, _ = setup
    rec = json.loads(good.read_text())
    cases = {"garbage.json": b"\x00not json",
             "verify-json.json": json.dumps({"schema": "fltune-verify/1", "passed": True}).encode(),
             # hand-edited: one check turned failed, the verdict left at "passed"
             "edited.json": json.dumps({**rec, "checks": [{**rec["checks"][0], "passed": False},
                                                          *rec["checks"][1:]]}).encode()}
    for name, raw in cases.items():
        (tmp_path / name).write_bytes(raw)
        r = _cli(["export", pf, "--verified-by", tmp_path / name])
        assert r.exit_code == 2, name
        assert name in r.stderr and "fltune-verification/1" in r.stderr and "Traceback" not in r.output
    r = _cli(["export", pf, "--verified-by", tmp_path / "absent.json"])
    assert r.exit_code == 2 and "absent.json" in r.stderr


def test_hand_made_record_is_judged_on_hash_and_verdict(setup, tmp_path):
    """Export's own checks, on a record written here: right hash and a pass -> accepted; the same
    record with another file's hash -> refused."""
    _, _, pf, _, _ = setup
    names = ["linear.x", "free_motion.x", "collision.x", "human_push.x", "robustness.x"]
    rec = {"schema": "fltune-verification/1", "fltune_version": "0.0.0", "params_sha256": sha(pf),
           "passed": True, "independent_checks_passed": 5, "independent_checks_total": 5, "complete": True,
           "verify_settings": {"scenarios": ["free_motion", "collision", "human_push", "robustness"],
                               "time_scale": 1.0, "requirement_overrides": {}},
           "checks": [{"name": n, "kind": "simulation", "passed": True} for n in names]}
    (tmp_path / "r.json").write_text(json.dumps(rec))
    r = _cli(["export", pf, "--verified-by", tmp_path / "r.json", "--format", "json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["verification"]["record_sha256"] == sha(tmp_path / "r.json")
    (tmp_path / "r2.json").write_text(json.dumps({**rec, "params_sha256": "0" * 64}))
    r = _cli(["export", pf, "--verified-by", tmp_path / "r2.json", "--format", "json"])
    assert r.exit_code == 2 and "0" * 64 in r.stderr
    # a passing but partial verify (a scenario subset, a short time scale, or --require overrides that
    # can loosen a limit) is not a verification to flash: refused with the reason
    partial = {**rec, "complete": False, "verify_settings": {**rec["verify_settings"],
                                                             "requirement_overrides": {"tip_error_m": None}}}
    (tmp_path / "r3.json").write_text(json.dumps(partial))
    r = _cli(["export", pf, "--verified-by", tmp_path / "r3.json", "--format", "json"])
    assert r.exit_code == 2 and "partial verify" in r.stderr and "tip_error_m" in r.stderr
    # a record claiming completeness with one check (forged or truncated): malformed
    (tmp_path / "r4.json").write_text(json.dumps({**rec, "checks": [{"passed": True}],
                                                  "independent_checks_passed": 1, "independent_checks_total": 1}))
    r = _cli(["export", pf, "--verified-by", tmp_path / "r4.json", "--format", "json"])
    assert r.exit_code == 2


# ------------------------------------------------------------------------------------- C gate
def _tu(tmp: Path) -> Path:
    src = tmp / "fw.c"
    src.write_text('#include "fltune_controller.h"\n#include <stdio.h>\n'
                   "int main(void)\n{\n    fltune_controller c;\n    fltune_init(&c, &FLTUNE_PARAMS);\n"
                   '    printf("%d %s\\n", FLTUNE_VERIFIED, FLTUNE_VERIFICATION_PARAMS_SHA256);\n'
                   "    return 0;\n}\n")
    return src


def _gcc(cdir: Path, tmp: Path, *defines):
    exe = tmp / "fw"
    cmd = [GCC, *STRICT, *defines, f"-I{cdir}", str(_tu(tmp)), *map(str, sorted(cdir.glob("*.c"))), "-lm",
           "-o", str(exe)]
    return subprocess.run(cmd, capture_output=True, text=True), exe


@pytest.mark.skipif(GCC is None, reason="gcc not installed (CI installs it: .ci/run)")
def test_unverified_header_stops_the_build_unless_allowed(setup, tmp_path):
    _, _, pf, _, _ = setup
    assert _cli(["export", pf, "--format", "c", "-o", tmp_path / "c"]).exit_code == 0
    res, _ = _gcc(tmp_path / "c", tmp_path)
    assert res.returncode != 0 and "#error" in res.stderr and ERROR_TEXT in res.stderr
    res, exe = _gcc(tmp_path / "c", tmp_path, "-DFLTUNE_ALLOW_UNVERIFIED")
    assert res.returncode == 0 and res.stderr == "", res.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", sha(pf)]


@pytest.mark.skipif(GCC is None, reason="gcc not installed (CI installs it: .ci/run)")
def test_verified_header_builds_without_the_macro(setup, tmp_path):
    _, _, pf, good, _ = setup
    assert _cli(["export", pf, "--format", "c", "-o", tmp_path / "c", "--verified-by", good]).exit_code == 0
    res, exe = _gcc(tmp_path / "c", tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["1", sha(pf)]
    h = (tmp_path / "c" / "fltune_params.h").read_text()
    # the struct is sized by its capacity macro, not a number (issue 17)
    assert "deflection_table_theta_rad[FLTUNE_DEFLECTION_TABLE_CAPACITY]" in h
    assert not re.search(r"deflection_table_\w+\[\d+\]", h)


# ------------------------------------------------------------------------------------- tune gate
def test_tune_failed_verify_writes_no_export_unless_allowed(tmp_path):
    """paper-al-beam fails verify today (README): no export; --allow-unverified writes it marked
    unverified, chained to the params and the record tune wrote; a later failed run removes it."""
    out = tmp_path / "out"
    base = ["tune", "--out", out, "--monte-carlo", "0", "--time-scale", "0.25"]
    r = _cli([*base, "--allow-unverified"])
    assert r.exit_code == 1, r.stderr
    assert "UNVERIFIED" in r.stderr and "--allow-unverified" in r.stderr
    rec = json.loads((out / RECORD_FILE).read_text())
    assert rec["passed"] is False and rec["params_sha256"] == sha(out / "params.yaml")
    n_failed = sum(not c["passed"] for c in rec["checks"])
    assert f"{n_failed} of {len(rec['checks'])} checks" in r.stderr
    blocks = _blocks(out / "export")
    for fmt, b in blocks.items():
        assert b["passed"] is False, fmt
        assert b["params_sha256"] == sha(out / "params.yaml") and b["record_sha256"] == sha(out / RECORD_FILE), fmt
    assert "#define FLTUNE_VERIFIED 0" in (out / "export" / "c" / "fltune_params.h").read_text()
    summary = json.loads((out / "tune-summary.json").read_text())
    assert summary["exports_verified"] is False and len(summary["artefacts"]["exports"]) == 7
    # the exported set is the designed one
    params = yaml.safe_load((out / "params.yaml").read_text())
    flat = yaml.safe_load((out / "export" / "fltune_params.yaml").read_text())
    assert flat["kp_nm_per_rad"] == params["vbpsmc"]["kp"]
    assert flat["strain_gain_rad_s_per_strain"] == params["strain_feedback"]["gain"]

    r = _cli(base)
    assert r.exit_code == 1
    lines = [ln for ln in r.stderr.splitlines() if "NO export written" in ln]
    assert len(lines) == 1 and "--allow-unverified" in lines[0] and f"{n_failed} of" in lines[0]
    assert not (out / "export").exists()
    assert json.loads((out / "tune-summary.json").read_text())["artefacts"]["exports"] == []
    assert (out / RECORD_FILE).is_file() and (out / "verify" / "metrics.json").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]   # no staging left behind


def test_tune_export_stage_chains_a_passing_record(setup, tmp_path):
    """The export step tune runs after verify, on a record of a verify that passed: a verified set whose
    block names the params bytes and the record bytes; an older set in the directory is replaced whole."""
    from fltune.cli.tune import export_stage
    _, params, pf, good, bad = setup
    edir = tmp_path / "export"
    edir.mkdir()
    (edir / "stale.txt").write_text("from an older run")
    files, note = export_stage(params, pf.read_bytes(), json.loads(good.read_text()), good.read_bytes(), edir)
    assert note == "" and len(files) == 7 and not (edir / "stale.txt").exists()
    for fmt, b in _blocks(edir).items():
        assert b["passed"] is True and b["params_sha256"] == sha(pf) and b["record_sha256"] == sha(good), fmt
    # tune's set is byte for byte what `fltune export --verified-by` makes of the same two files
    cli = tmp_path / "cli"
    assert all(r.exit_code == 0 for r in _export_all(pf, cli, "--verified-by", good))
    for f in files:
        assert f.read_bytes() == (cli / f.relative_to(edir)).read_bytes(), f.name
    files, note = export_stage(params, pf.read_bytes(), json.loads(bad.read_text()), bad.read_bytes(), edir)
    assert files == [] and "NO export written" in note and not (edir / "fltune_params.yaml").exists()
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())   # no staging left behind
    assert (cli / "fltune_params.yaml").is_file()   # only the set's own directory was touched


def test_bundled_recipe_fails_only_at_the_two_sample_corner(tmp_path):
    """README's claim: the bundled pinned-hub-explicit set fails exactly the pole-damping checks of
    robustness, worst at the 2-sample delay corner; the same set judged with the delay declared as
    0-1 samples passes (the fixture above)."""
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.design import design_parameters
    from fltune.stages.verify import run_verify
    params = design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)
    r = run_verify(params, scenarios=["robustness"], linear=False)
    failed = {c.name: c for c in r.checks if not c.passed}
    assert set(failed) == {"robustness.min_damping_ratio", "robustness.min_damping_ratio_relative"}
    assert all("controller.delay_samples=max" in c.detail for c in failed.values())
