"""The verification record (schema ``fltune-verification/1``): what ``fltune verify`` judged and how it
ended, tied to the exact bytes of the parameter file it judged.

``fltune verify PARAMS --record FILE`` writes one, ``--report DIR`` merges its keys into
``DIR/metrics.json``, ``fltune tune`` always writes ``verification.json`` into its output directory, and
``fltune export PARAMS --verified-by RECORD`` accepts a record only when its ``params_sha256`` is the
SHA-256 of the file being exported and verify passed. Every export then carries a ``verification``
block (:func:`verification_block`) naming the record by the SHA-256 of its bytes, so that the chain
params file -> record -> export can be checked by anyone with ``sha256sum`` (docs/verify.md, "The
verification record and export gating").

Pure functions: no I/O here (the CLI reads the bytes and writes the files).
"""

from __future__ import annotations

import hashlib
import re
from typing import Any

from fltune.errors import InputError

__all__ = ["RECORD_SCHEMA", "RECORD_FILE", "BLOCK_KEYS", "sha256_hex", "is_independent",
           "count_checks", "build_record", "metrics_with_record", "validate_record", "parse_record",
           "verification_block", "accept_record", "failed_check_count"]

RECORD_SCHEMA = "fltune-verification/1"
#: file name of the record ``fltune tune`` writes into its output directory
RECORD_FILE = "verification.json"
#: keys of the ``verification`` block of every export format, in this order (the contract)
BLOCK_KEYS = ("passed", "independent_checks_passed", "independent_checks_total", "params_sha256",
              "record_sha256", "fltune_version")
#: scenarios of a complete verify run (a record from a subset is valid but says ``complete: false``)
_ALL_SCENARIOS = ("free_motion", "collision", "human_push", "robustness")
_HEX64 = re.compile(r"^[0-9a-f]{64}$")


def sha256_hex(data: bytes) -> str:
    """SHA-256 of ``data`` as 64 lower-case hex digits (what ``sha256sum`` prints).

    Examples
    --------
    >>> sha256_hex(b"")[:16]
    'e3b0c44298fc1c14'
    """
    return hashlib.sha256(bytes(data)).hexdigest()


def is_independent(check: dict[str, Any]) -> bool:
    """True unless the check is a restated design constraint (``kind == "restated"``).

    A check without ``kind`` (records written before check kinds existed) counts as independent.
    """
    return check.get("kind") != "restated"


def count_checks(checks: list[dict[str, Any]]) -> dict[str, int]:
    """Passed/total counts of the independent and the restated checks.

    Returns
    -------
    dict
        ``independent_checks_passed``, ``independent_checks_total``, ``restated_checks_passed``,
        ``restated_checks_total``.
    """
    ind = [c for c in checks if is_independent(c)]
    res = [c for c in checks if not is_independent(c)]
    return {"independent_checks_passed": sum(1 for c in ind if c.get("passed") is True),
            "independent_checks_total": len(ind),
            "restated_checks_passed": sum(1 for c in res if c.get("passed") is True),
            "restated_checks_total": len(res)}


def failed_check_count(record: dict[str, Any]) -> int:
    """Number of failed checks (independent and restated) in a record."""
    return sum(1 for c in record.get("checks", []) if c.get("passed") is not True)


