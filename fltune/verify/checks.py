"""Pass/fail check objects shared by every verify stage.

A check is one requirement applied to one measured figure: ``{name, value, limit, passed}`` (the JSON
contract of ``fltune verify``), plus the comparison used, the unit and a one-line detail saying where
the value comes from. A NaN value (a figure that could not be computed) never passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["Check", "check_max", "check_min", "check_true", "all_passed"]


@dataclass(frozen=True)
class Check:
    """One requirement check.

    Attributes
    ----------
    name : dotted identifier, e.g. ``free_motion.fl-vb-psmc.tip_error_max_m``.
    value : measured value (SI units, see ``unit``); 1.0/0.0 for boolean checks.
    limit : requirement threshold in the same unit.
    passed : whether ``value`` satisfies ``comparison`` against ``limit``.
    comparison : ``"<="``, ``">="`` or ``"is"`` (boolean: value must be 1).
    unit : unit of value and limit (``"m"``, ``"rad/s"``, ``"1"`` ...).
    detail : one line: where the figure comes from.
    """
    name: str
    value: float
    limit: float
    passed: bool
    comparison: str = "<="
    unit: str = ""
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain dict with the contract keys first."""
        return {"name": self.name, "value": _plain(self.value), "limit": _plain(self.limit),
                "passed": bool(self.passed), "comparison": self.comparison, "unit": self.unit,
                "detail": self.detail}


def _plain(x: Any) -> Any:
    if isinstance(x, bool):
        return x
    try:
        return float(x)
    except (TypeError, ValueError):
        return x


def check_max(name: str, value: float, limit: float, unit: str = "", detail: str = "") -> Check:
    """Check ``value <= limit`` (NaN fails).

    Examples
    --------
    >>> check_max("tip", 0.001, 0.002, "m").passed
    True
    >>> check_max("tip", float("nan"), 0.002, "m").passed
    False
    """
    v = float(value)
    return Check(name, v, float(limit), bool(math.isfinite(v) and v <= limit), "<=", unit, detail)


def check_min(name: str, value: float, limit: float, unit: str = "", detail: str = "") -> Check:
    """Check ``value >= limit`` (NaN fails; +inf passes).

    Examples
    --------
    >>> check_min("damping", 0.1, 0.05).passed
    True
    """
    v = float(value)
    return Check(name, v, float(limit), bool(not math.isnan(v) and v >= limit), ">=", unit, detail)


def check_true(name: str, ok: bool, detail: str = "") -> Check:
    """Boolean check: value 1.0 when ``ok``, limit 1.0.

    Examples
    --------
    >>> check_true("stable", False).to_dict()["passed"]
    False
    """
    return Check(name, 1.0 if ok else 0.0, 1.0, bool(ok), "is", "bool", detail)


def all_passed(checks) -> bool:
    """True when every check passed (and there is at least one)."""
    checks = list(checks)
    return bool(checks) and all(c.passed for c in checks)
