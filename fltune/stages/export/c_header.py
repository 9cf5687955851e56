"""C export: ``fltune_params.h`` / ``fltune_params.c`` rendered from the runtime dict through Jinja2
templates, plus the hand-written reference runtime ``fltune_controller.h`` / ``fltune_controller.c``
copied verbatim.

The struct layout and its initialiser come from ONE field list (:func:`c_fields`), so the declaration
and the positional (C++-compatible) initialiser cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fltune.stages.export.literals import c_comment_text, c_double_literal, c_float_literal, c_string_literal

__all__ = ["CField", "c_fields", "c_verification", "render_c_files", "RUNTIME_FILES"]

RUNTIME_FILES = ("fltune_controller.h", "fltune_controller.c")
_DEFLECTION_CODES = {"off": "FLTUNE_DEFLECTION_OFF", "first-order": "FLTUNE_DEFLECTION_FIRST_ORDER",
                     "table": "FLTUNE_DEFLECTION_TABLE"}
_LAW_CODES = {"psmc": "FLTUNE_LAW_PSMC", "pd-sat": "FLTUNE_LAW_PD_SAT"}


@dataclass(frozen=True)
class CField:
    """One member of ``struct fltune_params``: declaration, initialisers (float/double), comment."""
    name: str
    decl: str
    init_float: str
    init_double: str
    comment: str


def _real(name: str, x: float, comment: str) -> CField:
    return CField(name, f"fltune_real {name}", c_float_literal(x), c_double_literal(x), comment)


def _int(name: str, code: str, comment: str) -> CField:
    return CField(name, f"int {name}", code, code, comment)


def _array(name: str, values: list[float], dims: str, comment: str, width: int | None = None) -> CField:
    def fmt(lit):
        items = [lit(v) for v in values]
        if width is None:
            return "{" + ", ".join(items) + "}"
        rows = [items[i:i + width] for i in range(0, len(items), width)]
        return "{" + ", ".join("{" + ", ".join(r) + "}" for r in rows) + "}"
    return CField(name, f"fltune_real {name}{dims}", fmt(c_float_literal), fmt(c_double_literal),
                  comment)


def c_fields(data: dict[str, Any]) -> list[CField]:
    """The members of ``struct fltune_params`` with both initialisers, in declaration order."""
    n_tab = len(data["deflection_table_theta_rad"])
    cap = max(n_tab, 1)
    tth = list(data["deflection_table_theta_rad"]) or [0.0]
    toff = list(data["deflection_table_offset_rad"]) or [0.0]
    extra = []
    if "derivative_filter_time_constant_s" in data:   # FLTUNE_DERIVATIVE_FILTER (docs/theory-controllers.md)
        extra.append(_real("derivative_filter_time_constant_s", data["derivative_filter_time_constant_s"],
                           "T_f of the first-order derivative low-pass, s"))
    return [
        _real("sample_rate_hz", data["sample_rate_hz"], "control rate, Hz"),
        _real("sample_period_s", data["sample_period_s"], "T = 1/sample_rate_hz, s"),
        _real("kp_nm_per_rad", data["kp_nm_per_rad"], "K_p, N m/rad (eq. 8)"),
        _real("ki_nm_per_rad_s", data["ki_nm_per_rad_s"], "K_i, N m/(rad s)"),
        _real("kd_nm_s_per_rad", data["kd_nm_s_per_rad"], "K_d, N m s/rad"),
        _real("torque_limit_nm", data["torque_limit_nm"], "F, sliding-mode torque limit, N m (eq. 11)"),
        _real("velocity_limit_rad_s", data["velocity_limit_rad_s"],
              "V, proxy velocity bound, rad/s (eq. 10)"),
        _real("time_constant_s", data["time_constant_s"], "H, sliding-manifold time constant, s (eq. 17)"),
        _real("strain_gain", data.get("strain_gain_signal", data["strain_gain_rad_s_per_strain"]),
              f"K_s, (rad/s) per {_unit(data)} of the raw reading (eq. 32; "
              f"{data['strain_gain_rad_s_per_strain']!r} (rad/s) per unit strain)"),
        _array("sos_cmsis", data["filter_sos_cmsis"], "[FLTUNE_N_SOS][5]",
               "band-pass stages {b0, b1, b2, -a1, -a2} (CMSIS-DSP order, scipy a1, a2 negated); "
               f"{data['filter_low_hz']!r}-{data['filter_high_hz']!r} Hz", width=5),
        _int("deflection_mode", _DEFLECTION_CODES[data["deflection_mode"]], "FLTUNE_DEFLECTION_*"),
        _real("deflection_coefficient_rad", data["deflection_coefficient_rad"],
              "c in theta_e = c cos(theta_d), rad (eq. 15, first-order form)"),
        _int("deflection_table_len", str(n_tab), "points in the deflection table"),
        _int("deflection_table_uniform", "1" if data["deflection_table_uniform"] else "0",
             "1: equal steps (index arithmetic), 0: binary search"),
        _array("deflection_table_theta_rad", tth, "[FLTUNE_DEFLECTION_TABLE_CAPACITY]",
               f"theta_d grid, rad, increasing ({cap} points)"),
        _array("deflection_table_offset_rad", toff, "[FLTUNE_DEFLECTION_TABLE_CAPACITY]",
               "theta_e(theta_d), rad (eq. 15)"),
        _real("gravity_compensation_nm", data["gravity_compensation_nm"],
              "c_g in tau_gc = c_g cos(theta), N m"),
        _real("actuator_peak_torque_nm", data["actuator_peak_torque_nm"],
              "final output clamp, N m (joint side)"),
        _int("law", _LAW_CODES[data["control_law"]], "FLTUNE_LAW_*"),
        _int("proxy_start_reference", "1" if data["proxy_start"] == "reference" else "0",
             "1: the first step after a reset puts the proxy on the reference (pid variant)"),
    ] + extra + _signal_and_schedule_fields(data, cap)


def _signal_and_schedule_fields(data: dict[str, Any], cap: int) -> list[CField]:
    """Raw strain signal (offset, sign) and the payload schedule of the deflection map."""
    ms = list(data.get("deflection_schedule_payload_kg", []))
    flat = list(data.get("deflection_schedule_offset_rad", []))
    coef = list(data.get("deflection_schedule_coefficient_rad", []))
    pcap = max(len(ms), 2)   # >= 2 rows: fltune_set_payload indexes row i + 1
    n_tab = len(data["deflection_table_theta_rad"])
    rows = [flat[i * n_tab:(i + 1) * n_tab] + [0.0] * (cap - n_tab) for i in range(len(ms))]
    rows += [[0.0] * cap] * (pcap - len(rows))
    return [
        _real("strain_signal_offset", data.get("strain_signal_offset", 0.0),
              f"raw reading at zero strain, {_unit(data)} (subtracted)"),
        _real("strain_signal_sign", data.get("strain_signal_sign", 1.0), "+1 or -1, applied after the offset"),
        _int("deflection_schedule_len", str(len(ms)), "payload rows of the schedule (0: none)"),
        _array("deflection_schedule_payload_kg", ms + [0.0] * (pcap - len(ms)), f"[{pcap}]",
               "payload of each row, kg"),
        _array("deflection_schedule_offset_rad", [v for r in rows for v in r], f"[{pcap}][{cap}]",
               "theta_e(theta_d) per payload row, rad (fltune_set_payload)", width=cap),
        _array("deflection_schedule_coefficient_rad", coef + [0.0] * (pcap - len(coef)), f"[{pcap}]",
               "first-order c per payload row, rad"),
    ]


def _unit(data: dict[str, Any]) -> str:
    """The strain signal's unit (free text from the robot file) made safe for a C comment."""
    return c_comment_text(data.get("strain_signal_unit", "strain"))


