"""File I/O shared by every command: YAML/JSON reading with clean errors, atomic writes, hashes.

No partial output file is ever left behind: everything is written to a temporary file in the target
directory and renamed into place.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from fltune.errors import InputError

__all__ = ["read_yaml", "read_yaml_with_nulls", "atomic_write_files", "check_input_file", "read_text_bounded",
           "read_bytes_bounded",
           "MAX_YAML_BYTES", "atomic_write_text", "atomic_write_bytes", "dump_yaml", "dump_json",
           "canonical_hash", "to_plain", "nonfinite_from_text", "parse_float", "format_float"]

#: Text spellings of non-finite numbers accepted in parameter/model/runtime files (case-insensitive,
#: surrounding blanks ignored): YAML's ``.inf``/``.nan``, JSON writers' ``"inf"``/``"nan"``, Python's
#: ``"infinity"``.
_POS_INF_TEXT = frozenset({"inf", "+inf", ".inf", "+.inf", "infinity", "+infinity"})
_NEG_INF_TEXT = frozenset({"-inf", "-.inf", "-infinity"})
_NAN_TEXT = frozenset({"nan", ".nan", "+nan", "-nan"})


def nonfinite_from_text(value: Any) -> float | None:
    """``inf``/``-inf``/``nan`` for a string spelling a non-finite number, else None.

    Parameters
    ----------
    value : Any
        Candidate; only strings are recognised (``"inf"``, ``".inf"``, ``"+inf"``, ``"infinity"``,
        ``"-inf"``, ``"-.inf"``, ``"nan"``, ``".nan"``, any case).

    Returns
    -------
    float or None
    """
    if not isinstance(value, str):
        return None
    t = value.strip().lower()
    if t in _POS_INF_TEXT:
        return math.inf
    if t in _NEG_INF_TEXT:
        return -math.inf
    if t in _NAN_TEXT:
        return math.nan
    return None


def parse_float(value: Any, key: str, source: str = "<dict>", *, allow_inf: bool = False,
                allow_neg_inf: bool = False) -> float:
    """Convert a file number (YAML/JSON value) to float, with the non-finite spellings of
    :func:`nonfinite_from_text`.

    Parameters
    ----------
    value : int, float or str
        The value; ``float('inf')`` (YAML ``.inf``) and the strings ``"inf"``/``".inf"`` are accepted
        when ``allow_inf`` is true.
    key : str
        Dotted key, for the error message.
    source : str
        File name, for the error message.
    allow_inf : bool
        Whether ``+inf`` is a legal value.
    allow_neg_inf : bool
        Whether ``-inf`` is a legal value too.

    Returns
    -------
    float

    Raises
    ------
    InputError
        Not a number, NaN, or infinite where infinity is not allowed.
    """
    if isinstance(value, bool) or value is None:
        raise InputError(f"must be a number, got {value!r}", field=key, source=source)
    special = nonfinite_from_text(value)
    if special is not None:
        x = special
    else:
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise InputError(f"must be a number, got {value!r}", field=key, source=source) from None
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and (x > 0 or allow_neg_inf))):
        what = "a finite number or inf" if allow_inf else "a finite number"
        raise InputError(f"must be {what}, got {value!r}", field=key, source=source)
    return x


def format_float(x: float) -> str:
    """Round-trip text of a float: ``repr`` for finite values, ``"inf"``/``"-inf"``/``"nan"`` else."""
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


#: largest YAML/JSON input file read, bytes (a parameter set is ~50 kB, a model ~25 kB)
MAX_YAML_BYTES = 8 * 1024 * 1024


def check_input_file(path, max_bytes: int, what: str = "file") -> int:
    """Refuse, before opening it, an input that is not a regular file or is too large.

    A FIFO or a character device (``/dev/zero``) would block or never end; a directory cannot be
    read. Returns the size in bytes.

    Parameters
    ----------
    path : str or os.PathLike
    max_bytes : int
        Size limit, bytes.
    what : str
        Noun for the message ("robot file", "log", ...).

    Raises
    ------
    InputError
        Missing, not a regular file, or larger than ``max_bytes``.
    """
    import stat
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError("file not found", source=str(path)) from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read the {what} ({exc.__class__.__name__}: "
                         f"{getattr(exc, 'strerror', None) or exc})", source=str(path)) from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO (named pipe)"
                if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
                else "not a regular file")
        raise InputError(f"must be a regular file, got {kind}", source=str(path))
    if st.st_size > max_bytes:
        raise InputError(f"is {st.st_size} bytes, larger than the limit for a {what} "
                         f"({max_bytes} bytes)", source=str(path))
    return int(st.st_size)


def read_bytes_bounded(path, max_bytes: int = MAX_YAML_BYTES, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (see :func:`check_input_file`): what a hash
    of an input (the verification record's ``params_sha256``) is computed from, never a FIFO's stream."""
    check_input_file(path, max_bytes, what)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"cannot read the {what} ({exc.__class__.__name__}: {exc.strerror or exc})",
                         source=str(path)) from None
    if len(raw) > max_bytes:
        raise InputError(f"is larger than the limit for a {what} ({max_bytes} bytes)",
                         source=str(path))
    return raw


