"""Verification of a parameter set: linear checks, the paper's experiments in simulation, robustness,
pass/fail checks and a self-contained report (docs/verify.md).

``run_verify(params, scenarios=None, monte_carlo=0, jobs=1, seed=0, report_dir=None, progress=None)``
returns a :class:`VerifyResult` with ``.passed`` and ``.to_dict()`` (the ``fltune verify --json``
contract). Importing this package is cheap: numpy only; the simulator, python-control and matplotlib
load when used.
"""

from .checks import Check, check_max, check_min, check_true
from .requirements import REQUIREMENT_KEYS, Requirements, resolve_requirements
from .runner import VERIFY_SCHEMA, VerifyResult, run_verify
from .scenarios import SCENARIO_NAMES

__all__ = ["run_verify", "VerifyResult", "VERIFY_SCHEMA", "Check", "check_max", "check_min", "check_true",
           "REQUIREMENT_KEYS", "Requirements", "resolve_requirements", "SCENARIO_NAMES"]
