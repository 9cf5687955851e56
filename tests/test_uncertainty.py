"""Uncertainty as data (issue 12 item 4) and payload telling in verify (issue 13 item 4).

Physics reference for the sensitivity trend: the joint follows the VB-PSMC proxy through the PID
coupling, whose velocity-step peak is the step-response peak of
``(kd s^2 + kp s + ki) / (J s^3 + (kd + b) s^2 + kp s + ki)`` (bench-models.md; issue 13): computed here
with scipy.signal, independently of the simulator, at the rigid joint inertia of each sweep point.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from verify_sabotage_sets import base_params

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "recipes" / "paper-al-beam.yaml"
TS = 0.3


def _paper_dict():
    return yaml.safe_load(PAPER.read_text())


def _robot():
    from fltune.model import Model
    return Model.from_dict(base_params()["model"]).robot


# ------------------------------------------------------------------------------------ the section
@pytest.mark.parametrize("section, field, needle", [
    ({"joint.rotor_inertai": {"factor": [0.7, 1.3]}}, "uncertainty.joint.rotor_inertai", "unknown uncertain"),
    ({"joint.rotor_inertia": {"factor": [1.3, 0.7]}}, "uncertainty.joint.rotor_inertia.factor", "lo <= hi"),
    ({"payload.mass": {"range": ["light", 0.05]}}, "uncertainty.payload.mass.range", "two finite numbers"),
    ({"payload.mass": {"range": [0.0, 0.05], "factor": [0.5, 2]}}, "uncertainty.payload.mass", "got both"),
    ({"payload.mass": {}}, "uncertainty.payload.mass", "neither"),
    ({"link.youngs_modulus": {"factor": [0.9, 1.1], "distribution": "cauchy"}},
     "uncertainty.link.youngs_modulus.distribution", "uniform"),
    ({"controller.delay_samples": {"range": [0, 1.5]}}, "uncertainty.controller.delay_samples.range", "whole"),
    ({"link.damping_ratio": {"factor": [0.0, 2.0], "distribution": "log-uniform"}},
     "uncertainty.link.damping_ratio.distribution", "lo > 0"),
    ([1, 2], "uncertainty", "mapping"),
])
def test_bad_uncertainty_sections_are_exit_2_naming_the_field(tmp_path, section, field, needle):
    from fltune.cli.main import main
    d = _paper_dict()
    d["uncertainty"] = section
    f = tmp_path / "robot.yaml"
    f.write_text(yaml.safe_dump(d))
    out = tmp_path / "model.yaml"
    r = CliRunner().invoke(main, ["identify", str(f), "-o", str(out)])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and field in lines[0] and needle in lines[0] and "Traceback" not in r.output, lines
    assert not out.exists()


def test_section_round_trips_and_stays_out_of_to_dict_when_absent():
    from fltune.robot import robot_from_dict
    d = _paper_dict()
    r = robot_from_dict(d)
    assert r.uncertainty is not None                       # the recipe gives its section explicitly
    assert robot_from_dict(r.to_dict()) == r
    d.pop("uncertainty")
    r0 = robot_from_dict(d)
    assert r0.uncertainty is None and "uncertainty" not in r0.to_dict()


def test_recipe_section_equals_the_defaults():
    """The paper recipe's explicit section is the documented defaults (so its verdicts are those of a file
    without the section)."""
    from fltune.robot import robot_from_dict
    from fltune.uncertainty import default_uncertainty
    r = robot_from_dict(_paper_dict())
    assert tuple(r.uncertainty) == default_uncertainty(r)


def test_bounds_factor_and_range():
    from fltune.uncertainty import UncertaintyEntry
    r = _robot()
    assert UncertaintyEntry("joint.rotor_inertia", "factor", 0.7, 1.3).bounds(r) == pytest.approx(
        (0.7 * 1.81e-5, 1.3 * 1.81e-5))
    assert UncertaintyEntry("payload.mass", "range", 0.0, 0.05).bounds(r) == (0.0, 0.05)


def test_perturbation_has_one_key_per_path_and_applies_it():
    from fltune.stages.verify.robustness import perturbed_robot, sample_perturbation, uncertain_quantities
    robot = _robot()
    table = uncertain_quantities(robot)
    for i in range(8):
        s = sample_perturbation(robot, 3, i)
        for q in table:
            lo, hi = q.bounds(robot)
            assert lo - 1e-15 <= s[q.key] <= hi + 1e-15, q.key
        assert s["controller.delay_samples"] in (0.0, 1.0, 2.0) and s["delay_samples"] == int(s["controller.delay_samples"])
        pr = perturbed_robot(robot, s)
        assert pr.joint.rotor_inertia_kg_m2 == pytest.approx(s["joint.rotor_inertia"])
        assert pr.payload.mass_kg == pytest.approx(s["payload.mass"]) == pytest.approx(s["payload_mass_kg"])
        assert pr.link.youngs_modulus_pa == pytest.approx(s["link.youngs_modulus"])
        assert pr.link.youngs_modulus_pa / robot.link.youngs_modulus_pa == pytest.approx(s["youngs_factor"])
        assert pr.link.damping_ratio[0] == pytest.approx(s["link.damping_ratio"])
        assert pr.joint.coulomb_friction_nm == pytest.approx(s["joint.coulomb_friction"])
        assert pr.joint.static_friction_nm == pytest.approx(s["joint.static_friction"])


def test_gauge_scale_scales_the_strain_the_model_gives():
    from fltune.model import Model
    from fltune.uncertainty import scale_model_strain, strain_scale
    model = Model.from_dict(base_params()["model"])
    s = strain_scale(model.robot, {"strain_gauge.gauge_factor": 2.1})
    assert s == pytest.approx(1.05)
    m2 = scale_model_strain(model, s)
    for a, b in zip(model.basis, m2.basis):
        assert b.strain_per_modal_coordinate == pytest.approx(1.05 * a.strain_per_modal_coordinate)
        assert b.frequency_hz == a.frequency_hz


def test_corners_count_is_one_plus_two_n():
    from fltune.robot import robot_from_dict
    from fltune.stages.verify.robustness import corner_perturbations, uncertain_quantities
    d = _paper_dict()
    for n_keep in (1, 3, None):
        dd = copy.deepcopy(d)
        if n_keep is not None:
            dd["uncertainty"] = dict(list(dd["uncertainty"].items())[:n_keep])
        r = robot_from_dict(dd)
        n = len(uncertain_quantities(r))
        assert n == (n_keep or len(d["uncertainty"]))
        assert len(corner_perturbations(r)) == 1 + 2 * n


# ------------------------------------------------------------------------------- verify with both
@pytest.fixture(scope="module")
def spied():
    """Robustness corners + the sensitivity sweep on the paper set, with set_payload spied on."""
    from fltune.control.vbpsmc import VBPSMC
    from fltune.stages.verify import run_verify
    calls = []
    orig = VBPSMC.set_payload

    def spy(self, mass_kg):
        calls.append(float(mass_kg))
        return orig(self, mass_kg)
    mp = pytest.MonkeyPatch()
    mp.setattr(VBPSMC, "set_payload", spy)
    try:
        res = run_verify(base_params(), scenarios=["robustness"], linear=False, time_scale=TS, jobs=1,
                         sensitivity=True, dedupe=False)   # every run, the shared ones included
    finally:
        mp.undo()
    return res, calls


def test_set_payload_is_called_with_each_samples_mass(spied):
    from fltune.stages.verify.robustness import corner_perturbations
    from fltune.stages.verify.sensitivity import sensitivity_perturbations
    res, calls = spied
    robot = _robot()
    m_nom = robot.payload.mass_kg
    corners = corner_perturbations(robot)
    sweep = sensitivity_perturbations(robot)
    # one call per corner run (free motion, collision, push) and per sweep point, each with its mass ...
    told = [c["payload.mass"] for c in corners] * 3 + [p["payload.mass"] for p in sweep]
    # ... and one call with the nominal mass per free-motion run whose mass is not the nominal one
    reruns = [m for m in [c["payload.mass"] for c in corners] + [p["payload.mass"] for p in sweep]
              if abs(m - m_nom) > 1e-12]
    expected = told + [m_nom] * len(reruns)
    assert sorted(calls) == pytest.approx(sorted(expected))
    for s in res.scenarios["robustness"]["samples"]:
        assert s["metrics"]["payload_told_kg"] == pytest.approx(s["perturbation"]["payload.mass"])


def test_nominal_payload_error_is_larger_at_the_heavy_corner(spied):
    res, _ = spied
    by = {s["perturbation"]["corner"]: s["metrics"] for s in res.scenarios["robustness"]["samples"]}
    heavy = by["payload.mass=max"]
    assert heavy["tip_error_max_m_nominal_payload"] > heavy["tip_error_max_m"] + 1e-3
    nom = by["nominal"]                       # told the nominal mass either way: the same run
    assert nom["tip_error_max_m_nominal_payload"] == nom["tip_error_max_m"]
    w = res.scenarios["robustness"]["worst"]["tip_error_max_m_nominal_payload"]
    assert w["value"] >= heavy["tip_error_max_m_nominal_payload"]


def test_sensitivity_json_shape(spied):
    from fltune.stages.verify.robustness import uncertain_quantities
    from fltune.stages.verify.sensitivity import SWEEP_POINTS
    res, _ = spied
    d = res.to_dict()
    sens = d["sensitivity"]
    assert [s["parameter"] for s in sens] == [q.key for q in uncertain_quantities(_robot())]
    names = {c["name"] for c in d["checks"]}
    for s in sens:
        assert set(s) >= {"parameter", "values", "checks", "flips_at"}
        n = 3 if s["parameter"] == "controller.delay_samples" else SWEEP_POINTS
        assert len(s["values"]) == n and s["values"] == sorted(s["values"])
        for name, ms in s["checks"].items():
            assert len(ms) == n and name in names            # the same checks as the robustness run
        for name, v in s["flips_at"].items():
            ms = s["checks"][name]
            assert s["values"][0] <= v <= s["values"][-1]
            assert min(ms) < 0 <= max(ms)                    # a flip needs both signs
    # the nominal sweep point reproduces the nominal corner (same run)
    J = [s for s in sens if s["parameter"] == "joint.rotor_inertia"][0]
    corner_v = {c.name: c for c in res.checks}["robustness.max_joint_velocity_rad_s"].limit
    nom_sample = [x for x in res.scenarios["robustness"]["samples"] if x["perturbation"]["corner"] == "nominal"][0]
    assert J["checks"]["robustness.max_joint_velocity_rad_s"][2] == pytest.approx(
        corner_v - nom_sample["metrics"]["max_joint_velocity_rad_s"])
    assert not res.to_dict().keys() - set(d)                    # and the verdict does not depend on it


def _coupling_peak(kp, ki, kd, b, J):
    from scipy import signal
    sys = signal.lti([kd, kp, ki], [J, kd + b, kp, ki])
    t = np.linspace(0.0, 3.0, 30001)
    _, y = signal.step(sys, T=t)
    return float(np.max(y))


def test_joint_inertia_decides_the_free_motion_speed_check(spied):
    """The speed margin moves with joint.rotor_inertia, with the slope the rigid coupling predicts, and the
    inertia is the widest bar of the tornado for that check."""
    from fltune.model import Model
    from fltune.stages.verify.sensitivity import deciding
    res, _ = spied
    p = base_params()
    model = Model.from_dict(p["model"])
    v = p["vbpsmc"]
    kp, ki, kd = float(v["kp"]), float(v["ki"]), float(v["kd"])
    b = model.robot.joint.viscous_friction_nm_s_rad
    N2 = model.robot.joint.gear_ratio ** 2
    J0, r0 = model.rigid.inertia_kg_m2, model.robot.joint.rotor_inertia_kg_m2
    V = float(p["vbpsmc"]["velocity_limit"])
    s = [x for x in res.sensitivity if x["parameter"] == "joint.rotor_inertia"][0]
    ms = s["checks"]["robustness.max_joint_velocity_rad_s"]
    peaks = [_coupling_peak(kp, ki, kd, b, J0 + (r - r0) * N2) for r in s["values"]]
    dpk = np.diff(peaks)
    dm = np.diff(ms)
    assert np.all(dpk > 0)                      # the coupling overshoot rises with J (1.047 -> 1.174)
    assert np.all(np.sign(dm) == -np.sign(dpk))  # so the margin falls with J
    # magnitude: the margin's change over the range is the predicted peak change times V, within 2x
    ratio = (ms[0] - ms[-1]) / (V * (peaks[-1] - peaks[0]))
    assert 0.5 < ratio < 2.0, ratio
    top = deciding(res.sensitivity, "robustness.max_joint_velocity_rad_s")[0]
    assert top[0] == "joint.rotor_inertia"


def test_flip_is_interpolated_between_sweep_points():
    from fltune.stages.verify.sensitivity import flip_value
    assert flip_value([0.0, 1.0, 2.0], [0.3, 0.1, -0.1]) == pytest.approx(1.5)
    assert flip_value([0.0, 1.0], [1.0, -1.0], boolean=True) == pytest.approx(0.5)
    assert flip_value([0.0, 1.0, 2.0], [0.3, 0.2, 0.1]) is None


def test_report_has_the_tornado_and_the_table(spied, tmp_path):
    from fltune.stages.verify.report import write_report
    res, _ = spied
    files = write_report(res, tmp_path)
    assert (tmp_path / "sensitivity_tornado.png").stat().st_size > 1000
    html = (tmp_path / "report.html").read_text()
    assert "which assumption decides this verdict" in html and "joint.rotor_inertia" in html
    assert tmp_path / "report.html" in files
