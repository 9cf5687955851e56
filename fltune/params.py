"""The runtime parameter set of the FL-VB-PSMC family: what design produces, what controllers,
verify and export consume.

:class:`ControllerParams` holds every constant one discrete-time controller step needs (the algorithm
is written out in ``docs/theory-controllers.md``). It is built either

- from the design parameter set (``PARAMS.yaml`` / ``fltune design --json``, schema
  ``fltune-params/1``) with :meth:`ControllerParams.from_design_dict`, or
- directly from a robot file's ``controller`` section with :meth:`ControllerParams.from_robot`, so a
  controller can be simulated before a design exists.

Every instance is validated on construction (``__post_init__``): a bad value raises
:class:`fltune.errors.InputError` naming the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from fltune.errors import InputError
from fltune.fileio import _POS_INF_TEXT, nonfinite_from_text, parse_float

__all__ = ["ControllerParams", "PARAMS_SCHEMA", "DEFLECTION_MODES", "DEFAULT_BAND_FACTOR",
           "DEFAULT_HUMAN_BAND_HZ", "default_bandpass_edges", "parse_float", "load_params",
           "validate_params", "FLOAT32_TINY", "SOS_EDGE_TOLERANCE", "sos_band_edges"]

PARAMS_SCHEMA = "fltune-params/1"
DEFLECTION_MODES = ("table", "first-order", "off")

#: Default geometric half-width of the band-pass built by :meth:`ControllerParams.from_robot`:
#: ``f_lo = f0 / 1.5``, ``f_hi = f0 * 1.5`` (``fltune design`` sizes the band properly).
DEFAULT_BAND_FACTOR = 1.5
#: Human-interaction band upper frequency (paper, sec. III-B, ref. [17]): the band-pass lower edge
#: stays at or above it so that hand pushes are not fed back as vibration.
DEFAULT_HUMAN_BAND_HZ = 2.3

# One non-finite-number parser for every file reader (see :mod:`fltune.fileio`); kept importable
# here, where it first lived.
_INF_STRINGS = _POS_INF_TEXT


#: top-level keys every design parameter set carries (checked by :func:`load_params`)
_REQUIRED_PARAMS_KEYS = ("sample_rate_hz", "filter", "strain_feedback", "vbpsmc",
                         "gravity_compensation_nm", "actuator", "model")


def load_params(path) -> dict:
    """Read a PARAMS.yaml (or .json) written by ``fltune design``; validate the schema key.

    Parameters
    ----------
    path : str or Path
        ``.json`` is read as JSON (non-finite values as the strings ``"inf"``/``"nan"``, see
        :func:`fltune.fileio.nonfinite_from_text`); anything else with :func:`fltune.fileio.read_yaml`.

    Returns
    -------
    dict
        The parameter set (schema ``fltune-params/1``).

    Raises
    ------
    InputError
        File named: unreadable, not a mapping, schema missing or different, required keys lacking.
    """
    from pathlib import Path
    from fltune.fileio import read_yaml

    p = Path(path)
    data = _read_json_mapping(p, str(path)) if p.suffix.lower() == ".json" else read_yaml(p)
    if data.get("schema") != PARAMS_SCHEMA:
        raise InputError(f"must be {PARAMS_SCHEMA!r} (a file written by fltune design), got "
                         f"{data.get('schema')!r}", field="schema", source=str(path))
    for key in _REQUIRED_PARAMS_KEYS:
        if key not in data:
            raise InputError("missing (required in a parameter set)", field=key, source=str(path))
    validate_params(data, str(path))
    return data


#: smallest normal binary32 magnitude: a non-zero value below it is 0.0f or a denormal in a float build
FLOAT32_TINY = float(np.finfo(np.float32).tiny)
FLOAT32_MAX = float(np.finfo(np.float32).max)
#: relative tolerance between the SOS's own -3 dB edges / centre gain and the labels of the set
SOS_EDGE_TOLERANCE = 0.03


def validate_params(d: dict, source: str = "<params>") -> "ControllerParams":
    """The one validation of a parameter set, shared by verify, export and design's output.

    Everything :meth:`ControllerParams.from_design_dict` checks (types, signs, stable SOS, ...), and:

    - every runtime number inside its physical range (:data:`fltune.limits.PARAMS_RANGES`: sample
      rate 10 Hz - 100 kHz, gains, limits, gravity compensation, offsets, band edges), and
      representable in binary32 (no overflow, no non-zero value that underflows to 0.0f or a
      denormal): the C header carries both precisions;
    - not all of kp, ki, kd zero (the joint would not be controlled);
    - ``vbpsmc.time_constant`` at least one sample period;
    - the redundant filter fields agree with the SOS that the runtime runs: ``filter.order`` an
      integer equal to twice the number of sections; ``filter.low_hz``/``high_hz`` the SOS's own
      -3 dB edges and ``center_hz`` their geometric mean, within :data:`SOS_EDGE_TOLERANCE`
      (a set whose labels and SOS disagree is refused rather than judged on either);
    - text that reaches generated files (``name``, ``model.name``, ``model.robot.name``,
      ``filter.discretisation``, ``filter.method``) safe (:mod:`fltune.safetext`).

    Parameters
    ----------
    d : dict
        The parameter set (schema ``fltune-params/1``).
    source : str
        File name for messages.

    Returns
    -------
    ControllerParams
        The runtime constants of the set.

    Raises
    ------
    InputError
        The first problem, naming the file and the dotted key.
    """
    from fltune.limits import PARAMS_RANGES, range_problem

    cp = ControllerParams.from_design_dict(d, source)
    runtime = {
        "sample_rate_hz": [cp.sample_rate_hz], "vbpsmc.kp": [cp.kp], "vbpsmc.ki": [cp.ki],
        "vbpsmc.kd": [cp.kd], "vbpsmc.torque_limit": [cp.torque_limit_nm],
        "vbpsmc.velocity_limit": [cp.velocity_limit_rad_s],
        "vbpsmc.time_constant": [cp.time_constant_s], "strain_feedback.gain": [cp.strain_gain],
        "gravity_compensation_nm": [cp.gravity_compensation_nm],
        "actuator.peak_torque_nm": [cp.actuator_peak_torque_nm],
        "deflection.coefficient_rad": [cp.deflection_coefficient_rad],
        "deflection.table.theta_rad": list(cp.deflection_table_theta_rad),
        "deflection.table.offset_rad": list(cp.deflection_table_offset_rad),
        "filter.sos": [float(v) for v in cp.filter_sos.ravel()],
    }
    for key, values in runtime.items():
        for x in values:
            problem = range_problem(PARAMS_RANGES, key, x)
            if problem is not None:
                raise InputError(problem, field=key, source=source)
            if math.isfinite(x) and x != 0.0 and not FLOAT32_TINY <= abs(x) <= FLOAT32_MAX:
                raise InputError(f"{x!r} does not survive binary32 (float) precision (|x| must be "
                                 f"0 or between {FLOAT32_TINY:.6g} and {FLOAT32_MAX:.6g}); the "
                                 "firmware would run with 0.0f or a denormal", field=key,
                                 source=source)
    if cp.kp == 0.0 and cp.ki == 0.0 and cp.kd == 0.0:
        raise InputError("kp, ki and kd are all zero: the joint would not be controlled",
                         field="vbpsmc.kp", source=source)
    if cp.time_constant_s * cp.sample_rate_hz < 1.0 - 1e-12:
        raise InputError(f"must be at least one sample period ({1.0 / cp.sample_rate_hz:.6g} s), "
                         f"got {cp.time_constant_s!r}", field="vbpsmc.time_constant", source=source)
    _check_filter_labels(d, cp, source)
    _check_texts(d, source)
    return cp


def _check_filter_labels(d: dict, cp: "ControllerParams", source: str) -> None:
    """The redundant filter fields (order, edges, centre) must describe the SOS itself."""
    filt = d.get("filter")
    if filt is None:
        return
    if not isinstance(filt, dict):
        raise InputError(f"must be a mapping, got {type(filt).__name__}", field="filter",
                         source=source)
    n_sec = int(cp.filter_sos.shape[0])
    if "order" in filt and filt["order"] is not None:
        order = filt["order"]
        if isinstance(order, bool) or not isinstance(order, (int, float)) or \
                (isinstance(order, float) and not order.is_integer()):
            raise InputError(f"must be an integer (the band-pass order), got {order!r}",
                             field="filter.order", source=source)
        if n_sec and int(order) != 2 * n_sec:
            raise InputError(f"must be twice the number of SOS sections ({2 * n_sec}), got "
                             f"{int(order)}: the labels and filter.sos disagree", field="filter.order",
                             source=source)
    from fltune.limits import PARAMS_RANGES, range_problem
    edges = {}
    for key in ("low_hz", "high_hz", "center_hz"):
        if filt.get(key) is None:
            continue
        x = parse_float(filt[key], f"filter.{key}", source)
        problem = range_problem(PARAMS_RANGES, f"filter.{key}", x)
        if problem is not None:
            raise InputError(problem, field=f"filter.{key}", source=source)
        edges[key] = x
    if not n_sec or not edges:
        return
    fs = cp.sample_rate_hz
    lo, hi = edges.get("low_hz"), edges.get("high_hz")
    if lo is not None and hi is not None and not 0.0 < lo < hi < 0.5 * fs:
        raise InputError(f"must satisfy 0 < low_hz < high_hz < Nyquist ({0.5 * fs:g} Hz), got "
                         f"{lo!r} and {hi!r}", field="filter.low_hz", source=source)
    if lo is not None and hi is not None and "center_hz" in edges:
        c = edges["center_hz"]
        if abs(c - math.sqrt(lo * hi)) > SOS_EDGE_TOLERANCE * math.sqrt(lo * hi):
            raise InputError(f"must be the geometric mean of low_hz and high_hz "
                             f"({math.sqrt(lo * hi):.6g} Hz), got {c!r}", field="filter.center_hz",
                             source=source)
    from scipy.signal import sosfreqz
    peak_f = math.sqrt(lo * hi) if lo is not None and hi is not None else edges.get("center_hz")
    for key, f, target in (("low_hz", lo, 2 ** -0.5), ("high_hz", hi, 2 ** -0.5),
                           ("center_hz", peak_f, 1.0)):
        if f is None or not 0.0 < f < 0.5 * fs:
            continue
        _, h = sosfreqz(cp.filter_sos, worN=[f], fs=fs)
        g = float(abs(h[0]))
        if not abs(g - target) <= SOS_EDGE_TOLERANCE * target:
            what = "a -3 dB edge" if target < 1 else "the pass-band centre"
            raise InputError(f"disagrees with filter.sos: the SOS's gain at {f:.6g} Hz is {g:.4g}, "
                             f"not {target:.4g} ({what}); the runtime runs the SOS, so a set whose "
                             "labels and SOS disagree is refused (regenerate it with fltune design)",
                             field=f"filter.{key}", source=source)


def sos_band_edges(sos, sample_rate_hz: float) -> tuple[float, float, float]:
    """The -3 dB edges and the peak frequency of a band-pass SOS, Hz: what the runtime runs.

    The magnitude of the digital response is scanned on a log grid up to Nyquist, the peak found,
    and each crossing of ``peak / sqrt(2)`` refined by bisection (``scipy.optimize.brentq``).

    Parameters
    ----------
    sos : array_like, shape (n, 6)
        Sections, scipy order.
    sample_rate_hz : float
        Sample rate, Hz.

    Returns
    -------
    (low_hz, high_hz, peak_hz) : tuple of float
        ``low_hz`` is 0 for a response without a lower edge (low-pass), ``high_hz`` Nyquist for
        one without an upper edge.
    """
    from scipy.optimize import brentq
    from scipy.signal import sosfreqz

    sos = np.asarray(sos, dtype=float)
    nyq = 0.5 * float(sample_rate_hz)
    f = np.logspace(math.log10(nyq * 1e-5), math.log10(nyq * 0.9999), 4000)

    def mag(x):
        return np.abs(sosfreqz(sos, worN=np.atleast_1d(x), fs=sample_rate_hz)[1])
    g = mag(f)
    k = int(np.argmax(g))
    level = g[k] / math.sqrt(2.0)

    def cross(i, j):
        return float(brentq(lambda x: float(mag(x)[0]) - level, f[i], f[j], xtol=1e-12 * nyq))
    below = np.flatnonzero(g[:k] < level)
    lo = cross(below[-1], below[-1] + 1) if below.size else 0.0
    above = np.flatnonzero(g[k:] < level)
    hi = cross(k + above[0] - 1, k + above[0]) if above.size else nyq
    return lo, hi, float(f[k])


def _check_texts(d: dict, source: str) -> None:
    from fltune.safetext import label_problem, name_problem

    def get(path):
        cur = d
        for part in path.split("."):
            if not isinstance(cur, dict) or part not in cur:
                return None
            cur = cur[part]
        return cur
    for path, rule in (("name", name_problem), ("model.name", name_problem),
                       ("model.robot.name", name_problem),
                       ("filter.discretisation", label_problem), ("filter.method", label_problem)):
        v = get(path)
        if v is None:
            continue
        if not isinstance(v, str):
            raise InputError(f"must be a string, got {type(v).__name__}", field=path, source=source)
        problem = rule(v)
        if problem is not None:
            raise InputError(problem, field=path, source=source)


def _read_json_mapping(p, source: str) -> dict:
    """A JSON object from file ``p``, non-finite strings decoded; InputError naming the file."""
    import json
    from fltune.fileio import MAX_YAML_BYTES, read_text_bounded

    def pairs(items):
        out = {}
        for k, v in items:
            if k in out:
                raise InputError(f"duplicate key {k[:40]!r} in a JSON object: a key may appear once",
                                 field=k[:40], source=source)
            out[k] = v
        return out
    text = read_text_bounded(p, MAX_YAML_BYTES, "JSON file")
    try:
        data = json.loads(text, object_pairs_hook=pairs)
    except RecursionError:
        raise InputError("not readable JSON: nests too deeply", source=source) from None
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"not valid JSON ({str(exc)[:200]})", source=source) from None
    try:
        decoded = _decode_nonfinite(data) if isinstance(data, dict) else data
    except InputError as exc:
        raise InputError(exc.detail, source=source) from None
    if not isinstance(data, dict):
        raise InputError("must be a JSON object at the top level", source=source)
    return decoded


def _decode_nonfinite(o, _depth: int = 0):
    """Copy of a JSON tree with the non-finite strings (``"inf"``, ``"-inf"``, ``"nan"``, ...) as floats.

    Raises InputError for nesting deeper than the YAML reader allows or a lone surrogate in a
    string (JSON's ``"\\ud800"``), as :mod:`fltune.yamlsafe` does for YAML.
    """
    from fltune.yamlsafe import MAX_DEPTH
    if _depth > MAX_DEPTH:
        raise InputError(f"nests deeper than {MAX_DEPTH} levels")
    if isinstance(o, dict):
        return {k: _decode_nonfinite(v, _depth + 1) for k, v in o.items()}
    if isinstance(o, list):
        return [_decode_nonfinite(v, _depth + 1) for v in o]
    if isinstance(o, str) and any("\ud800" <= ch <= "\udfff" for ch in o):
        raise InputError(f"contains a lone UTF-16 surrogate: {o[:40].encode('utf-8', 'backslashreplace').decode()!r}")
    x = nonfinite_from_text(o)
    return o if x is None else x


def _get(d: dict, dotted: str, source: str, default: Any = ...) -> Any:
    cur: Any = d
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            if default is not ...:
                return default
            raise InputError("missing required key", field=dotted, source=source)
        cur = cur[part]
    return cur


def default_bandpass_edges(f0_hz: float, sample_rate_hz: float,
                           factor: float = DEFAULT_BAND_FACTOR,
                           human_band_hz: float = DEFAULT_HUMAN_BAND_HZ) -> tuple[float, float]:
    """Band-pass edges used before a design exists.

    ``f_lo = max(f0 / factor, human_band_hz)``, ``f_hi = min(f0 * factor, 0.45 fs)``. This is a
    placeholder band around the first clamped mode ``f0``; ``fltune design`` sizes and centres the
    band properly (geometric centre on the mode, zero phase there).

    Parameters
    ----------
    f0_hz : float
        First clamped-payload mode frequency, Hz.
    sample_rate_hz : float
        Control rate, Hz.
    factor : float
        Geometric half-width (> 1).
    human_band_hz : float
        Lower bound on the lower edge, Hz.

    Returns
    -------
    (f_lo, f_hi) : tuple of float, Hz

    Raises
    ------
    InputError
        When no band fits (mode below the human band or too close to Nyquist).
    """
    f_lo = max(f0_hz / factor, human_band_hz)
    f_hi = min(f0_hz * factor, 0.45 * sample_rate_hz)
    if not (f_lo < f_hi):
        raise InputError(
            f"no default strain band-pass fits: first mode {f0_hz:.4g} Hz gives band "
            f"[{f_lo:.4g}, {f_hi:.4g}] Hz (lower edge >= {human_band_hz} Hz, upper < 0.45 fs); "
            "set strain_gain to 0 or run fltune design", field="controller.strain_gain")
    return f_lo, f_hi


def _sos_array(sos: Any, key: str, source: str) -> np.ndarray:
    try:
        arr = np.array(sos, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"must be a list of [b0, b1, b2, 1, a1, a2] rows, got {sos!r}",
                         field=key, source=source) from None
    if arr.size == 0:
        return np.zeros((0, 6))
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise InputError(f"must have shape (n, 6) (rows [b0, b1, b2, 1, a1, a2]), got shape {arr.shape}",
                         field=key, source=source)
    if not np.all(np.isfinite(arr)):
        raise InputError("must contain finite numbers only", field=key, source=source)
    if np.any(np.abs(arr[:, 3] - 1.0) > 1e-12):
        raise InputError(f"a0 (column 4) must be 1 in every section, got {arr[:, 3].tolist()}",
                         field=key, source=source)
    arr = arr.copy()
    arr[:, 3] = 1.0
    # Stability: every section's poles inside the unit circle.
    for i, (a1, a2) in enumerate(arr[:, 4:6]):
        if np.any(np.abs(np.roots([1.0, a1, a2])) >= 1.0):
            raise InputError(f"section {i} is unstable (poles on or outside the unit circle)",
                             field=key, source=source)
    return arr


@dataclass(frozen=True)
class ControllerParams:
    """Every constant one discrete-time controller step needs (see docs/theory-controllers.md).

    Attributes
    ----------
    sample_rate_hz : control rate, Hz (sample period T = 1/sample_rate_hz).
    kp, ki, kd : PID virtual-coupling gains, N m/rad, N m/(rad s), N m s/rad (eq. 8).
    torque_limit_nm : F, the sliding-mode torque limit (the paper's T, eq. 5), N m. ``inf`` allowed.
    velocity_limit_rad_s : V, proxy velocity bound (eq. 6), rad/s. ``inf`` gives PSMC.
    time_constant_s : H, sliding-manifold time constant (eq. 7), s.
    strain_gain : K_s, (rad/s) per unit strain (eq. 32). 0 switches strain feedback off.
    filter_sos : band-pass second-order sections, scipy order, shape (n, 6) rows [b0 b1 b2 1 a1 a2].
    deflection_mode : "table" (linear interpolation of the table), "first-order" (c cos theta_d), "off".
    deflection_coefficient_rad : c in theta_e ~ c cos(theta_d) (eq. 15 first-order form), rad.
    deflection_table_theta_rad, deflection_table_offset_rad : sampled exact offset map theta_e(theta_d).
    gravity_compensation_nm : coefficient c of tau_gc = c cos(theta), N m (0 switches it off).
    actuator_peak_torque_nm : final clamp on the output torque, N m.

    Notes
    -----
    Validation (``InputError`` naming the field): finite positive sample rate; finite non-negative
    gains; ``F > 0``, ``V > 0`` (``inf`` allowed), finite ``H > 0``; finite ``K_s``; ``filter_sos``
    of shape (n, 6), finite, ``a0 = 1``, stable sections, at least one section when ``K_s != 0``;
    deflection mode one of :data:`DEFLECTION_MODES`, table strictly increasing with at least two
    points when the mode is "table"; actuator peak torque > 0 (``inf`` allowed).
    """
    sample_rate_hz: float
    kp: float
    ki: float
    kd: float
    torque_limit_nm: float
    velocity_limit_rad_s: float
    time_constant_s: float
    strain_gain: float = 0.0
    filter_sos: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    deflection_mode: str = "off"
    deflection_coefficient_rad: float = 0.0
    deflection_table_theta_rad: tuple[float, ...] = ()
    deflection_table_offset_rad: tuple[float, ...] = ()
    gravity_compensation_nm: float = 0.0
    actuator_peak_torque_nm: float = math.inf
    #: first-order low-pass on the PID derivative, Hz (None: unfiltered, today's law); see
    #: docs/theory-controllers.md, "Derivative filter"
    derivative_filter_hz: float | None = None

    @property
    def derivative_time_constant_s(self) -> float | None:
        """T_f = 1/(2 pi f) of the derivative filter, s (None: no filter)."""
        f = self.derivative_filter_hz
        return None if f is None else 1.0 / (2.0 * math.pi * f)
    # strain signal chain (fltune.strain_signal): raw = sign * signal_per_strain * eps + offset
    strain_signal_per_strain: float = 1.0
    strain_signal_offset: float = 0.0
    strain_signal_sign: float = 1.0
    # payload schedule of the deflection map (fltune.deflection_schedule); empty: none
    deflection_schedule_payload_kg: tuple[float, ...] = ()
    deflection_schedule_offset_rad: tuple[tuple[float, ...], ...] = ()
    deflection_schedule_coefficient_rad: tuple[float, ...] = ()

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        src = "<params>"
        set_ = object.__setattr__
        set_(self, "sample_rate_hz", parse_float(self.sample_rate_hz, "sample_rate_hz", src))
        if self.sample_rate_hz <= 0:
            raise InputError(f"must be a positive rate in Hz, got {self.sample_rate_hz!r}",
                             field="sample_rate_hz", source=src)
        for name in ("kp", "ki", "kd"):
            v = parse_float(getattr(self, name), f"vbpsmc.{name}", src)
            if v < 0:
                raise InputError(f"must be >= 0, got {v!r}", field=f"vbpsmc.{name}", source=src)
            set_(self, name, v)
        for name, key in (("torque_limit_nm", "vbpsmc.torque_limit"),
                          ("velocity_limit_rad_s", "vbpsmc.velocity_limit"),
                          ("actuator_peak_torque_nm", "actuator.peak_torque_nm")):
            v = parse_float(getattr(self, name), key, src, allow_inf=True)
            if v <= 0:
                raise InputError(f"must be > 0 (inf allowed), got {v!r}", field=key, source=src)
            set_(self, name, v)
        h = parse_float(self.time_constant_s, "vbpsmc.time_constant", src)
        if h <= 0:
            raise InputError(f"must be a positive time in s, got {h!r}", field="vbpsmc.time_constant",
                             source=src)
        set_(self, "time_constant_s", h)
        set_(self, "strain_gain", parse_float(self.strain_gain, "strain_feedback.gain", src))
        sos = _sos_array(self.filter_sos, "filter.sos", src)
        sos.setflags(write=False)
        set_(self, "filter_sos", sos)
        if self.strain_gain != 0.0 and sos.shape[0] == 0:
            raise InputError("strain gain is non-zero but no band-pass sections are given",
                             field="filter.sos", source=src)
        if self.deflection_mode not in DEFLECTION_MODES:
            raise InputError(f"must be one of {', '.join(DEFLECTION_MODES)}, got {self.deflection_mode!r}",
                             field="deflection.mode", source=src)
        set_(self, "deflection_coefficient_rad",
             parse_float(self.deflection_coefficient_rad, "deflection.coefficient_rad", src))
        th = tuple(parse_float(v, "deflection.table.theta_rad", src) for v in self.deflection_table_theta_rad)
        off = tuple(parse_float(v, "deflection.table.offset_rad", src) for v in self.deflection_table_offset_rad)
        if len(th) != len(off):
            raise InputError(f"must have as many entries as deflection.table.theta_rad ({len(th)}), "
                             f"got {len(off)}", field="deflection.table.offset_rad", source=src)
        if any(b <= a for a, b in zip(th, th[1:])):
            raise InputError("must be strictly increasing", field="deflection.table.theta_rad", source=src)
        if self.deflection_mode == "table" and len(th) < 2:
            raise InputError(f"mode 'table' needs at least 2 table points, got {len(th)}",
                             field="deflection.table.theta_rad", source=src)
        set_(self, "deflection_table_theta_rad", th)
        set_(self, "deflection_table_offset_rad", off)
        set_(self, "gravity_compensation_nm",
             parse_float(self.gravity_compensation_nm, "gravity_compensation_nm", src))
        if self.derivative_filter_hz is not None:
            fd = parse_float(self.derivative_filter_hz, "vbpsmc.derivative_filter_hz", src)
            if not 0 < fd < 0.5 * self.sample_rate_hz:
                raise InputError(f"must be a frequency in (0, {0.5 * self.sample_rate_hz:g}) Hz "
                                 f"(below Nyquist), got {fd!r}", field="vbpsmc.derivative_filter_hz",
                                 source=src)
            set_(self, "derivative_filter_hz", fd)
        self._validate_signal_and_schedule(src)

    def _validate_signal_and_schedule(self, src: str) -> None:
        """Signal chain (positive finite factor, finite offset, sign +-1) and the payload schedule
        (strictly increasing payloads, one row per payload as long as the table)."""
        set_ = object.__setattr__
        spc = parse_float(self.strain_signal_per_strain, "strain_feedback.signal_per_strain", src)
        if spc <= 0:
            raise InputError(f"must be > 0, got {spc!r}", field="strain_feedback.signal_per_strain",
                             source=src)
        set_(self, "strain_signal_per_strain", spc)
        set_(self, "strain_signal_offset",
             parse_float(self.strain_signal_offset, "strain_feedback.signal_offset", src))
        sg = parse_float(self.strain_signal_sign, "strain_feedback.signal_sign", src)
        if sg not in (1.0, -1.0):
            raise InputError(f"must be 1 or -1, got {sg!r}", field="strain_feedback.signal_sign",
                             source=src)
        set_(self, "strain_signal_sign", sg)
        key = "deflection.payload_schedule"
        ms = tuple(parse_float(v, f"{key}.payload_kg", src) for v in self.deflection_schedule_payload_kg)
        rows = tuple(tuple(parse_float(v, f"{key}.offset_rad", src) for v in r)
                     for r in self.deflection_schedule_offset_rad)
        cs = tuple(parse_float(v, f"{key}.coefficient_rad", src)
                   for v in self.deflection_schedule_coefficient_rad)
        if any(b <= a for a, b in zip(ms, ms[1:])):
            raise InputError("must be strictly increasing", field=f"{key}.payload_kg", source=src)
        if ms and (len(rows) != len(ms) or any(len(r) != len(self.deflection_table_theta_rad)
                                               for r in rows)):
            raise InputError(f"must hold one row per payload ({len(ms)}), each as long as "
                             f"deflection.table.theta_rad ({len(self.deflection_table_theta_rad)})",
                             field=f"{key}.offset_rad", source=src)
        if cs and len(cs) != len(ms):
            raise InputError(f"must have one entry per payload ({len(ms)})",
                             field=f"{key}.coefficient_rad", source=src)
        set_(self, "deflection_schedule_payload_kg", ms)
        set_(self, "deflection_schedule_offset_rad", rows)
        set_(self, "deflection_schedule_coefficient_rad", cs)

    # ------------------------------------------------------------------ value semantics
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ControllerParams):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if a.shape != b.shape or not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    def __hash__(self) -> int:
        return hash(tuple(tuple(map(tuple, v.tolist())) if isinstance(v, np.ndarray) else v
                          for v in (getattr(self, f.name) for f in fields(self))))

    def __repr__(self) -> str:
        inf = lambda x: "inf" if x == math.inf else f"{x:.6g}"
        return (f"ControllerParams(fs={self.sample_rate_hz:g} Hz, kp={self.kp:g}, ki={self.ki:g}, "
                f"kd={self.kd:g}, F={inf(self.torque_limit_nm)} N m, V={inf(self.velocity_limit_rad_s)} rad/s, "
                f"H={self.time_constant_s:g} s, K_s={self.strain_gain:g}, "
                f"sos={self.filter_sos.shape[0]} section(s), deflection={self.deflection_mode!r} "
                f"({len(self.deflection_table_theta_rad)} table points, c={self.deflection_coefficient_rad:.4g} rad), "
                f"gc={self.gravity_compensation_nm:.6g} N m, peak={inf(self.actuator_peak_torque_nm)} N m)")

    @property
    def sample_period_s(self) -> float:
        """T = 1 / sample_rate_hz, s."""
        return 1.0 / self.sample_rate_hz

    def replace(self, **changes) -> "ControllerParams":
        """Copy with some fields changed (re-validated)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ conversion
    def to_dict(self) -> dict[str, Any]:
        """The runtime subset of the PARAMS layout (docs/contracts.md), plain Python types.

        ``from_design_dict(p.to_dict()) == p``. Infinite values stay ``float('inf')``; JSON writers
        turn them into the string ``"inf"``.
        """
        d = {
            "schema": PARAMS_SCHEMA,
            "sample_rate_hz": self.sample_rate_hz,
            "filter": {"sos": [[float(v) for v in row] for row in self.filter_sos],
                       "order": 2 * int(self.filter_sos.shape[0])},
            "strain_feedback": {"gain": self.strain_gain},
            "vbpsmc": {"kp": self.kp, "ki": self.ki, "kd": self.kd,
                       "torque_limit": self.torque_limit_nm,
                       "velocity_limit": self.velocity_limit_rad_s,
                       "time_constant": self.time_constant_s},
            "deflection": {"mode": self.deflection_mode,
                           "coefficient_rad": self.deflection_coefficient_rad,
                           "table": {"theta_rad": list(self.deflection_table_theta_rad),
                                     "offset_rad": list(self.deflection_table_offset_rad)}},
            "gravity_compensation_nm": self.gravity_compensation_nm,
            "actuator": {"peak_torque_nm": self.actuator_peak_torque_nm},
        } | self._derivative_filter_dict()
        return self._merge_signal_and_schedule(d)

    def _derivative_filter_dict(self) -> dict[str, Any]:
        # only when set, so that today's parameter sets (and their hashes) stay as they are
        return {} if self.derivative_filter_hz is None else {
            "derivative_filter": {"cutoff_hz": self.derivative_filter_hz}}

    def _merge_signal_and_schedule(self, d: dict[str, Any]) -> dict[str, Any]:
        """Signal chain and payload schedule keys, merged into :meth:`to_dict`'s layout."""
        sf = d["strain_feedback"]
        sf.update({"gain_signal": self.strain_gain / self.strain_signal_per_strain,
                   "signal_per_strain": self.strain_signal_per_strain,
                   "signal_offset": self.strain_signal_offset,
                   "signal_sign": int(self.strain_signal_sign)})
        if self.deflection_schedule_payload_kg:
            d["deflection"]["payload_schedule"] = {
                "payload_kg": list(self.deflection_schedule_payload_kg),
                "offset_rad": [list(r) for r in self.deflection_schedule_offset_rad],
                "coefficient_rad": list(self.deflection_schedule_coefficient_rad)}
        return d

    @classmethod
    def from_design_dict(cls, d: dict[str, Any], source: str = "<params>") -> "ControllerParams":
        """Build from the design parameter set (PARAMS.yaml content, schema ``fltune-params/1``).

        Parameters
        ----------
        d : dict
            The PARAMS dict of docs/contracts.md. Required: ``sample_rate_hz``,
            ``vbpsmc.{kp, ki, kd, torque_limit, velocity_limit, time_constant}``,
            ``gravity_compensation_nm``, ``actuator.peak_torque_nm``. Optional:
            ``strain_feedback.gain`` (default 0; then ``filter.sos`` is required when non-zero),
            ``deflection`` (absent: "off"; ``deflection.mode`` default "table", which needs
            ``deflection.table``; "first-order" needs ``deflection.coefficient_rad``).
            Infinite values may be ``float('inf')`` (YAML ``.inf``) or the string ``"inf"``.
        source : str
            File name for error messages.

        Returns
        -------
        ControllerParams

        Raises
        ------
        InputError
            A key is missing or has a wrong value (the message names the dotted key).
        """
        if not isinstance(d, dict):
            raise InputError(f"must be a mapping, got {type(d).__name__}", source=source)
        schema = d.get("schema", PARAMS_SCHEMA)
        if schema != PARAMS_SCHEMA:
            raise InputError(f"must be {PARAMS_SCHEMA!r}, got {schema!r}", field="schema", source=source)

        def num(key, allow_inf=False, default=...):
            return parse_float(_get(d, key, source, default), key, source, allow_inf=allow_inf)

        k_s = num("strain_feedback.gain", default=0.0)
        sos_raw = _get(d, "filter.sos", source, [] if k_s == 0.0 else ...)
        sos = _sos_array(sos_raw, "filter.sos", source)
        if k_s != 0.0 and sos.shape[0] == 0:
            raise InputError("must hold at least one section when strain_feedback.gain != 0",
                             field="filter.sos", source=source)
        defl = d.get("deflection")
        if defl is None:
            mode, coef, th, off = "off", 0.0, (), ()
        else:
            if not isinstance(defl, dict):
                raise InputError(f"must be a mapping, got {defl!r}", field="deflection", source=source)
            mode = defl.get("mode", "table")
            if mode not in DEFLECTION_MODES:
                raise InputError(f"must be one of {', '.join(DEFLECTION_MODES)}, got {mode!r}",
                                 field="deflection.mode", source=source)
            coef = num("deflection.coefficient_rad", default=... if mode == "first-order" else 0.0)
            need_table = mode == "table"
            th_raw = _get(d, "deflection.table.theta_rad", source, ... if need_table else [])
            off_raw = _get(d, "deflection.table.offset_rad", source, ... if need_table else [])
            for key, raw in (("deflection.table.theta_rad", th_raw), ("deflection.table.offset_rad", off_raw)):
                if not isinstance(raw, (list, tuple, np.ndarray)):
                    raise InputError(f"must be a list of numbers, got {raw!r}", field=key, source=source)
            th = tuple(parse_float(v, "deflection.table.theta_rad", source) for v in th_raw)
            off = tuple(parse_float(v, "deflection.table.offset_rad", source) for v in off_raw)
        sched = (defl or {}).get("payload_schedule") if isinstance(defl, dict) else None
        if sched is not None and not isinstance(sched, dict):
            raise InputError(f"must be a mapping, got {sched!r}", field="deflection.payload_schedule",
                             source=source)
        sched = sched or {}
        try:
            return cls(
                strain_signal_per_strain=num("strain_feedback.signal_per_strain", default=1.0),
                strain_signal_offset=num("strain_feedback.signal_offset", default=0.0),
                strain_signal_sign=num("strain_feedback.signal_sign", default=1.0),
                deflection_schedule_payload_kg=tuple(sched.get("payload_kg", ()) or ()),
                deflection_schedule_offset_rad=tuple(tuple(r) for r in (sched.get("offset_rad", ()) or ())),
                deflection_schedule_coefficient_rad=tuple(sched.get("coefficient_rad", ()) or ()),
                sample_rate_hz=num("sample_rate_hz"),
                kp=num("vbpsmc.kp"), ki=num("vbpsmc.ki"), kd=num("vbpsmc.kd"),
                torque_limit_nm=num("vbpsmc.torque_limit", allow_inf=True),
                velocity_limit_rad_s=num("vbpsmc.velocity_limit", allow_inf=True),
                time_constant_s=num("vbpsmc.time_constant"),
                strain_gain=k_s, filter_sos=sos,
                deflection_mode=mode, deflection_coefficient_rad=coef,
                deflection_table_theta_rad=th, deflection_table_offset_rad=off,
                gravity_compensation_nm=num("gravity_compensation_nm"),
                actuator_peak_torque_nm=num("actuator.peak_torque_nm", allow_inf=True),
                derivative_filter_hz=_get(d, "derivative_filter.cutoff_hz", source, None),
            )
        except InputError as exc:
            if exc.source == "<params>":
                raise InputError(exc.detail, field=exc.field, source=source) from None
            raise

    @classmethod
    def from_robot(cls, robot, model, *, band_factor: float = DEFAULT_BAND_FACTOR,
                   human_band_hz: float = DEFAULT_HUMAN_BAND_HZ) -> "ControllerParams":
        """Build from a robot file's ``controller`` section (before a design exists).

        - gains from ``robot.controller.pid`` (InputError if absent: design suggests gains);
        - F, V, H from ``controller.torque_limit``, ``velocity_limit``, ``time_constant``;
        - K_s from ``controller.strain_gain`` (0 if absent);
        - band-pass (only when K_s != 0): ``scipy.signal.butter(1, [f_lo, f_hi], 'bandpass',
          fs=sample_rate, output='sos')`` with the placeholder edges of
          :func:`default_bandpass_edges` around ``model.basis[0].frequency_hz``
          (``fltune design`` centres and sizes it properly);
        - deflection compensation from ``model.gravity``: "table" when the table has >= 2 points,
          else "first-order" with ``model.gravity.coefficient_rad``;
        - ``gravity_compensation_nm = model.rigid.gravity_torque_nm``;
        - actuator clamp ``robot.joint.peak_torque_nm``.

        Parameters
        ----------
        robot : fltune.robot.Robot
        model : fltune.model.Model
        band_factor : float
            Geometric half-width of the placeholder band (> 1).
        human_band_hz : float
            Lower bound of the band's lower edge, Hz.

        Returns
        -------
        ControllerParams
        """
        src = getattr(robot, "source", None) or "<robot>"
        spec = robot.controller
        if spec.pid is None:
            raise InputError("PID gains are needed to build a controller before design "
                             "(give controller.pid {kp, ki, kd} or run fltune design)",
                             field="controller.pid", source=src)
        fs = parse_float(spec.sample_rate_hz, "controller.sample_rate", src)
        from fltune.strain_signal import robot_signal, strain_gain_in_m_per_m
        k_s = 0.0 if spec.strain_gain is None else parse_float(strain_gain_in_m_per_m(robot),
                                                              "controller.strain_gain", src)
        sig = robot_signal(robot)
        sos = np.zeros((0, 6))
        if k_s != 0.0:
            from scipy import signal

            if not model.basis:
                raise InputError("strain feedback needs at least one clamped mode in the model",
                                 field="controller.strain_gain", source=src)
            try:
                f_lo, f_hi = default_bandpass_edges(model.basis[0].frequency_hz, fs, band_factor,
                                                    human_band_hz)
            except InputError as exc:
                raise InputError(exc.detail, field=exc.field, source=src) from None
            sos = signal.butter(1, [f_lo, f_hi], "bandpass", fs=fs, output="sos")
        g = model.gravity
        th = tuple(float(v) for v in (g.table_theta_rad or ()))
        off = tuple(float(v) for v in (g.table_offset_rad or ()))
        mode = "table" if len(th) >= 2 else "first-order"
        try:
            return cls(
                sample_rate_hz=fs, kp=spec.pid.kp, ki=spec.pid.ki, kd=spec.pid.kd,
                torque_limit_nm=spec.torque_limit_nm, velocity_limit_rad_s=spec.velocity_limit_rad_s,
                time_constant_s=spec.time_constant_s, strain_gain=k_s, filter_sos=sos,
                deflection_mode=mode, deflection_coefficient_rad=float(g.coefficient_rad),
                deflection_table_theta_rad=th if mode == "table" else (),
                deflection_table_offset_rad=off if mode == "table" else (),
                gravity_compensation_nm=float(model.rigid.gravity_torque_nm),
                actuator_peak_torque_nm=robot.joint.peak_torque_nm,
                derivative_filter_hz=getattr(spec, "derivative_filter_hz", None),
                strain_signal_per_strain=sig.signal_per_strain, strain_signal_offset=sig.offset,
                strain_signal_sign=float(sig.sign),
            )
        except InputError as exc:
            raise InputError(exc.detail, field=_ROBOT_KEYS.get(exc.field, exc.field), source=src) from None


# PARAMS keys -> robot-file keys, for messages from from_robot.
_ROBOT_KEYS = {
    "sample_rate_hz": "controller.sample_rate", "vbpsmc.kp": "controller.pid.kp",
    "vbpsmc.ki": "controller.pid.ki", "vbpsmc.kd": "controller.pid.kd",
    "vbpsmc.torque_limit": "controller.torque_limit", "vbpsmc.velocity_limit": "controller.velocity_limit",
    "vbpsmc.time_constant": "controller.time_constant", "strain_feedback.gain": "controller.strain_gain",
    "actuator.peak_torque_nm": "joint.peak_torque",
    "vbpsmc.derivative_filter_hz": "controller.derivative_filter_hz",
}
