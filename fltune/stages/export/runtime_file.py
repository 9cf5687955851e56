"""The flat, versioned runtime parameter set (``fltune_params: 1``) and its YAML/JSON writers.

One canonical ordered dict (:func:`runtime_data`) is built from a design parameter set (PARAMS.yaml,
contract keys in the design docs); every output format (YAML, JSON, ROS 2, C) is rendered from it, so the
formats cannot disagree. The dict is flat (no nested mappings, arrays are flat lists), carries units in
its key names and its provenance (fltune version, hash of the design file, hash of its own content), and
no timestamp: the same input gives the same bytes.

Controller variants (``controller=``) follow the contract switches of :mod:`fltune.control`:
fl-vb-psmc = as designed; vb-psmc-no-deflection = deflection off; vb-psmc = K_s = 0 and deflection off;
psmc = V = inf, K_s = 0, deflection off; pd-sat = torque-limited PD (law ``pd-sat``, K_s = 0, deflection
off); pid = V = F = inf, K_s = 0, deflection off. Gravity compensation and the actuator clamp stay.
"""

from __future__ import annotations

import math
from typing import Any

from fltune.errors import InputError

__all__ = ["RUNTIME_SCHEMA_VERSION", "PARAMS_SCHEMA", "CONTROLLER_VARIANTS", "runtime_data",
           "render_yaml", "render_json", "cmsis_from_scipy_sos", "table_is_uniform"]

RUNTIME_SCHEMA_VERSION = 1
from fltune.control.factory import CONTROLLER_NAMES as CONTROLLER_VARIANTS  # noqa: E402
from fltune.params import PARAMS_SCHEMA, parse_float  # noqa: E402
#: relative tolerance on the spacing of a deflection table for the C runtime's index arithmetic
UNIFORM_RTOL = 1e-12


def cmsis_from_scipy_sos(sos: list[list[float]]) -> list[list[float]]:
    """scipy rows ``[b0 b1 b2 1 a1 a2]`` -> CMSIS-DSP biquad stages ``[b0 b1 b2 -a1 -a2]``.

    CMSIS-DSP (``arm_biquad_cascade_df1_f32`` / ``arm_biquad_cascade_df2T_f32``) computes
    ``y = b0 x + b1 x1 + b2 x2 + a1 y1 + a2 y2``, i.e. its feedback coefficients are the negated scipy
    denominators. Rows with ``a0 != 1`` are normalised first.
    """
    out = []
    for row in sos:
        b0, b1, b2, a0, a1, a2 = (float(v) for v in row)
        if a0 != 1.0:
            b0, b1, b2, a1, a2 = b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0
        out.append([b0, b1, b2, -a1, -a2])
    return out


def table_is_uniform(theta: list[float], rtol: float = UNIFORM_RTOL) -> bool:
    """True when ``theta`` is strictly increasing with equal steps (to ``rtol`` of the step)."""
    if len(theta) < 2:
        return False
    step = (theta[-1] - theta[0]) / (len(theta) - 1)
    if not step > 0:
        return False
    return all(abs((theta[i + 1] - theta[i]) - step) <= rtol * step for i in range(len(theta) - 1))


