"""A perturbed model reuses the nominal structure (issue 15 item 3, issue 16 item 2): same numbers.

``fltune.model.rebuild_model(reference, robot)`` must equal ``build_model(robot, fe_check=False)`` in
every field, on every robustness corner and Monte Carlo sample of the paper set, while solving only the
mode sets whose shapes the perturbation changes. References, independent of the code under test:

- the element-by-element bracket scan of the frequency determinant as it was before the vectorised,
  chunked scan (kept here verbatim): the roots must be the same floats;
- closed forms: a change of E alone scales every omega by sqrt(E/E0) with the same shapes; the damping
  and the joint friction leave every shape and frequency as they were.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from verify_sabotage_sets import base_params


def _scan_reference(n, mu, j_bar, j_hub_bar=None, step=0.01, xtol=1e-14):
    """The pre-change eigenvalue scan: every grid cell in order, brentq on the array determinant."""
    from scipy.optimize import brentq
    from fltune.modal import frequency_determinant

    def f(x):
        return float(frequency_determinant(x, mu, j_bar, j_hub_bar))
    lo_grid = np.geomspace(1e-3, 0.5, 120, endpoint=False)
    upper, grid = 0.5, lo_grid
    while True:
        hi = upper + math.pi * (n + 2)
        grid = np.concatenate([grid, np.arange(upper, hi, step)])
        vals = frequency_determinant(grid, mu, j_bar, j_hub_bar)
        roots = []
        for i in range(len(grid) - 1):
            a, b = vals[i], vals[i + 1]
            if a == 0.0:
                roots.append(float(grid[i]))
            elif a * b < 0.0:
                roots.append(brentq(f, grid[i], grid[i + 1], xtol=xtol, rtol=4 * np.finfo(float).eps))
            if len(roots) >= n:
                return np.array(roots[:n])
        upper = hi


@pytest.mark.parametrize("seed", range(6))
def test_root_scan_gives_the_same_floats_as_the_element_by_element_scan(seed):
    from fltune.modal import eigenvalue_roots
    rng = np.random.default_rng(seed)
    for k in range(12):
        mu = float(rng.choice([0.0, rng.uniform(0.0, 3.0), 10 ** rng.uniform(-4, 1)]))
        jb = float(rng.choice([0.0, 10 ** rng.uniform(-8, -1)]))
        jh = None if k % 2 else float(10 ** rng.uniform(-2, 3))
        n = int(rng.integers(1, 11))
        ref = _scan_reference(n, mu, jb, jh)
        got = eigenvalue_roots(n, mu, jb, jh)
        assert np.array_equal(ref, got), (mu, jb, jh, n, ref - got)


def test_scalar_boundary_matrix_is_the_array_one_bit_for_bit():
    from fltune.modal import _det_at, _matrix_at, boundary_matrix, frequency_determinant
    rng = np.random.default_rng(3)
    for lam in rng.uniform(1e-3, 40.0, 200):
        for mu, jb, jh in ((0.386, 1e-5, None), (2.0, 0.0, 5.0), (0.0, 3e-3, 0.02)):
            assert np.array_equal(_matrix_at(lam, mu, jb, jh), boundary_matrix(lam, mu, jb, jh))
            assert _det_at(lam, mu, jb, jh) == float(frequency_determinant(lam, mu, jb, jh))


def test_quadrature_nodes_are_cached_and_read_only():
    from fltune.modal import gauss_legendre_nodes
    x1, w1 = gauss_legendre_nodes(0.5)
    x2, w2 = gauss_legendre_nodes(0.5)
    assert x1 is x2 and w1 is w2 and not x1.flags.writeable
    assert float(np.sum(w1)) == pytest.approx(0.5, rel=1e-14)          # integrates 1 over [0, L]
    assert float(np.sum(w1 * x1 ** 5)) == pytest.approx(0.5 ** 6 / 6, rel=1e-13)


# ------------------------------------------------------------------------------------ every field
def _leaves(obj, pre=""):
    """Every leaf of a Model (dataclasses, tuples, dicts), robot excluded (the same object)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            if f.name != "robot":
                out.update(_leaves(getattr(obj, f.name), f"{pre}.{f.name}"))
        return out
    if isinstance(obj, (tuple, list)):
        out = {}
        for i, v in enumerate(obj):
            out.update(_leaves(v, f"{pre}[{i}]"))
        return out
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            out.update(_leaves(v, f"{pre}.{k}"))
        return out
    return {pre: obj}


def _assert_same(a, b, rel=1e-10):
    la, lb = _leaves(a), _leaves(b)
    assert la.keys() == lb.keys()
    for k, x in la.items():
        y = lb[k]
        if isinstance(x, float) and isinstance(y, float):
            if math.isnan(x) or math.isnan(y):
                assert math.isnan(x) and math.isnan(y), k
            else:
                assert abs(x - y) <= rel * max(abs(x), abs(y)), (k, x, y)
        else:
            assert x == y, (k, x, y)


@pytest.fixture(scope="module")
def nominal():
    from fltune.model import Model, build_model
    model = Model.from_dict(base_params()["model"])
    return model, build_model(model.robot, len(model.basis), fe_check=False)


