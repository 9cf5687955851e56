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
    from fltune.stages.verify import run_verify
    return run_verify(base_params(), scenarios=["robustness"], linear=False, time_scale=TS)


def _robot():
    from fltune.model import Model
    return Model.from_dict(base_params()["model"]).robot


def test_corners_are_each_quantity_at_each_end_one_at_a_time():
    from fltune.stages.verify.robustness import corner_perturbations, uncertain_quantities
    robot = _robot()
    corners = corner_perturbations(robot)
    nom = corners[0]
    assert nom["corner"] == "nominal"
    keys = [q.key for q in uncertain_quantities(robot)]
    # the defaults (no uncertainty section in the test set's robot): every quantity the issue names
    assert keys == ["joint.rotor_inertia", "payload.mass", "link.youngs_modulus", "link.damping_ratio",
                    "joint.viscous_friction", "joint.coulomb_friction", "joint.static_friction",
                    "controller.delay_samples", "strain_gauge.gauge_factor"]
    assert len(corners) == 1 + 2 * len(keys)          # paper recipe: 0.02 kg inside [0, 0.05] kg
    J, E, z = robot.joint.rotor_inertia_kg_m2, robot.link.youngs_modulus_pa, robot.link.damping_ratio[0]
    ends = {"joint.rotor_inertia": (0.7 * J, 1.3 * J), "payload.mass": (0.0, 0.05),
            "link.youngs_modulus": (0.95 * E, 1.05 * E), "link.damping_ratio": (0.5 * z, 2.0 * z),
            "joint.viscous_friction": (0.025, 0.075), "joint.coulomb_friction": (0.05, 0.15),
            "joint.static_friction": (0.075, 0.225), "controller.delay_samples": (0, 2),
            "strain_gauge.gauge_factor": (1.9, 2.1)}
    seen = set()
    for c in corners[1:]:
        moved = [k for k in keys if c[k] != nom[k]]
        assert len(moved) == 1                          # one at a time, not the 2^n vertices
        k = moved[0]
        end = "min" if c[k] == pytest.approx(ends[k][0]) else "max"
        assert c[k] == pytest.approx(ends[k][0 if end == "min" else 1]) and c["corner"] == f"{k}={end}"
        assert c["delay_samples"] == (int(c[k]) if k == "controller.delay_samples" else 1)
        seen.add((k, end))
    assert seen == {(k, e) for k in ends for e in ("min", "max")}
    # today's perturbation keys stay beside the path keys, consistent with them
    assert set(nom) >= {"kind", "index", "payload_mass_kg", "youngs_factor", "damping_factor",
                        "friction_factor", "delay_samples"}
    emax = [c for c in corners if c["corner"] == "link.youngs_modulus=max"][0]
    assert emax["youngs_factor"] == pytest.approx(1.05) and emax["payload_mass_kg"] == nom["payload.mass"]


def test_a_new_uncertain_quantity_is_one_entry_of_the_uncertainty_section():
    from fltune.robot import robot_from_dict
    from fltune.uncertainty import default_uncertainty, uncertainty_to_dict
    from fltune.stages.verify import robustness as R
    robot = _robot()
    n0 = len(R.corner_perturbations(robot))
    d = robot.to_dict()
    d["uncertainty"] = {**uncertainty_to_dict(default_uncertainty(robot)),
                        "payload.inertia": {"range": [0.0, 2e-4]}}
    robot2 = robot_from_dict(d)
    corners = R.corner_perturbations(robot2)
    assert len(corners) == n0 + 2                      # nominal 1e-7 kg m^2: both ends off nominal
    hi = [c for c in corners if c["corner"] == "payload.inertia=max"][0]
    assert R.perturbed_robot(robot2, hi).payload.inertia_kg_m2 == pytest.approx(2e-4)
    assert 0.0 <= R.sample_perturbation(robot2, 0, 1)["payload.inertia"] <= 2e-4


