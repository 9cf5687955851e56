"""fltune.strain_gain: margins against closed forms, sign found from the physics, optimum against a
brute-force dense sweep, constraints at the optimum re-checked by python-control. Budget: ~25 s."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fltune.strain_gain import margins_from_response

RECIPE = __import__("pathlib").Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


def test_margins_closed_form_third_order():
    """L = k/(s(s+1)(s+2)): phase crossover at sqrt(2), GM = 6/k; PM from |L| = 1 solved by brentq."""
    from scipy.optimize import brentq
    k = 2.0
    w = np.logspace(-3, 3, 20000)
    s = 1j * w
    L = k / (s * (s + 1) * (s + 2))
    m = margins_from_response(L, w)
    assert m["gm_db"] == pytest.approx(20 * math.log10(6 / k), abs=1e-3)
    assert m["wpc_rad_s"] == pytest.approx(math.sqrt(2), rel=1e-4)
    wc = brentq(lambda x: abs(k / (1j * x * (1j * x + 1) * (1j * x + 2))) - 1, 0.01, 10)
    Lc = k / (1j * wc * (1j * wc + 1) * (1j * wc + 2))
    assert m["pm_deg"] == pytest.approx(180 - abs(math.degrees(np.angle(Lc))), abs=1e-3)


def test_margins_agree_with_python_control_on_continuous_loop():
    import control as ct
    L = ct.tf([5.0, 10.0], [1, 6, 11, 6, 0])
    w = np.logspace(-3, 3, 20000)
    m = margins_from_response(L(1j * w), w)
    gm, pm, *_ = ct.stability_margins(L)
    assert m["gm_db"] == pytest.approx(20 * math.log10(gm), abs=1e-3)
    assert m["pm_deg"] == pytest.approx(pm, abs=1e-3)


@pytest.fixture(scope="module")
def paper_design():
    from fltune.stages.design import design
    from fltune.model import load_model
    return design(load_model(RECIPE), payload_points=3, circle=False)


def test_optimum_matches_brute_force_sweep_within_1_percent(paper_design):
    from fltune.strain_gain import first_mode_damping
    g = paper_design.gain
    cases = paper_design.cases
    ks = np.linspace(0.0, abs(g.feasible_max), 1501)[1:]   # K_s > 0: the filter is in the loop
    worst = np.array([min(first_mode_damping(c.loop.poles(g.sign * k), c.loop.dt, c.region)
                          for c in cases) for k in ks])
    assert g.worst_damping >= worst.max() * 0.99
    assert g.worst_damping <= worst.max() * 1.001 + 1e-12 or abs(g.gain) == pytest.approx(
        abs(g.feasible_max))


def test_constraints_hold_at_the_chosen_gain_checked_by_python_control(paper_design):
    """Closed loop rebuilt with control.feedback (not the affine form): stable, damping floor met."""
    import control as ct
    p = paper_design.params
    K = p["strain_feedback"]["gain"]
    floor = p["strain_feedback"]["constraints"]["damping_floor"]
    for c in paper_design.cases:
        cl = ct.feedback(c.loop.joint.G(), K * c.loop.bp, sign=+1)
        z = np.linalg.eigvals(np.asarray(cl.A))
        assert np.max(np.abs(z)) < 1.0
        z = z[np.abs(z) > 1e-12]
        s = np.log(z.astype(complex)) / c.loop.dt
        assert np.min(-s.real / np.abs(s)) >= floor * (1 - 1e-6)
    for row in p["per_payload"]:
        assert row["strain_loop_gm_db"] >= 6.0 - 1e-6
        assert row["strain_loop_pm_deg"] >= 45.0 - 1e-6
        assert row["vc_peak_rad_s"] <= 0.5 * p["vbpsmc"]["velocity_limit"] + 1e-9


def test_first_mode_damping_clearly_above_open_loop_on_paper_recipe(paper_design):
    sf = paper_design.params["strain_feedback"]
    assert sf["damping_ratio"] > 2.0 * sf["damping_ratio_open"]
    for row in paper_design.params["per_payload"]:
        assert row["damping_ratio"] > row["damping_ratio_open"]



def test_continuous_twin_agrees_with_the_discrete_model_without_delay(paper_design_no_delay):
    """The continuous twin has no torque delay; the default design model holds the recipe's one
    sample, which lowers the damping, so the comparison is made without it."""
    nom = [r for r in paper_design_no_delay.params["per_payload"] if r["payload_mass_kg"] == 0.02][0]
    assert nom["damping_ratio_continuous"] == pytest.approx(nom["damping_ratio"], rel=0.1)


def test_sign_is_found_not_assumed():
    """Flipping the gauge polarity flips the sign of K_s and gives the same damping."""
    from fltune.filters import bandpass_from_edges
    from fltune.linear import PlantData, joint_system, strain_loop
    from fltune.strain_gain import GainSpec, LoopCase, choose_strain_gain

    def case(sg):
        pd = PlantData(inertia=0.1, viscous=0.05, omega=(40.0, 320.0), zeta=(0.01, 0.005),
                       participation=(0.09, -0.013), strain_gain=sg, tip_gain=(5.5, 2.8))
        J = joint_system(pd, 150, 15, 6.5, 0.1, T=1e-3)
        bp = bandpass_from_edges(3.2, 13.0, 1000.0)
        loop = strain_loop(J, bp.digital_ss())
        w = np.logspace(-1, math.log10(0.999 * math.pi * 1000), 3000)
        L1 = np.array([loop.loop()(np.exp(1j * wk * 1e-3)) for wk in w]).ravel()
        return LoopCase(0.0, loop, None, 40.0, 320.0, 0.01, freq=w, L1=L1)

    spec = GainSpec(damping_floor=0.0025, velocity_limit=math.inf, sweep_points=100)
    r1 = choose_strain_gain([case((0.1, -0.55))], spec, 300.0)
    r2 = choose_strain_gain([case((-0.1, 0.55))], spec, 300.0)
    assert r1.sign == -r2.sign
    assert r1.gain == pytest.approx(-r2.gain, rel=1e-3)
    assert r1.worst_damping == pytest.approx(r2.worst_damping, rel=1e-3)
    assert r1.worst_damping > 0.05


@pytest.fixture(scope="module")
def paper_design_no_delay():
    from fltune.stages.design import design
    from fltune.model import load_model
    return design(load_model(RECIPE), payload_points=3, circle=False, delay=False)


def test_continuous_and_discrete_root_loci_agree(paper_design_no_delay):
    """python-control root locus of the continuous loop and the eigenvalue root locus of the discrete
    loop put the damping-optimal gain of each payload within 10 % of each other (both without the
    torque delay: the continuous loop has none)."""
    for row in paper_design_no_delay.params["per_payload"]:
        kc, kd = row["root_locus_continuous_best_gain"], row["root_locus_discrete_best_gain"]
        assert kc * kd > 0
        assert abs(kc - kd) < 0.1 * abs(kd)
        assert row["root_locus_continuous_best_damping"] == pytest.approx(
            row["root_locus_discrete_best_damping"], rel=0.1)
