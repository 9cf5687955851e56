"""Unit strings of numeric fields (``"12 mm"``, ``"70 GPa"``, ``"1 kHz"``): grammar and tables.

Grammar: ``NUMBER [UNIT]`` with NUMBER a decimal (``12``, ``-0.5``, ``.5``, ``1.5e-3``; ASCII digits
only) and UNIT a symbol from the field's table. **Unit symbols are case-sensitive**, as SI prefixes
are: ``mg`` is a milligram and ``Mg`` is not in the table (it is refused, never read as ``mg``);
``mm`` is a millimetre and ``Mm`` is refused. Spelling variants that cannot be confused are
normalised: ``Nm``/``N·m``/``N*m`` -> ``N m``, ``m2``/``m²``/``m**2`` -> ``m^2``, spaces around
``/``, ``μ`` (Greek mu) -> ``µ`` (micro sign). A number that overflows binary64 (``1e999 mm``) is
refused; only the spellings ``inf``/``.inf``/``+inf``/``infinity`` mean infinity.
"""

from __future__ import annotations

import math
import re

__all__ = ["UNITS", "parse_quantity", "normalise_unit", "INF_SPELLINGS"]

_PI = math.pi

#: kind -> {unit symbol (case-sensitive): factor to SI}
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "µm": 1e-6, "km": 1e3, "in": 0.0254},
    "mass": {"kg": 1.0, "g": 1e-3, "mg": 1e-6, "t": 1e3, "lb": 0.45359237},
    "inertia": {"kg m^2": 1.0, "kg mm^2": 1e-6, "kg cm^2": 1e-4, "g cm^2": 1e-7, "g mm^2": 1e-9,
                "g m^2": 1e-3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N/m^2": 1.0, "N/mm^2": 1e6},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3, "kg/dm^3": 1e3, "g/mm^3": 1e6, "t/m^3": 1e3},
    "area": {"m^2": 1.0, "mm^2": 1e-6, "cm^2": 1e-4},
    "second_moment": {"m^4": 1.0, "mm^4": 1e-12, "cm^4": 1e-8},
    "torque": {"N m": 1.0, "mN m": 1e-3, "N mm": 1e-3, "N cm": 1e-2, "kN m": 1e3},
    "speed": {"rad/s": 1.0, "deg/s": _PI / 180.0, "rpm": 2 * _PI / 60.0, "rev/s": 2 * _PI},
    "viscous": {"N m s/rad": 1.0, "mN m s/rad": 1e-3, "N m/(rad/s)": 1.0, "Nms/rad": 1.0},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0},
    "frequency": {"Hz": 1.0, "kHz": 1e3},
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": _PI / 180.0, "°": _PI / 180.0},
    "acceleration": {"m/s^2": 1.0, "g0": 9.80665, "mm/s^2": 1e-3},
    "kp": {"N m/rad": 1.0},
    "ki": {"N m/(rad s)": 1.0},
    "kd": {"N m s/rad": 1.0},
    "torque_constant": {"N m/A": 1.0, "mN m/A": 1e-3},
}

INF_SPELLINGS = frozenset({"inf", ".inf", "+inf", "infinity", "+infinity", "+.inf"})

_NUMBER_RE = re.compile(r"^\s*([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)\s*(.*?)\s*$")


def normalise_unit(u: str) -> str:
    """Canonical spelling of a unit symbol (case kept: SI prefixes are case-sensitive)."""
    u = u.strip().replace("μ", "µ").replace("**", "^")
    for ch in ("·", "⋅", "*"):
        u = u.replace(ch, " ")
    u = u.replace("²", "^2").replace("³", "^3").replace("⁴", "^4")
    u = re.sub(r"\s+", " ", u)
    u = re.sub(r"\bNm\b", "N m", u)            # "Nm" -> "N m"
    u = re.sub(r"\bmNm\b", "mN m", u)          # "mNm" -> "mN m"
    u = re.sub(r"\bkNm\b", "kN m", u)
    u = re.sub(r"\bNmm\b", "N mm", u)
    u = re.sub(r"\bNcm\b", "N cm", u)
    u = re.sub(r"([A-Za-zµ])([234])\b", r"\1^\2", u)   # m2 -> m^2, mm4 -> mm^4
    u = u.replace(" / ", "/").replace("/ ", "/").replace(" /", "/")
    return u


def parse_quantity(text: str, kind: str) -> float:
    """Parse a unit string such as ``"12 mm"`` or ``"70 GPa"`` into SI for quantity ``kind``.

    Parameters
    ----------
    text : str
        Number followed by an optional unit (no unit: SI).
    kind : str
        Key of :data:`UNITS` (``"length"``, ``"mass"``, ``"pressure"``, ...).

    Returns
    -------
    float
        The value in SI.

    Raises
    ------
    ValueError
        Not a number, a number out of the binary64 range, or a unit not in the table (the message
        starts with ``unknown unit``).

    Examples
    --------
    >>> parse_quantity("12 mm", "length")
    0.012
    >>> parse_quantity("1 kHz", "frequency")
    1000.0
    """
    s = text.strip()
    if s.lower() in INF_SPELLINGS:
        return math.inf
    m = _NUMBER_RE.match(s)
    if not m:
        raise ValueError(f"not a number with a unit: {text!r}")
    value = float(m.group(1))
    unit = m.group(2)
    if not math.isfinite(value):
        raise ValueError(f"number out of range: {m.group(1)[:30]!r}")
    if not unit:
        return value
    table = UNITS.get(kind, {})
    key = normalise_unit(unit)
    if key not in table:
        raise ValueError(f"unknown unit {unit!r} (unit symbols are case-sensitive)")
    out = value * table[key]
    if not math.isfinite(out):
        raise ValueError(f"number out of range: {text[:30]!r}")
    return out
