"""Measured log files: CSV reading and validation (the log-format contract of issue 8).

Format (a contract)
-------------------
CSV, comma separated, one header row, then one sample per row. Column names are matched after
stripping blanks and lower-casing; extra columns are ignored.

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

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fltune.errors import InputError

__all__ = [
    "StrainLog", "MotorLog", "read_strain_log", "read_motor_log", "strain_log_from_arrays",
    "motor_log_from_arrays", "read_csv_columns", "TIME_TOLERANCE", "MIN_STRAIN_SAMPLES",
    "MIN_MOTOR_SAMPLES", "CLIP_PERIOD_FRACTION", "MIN_MOTOR_SPEED_RAD_S",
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
    """
    t: np.ndarray
    strain: np.ndarray
    source: str
    sample_rate_hz: float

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
    """
    t: np.ndarray
    angle: np.ndarray
    torque: np.ndarray
    torque_from: str
    source: str
    sample_rate_hz: float
    strain: np.ndarray | None = None

    @property
    def n_samples(self) -> int:
        return int(self.t.size)


def _norm(name: str) -> str:
    return name.strip().lower()


def read_csv_columns(path, required: tuple[str, ...], optional: tuple[str, ...] = (),
                     one_of: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read the named numeric columns of a CSV log with a header row.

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
        Float arrays keyed by the normalised column name, finite values only.

    Raises
    ------
    InputError
        File missing/unreadable, no header, missing column, unparsable or non-finite value
        (the message names the file, the column and the line).
    """
    src = str(path)
    from fltune.fileio import check_input_file
    check_input_file(path, MAX_LOG_BYTES, "log")
    try:
        fh = open(path, "r", encoding="utf-8-sig", newline="")
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})",
                         source=src) from None
    with fh:
        return _read_rows(fh, src, required, optional, one_of)


def _read_rows(fh, src, required, optional, one_of) -> dict[str, np.ndarray]:
    """Stream the CSV rows of an open file into float arrays (see :func:`read_csv_columns`)."""
    from array import array

    def lines():
        for k, line in enumerate(fh, start=1):
            if len(line) > MAX_LOG_LINE_CHARS:
                raise InputError(f"line {k} is longer than {MAX_LOG_LINE_CHARS} characters (a log row "
                                 "holds a few numbers): a corrupt or non-CSV file", field="row",
                                 source=src)
            yield line

    rows = csv.reader(lines(), strict=True)
    lineno = 1
    try:
        try:
            header = next(rows)
        except StopIteration:
            raise InputError("empty file, expected a CSV header row such as 'time,strain'",
                             source=src) from None
        names = [_norm(h) for h in header]
        index = {}
        for i, n in enumerate(names):
            index.setdefault(n, i)
        for col in required:
            if col not in index:
                raise InputError(f"missing column; the header has {', '.join(names)[:200] or 'nothing'}"
                                 f", expected {', '.join(required + one_of[:1])}", field=col,
                                 source=src)
        if one_of and not any(c in index for c in one_of):
            raise InputError(f"missing column: need one of {' or '.join(one_of)}; the header has "
                             f"{', '.join(names)[:200]}", field="/".join(one_of), source=src)
        wanted = [c for c in required + optional + one_of if c in index]
        data = {c: array("d") for c in wanted}
        n_rows = 0
        for row in rows:
            lineno = rows.line_num
            if not row or all(not cell.strip() for cell in row):
                continue  # blank line
            n_rows += 1
            if n_rows > MAX_LOG_ROWS:
                raise InputError(f"more than {MAX_LOG_ROWS} samples (the limit of a log): "
                                 "decimate or cut the log", field="row", source=src)
            if len(row) > len(header) and any(cell.strip() for cell in row[len(header):]):
                # e.g. a decimal comma ("0,001,0,0002"): the values would be read shifted
                raise InputError(f"{len(row)} values at line {lineno} but the header has "
                                 f"{len(header)} columns, got {','.join(row)[:80]!r} (decimal comma? "
                                 "use '.' for decimals and ',' between columns)", field="row",
                                 source=src)
            for c in wanted:
                j = index[c]
                cell = row[j].strip() if j < len(row) else ""
                if not _DECIMAL_RE.match(cell):
                    shown = cell if len(cell) <= 40 else cell[:37] + "..."
                    what = ("must be finite" if cell.lower().lstrip("+-") in _NONFINITE
                            else "not a decimal number")
                    raise InputError(f"{what} at line {lineno}, got {shown!r}", field=c,
                                     source=src) from None
                v = float(cell)
                if not math.isfinite(v):
                    raise InputError(f"must be finite, got {cell[:40]} at line {lineno}", field=c,
                                     source=src)
                data[c].append(v)
    except csv.Error as exc:
        raise InputError(f"malformed CSV at line {rows.line_num}: {exc} (an unterminated quote, a "
                         f"NUL byte or a cell longer than {csv.field_size_limit()} characters)",
                         field="row", source=src) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"is not UTF-8 text (byte {exc.start}: {exc.reason})",
                         source=src) from None
    return {c: np.frombuffer(v, dtype=float).copy() if len(v) else np.zeros(0)
            for c, v in data.items()}


