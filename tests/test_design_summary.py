"""Summary builders outside the CLI: tune's JSON and text from one function; recipe vs fltune gains."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def comparison():
    from fltune.stages.design.compare import compare_gains
    from fltune.model import load_model
    return compare_gains(load_model(ROOT / "recipes" / "paper-al-beam.yaml"), payload_points=1,
                         circle=False, sweep_points=40)


def test_side_by_side_shows_both_gain_sets_and_verdicts(comparison):
    from fltune.stages.design.compare import side_by_side_lines
    d = comparison.to_dict({"recipe": False, "fltune": True})
    assert d["recipe"]["kp"] == 150.0 and d["fltune"]["kp"] != 150.0
    assert d["recipe"]["joint_speed_peak_ratio_rigid"] > 1.05 >= d["fltune"]["joint_speed_peak_ratio_rigid"]
    text = "\n".join(side_by_side_lines(comparison, {"recipe": False, "fltune": True}))
    assert "150" in text and f"{d['fltune']['kp']:.4g}" in text
    assert "FAILED" in text and "PASSED" in text


def test_tune_summary_json_and_text_agree(comparison, tmp_path):
    from fltune.model import load_model
    from fltune.tune_summary import summary_text, tune_summary
    model = load_model(ROOT / "recipes" / "paper-al-beam.yaml")
    params = comparison.fltune
    chk = [SimpleNamespace(name="a", passed=True, kind="simulation"),
           SimpleNamespace(name="b", passed=False, kind="linear"),
           SimpleNamespace(name="c", passed=True, kind="restated")]
    result = SimpleNamespace(passed=False, checks=chk, paper_comparison=[{"claim": "x", "reappeared": True}])
    js, rows = tune_summary(robot=model.robot, path=ROOT / "recipes" / "paper-al-beam.yaml", model=model,
                            params=params, result=result, out=tmp_path, exported=[],
                            timings={"design_s": 1.0}, comparison=comparison.to_dict())
    text = "\n".join(summary_text(rows))
    verdict = "FAILED (1 of 2 independent checks failed; 1 design constraint re-checked, all hold)"
    assert js["failed_checks"] == ["b"] and verdict in text and js["verdict"] == f"verify: {verdict}"
    assert "True" not in text and "False" not in text and "certified: no" in text   # yes/no
    assert js["gains"]["kp"] == params["vbpsmc"]["kp"] and f"{params['vbpsmc']['kp']:g}" in text
    assert js["gain_comparison"]["recipe"]["kp"] == 150.0
