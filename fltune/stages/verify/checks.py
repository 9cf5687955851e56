"""Pass/fail check objects shared by every verify stage.

A check is one requirement applied to one measured figure: ``{name, value, limit, passed}`` (the JSON
contract of ``fltune verify``), plus the comparison used, the unit and a one-line detail saying where
the value comes from. A NaN value (a figure that could not be computed) never passes.

Every check has a ``kind`` (docs/verify.md, "Check kinds"):

- ``simulation``: a figure measured in the nonlinear simulation of a scenario;
- ``linear``: a property of the linearised loop computed by verify's own route (its own loop build,
  other payloads or perturbed plants than design's, the one-sample delay design does not model);
- ``certificate``: a sufficient stability certificate re-derived by verify;
- ``restated``: a design constraint re-evaluated on the same model, or a figure that cannot fail on a
  set that design found stable. It still fails a hand-edited set, but it is not independent evidence.

The independent checks are every check whose kind is not ``restated``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["Check", "check_max", "check_min", "check_true", "all_passed", "KINDS", "counts", "verdict_line"]

#: the check kinds; every kind but ``restated`` counts as independent evidence
KINDS = ("simulation", "linear", "certificate", "restated")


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
    kind : one of :data:`KINDS`.
    """
    name: str
    value: float
    limit: float
    passed: bool
    comparison: str = "<="
    unit: str = ""
    detail: str = ""
    kind: str = "simulation"

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"check kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def independent(self) -> bool:
        """True unless the check restates a design constraint."""
        return self.kind != "restated"

    def to_dict(self) -> dict[str, Any]:
        """Plain dict with the contract keys first."""
        return {"name": self.name, "value": _plain(self.value), "limit": _plain(self.limit),
                "passed": bool(self.passed), "comparison": self.comparison, "unit": self.unit,
                "detail": self.detail, "kind": self.kind}


def _plain(x: Any) -> Any:
    if isinstance(x, bool):
        return x
    try:
        return float(x)
    except (TypeError, ValueError):
        return x


def check_max(name: str, value: float, limit: float, unit: str = "", detail: str = "",
              kind: str = "simulation") -> Check:
    """Check ``value <= limit`` (NaN fails).

    Examples
    --------
    >>> check_max("tip", 0.001, 0.002, "m").passed
    True
    >>> check_max("tip", float("nan"), 0.002, "m").passed
    False
    """
    v = float(value)
    return Check(name, v, float(limit), bool(math.isfinite(v) and v <= limit), "<=", unit, detail, kind)


def check_min(name: str, value: float, limit: float, unit: str = "", detail: str = "",
              kind: str = "simulation") -> Check:
    """Check ``value >= limit`` (NaN fails; +inf passes).

    Examples
    --------
    >>> check_min("damping", 0.1, 0.05).passed
    True
    """
    v = float(value)
    return Check(name, v, float(limit), bool(not math.isnan(v) and v >= limit), ">=", unit, detail, kind)


def check_true(name: str, ok: bool, detail: str = "", kind: str = "simulation") -> Check:
    """Boolean check: value 1.0 when ``ok``, limit 1.0.

    Examples
    --------
    >>> check_true("stable", False).to_dict()["passed"]
    False
    """
    return Check(name, 1.0 if ok else 0.0, 1.0, bool(ok), "is", "bool", detail, kind)


def all_passed(checks) -> bool:
    """True when every check passed (and there is at least one)."""
    checks = list(checks)
    return bool(checks) and all(c.passed for c in checks)


def counts(checks) -> dict[str, dict[str, int]]:
    """Passed and total checks, independent (kind != "restated") and restated, and per kind.

    Examples
    --------
    >>> c = counts([check_max("a", 1, 2), check_max("b", 3, 2, kind="restated")])
    >>> c["independent"], c["restated"]
    ({'passed': 1, 'total': 1}, {'passed': 0, 'total': 1})
    """
    checks = list(checks)

    def tally(sel):
        return {"passed": sum(1 for c in sel if c.passed), "total": len(sel)}
    out = {"independent": tally([c for c in checks if c.kind != "restated"]),
           "restated": tally([c for c in checks if c.kind == "restated"])}
    out["by_kind"] = {k: tally([c for c in checks if c.kind == k]) for k in KINDS}
    return out


def verdict_line(checks, passed: bool | None = None) -> str:
    """The one-line verdict, independent evidence and re-checked design constraints counted apart.

    Examples
    --------
    >>> verdict_line([check_max("a", 3, 2), check_max("b", 1, 2), check_max("c", 1, 2, kind="restated")])
    'verify: FAILED (1 of 2 independent checks failed; 1 design constraint re-checked, all hold)'
    """
    checks = list(checks)
    ok = all_passed(checks) if passed is None else bool(passed)
    c = counts(checks)
    ind, res = c["independent"], c["restated"]
    n_fail = ind["total"] - ind["passed"]
    head = (f"{ind['passed']} of {ind['total']} independent checks passed" if n_fail == 0
            else f"{n_fail} of {ind['total']} independent checks failed")
    r_fail = res["total"] - res["passed"]
    noun = "constraint" if res["total"] == 1 else "constraints"
    tail = (f"{res['total']} design {noun} re-checked, " + ("all hold" if r_fail == 0 else f"{r_fail} fail")) \
        if res["total"] else "no design constraint re-checked"
    return f"verify: {'PASSED' if ok else 'FAILED'} ({head}; {tail})"
