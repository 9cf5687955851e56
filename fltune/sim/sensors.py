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

__all__ = ["StrainSignal", "strain_signal", "bridge_factor", "strain_chain", "sensor_options"]

_BRIDGE = {"quarter": 0.25, "half": 0.5, "full": 1.0}


#: the robot file's ``strain_gauge.signal`` section (one definition, fltune.strain_signal)
from fltune.strain_signal import StrainSignal  # noqa: E402


def strain_signal(robot):
    """The robot's ``strain_gauge.signal`` section, or None (tolerant: absent attribute -> None)."""
    return getattr(getattr(robot, "strain_gauge", None), "signal", None)


def bridge_factor(bridge: str, gauge_factor: float) -> float:
    """Bridge output per excitation per unit strain, in bending (V/V per m/m)."""
    return _BRIDGE[bridge] * float(gauge_factor)


def strain_chain(sig, sample_rate_hz: float) -> tuple[float, float, float]:
    """``(noise_std, adc_step, anti_alias_hz)`` referred to strain (m/m, m/m, Hz) for ``sig``.

    ``noise_rms`` is in the signal's own unit (docs/robot-description.md), so it becomes strain through
    ``signal_per_strain``; ``noise_density_v_per_sqrt_hz`` is the amplifier's input noise (V/sqrt(Hz)),
    which the gain amplifies like the bridge output, so it becomes strain through ``V_ex * b(GF)`` over the
    noise bandwidth (``pi/2 * anti_alias_hz`` behind the first-order anti-alias low-pass, else the Nyquist
    band ``fs/2``); the two add in power. The ADC step ``adc_range_v / 2**adc_bits`` (V at the ADC) becomes
    strain through ``G_a V_ex b(GF)`` (bench-models.md, "Strain-gauge bridge in bending").
    """
    if sig is None:
        return 0.0, 0.0, 0.0
    aa = float(getattr(sig, "anti_alias_hz", None) or 0.0)
    noise = float(getattr(sig, "noise_rms", None) or 0.0) / float(sig.signal_per_strain)
    dens = float(getattr(sig, "noise_density_v_per_sqrt_hz", None) or 0.0)
    q = 0.0
    if sig.excitation_v is not None:
        bridge_v_per_strain = float(sig.excitation_v) * bridge_factor(sig.bridge, sig.gauge_factor)
        if dens > 0.0:
            bw = 0.5 * math.pi * aa if aa > 0 else 0.5 * float(sample_rate_hz)
            noise = math.hypot(noise, dens * math.sqrt(bw) / bridge_v_per_strain)
        bits, span = getattr(sig, "adc_bits", None), getattr(sig, "adc_range_v", None)
        if bits and span:
            q = float(span) / 2.0 ** int(bits) / (float(sig.amplifier_gain) * bridge_v_per_strain)
    return noise, q, aa


def sensor_options(robot, *, seed: int = 0, quantise_encoder: bool = True):
    """:class:`fltune.sim.SensorOptions` of the robot's strain chain (noise, ADC step, anti-alias)."""
    from .scenario import SensorOptions
    noise, q, aa = strain_chain(strain_signal(robot), robot.controller.sample_rate_hz)
    return SensorOptions(quantise_encoder=quantise_encoder, strain_noise_std=noise, strain_quantum=q,
                         seed=seed, anti_alias_hz=aa)
