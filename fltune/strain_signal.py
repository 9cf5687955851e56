"""The strain-gauge signal chain: strain (m/m) -> what the firmware reads (V, mV, ADC counts, ...).

Bridge in bending, gauges on the faces at +-h/2 (bench-models.md, "Strain-gauge bridge in bending"):
the bridge output per volt of excitation is ``GF eps / 4`` (quarter, one active arm), ``GF eps / 2``
(half, two active gauges on opposite faces in adjacent arms) and ``GF eps`` (full, four active arms).
With the amplifier gain ``G_a`` and the excitation ``V_ex``::

    V_out  = s_sign * G_a * V_ex * b(GF) * eps + offset          (unit "V"; "mV": x 1000)
    counts = s_sign * G_a * V_ex * b(GF) * eps * 2^bits / V_range + offset          (unit "counts")

so the factor ``signal_per_strain`` (signal units per m/m) is ``1`` (strain), ``1e6`` (microstrain),
``G_a V_ex b(GF)`` (V), ``1e3 G_a V_ex b(GF)`` (mV) and ``G_a V_ex b(GF) 2^bits / V_range`` (counts).
A strain gain in rad/s per m/m becomes rad/s per signal unit by dividing by ``signal_per_strain``;
the firmware computes ``v_c = K_sig BP(sign (raw - offset))`` (the band-pass is linear, so this is
``K_s BP(eps)``). The quarter/half bridge nonlinearity (``GF eps/4 / (1 + GF eps/2)``) is below 0.1 %
for ``|eps| < 1000 microstrain`` and is not modelled. Derivation: docs/design.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, asdict
from typing import Any, Callable

from fltune.errors import InputError

__all__ = ["SIGNAL_UNITS", "BRIDGES", "BRIDGE_FACTOR", "StrainSignal", "bridge_output_per_strain",
           "signal_from_mapping", "strain_gain_in_m_per_m", "robot_signal"]

SIGNAL_UNITS = ("strain", "microstrain", "V", "mV", "counts")
BRIDGES = ("quarter", "half", "full")
#: bridge output per excitation volt per unit (GF eps): quarter 1/4, half 1/2, full 1
BRIDGE_FACTOR = {"quarter": 0.25, "half": 0.5, "full": 1.0}
#: keys of strain_gauge.signal (order = docs and to_dict order)
SIGNAL_KEYS = ("unit", "bridge", "gauge_factor", "excitation_v", "amplifier_gain", "adc_bits",
               "adc_range_v", "offset", "sign", "noise_rms", "noise_density_v_per_sqrt_hz",
               "anti_alias_hz")


def bridge_output_per_strain(bridge: str, gauge_factor: float) -> float:
    """Bridge output per excitation volt per unit strain, V/V per m/m (bench-models.md).

    Examples
    --------
    >>> bridge_output_per_strain("half", 2.0)
    1.0
    """
    return BRIDGE_FACTOR[bridge] * float(gauge_factor)


@dataclass(frozen=True)
class StrainSignal:
    """``strain_gauge.signal``: what the firmware reads and how it relates to the strain.

    Attributes
    ----------
    unit : one of :data:`SIGNAL_UNITS`.
    bridge, gauge_factor : bridge configuration (in bending) and gauge factor.
    excitation_v : bridge excitation, V (needed for V, mV, counts).
    amplifier_gain : bridge amplifier gain, V/V.
    adc_bits, adc_range_v : ADC resolution and full-scale span, V (counts only).
    offset : raw reading at zero strain, in ``unit`` (the runtime subtracts it).
    sign : +1 or -1; ``raw = sign * signal_per_strain * eps + offset``.
    noise_rms : white noise on the reading, in ``unit`` (bench realism; 0 = none).
    noise_density_v_per_sqrt_hz : amplifier input noise density, V/sqrt(Hz) (bench realism).
    anti_alias_hz : anti-alias filter corner, Hz (None = none).
    """
    unit: str = "strain"
    bridge: str = "quarter"
    gauge_factor: float = 2.0
    excitation_v: float | None = None
    amplifier_gain: float = 1.0
    adc_bits: int | None = None
    adc_range_v: float | None = None
    offset: float = 0.0
    sign: int = 1
    noise_rms: float = 0.0
    noise_density_v_per_sqrt_hz: float = 0.0
    anti_alias_hz: float | None = None

    @property
    def volts_per_strain(self) -> float:
        """Amplified bridge output per unit strain, V per m/m (``G_a V_ex b(GF)``)."""
        return float(self.amplifier_gain) * float(self.excitation_v) * \
            bridge_output_per_strain(self.bridge, self.gauge_factor)

    def per_strain(self, unit: str | None = None) -> float:
        """Signal units per m/m for ``unit`` (default: this signal's unit), sign not included."""
        u = self.unit if unit is None else unit
        if u == "strain":
            return 1.0
        if u == "microstrain":
            return 1e6
        if self.excitation_v is None:
            raise InputError(f"is needed to express the strain in {u!r}", field="strain_gauge.signal."
                             "excitation_v")
        if u == "V":
            return self.volts_per_strain
        if u == "mV":
            return 1e3 * self.volts_per_strain
        if u == "counts":
            if self.adc_bits is None or self.adc_range_v is None:
                raise InputError("adc_bits and adc_range_v are needed for unit 'counts'",
                                 field="strain_gauge.signal.adc_bits")
            return self.volts_per_strain * 2.0 ** int(self.adc_bits) / float(self.adc_range_v)
        raise InputError(f"must be one of {', '.join(SIGNAL_UNITS)}, got {u!r}",
                         field="strain_gauge.signal.unit")

    @property
    def signal_per_strain(self) -> float:
        """Signal units per m/m of this signal's unit."""
        return self.per_strain()

    def to_signal(self, strain):
        """Raw reading for a strain (m/m): ``sign * signal_per_strain * eps + offset``."""
        return self.sign * self.signal_per_strain * strain + self.offset

    def to_strain(self, raw):
        """Strain (m/m) from a raw reading: ``sign * (raw - offset) / signal_per_strain``."""
        return self.sign * (raw - self.offset) / self.signal_per_strain

    def to_dict(self) -> dict[str, Any]:
        """Reloadable mapping (None entries left out)."""
        return {k: v for k, v in asdict(self).items() if v is not None}


def signal_from_mapping(d: dict, fail: Callable[[str, str], Exception],
                        path: str = "strain_gauge.signal") -> StrainSignal:
    """Validate a ``strain_gauge.signal`` mapping; ``fail(field, message)`` returns the error to raise."""
    if not isinstance(d, dict):
        raise fail(path, f"must be a mapping, got {d!r}")
    for k in d:
        if k not in SIGNAL_KEYS:
            raise fail(f"{path}.{k}", f"unknown key; expected one of {', '.join(SIGNAL_KEYS)}")

    def num(key, default, test, what):
        v = d.get(key, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not test(float(v)):
            raise fail(f"{path}.{key}", f"must be {what}, got {v!r}")
        return float(v)

    pos = (lambda v: 0.0 < v < math.inf, "a positive finite number")
    unit = d.get("unit", "strain")
    if unit not in SIGNAL_UNITS:
        raise fail(f"{path}.unit", f"must be one of {', '.join(SIGNAL_UNITS)}, got {unit!r}")
    bridge = d.get("bridge", "quarter")
    if bridge not in BRIDGES:
        raise fail(f"{path}.bridge", f"must be one of {', '.join(BRIDGES)}, got {bridge!r}")
    sign = d.get("sign", 1)
    if isinstance(sign, bool) or sign not in (1, -1):
        raise fail(f"{path}.sign", f"must be 1 or -1, got {sign!r}")
    bits = d.get("adc_bits")
    if bits is not None and (isinstance(bits, bool) or not isinstance(bits, int) or not 1 <= bits <= 32):
        raise fail(f"{path}.adc_bits", f"must be an integer in 1..32, got {bits!r}")
    sig = StrainSignal(
        unit=unit, bridge=bridge, gauge_factor=num("gauge_factor", 2.0, *pos),
        excitation_v=num("excitation_v", None, *pos),
        amplifier_gain=num("amplifier_gain", 1.0, *pos), adc_bits=bits,
        adc_range_v=num("adc_range_v", None, *pos),
        offset=num("offset", 0.0, lambda v: math.isfinite(v), "a finite number"), sign=int(sign),
        noise_rms=num("noise_rms", 0.0, lambda v: 0.0 <= v < math.inf, "a finite number >= 0"),
        noise_density_v_per_sqrt_hz=num("noise_density_v_per_sqrt_hz", 0.0,
                                        lambda v: 0.0 <= v < math.inf, "a finite number >= 0"),
        anti_alias_hz=num("anti_alias_hz", None, *pos))
    if unit in ("V", "mV", "counts") and sig.excitation_v is None:
        raise fail(f"{path}.excitation_v", f"is required for unit {unit!r} (bridge excitation, V)")
    if unit == "counts":
        for key in ("adc_bits", "adc_range_v"):
            if d.get(key) is None:
                raise fail(f"{path}.{key}", "is required for unit 'counts'")
    return sig


def robot_signal(robot) -> StrainSignal:
    """The robot's signal chain (``strain_gauge.signal``, or unit strain with the legacy
    ``strain_gauge.gauge_factor``/``bridge`` when the section is absent). Tolerates trees without the
    field."""
    g = robot.strain_gauge
    sig = getattr(g, "signal", None)
    if sig is not None:
        return sig
    return StrainSignal(unit="strain", bridge=getattr(g, "bridge", "quarter"),
                        gauge_factor=float(getattr(g, "gauge_factor", 2.0)))


def strain_gain_in_m_per_m(robot) -> float | None:
    """``controller.strain_gain`` converted from ``controller.strain_gain_unit`` to rad/s per m/m.

    ``K_u`` rad/s per signal unit acts on ``u = signal_per_strain(u) eps``, so
    ``K_s = K_u * signal_per_strain(u)``. None when the file gives no strain gain.
    """
    cs = robot.controller
    if cs.strain_gain is None:
        return None
    unit = getattr(cs, "strain_gain_unit", "strain") or "strain"
    if unit == "strain":
        return float(cs.strain_gain)
    try:
        return float(cs.strain_gain) * robot_signal(robot).per_strain(unit)
    except InputError as exc:
        raise InputError(f"controller.strain_gain_unit = {unit!r} cannot be converted: {exc.detail}",
                         field=exc.field, source=getattr(robot, "source", None)) from None
