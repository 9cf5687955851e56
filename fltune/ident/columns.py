"""Column mapping and units of measured logs: ``NAME[unit]`` specs, header units, SI conversion.

A column is named by a *spec*: ``NAME``, ``NAME[unit]`` (or ``NAME [unit]``, ``NAME (unit)``), or
``#N`` / ``#N[unit]`` for the N-th column of a CSV (1-based; for exports whose header repeats names,
such as TwinCAT Scope's ``Time``/``Value`` pairs). Names match case-insensitively, blanks trimmed,
either the whole header cell or the header cell without its unit.

Units (converted to SI inside fltune; matched case-insensitively, ``u``/``µ``/``μ`` alike):

- time: ``s``, ``ms``, ``us``, ``ns``;
- strain: ``m/m`` (also ``1``, ``-``), ``mm/m``, ``ue``/``microstrain``/``um/m``/``ppm``;
- angle: ``rad``, ``mrad``, ``deg``/``°``, ``rev``;
- torque: ``Nm``/``N m``/``N*m``, ``mNm``;
- current: ``A``, ``mA``.

Precedence: the unit in the option, else the unit in the header (or a units row), else SI. A unit
in the option always wins over the header. A time column without any stated unit is read as
seconds only when that gives a plausible bench rate (:data:`fltune.ident.logs.LOG_RATE_RANGE_HZ`);
if seconds do not and ms or us would, :func:`check_unstated_time_unit` refuses with the fix.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from fltune.errors import InputError

__all__ = ["ColumnSpec", "Column", "parse_spec", "split_unit", "unit_factor", "UNITS",
           "resolve_columns", "check_unstated_time_unit"]

_MICRO = ("µ", "μ")
#: quantity -> unit token (lower case, blanks removed, micro sign as 'u') -> factor to SI
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "us": 1e-6,
             "ns": 1e-9},
    "strain": {"m/m": 1.0, "1": 1.0, "-": 1.0, "mm/m": 1e-3, "ue": 1e-6, "uε": 1e-6,
               "microstrain": 1e-6, "um/m": 1e-6, "ppm": 1e-6},
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0, "°": math.pi / 180.0,
              "degree": math.pi / 180.0, "degrees": math.pi / 180.0, "rev": 2.0 * math.pi},
    "torque": {"nm": 1.0, "n*m": 1.0, "n·m": 1.0, "n.m": 1.0, "mnm": 1e-3},
    "current": {"a": 1.0, "ma": 1e-3},
}
_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*(?:\[(?P<u1>[^\[\]]*)\]|\((?P<u2>[^()]*)\))\s*$")


def _norm_unit(u: str) -> str:
    u = u.strip().lower().replace(" ", "")
    for m in _MICRO:
        u = u.replace(m, "u")
    return u


def _norm_name(name: str) -> str:
    return " ".join(name.strip().lower().split())


def split_unit(text: str) -> tuple[str, str | None]:
    """``"Time [ms]"`` -> ``("Time", "ms")``; ``"time"`` -> ``("time", None)``."""
    m = _UNIT_RE.match(text.strip())
    if m and m.group("name").strip():
        u = m.group("u1") if m.group("u1") is not None else m.group("u2")
        return m.group("name").strip(), (u.strip() or None)
    return text.strip(), None


def unit_factor(quantity: str, unit: str | None) -> float | None:
    """Factor from ``unit`` to SI for ``quantity`` (1.0 for no unit); None if unknown."""
    if unit is None:
        return 1.0
    return UNITS[quantity].get(_norm_unit(unit))


def is_unit_token(cell: str) -> bool:
    """A cell of a units row: ``[ms]``, ``(s)``, or a known unit of any quantity."""
    c = cell.strip()
    if not c:
        return True
    if (c[0], c[-1]) in (("[", "]"), ("(", ")")):
        return True
    u = _norm_unit(c)
    return any(u in table for table in UNITS.values())


@dataclass(frozen=True)
class ColumnSpec:
    """A column named by an option (or the default name): ``name`` or ``index``, and a unit."""
    name: str | None
    index: int | None = None          # 1-based column number ("#N")
    unit: str | None = None
    option: str | None = None         # e.g. "--strain-column" (None: the default name)

    @property
    def text(self) -> str:
        base = f"#{self.index}" if self.index is not None else str(self.name)
        return base + (f"[{self.unit}]" if self.unit else "")


def parse_spec(text: str, option: str | None = None) -> ColumnSpec:
    """Parse ``NAME``, ``NAME[unit]``, ``#N`` or ``#N[unit]`` (see module docstring)."""
    name, unit = split_unit(str(text))
    if not name:
        raise InputError(f"expected a column name such as 'time' or 'time[ms]', got {text!r}",
                         field=option or "column")
    if re.fullmatch(r"#\s*[0-9]+", name):
        k = int(name[1:])
        if k < 1:
            raise InputError(f"column numbers start at #1, got {text!r}", field=option or "column")
        return ColumnSpec(name=None, index=k, unit=unit, option=option)
    return ColumnSpec(name=name, unit=unit, option=option)


