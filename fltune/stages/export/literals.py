"""Shortest round-tripping decimal literals for generated C (and for anything else that must not lose
a bit between Python and a compiler).

- double: ``repr(float)`` is Python's shortest string that parses back to the same binary64.
- float: the shortest decimal that parses back to the same binary32 (``numpy.format_float_positional``
  / ``format_float_scientific`` with ``unique=True`` implement exactly this search), with an ``f``
  suffix so that a Cortex-M4F never falls back to software doubles.

Non-finite values become the runtime's ``FLTUNE_INF`` macro (``+-``) and NaN is rejected: a parameter
set never holds a NaN. A finite value that does not survive the precision -- overflow to infinity,
or a non-zero value that underflows to ``0.0f`` or to a denormal -- is refused with
:class:`LiteralRangeError` (an :class:`fltune.errors.InputError`, exit 2; still a ``ValueError``).

Text: :func:`c_comment_text` and :func:`c_string_literal` are the one way free text enters generated
C (comment and string contexts made safe: no ``*/``, ``/*``, ``//``, trigraphs, backslashes, quotes,
control or non-ASCII characters survive unescaped).
"""

from __future__ import annotations

import math

import numpy as np

from fltune.errors import InputError

__all__ = ["c_double_literal", "c_float_literal", "c_literal", "shortest_float32_decimal",
           "LiteralRangeError", "c_comment_text", "c_string_literal"]

_F32_TINY = float(np.finfo(np.float32).tiny)
_F64_TINY = float(np.finfo(np.float64).tiny)


class LiteralRangeError(InputError):
    """A value that the chosen C precision cannot hold (overflow, underflow, denormal)."""


def _refuse(x: float, precision: str, why: str) -> LiteralRangeError:
    return LiteralRangeError(f"value {x!r} does not survive {precision} precision ({why}); export "
                             "refused")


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
    if x != 0.0 and abs(x) < _F64_TINY:
        raise _refuse(x, "double", "a denormal")
    return _with_point(repr(x))


def c_float_literal(x: float) -> str:
    """C literal of the binary32 value nearest ``x``, with ``f`` suffix (``FLTUNE_INF`` for infinity)."""
    x = float(x)
    if math.isnan(x):
        raise ValueError("NaN has no place in a parameter set")
    if math.isinf(x):
        return "FLTUNE_INF" if x > 0 else "(-FLTUNE_INF)"
    with np.errstate(over="ignore", under="ignore"):
        f = np.float32(x)
    if not np.isfinite(f):
        raise _refuse(x, "float", "overflows binary32")
    if x != 0.0 and abs(float(f)) < _F32_TINY:
        raise _refuse(x, "float", "underflows to 0.0f" if f == 0 else "a binary32 denormal")
    return shortest_float32_decimal(x) + "f"


def c_literal(x: float, precision: str) -> str:
    """``c_float_literal`` or ``c_double_literal`` by ``precision`` ("float" | "double")."""
    return c_float_literal(x) if precision == "float" else c_double_literal(x)


def c_comment_text(text: str) -> str:
    """Text safe inside a C block comment (and a ``//`` comment): one line, printable ASCII.

    Everything outside ``[A-Za-z0-9 _.,:;()+-=#@%&<>[]{}|~^!$']`` -- in particular ``*``, ``/``,
    ``\\``, ``?`` (trigraphs), quotes, newlines and non-ASCII -- becomes ``<U+XXXX>``.
    """
    allowed = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 _.,:;()+-=#@%&<>"
                  "[]{}|~^!$'")
    return "".join(ch if ch in allowed else f"<U+{ord(ch):04X}>" for ch in str(text))


def c_string_literal(text: str) -> str:
    """A C string literal (with quotes) holding ``text`` as UTF-8: ``\\``, ``"``, ``?`` and every
    byte outside printable ASCII escaped (three-digit octal, so no escape swallows what follows)."""
    out = ['"']
    for b in str(text).encode("utf-8", "backslashreplace"):
        ch = chr(b)
        if ch in '\\"?' or not 0x20 <= b < 0x7F:
            out.append(f"\\{b:03o}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)
