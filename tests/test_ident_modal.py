"""Ring-down fit: recovery of a closed-form truth (issue 8). Budget: ~10 s.

The truth is a sum of damped sinusoids written in closed form by fltune.ident.synthetic (never by
the fitter), with white noise at a stated SNR, a DC offset and a linear drift. Numbers are the
paper bench's (f1 ~ 6.5 Hz, f2 ~ 51.6 Hz, 1 kHz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fltune.ident.modal_fit import fit_modes, matrix_pencil
from fltune.ident.synthetic import ModeTruth, add_noise, damped_modes

F1, Z1 = 6.5648, 0.010
F2, Z2 = 51.56, 0.005
TRUTH = [ModeTruth(F1, Z1, 0.0, 1.0e-4), ModeTruth(F2, Z2, 0.0, -3.5e-5)]


def _log(seed, snr_db=20.0, fs=1000.0, duration=4.0, t_event=0.25, modes=TRUTH,
         offset=2.0e-4, drift=1.5e-5):
    t = np.arange(int(round(duration * fs))) / fs
    clean = damped_modes(t, modes, t_event=t_event)
    y, sigma = add_noise(clean, t, snr_db=snr_db, offset=offset, drift=drift, seed=seed,
                         reference=clean)
    return t, y, clean, sigma


def test_matrix_pencil_noise_free_poles_exact():
    """Noise-free sum of two damped sinusoids: the pencil returns the poles to ~1e-8."""
    fs = 500.0
    t = np.arange(600) / fs
    y = damped_modes(t, [ModeTruth(7.0, 0.02, 1.0, 0.3), ModeTruth(31.0, 0.01, -0.4, 0.2)])
    s, order, _ = matrix_pencil(y, 1 / fs, max_order=8)
    assert order == 4
    up = sorted([p for p in s if p.imag > 0], key=lambda p: p.imag)
    for p, (f, z) in zip(up, [(7.0, 0.02), (31.0, 0.01)]):
        w = 2 * math.pi * f
        assert p.real == pytest.approx(-z * w, rel=1e-7)
        assert p.imag == pytest.approx(w * math.sqrt(1 - z * z), rel=1e-9)


def test_seeded_batch_20db_offset_drift_accuracy_and_coverage():
    """20 seeds at 20 dB with offset and drift: f1 within 0.5 %, zeta1 within 10 % every time;
    the 95 % intervals contain the truth in at least 16 of 20 runs (f1, zeta1 and f2)."""
    hits_f = hits_z = hits_f2 = hits_z2 = 0
    worst_f = worst_z = worst_f2 = worst_z2 = 0.0
    for seed in range(20):
        t, y, _, _ = _log(seed)
        fit = fit_modes(t, y)
        m1 = fit.modes[0]
        worst_f = max(worst_f, abs(m1.frequency_hz / F1 - 1))
        worst_z = max(worst_z, abs(m1.damping_ratio / Z1 - 1))
        hits_f += m1.frequency_ci_hz[0] <= F1 <= m1.frequency_ci_hz[1]
        hits_z += m1.damping_ci[0] <= Z1 <= m1.damping_ci[1]
        assert len(fit.modes) >= 2, "the second mode is present and must be found"
        m2 = fit.modes[1]
        assert m2.frequency_hz == pytest.approx(F2, rel=5e-3)
        hits_f2 += m2.frequency_ci_hz[0] <= F2 <= m2.frequency_ci_hz[1]
        hits_z2 += m2.damping_ci[0] <= Z2 <= m2.damping_ci[1]          # printed, not asserted
        worst_f2 = max(worst_f2, abs(m2.frequency_hz / F2 - 1))
        worst_z2 = max(worst_z2, abs(m2.damping_ratio / Z2 - 1))
        # fit quality: the reported SNR is the generated one (same definition) within 1 dB
        assert fit.snr_db == pytest.approx(20.0, abs=1.0)
        assert fit.offset == pytest.approx(2.0e-4 + 1.5e-5 * fit.t_start_s, abs=2e-6)
        assert fit.drift_per_s == pytest.approx(1.5e-5, abs=2e-6)
    print(f"ringdown 20 seeds 20 dB: max f1 error {worst_f:.2g} (limit 0.005)")
    print(f"ringdown 20 seeds 20 dB: max zeta1 error {100 * worst_z:.2g} % (limit 10 %)")
    print(f"ringdown 20 seeds 20 dB: mode 2 max f2 error {worst_f2:.2g} (limit 0.005), "
          f"max zeta2 error {100 * worst_z2:.2g} % (not asserted)")
    print(f"ringdown 20 seeds 20 dB: 95 % intervals containing the truth: f1 {hits_f}/20, "
          f"zeta1 {hits_z}/20, f2 {hits_f2}/20, zeta2 {hits_z2}/20 (limit >= 16/20; zeta2 not asserted)")
    assert worst_f < 0.005
    assert worst_z < 0.10
    assert hits_f >= 16 and hits_z >= 16 and hits_f2 >= 16, (hits_f, hits_z, hits_f2)


def test_fit_never_starts_before_the_tap():
    t, y, _, _ = _log(3, t_event=0.8)
    fit = fit_modes(t, y)
    assert fit.t_start_s >= 0.8
    assert fit.modes[0].frequency_hz == pytest.approx(F1, rel=5e-3)


def test_few_hundred_samples():
    """400 samples at 200 Hz (2 s, ~13 cycles), 20 dB: f1 within 0.5 %, zeta1 within 10 %."""
    errs_f, errs_z = [], []
    for seed in range(5):
        t, y, _, _ = _log(seed, fs=200.0, duration=2.0, t_event=0.0,
                          modes=[ModeTruth(F1, 0.02, 0.0, 1e-4)])
        assert t.size == 400
        m = fit_modes(t, y).modes[0]
        errs_f.append(abs(m.frequency_hz / F1 - 1))
        errs_z.append(abs(m.damping_ratio / 0.02 - 1))
    print(f"ringdown 400 samples at 200 Hz, 5 seeds: max f1 error {max(errs_f):.2g} (limit 0.005), "
          f"max zeta1 error {100 * max(errs_z):.2g} % (limit 10 %)")
    assert max(errs_f) < 0.005 and max(errs_z) < 0.10, (errs_f, errs_z)


def test_release_from_static_deflection():
    """Release of a held tip: a static plateau, then the free decay (cosine start)."""
    fs = 1000.0
    t = np.arange(4000) / fs
    modes = [ModeTruth(F1, Z1, 1e-4, 1e-4 * Z1 / math.sqrt(1 - Z1 ** 2))]
    clean = damped_modes(t, modes, t_event=0.5)
    clean = np.where(t < 0.5, 1e-4, clean)
    y, _ = add_noise(clean, t, snr_db=25, offset=-3e-4, seed=4,
                     reference=damped_modes(t, modes, t_event=0.5))
    fit = fit_modes(t, y)
    assert fit.t_start_s >= 0.5
    assert fit.modes[0].frequency_hz == pytest.approx(F1, rel=5e-3)
    assert fit.modes[0].damping_ratio == pytest.approx(Z1, rel=0.1)


def test_n_modes_limits_the_fit_and_noise_free_fit_is_exact():
    t, y, _, _ = _log(0, snr_db=float("inf"))
    fit = fit_modes(t, y, n_modes=2)
    assert len(fit.modes) == 2
    assert fit.modes[0].frequency_hz == pytest.approx(F1, rel=1e-7)
    assert fit.modes[0].damping_ratio == pytest.approx(Z1, rel=1e-5)
    assert fit.modes[1].damping_ratio == pytest.approx(Z2, rel=1e-5)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-9)
    one = fit_modes(t, y, n_modes=1)
    assert len(one.modes) == 1


def test_ambient_excitation_joint_held():
    """Continuous white-noise forcing (exact ZOH modal responses), 120 s at 200 Hz, 20 dB
    measurement noise: NExT finds f1 within 0.5 % and f2 within 0.5 %; damping from ambient data is
    far less certain (measured spread about +-40 % for this record length: documented), so only a
    factor-2 bound and intervals that are finite and bracket the estimate are asserted."""
    from fltune.ident.synthetic import ambient_response
    fs = 200.0
    t = np.arange(int(120 * fs)) / fs
    errs_f, errs_z, hits_z = [], [], 0
    for seed in (0, 1):
        y = ambient_response(t, [(F1, Z1, 1.0), (F2, Z2, 8.0)], seed=seed)
        y = y / np.std(y) * 1e-5
        y, _ = add_noise(y, t, snr_db=20, offset=1e-4, drift=1e-6, seed=100 + seed)
        fit = fit_modes(t, y, excitation="ambient")
        assert fit.excitation == "ambient" and fit.segments >= 6
        m1, m2 = fit.modes[0], fit.modes[1]
        errs_f.append(m1.frequency_hz / F1 - 1)
        errs_z.append(m1.damping_ratio / Z1 - 1)
        hits_z += m1.damping_ci[0] <= Z1 <= m1.damping_ci[1]               # printed, not asserted
        print(f"ambient 120 s at 200 Hz, 20 dB, seed {seed}: f1 error {100 * errs_f[-1]:+.2g} % "
              f"(limit 0.5 %), zeta1 error {100 * errs_z[-1]:+.2g} % (limit -50 % .. +100 %)")
        assert m1.frequency_hz == pytest.approx(F1, rel=5e-3)
        assert m2.frequency_hz == pytest.approx(F2, rel=5e-3)
        assert 0.5 * Z1 < m1.damping_ratio < 2.0 * Z1
        lo, hi = m1.frequency_ci_hz
        assert lo < m1.frequency_hz < hi and math.isfinite(hi - lo)
    print(f"ambient 120 s at 200 Hz, 20 dB, 2 seeds: max |f1 error| {100 * max(map(abs, errs_f)):.2g} %, "
          f"max |zeta1 error| {100 * max(map(abs, errs_z)):.2g} %, "
          f"95 % intervals containing zeta1 {hits_z}/2 (not asserted)")