def test_robust_tip_error_with_the_payload_told_and_without(robust_default):
    """Paper recipe with its payload schedule: told each corner's payload (set_payload), the tip error
    stays far below the static deflection change; told the nominal payload instead, it is at least that
    change (the 5.6 mm of issue 13 at full length), and the nominal-payload figure misses 2 mm."""
    from fltune.model import build_model
    c = {x.name: x for x in robust_default.checks}
    tip = c["robustness.tip_error_max_m"]
    assert tip.limit == pytest.approx(0.002)
    assert robust_default.requirements.sources["robust_tip_error_m"] == "derived"
    worst = robust_default.scenarios["robustness"]["worst"]
    assert worst["tip_error_max_m"]["value"] == pytest.approx(tip.value)
    # statics: the deflection the nominal-payload feed-forward leaves uncompensated at each payload end
    robot = _robot()
    w_nom = abs(build_model(robot).gravity.tip_deflection_m)
    holds = [s["to_rad"] for s in robust_default.definitions["robustness"]["steps"]]
    by_corner = {s["perturbation"]["corner"]: s["metrics"] for s in robust_default.scenarios["robustness"]["samples"]}
    for end, m in (("min", 0.0), ("max", 0.05)):
        w = abs(build_model(robot.with_payload_mass(m)).gravity.tip_deflection_m)
        floor = abs(w - w_nom) * min(math.cos(a) for a in holds)
        assert floor > 0.002                              # statics alone miss the 2 mm requirement
        mt = by_corner[f"payload.mass={end}"]
        assert mt["payload_told_kg"] == pytest.approx(m)
        assert mt["tip_error_max_m_nominal_payload"] >= 0.9 * floor
        # told the payload, the schedule removes at least half of the static change (short horizon here)
        assert mt["tip_error_max_m_nominal_payload"] - mt["tip_error_max_m"] >= 0.5 * floor
    assert worst["tip_error_max_m_nominal_payload"]["value"] > 0.002
    assert worst["tip_error_max_m_nominal_payload"]["sample"]["corner"].startswith("payload.mass=")


def test_corners_run_collision_and_push_and_every_sample_free_motion(robust_default):
    from fltune.stages.verify.robustness import corner_perturbations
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
    from fltune.stages.verify import run_verify
    from fltune.stages.verify.report import robust_requirement_rows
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
    from fltune.stages.verify.report import render_html
    assert "nominal only" in render_html(r, {})


def test_marked_requirement_bad_input():
    from fltune.errors import InputError
    from fltune.stages.verify.requirements import resolve_requirements
    from fltune.model import Model
    for bad in ({"tip_error_m": {"value": 0.002, "nominal_only": "yes"}},
                {"tip_error_m": {"nominal_only": True}},
                {"joint_gain_margin_db": {"value": 6.0, "nominal_only": True}}):
        p = _with_requirements(bad)
        m = Model.from_dict(p["model"])
        with pytest.raises(InputError) as e:
            resolve_requirements(m.robot, m)
        assert "requirements." in str(e.value)


def test_each_corner_is_analysed_with_its_own_torque_delay(robust_default):
    """The linear figures of a robustness run come from the loop with that run's own delay (0, 1 or 2
    samples here), not from a one-sample stand-in: recomputed from the perturbed model at that delay
    and at the others, each corner's recorded first-mode damping is the one of its own delay (the
    spectral radius is a slow mode's, which the delay leaves nearly alone)."""
    from fltune.stages.verify.linear_checks import loop_analysis
    from fltune.stages.verify.runner import _model_for
    from fltune.uncertainty import scale_model_strain, strain_scale
    params = base_params()
    samples = {s["perturbation"]["corner"]: s for s in robust_default.scenarios["robustness"]["samples"]}
    nominal_robot = _model_for(params, None)[0].robot
    delays = set()
    for corner in ("controller.delay_samples=min", "nominal", "controller.delay_samples=max"):
        s = samples[corner]
        d = int(s["perturbation"]["delay_samples"])
        delays.add(d)
        model, _ = _model_for(params, s["perturbation"])
        model = scale_model_strain(model, strain_scale(nominal_robot, s["perturbation"]))
        la = {k: loop_analysis(model, params, delay=k, margins=False) for k in (0, 1, 2)}
        zeta = {k: a["first_mode_damping_ratio"] for k, a in la.items()}
        assert s["metrics"]["linear_first_mode_damping_ratio"] == pytest.approx(zeta[d], rel=1e-12), corner
        assert s["metrics"]["linear_spectral_radius"] == pytest.approx(la[d]["spectral_radius"], rel=1e-12)
        assert all(abs(zeta[d] - zeta[k]) > 1e-3 * zeta[d] for k in zeta if k != d), zeta
    assert delays == {0, 1, 2}
