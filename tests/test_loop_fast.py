"""The per-sample closed loop assembled with numpy equals python-control's interconnect (issue 16 item 2).

Reference: :func:`fltune.linear.joint_system` + :func:`fltune.linear.strain_loop` (python-control
``interconnect`` of the ZOH plant, the exact discrete VB-PSMC and the delay), an independent assembly
of the same loop. Poles, spectral radius and damping ratios agree to 1e-9 on corners and Monte Carlo
samples of the paper set, with no delay and with delays of 1, 2 and 3 samples, without the band-pass, without the
integral gain, and on a loop made unstable by a strain gain fifty times the design's (both routes must
say unstable: ``robustness.linear_stable`` can fail through the fast route).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from verify_sabotage_sets import base_params

KEYS = ("spectral_radius", "min_damping_ratio", "first_mode_open_hz", "first_mode_damping_ratio",
        "first_mode_damping_ratio_open", "filter_gain_at_mode")


def _models():
    from fltune.model import Model, build_model
    from fltune.stages.verify.robustness import corner_perturbations, perturbed_robot, sample_perturbation
    nom = Model.from_dict(base_params()["model"])
    corners = {c["corner"]: c for c in corner_perturbations(nom.robot)}
    perts = [corners[k] for k in ("nominal", "payload.mass=min", "payload.mass=max", "link.youngs_modulus=min",
                                  "joint.rotor_inertia=max", "link.damping_ratio=max")]
    perts += [sample_perturbation(nom.robot, 0, i) for i in range(4)]
    return [build_model(perturbed_robot(nom.robot, p), len(nom.basis), fe_check=False) for p in perts]


MODELS = _models()


def _match(a, b, tol=1e-9):
    """Every pole of ``a`` has a pole of ``b`` within tol (relative to max(1, |p|)), and the counts agree."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    assert a.shape == b.shape
    for p in a:
        assert np.min(np.abs(b - p)) <= tol * max(1.0, abs(p)), (p, b)


def _compare(model, params, delay):
    from fltune.stages.verify.linear_checks import loop_analysis
    ref = loop_analysis(model, params, delay=delay, margins=False, interconnect=True)
    got = loop_analysis(model, params, delay=delay, margins=False)
    assert got["stable"] == ref["stable"]
    for k in KEYS:
        x, y = ref[k], got[k]
        if isinstance(x, float) and math.isnan(x):
            assert math.isnan(y)
        else:
            assert y == pytest.approx(x, rel=1e-9, abs=1e-12), k
    assert len(got["modes"]) == len(ref["modes"])
    for m1, m2 in zip(ref["modes"], got["modes"]):
        assert m2["frequency_hz"] == pytest.approx(m1["frequency_hz"], rel=1e-9)
        assert m2["damping_ratio"] == pytest.approx(m1["damping_ratio"], rel=1e-9, abs=1e-12)
    return ref, got


@pytest.mark.parametrize("i", range(len(MODELS)))
@pytest.mark.parametrize("delay", [False, True, 2, 3])
def test_numpy_loop_equals_interconnect(i, delay):
    _compare(MODELS[i], base_params(), delay)


@pytest.mark.parametrize("delay", [False, True, 2])
def test_poles_of_the_assembled_matrices_equal_the_strain_loop(delay):
    from fltune.linear import controller_dss, discrete_loop, joint_system, plant_data_from_model, strain_loop
    from fltune.stages.verify.linear_checks import _bandpass
    params = base_params()
    v = params["vbpsmc"]
    g = tuple(float(v[k]) for k in ("kp", "ki", "kd", "time_constant"))
    T = 1.0 / float(params["sample_rate_hz"])
    bp = _bandpass(params).digital_ss()
    ks = float(params["strain_feedback"]["gain"])
    for model in MODELS[:3]:
        pd = plant_data_from_model(model)
        sl = strain_loop(joint_system(pd, *g, T=T, delay=delay), bp)
        c = controller_dss(*g, T)
        dl = discrete_loop(pd, (c.A, c.B, c.C, c.D), T, delay=delay, bandpass=(bp.A, bp.B, bp.C, bp.D))
        assert dl.A0.shape == sl.A0.shape
        for gain in (0.0, ks, -2.0 * ks):
            _match(sl.poles(gain), dl.poles(gain))
        _match(sl.joint.poles(), dl.poles())


