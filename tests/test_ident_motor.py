"""Motor-log fit: inertia, viscous and Coulomb friction against an ODE truth (issue 8). Budget ~8 s.

The truth is the rigid joint J th'' + b th' + Fc sgn th' (+ c cos th) = tau integrated by RK4 in
fltune.ident.synthetic (zero-order-held torque, tanh-regularised sign), not by the fitter. Angles
are quantised to an encoder, torques carry white noise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fltune.errors import InputError
from fltune.ident.motor_fit import fit_motor
from fltune.ident.synthetic import add_noise, multisine_fn, rigid_joint_log

# the paper bench's joint (recipes/paper-al-beam.yaml): rigid inertia with the link attached,
# friction as in the recipe, 74:1 gearbox with a 4096-count encoder
J, B, FC, C = 0.1086357, 0.05, 0.1, 0.2252376
RES = 2 * math.pi / (4096 * 74)
FS = 1000.0


def _log(seed, *, gravity=0.0, duration=6.0, snr_db=30.0, amplitude=1.8):
    t = np.arange(int(duration * FS)) / FS
    fn = multisine_fn(amplitude_nm=amplitude, f_min_hz=0.3, f_max_hz=4.0)
    u = np.array([fn(x) for x in t])
    wn = 2 * math.pi * 0.2
    kp, kd = J * wn * wn, 1.4 * wn * J

    def fb(th, w):
        return gravity * math.cos(th) - kp * th - kd * w

    th, w, applied = rigid_joint_log(t, u, inertia=J, viscous=B, coulomb=FC,
                                     gravity_torque=gravity, feedback=fb)
    ang = np.round(th / RES) * RES
    tau, _ = add_noise(applied, t, snr_db=snr_db, seed=seed)
    return t, ang, tau


def test_noise_free_recovery_is_exact_to_1e_3():
    t = np.arange(5000) / FS
    fn = multisine_fn(amplitude_nm=1.8, f_min_hz=0.3, f_max_hz=4.0)
    u = np.array([fn(x) for x in t])
    th, w, applied = rigid_joint_log(t, u, inertia=J, viscous=B, coulomb=FC,
                                     feedback=lambda a, b: -0.17 * a - 0.19 * b)
    fit = fit_motor(t, th, applied)
    print(f"motor noise-free: max relative error of J, b, Fc "
          f"{max(abs(fit.inertia_kg_m2 / J - 1), abs(fit.viscous_nm_s_rad / B - 1), abs(fit.coulomb_nm / FC - 1)):.2g}"
          f" (limit 1e-3)")
    assert fit.inertia_kg_m2 == pytest.approx(J, rel=1e-3)
    assert fit.viscous_nm_s_rad == pytest.approx(B, rel=1e-3)
    assert fit.coulomb_nm == pytest.approx(FC, rel=1e-3)


@pytest.mark.parametrize("seed", [0, 1])
def test_friction_and_inertia_within_5_percent_with_gravity(seed):
    t, ang, tau = _log(seed, gravity=C)
    fit = fit_motor(t, ang, tau, gravity_term=True)
    inside = sum(lo <= x <= hi for x, (lo, hi) in (
        (J, fit.ci["inertia_kg_m2"]), (B, fit.ci["viscous_friction_nm_s_rad"]),
        (FC, fit.ci["coulomb_friction_nm"]), (C, fit.ci["gravity_torque_nm"])))
    print(f"motor 30 dB gravity seed {seed}: error J {100 * (fit.inertia_kg_m2 / J - 1):+.2g} %, "
          f"b {100 * (fit.viscous_nm_s_rad / B - 1):+.2g} %, Fc {100 * (fit.coulomb_nm / FC - 1):+.2g} %, "
          f"c {100 * (fit.gravity_torque_nm / C - 1):+.2g} % (limit 5 %); "
          f"intervals containing the truth {inside}/4 (J and Fc asserted)")
    assert fit.inertia_kg_m2 == pytest.approx(J, rel=0.05)
    assert fit.viscous_nm_s_rad == pytest.approx(B, rel=0.05)
    assert fit.coulomb_nm == pytest.approx(FC, rel=0.05)
    assert fit.gravity_torque_nm == pytest.approx(C, rel=0.05)
    # intervals bracket the truth (95 %, HAC): check inertia and Coulomb friction
    lo, hi = fit.ci["inertia_kg_m2"]
    assert lo <= J <= hi
    lo, hi = fit.ci["coulomb_friction_nm"]
    assert lo <= FC <= hi
    assert fit.r_squared > 0.99


def test_bare_joint_20db_torque_noise():
    t, ang, tau = _log(5, snr_db=20.0)
    fit = fit_motor(t, ang, tau)
    print(f"motor 20 dB bare joint seed 5: error J {100 * (fit.inertia_kg_m2 / J - 1):+.2g} %, "
          f"b {100 * (fit.viscous_nm_s_rad / B - 1):+.2g} %, Fc {100 * (fit.coulomb_nm / FC - 1):+.2g} % (limit 5 %)")
    for got, want in ((fit.inertia_kg_m2, J), (fit.viscous_nm_s_rad, B), (fit.coulomb_nm, FC)):
        assert got == pytest.approx(want, rel=0.05)
    assert fit.n_used < fit.n_samples          # near-zero-speed samples were dropped
    assert fit.velocity_threshold_rad_s > 0


def test_ignoring_the_zoh_half_sample_biases_viscous_friction():
    """The half-sample alignment matters: with torque_hold='sample' the ZOH log's viscous
    friction is off by about J w dt/2-equivalent, far more than with the alignment."""
    t, ang, tau = _log(0, snr_db=None)
    good = fit_motor(t, ang, tau, torque_hold="zoh")
    bad = fit_motor(t, ang, tau, torque_hold="sample")
    assert abs(good.viscous_nm_s_rad / B - 1) < 0.01
    assert abs(bad.viscous_nm_s_rad / B - 1) > 3 * abs(good.viscous_nm_s_rad / B - 1)


def test_no_excitation_is_an_input_error():
    t = np.arange(2000) / FS
    ang = 0.5 * t                                  # constant speed: J not identifiable
    tau = np.full(t.size, B * 0.5 + FC)
    with pytest.raises(InputError) as e:
        fit_motor(t, ang, tau, source="m.csv")
    assert "m.csv" in str(e.value) and "excitation" in str(e.value)