def _check_values(name: str, arr: np.ndarray, src: str, limit_key: str | None = None) -> None:
    """Magnitudes within :data:`COLUMN_MAGNITUDE_MAX`; no isolated spike (robust spread test)."""
    if arr.size == 0:
        return
    lim = COLUMN_MAGNITUDE_MAX.get(limit_key or name)
    if lim is not None:
        big = np.flatnonzero(np.abs(arr) > lim)
        if big.size:
            k = int(big[0])
            raise InputError(f"|value| must be at most {lim:g} (SI), got {arr[k]:.6g} at line "
                             f"{k + 2}: a unit mistake or a corrupt row", field=name, source=src)
    if name == "time" or arr.size < 20:
        return
    med = float(np.median(arr))
    p1, p99 = np.percentile(arr, [1.0, 99.0])
    spread = float(p99 - p1)
    if spread > 0:
        far = np.flatnonzero(np.abs(arr - med) > SPIKE_SPREAD_FACTOR * spread)
        if far.size:
            k = int(far[0])
            raise InputError(f"spike at line {k + 2}: {arr[k]:.6g} lies more than "
                             f"{SPIKE_SPREAD_FACTOR:g}x the 1-99 % spread ({spread:.4g}) from the "
                             "median: remove the corrupt row", field=name, source=src)


def _check_time(t: np.ndarray, src: str, minimum: int, what: str) -> float:
    """Validate a time column; return the sample rate (Hz)."""
    if t.size < minimum:
        raise InputError(f"too short: a {what} log needs at least {minimum} samples, got {t.size}",
                         field="time", source=src)
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"must increase strictly, got {float(t[k + 1])!r} after {float(t[k])!r} "
                         f"at line {k + 3}",
                         field="time", source=src)
    h = float(np.median(dt))
    lo, hi = LOG_RATE_RANGE_HZ
    if not lo <= 1.0 / h <= hi:
        raise InputError(f"the median time step {h:.6g} s gives a sample rate of {1.0 / h:.6g} Hz, "
                         f"outside [{lo:g}, {hi:g}] Hz: the time column must be in seconds "
                         "(is it in ms or in samples?)", field="time", source=src)
    dev = np.abs(dt - h) / h
    bad = np.flatnonzero(dev > TIME_TOLERANCE)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"irregular sampling at line {k + 3}: step {dt[k]:.6g} s vs median "
                         f"{h:.6g} s (tolerance {TIME_TOLERANCE:.0%}); resample the log onto a "
                         "uniform time grid", field="time", source=src)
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


def _check_clipping(y: np.ndarray, src: str, column: str) -> None:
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
                                 f"{word} {extreme:.6g} from line {start + 2} (limit {limit}); "
                                 "reduce the gain or the excitation so the signal stays inside "
                                 "the sensor range", field=column, source=src)


def strain_log_from_arrays(t, strain, source: str = "<arrays>", microstrain: bool = False) -> StrainLog:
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

    Returns
    -------
    StrainLog
    """
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(strain, dtype=float).ravel()
    if t.size != y.size:
        raise InputError(f"time and strain differ in length ({t.size} vs {y.size})", source=source)
    for name, arr in (("time", t), ("strain", y)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"must be finite, got {arr[bad[0]]} at line {bad[0] + 2}", field=name,
                             source=source)
    _check_values("time", t, source)
    fs = _check_time(t, source, MIN_STRAIN_SAMPLES, "strain")
    if microstrain:
        y = y * 1e-6
    _check_values("strain", y, source)
    _check_clipping(y, source, "strain")
    return StrainLog(t=t, strain=y, source=source, sample_rate_hz=fs)


def read_strain_log(path, microstrain: bool = False) -> StrainLog:
    """Read and validate a strain log CSV (columns ``time``, ``strain``).

    Parameters
    ----------
    path : str or Path
        CSV file with a header row.
    microstrain : bool
        The ``strain`` column is in microstrain (1e-6 m/m) instead of m/m.

    Returns
    -------
    StrainLog

    Raises
    ------
    InputError
        Any of the checks in the module docstring.
    """
    cols = read_csv_columns(path, required=("time", "strain"))
    return strain_log_from_arrays(cols["time"], cols["strain"], source=str(path),
                                  microstrain=microstrain)


def motor_log_from_arrays(t, angle, torque=None, current=None, robot=None,
                          source: str = "<arrays>", strain=None) -> MotorLog:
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
    """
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
            raise InputError(f"must be finite, got {arr[bad[0]]} at line {bad[0] + 2}", field=name,
                             source=source)
    for name, arr in arrays:
        _check_values(name, arr, source, "torque" if arr is tau else None)
    fs = _check_time(t, source, MIN_MOTOR_SAMPLES, "motor")
    speed = np.abs(np.diff(angle)) * fs
    if float(np.max(speed)) < MIN_MOTOR_SPEED_RAD_S:
        raise InputError("the joint does not move (peak speed below "
                         f"{MIN_MOTOR_SPEED_RAD_S} rad/s): no excitation to fit inertia and "
                         "friction", field="angle", source=source)
    if float(np.ptp(tau)) == 0.0:
        raise InputError("constant torque: no excitation to fit inertia and friction",
                         field=torque_from, source=source)
    _check_clipping(tau, source, torque_from)   # a drive at its current limit: flat-topped torque
    return MotorLog(t=t, angle=angle, torque=tau, torque_from=torque_from, source=source,
                    sample_rate_hz=fs, strain=eps)


def read_motor_log(path, robot=None) -> MotorLog:
    """Read and validate a motor log CSV (``time``, ``angle``, ``torque`` or ``current``).

    Parameters
    ----------
    path : str or Path
        CSV file with a header row.
    robot : fltune.robot.Robot, optional
        Required when the log has ``current`` instead of ``torque`` (torque constant, gear ratio).

    Returns
    -------
    MotorLog

    Raises
    ------
    InputError
        Missing columns, non-finite values, bad time base, too short, no motion.
    """
    cols = read_csv_columns(path, required=("time", "angle"), optional=("strain",),
                            one_of=("torque", "current"))
    return motor_log_from_arrays(cols["time"], cols["angle"], torque=cols.get("torque"),
                                 current=None if "torque" in cols else cols.get("current"),
                                 robot=robot, source=str(path), strain=cols.get("strain"))
