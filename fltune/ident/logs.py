"""Measured log files: CSV reading and validation (the log-format contract of issue 8).

Format (a contract)
-------------------
CSV, comma separated, one header row, then one sample per row. Column names are matched after
stripping blanks and lower-casing; extra columns are ignored. Also read (issue 17): CSV with
``;`` or tab separators, decimal commas and a metadata block before the header row
(:mod:`fltune.ident.log_csv`), MATLAB ``.mat`` files (:mod:`fltune.ident.log_mat`), other column
names and units by column specs such as ``time[ms]`` (:mod:`fltune.ident.columns`), all converted
to SI and then validated by the same checks below.

- strain log: ``time`` (s), ``strain`` (m/m, or microstrain with ``microstrain=True``);
- motor log: ``time`` (s), ``angle`` (rad, joint side) and either ``torque`` (N m, joint side) or
  ``current`` (A, motor phase/q-axis current). With ``current`` the joint torque is
  ``tau = current * joint.torque_constant * joint.gear_ratio`` from the robot file (gearbox
  efficiency is not modelled). When both are present ``torque`` is used.

Every problem raises :class:`fltune.errors.InputError` with a one-line message naming the file,
the column and the line (file line numbers, the header is line 1).

Checks and their thresholds
---------------------------
- missing column, unparsable number, NaN/inf, a row with more non-empty values than the header
  has columns (a decimal comma would shift the columns);
- time strictly increasing, uniformly sampled: every step within ``TIME_TOLERANCE`` (1 %) of the
  median step (resample a jittery log onto a uniform grid first);
- at least ``MIN_STRAIN_SAMPLES`` (100) / ``MIN_MOTOR_SAMPLES`` (200) samples;
- strain clipping: a run of identical samples at the global maximum or minimum longer than
  ``max(3, CLIP_PERIOD_FRACTION * samples per period of the dominant spectral peak)``
  (a sinusoid stays within 3 % of its peak for about 8 % of a period; a flat top that long is a
  saturated amplifier or ADC). A run that starts at the first sample is the hold before a
  release, not clipping;
- motor log: the joint must move (peak speed above ``MIN_MOTOR_SPEED_RAD_S``).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fltune.errors import InputError

__all__ = [
    "StrainLog", "MotorLog", "read_strain_log", "read_motor_log", "strain_log_from_arrays",
    "motor_log_from_arrays", "read_csv_columns", "TIME_TOLERANCE", "MIN_STRAIN_SAMPLES",
    "MIN_MOTOR_SAMPLES", "CLIP_PERIOD_FRACTION", "MIN_MOTOR_SPEED_RAD_S", "read_log_columns",
    "LogColumns",
]

TIME_TOLERANCE = 0.01          # relative deviation of a time step from the median step
MIN_STRAIN_SAMPLES = 100
MIN_MOTOR_SAMPLES = 200
CLIP_PERIOD_FRACTION = 0.08    # flat run at an extreme, as a fraction of the dominant period
MIN_MOTOR_SPEED_RAD_S = 1e-3   # the joint must move for a friction/inertia fit
#: largest log file read, bytes, and most samples (1e6 rows: 1000 s at 1 kHz, ~40 MB of CSV)
MAX_LOG_BYTES = 128 * 1024 * 1024
MAX_LOG_ROWS = 1_000_000
#: longest line of a log, characters (rows are read one line at a time, never more than this)
MAX_LOG_LINE_CHARS = 65536
#: sample rate range of a log, Hz: below 10 Hz no flexible mode is resolved (a time column in ms
#: reads a 1 kHz log as 1 Hz); above 1 MHz is beyond any strain or encoder acquisition
LOG_RATE_RANGE_HZ = (10.0, 1e6)
#: largest magnitude accepted per column (SI; 1e3 rad is 160 turns). The strain bound is loose on
#: purpose: a microstrain log read as m/m (values ~1e3) is a warning of identify, not an error, as
#: frequencies and damping do not depend on the unit; 1e6 is corrupt data in either unit.
COLUMN_MAGNITUDE_MAX = {"time": 1e9, "strain": 1e6, "angle": 1e3, "torque": 1e6, "current": 1e4}
#: a sample farther than this many times the 1-99 % spread from the median is a spike
SPIKE_SPREAD_FACTOR = 100.0
_DECIMAL_RE = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_NONFINITE = {"inf", "infinity", "nan"}


@dataclass(frozen=True)
class StrainLog:
    """A validated strain log (uniform sampling).

    Attributes
    ----------
    t : ndarray
        Time, s.
    strain : ndarray
        Strain at the gauge, m/m.
    source : str
        File name (for messages).
    sample_rate_hz : float
        1 / median time step.
    units : dict or None
        Unit each column was read in (``{"time": "ms", "strain": "ue"}``; ``"SI"`` when none was
        stated), for the report; None for arrays.
    """
    t: np.ndarray
    strain: np.ndarray
    source: str
    sample_rate_hz: float
    units: dict | None = None

    @property
    def n_samples(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class MotorLog:
    """A validated motor log (uniform sampling), joint side.

    Attributes
    ----------
    t : ndarray
        Time, s.
    angle : ndarray
        Joint angle, rad.
    torque : ndarray
        Joint torque, N m (from the ``torque`` column or ``current * k_t * N``).
    torque_from : str
        ``"torque"`` or ``"current"``.
    source : str
        File name.
    sample_rate_hz : float
        1 / median time step.
    strain : ndarray or None
        Strain at the gauge, m/m, when the log has the optional ``strain`` column (used by the
        gauge sign and scale check, :mod:`fltune.ident.strain_check`).
    units : dict or None
        Unit each column was read in, for the report; None for arrays.
    """
    t: np.ndarray
    angle: np.ndarray
    torque: np.ndarray
    torque_from: str
    source: str
    sample_rate_hz: float
    strain: np.ndarray | None = None
    units: dict | None = None

    @property
    def n_samples(self) -> int:
        return int(self.t.size)


def _norm(name: str) -> str:
    return name.strip().lower()


def read_csv_columns(path, required: tuple[str, ...], optional: tuple[str, ...] = (),
                     one_of: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read the named numeric columns of a CSV log with a header row (values as written).

    The layout (separator, decimal mark, metadata block, header row) is found by the rule of
    :mod:`fltune.ident.log_csv`; units are *not* converted here (see :func:`read_log_columns`).

    Parameters
    ----------
    path : str or Path
        CSV file.
    required : tuple of str
        Columns that must be present.
    optional : tuple of str
        Columns read when present.
    one_of : tuple of str
        At least one of these must be present (all present ones are read).

    Returns
    -------
    dict of str -> ndarray
        Float arrays keyed by the column name asked for, finite values only.

    Raises
    ------
    InputError
        File missing/unreadable, no header, missing column, unparsable or non-finite value
        (the message names the file, the column and the line).
    """
    from fltune.ident.columns import resolve_columns
    from fltune.ident.log_csv import read_csv_table

    src = str(path)
    from fltune.fileio import check_input_file
    check_input_file(path, MAX_LOG_BYTES, "log")

    def select(cols):
        return {q: c for q, (c, _, _) in resolve_columns(cols, {}, required, optional, one_of,
                                                         src).items()}
    arrays, _lines, _layout = read_csv_table(path, src, select, MAX_LOG_LINE_CHARS, MAX_LOG_ROWS)
    return arrays


