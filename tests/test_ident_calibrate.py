"""Calibration of the geometric model from logs (identify_from_logs, issue 8). Budget ~20 s.

Truths: a "real" arm whose clamp is softer than drawn (EI x 0.8) and whose damping differs from
the recipe, built with fltune.model.build_model from a replaced robot; its ring-down and motor
logs come from the closed forms of fltune.ident.synthetic. Checks against closed forms:
clamped frequencies scale with sqrt(EI) (lambda independent of EI), strain per modal coordinate
(h/2) phi'' is independent of E, the static deflection scales with 1/EI.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fltune.ident import identify_from_logs, report_lines
from fltune.ident.logs import motor_log_from_arrays, strain_log_from_arrays
from fltune.ident.synthetic import ModeTruth, add_noise, damped_modes, make_motor_log, \
    make_strain_log

EI_TRUE = 0.8
ZETA_TRUE = (0.015, 0.008)


@pytest.fixture(scope="module")
def base(paper_recipe_module):
    from fltune.model import build_model
    from fltune.robot import load_robot
    robot = load_robot(paper_recipe_module)
    return robot, build_model(robot, 3)


@pytest.fixture(scope="module")
def paper_recipe_module():
    from pathlib import Path
    return Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def truth(base):
    from fltune.model import build_model
    robot, _ = base
    link = dataclasses.replace(robot.link, youngs_modulus_pa=robot.link.youngs_modulus_pa * EI_TRUE,
                               damping_ratio=ZETA_TRUE)
    joint = dataclasses.replace(robot.joint, viscous_friction_nm_s_rad=0.08,
                                coulomb_friction_nm=0.15)
    return build_model(dataclasses.replace(robot, link=link, joint=joint), 3)


@pytest.fixture(scope="module")
def calibrated(base, truth, tmp_path_factory):
    robot, model = base
    lg = make_strain_log(truth, duration_s=4.0, snr_db=20.0, offset=2e-4, drift_per_s=1e-5,
                         seed=7, amplitude=1e-4)
    slog = strain_log_from_arrays(lg.columns["time"], lg.columns["strain"], source="ring.csv")
    ml = make_motor_log(truth, duration_s=6.0, snr_db=30.0, seed=1)
    mlog = motor_log_from_arrays(ml.columns["time"], ml.columns["angle"],
                                 torque=ml.columns["torque"], source="motor.csv")
    plots = tmp_path_factory.mktemp("plots")
    new, rep = identify_from_logs(robot, model, strain_log=slog, motor_log=mlog, plots_dir=plots)
    return new, rep, plots


def test_first_frequency_equals_measurement_and_others_scale_by_sqrt_ei(base, calibrated):
    _, geo = base
    new, rep, _ = calibrated
    f_meas = rep["modes"][0]["measured_frequency_hz"]
    assert new.basis[0].frequency_hz == pytest.approx(f_meas, rel=1e-9)
    ratio = rep["calibration"]["bending_stiffness_ratio"]
    assert ratio == pytest.approx((f_meas / geo.basis[0].frequency_hz) ** 2, rel=1e-12)
    for g, m in zip(geo.basis, new.basis):               # all clamped modes: sqrt(EI) scaling
        assert m.frequency_hz / g.frequency_hz == pytest.approx(math.sqrt(ratio), rel=1e-9)
        assert m.strain_per_modal_coordinate == pytest.approx(g.strain_per_modal_coordinate,
                                                              rel=1e-9)
        assert m.geometry_frequency_hz == pytest.approx(g.frequency_hz, rel=1e-12)
    for g, m in zip(geo.hub_modes, new.hub_modes):       # pinned-hub set too
        assert m.frequency_hz / g.frequency_hz == pytest.approx(math.sqrt(ratio), rel=1e-9)
    print(f"calibration: rebuilt f1 vs measured {abs(new.basis[0].frequency_hz / f_meas - 1):.2g}; "
          f"other modes vs sqrt(EI ratio) scaling "
          f"{max(abs(m.frequency_hz / g.frequency_hz / math.sqrt(ratio) - 1) for g, m in zip(geo.basis, new.basis)):.2g}; "
          f"tip deflection x ratio vs original "
          f"{abs(new.gravity.tip_deflection_m * ratio / geo.gravity.tip_deflection_m - 1):.2g} (relative; limit 1e-9)")
    # statics ~ 1/EI
    assert new.gravity.tip_deflection_m * ratio == pytest.approx(geo.gravity.tip_deflection_m,
                                                                 rel=1e-9)
    assert new.robot.link.youngs_modulus_pa == pytest.approx(
        geo.robot.link.youngs_modulus_pa * ratio, rel=1e-12)


def test_recovers_the_truth(truth, calibrated):
    new, rep, _ = calibrated
    # EI within 2 x 0.5 % (f1 within 0.5 %), damping within 10 %, higher modes consistent
    assert rep["calibration"]["bending_stiffness_ratio"] == pytest.approx(EI_TRUE, rel=0.01)
    for k in range(2):
        assert new.basis[k].damping_ratio == pytest.approx(ZETA_TRUE[k], rel=0.10)
        assert new.basis[k].source == "measured"
        assert new.basis[k].frequency_hz == pytest.approx(truth.basis[k].frequency_hz, rel=5e-3)
        m = new.basis[k].measured
        assert m["damping_ci"][0] < m["damping_ratio"] < m["damping_ci"][1]
    # measured damping is written into the robot so the model file reloads consistently
    assert new.robot.link.damping_for_mode(0) == new.basis[0].damping_ratio
    # motor log: friction replaced, inertia reported against the rigid inertia
    j = new.robot.joint
    assert j.viscous_friction_nm_s_rad == pytest.approx(0.08, rel=0.05)
    assert j.coulomb_friction_nm == pytest.approx(0.15, rel=0.05)
    inn = rep["motor_log"]["inertia"]
    assert inn["measured_kg_m2"] == pytest.approx(truth.rigid.inertia_kg_m2, rel=0.05)
    assert abs(inn["mismatch"]) < 0.05
    assert not [w for w in rep["warnings"] if "differs" in w]   # -10.6 %: below the 15 % warning


def test_report_table_plots_and_round_trip(calibrated):
    from fltune.model import Model
    new, rep, plots = calibrated
    rows = rep["modes"]
    assert [r["mode"] for r in rows] == [1, 2, 3]
    assert rows[0]["mismatch_geometry"] == pytest.approx(math.sqrt(EI_TRUE) - 1, abs=0.005)
    lines = report_lines(rep)
    assert any("measured" in ln for ln in lines)
    for name in ("strain-fit.png", "motor-fit.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    back = Model.from_dict(new.to_dict())
    assert back.basis[0].source == "measured"
    assert back.basis[0].measured["frequency_hz"] == pytest.approx(
        rows[0]["measured_frequency_hz"], rel=1e-12)
    assert back.basis[0].damping_ratio == new.basis[0].damping_ratio
    assert "identification" in new.to_dict()


def test_large_mismatch_warns_with_causes(base):
    robot, model = base
    f = [m.frequency_hz * math.sqrt(0.6) for m in model.basis[:1]]   # clamp much softer
    t = np.arange(3000) / 1000.0
    y = damped_modes(t, [ModeTruth(f[0], 0.01, 0.0, 1e-4)], t_event=0.1)
    y, _ = add_noise(y, t, snr_db=30, seed=0)
    new, rep = identify_from_logs(robot, model, strain_log=strain_log_from_arrays(t, y))
    warn = [w for w in rep["warnings"] if "first frequency" in w]
    assert len(warn) == 1
    for cause in ("clamp compliance", "section", "payload"):
        assert cause in warn[0]
    assert any("first frequency" in w for w in new.extra["warnings"])
    assert new.basis[0].frequency_hz == pytest.approx(rep["modes"][0]["measured_frequency_hz"],
                                                      rel=1e-9)


def test_joint_free_log_calibrates_the_pinned_hub_modes(base):
    robot, model = base
    f_true = model.hub_modes[0].frequency_hz * 0.95
    t = np.arange(3000) / 1000.0
    y = damped_modes(t, [ModeTruth(f_true, 0.02, 0.0, 1e-4)], t_event=0.0)
    y, _ = add_noise(y, t, snr_db=30, seed=1)
    new, rep = identify_from_logs(robot, model, strain_log=strain_log_from_arrays(t, y),
                                  joint_held=False)
    assert rep["calibration"]["boundary"] == "pinned-hub"
    assert new.hub_modes[0].frequency_hz == pytest.approx(rep["modes"][0]["measured_frequency_hz"],
                                                          rel=1e-9)
    assert rep["modes"][0]["measured_frequency_hz"] == pytest.approx(f_true, rel=5e-3)


def test_inertia_mismatch_warns_and_update_inertia_adjusts_the_hub(base):
    from fltune.model import build_model
    robot, model = base
    heavy = dataclasses.replace(robot, joint=dataclasses.replace(
        robot.joint, hub_inertia_kg_m2=robot.joint.hub_inertia_kg_m2 + 0.02))   # +18 % rigid J
    truth = build_model(heavy, 3)
    ml = make_motor_log(truth, duration_s=6.0, snr_db=30.0, seed=2)
    mlog = motor_log_from_arrays(ml.columns["time"], ml.columns["angle"],
                                 torque=ml.columns["torque"], source="heavy.csv")
    new, rep = identify_from_logs(robot, model, motor_log=mlog, update_inertia=True)
    warn = [w for w in rep["warnings"] if "inertia" in w]
    assert len(warn) == 1 and "rotor inertia" in warn[0] and "heavy.csv" not in warn[0]
    fitted = rep["motor_log"]["inertia"]["measured_kg_m2"]
    assert fitted == pytest.approx(truth.rigid.inertia_kg_m2, rel=0.01)
    assert new.rigid.inertia_kg_m2 == pytest.approx(fitted, rel=1e-9)       # hub adjusted
    assert rep["motor_log"]["gravity_torque"]["measured_nm"] == pytest.approx(
        model.rigid.gravity_torque_nm, rel=0.05)
    assert new.basis[0].frequency_hz == pytest.approx(model.basis[0].frequency_hz, rel=1e-12)


def test_second_tap_in_the_log_is_cut_and_flagged(base):
    """Two taps (the second at 1.5 s): the fit stops before the second and says so."""
    robot, model = base
    f1 = model.basis[0].frequency_hz
    t = np.arange(3000) / 1000.0
    one = [ModeTruth(f1, 0.01, 0.0, 1e-4)]
    y = damped_modes(t, one, t_event=0.1) + damped_modes(t, one, t_event=1.5)
    y, _ = add_noise(y, t, snr_db=30, seed=0)
    _, rep = identify_from_logs(robot, model, strain_log=strain_log_from_arrays(t, y))
    assert any("second event" in w for w in rep["warnings"]), rep["warnings"]
    fit = rep["strain_log"]["fit"]
    assert 1.0 <= fit["truncated_at_s"] <= 1.5        # at most one window before the tap
    assert fit["modes"][0]["frequency_hz"] == pytest.approx(f1, rel=1e-3)
    assert fit["modes"][0]["damping_ratio"] == pytest.approx(0.01, rel=0.1)
    # a single tap does not trigger it
    y1, _ = add_noise(damped_modes(t, one, t_event=0.1), t, snr_db=30, seed=0)
    _, rep1 = identify_from_logs(robot, model, strain_log=strain_log_from_arrays(t, y1))
    assert not any("second event" in w or "free decay" in w for w in rep1["warnings"])
    assert rep1["strain_log"]["fit"]["truncated_at_s"] is None


def test_microstrain_log_read_as_m_per_m_warns_but_calibrates(base):
    robot, model = base
    f1 = model.basis[0].frequency_hz
    t = np.arange(3000) / 1000.0
    y = damped_modes(t, [ModeTruth(f1, 0.01, 0.0, 100.0)], t_event=0.1)   # 100 microstrain
    y, _ = add_noise(y, t, snr_db=30, seed=0)
    _, rep = identify_from_logs(robot, model, strain_log=strain_log_from_arrays(t, y))
    assert any("microstrain" in w for w in rep["warnings"])
    assert rep["modes"][0]["measured_frequency_hz"] == pytest.approx(f1, rel=1e-3)
