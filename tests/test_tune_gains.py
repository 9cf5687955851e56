"""``fltune tune`` and the recipe's gains (issue 13 items 2-3, issue 17): the recipe's PID beside
fltune's (auto), each with its verify verdict (the set not adopted through a cheap nominal-scenarios
pass), the adopted set written and exported under the gating; ``--pid auto``, ``--keep-strain-gain``;
SIGINT mid-run exits 130 and leaves the earlier run whole.

Budget: ~80 s (two short tunes of two designs each, one interrupted tune).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
CHEAP = ["--monte-carlo", "0", "--time-scale", "0.25"]


def _tune(args):
    return CliRunner().invoke(main, ["tune", *map(str, args)], catch_exceptions=False)


@pytest.fixture(scope="module")
def keep_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "keep"
    r = _tune(["--out-dir", out, *CHEAP])
    assert r.exit_code in (0, 1), r.output
    return r, out


def test_recipe_gains_adopted_and_shown_beside_fltunes(keep_run):
    r, out = keep_run
    summary = json.loads((out / "tune-summary.json").read_text())
    cmp = summary["gain_comparison"]
    params = yaml.safe_load((out / "params.yaml").read_text())
    vb = params["vbpsmc"]
    # the recipe gives pid {kp 150, ki 15, kd 6.5}: kept by default, and that set is the one judged
    assert cmp["adopted"] == summary["adopted_gains"] == "recipe"
    assert (vb["kp"], vb["ki"], vb["kd"]) == (150.0, 15.0, 6.5) == (cmp["recipe"]["kp"], cmp["recipe"]["ki"],
                                                                    cmp["recipe"]["kd"])
    # fltune's gains hold V on the rigid coupling (overshoot <= velocity_tolerance 5 %), the recipe's
    # overshoot it (1.174 at J = 0.109 kg m^2, issue 13)
    assert cmp["recipe"]["joint_speed_peak_ratio_rigid"] == pytest.approx(1.174, abs=0.005)
    assert cmp["fltune"]["joint_speed_peak_ratio_rigid"] <= 1.05 < cmp["recipe"]["joint_speed_peak_ratio_rigid"]
    # both sides have a verdict on the same evidence (nominal scenarios), the adopted one a full verdict
    assert cmp["second_pass_scenarios"] == ["free_motion", "collision", "human_push"]
    for side in ("recipe", "fltune"):
        assert cmp[side]["verdict_nominal"].startswith("verify: ")
        assert isinstance(cmp[side]["verify_passed"], bool)
    assert cmp["recipe"]["verdict_full"] == summary["verdict"] and cmp["fltune"]["verdict_full"] is None
    record = json.loads((out / "verification.json").read_text())
    assert record["passed"] == summary["passed"] == (r.exit_code == 0)
    # the text: the table on stdout with both kp values and both verdicts
    text = r.stdout
    assert "joint gains: the recipe's beside fltune's" in text
    table = text[text.index("joint gains"):]
    assert "150" in table and f"{cmp['fltune']['kp']:.4g}" in table
    assert table.count("verify, nominal scenarios") == 1 and "fltune, nominal scenarios: verify:" in table
    assert "verify  " in text and summary["verdict"].removeprefix("verify: ") in text
    assert "True" not in text and "False" not in text and "//" not in text


def test_progress_lines_for_every_step(keep_run):
    r, _ = keep_run
    err = r.stderr
    for step in ("identify", "design", "design (other gains)", "verify", "verify (other gains)", "export"):
        assert f"tune: {step} " in err and f"tune: {step} done (" in err, step
    assert "simulations started" in err and "simulations done" in err


def test_pid_auto_adopts_fltunes_gains_and_exports_them(keep_run, tmp_path):
    _, keep_out = keep_run
    auto_expected = json.loads((keep_out / "tune-summary.json").read_text())["gain_comparison"]["fltune"]
    out = tmp_path / "auto"
    r = _tune(["--out", out, *CHEAP, "--pid", "auto", "--keep-strain-gain", "--allow-unverified",
               "--json", "--require", "tip_error_m=0.003"])
    assert r.exit_code in (0, 1), r.output
    summary = json.loads(r.stdout)                       # --json: the summary document on stdout
    assert summary == json.loads((out / "tune-summary.json").read_text())
    assert summary["adopted_gains"] == "fltune"
    params = yaml.safe_load((out / "params.yaml").read_text())
    vb, sf = params["vbpsmc"], params["strain_feedback"]
    assert (vb["kp"], vb["ki"], vb["kd"]) == pytest.approx(
        (auto_expected["kp"], auto_expected["ki"], auto_expected["kd"]))
    # --keep-strain-gain keeps the recipe's K_s = 3500 (m/m) and the params record its source
    assert sf["gain"] == pytest.approx(3500.0) and sf["source"] == "robot file (--keep-strain-gain)"
    # the exports carry the adopted set, chained to its record (unverified marks when it failed)
    flat = yaml.safe_load((out / "export" / "fltune_params.yaml").read_text())
    assert flat["kp_nm_per_rad"] == vb["kp"] and flat["strain_gain_rad_s_per_strain"] == sf["gain"]
    record = json.loads((out / "verification.json").read_text())
    assert record["verify_settings"]["requirement_overrides"] == {"tip_error_m": 0.003}
    checks = {c["name"]: c for c in record["checks"]}
    assert checks["free_motion.fl-vb-psmc.tip_error_max_m"]["limit"] == pytest.approx(0.003)
    assert summary["exports_verified"] == record["passed"]


def _fake_earlier_run(out: Path) -> dict:
    out.mkdir(parents=True)
    files = {"tune-summary.json": '{"old": true}\n', "params.yaml": "old: 1\n", "model.yaml": "old: 1\n",
             "export/fltune_params.yaml": "old: 1\n"}
    for rel, text in files.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_text(text)
    return files


def _tree(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_text() for p in sorted(d.rglob("*")) if p.is_file()}


def test_sigint_mid_tune_exits_130_and_keeps_the_earlier_run(tmp_path):
    out = tmp_path / "out"
    before = _fake_earlier_run(out)
    env = dict(os.environ, PYTHONPATH=str(REPO), OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "fltune.cli.main", "tune", "--out-dir", str(out), *CHEAP],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    seen = []
    deadline = time.monotonic() + 240
    for line in proc.stderr:                 # wait until the first verify runs (design wrote params)
        seen.append(line)
        if line.startswith("tune: verify ...") or time.monotonic() > deadline:
            break
    assert any(ln.startswith("tune: verify ...") for ln in seen), "".join(seen)
    proc.send_signal(signal.SIGINT)
    rest_out, rest_err = proc.communicate(timeout=120)
    assert proc.returncode == 130, "".join(seen) + rest_err
    assert "fltune: interrupted (SIGINT)" in rest_err and "Traceback" not in rest_err
    assert _tree(out) == before                          # the earlier run, whole and unchanged
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]   # no staging directory left


def test_tune_refuses_a_directory_that_is_not_a_tune_run(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    r = _tune(["--out-dir", out, *CHEAP])
    assert r.exit_code == 2 and "--out-dir" in r.stderr and "no earlier tune run" in r.stderr
    assert (out / "notes.txt").read_text() == "keep me" and r.stdout == ""
