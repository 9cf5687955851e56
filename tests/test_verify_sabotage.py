"""``fltune verify`` can fail: well-formed, internally consistent but wrong parameter sets, and one
constructed failing input for every check verify produces.

A sabotage passes only when (a) ``fltune verify`` exits 1 on it, (b) the named check fails on it and
(c) the same check passes on the unsabotaged design under the same requirements, so the failure is
the sabotage's doing. The requirements of each configuration are fixed in
tests/verify_sabotage_sets.py before any run. One design per process, short horizons
(``--time-scale 0.3``), every run cached: ~60-90 s on 2 cores.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from verify_sabotage_sets import (CONFIGS, base_params, checks_by_name, verify)

#: the issue's sabotages -> the checks that must catch each one (in the "full" configuration)
SABOTAGE_CAUGHT_BY = {
    "deflection_zeroed": ["free_motion.fl-vb-psmc.tip_error_max_m", "robustness.tip_error_max_m"],
    "ks_flipped": ["linear.stable", "robustness.linear_stable", "free_motion.fl-vb-psmc.residual_vibration_strain"],
    "v_tripled": ["free_motion.fl-vb-psmc.max_joint_velocity_rad_s", "collision.fl-vb-psmc.max_free_joint_velocity_rad_s",
                  "human_push.fl-vb-psmc.max_recovery_velocity_rad_s"],
    "h_x10": ["human_push.fl-vb-psmc.recovery_overshoot_rad", "robustness.human_push.recovery_overshoot_rad"],
    "band_3x": ["linear.filter_band_contains_first_mode", "robustness.min_damping_ratio"],
    "kd_halved": ["linear.joint_phase_margin_deg", "linear.first_mode_damping_ratio"],
    "torque_below_gravity": ["robustness.final_error_rad", "free_motion.fl-vb-psmc.tip_error_max_m"],
}


@pytest.mark.parametrize("sabotage", sorted(SABOTAGE_CAUGHT_BY))
def test_sabotaged_set_fails_verify_and_names_the_check(sabotage):
    code, d = verify(sabotage, "full")
    _, good = verify("none", "full")
    assert code == 1 and d["passed"] is False
    got, ref = checks_by_name(d), checks_by_name(good)
    for name in SABOTAGE_CAUGHT_BY[sabotage]:
        assert got[name]["passed"] is False, (sabotage, got[name])
        assert ref[name]["passed"] is True, ("the good set fails it too", ref[name])
    # at least one independent check caught it (a restated constraint alone is not evidence)
    assert any(not got[n]["passed"] and got[n]["kind"] != "restated" for n in SABOTAGE_CAUGHT_BY[sabotage])


def test_sabotaged_sets_are_consistent():
    """The moved band's SOS is the Butterworth design of its own edges; V tripled leaves the robot's V."""
    from verify_sabotage_sets import band_3x, v_tripled
    from scipy.signal import butter
    p = base_params()
    q = band_3x(p)
    f = q["filter"]
    sos = butter(f["order"] // 2, [f["low_hz"], f["high_hz"]], btype="bandpass", fs=q["sample_rate_hz"],
                 output="sos")
    assert np.allclose(np.asarray(f["sos"]), sos, rtol=1e-12, atol=1e-15)
    f1 = q["model"]["modes"][0]["frequency_hz"]
    assert f["center_hz"] == pytest.approx(3.0 * f1, rel=1e-9)
    assert not (f["low_hz"] <= f1 <= f["high_hz"])
    assert v_tripled(p)["model"]["robot"]["controller"]["velocity_limit"] == \
        p["model"]["robot"]["controller"]["velocity_limit"]


# ----------------------------------------------------------------------------------- every check can fail
def _diverged_free_motion(req_overrides):
    """A diverged free-motion run (NaN in the joint angle), judged by verify's nominal checks."""
    from fltune.model import Model
    from fltune.stages.verify.requirements import resolve_requirements
    from fltune.stages.verify.runner import nominal_checks
    _, good = verify("none", "full")
    m = dict(good["scenarios"]["free_motion"]["fl-vb-psmc"])
    th = np.array([0.0, 0.1, np.nan])
    m["finite"] = bool(np.all(np.isfinite(th)))
    model = Model.from_dict(base_params()["model"])
    req = resolve_requirements(model.robot, model, overrides=req_overrides)
    return nominal_checks({"free_motion": {"fl-vb-psmc": m}}, req)


def _diverged_sample(req_overrides):
    """One robustness sample whose simulation diverged, beside the good ones."""
    from fltune.model import Model
    from fltune.stages.verify.requirements import resolve_requirements
    from fltune.stages.verify.robustness import aggregate, robustness_checks
    from fltune.stages.verify.runner import FINAL_ERROR_LIMIT_RAD
    _, good = verify("none", "full")
    samples = [dict(s) for s in good["scenarios"]["robustness"]["samples"]]
    bad = {"perturbation": samples[-1]["perturbation"], "metrics": {**samples[-1]["metrics"], "finite": False}}
    model = Model.from_dict(base_params()["model"])
    req = resolve_requirements(model.robot, model, overrides=req_overrides)
    return robustness_checks(aggregate(samples + [bad]), req, FINAL_ERROR_LIMIT_RAD)


