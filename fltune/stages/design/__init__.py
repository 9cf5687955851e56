"""Assemble the design parameter set (PARAMS.yaml, schema ``fltune-params/1``) from a model.

Pipeline (docs/design.md), one function per step in :mod:`fltune.stages.design.steps`: payload set -> joint
gains (robot file or auto) -> modes (joint-controlled, K_s = 0) -> band (eq. 32) -> strain loops ->
certificates (small gain, eqs. 33-35) -> K_s (root locus + optimiser) -> margins (joint loop, circle
criterion) -> deflection map (eq. 15, payload-scheduled). :func:`design` chains them
(:mod:`fltune.stages.design.pipeline`).
"""

from __future__ import annotations

from fltune.params import PARAMS_SCHEMA  # noqa: F401  (one definition)
# re-exported: the reader moved to fltune.params (export/verify need not import design to read a file)
from fltune.params import load_params, _decode_nonfinite as _json_inf  # noqa: F401
from fltune.stages.design.options import DEFAULT_OPTIONS, MAX_FILTER_ORDER, validate_options as _options  # noqa: F401
from fltune.stages.design.pipeline import DesignResult, design, design_parameters
from fltune.stages.design.checks import recovery_deceleration_budget
from fltune.stages.design.steps import (payload_masses as _payload_masses,  # noqa: F401
                                 models_for_payloads as _models_for_payloads,
                                 freq_grid as _freq_grid, response as _response)
from fltune.joint_gains import coupling_velocity_peak_ratio, pid_rule

__all__ = ["PARAMS_SCHEMA", "DEFAULT_OPTIONS", "design_parameters", "design", "DesignResult",
           "load_params", "pid_rule", "coupling_velocity_peak_ratio", "recovery_deceleration_budget",
           "write_plots"]


def write_plots(result: DesignResult, out_dir) -> list:
    """PNG design plots (fltune.design_plots.write_design_plots). Returns the paths."""
    from fltune.design_plots import write_design_plots
    return write_design_plots(result, out_dir)
