"""No limit of verify depends on the run it judges.

Every check's limit is a function of the requirements alone (the robot file's section, its documented
defaults and ``--require``): changing the parameter set (V, K_s, the band) leaves every limit where
it was, and every limit equals the value this test derives from the resolved requirements by its own
table. The robustness damping floor judges every sample with the same number (the former
normalisation by the sample's damping factor turned a failing 0.00239 into a passing 0.0045).
"""

from __future__ import annotations

import math

import pytest

from verify_sabotage_sets import CONFIGS, base_params, checks_by_name, verify


def _req(overrides):
    from fltune.model import Model
    from fltune.stages.verify.requirements import resolve_requirements
    model = Model.from_dict(base_params()["model"])
    return model, resolve_requirements(model.robot, model, overrides=overrides)


def expected_limit(name: str, req) -> float:
    """The limit of check ``name`` from the requirements alone (this test's own table)."""
    from fltune.stages.verify.runner import FINAL_ERROR_LIMIT_RAD
    leaf = name.rsplit(".", 1)[-1]
    if leaf in ("stable", "stable_with_delay", "filter_band_contains_first_mode", "finite", "all_finite",
                "linear_stable"):
        return 1.0
    if "velocity" in leaf:
        return req["max_joint_speed_rad_s"] * (1.0 + req["velocity_tolerance"])
    if name == "robustness.tip_error_max_m":
        return req["robust_tip_error_m"]
    if name == "robustness.final_error_rad":
        return FINAL_ERROR_LIMIT_RAD
    table = {"tip_error_max_m": "tip_error_m", "residual_vibration_strain": "residual_vibration_strain",
             "recovery_overshoot_rad": "recovery_overshoot_rad", "min_damping_ratio": "min_damping_ratio",
             "min_damping_ratio_relative": "min_damping_ratio_relative",
             "first_mode_damping_ratio": "first_mode_damping_ratio",
             "strain_gain_margin_db": "strain_gain_margin_db", "strain_phase_margin_deg": "strain_phase_margin_deg",
             "joint_gain_margin_db": "joint_gain_margin_db", "joint_phase_margin_deg": "joint_phase_margin_deg",
             "peak_contact_force_n": "max_contact_force_n", "joint_range_exceeded_rad": "joint_range_exceeded_rad"}
    return req[table[leaf]]


@pytest.mark.parametrize("sabotage", ["v_tripled", "ks_flipped", "band_3x"])
def test_limits_do_not_move_with_the_set_judged(sabotage):
    _, good = verify("none", "full")
    _, bad = verify(sabotage, "full")
    g, b = checks_by_name(good), checks_by_name(bad)
    common = set(g) & set(b)
    assert len(common) == len(g)          # the same checks run on the sabotaged set
    moved = {n: (g[n]["limit"], b[n]["limit"]) for n in common if g[n]["limit"] != b[n]["limit"]}
    assert not moved
    assert bad["requirements"] == good["requirements"]


@pytest.mark.parametrize("config", sorted(CONFIGS))
def test_every_limit_is_derived_from_the_requirements(config):
    _, req = _req(CONFIGS[config][1])
    _, d = verify("none", config)
    for c in d["checks"]:
        assert c["limit"] == pytest.approx(expected_limit(c["name"], req), rel=1e-12), c["name"]


def test_joint_speed_limit_is_the_robot_files_v_not_the_sets():
    """V tripled in the set: the requirement stays the robot file's V = 3 rad/s (paper), 3.15 with 5 %."""
    model, req = _req({})
    assert req["max_joint_speed_rad_s"] == model.robot.controller.velocity_limit_rad_s == 3.0
    assert req.sources["max_joint_speed_rad_s"] == "derived"
    from fltune.stages.verify.runner import joint_speed_limit
    assert joint_speed_limit(req) == pytest.approx(3.15)
    _, req2 = _req({"max_joint_speed_rad_s": 2.0})
    assert joint_speed_limit(req2) == pytest.approx(2.1)


def _worst(zeta_min, damping_factor, structural=0.005):
    pert = {"kind": "monte-carlo", "index": 3, "payload_mass_kg": 0.02, "youngs_factor": 1.0,
            "damping_factor": damping_factor, "friction_factor": 1.0, "delay_samples": 1}
    zs = structural * damping_factor
    return {"linear_min_damping_ratio": {"value": zeta_min, "sample": pert},
            "linear_min_damping_ratio_relative": {"value": zeta_min / zs, "sample": pert},
            "all_finite": True, "all_linear_stable": True}


def test_raw_damping_below_the_floor_fails_and_the_relative_requirement_has_its_own_line():
    """The issue's numbers: a sample at half the structural damping with min pole damping 0.00239
    against the floor 0.0025 (half the paper recipe's smallest structural damping, 0.005) fails;
    relative to that sample's own structural damping (0.0025) it is 0.956 >= 0.5, on its own line."""
    from fltune.stages.verify.robustness import robustness_checks
    _, req = _req({})
    assert req["min_damping_ratio"] == pytest.approx(0.0025)
    assert req["min_damping_ratio_relative"] == pytest.approx(0.5)
    c = {x.name: x for x in robustness_checks(_worst(0.00239, 0.5), req, 0.05)}
    assert c["robustness.min_damping_ratio"].passed is False
    assert c["robustness.min_damping_ratio"].value == pytest.approx(0.00239)
    assert c["robustness.min_damping_ratio"].limit == pytest.approx(0.0025)
    assert c["robustness.min_damping_ratio_relative"].passed is True
    assert c["robustness.min_damping_ratio_relative"].value == pytest.approx(0.00239 / 0.0025)
    # the limits are the same numbers whatever sample is judged
    c2 = {x.name: x for x in robustness_checks(_worst(0.004, 2.0), req, 0.05)}
    assert {n: x.limit for n, x in c.items()} == {n: x.limit for n, x in c2.items()}
    # a relative damping below the relative requirement fails on its own line
    c3 = {x.name: x for x in robustness_checks(_worst(0.001, 1.0), req, 0.05)}
    assert c3["robustness.min_damping_ratio_relative"].passed is False
    assert math.isclose(c3["robustness.min_damping_ratio_relative"].value, 0.2)
