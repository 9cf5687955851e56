"""Robot description: recipes load, section formulas vs independent integrals, materials, round trip.

Budget (all tests/test_robot_*.py together): 40 s on an idle machine; this module takes ~2 s.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import integrate, optimize

from fltune.fileio import dump_json, dump_yaml, read_yaml
from fltune.robot import (MATERIAL_NOTES, MATERIALS, SCHEMA, Robot, canonical_material,
                          explicit_section, load_robot, parse_quantity, rectangle_section,
                          robot_from_dict, schema_paths, tube_section)

RECIPES = Path(__file__).resolve().parents[1] / "recipes"
RECIPE_FILES = sorted(p for p in RECIPES.glob("*.yaml") if not p.name.startswith("sweep-"))  # robot files


def test_there_are_at_least_three_recipes_of_different_kinds():
    names = {p.name for p in RECIPE_FILES}
    assert {"paper-al-beam.yaml", "steel-strip-long.yaml", "carbon-tube-heavy.yaml"} <= names
    shapes = {load_robot(p).link.section.shape for p in RECIPE_FILES}
    assert {"rectangle", "tube", "explicit"} <= shapes
    assert {load_robot(p).boundary for p in RECIPE_FILES} == {"clamped", "pinned-hub"}


@pytest.mark.parametrize("path", RECIPE_FILES, ids=lambda p: p.name)
def test_recipe_loads_and_round_trips(path):
    robot = load_robot(path)
    assert isinstance(robot, Robot)
    assert robot.source == str(path)
    d = robot.to_dict()
    # through YAML text and through JSON text (infinities become "inf" strings there)
    assert robot_from_dict(yaml.safe_load(dump_yaml(d)), "yaml") == robot
    assert robot_from_dict(json.loads(dump_json(d)), "json") == robot
    # normalised: a second pass changes nothing
    assert robot_from_dict(d).to_dict() == d


def _plain_numbers(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _plain_numbers(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _plain_numbers(v, f"{path}[{i}]")
    else:
        yield path, obj


@pytest.mark.parametrize("path", RECIPE_FILES, ids=lambda p: p.name)
def test_to_dict_is_plain_si(path):
    d = load_robot(path).to_dict()
    for where, v in _plain_numbers(d):
        if where.startswith(".requirements") or where in (".name", ".description"):
            continue
        assert type(v) in (float, int, str), (where, v)
        if type(v) is str and where.startswith(".uncertainty."):
            assert where.endswith(".distribution") and v in ("uniform", "normal", "log-uniform"), (where, v)
        elif type(v) is str:
            assert where in (".link.material", ".link.section.shape", ".strain_gauge.bridge",
                             ".boundary", ".strain_gauge.signal.unit", ".strain_gauge.signal.bridge",
                             ".controller.strain_gain_unit"), (where, v)


def test_every_schema_field_appears_in_some_recipe():
    seen: set[str] = set()
    for p in RECIPE_FILES:
        raw = read_yaml(p)

        def walk(node, prefix):
            for k, v in node.items():
                path = f"{prefix}.{k}" if prefix else k
                seen.add(path)
                if isinstance(v, dict) and path in SCHEMA:
                    walk(v, path)
        walk(raw, "")
    missing = sorted(set(schema_paths()) - seen)
    assert not missing, f"schema fields no recipe shows: {missing}"


def test_paper_recipe_values_from_the_paper(paper_recipe):
    r = load_robot(paper_recipe)
    assert r.link.length_m == 0.5 and r.link.material == "aluminium"
    assert r.link.section.shape == "rectangle"
    assert r.payload.mass_kg == 0.02
    assert r.strain_gauge.position_m == 0.05
    c = r.controller
    assert (c.sample_rate_hz, c.torque_limit_nm, c.velocity_limit_rad_s, c.time_constant_s) == \
        (1000.0, 7.9, 3.0, 0.1)
    assert (c.pid.kp, c.pid.ki, c.pid.kd) == (150.0, 15.0, 6.5)
    assert c.strain_gain == 3500.0
    assert r.gravity_m_s2 == 9.81
    lo, hi = r.payload.mass_range_kg
    assert lo <= r.payload.mass_kg <= hi
    # the motor can deliver F plus the worst static gravity torque (rigid, horizontal, max payload)
    grav = r.gravity_m_s2 * (r.link.mass_kg * r.link.length_m / 2 + hi * r.link.length_m)
    assert r.joint.peak_torque_nm > c.torque_limit_nm + grav
    assert r.joint.max_speed_rad_s > c.velocity_limit_rad_s
    assert "tip_error_m" in r.requirements


def _clamped_tip_mass_lambda1(mu: float, jbar: float = 0.0) -> float:
    """First root of the clamped frequency equation with tip mass and rotary inertia
    (beam-reference.md), found here independently of fltune.modal."""
    c, ch, s, sh = np.cos, np.cosh, np.sin, np.sinh

    def f(lam):
        return (1 + c(lam) * ch(lam) + mu * lam * (c(lam) * sh(lam) - s(lam) * ch(lam))
                - jbar * lam ** 3 * (s(lam) * ch(lam) + c(lam) * sh(lam))
                + mu * jbar * lam ** 4 * (1 - c(lam) * ch(lam)))
    grid = np.linspace(0.05, 1.876, 400)
    vals = f(grid)
    i = int(np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][0])
    return optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-14)


def test_reference_root_helper_matches_beam_reference_table():
    # beam-reference.md: mu = 0 -> 1.875104069, mu = 0.5 -> 1.419964430, mu = 2 -> 1.076195664
    for mu, lam in ((0.0, 1.875104069), (0.5, 1.419964430), (2.0, 1.076195664)):
        assert _clamped_tip_mass_lambda1(mu) == pytest.approx(lam, abs=1e-8)


@pytest.mark.parametrize("name, f1_hz, tol", [
    ("paper-al-beam.yaml", 6.5, 0.02),       # paper footnote 1: f_0,1 = 6.5 Hz; section chosen
    ("steel-strip-long.yaml", 4.09, 0.005),  # the comments' numbers
    ("carbon-tube-heavy.yaml", 11.37, 0.005),
    ("pinned-hub-explicit.yaml", 4.88, 0.005),  # clamped value quoted in its comment
])
def test_recipe_first_clamped_frequency_matches_its_comment(name, f1_hz, tol):
    r = load_robot(RECIPES / name)
    rho_a, L = r.link.mass_per_length_kg_m, r.link.length_m
    mu = r.payload.mass_kg / (rho_a * L)
    jbar = r.payload.inertia_kg_m2 / (rho_a * L ** 3)
    lam = _clamped_tip_mass_lambda1(mu, jbar)
    f1 = lam ** 2 * math.sqrt(r.link.bending_stiffness_n_m2 / (rho_a * L ** 4)) / (2 * math.pi)
    assert f1 == pytest.approx(f1_hz, rel=tol)
    if name == "paper-al-beam.yaml":
        assert mu == pytest.approx(0.386, abs=1e-3)   # paper: payload-to-link mass ratio 0.4
    if name == "steel-strip-long.yaml":
        assert f1 > 2.3 * 1.5                           # clear of the human band


def test_rectangle_section_against_numerical_integrals():
    w, h = 0.012, 0.0032
    s = rectangle_section(w, h)
    area = integrate.dblquad(lambda z, y: 1.0, -h / 2, h / 2, -w / 2, w / 2)[0]
    second = integrate.dblquad(lambda z, y: y * y, -h / 2, h / 2, -w / 2, w / 2)[0]
    assert s.area_m2 == pytest.approx(area, rel=1e-12)
    assert s.second_moment_m4 == pytest.approx(second, rel=1e-10)
    assert s.outer_fiber_m == h / 2
    assert (s.shape, s.width_m, s.thickness_m) == ("rectangle", w, h)
    # the second moment is about the axis normal to the thickness: swapping w and h changes it
    assert rectangle_section(h, w).second_moment_m4 == pytest.approx(second * (w / h) ** 2)


def test_tube_section_against_polar_integrals_and_limits():
    big, t = 0.025, 0.0015
    s = tube_section(big, t)
    r2, r1 = big / 2, big / 2 - t
    area = integrate.dblquad(lambda phi, r: r, r1, r2, 0, 2 * math.pi)[0]
    second = integrate.dblquad(lambda phi, r: (r * math.sin(phi)) ** 2 * r, r1, r2, 0, 2 * math.pi)[0]
    assert s.area_m2 == pytest.approx(area, rel=1e-10)
    assert s.second_moment_m4 == pytest.approx(second, rel=1e-10)
    assert s.outer_fiber_m == big / 2
    # thin-wall limit I -> pi r^3 t (mean radius), solid limit pi D^4/64
    thin = tube_section(0.1, 1e-5)
    rm = (0.1 - 1e-5) / 2
    assert thin.second_moment_m4 == pytest.approx(math.pi * rm ** 3 * 1e-5, rel=1e-6)
    almost_solid = tube_section(0.02, 0.01 * (1 - 1e-9))
    assert almost_solid.second_moment_m4 == pytest.approx(math.pi * 0.02 ** 4 / 64, rel=1e-6)


def test_explicit_section_is_taken_as_given():
    s = explicit_section(6e-5, 1.2e-10, 0.0025)
    assert (s.area_m2, s.second_moment_m4, s.outer_fiber_m, s.shape) == (6e-5, 1.2e-10, 0.0025,
                                                                         "explicit")


def test_link_derived_quantities(paper_recipe):
    r = load_robot(paper_recipe)
    assert r.link.mass_per_length_kg_m == pytest.approx(2700 * 0.012 * 0.0032)
    assert r.link.bending_stiffness_n_m2 == pytest.approx(70e9 * 0.012 * 0.0032 ** 3 / 12)
    assert r.link.mass_kg == pytest.approx(2700 * 0.012 * 0.0032 * 0.5)
    assert r.link.damping_for_mode(0) == 0.01
    assert r.link.damping_for_mode(7) == 0.005      # last value repeats
    assert r.joint.reflected_rotor_inertia_kg_m2 == pytest.approx(1.81e-5 * 74 ** 2)
    assert r.joint.encoder_resolution_rad == pytest.approx(2 * math.pi / (4096 * 74))


def test_materials_table():
    for name in ("aluminium", "aluminum", "steel", "stainless-steel", "carbon-fibre", "carbon-fiber",
                 "carbon-fibre-ud", "titanium", "glass-fibre", "glass-fiber", "brass"):
        m = MATERIALS[name]
        assert m["youngs_modulus_pa"] > 1e9 and 1000 < m["density_kg_m3"] < 9000
        assert canonical_material(name) in MATERIAL_NOTES
    assert MATERIALS["aluminum"] is MATERIALS["aluminium"]
    assert canonical_material("Carbon Fiber") == "carbon-fibre"
    assert canonical_material("unobtainium") is None
    # plausibility against independent knowledge: specific modulus E/rho of metals ~ 25e6 m^2/s^2
    for name in ("aluminium", "steel", "titanium"):
        m = MATERIALS[name]
        assert 2.3e7 < m["youngs_modulus_pa"] / m["density_kg_m3"] < 2.8e7
    docs = (Path(__file__).resolve().parents[1] / "docs" / "robot-description.md").read_text()
    for name in MATERIAL_NOTES:
        assert f"`{name}`" in docs, f"material {name} not documented"


def _minimal() -> dict:
    return {"link": {"length": 0.5, "material": "steel",
                     "section": {"shape": "rectangle", "width": 0.01, "thickness": 0.002}},
            "strain_gauge": {"position": 0.05},
            "controller": {"sample_rate": 1000, "torque_limit": 5, "velocity_limit": 2,
                           "time_constant": 0.1}}


def test_defaults_of_a_minimal_file():
    r = robot_from_dict(_minimal())
    assert r.payload.mass_kg == 0.0 and r.payload.inertia_kg_m2 == 0.0
    assert r.payload.mass_range_kg is None
    assert r.joint.gear_ratio == 1.0 and math.isinf(r.joint.peak_torque_nm)
    assert r.joint.range_rad == pytest.approx((-math.pi, math.pi))
    assert r.joint.encoder_counts is None and r.joint.encoder_resolution_rad is None
    assert r.strain_gauge.gauge_factor == 2.0 and r.strain_gauge.bridge == "quarter"
    assert r.gravity_m_s2 == 9.81 and r.boundary == "clamped"
    assert r.controller.pid is None and r.controller.strain_gain is None
    assert r.link.damping_ratio == (0.01,)
    assert r.requirements == {} and r.name is None
    assert robot_from_dict(r.to_dict()) == r


def test_explicit_values_override_the_material():
    d = _minimal()
    d["link"]["youngs_modulus"] = 200e9
    r = robot_from_dict(d)
    assert r.link.youngs_modulus_pa == 200e9
    assert r.link.density_kg_m3 == MATERIALS["steel"]["density_kg_m3"]
    assert r.link.material == "steel"
    d["link"].pop("material")
    d["link"]["density"] = 7800
    r = robot_from_dict(d)
    assert (r.link.youngs_modulus_pa, r.link.density_kg_m3, r.link.material) == (200e9, 7800.0, None)


def test_section_shape_inferred_from_keys():
    d = _minimal()
    d["link"]["section"] = {"outer_diameter": 0.02, "wall_thickness": 0.002}
    assert robot_from_dict(d).link.section == tube_section(0.02, 0.002)
    d["link"]["section"] = {"area": 1e-5, "second_moment": 1e-11, "outer_fiber": 0.001}
    assert robot_from_dict(d).link.section == explicit_section(1e-5, 1e-11, 0.001)


def test_with_payload_mass():
    r = robot_from_dict(_minimal())
    assert r.with_payload_mass(0.3).payload.mass_kg == 0.3
    assert r.payload.mass_kg == 0.0


@pytest.mark.parametrize("text, kind, si", [
    ("12 mm", "length", 0.012), ("3.2 mm", "length", 0.0032), ("70 GPa", "pressure", 70e9),
    ("20 g", "mass", 0.02), ("3 rad/s", "speed", 3.0), ("180 deg", "angle", math.pi),
    ("1 kHz", "frequency", 1000.0), ("150 ms", "time", 0.15), ("2.7 g/cm^3", "density", 2700.0),
    ("7.9 Nm", "torque", 7.9), ("7.9 N m", "torque", 7.9), ("181 g cm^2", "inertia", 1.81e-5),
    ("60 rpm", "speed", 2 * math.pi), ("1e-3", "length", 1e-3), (".inf", "torque", math.inf),
])
def test_unit_strings(text, kind, si):
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-12)


def test_unit_strings_in_a_file_equal_plain_si():
    d = _minimal()
    d["link"]["length"] = "500 mm"
    d["link"]["section"] = {"shape": "rectangle", "width": "10 mm", "thickness": "2 mm"}
    d["link"]["youngs_modulus"] = "200 GPa"
    d["controller"]["sample_rate"] = "1 kHz"
    d["joint"] = {"range": ["-90 deg", "90 deg"]}
    r = robot_from_dict(d)
    ref = _minimal()
    ref["link"]["youngs_modulus"] = 200e9
    ref["joint"] = {"range": [-math.pi / 2, math.pi / 2]}
    assert r == robot_from_dict(ref)


def test_yaml_exponent_without_dot_is_read_as_a_number(tmp_path):
    # PyYAML (YAML 1.1) reads 1e-7 (no dot) as a string; fltune's strict loader reads it as the
    # decimal number it is
    text = (RECIPES / "paper-al-beam.yaml").read_text().replace("inertia: 1.0e-7", "inertia: 1e-7")
    assert "inertia: 1e-7" in text
    p = tmp_path / "r.yaml"
    p.write_text(text)
    assert read_yaml(p)["payload"]["inertia"] == 1e-7
    assert load_robot(p).payload.inertia_kg_m2 == 1e-7
    assert load_robot(p) == load_robot(RECIPES / "paper-al-beam.yaml")


def test_robot_is_hashable(paper_recipe):
    r = load_robot(paper_recipe)
    assert hash(r) == hash(robot_from_dict(r.to_dict()))


def test_every_schema_key_is_documented():
    docs = (Path(__file__).resolve().parents[1] / "docs" / "robot-description.md").read_text()
    for path in schema_paths():
        key = path.rsplit(".", 1)[-1]
        assert re.search(rf"`([a-z_.]*\.)?{key}`", docs), f"{path} not documented"
    for parent in SCHEMA:
        if parent:
            assert f"`{parent}`" in docs, f"section {parent} not documented"


def test_docstring_examples_run():
    import doctest

    import fltune.units   # parse_quantity (re-exported by fltune.robot) lives there
    res = doctest.testmod(fltune.units)
    assert res.attempted >= 2 and res.failed == 0