def read_text_bounded(path, max_bytes: int, what: str = "file") -> str:
    """UTF-8 text of a regular file of at most ``max_bytes`` (see :func:`read_bytes_bounded`)."""
    raw = read_bytes_bounded(path, max_bytes, what)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"is not UTF-8 text (byte {exc.start}: {exc.reason})",
                         source=str(path)) from None


def read_yaml_with_nulls(path) -> tuple[dict[str, Any], list[str]]:
    """:func:`read_yaml` plus the dotted paths written as an explicit null (see
    :func:`fltune.yamlsafe.load_yaml_text`)."""
    from fltune.yamlsafe import load_yaml_text

    text = read_text_bounded(path, MAX_YAML_BYTES, "YAML file")
    data, nulls = load_yaml_text(text, str(path))
    if not isinstance(data, dict):
        raise InputError(f"must be a YAML mapping at the top level, got {type(data).__name__}",
                         source=str(path))
    return data, nulls


def read_yaml(path) -> dict[str, Any]:
    """Parse a YAML mapping with the strict engineering-data rules of :mod:`fltune.yamlsafe`.

    Only a regular file of at most :data:`MAX_YAML_BYTES` is read; duplicate keys, YAML 1.1 number
    forms, deep nesting and alias bombs are refused. Raises :class:`InputError` naming the file (and
    the field) on any problem.
    """
    return read_yaml_with_nulls(path)[0]


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file + rename (never a half-written file).

    An existing file keeps its permission bits (mode); a new file gets ``0666 & ~umask``. An
    ``OSError`` (unwritable directory, disk full, ...) names ``path``, not the temporary file.
    """
    p = Path(path)
    tmp = None
    try:
        tmp = _stage(p, data)
        os.replace(tmp, p)
        tmp = None
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(p)) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def _stage(p: Path, data: bytes) -> str:
    """Write ``data`` to a temporary sibling of ``p`` (flushed to disk) and return its name."""
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mode = os.stat(p).st_mode & 0o7777     # an overwritten file keeps its mode
        except FileNotFoundError:
            mode = 0o666 & ~_umask()               # mkstemp creates 0600; give the usual permissions
        os.chmod(tmp, mode)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return tmp


def atomic_write_files(files: dict) -> None:
    """Write several files as a set: every file is staged (written and flushed) first, and only
    when all are staged are they renamed into place, so a full disk or an interrupt while writing
    leaves the previous set untouched (nothing is renamed).

    Parameters
    ----------
    files : dict of path -> str or bytes
        Text is written as UTF-8.

    Raises
    ------
    OSError
        Naming the file that could not be staged; no target is changed then.
    """
    staged: list[tuple[str, Path]] = []
    try:
        for path, data in files.items():
            p = Path(path)
            raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
            try:
                staged.append((_stage(p, raw), p))
            except OSError as exc:
                raise OSError(exc.errno, exc.strerror, str(p)) from None
        for tmp, p in staged:
            os.replace(tmp, p)
        staged = []
    finally:
        for tmp, _ in staged:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str) -> None:
    """Text variant of :func:`atomic_write_bytes` (UTF-8, no newline translation)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def to_plain(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and dataclass-ish values to plain YAML/JSON types."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if isinstance(obj, dict):
        return {str(k): to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if np is not None:
        if isinstance(obj, np.ndarray):
            return to_plain(obj.tolist())
        if isinstance(obj, np.bool_):
            return bool(obj)
        if isinstance(obj, np.integer):
            return int(obj)
        if isinstance(obj, np.floating):
            return float(obj)
    return obj


def dump_yaml(data: dict[str, Any]) -> str:
    """Deterministic YAML (insertion order kept, no aliases, floats round-trip)."""
    import yaml

    base = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml emitter: ~10x faster, same text

    class _Dumper(base):
        def ignore_aliases(self, data):  # noqa: D401 - yaml API
            return True

    return yaml.dump(to_plain(data), Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=100)


def dump_json(data: dict[str, Any]) -> str:
    """JSON with non-finite floats written as strings ("inf", "-inf", "nan") so that it stays valid."""
    def fix(o):
        if isinstance(o, float) and not math.isfinite(o):
            return "nan" if math.isnan(o) else ("inf" if o > 0 else "-inf")
        if isinstance(o, dict):
            return {k: fix(v) for k, v in o.items()}
        if isinstance(o, list):
            return [fix(v) for v in o]
        return o
    return json.dumps(fix(to_plain(data)), indent=2) + "\n"


def canonical_hash(data: Any) -> str:
    """SHA-256 (hex, first 16 chars) of the canonical JSON of ``data`` (sorted keys)."""
    plain = to_plain(data)
    text = json.dumps(plain, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
