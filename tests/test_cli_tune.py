"""``fltune tune``: the whole pipeline on the bundled paper recipe (short verify horizon), bad input.

Budget: ~40 s (one design + short verify + export).
"""

from __future__ import annotations

import json
import math

import yaml
from click.testing import CliRunner

from fltune.cli.main import main
from fltune.cli.tune import bundled_recipe


def test_tune_default_recipe_writes_every_artefact(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["tune", "--out", str(out), "--monte-carlo", "0", "--jobs", "1",
                                  "--time-scale", "0.25"], catch_exceptions=False)
    assert r.exit_code in (0, 1), r.output
    assert "tune summary" in r.stdout and "paper-al-beam" in r.stdout   # the summary on stdout
    summary = json.loads((out / "tune-summary.json").read_text())
    assert summary["robot"] == str(bundled_recipe())
    assert (r.exit_code == 0) == summary["passed"]
    model = yaml.safe_load((out / "model.yaml").read_text())
    params = yaml.safe_load((out / "params.yaml").read_text())
    assert model["schema"] == "fltune-model/1" and params["schema"] == "fltune-params/1"
    # the first clamped mode of the paper's bench is 6.5 Hz (paper footnote 1); the recipe was sized for it
    assert abs(model["modes"][0]["frequency_hz"] - 6.5) < 0.2
    metrics = json.loads((out / "verify" / "metrics.json").read_text())
    assert metrics["passed"] == summary["passed"]
    assert set(metrics["scenarios"]) == {"free_motion", "collision", "human_push", "robustness"}
    assert (out / "verify" / "report.html").stat().st_size > 10_000
    exported = summary["artefacts"]["exports"]
    if not summary["passed"]:  # a failed verify writes no export (test_export_gating: --allow-unverified)
        assert exported == [] and not (out / "export").exists()
        return
    assert any(p.endswith(".h") for p in exported) and any(p.endswith("ros2.yaml") for p in exported)
    for rel in exported:
        assert (out / rel).is_file()
    # the exported runtime values are the designed ones
    flat = yaml.safe_load((out / "export" / "fltune_params.yaml").read_text())
    text = json.dumps(flat)
    assert math.isfinite(params["strain_feedback"]["gain"]) and str(params["vbpsmc"]["kp"]).rstrip("0").rstrip(".") in text


def test_tune_bad_robot_exit_2_and_nothing_written(tmp_path):
    bad = tmp_path / "robot.yaml"
    bad.write_text(bundled_recipe().read_text().replace("length: 0.5", "length: -0.5"))
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["tune", str(bad), "--out", str(out)])
    assert r.exit_code == 2
    assert "fltune: error:" in r.stderr and "link.length" in r.stderr and "Traceback" not in r.output
    assert not out.exists() or not any(out.iterdir())