def build_record(verify: dict[str, Any], params_sha256: str, *, params_file: str | None = None,
                 requirement_overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The verification record of one verify run.

    Parameters
    ----------
    verify : dict
        ``VerifyResult.to_dict()`` (schema ``fltune-verify/1``) of the run.
    params_sha256 : str
        SHA-256 (64 hex digits) of the bytes of the parameter file that was judged.
    params_file : str, optional
        The file name as given on the command line (information only; the hash is the identity).
    requirement_overrides : dict, optional
        ``--require KEY=VALUE`` overrides of the run (part of the verify settings).

    Returns
    -------
    dict
        Contract keys: ``schema`` (``fltune-verification/1``), ``params_sha256``, ``passed``,
        ``independent_checks_passed``, ``independent_checks_total``, ``checks``, ``fltune_version``,
        ``verify_settings``; beside them ``record_schema`` (same value, survives the merge into
        metrics.json), ``verify_schema``, ``params_file``, ``params_name``, ``restated_checks_*`` and
        ``complete`` (every scenario at ``time_scale`` 1). No timestamp: same run, same bytes.
    """
    if not _HEX64.match(str(params_sha256)):
        raise ValueError(f"params_sha256 must be 64 hex digits, got {params_sha256!r}")
    checks = [dict(c) for c in verify.get("checks", [])]
    settings = dict(verify.get("settings", {}))
    settings["requirement_overrides"] = dict(requirement_overrides or {})
    scen = list(settings.get("scenarios", []))
    # complete: every scenario, full length, and the robot file's own requirements (an override on the
    # command line can loosen a limit, so a run with one does not verify a set for flashing)
    complete = (set(_ALL_SCENARIOS) <= set(scen) and float(settings.get("time_scale", 1.0)) == 1.0
                and not settings["requirement_overrides"])
    counts = count_checks(checks)
    passed = bool(verify.get("passed")) and bool(checks) and all(c.get("passed") is True for c in checks)
    return {
        "schema": RECORD_SCHEMA,
        "record_schema": RECORD_SCHEMA,
        "verify_schema": verify.get("schema"),
        "fltune_version": verify.get("fltune_version"),
        "params_file": params_file,
        "params_name": verify.get("name"),
        "params_sha256": str(params_sha256),
        "passed": passed,
        **counts,
        "complete": bool(complete),
        "verify_settings": settings,
        "checks": checks,
    }


def metrics_with_record(verify: dict[str, Any], record: dict[str, Any]) -> dict[str, Any]:
    """``metrics.json`` content: today's verify keys (``schema`` stays ``fltune-verify/1``) with the
    record's keys beside them (``record_schema`` marks it as a record for ``--verified-by``)."""
    out = dict(verify)
    for k, v in record.items():
        if k == "schema":
            continue
        out[k] = v
    return out


def _fail(msg: str, source: str, field: str | None = None) -> InputError:
    return InputError(f"{msg} (not a valid {RECORD_SCHEMA} record)", field=field, source=source)


#: check-name prefixes every complete verify run produces
_CHECK_PREFIXES = ("linear.", "free_motion.", "collision.", "human_push.", "robustness.")


def validate_record(data: Any, source: str = "<record>") -> dict[str, Any]:
    """Check the structure and the internal consistency of a record; return it.

    A record is malformed when a contract key is missing or of the wrong type, or when its counts or
    its ``passed`` disagree with its own checks (an edited record). A ``metrics.json`` written by
    ``fltune verify --report`` is a record too (``record_schema``).

    Raises
    ------
    InputError
        One line naming the record file and the key.
    """
    if not isinstance(data, dict):
        raise _fail(f"must be a JSON object, got {type(data).__name__}", source)
    schema = data.get("record_schema", data.get("schema"))
    if schema != RECORD_SCHEMA:
        raise _fail(f"must be {RECORD_SCHEMA!r}, got {schema!r}", source, "schema")
    sha = data.get("params_sha256")
    if not isinstance(sha, str) or not _HEX64.match(sha):
        raise _fail(f"must be 64 lower-case hex digits, got {sha!r}", source, "params_sha256")
    if not isinstance(data.get("passed"), bool):
        raise _fail(f"must be true or false, got {data.get('passed')!r}", source, "passed")
    checks = data.get("checks")
    if not isinstance(checks, list) or not all(isinstance(c, dict) and isinstance(c.get("passed"), bool)
                                              for c in checks):
        raise _fail("must be a list of checks, each with a boolean 'passed'", source, "checks")
    counts = count_checks(checks)
    for key in ("independent_checks_passed", "independent_checks_total"):
        v = data.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v != counts[key]:
            raise _fail(f"must be {counts[key]} (counted from its checks), got {v!r}", source, key)
    all_ok = bool(checks) and all(c["passed"] for c in checks)
    if data["passed"] and not all_ok:   # a pass the checks do not support (an edited record)
        raise _fail(f"says passed: {str(data['passed']).lower()} but "
                    f"{sum(not c['passed'] for c in checks)} of {len(checks)} checks failed", source,
                    "passed")
    if not isinstance(data.get("fltune_version"), str):
        raise _fail(f"must be a string, got {data.get('fltune_version')!r}", source, "fltune_version")
    if not isinstance(data.get("complete"), bool):
        raise _fail(f"must be true or false, got {data.get('complete')!r}", source, "complete")
    if not isinstance(data.get("verify_settings"), dict):
        raise _fail("must be the verify settings (a JSON object)", source, "verify_settings")
    from .checks import KINDS
    for i, c in enumerate(checks):
        if not isinstance(c.get("name"), str) or c.get("kind", "simulation") not in KINDS:
            raise _fail(f"must each have a name and a valid kind ({', '.join(KINDS)}); check {i} has "
                        f"name {c.get('name')!r}, kind {c.get('kind')!r}", source, "checks")
    if data["complete"]:     # a complete run judged every scenario: its checks say so
        names = [c["name"] for c in checks]
        missing = [p for p in _CHECK_PREFIXES if not any(n.startswith(p) for n in names)]
        if missing:
            raise _fail(f"says complete: true but has no {', '.join(m.rstrip('.') for m in missing)} "
                        f"checks", source, "complete")
    return data


def parse_record(record_bytes: bytes, source: str = "<record>") -> dict[str, Any]:
    """JSON bytes of a record -> validated dict (:func:`validate_record`); InputError when malformed."""
    import json
    try:
        data = json.loads(bytes(record_bytes).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise _fail(f"not valid JSON: {str(exc).splitlines()[0]}", source) from None
    return validate_record(data, source)


def verification_block(params_sha256: str | None, record: dict[str, Any] | None = None,
                       record_sha256: str | None = None) -> dict[str, Any]:
    """The ``verification`` block every export carries (keys :data:`BLOCK_KEYS`, in that order).

    Parameters
    ----------
    params_sha256 : str or None
        SHA-256 of the exported parameter file's bytes (None when exported from a dict in memory).
    record : dict, optional
        The (validated) record that judged this file. None: not verified (``passed`` false, counts
        and ``record_sha256``/``fltune_version`` null).
    record_sha256 : str, optional
        SHA-256 of the record file's bytes.

    Examples
    --------
    >>> verification_block("a" * 64)["passed"]
    False
    """
    if record is None:
        return {"passed": False, "independent_checks_passed": None, "independent_checks_total": None,
                "params_sha256": params_sha256, "record_sha256": None, "fltune_version": None}
    if params_sha256 is not None and record["params_sha256"] != params_sha256:
        raise ValueError("record does not judge these params")  # accept_record names files; safety net
    return {"passed": bool(record["passed"]) and bool(record.get("complete", False)),
            "independent_checks_passed": int(record["independent_checks_passed"]),
            "independent_checks_total": int(record["independent_checks_total"]),
            "params_sha256": record["params_sha256"], "record_sha256": record_sha256,
            "fltune_version": record.get("fltune_version")}


def accept_record(record_bytes: bytes, params_bytes: bytes, *, record_source: str,
                  params_source: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """``fltune export --verified-by``: the record must be well formed, judge exactly these bytes
    and say verify passed.

    Returns
    -------
    (record, block)
        The validated record and the export's ``verification`` block (``passed`` true).

    Raises
    ------
    InputError
        One line with the reason, naming both files and, on a mismatch, both hashes.
    """
    record = parse_record(record_bytes, record_source)
    p_sha = sha256_hex(params_bytes)
    if record["params_sha256"] != p_sha:
        raise InputError(f"judged params_sha256 {record['params_sha256']}, but {params_source} has "
                         f"sha256 {p_sha}: the file is not the one verify judged (re-run fltune verify "
                         f"{params_source} --record {record_source})", source=record_source,
                         field="params_sha256")
    if record["passed"] and not record["complete"]:
        st = record["verify_settings"]
        raise InputError(f"is a partial verify of {params_source} (scenarios {st.get('scenarios')}, time "
                         f"scale {st.get('time_scale')}, requirement overrides "
                         f"{st.get('requirement_overrides') or 'none'}): a verified export needs every "
                         f"scenario at full length with the robot file's own requirements (fltune verify "
                         f"{params_source} --record {record_source})", source=record_source, field="complete")
    if not record["passed"]:
        n_ind = record["independent_checks_total"] - record["independent_checks_passed"]
        raise InputError(f"verify FAILED for {params_source} ({failed_check_count(record)} of "
                         f"{len(record['checks'])} checks failed, {n_ind} of "
                         f"{record['independent_checks_total']} independent): not exported as verified "
                         f"(export without --verified-by to get a set marked unverified)",
                         source=record_source, field="passed")
    return record, verification_block(p_sha, record, sha256_hex(record_bytes))