def _c_string(v: Any) -> str:
    """A C string literal of a hash or version (:func:`c_string_literal`: every quote, backslash,
    ``?`` and non-printable byte escaped)."""
    return c_string_literal("" if v is None else str(v))


def c_verification(block: dict[str, Any] | None) -> dict[str, str]:
    """The verification block as C macro values: ``FLTUNE_VERIFIED`` 1/0, the counts (0 when no record:
    C has no null), the hashes and the version as string literals ("" when absent)."""
    if block is None:
        from fltune.stages.verify.record import verification_block
        block = verification_block(None)
    passed = block.get("passed") is True
    return {"verified": "1" if passed else "0",
            "independent_checks_passed": str(int(block.get("independent_checks_passed") or 0)),
            "independent_checks_total": str(int(block.get("independent_checks_total") or 0)),
            "params_sha256": _c_string(block.get("params_sha256")),
            "record_sha256": _c_string(block.get("record_sha256")),
            "fltune_version": _c_string(block.get("fltune_version"))}


def _env():
    import jinja2
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("fltune.stages.export", "templates"),
        undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False,
        trim_blocks=False, lstrip_blocks=False)
    env.filters["c_double"] = c_double_literal
    # the only ways free text reaches generated C (issue 14): a comment or a string literal
    env.filters["c_comment"] = c_comment_text
    env.filters["c_string"] = c_string_literal
    return env


def render_c_files(data: dict[str, Any], precision: str = "float") -> dict[str, str]:
    """All C files of the export, name -> text.

    Parameters
    ----------
    data : dict
        Flat runtime dict (:func:`fltune.stages.export.runtime_file.runtime_data`).
    precision : {"float", "double"}
        Default ``fltune_real`` of the generated header (overridable with ``-DFLTUNE_REAL_DOUBLE`` /
        ``-DFLTUNE_REAL_FLOAT``).
    """
    if precision not in ("float", "double"):
        from fltune.errors import InputError
        raise InputError(f"must be 'float' or 'double', got {precision!r}", field="--precision")
    env = _env()
    fields = c_fields(data)
    ctx = dict(data=data, precision=precision, fields=fields, n_sos=data["filter_n_sections"],
               table_capacity=max(len(data["deflection_table_theta_rad"]), 1),
               verification=c_verification(data.get("verification")),
               schedule_capacity=max(len(data.get("deflection_schedule_payload_kg", [])), 2))
    files = {
        "fltune_params.h": env.get_template("fltune_params.h.j2").render(**ctx),
        "fltune_params.c": env.get_template("fltune_params.c.j2").render(**ctx),
    }
    runtime = resources.files("fltune.stages.export") / "runtime"
    for name in RUNTIME_FILES:
        files[name] = (runtime / name).read_text(encoding="utf-8")
    return files


def runtime_source_dir() -> Path:
    """Directory of the hand-written runtime sources (inside the installed package)."""
    return Path(str(resources.files("fltune.stages.export") / "runtime"))
