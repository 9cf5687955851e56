"""The strain-gauge signal chain referred to strain: noise RMS, ADC step and anti-alias corner.

Reads ``robot.strain_gauge.signal`` (the ``strain_gauge.signal`` section of the robot file, parsed
by fltune/robot.py) through :func:`strain_signal`; while the robot has no such section the chain is
absent (no noise, no ADC quantisation: the measured strain is the modal strain, today's behaviour).
Reference: bench-models.md, "Strain-gauge bridge in bending"::

    V_out = gain * V_ex * bridge_factor * eps (+ offset)     bridge_factor = GF/4, GF/2, GF
    ADC step q = adc_range_v / 2**adc_bits                   (full span, V)
    strain per volt at the ADC:  1 / (gain * V_ex * bridge_factor)

The noise is white at the ADC input with RMS ``noise_rms`` (V), or ``noise_density`` (V/sqrt(Hz))
times sqrt of the noise bandwidth: ``pi/2 * anti_alias_hz`` behind the first-order anti-alias
low-pass, else the Nyquist band ``fs/2``. The offset and ``sign`` are the firmware's calibration
(removed before the controller sees the strain), so the simulated signal is in strain units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["StrainSignal", "strain_signal", "bridge_factor", "strain_chain", "sensor_options"]

_BRIDGE = {"quarter": 0.25, "half": 0.5, "full": 1.0}


@dataclass(frozen=True)
class StrainSignal:
    """``strain_gauge.signal`` fields (SI; the same names as the robot file section)."""
    unit: str = "strain"
    bridge: str = "quarter"
    gauge_factor: float = 2.0
    excitation_v: float = 5.0
    amplifier_gain: float = 1.0
    adc_bits: int | None = None
    adc_range_v: float | None = None
    offset: float = 0.0
    sign: float = 1.0
    noise_rms: float | None = None          # V at the ADC input
    noise_density: float | None = None      # V/sqrt(Hz) at the ADC input
    anti_alias_hz: float | None = None


def strain_signal(robot):
    """The robot's ``strain_gauge.signal`` section, or None (tolerant: absent attribute -> None)."""
    return getattr(getattr(robot, "strain_gauge", None), "signal", None)


def bridge_factor(bridge: str, gauge_factor: float) -> float:
    """Bridge output per excitation per unit strain, in bending (V/V per m/m)."""
    return _BRIDGE[bridge] * float(gauge_factor)


def strain_chain(sig, sample_rate_hz: float) -> tuple[float, float, float]:
    """``(noise_std, adc_step, anti_alias_hz)`` referred to strain (m/m, m/m, Hz) for ``sig``."""
    if sig is None:
        return 0.0, 0.0, 0.0
    volts_per_strain = (float(sig.amplifier_gain) * float(sig.excitation_v)
                        * bridge_factor(getattr(sig, "bridge", "quarter"), sig.gauge_factor))
    aa = float(getattr(sig, "anti_alias_hz", None) or 0.0)
    noise_v = getattr(sig, "noise_rms", None)
    if noise_v is None and getattr(sig, "noise_density", None) is not None:
        bw = 0.5 * math.pi * aa if aa > 0 else 0.5 * float(sample_rate_hz)
        noise_v = float(sig.noise_density) * math.sqrt(bw)
    bits, span = getattr(sig, "adc_bits", None), getattr(sig, "adc_range_v", None)
    q_v = float(span) / 2.0 ** int(bits) if bits and span else 0.0
    return float(noise_v or 0.0) / volts_per_strain, q_v / volts_per_strain, aa


def sensor_options(robot, *, seed: int = 0, quantise_encoder: bool = True):
    """:class:`fltune.sim.SensorOptions` of the robot's strain chain (noise, ADC step, anti-alias)."""
    from .scenario import SensorOptions
    noise, q, aa = strain_chain(strain_signal(robot), robot.controller.sample_rate_hz)
    return SensorOptions(quantise_encoder=quantise_encoder, strain_noise_std=noise, strain_quantum=q,
                         seed=seed, anti_alias_hz=aa)
