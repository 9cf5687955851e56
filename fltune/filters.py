"""Strain band-pass sizing and discretisation (eq. 32), with scipy.signal.

The filter is a Butterworth band-pass (paper III-B) centred geometrically on the first flexible mode of
the joint-controlled system (K_s = 0). ``order`` is the order of the band-pass itself (2 = one biquad, the
paper's filter); it must be even and is passed to scipy as ``N = order // 2`` (scipy's band-pass of
prototype order N has order 2N).

Sizing rule (documented in docs/design.md):

* ``f_lo_mode, f_hi_mode`` = lowest / highest first-mode frequency over the payload range;
  centre ``f_c = sqrt(f_lo_mode * f_hi_mode)``.
* edges ``f_c / r`` and ``f_c * r`` with the half-band ratio ``r = clip(band_ratio, r_min, r_max)``:
  ``r_min = 1.1 * sqrt(f_hi_mode / f_lo_mode)`` (every mode inside with 10 % margin),
  ``r_max = min(f_c / f_human, sqrt(f2_min / f_c))`` (lower edge at or above the human-interaction band,
  upper edge at most halfway, geometrically, to the lowest second mode).
* infeasible (``InfeasibleError``) when a first mode lies inside the human band, when a first mode is
  above Nyquist/4, or when ``r_min > r_max``.

Discretisation: ``scipy.signal.butter(N, [f_lo, f_hi], 'bandpass', fs=fs, output='sos')`` pre-warps
both edges (``2 fs tan(pi f / fs)``) before the bilinear transform, so the digital -3 dB edges are exactly
``f_lo`` and ``f_hi`` (tested). Sections follow scipy's convention ``[b0, b1, b2, 1, a1, a2]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fltune.errors import InfeasibleError, InputError

__all__ = ["BandPass", "design_bandpass", "size_band", "bandpass_from_edges"]


@dataclass(frozen=True)
class BandPass:
    """A sized band-pass: edges (Hz), geometric centre (Hz), order, sample rate (Hz), digital sos."""
    low_hz: float
    high_hz: float
    center_hz: float
    order: int
    sample_rate_hz: float
    sos: np.ndarray          # (order//2, 6), scipy convention

    def response(self, f_hz) -> np.ndarray:
        """Digital frequency response at ``f_hz`` (complex)."""
        from scipy.signal import sosfreqz
        f = np.atleast_1d(np.asarray(f_hz, float))
        _, h = sosfreqz(self.sos, worN=f, fs=self.sample_rate_hz)
        return h

    def analog_response(self, f_hz) -> np.ndarray:
        """Response of the continuous Butterworth with the same edges (the continuous design model)."""
        from scipy.signal import freqs_zpk
        z, p, k = self._analog_zpk()
        f = np.atleast_1d(np.asarray(f_hz, float))
        _, h = freqs_zpk(z, p, k, worN=2 * np.pi * f)
        return h

    def _analog_zpk(self):
        from scipy.signal import butter
        return butter(self.order // 2, [2 * np.pi * self.low_hz, 2 * np.pi * self.high_hz],
                      btype="bandpass", analog=True, output="zpk")

    def analog_ss(self):
        """python-control ss (continuous) of the analog Butterworth, input ``strain``, output ``bp``."""
        from scipy.signal import zpk2ss
        A, B, C, D = zpk2ss(*self._analog_zpk())
        return _balanced_ss(A, B, C, D, 0)

    def digital_ss(self):
        """python-control ss (dt = 1/fs) of the cascade of the digital sections."""
        import control as ct
        T = 1.0 / self.sample_rate_hz
        sys = None
        for row in self.sos:
            sec = ct.ss(ct.tf(row[:3], row[3:], T))
            sys = sec if sys is None else ct.series(sys, sec)
        return ct.ss(sys.A, sys.B, sys.C, sys.D, T, inputs=["strain"], outputs=["bp"], name="bp")

    def gain_phase_at(self, f_hz) -> tuple[np.ndarray, np.ndarray]:
        """Digital gain (ratio) and phase (deg) at ``f_hz``."""
        h = self.response(f_hz)
        return np.abs(h), np.degrees(np.angle(h))

    def to_dict(self) -> dict:
        return {"low_hz": float(self.low_hz), "high_hz": float(self.high_hz),
                "center_hz": float(self.center_hz), "order": int(self.order),
                "sos": [[float(v) for v in row] for row in self.sos]}


def _balanced_ss(A, B, C, D, dt):
    import control as ct
    # diagonal scaling for conditioning of the companion form (scipy.linalg.matrix_balance)
    from scipy.linalg import matrix_balance
    A = np.asarray(A, float)
    _, (sc, perm) = matrix_balance(A, permute=False, separate=True)
    Ti = np.diag(1.0 / sc)
    Tm = np.diag(sc)
    return ct.ss(Ti @ A @ Tm, Ti @ np.asarray(B, float), np.asarray(C, float) @ Tm, D, dt,
                 inputs=["strain"], outputs=["bp"], name="bp")


def bandpass_from_edges(low_hz: float, high_hz: float, sample_rate_hz: float,
                        order: int = 2) -> BandPass:
    """Butterworth band-pass with the given -3 dB edges, discretised by pre-warped bilinear (scipy)."""
    from scipy.signal import butter
    if order < 2 or order % 2:
        raise InputError(f"must be an even band-pass order >= 2, got {order}", field="filter.order")
    if not (0 < low_hz < high_hz < sample_rate_hz / 2):
        raise InfeasibleError(f"band-pass edges {low_hz:.4g}-{high_hz:.4g} Hz do not fit below Nyquist "
                              f"({sample_rate_hz / 2:.4g} Hz): raise controller.sample_rate")
    sos = butter(order // 2, [low_hz, high_hz], btype="bandpass", fs=sample_rate_hz, output="sos")
    return BandPass(float(low_hz), float(high_hz), float(math.sqrt(low_hz * high_hz)), int(order),
                    float(sample_rate_hz), np.asarray(sos, float))


def _at_payload(payloads_kg, i: int) -> str:
    """" at payload 0.05 kg" for entry ``i`` (empty without payloads)."""
    if payloads_kg is None or i >= len(payloads_kg):
        return ""
    return f" at payload {float(payloads_kg[i]):.4g} kg"


def size_band(first_modes_hz, second_modes_hz, sample_rate_hz: float, *, human_band_hz: float = 2.3,
              band_ratio: float = 2.0, margin: float = 1.1,
              payloads_kg=None) -> tuple[float, float, float]:
    """Band edges (low, high, centre) in Hz from the first / second modes over the payload range.

    Parameters
    ----------
    first_modes_hz : first flexible mode of the joint-controlled system (K_s = 0) per payload, Hz.
    second_modes_hz : second mode per payload (Hz), or empty when the model has one mode.
    sample_rate_hz : controller rate, Hz.
    human_band_hz : upper edge of the human-interaction band (2.3 Hz in the paper, III-B).
    band_ratio : preferred half-band ratio r (edges f_c/r, f_c r).
    margin : factor by which the band must exceed the spread of first modes at each end.
    payloads_kg : payload mass of each entry of ``first_modes_hz``, kg (optional: the messages then name
        the payload of every frequency they quote).

    Raises
    ------
    InfeasibleError with what to change.
    """
    f1 = np.asarray(first_modes_hz, float)
    f2 = np.asarray(second_modes_hz, float)
    nyq = sample_rate_hz / 2
    fmin, fmax = float(f1.min()), float(f1.max())
    at_min, at_max = _at_payload(payloads_kg, int(f1.argmin())), _at_payload(payloads_kg, int(f1.argmax()))
    if fmin <= human_band_hz:
        raise InfeasibleError(
            f"first flexible mode {fmin:.3g} Hz{at_min} lies inside the human-interaction band (<= "
            f"{human_band_hz:.3g} Hz): stiffen the link, reduce payload.mass_range, or lower "
            f"--human-band-hz")
    if fmax > nyq / 4:
        raise InfeasibleError(
            f"first flexible mode {fmax:.3g} Hz{at_max} is above Nyquist/4 ({nyq / 4:.3g} Hz): raise "
            f"controller.sample_rate to at least {8 * fmax:.4g} Hz")
    fc = math.sqrt(fmin * fmax)
    r_min = margin * math.sqrt(fmax / fmin)
    r_human = fc / human_band_hz
    r_two = math.sqrt(float(f2.min()) / fc) if f2.size else math.inf
    r_nyq = (nyq / 2) / fc
    r_max = min(r_human, r_two, r_nyq)
    if r_min > r_max:
        what = ("the human band" if r_max == r_human else
                "the second mode" if r_max == r_two else "Nyquist/2")
        raise InfeasibleError(
            f"no band-pass fits: first modes span {fmin:.3g} Hz{at_min} to {fmax:.3g} Hz{at_max}, "
            f"which needs a band ratio of {r_min:.3g} but {what} allows only {r_max:.3g}: narrow "
            f"payload.mass_range, lower --human-band-hz, or stiffen the link")
    r = min(max(band_ratio, r_min), r_max)
    return fc / r, fc * r, fc


def design_bandpass(first_modes_hz, second_modes_hz, sample_rate_hz: float, *, order: int = 2,
                    human_band_hz: float = 2.3, band_ratio: float = 2.0, payloads_kg=None) -> BandPass:
    """Size (:func:`size_band`) and discretise (:func:`bandpass_from_edges`) the strain band-pass."""
    lo, hi, _ = size_band(first_modes_hz, second_modes_hz, sample_rate_hz,
                          human_band_hz=human_band_hz, band_ratio=band_ratio, payloads_kg=payloads_kg)
    return bandpass_from_edges(lo, hi, sample_rate_hz, order)