@dataclass(frozen=True)
class LogColumns:
    """Columns of a log file converted to SI, with where each sample came from.

    Attributes
    ----------
    arrays : dict quantity -> ndarray
        SI values (time s, strain m/m, angle rad, torque N m, current A).
    labels : dict quantity -> str
        The file's name of each column (header cell or MAT variable path).
    units : dict quantity -> str
        The unit the file's values were in (``"SI"`` when none was stated).
    where : callable
        ``where(k)`` -> ``"line N"`` (CSV file line) or ``"sample N"`` (.mat), k 0-based.
    format : str
        ``"csv"`` (with its separator) or ``"mat v5"`` / ``"mat v7.3"``.
    """
    arrays: dict
    labels: dict
    units: dict
    where: object
    format: str


def _specs(columns) -> dict:
    from fltune.ident.columns import ColumnSpec, parse_spec
    out = {}
    for q, v in (columns or {}).items():
        if v is None:
            continue
        out[q] = v if isinstance(v, ColumnSpec) else parse_spec(v, option=f"--{q}-column")
    return out


def _apply_microstrain(specs: dict, microstrain: bool) -> dict:
    """``microstrain=True`` is the unit ``ue`` on the strain column (refused if it contradicts)."""
    import dataclasses as _dc

    from fltune.ident.columns import ColumnSpec, unit_factor
    if not microstrain:
        return specs
    spec = specs.get("strain") or ColumnSpec(name="strain")
    if spec.unit is not None and unit_factor("strain", spec.unit) != 1e-6:
        raise InputError(f"contradicts the unit of --strain-column {spec.text!r}: give one unit",
                         field="--microstrain")
    return {**specs, "strain": _dc.replace(spec, unit="ue")}


