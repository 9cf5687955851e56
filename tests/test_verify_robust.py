"""Requirements over the declared uncertainty: corners one at a time, the scenarios they run, nominal_only.

Physics reference: the robustness tip error at the heaviest payload corner is at least the change of the
static gravity deflection that the feed-forward (computed for the nominal payload) does not know about,
from the model's statics (closed form, E2) at both payloads.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import pytest

from verify_sabotage_sets import base_params

TS = 0.3


@pytest.fixture(scope="module")
def robust_default():
    """Robustness with the paper recipe's own requirements (no bench overrides)."""
    from fltune.verify import run_verify
    return run_verify(base_params(), scenarios=["robustness"], linear=False, time_scale=TS)


def _robot():
    from fltune.model import Model
    return Model.from_dict(base_params()["model"]).robot


def test_corners_are_each_quantity_at_each_end_one_at_a_time():
    from fltune.verify.robustness import UNCERTAIN, corner_perturbations
    robot = _robot()
    corners = corner_perturbations(robot)
    nom = corners[0]
    assert nom["corner"] == "nominal"
    keys = [q.key for q in UNCERTAIN]
    assert keys == ["payload_mass_kg", "youngs_factor", "damping_factor", "friction_factor"]
    assert len(corners) == 1 + 2 * len(keys)          # paper recipe: 0.02 kg inside [0, 0.05] kg
    ends = {"payload_mass_kg": (0.0, 0.05), "youngs_factor": (0.95, 1.05), "damping_factor": (0.5, 2.0),
            "friction_factor": (0.5, 1.5)}
    seen = set()
    for c in corners[1:]:
        moved = [k for k in keys if c[k] != nom[k]]
        assert len(moved) == 1                          # one at a time, not the 2^n vertices
        k = moved[0]
        assert c[k] in ends[k] and c["corner"] == f"{k}={'min' if c[k] == ends[k][0] else 'max'}"
        assert c["delay_samples"] == 1
        seen.add((k, c[k]))
    assert seen == {(k, v) for k, e in ends.items() for v in e}
    # the perturbation contract keys stay
    assert set(nom) >= {"kind", "index", "payload_mass_kg", "youngs_factor", "damping_factor",
                        "friction_factor", "delay_samples"}


def test_a_new_uncertain_quantity_is_one_table_entry(monkeypatch):
    from fltune.verify import robustness as R
    extra = R.Uncertain("hub_inertia_factor", "hub inertia factor", lambda r: 1.0, lambda r: (0.8, 1.2),
                        "uniform", lambda r, f: dataclasses.replace(
                            r, joint=dataclasses.replace(r.joint, hub_inertia_kg_m2=r.joint.hub_inertia_kg_m2 * f)))
    robot = _robot()
    n0 = len(R.corner_perturbations(robot))
    monkeypatch.setattr(R, "UNCERTAIN", R.UNCERTAIN + (extra,))
    corners = R.corner_perturbations(robot)
    assert len(corners) == n0 + 2
    hi = [c for c in corners if c["corner"] == "hub_inertia_factor=max"][0]
    assert R.perturbed_robot(robot, hi).joint.hub_inertia_kg_m2 == pytest.approx(1.2 * robot.joint.hub_inertia_kg_m2)
    assert 0.8 <= R.sample_perturbation(robot, 0, 1)["hub_inertia_factor"] <= 1.2