def test_plant_matrices_are_those_of_plant_ss():
    from fltune.linear import plant_data_from_model, plant_matrices, plant_ss
    for model in MODELS[:4]:
        pd = plant_data_from_model(model)
        P = plant_ss(pd)
        A, B, C = plant_matrices(pd)
        assert np.allclose(A, np.asarray(P.A), rtol=1e-14, atol=0.0)
        assert np.allclose(B, np.asarray(P.B), rtol=1e-14, atol=0.0)
        assert np.array_equal(C, np.asarray(P.C))


@pytest.mark.parametrize("delay", [False, True])
def test_no_band_pass_and_no_integral_gain(delay):
    params = copy.deepcopy(base_params())
    params["filter"]["sos"] = []
    _compare(MODELS[2], params, delay)
    params = copy.deepcopy(base_params())
    params["vbpsmc"]["ki"] = 0.0
    _compare(MODELS[1], params, delay)


@pytest.mark.parametrize("delay", [False, True])
def test_an_unstable_loop_is_unstable_both_ways(delay):
    params = copy.deepcopy(base_params())
    params["strain_feedback"]["gain"] = 50.0 * float(params["strain_feedback"]["gain"])
    ref, got = _compare(MODELS[0], params, delay)
    assert not ref["stable"] and not got["stable"] and got["spectral_radius"] > 1.0


def test_margins_need_the_interconnect_route():
    from fltune.stages.verify.linear_checks import loop_analysis
    with pytest.raises(ValueError, match="interconnect"):
        loop_analysis(MODELS[0], base_params(), margins=True, interconnect=False)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_delayed_poles_are_roots_of_the_return_difference(d):
    """Closed form: a torque delay of d samples multiplies the loop broken at the torque by z^-d, so
    every closed-loop pole p of the d-sample loop (no band-pass) solves 1 + p^-d L0(p) = 0, with L0
    the undelayed loop transfer tau -> -tau_c (:func:`fltune.linear.joint_loop`)."""
    from fltune.linear import controller_dss, discrete_loop, joint_loop, plant_data_from_model
    params = base_params()
    v = params["vbpsmc"]
    g = tuple(float(v[k]) for k in ("kp", "ki", "kd", "time_constant"))
    T = 1.0 / float(params["sample_rate_hz"])
    pd = plant_data_from_model(MODELS[0])
    c = controller_dss(*g, T)
    poles = discrete_loop(pd, (c.A, c.B, c.C, c.D), T, delay=d).poles()
    undelayed = discrete_loop(pd, (c.A, c.B, c.C, c.D), T, delay=0).poles()
    L0 = joint_loop(pd, *g, T=T, delay=0)
    # modes the torque loop does not see (the proxy's pole 1/(1 + T/H), a slow integrator mode) stay put for any
    # delay; every other pole moves with the delay and must solve the return-difference equation
    moving = [p for p in poles if abs(p) > 1e-6 and np.min(np.abs(undelayed - p)) > 1e-9]
    assert len(moving) >= len(undelayed) - 2
    for p in moving:
        lz = complex(np.asarray(L0(p)).reshape(-1)[0]) * p ** (-d)
        assert abs(1.0 + lz) <= 1e-6 * (1.0 + abs(lz)), (p, lz)


def test_a_second_sample_of_delay_can_destabilise_what_one_sample_keeps_stable():
    """Why the robustness corners must analyse their own delay: a strain gain stable with one sample
    of delay and unstable with two (a 1-sample analysis of the 2-sample corner would pass it)."""
    from fltune.stages.verify.linear_checks import loop_analysis
    params = copy.deepcopy(base_params())
    ks0 = float(params["strain_feedback"]["gain"])
    found = None
    for factor in np.linspace(1.0, 50.0, 99):
        params["strain_feedback"]["gain"] = factor * ks0
        one = loop_analysis(MODELS[0], params, delay=1, margins=False)
        two = loop_analysis(MODELS[0], params, delay=2, margins=False)
        if one["stable"] and not two["stable"]:
            found = (factor, one, two)
            break
    assert found is not None
    _, one, two = found
    assert one["delay_samples"] == 1 and two["delay_samples"] == 2
    assert two["spectral_radius"] > 1.0 > one["spectral_radius"]