def read_log_columns(path, required: tuple[str, ...], optional: tuple[str, ...] = (),
                     one_of: tuple[str, ...] = (), columns=None,
                     microstrain: bool = False) -> LogColumns:
    """Read the columns of a log in any supported format and convert them to SI.

    Parameters
    ----------
    path : str or Path
        ``.mat`` (MATLAB v4/v5/v7, v7.3 with h5py; :mod:`fltune.ident.log_mat`) or any other
        name: CSV/text with ``,``, ``;`` or tab (:mod:`fltune.ident.log_csv`).
    required, optional, one_of : tuple of str
        Quantities (``time``, ``strain``, ``angle``, ``torque``, ``current``).
    columns : dict quantity -> str, optional
        Column specs ``NAME``, ``NAME[unit]``, ``#N[unit]`` (:mod:`fltune.ident.columns`);
        quantities without one are looked up by their own name.
    microstrain : bool
        The strain column is in microstrain (as the spec ``strain[ue]``).

    Returns
    -------
    LogColumns

    Raises
    ------
    InputError
        Unreadable file, missing/ambiguous column, unknown unit, a time column without a unit
        that reads as ms or us (see :func:`fltune.ident.columns.check_unstated_time_unit`).
    """
    from fltune.fileio import check_input_file
    from fltune.ident.columns import check_unstated_time_unit, resolve_columns

    src = str(path)
    check_input_file(path, MAX_LOG_BYTES, "log")
    user_specs = _specs(columns)
    specs = _apply_microstrain(user_specs, microstrain)
    chosen: dict = {}
    if str(path).lower().endswith(".mat"):
        from fltune.ident.log_mat import mat_version, read_mat_columns
        offered = read_mat_columns(path, src)
        chosen = resolve_columns([c for c, _ in offered], specs, required, optional, one_of, src)
        raw = {q: offered[c.position][1] for q, (c, _, _) in chosen.items()}
        n = {q: a.size for q, a in raw.items()}
        if len(set(n.values())) > 1:
            raise InputError("columns differ in length: " + ", ".join(
                f"{chosen[q][0].label} {k}" for q, k in n.items()) + "; expected one sample per "
                "time step in every column", field=chosen["time"][0].label, source=src)
        fmt = f"mat v{mat_version(path, src)}"

        def where(k):
            return f"sample {k + 1}"
    else:
        from fltune.ident.log_csv import read_csv_table

        def select(cols):
            chosen.update(resolve_columns(cols, specs, required, optional, one_of, src))
            return {q: c for q, (c, _, _) in chosen.items()}
        raw, lines, layout = read_csv_table(path, src, select, MAX_LOG_LINE_CHARS, MAX_LOG_ROWS)
        fmt = "csv (" + {"\t": "tab", ";": "';'", ",": "','"}[layout.separator] + " separated)"

        def where(k, _lines=lines):
            return f"line {int(_lines[k])}" if 0 <= k < len(_lines) else f"line {k + 2}"
    if microstrain and "strain" in chosen:
        from fltune.ident.columns import unit_factor
        col = chosen["strain"][0]
        own = user_specs.get("strain")
        if (col.unit is not None and unit_factor("strain", col.unit) != 1e-6
                and (own is None or own.unit is None)):
            raise InputError(f"contradicts the unit {col.unit!r} in the header {col.label!r}: give "
                             "one unit", field="--microstrain", source=src)
    time_col = chosen["time"][0]
    spec_t = specs.get("time")
    if (spec_t is None or spec_t.unit is None) and time_col.unit is None:
        check_unstated_time_unit(raw["time"], time_col.label, src, LOG_RATE_RANGE_HZ)
    arrays = {q: raw[q] * fac if fac != 1.0 else raw[q] for q, (_, fac, _) in chosen.items()}
    return LogColumns(arrays=arrays, labels={q: c.label for q, (c, _, _) in chosen.items()},
                      units={q: u for q, (_, _, u) in chosen.items()}, where=where, format=fmt)


