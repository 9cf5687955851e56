"""build_model / Model.to_dict / from_dict / load_model (budget: < 10 s).

Physics references: closed-form rigid inertia and gravity torque (independent quadrature of the
mass distribution), Parseval/completeness of the clamped basis (sum of participation^2 -> the
link + payload inertia about the hub), static strain through the modes vs the closed form, the
cantilever's mode-2 curvature node at x/L = 0.2166 (beam-reference.md) for the gauge warning.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from scipy.integrate import quad

from fltune.errors import InputError
from fltune.fileio import dump_json, dump_yaml, read_yaml
from fltune.model import MODEL_SCHEMA, Model, build_model, load_model
from fltune.robot import load_robot, robot_from_dict


def robot_dict(**over):
    d = {
        "name": "test-link",
        "link": {"length": 0.8, "youngs_modulus": 7.0e10, "density": 2700.0,
                 "section": {"shape": "rectangle", "width": 0.02, "thickness": 0.004},
                 "damping_ratio": [0.02, 0.01]},
        "payload": {"mass": 0.1, "inertia": 1e-4},
        "joint": {"hub_inertia": 0.003, "rotor_inertia": 1e-5, "gear_ratio": 50,
                  "range": [-1.0, 2.0]},
        "strain_gauge": {"position": 0.08},
        "gravity": 9.81,
        "controller": {"sample_rate": 1000, "torque_limit": 5, "velocity_limit": 3,
                       "time_constant": 0.1},
    }
    for k, v in over.items():
        d[k] = v
    return d


@pytest.fixture(scope="module")
def robot():
    return robot_from_dict(robot_dict(), "test")


@pytest.fixture(scope="module")
def model(robot):
    return build_model(robot, 4)


def test_rigid_body_against_mass_distribution(robot, model):
    L = robot.link.length_m
    ra = robot.link.mass_per_length_kg_m
    M, J = robot.payload.mass_kg, robot.payload.inertia_kg_m2
    inertia = quad(lambda x: ra * x ** 2, 0, L)[0] + M * L ** 2 + J + 0.003 + 1e-5 * 50 ** 2
    assert model.rigid.inertia_kg_m2 == pytest.approx(inertia, rel=1e-12)
    # gravity torque at theta = 0: moment of the weights about the joint
    torque = 9.81 * (quad(lambda x: ra * x, 0, L)[0] + M * L)
    assert model.rigid.gravity_torque_nm == pytest.approx(torque, rel=1e-12)
    assert model.rigid.reflected_rotor_inertia_kg_m2 == pytest.approx(1e-5 * 2500)


def test_mode_fields(robot, model):
    assert model.n_modes == 4 and model.basis == model.modes == model.clamped_modes
    assert len(model.hub_modes) == 4
    for j, m in enumerate(model.modes):
        assert m.index == j
        assert m.frequency_hz == pytest.approx(m.omega_rad_s / (2 * math.pi), rel=1e-15)
        assert m.damping_ratio == (0.02 if j == 0 else 0.01)
        assert m.fe_relative_difference < 1e-6
        assert m.pinned_hub_frequency_hz > m.frequency_hz   # freeing the joint stiffens
        assert m.tip_displacement_per_modal_coordinate == pytest.approx(
            float(m.shape(robot.link.length_m)), rel=1e-14)
        assert m.modal_mass_kg == pytest.approx(1.0 / m.tip_displacement_per_modal_coordinate ** 2)
        h2 = robot.link.section.outer_fiber_m
        assert h2 == pytest.approx(0.002)
        assert m.strain_per_modal_coordinate == pytest.approx(h2 * float(m.curvature(0.08)))
        assert m.k_dyn == pytest.approx(-m.participation * m.strain_per_modal_coordinate)
        assert m.source == "geometry" and m.measured is None
    # frequencies from the robot file's own damping/geometry: mode 1 of this link
    lam = model.modes[0].lam
    mu = 0.1 / (2700 * 0.02 * 0.004 * 0.8)
    assert 1 + math.cos(lam) * math.cosh(lam) + mu * lam * (math.cos(lam) * math.sinh(lam)
                                                            - math.sin(lam) * math.cosh(lam)) \
        - (1e-4 / (2700 * 8e-5 * 0.8 ** 3)) * lam ** 3 * (math.sin(lam) * math.cosh(lam)
                                                          + math.cos(lam) * math.sinh(lam)) \
        + mu * (1e-4 / (2700 * 8e-5 * 0.8 ** 3)) * lam ** 4 * (1 - math.cos(lam) * math.cosh(lam)) \
        == pytest.approx(0.0, abs=1e-9 * math.cosh(lam))


def test_participation_completeness():
    # Parseval: the rigid rotation x expanded in the clamped basis; sum p_j^2 -> int rhoA x^2 +
    # M L^2 + J (the basis is complete in the tip-inclusive inner product).
    r = robot_from_dict(robot_dict(), "test")
    m = build_model(r, 10)
    L, ra = r.link.length_m, r.link.mass_per_length_kg_m
    j = ra * L ** 3 / 3 + r.payload.mass_kg * L ** 2 + r.payload.inertia_kg_m2
    s = np.cumsum([md.participation ** 2 for md in m.modes])
    assert np.all(np.diff(s) > 0) and s[-1] < j
    assert s[-1] == pytest.approx(j, rel=2e-3)
    assert s[0] > 0.8 * j


def test_gravity_section(robot, model):
    g = model.gravity
    assert g.tip_deflection_m < 0 and g.static_strain_at_gauge < 0 and g.joint_offset_rad > 0
    L, EI = robot.link.length_m, robot.link.bending_stiffness_n_m2
    q, p = robot.link.mass_per_length_kg_m * 9.81, 0.1 * 9.81
    assert g.tip_deflection_m == pytest.approx(-(q * L ** 4 / (8 * EI) + p * L ** 3 / (3 * EI)))
    # the modal static strain converges to the closed form (4 modes: within 1 %)
    eps_modal = sum(e * m.strain_per_modal_coordinate for e, m in zip(g.modal_coordinates,
                                                                       model.modes))
    assert eps_modal == pytest.approx(g.static_strain_at_gauge, rel=1e-2)
    assert g.modal_tip_deflection_m == pytest.approx(g.tip_deflection_m, rel=1e-4)
    # table over joint.range and first-order error
    assert g.table_theta_rad[0] == -1.0 and g.table_theta_rad[-1] == 2.0
    assert len(g.table_theta_rad) == 73
    th = np.array(g.table_theta_rad)
    assert g.first_order_max_error_rad == pytest.approx(
        np.max(np.abs(np.array(g.table_offset_rad) - g.coefficient_rad * np.cos(th))))
    assert g.first_order_max_error_rad <= 0.55 * g.coefficient_rad ** 2
    assert float(g.joint_offset(0.3)) == pytest.approx(np.interp(0.3, th, g.table_offset_rad),
                                                       rel=1e-3)


def test_gauge_near_curvature_node_warns():
    # bare cantilever: mode 2 has its curvature node at x/L = 0.2166 (beam-reference.md)
    base = robot_dict(payload={"mass": 0.0}, joint={})
    at_node = robot_from_dict(dict(base, strain_gauge={"position": 0.2166 * 0.8}), "t")
    warn = build_model(at_node, 3).extra["warnings"]
    assert any(w.startswith("mode 2 ") and "curvature node" in w for w in warn)
    away = robot_from_dict(dict(base, strain_gauge={"position": 0.4}), "t")
    assert not any(w.startswith("mode 2 ") for w in build_model(away, 3).extra["warnings"])


def test_pinned_hub_boundary_selects_hub_modes():
    r = robot_from_dict(robot_dict(boundary="pinned-hub"), "t")
    m = build_model(r, 3)
    assert m.boundary == "pinned-hub" and m.modes == m.hub_modes
    assert m.basis == m.clamped_modes and m.basis != m.modes
    assert all(h.boundary == "pinned-hub" for h in m.modes)


def test_bad_n_modes():
    r = robot_from_dict(robot_dict(), "t")
    for n in (0, 11, 2.5, True):
        with pytest.raises(InputError, match="n_modes"):
            build_model(r, n)


def test_round_trip_yaml_json(model):
    d = model.to_dict()
    for key in ("schema", "fltune_version", "input_hash", "robot", "modes", "rigid", "gravity",
                "clamped_modes", "hub_modes", "fe_check", "warnings"):
        assert key in d
    assert d["schema"] == MODEL_SCHEMA
    for key in ("frequency_hz", "damping_ratio", "strain_per_modal_coordinate"):
        assert key in d["modes"][0]
    for key in ("tip_deflection_m", "joint_offset_rad", "static_strain_at_gauge"):
        assert key in d["gravity"]
    assert len(d["modes"][0]["shape_samples"]["phi"]) == 21
    text = dump_yaml(d)
    back = Model.from_dict(yaml.safe_load(text), "m.yaml")
    assert back == model
    assert dump_yaml(back.to_dict()) == text                      # byte-identical
    assert Model.from_dict(yaml.safe_load(dump_json(d)), "m.json") == model


def test_measured_modes_survive_round_trip(model):
    m0 = dataclasses.replace(model.modes[0], frequency_hz=6.1, omega_rad_s=2 * math.pi * 6.1,
                             source="measured", geometry_frequency_hz=model.modes[0].frequency_hz,
                             measured={"frequency_hz": 6.1, "ci95_hz": [6.05, 6.15]})
    ms = (m0,) + model.modes[1:]
    cal = dataclasses.replace(model, modes=ms, clamped_modes=ms)
    back = Model.from_dict(yaml.safe_load(dump_yaml(cal.to_dict())), "m")
    assert back.modes[0].source == "measured" and back.modes[0].frequency_hz == 6.1
    assert back.modes[0].measured["ci95_hz"] == [6.05, 6.15]


def test_from_dict_errors(model):
    d = model.to_dict()
    with pytest.raises(InputError, match="schema"):
        Model.from_dict(dict(d, schema="fltune-model/0"), "m.yaml")
    edited = yaml.safe_load(dump_yaml(d))
    edited["robot"]["payload"]["mass"] = 0.2
    with pytest.raises(InputError, match="input_hash"):
        Model.from_dict(edited, "m.yaml")
    broken = yaml.safe_load(dump_yaml(d))
    del broken["modes"][1]["omega_rad_s"]
    with pytest.raises(InputError, match=r"m.yaml: modes\[1\].omega_rad_s"):
        Model.from_dict(broken, "m.yaml")
    bad_robot = yaml.safe_load(dump_yaml(d))
    bad_robot["robot"]["link"]["length"] = -1
    with pytest.raises(InputError, match="link.length"):
        Model.from_dict(bad_robot, "m.yaml")


def test_load_model_model_or_robot_file(tmp_path, paper_recipe):
    robot = load_robot(paper_recipe)
    m = build_model(robot)
    p = tmp_path / "model.yaml"
    p.write_text(dump_yaml(m.to_dict()))
    assert load_model(p) == m
    on_the_fly = load_model(paper_recipe)
    assert on_the_fly.modes == m.modes and on_the_fly.n_modes == 3
    # the paper's bench: first clamped mode near 6.5 Hz (paper footnote 1)
    assert m.modes[0].frequency_hz == pytest.approx(6.5, abs=0.15)
    with pytest.raises(InputError):
        load_model(tmp_path / "missing.yaml")
    data = read_yaml(p)
    assert data["input_hash"] == m.input_hash


def test_large_deflection_warns_then_refuses():
    # robot_from_dict refuses a sag > 0.1 L; build_model guards Robots built directly
    from fltune.robot import rectangle_section
    base = robot_from_dict(robot_dict(), "soft.yaml")

    def with_thickness(t):
        return dataclasses.replace(base, link=dataclasses.replace(
            base.link, section=rectangle_section(0.02, t)))

    m = build_model(with_thickness(0.003), 2)      # w_L ~ -0.079 m = 9.9 % of L
    ratio = abs(m.gravity.tip_deflection_m) / 0.8
    assert 0.05 < ratio < 0.1
    assert any("small-deflection" in w for w in m.extra["warnings"])
    assert not any("small-deflection" in w for w in build_model(base, 2).extra["warnings"])
    with pytest.raises(InputError, match="soft.yaml: link.section"):
        build_model(with_thickness(0.0012), 2)     # w_L ~ -0.44 m = 55 % of L


def test_classic_coefficient_fallback_matches_stable_shapes(model):
    # a Mode without the stable basis (e.g. hand-written) evaluates the contract's cosh/sinh form
    x = np.linspace(0, model.robot.link.length_m, 13)
    for m in model.modes[:3]:
        classic = dataclasses.replace(m, stable_coefficients=None)
        for fn in ("shape", "slope", "curvature"):
            ref = getattr(m, fn)(x)
            assert np.allclose(getattr(classic, fn)(x), ref, rtol=0,
                               atol=1e-9 * np.max(np.abs(ref)))