def _out_of_range(scenario):
    """A run of ``scenario`` whose joint went 0.1 rad beyond joint.range, judged by the nominal checks."""
    def make(req_overrides):
        from fltune.model import Model
        from fltune.stages.verify.requirements import resolve_requirements
        from fltune.stages.verify.runner import nominal_checks
        _, good = verify("none", "full")
        m = dict(good["scenarios"][scenario]["fl-vb-psmc"])
        theta = np.array([0.0, 1.0, model_range_hi() + 0.1])
        m["joint_range_exceeded_rad"] = float(max(0.0, theta.max() - model_range_hi()))
        model = Model.from_dict(base_params()["model"])
        req = resolve_requirements(model.robot, model, overrides=req_overrides)
        return nominal_checks({scenario: {"fl-vb-psmc": m}}, req)
    return make


def model_range_hi() -> float:
    from fltune.model import Model
    return float(Model.from_dict(base_params()["model"]).robot.joint.range_rad[1])


#: check -> (sabotage, configuration where it fails, configuration where the good set passes it),
#: or a callable (requirements) -> checks, for the two "finite" checks that no well-formed set fails
#: (a bounded torque keeps every simulation finite): there the constructed input is a diverged run.
FAILING = {
    "linear.stable": ("ks_flipped", "full", "full"),
    "linear.stable_with_delay": ("ks_flipped", "full", "full"),
    "linear.min_damping_ratio": ("ks_flipped", "full", "full"),
    "linear.first_mode_damping_ratio": ("kd_halved", "full", "full"),
    "linear.filter_band_contains_first_mode": ("band_3x", "full", "full"),
    "linear.strain_gain_margin_db": ("kd_halved", "full", "full"),
    "linear.strain_phase_margin_deg": ("h_x10", "full", "full"),
    "linear.joint_gain_margin_db": ("ks_flipped", "full", "full"),
    "linear.joint_phase_margin_deg": ("kd_halved", "full", "full"),
    "free_motion.fl-vb-psmc.tip_error_max_m": ("deflection_zeroed", "full", "full"),
    "free_motion.fl-vb-psmc.max_joint_velocity_rad_s": ("v_tripled", "full", "full"),
    "free_motion.fl-vb-psmc.residual_vibration_strain": ("ks_flipped", "full", "full"),
    "free_motion.fl-vb-psmc.finite": _diverged_free_motion,
    "collision.fl-vb-psmc.max_free_joint_velocity_rad_s": ("v_tripled", "full", "full"),
    "collision.fl-vb-psmc.recovery_overshoot_rad": ("v_tripled", "collision", "collision"),
    "collision.fl-vb-psmc.peak_contact_force_n": ("none", "contact_floor", "collision"),
    "human_push.fl-vb-psmc.recovery_overshoot_rad": ("h_x10", "full", "full"),
    "human_push.fl-vb-psmc.max_recovery_velocity_rad_s": ("v_tripled", "full", "full"),
    "human_push.fl-vb-psmc.residual_vibration_strain": ("ks_flipped", "full", "full"),
    "free_motion.fl-vb-psmc.joint_range_exceeded_rad": _out_of_range("free_motion"),
    "collision.fl-vb-psmc.joint_range_exceeded_rad": _out_of_range("collision"),
    "human_push.fl-vb-psmc.joint_range_exceeded_rad": _out_of_range("human_push"),
    "robustness.all_finite": _diverged_sample,
    "robustness.linear_stable": ("ks_flipped", "full", "full"),
    "robustness.max_joint_velocity_rad_s": ("v_tripled", "full", "full"),
    "robustness.residual_vibration_strain": ("ks_flipped", "full", "full"),
    "robustness.final_error_rad": ("torque_below_gravity", "full", "full"),
    "robustness.tip_error_max_m": ("deflection_zeroed", "full", "full"),
    "robustness.min_damping_ratio": ("band_3x", "full", "full"),
    "robustness.min_damping_ratio_relative": ("ks_flipped", "full", "full"),
    "robustness.collision.max_free_joint_velocity_rad_s": ("v_tripled", "full", "full"),
    "robustness.collision.recovery_overshoot_rad": ("torque_below_gravity", "full", "full"),
    "robustness.human_push.max_recovery_velocity_rad_s": ("v_tripled", "full_push_speed", "full_push_speed"),
    "robustness.human_push.recovery_overshoot_rad": ("h_x10", "full", "full"),
    "robustness.human_push.residual_vibration_strain": ("ks_flipped", "full", "full"),
}


@pytest.mark.parametrize("check", sorted(FAILING))
def test_every_check_has_an_input_that_fails_it(check):
    how = FAILING[check]
    if callable(how):
        from fltune.stages.verify.checks import Check
        req = CONFIGS["full"][1]
        bad = {c.name: c for c in how(req)}
        assert isinstance(bad[check], Check) and bad[check].passed is False
        good = checks_by_name(verify("none", "full")[1])
        assert good[check]["passed"] is True
        return
    sabotage, cfg_fail, cfg_pass = how
    code, d = verify(sabotage, cfg_fail)
    c = checks_by_name(d)[check]
    assert code == 1 and c["passed"] is False, c
    assert math.isfinite(c["limit"])
    good = checks_by_name(verify("none", cfg_pass)[1])[check]
    assert good["passed"] is True, ("the good set fails it too", good)
    assert good["limit"] == c["limit"] or cfg_fail != cfg_pass


def test_every_check_verify_produces_has_a_failing_input():
    """A new check without a failing input in FAILING fails here."""
    produced = set()
    for cfg in CONFIGS:
        produced |= set(checks_by_name(verify("none", cfg)[1]))
    assert produced == set(FAILING), (sorted(produced - set(FAILING)), sorted(set(FAILING) - produced))