def runtime_data(params: dict[str, Any], *, controller: str = "fl-vb-psmc",
                 source: str = "<params>", controller_params=None) -> dict[str, Any]:
    """The flat runtime parameter set of one controller variant from a design parameter set.

    Parameters
    ----------
    params : dict
        Design parameter set (PARAMS.yaml / ``fltune design --json``), schema ``fltune-params/1``.
    controller : str
        One of :data:`CONTROLLER_VARIANTS`; the contract switches are applied (see module docstring).
    source : str
        File name for error messages.
    controller_params : fltune.params.ControllerParams, optional
        The full parameter set already parsed from ``params`` (possibly with a scenario's overrides
        applied, e.g. verify's collision torque limit); default: parsed from ``params``.

    Returns
    -------
    dict
        Ordered, flat, JSON/YAML-ready dict (floats, ints, strings, bools, flat lists); ``inf`` kept as
        ``math.inf``.

    Raises
    ------
    InputError
        Missing or invalid field (one line naming the field).
    """
    from fltune import __version__
    from fltune.control import variant_params
    from fltune.fileio import canonical_hash
    from fltune.params import ControllerParams

    if not isinstance(params, dict):
        raise InputError(f"must be a mapping, got {type(params).__name__}", source=source)
    schema = params.get("schema")
    if schema != PARAMS_SCHEMA:
        raise InputError(f"must be {PARAMS_SCHEMA!r}, got {schema!r}", field="schema", source=source)
    if controller not in CONTROLLER_VARIANTS:
        raise InputError(f"must be one of {', '.join(CONTROLLER_VARIANTS)}, got {controller!r}",
                         field="controller", source=source)
    # One parser for every consumer: the controllers' own (validates, names the field on error).
    full = controller_params if controller_params is not None else \
        ControllerParams.from_design_dict(params, source=source)
    eff = variant_params(controller, full)
    fs, kp, ki, kd = eff.sample_rate_hz, eff.kp, eff.ki, eff.kd
    F, V, H = eff.torque_limit_nm, eff.velocity_limit_rad_s, eff.time_constant_s
    ks, gc, tmax = eff.strain_gain, eff.gravity_compensation_nm, eff.actuator_peak_torque_nm
    if kp + ki / fs + kd * fs <= 0:
        raise InputError("kp, ki, kd must not all be zero", field="vbpsmc.kp", source=source)
    # The band-pass as designed (kept for information when a variant switches K_s off; a runtime
    # runs the filter only when K_s != 0). No filter at all: one pass-through section.
    sos_arr = full.filter_sos if full.filter_sos.shape[0] else [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]
    sos = [[float(v) for v in row] for row in sos_arr]
    cmsis = cmsis_from_scipy_sos(sos)
    filt = params.get("filter", {}) or {}
    if not isinstance(filt, dict):
        raise InputError(f"must be a mapping, got {filt!r}", field="filter", source=source)
    method = filt.get("discretisation") or filt.get("method") or \
        "scipy.signal.butter(order, [low_hz, high_hz], 'bandpass', fs=sample_rate_hz, output='sos') " \
        "(bilinear transform, band edges pre-warped)"
    # Ranges the C runtime's fast path relies on (docs/firmware-integration.md, "Numerics"); far
    # beyond anything physical, so only corrupted files trip them.
    if abs(full.strain_gain) > 1e6:
        raise InputError(f"must be within +-1e6 (rad/s per strain), got {full.strain_gain!r}",
                         field="strain_feedback.gain", source=source)
    ks_signal = ks / eff.strain_signal_per_strain   # K_s in rad/s per signal unit (the firmware's)
    if abs(full.strain_gain / full.strain_signal_per_strain) > 1e6 or abs(full.strain_signal_offset) > 1e9:
        raise InputError(f"K_s in the signal's unit must be within +-1e6 and the offset within +-1e9, got "
                         f"{full.strain_gain / full.strain_signal_per_strain!r}, "
                         f"{full.strain_signal_offset!r}", field="strain_feedback.signal_per_strain",
                         source=source)
    sig_unit = str((params.get("strain_feedback") or {}).get("signal_unit", "strain"))
    if abs(full.deflection_coefficient_rad) > math.pi or any(
            abs(v) > math.pi for v in full.deflection_table_offset_rad):
        raise InputError("deflection offsets must be within +-pi rad", field="deflection",
                         source=source)
    for key, v in (("vbpsmc.kp", kp), ("vbpsmc.ki", ki), ("vbpsmc.kd", kd)):
        if v > 1e6:
            raise InputError(f"must be <= 1e6, got {v!r}", field=key, source=source)
    dmode = eff.deflection_mode
    dcoef = eff.deflection_coefficient_rad
    tth = [float(v) for v in eff.deflection_table_theta_rad]
    toff = [float(v) for v in eff.deflection_table_offset_rad]
    law = "pd-sat" if controller == "pd-sat" else "psmc"
    proxy_start = "reference" if controller == "pid" else "measurement"
    filter_order = filt.get("order", 2 * len(sos))
    try:
        filter_order = int(filter_order)
    except (TypeError, ValueError):
        raise InputError(f"must be an integer, got {filter_order!r}", field="filter.order",
                         source=source) from None

    T = 1.0 / fs
    robot_name = None
    model = params.get("model")
    if isinstance(model, dict) and isinstance(model.get("robot"), dict):
        robot_name = model["robot"].get("name")

    out: dict[str, Any] = {
        "fltune_params": RUNTIME_SCHEMA_VERSION,
        "fltune_version": __version__,
        "design_fltune_version": str(params.get("fltune_version", "")),
        "design_input_hash": str(params.get("input_hash", "")),
        "source_hash": canonical_hash(params),
        "robot_name": str(robot_name) if robot_name is not None else "",
        "controller": controller,
        "control_law": law,
        "proxy_start": proxy_start,
        "conventions": "theta from the horizontal, counter-clockwise positive (rad); strain "
                       "eps = (h/2) w''(x_s) (m/m, negative under gravity at theta = 0); torque at the "
                       "joint, positive towards increasing theta (N m)",
        "sample_rate_hz": fs,
        "sample_period_s": T,
        "kp_nm_per_rad": kp,
        "ki_nm_per_rad_s": ki,
        "kd_nm_s_per_rad": kd,
        "torque_limit_nm": F,
        "velocity_limit_rad_s": V,
        "time_constant_s": H,
        "strain_gain_rad_s_per_strain": ks,
        "strain_signal_unit": sig_unit,
        "strain_signal_per_strain": eff.strain_signal_per_strain,
        "strain_signal_offset": eff.strain_signal_offset,
        "strain_signal_sign": eff.strain_signal_sign,
        "strain_gain_signal": ks_signal,
        "filter_discretisation": str(method),
        "filter_low_hz": parse_float(filt.get("low_hz", 0.0), "filter.low_hz", source),
        "filter_high_hz": parse_float(filt.get("high_hz", 0.0), "filter.high_hz", source),
        "filter_center_hz": parse_float(filt.get("center_hz", 0.0), "filter.center_hz", source),
        "filter_order": filter_order,
        "filter_n_sections": len(sos),
        "filter_sos_scipy": [v for row in sos for v in row],
        "filter_sos_cmsis": [v for row in cmsis for v in row],
        "deflection_mode": dmode,
        "deflection_coefficient_rad": dcoef,
        "deflection_table_uniform": table_is_uniform(tth),
        "deflection_table_theta_rad": tth,
        "deflection_table_offset_rad": toff,
        "gravity_compensation_nm": gc,
        "actuator_peak_torque_nm": tmax,
        "deflection_schedule_payload_kg": [float(v) for v in eff.deflection_schedule_payload_kg],
        "deflection_schedule_offset_rad": [float(v) for r in eff.deflection_schedule_offset_rad for v in r],
        "deflection_schedule_coefficient_rad": [float(v) for v in eff.deflection_schedule_coefficient_rad],
    }
    if eff.derivative_time_constant_s is not None:   # only when set: today's exports unchanged
        out["derivative_filter_time_constant_s"] = eff.derivative_time_constant_s
    out["params_hash"] = canonical_hash(out)
    return out


def render_yaml(data: dict[str, Any]) -> str:
    """YAML text of a runtime dict (deterministic, floats round-trip, ``.inf`` for infinity)."""
    from fltune.fileio import dump_yaml
    head = (f"# fltune runtime parameters, schema fltune_params: {data['fltune_params']}"
            f" (controller {data['controller']}).\n"
            "# Generated by `fltune export`; regenerate from PARAMS.yaml, do not edit.\n"
            "# filter_sos_scipy: rows [b0 b1 b2 1 a1 a2] flattened; filter_sos_cmsis: rows "
            "[b0 b1 b2 -a1 -a2] flattened.\n")
    return head + dump_yaml(data)


def render_json(data: dict[str, Any]) -> str:
    """JSON text of a runtime dict (non-finite values as the strings "inf"/"-inf")."""
    from fltune.fileio import dump_json
    return dump_json(data)