def test_robust_tip_error_is_on_by_default_and_fails_at_the_heavy_payload(robust_default):
    """Paper recipe: the worst payload corner misses the 2 mm requirement (5.6 mm at full length)."""
    from fltune.model import build_model
    c = {x.name: x for x in robust_default.checks}
    tip = c["robustness.tip_error_max_m"]
    assert tip.passed is False and tip.limit == pytest.approx(0.002)
    assert robust_default.requirements.sources["robust_tip_error_m"] == "derived"
    worst = robust_default.scenarios["robustness"]["worst"]["tip_error_max_m"]
    assert worst["sample"]["corner"] in ("payload_mass_kg=min", "payload_mass_kg=max")
    assert worst["value"] == pytest.approx(tip.value)
    # statics: the deflection the nominal-payload feed-forward leaves uncompensated at each payload end
    robot = _robot()
    w_nom = abs(build_model(robot).gravity.tip_deflection_m)
    holds = [s["to_rad"] for s in robust_default.definitions["robustness"]["steps"]]
    by_corner = {s["perturbation"]["corner"]: s["metrics"]["tip_error_max_m"]
                 for s in robust_default.scenarios["robustness"]["samples"]}
    for end, m in (("min", 0.0), ("max", 0.05)):
        w = abs(build_model(robot.with_payload_mass(m)).gravity.tip_deflection_m)
        floor = abs(w - w_nom) * min(math.cos(a) for a in holds)
        assert floor > 0.002                              # statics alone miss the 2 mm requirement
        assert by_corner[f"payload_mass_kg={end}"] >= 0.9 * floor
    # the verdict and the report name it as a failed robust requirement
    from fltune.verify.report import robust_requirement_rows
    rows = [r for r in robust_requirement_rows(robust_default) if r["check"] == "robustness.tip_error_max_m"]
    assert rows and rows[0]["passed"] is False and worst["sample"]["corner"] in rows[0]["note"]


def test_corners_run_collision_and_push_and_every_sample_free_motion(robust_default):
    from fltune.verify.robustness import corner_perturbations
    rb = robust_default.scenarios["robustness"]
    n_corners = len(corner_perturbations(_robot()))
    assert rb["n_corners"] == n_corners and rb["n_samples"] == n_corners     # no Monte Carlo here
    for nm in ("collision", "human_push"):
        runs = rb["corners"][nm]["runs"]
        assert [r["perturbation"]["corner"] for r in runs] == [c["corner"] for c in corner_perturbations(_robot())]
    assert robust_default.definitions["robustness"]["corner_scenarios"] == ["collision", "human_push"]
    names = {x.name for x in robust_default.checks}
    assert {"robustness.collision.max_free_joint_velocity_rad_s", "robustness.collision.recovery_overshoot_rad",
            "robustness.human_push.max_recovery_velocity_rad_s", "robustness.human_push.recovery_overshoot_rad",
            "robustness.human_push.residual_vibration_strain"} <= names
    # collision is not in the scenario list: no nominal collision check, no collision table
    assert "collision" not in robust_default.scenarios and not any(n.startswith("collision.") for n in names)


def _with_requirements(req_section):
    p = copy.deepcopy(base_params())
    p["model"]["robot"]["requirements"] = {**p["model"]["robot"].get("requirements", {}), **req_section}
    return p


def test_nominal_only_skips_the_robust_check_and_says_so():
    from fltune.verify import run_verify
    from fltune.verify.report import robust_requirement_rows
    p = _with_requirements({"tip_error_m": {"value": 0.002, "nominal_only": True}})
    r = run_verify(p, scenarios=["free_motion", "robustness"], linear=False, time_scale=TS)
    names = {c.name for c in r.checks}
    assert "robustness.tip_error_max_m" not in names
    nominal = [c for c in r.checks if c.name == "free_motion.fl-vb-psmc.tip_error_max_m"][0]
    assert nominal.limit == pytest.approx(0.002)
    d = r.to_dict()["requirements"]
    assert d["tip_error_m"]["nominal_only"] is True and d["max_joint_speed_rad_s"]["nominal_only"] is False
    row = [x for x in robust_requirement_rows(r) if x["key"] == "tip_error_m"][0]
    assert row["status"] == "nominal only" and "nominal_only" in row["note"]
    from fltune.verify.report import render_html
    assert "nominal only" in render_html(r, {})


def test_marked_requirement_bad_input():
    from fltune.errors import InputError
    from fltune.verify.requirements import resolve_requirements
    from fltune.model import Model
    for bad in ({"tip_error_m": {"value": 0.002, "nominal_only": "yes"}},
                {"tip_error_m": {"nominal_only": True}},
                {"joint_gain_margin_db": {"value": 6.0, "nominal_only": True}}):
        p = _with_requirements(bad)
        m = Model.from_dict(p["model"])
        with pytest.raises(InputError) as e:
            resolve_requirements(m.robot, m)
        assert "requirements." in str(e.value)