def _line(where, k: int) -> str:
    """Position of sample ``k`` (0-based) for messages: a file line, or a sample number."""
    return where(k) if where is not None else f"line {k + 2}"


def _check_values(name: str, arr: np.ndarray, src: str, limit_key: str | None = None,
                  where=None, label: str | None = None) -> None:
    """Magnitudes within :data:`COLUMN_MAGNITUDE_MAX`; no isolated spike (robust spread test)."""
    if arr.size == 0:
        return
    lim = COLUMN_MAGNITUDE_MAX.get(limit_key or name)
    field = label or name
    if lim is not None:
        big = np.flatnonzero(np.abs(arr) > lim)
        if big.size:
            k = int(big[0])
            raise InputError(f"|value| must be at most {lim:g} (SI), got {arr[k]:.6g} at "
                             f"{_line(where, k)}: a unit mistake or a corrupt row", field=field,
                             source=src)
    if name == "time" or arr.size < 20:
        return
    med = float(np.median(arr))
    p1, p99 = np.percentile(arr, [1.0, 99.0])
    spread = float(p99 - p1)
    if spread > 0:
        far = np.flatnonzero(np.abs(arr - med) > SPIKE_SPREAD_FACTOR * spread)
        if far.size:
            k = int(far[0])
            raise InputError(f"spike at {_line(where, k)}: {arr[k]:.6g} lies more than "
                             f"{SPIKE_SPREAD_FACTOR:g}x the 1-99 % spread ({spread:.4g}) from the "
                             "median: remove the corrupt row", field=field, source=src)


def _check_time(t: np.ndarray, src: str, minimum: int, what: str, where=None,
                label: str | None = None) -> float:
    """Validate a time column (s); return the sample rate (Hz)."""
    field = label or "time"
    if t.size < minimum:
        raise InputError(f"too short: a {what} log needs at least {minimum} samples, got {t.size}",
                         field=field, source=src)
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"must increase strictly, got {float(t[k + 1])!r} after {float(t[k])!r} "
                         f"at {_line(where, k + 1)}",
                         field=field, source=src)
    h = float(np.median(dt))
    lo, hi = LOG_RATE_RANGE_HZ
    if not lo <= 1.0 / h <= hi:
        raise InputError(f"the median time step {h:.6g} s gives a sample rate of {1.0 / h:.6g} Hz, "
                         f"outside [{lo:g}, {hi:g}] Hz: the time column must be in seconds "
                         "(is it in ms or in samples?)", field=field, source=src)
    dev = np.abs(dt - h) / h
    bad = np.flatnonzero(dev > TIME_TOLERANCE)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"irregular sampling at {_line(where, k + 1)}: step {dt[k]:.6g} s vs "
                         f"median {h:.6g} s (tolerance {TIME_TOLERANCE:.0%}); resample the log onto"
                         " a uniform time grid", field=field, source=src)
    return 1.0 / h


def _dominant_period_samples(y: np.ndarray) -> float:
    """Samples per period of the largest spectral peak of the detrended signal (inf if none)."""
    n = y.size
    x = np.arange(n)
    yd = y - np.polyval(np.polyfit(x, y, 1), x)
    spec = np.abs(np.fft.rfft(yd * np.hanning(n)))
    if spec.size < 3:
        return float("inf")
    k = int(np.argmax(spec[1:]) + 1)
    return n / k


def _check_clipping(y: np.ndarray, src: str, column: str, where=None) -> None:
    """Raise if a run of identical samples sits at the global maximum or minimum (saturation)."""
    span = float(np.max(y) - np.min(y))
    if span == 0.0:
        raise InputError("constant signal: no oscillation found", field=column, source=src)
    limit = max(3, int(math.ceil(CLIP_PERIOD_FRACTION * min(_dominant_period_samples(y), y.size))))
    for extreme, word in ((np.max(y), "maximum"), (np.min(y), "minimum")):
        at = np.concatenate([[False], y == extreme, [False]])
        edges = np.flatnonzero(np.diff(at.astype(np.int8)))
        starts, ends = edges[0::2], edges[1::2]          # runs [start, end)
        for start, end in zip(starts, ends):
            if start == 0:
                continue  # a plateau from the first sample: the hold before a release
            if end - start >= limit:
                raise InputError(f"clipped sensor: {end - start} consecutive samples stuck at the "
                                 f"{word} {extreme:.6g} from {_line(where, int(start))} (limit "
                                 f"{limit}); "
                                 "reduce the gain or the excitation so the signal stays inside "
                                 "the sensor range", field=column, source=src)


