"""``fltune identify`` through click's CliRunner (budget: < 10 s).

stdout carries the data (YAML or JSON), stderr the summary; with -o the summary goes to stdout; -o writes atomically; bad input is
one line on stderr with exit code 2 and no output file.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


def test_yaml_to_stdout_summary_to_stderr(runner, paper_recipe):
    res = runner.invoke(main, ["identify", str(paper_recipe)])
    assert res.exit_code == 0, res.stderr
    data = yaml.safe_load(res.stdout)
    assert data["schema"] == "fltune-model/1"
    assert len(data["modes"]) == 3
    assert "f clamped Hz" in res.stderr and "joint offset" in res.stderr
    assert "fltune-model/1" not in res.stderr
    # the paper's bench: 6.5 Hz (footnote 1), tip below the ray at theta = 0
    assert data["modes"][0]["frequency_hz"] == pytest.approx(6.5, abs=0.15)
    assert data["gravity"]["tip_deflection_m"] < 0
    assert data["gravity"]["joint_offset_rad"] > 0
    assert data["gravity"]["static_strain_at_gauge"] < 0
    assert data["rigid"]["gravity_torque_nm"] > 0


def test_output_file_and_json(runner, paper_recipe, tmp_path):
    out = tmp_path / "model.yaml"
    res = runner.invoke(main, ["identify", str(paper_recipe), "-o", str(out), "--modes", "5"])
    assert res.exit_code == 0, res.stderr
    # the model went to a file: stdout carries the human summary (docs/contracts.md, CLI conventions)
    assert "f clamped Hz" in res.stdout and "fltune-model/1" not in res.stdout
    assert f"wrote {out}" in res.stderr
    from_file = yaml.safe_load(out.read_text())
    assert from_file["n_modes"] == 5
    res_json = runner.invoke(main, ["identify", str(paper_recipe), "--json", "--modes", "5"])
    assert res_json.exit_code == 0
    assert res_json.stderr == ""
    data = json.loads(res_json.stdout)
    assert data == from_file                     # the same content in both formats
    # the model file reloads (and matches a fresh build)
    from fltune.model import build_model, load_model
    from fltune.robot import load_robot
    assert load_model(out) == build_model(load_robot(paper_recipe), 5)
    # deterministic: same input, same bytes
    out2 = tmp_path / "model2.yaml"
    runner.invoke(main, ["identify", str(paper_recipe), "-o", str(out2), "--modes", "5"])
    assert out2.read_bytes() == out.read_bytes()


def test_bad_robot_file_exit_2_one_line(runner, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("link: {length: -0.5, material: aluminium, section: {shape: rectangle, "
                   "width: 0.01, thickness: 0.003}}\nstrain_gauge: {position: 0.05}\n"
                   "controller: {sample_rate: 1000, torque_limit: 1, velocity_limit: 1, "
                   "time_constant: 0.1}\n")
    out = tmp_path / "m.yaml"
    res = runner.invoke(main, ["identify", str(bad), "-o", str(out)])
    assert res.exit_code == 2
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "link.length" in lines[0] and str(bad) in lines[0]
    assert "Traceback" not in res.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]
    missing = runner.invoke(main, ["identify", str(tmp_path / "nope.yaml")])
    assert missing.exit_code == 2 and "file not found" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def test_modes_out_of_range(runner, paper_recipe):
    res = runner.invoke(main, ["identify", str(paper_recipe), "--modes", "11"])
    assert res.exit_code == 2 and res.stdout == ""


def test_logs_without_ident_or_bad_log_is_clean(runner, paper_recipe, tmp_path):
    # whatever state fltune.ident is in, a missing log file is a clean exit-2 error
    res = runner.invoke(main, ["identify", str(paper_recipe), "--strain-log",
                               str(tmp_path / "missing.csv")])
    assert res.exit_code == 2, res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_module_import_is_light():
    code = ("import sys, fltune.cli.identify\n"
            "heavy = [m for m in ('numpy', 'scipy', 'casadi', 'cvxpy', 'matplotlib', 'control') "
            "if m in sys.modules]\nprint(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_strain_log_calibration_end_to_end(runner, paper_recipe, tmp_path):
    """With a (synthetic, fltune simulate) ring-down the model comes back with measured modes."""
    ring = tmp_path / "ring.csv"
    sim = runner.invoke(main, ["simulate", str(paper_recipe), "--log", "strain", "-o", str(ring)])
    if sim.exit_code != 0:
        pytest.skip(f"fltune simulate unavailable: {sim.stderr}")
    out = tmp_path / "cal.yaml"
    res = runner.invoke(main, ["identify", str(paper_recipe), "--strain-log", str(ring),
                               "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    from fltune.model import load_model
    m = load_model(out)
    assert m.modes[0].source == "measured"
    # the synthetic truth is the geometric model: the fit lands within 0.1 % of it
    assert m.modes[0].frequency_hz == pytest.approx(m.modes[0].geometry_frequency_hz, rel=1e-3)
    assert "identification" in m.extra