def _perturbations(robot):
    from fltune.stages.verify.robustness import corner_perturbations, sample_perturbation
    return corner_perturbations(robot) + [sample_perturbation(robot, 0, i) for i in range(12)]


def test_rebuild_equals_build_on_every_corner_and_sample(nominal):
    from fltune.model import build_model, rebuild_model
    from fltune.stages.verify.robustness import perturbed_robot
    model, ref = nominal
    perts = _perturbations(model.robot)
    assert len(perts) >= 19 + 12
    for p in perts:
        robot = perturbed_robot(model.robot, p)
        want = build_model(robot, len(model.basis), fe_check=False)
        got = rebuild_model(ref, robot)
        assert got.robot is robot
        _assert_same(want, got)


@pytest.mark.parametrize("path, factor", [("link.density", 1.1), ("payload.inertia", 3.0),
                                          ("joint.hub_inertia", 0.5)])
def test_rebuild_equals_build_for_sweep_paths(nominal, path, factor):
    from fltune.model import build_model, rebuild_model
    from fltune.uncertainty import QUANTITIES
    model, ref = nominal
    q = QUANTITIES[path]
    robot = q.apply(model.robot, float(q.nominal(model.robot)) * factor)
    _assert_same(build_model(robot, len(model.basis), fe_check=False), rebuild_model(ref, robot))


@pytest.mark.parametrize("corner, solved", [
    ("link.youngs_modulus=max", ()), ("link.damping_ratio=min", ()), ("joint.viscous_friction=max", ()),
    ("controller.delay_samples=max", ()), ("strain_gauge.gauge_factor=min", ()),
    ("joint.rotor_inertia=max", ("pinned-hub",)), ("payload.mass=max", ("clamped", "pinned-hub")),
])
def test_only_the_sets_whose_shapes_change_are_solved(nominal, monkeypatch, corner, solved):
    import fltune.modal as modal
    from fltune.model import rebuild_model
    from fltune.stages.verify.robustness import corner_perturbations, perturbed_robot
    model, ref = nominal
    p = [c for c in corner_perturbations(model.robot) if c["corner"] == corner][0]
    calls = []
    real = modal.exact_modes
    monkeypatch.setattr(modal, "exact_modes", lambda beam, n, bnd: calls.append(bnd) or real(beam, n, bnd))
    rebuild_model(ref, perturbed_robot(model.robot, p))
    assert tuple(calls) == solved


def test_youngs_modulus_scales_omega_by_its_square_root_with_the_same_shapes(nominal):
    from fltune.model import rebuild_model
    from fltune.stages.verify.robustness import corner_perturbations, perturbed_robot
    model, ref = nominal
    p = [c for c in corner_perturbations(model.robot) if c["corner"] == "link.youngs_modulus=min"][0]
    got = rebuild_model(ref, perturbed_robot(model.robot, p))
    s = math.sqrt(p["youngs_factor"])
    for a, b in zip(ref.basis + ref.hub_modes, got.basis + got.hub_modes):
        assert b.omega_rad_s == pytest.approx(s * a.omega_rad_s, rel=1e-13)
        assert b.stable_coefficients == a.stable_coefficients
        assert b.strain_per_modal_coordinate == a.strain_per_modal_coordinate
    # the statics do see E: w(L) = -(q L^4/8 + P L^3/3)/EI scales by 1/factor
    assert got.gravity.tip_deflection_m == pytest.approx(ref.gravity.tip_deflection_m / p["youngs_factor"],
                                                         rel=1e-12)


def test_a_model_with_measured_modes_is_no_reference(nominal):
    """A calibrated (measured) model is rebuilt from the geometry, as build_model does."""
    from fltune.model import build_model, rebuild_model
    model, ref = nominal
    measured = dataclasses.replace(ref, clamped_modes=tuple(dataclasses.replace(m, source="measured",
                                                                                omega_rad_s=1.1 * m.omega_rad_s)
                                                            for m in ref.basis))
    robot = model.robot.with_payload_mass(0.03)
    _assert_same(build_model(robot, len(model.basis), fe_check=False), rebuild_model(measured, robot))


def test_curvature_maximum_from_the_coarse_grid_is_the_full_grid_maximum():
    """The gauge-node ratio's max |phi''| (coarse grid + refined intervals) equals the 4001-point one."""
    from fltune.modal import BeamData, exact_modes
    from fltune.model import _curvature_grid, _max_abs_curvature
    rng = np.random.default_rng(7)
    n_checked = 0
    for _ in range(8):
        beam = BeamData(length_m=float(rng.uniform(0.2, 2.0)), ei_n_m2=float(rng.uniform(0.5, 50.0)),
                        rho_a_kg_m=float(rng.uniform(0.02, 1.0)), tip_mass_kg=float(rng.choice([0.0, rng.uniform(0, 0.5)])),
                        tip_inertia_kg_m2=float(rng.choice([0.0, 10 ** rng.uniform(-8, -3)])),
                        hub_inertia_kg_m2=float(10 ** rng.uniform(-3, 0)))
        for bnd in ("clamped", "pinned-hub"):
            for e in exact_modes(beam, 10, bnd):
                full = float(np.max(np.abs(e.derivative(_curvature_grid(beam.length_m), 2))))
                assert _max_abs_curvature(e, beam.length_m) == full
                n_checked += 1
    assert n_checked == 160
