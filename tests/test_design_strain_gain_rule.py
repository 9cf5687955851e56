"""The robot file's K_s: kept when it meets every constraint, replaced (one stderr warning naming both
values, the constraint and the payload) when it does not, kept regardless with --keep-strain-gain.
Both sides of the constraint boundary K_feas found by the optimiser's bisection."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECIPE = ROOT / "recipes" / "paper-al-beam.yaml"
FAST = dict(payload_points=1, circle=False, sweep_points=40)


@pytest.fixture(scope="module")
def base():
    from fltune.stages.design import design_parameters
    from fltune.model import load_model
    model = load_model(RECIPE)
    return model, design_parameters(model, **FAST)


def _with_gain(model, k):
    r = model.robot
    return dataclasses.replace(model, robot=dataclasses.replace(
        r, controller=dataclasses.replace(r.controller, strain_gain=k)))


def test_gain_inside_the_boundary_is_kept(base):
    from fltune.stages.design import design_parameters
    model, p0 = base
    kf = p0["strain_feedback"]["feasible_max_gain"]
    k = 0.9 * kf
    p = design_parameters(_with_gain(model, k), **FAST)
    sf = p["strain_feedback"]
    assert sf["gain"] == k and sf["source"].startswith("robot file (meets")
    assert sf["user_gain"]["meets_constraints"] and sf["user_gain"]["first_violation"] is None
    assert not any("controller.strain_gain K_s" in w for w in p["warnings"])
    # the kept gain really meets the margins the constraint set names
    row = p["per_payload"][0]
    assert row["strain_loop_pm_deg"] >= 45.0 and row["strain_loop_gm_db"] >= 6.0


def test_gain_beyond_the_boundary_is_replaced_with_one_warning(base, tmp_path):
    from click.testing import CliRunner
    from fltune.cli.main import main
    from fltune.fileio import dump_yaml, read_yaml
    model, p0 = base
    sf0 = p0["strain_feedback"]
    kf = sf0["feasible_max_gain"]
    k = 1.08 * kf
    d = read_yaml(RECIPE)
    d["controller"]["strain_gain"] = k
    f = tmp_path / "robot.yaml"
    f.write_text(dump_yaml(d))
    res = CliRunner().invoke(
        main, ["design", str(f), "--payload-points", "1", "--no-circle", "--json", "-o",
               str(tmp_path / "p.json")])
    assert res.exit_code == 0, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if "controller.strain_gain K_s" in ln]
    assert len(lines) == 1
    line = lines[0]
    assert f"{k:.5g}" in line and f"{sf0['gain']:.5g}" in line
    limit = sf0["optimum_worst_payload"]["limit_constraint"]
    assert limit in line and "payload 0.02 kg" in line
    from fltune.params import load_params
    p = load_params(tmp_path / "p.json")
    assert p["strain_feedback"]["source"] == "optimiser"
    assert p["strain_feedback"]["gain"] == pytest.approx(sf0["gain"], rel=1e-3)
    assert p["strain_feedback"]["user_gain"]["first_violation"]["constraint"] == limit


def test_keep_strain_gain_keeps_it_regardless_and_records_the_source(base):
    from fltune.stages.design import design_parameters
    model, p0 = base
    k = 1.5 * p0["strain_feedback"]["feasible_max_gain"]
    p = design_parameters(_with_gain(model, k), keep_strain_gain=True, **FAST)
    assert p["strain_feedback"]["gain"] == k
    assert p["strain_feedback"]["source"] == "robot file (--keep-strain-gain)"
    assert p["strain_feedback"]["user_gain"]["violations"]


def test_nominal_and_worst_payload_optima_are_reported():
    """Over the payload range the optimum is limited by the empty link; at the nominal payload
    alone the feasible range is wider (the issue's 751 vs ~1100)."""
    from fltune.stages.design import design_parameters
    from fltune.model import load_model
    p = design_parameters(load_model(RECIPE), payload_points=3, circle=False, sweep_points=40)
    on = p["strain_feedback"]["optimum_nominal_payload"]
    ow = p["strain_feedback"]["optimum_worst_payload"]
    assert on["payload_mass_kg"] == 0.02
    assert ow["binding_payload_mass_kg"] == 0.0
    assert on["feasible_max_gain"] > ow["feasible_max_gain"]
    assert on["limit_constraint"] and ow["limit_constraint"]
    assert p["strain_feedback"]["gain"] == pytest.approx(ow["gain"])
