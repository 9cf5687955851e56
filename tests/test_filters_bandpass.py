"""fltune.filters: sizing rules, scipy equivalence, pre-warped edges, infeasible specs. Budget: ~2 s."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import butter, sosfreqz

from fltune.errors import InfeasibleError, InputError
from fltune.filters import bandpass_from_edges, design_bandpass, size_band


@pytest.mark.parametrize("order", [2, 4, 6])
def test_sections_equal_scipy_and_edges_are_minus_3db(order):
    fs = 1000.0
    bp = bandpass_from_edges(3.3, 13.1, fs, order)
    ref = butter(order // 2, [3.3, 13.1], btype="bandpass", fs=fs, output="sos")
    assert bp.sos.shape == (order // 2, 6)
    assert np.allclose(bp.sos, ref, rtol=0, atol=0)
    assert np.all(bp.sos[:, 3] == 1.0)
    # pre-warping: the digital -3 dB points are exactly the requested edges
    g, _ = bp.gain_phase_at([3.3, 13.1])
    assert np.allclose(g, 1 / math.sqrt(2), rtol=1e-9)
    # unit gain, zero phase at the geometric centre (digital centre differs by warping only)
    g, ph = bp.gain_phase_at(bp.center_hz)
    assert g[0] == pytest.approx(1.0, abs=1e-6)
    assert abs(ph[0]) < 0.1


def test_digital_matches_analog_prototype_well_below_nyquist():
    bp = bandpass_from_edges(3.3, 13.1, 1000.0)
    f = np.logspace(-1, 1.7, 200)
    hd, ha = bp.response(f), bp.analog_response(f)
    assert np.max(np.abs(hd - ha)) < 2e-3


def test_digital_ss_reproduces_sos():
    import control as ct
    bp = bandpass_from_edges(3.3, 13.1, 1000.0, 4)
    sys = bp.digital_ss()
    w = 2 * np.pi * np.array([1.0, 6.5, 40.0])
    h = np.array([sys(np.exp(1j * wk / 1000.0)) for wk in w]).ravel()
    _, ref = sosfreqz(bp.sos, worN=w / (2 * np.pi), fs=1000.0)
    assert np.allclose(h, ref, rtol=1e-9)


def test_band_contains_every_first_mode_and_respects_human_band():
    f1 = [4.66, 5.2, 6.57, 7.5, 10.6]
    lo, hi, fc = size_band(f1, [40.0, 45.0, 51.0], 1000.0)
    assert lo <= min(f1) / 1.1 and hi >= max(f1) * 1.1 / 1.0
    assert lo >= 2.3
    assert fc == pytest.approx(math.sqrt(4.66 * 10.6))
    assert hi <= math.sqrt(40.0 * fc) + 1e-12          # at most halfway (geometric) to mode 2


def test_single_payload_band_is_centred_on_the_mode():
    bp = design_bandpass([6.5], [51.6], 1000.0)
    assert bp.center_hz == pytest.approx(6.5)
    assert bp.low_hz == pytest.approx(3.25) and bp.high_hz == pytest.approx(13.0)


def test_mode_inside_human_band_is_infeasible_with_remedy():
    with pytest.raises(InfeasibleError, match="human-interaction band.*stiffen the link"):
        size_band([2.0], [20.0], 1000.0)


def test_mode_above_nyquist_over_4_is_infeasible_with_remedy():
    with pytest.raises(InfeasibleError, match="raise controller.sample_rate to at least 52"):
        size_band([6.5], [50.0], 40.0)


def test_too_wide_payload_spread_is_infeasible():
    with pytest.raises(InfeasibleError, match="narrow payload.mass_range"):
        size_band([3.0, 12.0], [20.0], 1000.0)


def test_odd_order_is_rejected():
    with pytest.raises(InputError, match="even band-pass order"):
        bandpass_from_edges(3.0, 13.0, 1000.0, 3)


def test_band_errors_name_the_payload_of_every_frequency():
    """Issue 17: every frequency that is not the nominal one names its payload."""
    import pytest as _pytest
    from fltune.errors import InfeasibleError
    from fltune.filters import size_band
    with _pytest.raises(InfeasibleError) as e:
        size_band([2.0, 3.0], [40.0, 50.0], 1000.0, human_band_hz=2.3, payloads_kg=[0.05, 0.0])
    assert "2 Hz at payload 0.05 kg" in str(e.value)
    with _pytest.raises(InfeasibleError) as e:
        size_band([5.0, 9.0], [11.0, 12.0], 1000.0, human_band_hz=2.3, payloads_kg=[0.05, 0.0])
    assert "5 Hz at payload 0.05 kg" in str(e.value) and "9 Hz at payload 0 kg" in str(e.value)
