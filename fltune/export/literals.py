"""Shortest round-tripping decimal literals for generated C (and for anything else that must not lose
a bit between Python and a compiler).

- double: ``repr(float)`` is Python's shortest string that parses back to the same binary64.
- float: the shortest decimal that parses back to the same binary32 (``numpy.format_float_positional``
  / ``format_float_scientific`` with ``unique=True`` implement exactly this search), with an ``f``
  suffix so that a Cortex-M4F never falls back to software doubles.

Non-finite values become the runtime's ``FLTUNE_INF`` macro (``+-``) and NaN is rejected: a parameter
set never holds a NaN.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["c_double_literal", "c_float_literal", "c_literal", "shortest_float32_decimal"]


def _with_point(s: str) -> str:
    """Make sure a decimal string reads as floating point in C (has a '.' or an exponent)."""
    if "." in s or "e" in s or "E" in s:
        return s
    return s + ".0"


def shortest_float32_decimal(x: float) -> str:
    """Shortest decimal string that rounds back to ``numpy.float32(x)``.

    Parameters
    ----------
    x : float
        Value (rounded to binary32 first, round-to-nearest-even).

    Returns
    -------
    str
        E.g. ``"0.1"`` for 0.1, ``"1e-30"`` for 1e-30; always contains '.' or 'e'.

    Examples
    --------
    >>> shortest_float32_decimal(0.1)
    '0.1'
    >>> shortest_float32_decimal(1.0)
    '1.0'
    """
    f = np.float32(x)
    if not np.isfinite(f):
        raise ValueError(f"not a finite float32: {x!r}")
    pos = np.format_float_positional(f, unique=True, trim="0")
    sci = np.format_float_scientific(f, unique=True, trim="0")
    # numpy writes "1.e-30"-style mantissas with trim="0"? normalise "x.e" -> "x.0e"
    sci = sci.replace(".e", ".0e")
    if pos.endswith("."):
        pos += "0"
    best = pos if len(pos) <= len(sci) else sci
    return _with_point(best)


def c_double_literal(x: float) -> str:
    """C literal of a binary64 value: ``repr`` (shortest round trip), ``FLTUNE_INF`` for infinity."""
    x = float(x)
    if math.isnan(x):
        raise ValueError("NaN has no place in a parameter set")
    if math.isinf(x):
        return "FLTUNE_INF" if x > 0 else "(-FLTUNE_INF)"
    return _with_point(repr(x))


def c_float_literal(x: float) -> str:
    """C literal of the binary32 value nearest ``x``, with ``f`` suffix (``FLTUNE_INF`` for infinity)."""
    x = float(x)
    if math.isnan(x):
        raise ValueError("NaN has no place in a parameter set")
    if math.isinf(x):
        return "FLTUNE_INF" if x > 0 else "(-FLTUNE_INF)"
    with np.errstate(over="ignore"):
        if not np.isfinite(np.float32(x)):
            raise ValueError(f"{x!r} overflows binary32")
    return shortest_float32_decimal(x) + "f"


def c_literal(x: float, precision: str) -> str:
    """``c_float_literal`` or ``c_double_literal`` by ``precision`` ("float" | "double")."""
    return c_float_literal(x) if precision == "float" else c_double_literal(x)
