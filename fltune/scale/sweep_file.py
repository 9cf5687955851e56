"""Parse and validate a sweep file (docs/sweep.md): every problem is one InputError naming the field.

A sweep file names a base robot file, the axes (robot-file paths and their values), how far each
point goes (``stage``) and that stage's options::

    robot: recipes/paper-al-beam.yaml      # relative to the sweep file, else to the working directory
    stage: design                          # identify | design | verify
    axes:
      link.section.thickness: [0.003, 0.0032, 0.0035]
      payload.mass: {range: [0.01, 0.05], count: 3}
    sampling: {method: latin-hypercube, samples: 20, seed: 1}   # optional: replaces the grid
    modes: 3                               # flexible modes of each point's model
    design: {circle: false}                # fltune.stages.design options (DEFAULT_OPTIONS keys)
    verify: {monte_carlo: 16, time_scale: 1.0, seed: 0, scenarios: [robustness], requirements: {}}
    plot: {axes: [link.section.thickness, payload.mass], metric: damping_ratio}
    timeout_s: 600                         # wall-time limit per point, s (default: by stage)

Axis values are checked one at a time against the robot-file schema (each value set alone on the
base robot must be a valid robot-file value for that path); combinations that the robot or a stage
refuses are rows with ``status: refused``, not a bad sweep file.
"""

from __future__ import annotations

import copy
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fltune.errors import InputError

__all__ = ["SweepSpec", "Axis", "load_sweep", "sweep_from_dict", "STAGES", "SWEEP_KEYS",
           "VERIFY_KEYS", "set_path", "default_timeout_s", "effective_timeout_s", "DEFAULT_TIMEOUT_S"]

STAGES = ("identify", "design", "verify")
SWEEP_KEYS = ("name", "description", "robot", "stage", "axes", "sampling", "modes", "design",
              "verify", "plot", "timeout_s")
VERIFY_KEYS = ("monte_carlo", "time_scale", "seed", "scenarios", "requirements")
SAMPLING_METHODS = ("latin-hypercube",)
#: Default wall-time limit per point, s, by stage: generous (x100 or more of a point on one idle core:
#: identify ~0.3 s, design ~6 s, verify of the paper recipe ~20-80 s), so that only a point that hangs
#: reaches it. Verify adds ``TIMEOUT_PER_SAMPLE_S`` per Monte Carlo sample (~0.1 s each on one core)
#: and scales with ``verify.time_scale`` above 1.
DEFAULT_TIMEOUT_S = {"identify": 600.0, "design": 1800.0, "verify": 3600.0}
TIMEOUT_PER_SAMPLE_S = 1.0
#: Largest number of points a sweep file may ask for (a typo guard: 10 axes x 10 values is 1e10).
MAX_POINTS = 100_000


@dataclass(frozen=True)
class Axis:
    """One axis: a robot-file path and either explicit values or a range (lo, hi) with a count."""
    path: str
    values: tuple | None = None          # explicit list (grid) or the range's grid points
    range: tuple[float, float] | None = None
    count: int | None = None


@dataclass
class SweepSpec:
    """A validated sweep file."""
    source: str
    robot_path: Path
    robot_dict: dict
    stage: str
    axes: list[Axis]
    sampling: dict | None = None
    modes: int = 3
    design: dict = field(default_factory=dict)
    verify: dict = field(default_factory=dict)
    plot: dict = field(default_factory=dict)
    name: str | None = None
    timeout_s: float | None = None       # the file's time limit per point (None: by stage)

    @property
    def axis_paths(self) -> list[str]:
        return [a.path for a in self.axes]


