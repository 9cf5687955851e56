"""Paper claims (issue 11, item 5): applicability, like-with-like statistics, one margin rule, and
explanations whose numbers are the metrics of the run that produced them.

Synthetic metric dicts give known answers for the rules; one short verify run on the paper recipe
checks that every explanation quotes that run's own metrics.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest

import fltune
from fltune.stages.verify.paper import claim_features, paper_comparison
from fltune.stages.verify.requirements import Requirements

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"


def _req(**kw):
    v = {"velocity_tolerance": 0.05, "recovery_overshoot_rad": 0.0175, "tip_error_m": 0.002,
         "residual_vibration_strain": 2e-5, "claim_margin": 0.10, "collision_high_velocity_rad_s": 5.0}
    v.update(kw)
    return Requirements(v, {k: "default" for k in v})


def _coll_run(**kw):
    m = {"max_pre_contact_velocity_rad_s": 3.0, "max_approach_velocity_rad_s": 3.0,
         "peak_contact_force_n": 10.0, "contact_impulse_n_s": 10.0, "quasi_static_contact_force_n": 4.0,
         "raw_peak_contact_force_n": 200.0, "impact_velocity_rad_s": 3.0, "load_cell_bandwidth_hz": 30.0,
         "contact_strain_static": 1e-3, "contact_strain_max": 2e-3, "recovery_overshoot_rad": 0.0,
         "recovery_oscillations": 0, "recovery_max_v_c_rad_s": 0.5, "recovery_saturated_fraction": 0.1,
         "springback_max_joint_velocity_rad_s": 1.0, "torque_limit_nm": 2.0, "velocity_limit_rad_s": 3.0}
    m.update(kw)
    return m


def _scen():
    fm = {"max_joint_velocity_rad_s": 3.1, "max_proxy_velocity_rad_s": 3.0, "max_demanded_velocity_rad_s": 6.0,
          "tip_error_max_m": 0.5e-3, "tip_error_static_m": 0.1e-3, "residual_vibration_strain": 1e-6}
    return {
        "free_motion": {"fl-vb-psmc": dict(fm), "vb-psmc": {**fm, "residual_vibration_strain": 1e-4},
                        "vb-psmc-no-deflection": {**fm, "tip_error_max_m": 7e-3, "tip_error_static_m": 6.9e-3}},
        "collision": {"fl-vb-psmc": _coll_run(peak_contact_force_n=6.8, contact_impulse_n_s=6.8,
                                              contact_strain_static=0.8e-3),
                      "fl-vb-psmc-high-v": _coll_run(velocity_limit_rad_s=5.0, max_pre_contact_velocity_rad_s=5.0),
                      "psmc": _coll_run(max_pre_contact_velocity_rad_s=5.0),
                      "pd-sat": _coll_run(max_pre_contact_velocity_rad_s=5.3, recovery_overshoot_rad=0.1,
                                          recovery_oscillations=3)},
        "human_push": {"fl-vb-psmc": {"max_displacement_rad": 2.5, "recovery_overshoot_rad": 0.001,
                                      "recovery_oscillations": 0, "residual_vibration_strain": 1e-6,
                                      "max_recovery_velocity_rad_s": 3.0}},
    }


def by(out, word):
    return next(e for e in out if word in e["claim"])


def test_all_claims_reappear_on_paper_like_metrics():
    out = paper_comparison(_scen(), _req(), 3.0)
    for e in out:
        assert e["applicable"] is True and e["reappeared"] is True, e
        assert e["explanation"] == "" and e["evidence"] == []
        assert {"paper_value", "fltune_value", "margin", "rule", "statistic"} <= set(e)


def test_vacuous_premises_are_not_applicable():
    scen = _scen()
    for run in scen["collision"].values():
        run["velocity_limit_rad_s"] = math.inf
    out = paper_comparison(scen, _req(collision_high_velocity_rad_s=math.inf), math.inf)
    for word in ("joint speed stays at V", "keeps the joint speed at V", "Lowering V", "contact force",
                 "static link deformation"):
        e = by(out, word)
        assert e["applicable"] is False and e["reappeared"] is None and e["explanation"] == "", word
        assert "not applicable" in e["observed"]
    # the reference never asks for more than V: Fig. 5 has no premise either
    scen = _scen()
    scen["free_motion"]["fl-vb-psmc"]["max_demanded_velocity_rad_s"] = 2.0
    assert by(paper_comparison(scen, _req(), 3.0), "joint speed stays at V")["applicable"] is False
    # a torque-limited approach that never reaches V (heavy arm): V never binds in the collision move
    scen = _scen()
    for run in scen["collision"].values():
        run["max_pre_contact_velocity_rad_s"] = 1.2
    out = paper_comparison(scen, _req(), 3.0)
    for word in ("keeps the joint speed at V", "Lowering V"):
        assert by(out, word)["applicable"] is False and by(out, word)["reappeared"] is None, word
    # no contact: no force, deformation or recovery claim
    scen = _scen()
    for run in scen["collision"].values():
        run.update(contact_impulse_n_s=0.0, peak_contact_force_n=0.0, contact_strain_static=math.nan)
    out = paper_comparison(scen, _req(), 3.0)
    for word in ("contact force", "static link deformation", "After the release"):
        assert by(out, word)["applicable"] is False and by(out, word)["reappeared"] is None, word
    # scenarios not run: not evaluated (applicable None)
    e = by(paper_comparison({}, _req(), 3.0), "Fig. 6c")
    assert e["applicable"] is None and e["reappeared"] is None


def test_features_from_the_parameter_set():
    on = {"deflection": {"mode": "table", "table": {"theta_rad": [0, 1], "offset_rad": [0.01, 0.005]}},
          "strain_feedback": {"gain": 750.0}}
    assert claim_features(on) == {"deflection_compensation": True, "strain_feedback": True}
    off = {"deflection": {"mode": "off"}, "strain_feedback": {"gain": 0.0}}
    assert claim_features(off) == {"deflection_compensation": False, "strain_feedback": False}
    zeroed = copy.deepcopy(on)
    zeroed["deflection"]["table"]["offset_rad"] = [0.0, 0.0]
    assert claim_features(zeroed)["deflection_compensation"] is False
    out = paper_comparison(_scen(), _req(), 3.0, params=off)
    for word in ("Fig. 4a", "Fig. 4b"):
        assert by(out, word)["applicable"] is False and by(out, word)["reappeared"] is None


def test_fig4a_compares_max_error_with_max_error():
    # uncompensated: a large STATIC error but a max error barely above the compensated max: the
    # like-with-like comparison (max vs max, 4.8 % lower) does not reach the 10 % margin
    scen = _scen()
    scen["free_motion"]["fl-vb-psmc"]["tip_error_max_m"] = 1.0e-3
    scen["free_motion"]["vb-psmc-no-deflection"].update(tip_error_max_m=1.05e-3, tip_error_static_m=5e-3)
    e = by(paper_comparison(scen, _req(), 3.0), "Fig. 4a")
    assert e["reappeared"] is False
    assert e["fltune_value"] == pytest.approx(1.0e-3) and e["paper_value"] == pytest.approx(0.002)


def test_one_margin_rule_for_lower_than_claims():
    scen = _scen()
    # 0.3 % less static strain than PSMC and PD-sat: not "less deformation"
    scen["collision"]["fl-vb-psmc"]["contact_strain_static"] = 0.997e-3
    assert by(paper_comparison(scen, _req(), 3.0), "static link deformation")["reappeared"] is False
    # 15 % less: it reappears at the default margin, not at a 20 % margin
    scen["collision"]["fl-vb-psmc"]["contact_strain_static"] = 0.85e-3
    assert by(paper_comparison(scen, _req(), 3.0), "static link deformation")["reappeared"] is True
    assert by(paper_comparison(scen, _req(claim_margin=0.2), 3.0), "static link deformation")["reappeared"] is False
    # lowering V: the same rule
    scen["collision"]["fl-vb-psmc-high-v"]["contact_strain_static"] = 0.86e-3
    e = by(paper_comparison(scen, _req(), 3.0), "Lowering V")
    assert e["reappeared"] is False and e["margin"] == pytest.approx(0.10)
    assert "Static strain" in e["explanation"] and "0.00086" in e["explanation"]


def test_force_claim_needs_both_peak_and_impulse():
    scen = _scen()
    # peak 32 % lower (the paper's figure) but the impulse only 3 % lower: does not reappear
    scen["collision"]["fl-vb-psmc"]["contact_impulse_n_s"] = 9.7
    e = by(paper_comparison(scen, _req(), 3.0), "contact force")
    assert e["reappeared"] is False
    assert e["paper_value"] == pytest.approx(0.32) and "32 %" in e["paper"] and "32 %" in e["observed"]
    assert e["fltune_value"]["peak"] == pytest.approx(0.32) and e["fltune_value"]["impulse"] == pytest.approx(0.03)
    assert "impulse" in e["explanation"]
    # and the other way round
    scen["collision"]["fl-vb-psmc"].update(contact_impulse_n_s=6.8, peak_contact_force_n=9.5)
    assert by(paper_comparison(scen, _req(), 3.0), "contact force")["reappeared"] is False
    scen["collision"]["fl-vb-psmc"]["peak_contact_force_n"] = 8.9           # 11 % lower
    assert by(paper_comparison(scen, _req(), 3.0), "contact force")["reappeared"] is True


def _assert_explanations_quote_their_metrics(out, scen):
    n = 0
    for e in out:
        if e["reappeared"] is not False:
            assert e["evidence"] == [] and e["explanation"] == ""
            continue
        assert e["explanation"], e["claim"]
        assert e["evidence"], e["claim"]
        for it in e["evidence"]:
            v = float(scen[it["scenario"]][it["run"]][it["metric"]])
            assert it["value"] == v or (math.isnan(v) and math.isnan(it["value"]))
            assert format(v * it["scale"], it["format"]) in e["explanation"], (e["claim"], it)
            n += 1
    return n


def test_explanations_quote_the_metrics_synthetic():
    scen = _scen()
    for run in scen["collision"].values():                   # nothing reappears in the collision
        run.update(peak_contact_force_n=10.0, contact_impulse_n_s=10.0, contact_strain_static=1e-3,
                   recovery_overshoot_rad=0.05, recovery_oscillations=1, max_pre_contact_velocity_rad_s=3.4)
    scen["free_motion"]["fl-vb-psmc"]["max_joint_velocity_rad_s"] = 3.4
    out = paper_comparison(scen, _req(), 3.0)
    assert _assert_explanations_quote_their_metrics(out, scen) > 10
    assert "encoder" not in by(out, "Fig. 5")["explanation"]          # not in the paper


@pytest.mark.slow
def test_explanations_quote_the_metrics_of_a_real_run():
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.verify import run_verify
    params = design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)
    res = run_verify(params, scenarios=["free_motion", "collision"], time_scale=0.3, linear=False)
    out, scen = res.paper_comparison, res.scenarios
    assert any(e["reappeared"] is False for e in out)
    _assert_explanations_quote_their_metrics(out, scen)
    co = scen["collision"]
    e = by(out, "contact force")
    assert e["fltune_value"]["peak"] == pytest.approx(
        1 - co["fl-vb-psmc"]["peak_contact_force_n"] / co["pd-sat"]["peak_contact_force_n"])
    assert e["fltune_value"]["impulse"] == pytest.approx(
        1 - co["fl-vb-psmc"]["contact_impulse_n_s"] / co["pd-sat"]["contact_impulse_n_s"])
    # the windows are stated in the report's definitions
    d = res.definitions["collision"]
    assert {"impact_transient_s", "springback_s", "windows", "load_cell_bandwidth_hz"} <= set(d)


def test_explanations_follow_the_run_without_strain_feedback():
    # K_s = 0: no explanation may invoke the strain feedback's v_c
    scen = _scen()
    for run in scen["collision"].values():
        run.update(recovery_overshoot_rad=0.009, recovery_oscillations=1, recovery_max_v_c_rad_s=0.0)
    scen["human_push"]["fl-vb-psmc"]["residual_vibration_strain"] = 3e-5
    params = {"deflection": {"mode": "off"}, "strain_feedback": {"gain": 0.0}}
    out = paper_comparison(scen, _req(), 3.0, params=params)
    rec, push = by(out, "After the release"), by(out, "large push")
    assert rec["reappeared"] is False and "band-passed strain" not in rec["explanation"]
    assert "1 crossing" in rec["explanation"]
    assert push["reappeared"] is False and "v_c" not in push["explanation"]
    assert "residual strain 3e-05 > requirement 2e-05" in push["explanation"]
    _assert_explanations_quote_their_metrics(out, scen)
