"""``fltune design`` end to end (CliRunner): contract keys, reload, controller round trip, plots,
infeasible specs -> exit 2 with a remedy, determinism. Budget: ~40 s."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
RECIPE = REPO / "recipes" / "paper-al-beam.yaml"

CONTRACT_KEYS = [
    "schema", "fltune_version", "input_hash", "sample_rate_hz", "filter.low_hz", "filter.high_hz",
    "filter.center_hz", "filter.order", "filter.sos", "strain_feedback.gain",
    "strain_feedback.small_gain_bound", "strain_feedback.certified", "strain_feedback.damping_ratio",
    "strain_feedback.damping_ratio_open", "vbpsmc.kp", "vbpsmc.ki", "vbpsmc.kd", "vbpsmc.torque_limit",
    "vbpsmc.velocity_limit", "vbpsmc.time_constant", "deflection.mode", "deflection.coefficient_rad",
    "deflection.table.theta_rad", "deflection.table.offset_rad", "gravity_compensation_nm",
    "actuator.peak_torque_nm", "model",
]


def _get(d, dotted):
    for k in dotted.split("."):
        d = d[k]
    return d


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("design")
    res = CliRunner().invoke(main, ["design", str(RECIPE), "--json", "--payload-points", "1",
                                    "--plots", str(out / "plots"), "-o", str(out / "p.json")])
    assert res.exit_code == 0, res.output
    return res, out


def test_all_contract_keys_and_reload(json_run):
    from fltune.stages.design import load_params
    from fltune.params import ControllerParams
    res, out = json_run
    p = json.loads((out / "p.json").read_text())
    assert json.loads(res.stdout) == p        # --json: the machine-readable result on stdout, too
    assert "band-pass" in res.stderr and "K_s" in res.stderr
    for key in CONTRACT_KEYS:
        _get(p, key)
    assert p["schema"] == "fltune-params/1"
    assert p["model"]["schema"] == "fltune-model/1" and "robot" in p["model"]
    for row in p["filter"]["sos"]:
        assert len(row) == 6 and row[3] == 1.0
    d = load_params(out / "p.json")
    cp = ControllerParams.from_design_dict(d)
    assert cp.strain_gain == p["strain_feedback"]["gain"]
    assert cp.kp == 150.0                     # PID taken from the robot file
    assert math.isinf(d["margins"]["joint_loop"]["gm_lower_db"]) or \
        isinstance(d["margins"]["joint_loop"]["gm_lower_db"], float)


def test_plots_written(json_run):
    _, out = json_run
    names = sorted(p.name for p in (out / "plots").iterdir())
    assert names == ["bode.png", "damping_vs_gain.png", "filter_bode.png", "joint_sensitivity.png",
                     "nyquist.png", "offset_map.png", "root_locus.png"]
    assert all((out / "plots" / n).stat().st_size > 1000 for n in names)


def test_band_contains_first_mode_and_filter_gain_reported(json_run):
    _, out = json_run
    p = json.loads((out / "p.json").read_text())
    f = p["filter"]
    for row in p["per_payload"]:
        assert f["low_hz"] < row["first_mode_hz"] < f["high_hz"]
        assert row["filter_gain_at_mode"] > 0.99
        assert row["filter_attenuation_at_second_mode_db"] > 6.0
    assert f["low_hz"] >= 2.3


def test_yaml_to_stdout_is_deterministic_and_keep_strain_gain(tmp_path):
    args = ["design", str(RECIPE), "--payload-points", "1", "--no-circle", "--keep-strain-gain"]
    r1 = CliRunner().invoke(main, args)
    r2 = CliRunner().invoke(main, args)
    assert r1.exit_code == 0, r1.output
    assert r1.stdout == r2.stdout
    p = yaml.safe_load(r1.stdout)
    assert p["strain_feedback"]["gain"] == 3500.0
    assert p["strain_feedback"]["source"].startswith("robot file")
    assert p["strain_feedback"]["user_gain"]["gain"] == 3500.0


def _robot_variant(tmp_path, **changes):
    data = yaml.safe_load(RECIPE.read_text())
    for dotted, v in changes.items():
        d = data
        keys = dotted.split(".")
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = v
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_human_band_above_first_mode_exit_2_with_remedy(tmp_path):
    out = tmp_path / "p.yaml"
    res = CliRunner().invoke(main, ["design", str(RECIPE), "--human-band-hz", "8", "--payload-points",
                                    "1", "-o", str(out)])
    assert res.exit_code == 2
    assert "human-interaction band" in res.stderr and "--human-band-hz" in res.stderr
    assert "Traceback" not in res.output
    assert not out.exists()


def test_low_sample_rate_exit_2_says_raise_sample_rate(tmp_path):
    path = _robot_variant(tmp_path, **{"controller.sample_rate": 40})
    res = CliRunner().invoke(main, ["design", str(path), "--payload-points", "1"])
    assert res.exit_code == 2
    assert "raise controller.sample_rate" in res.stderr
    assert res.stdout == ""


def test_bad_option_values_exit_2(tmp_path):
    res = CliRunner().invoke(main, ["design", str(RECIPE), "--filter-order", "3"])
    assert res.exit_code == 2 and "even band-pass order" in res.stderr


def test_load_params_rejects_other_schema(tmp_path):
    from fltune.stages.design import load_params
    from fltune.errors import InputError
    p = tmp_path / "x.yaml"
    p.write_text("schema: fltune-model/1\n")
    with pytest.raises(InputError, match="fltune-params/1"):
        load_params(p)