def _fail(msg: str, fld: str, src: str) -> InputError:
    return InputError(msg, field=fld, source=src)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _int(v: Any, fld: str, src: str, lo: int, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"from {lo} to {hi}"
        raise _fail(f"must be an integer {rng}, got {v!r}", fld, src)
    return int(v)


def _known_paths() -> tuple[set[str], set[str]]:
    from fltune.robot import SCHEMA, schema_paths
    parents = set(SCHEMA)
    leaves = {p for p in schema_paths() if p not in parents}
    return leaves, parents


def _check_path(path: Any, src: str) -> str:
    if not isinstance(path, str) or not path.strip():
        raise _fail(f"an axis must be a robot-file path like link.section.thickness, got {path!r}",
                    "axes", src)
    leaves, parents = _known_paths()
    if path in leaves or (path.startswith("requirements.") and len(path) > len("requirements.")):
        return path
    if path in parents:
        raise _fail("is a mapping of the robot file, not a value: name one of its keys "
                    f"({', '.join(sorted(p for p in leaves if p.startswith(path + '.')))})",
                    f"axes.{path}", src)
    close = difflib.get_close_matches(path, sorted(leaves), n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise _fail(f"unknown robot-file path{hint} (docs/robot-description.md lists the keys)",
                f"axes.{path}", src)


def set_path(d: dict, path: str, value: Any) -> dict:
    """Set ``d[a][b][c] = value`` for ``path = "a.b.c"`` (creating mappings), in place; returns d."""
    keys = path.split(".")
    cur = d
    for k in keys[:-1]:
        nxt = cur.get(k)
        if not isinstance(nxt, dict):
            nxt = {}
            cur[k] = nxt
        cur = nxt
    cur[keys[-1]] = value
    return d


def _check_value(v: Any, fld: str, src: str) -> Any:
    ok = _is_number(v) or isinstance(v, str) or (
        isinstance(v, list) and v and all(_is_number(x) for x in v))
    if not ok:
        raise _fail(f"must be a number, a string or a list of numbers, got {v!r}", fld, src)
    return v


def _parse_axis(path: str, spec: Any, src: str, sampled: bool) -> Axis:
    fld = f"axes.{path}"
    if isinstance(spec, list):
        if not spec:
            raise _fail("empty axis: give at least one value", fld, src)
        vals = tuple(_check_value(v, f"{fld}[{i}]", src) for i, v in enumerate(spec))
        return Axis(path, values=vals)
    if not isinstance(spec, dict):
        raise _fail(f"must be a list of values or {{range: [lo, hi], count: N}}, got {spec!r}", fld, src)
    unknown = set(spec) - {"range", "count"}
    if unknown:
        raise _fail(f"unknown key(s) {sorted(map(str, unknown))} (expected range, count)", fld, src)
    r = spec.get("range")
    if not (isinstance(r, list) and len(r) == 2 and all(_is_number(x) and math.isfinite(x) for x in r)):
        raise _fail(f"must be two finite numbers [lo, hi], got {r!r}", f"{fld}.range", src)
    lo, hi = float(r[0]), float(r[1])
    if "count" not in spec:
        if not sampled:
            raise _fail("a range needs a count on a grid (or a sampling section)", f"{fld}.count", src)
        if not lo < hi:
            raise _fail(f"must have lo < hi, got [{r[0]!r}, {r[1]!r}]", f"{fld}.range", src)
        return Axis(path, range=(lo, hi))
    n = _int(spec["count"], f"{fld}.count", src, 1)
    if n > 1 and not lo < hi:
        raise _fail(f"must have lo < hi for count {n}, got [{r[0]!r}, {r[1]!r}]", f"{fld}.range", src)
    if n == 1 and lo != hi and not sampled:
        raise _fail(f"count 1 needs lo == hi (one value), got [{r[0]!r}, {r[1]!r}]", f"{fld}.count", src)
    vals = tuple(lo + (hi - lo) * k / (n - 1) for k in range(n)) if n > 1 else (lo,)
    if n > 1:
        vals = vals[:-1] + (hi,)   # the end point exactly, not lo + (hi - lo) * 1 rounded
    return Axis(path, values=vals, range=(lo, hi), count=n)


def _resolve_robot(value: Any, sweep_path: Path | None, src: str) -> Path:
    if not isinstance(value, str) or not value.strip():
        raise _fail(f"must be the path of a robot file, got {value!r}", "robot", src)
    p = Path(value)
    cands = [p] if p.is_absolute() else \
        ([sweep_path.parent / p] if sweep_path is not None else []) + [Path.cwd() / p]
    for c in cands:
        if c.is_file():
            return c
    raise _fail(f"robot file {value!r} not found (looked in: {', '.join(str(c.parent) for c in cands)})",
                "robot", src)


def _parse_sampling(s: Any, src: str) -> dict:
    if not isinstance(s, dict):
        raise _fail(f"must be a mapping {{method: latin-hypercube, samples: N, seed: S}}, got {s!r}",
                    "sampling", src)
    unknown = set(s) - {"method", "samples", "seed"}
    if unknown:
        raise _fail(f"unknown key(s) {sorted(map(str, unknown))} (expected method, samples, seed)",
                    "sampling", src)
    method = s.get("method")
    if method not in SAMPLING_METHODS:
        raise _fail(f"must be one of {', '.join(SAMPLING_METHODS)}, got {method!r}", "sampling.method", src)
    n = _int(s.get("samples"), "sampling.samples", src, 1, MAX_POINTS)
    seed = s.get("seed", 0)
    seed = _int(seed, "sampling.seed", src, 0)
    return {"method": method, "samples": n, "seed": seed}


def _parse_verify(v: Any, src: str) -> dict:
    if v is None:
        v = {}
    if not isinstance(v, dict):
        raise _fail(f"must be a mapping ({', '.join(VERIFY_KEYS)}), got {v!r}", "verify", src)
    unknown = set(v) - set(VERIFY_KEYS)
    if unknown:
        raise _fail(f"unknown key(s) {sorted(map(str, unknown))} (expected {', '.join(VERIFY_KEYS)})",
                    "verify", src)
    out = {"monte_carlo": _int(v.get("monte_carlo", 0), "verify.monte_carlo", src, 0),
           "seed": _int(v.get("seed", 0), "verify.seed", src, 0)}
    ts = v.get("time_scale", 1.0)
    if not (_is_number(ts) and 0.05 <= ts <= 10.0):
        raise _fail(f"must be a number from 0.05 to 10, got {ts!r}", "verify.time_scale", src)
    out["time_scale"] = float(ts)
    from fltune.stages.verify.scenarios import SCENARIO_NAMES
    sc = v.get("scenarios")
    if sc is not None:
        if not (isinstance(sc, list) and sc and all(x in SCENARIO_NAMES for x in sc)):
            raise _fail(f"must be a non-empty list of {', '.join(SCENARIO_NAMES)}, got {sc!r}",
                        "verify.scenarios", src)
        out["scenarios"] = list(dict.fromkeys(sc))
    req = v.get("requirements")
    if req is not None:
        if not isinstance(req, dict) or not all(isinstance(k, str) and (x is None or _is_number(x))
                                                for k, x in req.items()):
            raise _fail(f"must be a mapping of requirement keys to numbers or null, got {req!r}",
                        "verify.requirements", src)
        from fltune.stages.verify.requirements import REQUIREMENT_KEYS
        bad = [k for k in req if k not in REQUIREMENT_KEYS]
        if bad:
            raise _fail(f"unknown requirement key(s) {bad} (docs/verify.md)", "verify.requirements", src)
        out["requirements"] = {k: (None if x is None else float(x)) for k, x in req.items()}
    return out


def _parse_design(d: Any, src: str) -> dict:
    if d is None:
        return {}
    if not isinstance(d, dict):
        raise _fail(f"must be a mapping of fltune design options, got {d!r}", "design", src)
    from fltune.stages.design import DEFAULT_OPTIONS
    bad = [k for k in d if k not in DEFAULT_OPTIONS]
    if bad:
        raise _fail(f"unknown design option(s) {bad}; known: {', '.join(sorted(DEFAULT_OPTIONS))}",
                    "design", src)
    from fltune.stages import design as D
    try:
        D._options(dict(d))   # the design's own validation (range and type of each option)
    except InputError as exc:
        raise _fail(exc.detail, f"design.{exc.field}" if exc.field and exc.field != "options" else "design",
                    src) from None
    return dict(d)


def default_timeout_s(stage: str, verify: dict | None = None) -> float:
    """The default wall-time limit of one point, s (:data:`DEFAULT_TIMEOUT_S`)."""
    t = DEFAULT_TIMEOUT_S[stage]
    if stage == "verify":
        v = verify or {}
        t = (t + TIMEOUT_PER_SAMPLE_S * int(v.get("monte_carlo", 0))) * max(1.0, float(v.get("time_scale", 1.0)))
    return float(t)


def effective_timeout_s(spec: "SweepSpec", override: float | None = None) -> float:
    """The limit a sweep runs with: ``override`` (``--timeout``), else the file's, else the default."""
    if override is not None:
        from .time_limit import validate_timeout
        return validate_timeout(override, "--timeout")
    return spec.timeout_s if spec.timeout_s is not None else default_timeout_s(spec.stage, spec.verify)


def _parse_plot(p: Any, paths: list[str], src: str) -> dict:
    if p is None:
        return {}
    if not isinstance(p, dict) or set(p) - {"axes", "metric"}:
        raise _fail(f"must be a mapping {{axes: [X, Y], metric: NAME}}, got {p!r}", "plot", src)
    out = {}
    if "axes" in p:
        ax = p["axes"]
        if not (isinstance(ax, list) and 1 <= len(ax) <= 2 and all(a in paths for a in ax)):
            raise _fail(f"must list one or two of the sweep's axes ({', '.join(paths)}), got {ax!r}",
                        "plot.axes", src)
        out["axes"] = list(ax)
    if "metric" in p:
        if not isinstance(p["metric"], str):
            raise _fail(f"must be a column name, got {p['metric']!r}", "plot.metric", src)
        out["metric"] = p["metric"]
    return out


def _check_axis_values(axis: Axis, base: dict, src: str) -> None:
    """Each value alone on the base robot must be valid for its own path (the value's domain)."""
    from fltune.robot import robot_from_dict
    vals = list(axis.values or ()) + ([axis.range[0], axis.range[1]] if axis.range else [])
    for k, v in enumerate(vals):
        d = set_path(copy.deepcopy(base), axis.path, v)
        try:
            robot_from_dict(d, "<sweep>")
        except InputError as exc:
            if exc.field and (exc.field == axis.path or exc.field.startswith(axis.path + "[")):
                where = f"[{k}]" if axis.values and k < len(axis.values) else ".range"
                raise _fail(f"{exc.detail}", f"axes.{axis.path}{where}", src) from None


def sweep_from_dict(data: Any, source: str = "<sweep>", sweep_path: Path | None = None) -> SweepSpec:
    """Validate a parsed sweep file. Raises :class:`InputError` naming the first bad field."""
    from fltune.fileio import read_yaml
    from fltune.robot import robot_from_dict

    src = source
    if not isinstance(data, dict):
        raise _fail(f"must be a mapping, got {type(data).__name__}", "", src)
    unknown = [k for k in data if k not in SWEEP_KEYS]
    if unknown:
        close = difflib.get_close_matches(str(unknown[0]), SWEEP_KEYS, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise _fail(f"unknown key{hint} (allowed: {', '.join(SWEEP_KEYS)})", str(unknown[0]), src)
    if "robot" not in data:
        raise _fail("required key is missing (the base robot file)", "robot", src)
    robot_path = _resolve_robot(data["robot"], sweep_path, src)
    base = read_yaml(robot_path)
    robot_from_dict(base, str(robot_path))   # the base robot itself must be valid
    stage = data.get("stage", "design")
    if stage not in STAGES:
        raise _fail(f"must be one of {', '.join(STAGES)}, got {stage!r}", "stage", src)
    axes_d = data.get("axes")
    if not isinstance(axes_d, dict) or not axes_d:
        raise _fail(f"must be a non-empty mapping of robot-file paths to values, got {axes_d!r}", "axes", src)
    sampling = _parse_sampling(data["sampling"], src) if data.get("sampling") is not None else None
    axes = []
    for path, spec in axes_d.items():
        _check_path(path, src)
        ax = _parse_axis(path, spec, src, sampled=sampling is not None)
        _check_axis_values(ax, base, src)
        axes.append(ax)
    if sampling is None:
        n = math.prod(len(a.values) for a in axes)
        if n > MAX_POINTS:
            raise _fail(f"the grid has {n} points (> {MAX_POINTS}); use fewer values or a sampling section",
                        "axes", src)
    modes = _int(data.get("modes", 3), "modes", src, 1, 10)
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise _fail(f"must be a string, got {name!r}", "name", src)
    design = _parse_design(data.get("design"), src)
    verify = _parse_verify(data.get("verify"), src)
    plot = _parse_plot(data.get("plot"), [a.path for a in axes], src)
    timeout_s = None
    if "timeout_s" in data:
        from .time_limit import validate_timeout
        timeout_s = validate_timeout(data.get("timeout_s"), "timeout_s", src)
    return SweepSpec(source=src, robot_path=robot_path, robot_dict=base, stage=stage, axes=axes,
                     sampling=sampling, modes=modes, design=design,
                     verify=verify if stage == "verify" else {}, plot=plot, name=name, timeout_s=timeout_s)


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep file (InputError naming the file and the field)."""
    from fltune.fileio import read_yaml
    p = Path(path)
    data = read_yaml(p)
    return sweep_from_dict(data, str(path), p)