def strain_log_from_arrays(t, strain, source: str = "<arrays>", microstrain: bool = False, *,
                           where=None, labels=None) -> StrainLog:
    """Validate time/strain arrays as a strain log (same checks as :func:`read_strain_log`).

    Parameters
    ----------
    t : array_like
        Time, s.
    strain : array_like
        Strain, m/m (or microstrain with ``microstrain=True``).
    source : str
        Name used in messages.
    microstrain : bool
        ``strain`` is in microstrain (converted to m/m).
    where : callable, optional
        ``where(k)`` -> position of sample ``k`` in messages (default ``"line k+2"``: a CSV with
        its header on line 1).
    labels : dict, optional
        The file's column names per quantity (``{"strain": "Dehnung [ue]"}``) for messages.

    Returns
    -------
    StrainLog
    """
    lab = labels or {}
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(strain, dtype=float).ravel()
    if t.size != y.size:
        raise InputError(f"time and strain differ in length ({t.size} vs {y.size})", source=source)
    for name, arr in (("time", t), ("strain", y)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"must be finite, got {arr[bad[0]]} at {_line(where, int(bad[0]))}",
                             field=lab.get(name, name), source=source)
    _check_values("time", t, source, where=where, label=lab.get("time"))
    fs = _check_time(t, source, MIN_STRAIN_SAMPLES, "strain", where=where, label=lab.get("time"))
    if microstrain:
        y = y * 1e-6
    _check_values("strain", y, source, where=where, label=lab.get("strain"))
    _check_clipping(y, source, lab.get("strain", "strain"), where=where)
    return StrainLog(t=t, strain=y, source=source, sample_rate_hz=fs)


def read_strain_log(path, microstrain: bool = False, columns=None) -> StrainLog:
    """Read and validate a strain log (columns ``time``, ``strain``; CSV or .mat).

    Parameters
    ----------
    path : str or Path
        CSV/text log (``,``/``;``/tab, metadata block allowed) or MATLAB ``.mat``
        (see :func:`read_log_columns`).
    microstrain : bool
        The strain column is in microstrain (1e-6 m/m) instead of m/m (the spec ``strain[ue]``).
    columns : dict, optional
        Column specs by quantity, e.g. ``{"time": "Zeit[ms]", "strain": "#2[ue]"}``.

    Returns
    -------
    StrainLog

    Raises
    ------
    InputError
        Any of the checks in the module docstring.
    """
    cols = read_log_columns(path, required=("time", "strain"), columns=columns,
                            microstrain=microstrain)
    log = strain_log_from_arrays(cols.arrays["time"], cols.arrays["strain"], source=str(path),
                                 where=cols.where, labels=cols.labels)
    return dataclasses.replace(log, units=dict(cols.units))