@dataclass(frozen=True)
class Column:
    """A column offered by a log file: what it is called and where it is."""
    label: str                         # as shown to the user (header cell, or MAT path)
    keys: tuple[str, ...]              # normalised names that select it
    unit: str | None                   # unit stated in the file (header or units row)
    position: int                      # 0-based index in the file's column list
    number: int | None = None          # 1-based CSV column number (for "#N"), None for MAT
    aliases: tuple[str, ...] = ()      # other names shown to the user (MAT labels, names lists)

    @property
    def shown(self) -> str:
        return repr(self.label) + (f" ({', '.join(self.aliases)})" if self.aliases else "")


def _match(spec: ColumnSpec, columns: list[Column]) -> list[Column]:
    if spec.index is not None:
        return [c for c in columns if c.number == spec.index]
    key = _norm_name(spec.name)
    return [c for c in columns if key in c.keys]


def _available(columns: list[Column]) -> str:
    shown = ", ".join(c.shown for c in columns[:40])
    more = f" (+{len(columns) - 40} more)" if len(columns) > 40 else ""
    return (shown + more) or "none"


def resolve_columns(columns: list[Column], specs: dict[str, ColumnSpec], required, optional=(),
                    one_of=(), src: str = "", defaults_only: bool = True
                    ) -> dict[str, tuple[Column, float, str]]:
    """Select the file columns for each quantity and their factor to SI.

    Parameters
    ----------
    columns : list of Column
        What the file offers.
    specs : dict quantity -> ColumnSpec
        The user's options; quantities without one use the default name (the quantity).
    required, optional, one_of : tuple of str
        Quantities needed, read when present, at least one of which must be present.

    Returns
    -------
    dict quantity -> (Column, factor to SI, unit label)

    Raises
    ------
    InputError
        A missing or ambiguous column (the message lists the file's columns), an unknown unit.
    """
    out: dict[str, tuple[Column, float, str]] = {}
    quantities = list(required) + list(optional) + list(one_of)
    for q in quantities:
        spec = specs.get(q) or ColumnSpec(name=q)
        found = _match(spec, columns)
        if not found:
            if q in optional or (q in one_of and spec.option is None):
                continue
            if spec.option is None and q in required:
                raise InputError(f"missing column; the header has {_available(columns)}, expected "
                                 f"{', '.join(tuple(required) + tuple(one_of[:1]))} (or name the "
                                 f"column with --{q}-column NAME[unit])", field=q, source=src)
            raise InputError(f"missing column {spec.text!r} (from {spec.option or 'the default'});"
                             f" the file has {_available(columns)}", field=spec.option or q,
                             source=src)
        if len(found) > 1:
            listed = ", ".join(f"{c.label!r}" + (f" #{c.number}" if c.number else "")
                               for c in found[:10])
            raise InputError(f"column name {spec.text!r} matches {len(found)} columns "
                             f"({listed}): name one exactly"
                             + (" or by number, e.g. --" + q + "-column '#"
                                + str(found[1].number) + "'" if found[1].number else ""),
                             field=spec.option or q, source=src)
        col = found[0]
        unit = spec.unit if spec.unit is not None else col.unit
        fac = unit_factor(q, unit)
        if fac is None:
            known = ", ".join(sorted(UNITS[q]))
            where = f"option {spec.option}" if spec.unit is not None else f"header {col.label!r}"
            raise InputError(f"unit {unit!r} (in the {where}) is not a {q} unit; expected one of "
                             f"{known}" + ("" if spec.unit is not None else
                                           f" (override it: --{q}-column '{spec.text}[unit]')"),
                             field=col.label, source=src)
        out[q] = (col, fac, unit or "SI")
    if one_of and not any(q in out for q in one_of):
        raise InputError(f"missing column: need one of {' or '.join(one_of)}; the header has "
                         f"{_available(columns)}", field="/".join(one_of), source=src)
    return out


def check_unstated_time_unit(t_raw: np.ndarray, label: str, src: str,
                             rate_range_hz: tuple[float, float]) -> None:
    """Refuse a time column without a stated unit that reads as ms or us, not as seconds.

    A bench logs at 10 Hz - 1 MHz (``rate_range_hz``). If the median step read as seconds gives a
    rate outside that range and read as ms or us gives one inside it, the column is in ms/us (or
    is a sample counter): never read it as seconds; the message names the fix.
    """
    if t_raw.size < 2:
        return
    dt = np.diff(t_raw)
    if not np.all(np.isfinite(dt)):
        return
    h = float(np.median(dt))
    if not h > 0.0:
        return
    lo, hi = rate_range_hz
    if lo <= 1.0 / h <= hi:
        return
    alts = [(u, 1.0 / (h * f)) for u, f in (("ms", 1e-3), ("us", 1e-6)) if lo <= 1.0 / (h * f) <= hi]
    if not alts:
        return       # neither: the time check names the range
    name = split_unit(label)[0]
    as_ = " or ".join(f"{r:.6g} Hz read as {u}" for u, r in alts)
    raise InputError(f"no unit stated and the median step {h:.6g} gives {1.0 / h:.6g} Hz read as "
                     f"seconds (outside [{lo:g}, {hi:g}] Hz) but {as_}: refusing to guess; state "
                     f"the unit, e.g. --time-column '{name}[{alts[0][0]}]' (or "
                     f"'{name} [{alts[0][0]}]' in the header)", field=label, source=src)