def motor_log_from_arrays(t, angle, torque=None, current=None, robot=None,
                          source: str = "<arrays>", strain=None, *, where=None,
                          labels=None) -> MotorLog:
    """Validate arrays as a motor log; convert current to joint torque if needed.

    Parameters
    ----------
    t, angle : array_like
        Time (s) and joint angle (rad).
    torque : array_like, optional
        Joint torque, N m.
    current : array_like, optional
        Motor current, A; needs ``robot.joint.torque_constant_nm_a`` (N m/A, motor side) and
        ``robot.joint.gear_ratio``: ``tau = i * k_t * N`` (efficiency not modelled).
    robot : fltune.robot.Robot, optional
        Needed for current logs.
    source : str
        Name for messages.
    strain : array_like, optional
        Strain at the gauge, m/m (optional column; for the gauge sign and scale check).
    where, labels : optional
        Positions and column names for messages (see :func:`strain_log_from_arrays`).
    """
    lab = labels or {}
    t = np.asarray(t, dtype=float).ravel()
    angle = np.asarray(angle, dtype=float).ravel()
    eps = None if strain is None else np.asarray(strain, dtype=float).ravel()
    if torque is not None:
        tau = np.asarray(torque, dtype=float).ravel()
        torque_from = "torque"
    elif current is not None:
        if robot is None or not getattr(robot.joint, "torque_constant_nm_a", None):
            raise InputError("a motor log with a 'current' column needs joint.torque_constant "
                             "(N m/A, motor side) in the robot file, or log 'torque' instead",
                             field="joint.torque_constant", source=source)
        kt = float(robot.joint.torque_constant_nm_a)
        tau = np.asarray(current, dtype=float).ravel() * kt * float(robot.joint.gear_ratio)
        torque_from = "current"
    else:
        raise InputError("missing column: need torque or current", field="torque/current",
                         source=source)
    if not (t.size == angle.size == tau.size) or (eps is not None and eps.size != t.size):
        raise InputError("time, angle, torque (and strain) differ in length", source=source)
    arrays = [("time", t), ("angle", angle), (torque_from, tau)] + ([("strain", eps)] if eps is not None
                                                                     else [])
    for name, arr in arrays:
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"must be finite, got {arr[bad[0]]} at {_line(where, int(bad[0]))}",
                             field=lab.get(name, name), source=source)
    for name, arr in arrays:
        _check_values(name, arr, source, "torque" if arr is tau else None, where=where,
                      label=lab.get(name))
    fs = _check_time(t, source, MIN_MOTOR_SAMPLES, "motor", where=where, label=lab.get("time"))
    speed = np.abs(np.diff(angle)) * fs
    if float(np.max(speed)) < MIN_MOTOR_SPEED_RAD_S:
        raise InputError("the joint does not move (peak speed below "
                         f"{MIN_MOTOR_SPEED_RAD_S} rad/s): no excitation to fit inertia and "
                         "friction", field=lab.get("angle", "angle"), source=source)
    if float(np.ptp(tau)) == 0.0:
        raise InputError("constant torque: no excitation to fit inertia and friction",
                         field=lab.get(torque_from, torque_from), source=source)
    # a drive at its current limit: flat-topped torque
    _check_clipping(tau, source, lab.get(torque_from, torque_from), where=where)
    return MotorLog(t=t, angle=angle, torque=tau, torque_from=torque_from, source=source,
                    sample_rate_hz=fs, strain=eps)


def read_motor_log(path, robot=None, columns=None, require_strain: bool = False) -> MotorLog:
    """Read and validate a motor log (``time``, ``angle``, ``torque`` or ``current``; CSV or .mat).

    Parameters
    ----------
    path : str or Path
        CSV/text log or MATLAB ``.mat`` (see :func:`read_log_columns`).
    robot : fltune.robot.Robot, optional
        Required when the log has ``current`` instead of ``torque`` (torque constant, gear ratio).
    columns : dict, optional
        Column specs by quantity (``time``, ``angle``, ``torque``, ``current``, ``strain``),
        e.g. ``{"angle": "MAIN.fPos[deg]"}``. Naming ``torque`` or ``current`` selects it.
    require_strain : bool
        The (otherwise optional) strain column must be present: a ``strain`` spec given for this
        log alone must not be ignored silently.

    Returns
    -------
    MotorLog

    Raises
    ------
    InputError
        Missing columns, non-finite values, bad time base, too short, no motion.
    """
    specs = {q: v for q, v in (columns or {}).items() if v is not None}
    one_of = ("torque", "current")
    if "torque" in specs and "current" not in specs:
        one_of = ("torque",)
    elif "current" in specs and "torque" not in specs:
        one_of = ("current",)
    req = ("time", "angle") + (one_of if len(one_of) == 1 else ()) + (
        ("strain",) if require_strain else ())
    cols = read_log_columns(path, required=req, optional=() if require_strain else ("strain",), one_of=one_of if len(one_of) > 1 else (),
                            columns=specs)
    a = cols.arrays
    log = motor_log_from_arrays(a["time"], a["angle"], torque=a.get("torque"),
                                current=None if "torque" in a else a.get("current"),
                                robot=robot, source=str(path), strain=a.get("strain"),
                                where=cols.where, labels=cols.labels)
    return dataclasses.replace(log, units=dict(cols.units))
