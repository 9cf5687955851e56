"""``run_verify``: linear checks + the paper's scenarios + robustness -> checks, metrics, report.

Every simulation is one picklable :class:`SimTask` run by the top-level :func:`execute_task`, in this
process (``jobs=1``) or on ``jobs`` spawned worker processes (``concurrent.futures``); results are
collected by task identity, so the outcome does not depend on the number of jobs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from fltune.errors import InputError

from . import evaluate as E
from .checks import Check, all_passed, check_max, check_true, counts, verdict_line
from .scenarios import SCENARIO_NAMES, Run, ScenarioSpec

__all__ = ["VerifyResult", "SimTask", "execute_task", "run_verify", "VERIFY_SCHEMA", "nominal_checks",
           "joint_speed_limit", "CORNER_SCENARIOS"]

VERIFY_SCHEMA = "fltune-verify/1"

#: joint error at the end of a robustness run that counts as converged, rad
FINAL_ERROR_LIMIT_RAD = 0.05

#: scenarios run (fl-vb-psmc only) at every robustness corner, beside the short free motion
CORNER_SCENARIOS = ("collision", "human_push")


@dataclass
class SimTask:
    """One simulation: a scenario spec, one controller run, an optional plant perturbation."""
    scenario: str
    run: Run
    spec: ScenarioSpec
    params: dict
    perturbation: dict | None = None
    keep_series: bool = True
    tip_band_m: float = 0.002
    band_rad: float = 0.0087
    #: runtime options (fltune.stages.verify.runtime_compare): runtime "python"|"c", precision, method, quantise_encoder
    runtime: dict | None = None
    #: robustness runs with a payload schedule: also run with the runtime told the nominal payload
    #: (``tip_error_max_m_nominal_payload``); run_verify sets it for the corners and sensitivity points
    nominal_payload_run: bool = True


@dataclass
class VerifyResult:
    """Outcome of :func:`run_verify`. ``to_dict()`` is the JSON contract of ``fltune verify --json``."""
    passed: bool
    checks: list[Check]
    scenarios: dict[str, dict]
    linear: dict
    paper_comparison: list[dict]
    requirements: Any
    definitions: dict
    settings: dict
    warnings: list[str] = field(default_factory=list)
    series: dict = field(default_factory=dict)       # (scenario, key) -> {name: array}; not serialised
    params_meta: dict = field(default_factory=dict)
    report_files: list = field(default_factory=list)
    runtime_comparison: dict | None = None           # --runtime c: C run against the Python reference
    params: dict | None = field(default=None, repr=False, compare=False)  # the judged set (report); not serialised
    sensitivity: list | None = None                  # fltune.stages.verify.sensitivity (--sensitivity)
    simulations: dict = field(default_factory=dict)  # {"tasks", "simulated"}: equal tasks share one; not serialised

    @property
    def verdict(self) -> str:
        """``verify: PASSED|FAILED (... independent checks ...; ... design constraints re-checked, ...)``."""
        return verdict_line(self.checks, self.passed)

    def to_dict(self) -> dict[str, Any]:
        from fltune import __version__
        return {
            "schema": VERIFY_SCHEMA,
            "fltune_version": __version__,
            **self.params_meta,
            "passed": bool(self.passed),
            "verdict": self.verdict,
            "counts": counts(self.checks),
            "checks": [c.to_dict() for c in self.checks],
            "scenarios": self.scenarios,
            "linear": self.linear,
            "paper_comparison": self.paper_comparison,
            "requirements": self.requirements.to_dict(),
            "scenario_definitions": self.definitions,
            "settings": self.settings,
            "warnings": list(self.warnings),
            **({"runtime_comparison": self.runtime_comparison} if self.runtime_comparison is not None else {}),
            **({"sensitivity": self.sensitivity} if self.sensitivity is not None else {}),
        }


# ------------------------------------------------------------------------------------ worker side
_CACHE: dict = {}


def _base(params: dict):
    """(model, controller params) of a PARAMS dict, cached per process by the params' identity."""
    from fltune.fileio import canonical_hash
    hit = _CACHE.get(("base-id", id(params)))  # the same dict object again: skip re-hashing its content
    if hit is not None and hit[0] is params:
        return hit[1]
    key = ("base", canonical_hash(params))     # content, not input_hash: an edited file is a new set
    if key not in _CACHE:
        from fltune.model import Model
        from fltune.params import ControllerParams
        model = Model.from_dict(params["model"], source="<params>.model")
        _trim_kind("base", _MAX_BASES - 1)    # a long-lived worker of many sweeps: the latest sets
        _CACHE[key] = (model, ControllerParams.from_design_dict(params))
    # a Dask worker unpickles a new params dict per batch: keep only the latest few of them alive
    _trim_kind("base-id", _MAX_BASE_IDS - 1)
    _CACHE[("base-id", id(params))] = (params, _CACHE[key])
    return _CACHE[key]


#: parameter sets (model, controller params) kept by content
_MAX_BASES = 16
#: params dicts remembered by identity (each one is kept alive by its entry)
_MAX_BASE_IDS = 8
#: perturbed models kept (the corners of one run, and the samples in flight)
_MAX_PERTURBED = 64


def _trim_kind(kind: str, keep: int) -> None:
    """Drop the oldest ``_CACHE`` entries of one kind beyond ``keep`` (dicts keep insertion order)."""
    keys = [k for k in _CACHE if k[0] == kind]
    for k in keys[:max(0, len(keys) - keep)]:
        del _CACHE[k]


def _model_for(params: dict, pert: dict | None):
    model, cp = _base(params)
    if pert is None:
        return model, cp
    key = ("pert", id(model), tuple(sorted((k, v) for k, v in pert.items())))
    hit = _CACHE.get(key)
    if hit is None or hit[0] is not model:      # the nominal model itself, not one at the same address
        from .robustness import perturbed_robot
        _trim_kind("pert", _MAX_PERTURBED - 1)  # bounded memory in long Monte Carlo runs
        hit = (model, _perturbed_model(model, perturbed_robot(model.robot, pert)))
        _CACHE[key] = hit
    return hit[1], cp


def _perturbed_model(model, robot):
    """The model of a perturbed copy ``robot`` of ``model.robot``: ``build_model(robot, n,
    fe_check=False)`` (the nominal model was cross-checked; a perturbed copy skips the FE check), reusing
    the mode shapes the perturbation leaves unchanged (:func:`fltune.model.rebuild_model`) from a
    geometry build of the nominal robot made once per process."""
    from fltune.model import build_model, rebuild_model
    rkey = ("reference", id(model))
    hit = _CACHE.get(rkey)
    if hit is None or hit[0] is not model:
        hit = (model, build_model(model.robot, n_modes=len(model.basis), fe_check=False))
        _CACHE[rkey] = hit
    return rebuild_model(hit[1], robot)


def _with_overrides(cp, overrides):
    """``cp.replace(**overrides)``, made once per (parameter set, run) in this process (the replace
    re-validates the whole set: ~2 ms, paid again by every corner run of the same scenario before)."""
    if not overrides:
        return cp
    key = ("overrides", id(cp), tuple(overrides))
    hit = _CACHE.get(key)
    if hit is None or hit[0] is not cp:
        hit = (cp, cp.replace(**dict(overrides)))
        _CACHE[key] = hit
    return hit[1]


def execute_task(task: SimTask) -> dict[str, Any]:
    """Run one simulation and compute its metrics (top level: picklable for worker processes)."""
    import dataclasses

    from fltune.control import make_controller
    from fltune.sim import simulate

    model, cp = _model_for(task.params, task.perturbation)
    p = _with_overrides(cp, task.run.overrides)
    ctrl = make_controller(task.run.controller, p)
    model, told = _tell_payload(model, task, ctrl)     # issue 12/13: gauge scale, set_payload
    scen = task.spec.scenario
    if task.perturbation is not None:
        scen = dataclasses.replace(scen, delay_samples=int(task.perturbation.get("delay_samples", 0)))
    fallback = None
    ropt = task.runtime or {}
    if ropt:      # --runtime c / the reference run it is compared with (fltune.stages.verify.runtime_compare)
        from .runtime_compare import task_controller_and_scenario
        ctrl, scen = task_controller_and_scenario(task, p, ctrl, scen)
    try:
        res = simulate(model, ctrl, scen, method=ropt.get("method", "auto"))
    except (RuntimeError, NotImplementedError) as exc:  # fast path trouble: the reference loop is ground truth
        if ropt.get("method") == "reference":
            raise
        fallback = f"{task.scenario}/{task.run.key}: fast simulation failed ({str(exc).splitlines()[0][:120]}); " \
                   f"reference loop used"
        ctrl = make_controller(task.run.controller, p)
        if told is not None:
            ctrl.set_payload(told)
        res = simulate(model, ctrl, scen, method="reference")
    meta = task.spec.meta
    if task.scenario == "free_motion":
        m = E.free_motion_metrics(res, meta, task.tip_band_m)
    elif task.scenario == "collision":
        m = E.collision_metrics(res, meta, task.band_rad)
    elif task.scenario == "human_push":
        m = E.human_push_metrics(res, meta, task.band_rad)
    else:
        m = E.robustness_metrics(res, meta, task.tip_band_m)
        from .linear_checks import loop_analysis
        # the corner's own torque delay (0, 1 or 2 samples on the paper recipe), in the linear
        # analysis as in the simulation
        la = loop_analysis(model, task.params, delay=int((task.perturbation or {}).get("delay_samples", 0)),
                           margins=False)
        from .robustness import structural_damping_floor
        zs = structural_damping_floor(model.robot)
        m.update({"linear_stable": la["stable"], "linear_spectral_radius": la["spectral_radius"],
                  "linear_min_damping_ratio": la["min_damping_ratio"],
                  # the figure judged by min_damping_ratio_relative: pole damping over this plant's own
                  # smallest structural damping (the limit stays the requirement's number)
                  "linear_min_damping_ratio_relative": la["min_damping_ratio"] / zs if zs > 0 else math.nan,
                  "structural_damping_ratio_min": zs,
                  "linear_first_mode_damping_ratio": la["first_mode_damping_ratio"]})
    if told is not None and task.scenario == "robustness":
        if task.nominal_payload_run:
            m.update(_nominal_payload_error(model, task, p, scen, m, told))
        else:
            m["payload_told_kg"] = told
    m["joint_range_exceeded_rad"] = E.joint_range_exceeded(res.theta, model.robot.joint.range_rad)
    m["method"] = res.method
    m["velocity_limit_rad_s"] = float(p.velocity_limit_rad_s)
    m["torque_limit_nm"] = float(p.torque_limit_nm)
    out = {"scenario": task.scenario, "key": task.run.key, "metrics": m, "perturbation": task.perturbation,
           "warning": fallback}
    if task.keep_series:
        s = E.series_of(res)
        for name in ("proxy_velocity",):
            if name in res.signals:
                s[name] = np.asarray(res.signals[name], dtype=float)
        out["series"] = s
    return out


def _tell_payload(model, task: SimTask, ctrl):
    """The perturbed plant's gauge scale (fltune.uncertainty.strain_scale) and, when the params carry a
    payload schedule, ``ctrl.set_payload(sample mass)``: a real cell knows what it picked up.

    Returns (model, told mass in kg or None)."""
    from fltune.uncertainty import scale_model_strain, strain_scale
    if task.perturbation is None:
        return model, None
    nominal_robot = _base(task.params)[0].robot
    model = scale_model_strain(model, strain_scale(nominal_robot, task.perturbation))
    if not getattr(_base(task.params)[1], "deflection_schedule_payload_kg", ()):
        return model, None
    m = float(model.robot.payload.mass_kg)
    ctrl.set_payload(m)
    return model, m


def _nominal_payload_error(model, task: SimTask, p, scen, m: dict, told: float) -> dict:
    """``tip_error_max_m_nominal_payload``: the same run with the runtime told the nominal payload
    instead of the sample's (the set_payload call a cell that does not know its load would make)."""
    from fltune.control import make_controller
    from fltune.sim import simulate
    m_nom = float(_base(task.params)[0].robot.payload.mass_kg)
    if abs(told - m_nom) <= 1e-12:
        return {"tip_error_max_m_nominal_payload": m["tip_error_max_m"], "payload_told_kg": told}
    ctrl = make_controller(task.run.controller, p)
    ctrl.set_payload(m_nom)
    try:
        res = simulate(model, ctrl, scen)
    except (RuntimeError, NotImplementedError):
        ctrl = make_controller(task.run.controller, p)
        ctrl.set_payload(m_nom)
        res = simulate(model, ctrl, scen, method="reference")
    mm = E.robustness_metrics(res, task.spec.meta, task.tip_band_m)
    return {"tip_error_max_m_nominal_payload": mm["tip_error_max_m"], "payload_told_kg": told}


def _run_tasks(tasks: list[SimTask], jobs: int, progress: Callable | None) -> list[dict]:
    from fltune.scale.engine import run_sim_tasks
    return run_sim_tasks(execute_task, tasks, jobs, progress)


#: perturbation keys that only label a run (which sample, which corner, which sweep point); the
#: simulation (:func:`execute_task`) reads the physical keys only, so two tasks that differ in these
#: alone are the same simulation
LABEL_KEYS = frozenset({"kind", "index", "corner", "parameter"})


def task_content_key(task: SimTask, memo: dict | None = None) -> bytes | None:
    """SHA-256 of everything :func:`execute_task` reads from ``task``: the plant (the embedded model,
    the perturbation's physical values), the controller (its variant's effective parameters, or the
    whole set where the run reads more: a perturbed plant, robustness, the C runtime), the scenario
    and the metric settings. Equal keys, equal results; None when something does not pickle (never
    shared).

    ``memo`` (per call of :func:`run_verify`) keeps the hashes of the parameter sets and scenario
    specs by identity.
    """
    import dataclasses
    import hashlib
    import pickle

    from fltune.control import variant_params
    from fltune.fileio import canonical_hash
    memo = {} if memo is None else memo
    try:
        def once(tag, obj, fn):
            k = (tag, id(obj))
            if k not in memo:
                memo[k] = (obj, fn(obj))
            return memo[k][1]
        pert = task.perturbation
        whole = pert is not None or task.scenario == "robustness" or bool(task.runtime)
        _, cp = _base(task.params)
        p = cp.replace(**dict(task.run.overrides)) if task.run.overrides else cp
        payload = (once("model", task.params, lambda q: canonical_hash(q["model"])),
                   once("params", task.params, canonical_hash) if whole else None,
                   task.scenario, task.run.key, task.run.controller, variant_params(task.run.controller, p),
                   float(p.velocity_limit_rad_s), float(p.torque_limit_nm),
                   once("spec", task.spec, lambda sp: hashlib.sha256(pickle.dumps(sp, protocol=5)).digest()),
                   None if pert is None else tuple(sorted((k, v) for k, v in pert.items() if k not in LABEL_KEYS)),
                   tuple(sorted((task.runtime or {}).items())),
                   # every other field as it is (keep_series, the bands, and any field added later)
                   tuple((f.name, getattr(task, f.name)) for f in dataclasses.fields(task)
                         if f.name not in ("scenario", "run", "spec", "params", "perturbation", "runtime")))
        return hashlib.sha256(pickle.dumps(payload, protocol=5)).digest()
    except Exception:       # noqa: BLE001 - an unpicklable piece: run it, never share it
        return None


def _unique_tasks(tasks: list[SimTask], cache: dict | None) -> tuple[list[int], list[bytes | None]]:
    """(indices of the tasks to simulate, content key of every task): the first task of each content
    key that ``cache`` does not hold yet."""
    memo: dict = {}
    keys = [task_content_key(t, memo) for t in tasks]
    seen: set = set()
    run = []
    for i, k in enumerate(keys):
        if k is None or (k not in seen and (cache is None or k not in cache)):
            run.append(i)
        if k is not None:
            seen.add(k)
    return run, keys


def _shared_result(r: dict, task: SimTask) -> dict:
    """A result of the same simulation for ``task`` (its own labels; metrics copied, not aliased)."""
    import copy
    out = copy.deepcopy({k: v for k, v in r.items() if k != "series"})
    if "series" in r:
        out["series"] = r["series"]          # arrays are read-only in use: shared
    out.update(scenario=task.scenario, key=task.run.key, perturbation=task.perturbation)
    return out


def _run_unique(tasks: list[SimTask], jobs: int, progress: Callable | None, run: list[int],
                keys: list, cache: dict | None, _map: Callable | None = None) -> list[dict]:
    """Results of every task in order, simulating only ``run`` (:func:`_unique_tasks`); a task of the
    same content key reuses the result (of this call, or of ``cache``, which it fills). ``_map(fn,
    tasks, progress)``: runs the simulations instead of the engine (tune's two cores)."""
    todo = [tasks[i] for i in run]
    done = dict(zip(run, _map(execute_task, todo, progress) if _map is not None
                    else _run_tasks(todo, jobs, progress)))
    by_key = dict(cache) if cache is not None else {}
    for i in run:
        if keys[i] is not None:
            by_key.setdefault(keys[i], done[i])
            if cache is not None:
                cache.setdefault(keys[i], done[i])
    return [done[i] if i in done else _shared_result(by_key[keys[i]], tasks[i]) for i in range(len(tasks))]


# ------------------------------------------------------------------------------------ main entry
def _plain_meta(meta: dict) -> dict:
    from fltune.fileio import to_plain
    return to_plain(meta)


def run_verify(params: dict, scenarios=None, monte_carlo: int = 0, jobs: int = 1, seed: int = 0,
               report_dir=None, progress: Callable | None = None, *, time_scale: float = 1.0,
               linear: bool = True, requirements: dict | None = None, runtime: str = "python",
               precision: str = "double", quantise_encoder: bool | None = None,
               _task_runtime: dict | None = None, sensitivity: bool = False,
               nominal_payload: str = "corners", dedupe: bool = True,
               _sim_cache: dict | None = None, _map: Callable | None = None) -> VerifyResult:
    """Verify a parameter set: linear checks, the paper's scenarios, robustness.

    Parameters
    ----------
    params : dict
        The PARAMS content (``fltune design`` output; embeds the model and the robot).
    scenarios : iterable of str, optional
        Subset of ``free_motion``, ``collision``, ``human_push``, ``robustness`` (default: all).
    monte_carlo : int
        Number of Monte Carlo samples in ``robustness`` (0: payload corners only).
    jobs : int
        Worker processes for the simulations (1: in this process).
    seed : int
        Seed of the Monte Carlo samples and the human-push positions.
    report_dir : path, optional
        Write report.html, metrics.json and the PNG plots there.
    progress : callable, optional
        ``progress(total=...)`` is called once with the number of steps, then ``progress(1, label)``
        after each step (a simple adapter to a progress bar).
    time_scale : float
        Multiplies hold, contact and recovery durations (tests use < 1 for short horizons).
    linear : bool
        Run the linear checks (default True).
    requirements : dict, optional
        Requirement values applied over the robot file's ``requirements`` section.
    runtime : {"python", "c"}
        "c": every scenario runs with the exported C runtime as the controller, beside the Python
        reference; the result carries ``runtime_comparison`` (:mod:`fltune.stages.verify.runtime_compare`).
    precision : {"double", "float"}
        ``fltune_real`` of the C runtime (``runtime="c"`` only).
    quantise_encoder : bool, optional
        Override the scenarios' encoder quantisation (None: as defined by the scenarios).
    sensitivity : bool
        Run the one-at-a-time sensitivity study (fltune.stages.verify.sensitivity; default False).
    nominal_payload : {"corners", "all"}
        With a payload schedule, which robustness runs are repeated with the runtime told the nominal
        payload (``tip_error_max_m_nominal_payload``, informational: no check judges it): the corners
        and sensitivity points (default; the payload corners give its range), or also every Monte Carlo
        sample (one more simulation per sample). docs/verify.md, "Payload telling".
    dedupe : bool
        Simulate each distinct (plant, controller, scenario) once (:func:`task_content_key`; default
        True): a task equal in content to another reuses its result. False runs every task (the
        previous route; the same numbers, tests/test_tune_speed.py).
    _sim_cache : dict, optional
        Content key -> result, shared between calls (``fltune tune``'s two verifies in one process).
    _map : callable, optional
        ``_map(execute_task, tasks, progress) -> results`` in task order, instead of the engine
        (``fltune tune``: fltune.cli.tune_parallel.shared_map, both cores without spawned workers).

    Returns
    -------
    VerifyResult
    """
    if runtime != "python" and _task_runtime is None:
        from .runtime_compare import run_verify_c
        return run_verify_c(params, scenarios=scenarios, monte_carlo=monte_carlo, jobs=jobs, seed=seed,
                            report_dir=report_dir, progress=progress, time_scale=time_scale, linear=linear,
                            requirements=requirements, runtime=runtime, precision=precision,
                            quantise_encoder=quantise_encoder)
    if _task_runtime is None and quantise_encoder is not None:
        _task_runtime = {"quantise_encoder": bool(quantise_encoder)}
    from .linear_checks import linear_checks, payload_masses
    from .paper import paper_comparison
    from .requirements import resolve_requirements
    from .robustness import CORNER_WORST, aggregate, corner_perturbations, robustness_checks, sample_perturbation
    from . import scenarios as S

    names = list(SCENARIO_NAMES) if scenarios is None else list(dict.fromkeys(scenarios))
    for nm in names:
        if nm not in SCENARIO_NAMES:
            raise InputError(f"unknown scenario {nm!r}; expected one of {', '.join(SCENARIO_NAMES)}",
                             field="--scenario")
    if nominal_payload not in ("corners", "all"):
        raise InputError(f"nominal_payload must be 'corners' or 'all', got {nominal_payload!r}",
                         field="nominal_payload")
    if int(monte_carlo) < 0 or int(jobs) < 1:
        raise InputError(f"need monte_carlo >= 0 and jobs >= 1, got {monte_carlo}, {jobs}", field="--monte-carlo")
    if not (isinstance(params, dict) and "model" in params and "vbpsmc" in params):
        raise InputError("not a parameter set (needs 'model' and 'vbpsmc'; run fltune design)",
                         source="<params>")
    for k in [k for k in _CACHE if k[0] == "base-id"]:   # identity hits only within one run
        del _CACHE[k]
    model, cp = _base(params)
    robot = model.robot
    V = float(cp.velocity_limit_rad_s)
    req = resolve_requirements(robot, model, overrides=requirements)
    warnings = list(req.warnings) + [f"design: {w}" for w in params.get("warnings", [])]
    from .requirements import REQUIREMENT_KEYS

    def value_or_default(key, fallback):
        v = req[key]
        return float(v) if v is not None else float(REQUIREMENT_KEYS[key][0] or fallback)
    tip_band = value_or_default("tip_error_m", 0.002)
    band = 0.5 * value_or_default("recovery_overshoot_rad", math.radians(1.0))
    ts = float(time_scale)

    # scenarios: fixed before anything runs; the collision and push specs also serve the corners
    specs: dict[str, ScenarioSpec] = {}
    robust = "robustness" in names
    if "free_motion" in names:
        specs["free_motion"] = S.free_motion_spec(robot, params, hold_s=2.5 * ts, settle_s=1.5 * ts)
    if "collision" in names or robust:
        F_c = min(value_or_default("collision_torque_limit_nm", 2.0), float(cp.torque_limit_nm))
        v_hi = req["collision_high_velocity_rad_s"]
        specs["collision"] = S.collision_spec(robot, params, torque_limit_nm=F_c,
                                              high_velocity_rad_s=float(v_hi) if v_hi is not None else V * 5 / 3,
                                              contact_s=3.0 * ts, recovery_s=3.5 * ts,
                                              load_cell_bandwidth_hz=value_or_default("load_cell_bandwidth_hz", 30.0))
    if "human_push" in names or robust:
        specs["human_push"] = S.human_push_spec(robot, params, model.rigid.inertia_kg_m2, seed=seed,
                                                recovery_s=5.0 * ts, settle_s=1.5 * ts)
    tasks: list[SimTask] = []
    for nm, spec in specs.items():
        if nm in names:
            for run in spec.runs:
                tasks.append(SimTask(nm, run, spec, params, None, True, tip_band, band, _task_runtime))
    perts: list[dict] = []
    if robust:
        rspec = S.robustness_motion_spec(robot, params, hold_s=2.0 * ts, settle_s=1.2 * ts)
        corners = corner_perturbations(robot)
        perts = corners + [sample_perturbation(robot, seed, i) for i in range(int(monte_carlo))]
        for pt in perts:
            tasks.append(SimTask("robustness", rspec.runs[0], rspec, params, pt, False, tip_band, band,
                                 _task_runtime, pt.get("kind") != "monte-carlo" or nominal_payload == "all"))
        for pt in corners:        # the requirements of collision and push, judged at every corner
            for nm in CORNER_SCENARIOS:
                tasks.append(SimTask(nm, specs[nm].runs[0], specs[nm], params, pt, False, tip_band, band,
                                     _task_runtime))
        specs = {k: v for k, v in specs.items() if k in names}
        specs["robustness"] = rspec
    if sensitivity:     # one-at-a-time sweeps: the robustness free motion per point (docs/verify.md)
        from .sensitivity import sensitivity_perturbations
        sspec = rspec if robust else S.robustness_motion_spec(robot, params, hold_s=2.0 * ts, settle_s=1.2 * ts)
        for pt in sensitivity_perturbations(robot):
            tasks.append(SimTask("robustness", sspec.runs[0], sspec, params, pt, False, tip_band, band,
                                 _task_runtime))

    n_lin = 1 if linear else 0
    # the same simulation once (sensitivity ends = robustness corners, ...): fltune.stages.verify.runner.LABEL_KEYS
    run_idx, task_keys = (_unique_tasks(tasks, _sim_cache) if dedupe
                          else (list(range(len(tasks))), [None] * len(tasks)))
    if progress:
        progress(total=len(run_idx) + n_lin)
    checks: list[Check] = []
    lin_info: dict = {}
    if linear:
        models = [model] + [_model_for(params, {"payload_mass_kg": m, "youngs_factor": 1.0, "damping_factor": 1.0,
                                                "friction_factor": 1.0, "delay_samples": 0})[0]
                            for m in payload_masses(robot)[1:]]
        lin_info, lin_checks = linear_checks(models, params, req)
        checks += lin_checks
        if progress:
            progress(1, "linear")

    results = _run_unique(tasks, int(jobs), progress, run_idx, task_keys, _sim_cache if dedupe else None,
                          _map)

    scen_out: dict[str, dict] = {}
    series: dict = {}
    samples: list[dict] = []
    corner_runs: dict[str, list] = {nm: [] for nm in CORNER_SCENARIOS}
    sens_runs: list[dict] = []
    for r in results:
        if r.get("warning") and r["warning"] not in warnings:
            warnings.append(r["warning"])
        if (r["perturbation"] or {}).get("kind") == "sensitivity":
            sens_runs.append({"perturbation": r["perturbation"], "metrics": r["metrics"]})
            continue
        if r["scenario"] == "robustness":
            samples.append({"perturbation": r["perturbation"], "metrics": r["metrics"]})
            continue
        if r["perturbation"] is not None:
            corner_runs[r["scenario"]].append({"perturbation": r["perturbation"], "metrics": r["metrics"]})
            fc = r["metrics"].get("first_contact_s")
            if r["scenario"] == "collision" and fc is not None and not math.isfinite(fc):
                warnings.append(f"robustness corner {r['perturbation'].get('corner')}: the collision run never "
                                f"reached the load cell (final joint angle {r['metrics'].get('final_angle_rad', math.nan):.3f} "
                                f"rad): its collision requirements judge no contact there")
            continue
        scen_out.setdefault(r["scenario"], {})[r["key"]] = r["metrics"]
        ex = r["metrics"].get("joint_range_exceeded_rad", 0.0)
        if ex > 0:
            warnings.append(f"{r['scenario']}/{r['key']}: the joint left joint.range by "
                            f"{math.degrees(ex):.2f} deg (into the end stop when joint.range is given)")
        series[(r["scenario"], r["key"])] = r.get("series", {})

    checks += nominal_checks(scen_out, req)
    if robust:
        worst = aggregate(samples)
        corner_worst = {nm: aggregate(runs, CORNER_WORST[nm]) for nm, runs in corner_runs.items() if runs}
        scen_out["robustness"] = {"n_samples": len(samples), "monte_carlo": int(monte_carlo), "seed": int(seed),
                                  "worst": worst, "samples": samples,
                                  "n_corners": len(corners), "nominal_payload": nominal_payload,
                                  "corners": {nm: {"worst": corner_worst[nm], "runs": corner_runs[nm]}
                                              for nm in corner_worst}}
        checks += robustness_checks(worst, req, FINAL_ERROR_LIMIT_RAD, corner_worst)

    predicted = (params.get("checks") or {}).get("joint_speed_peak_ratio_rigid")
    comparison = paper_comparison(scen_out, req, V, predicted_speed_ratio=predicted, params=params)
    definitions = {nm: {"duration_s": float(sp.scenario.duration_s),
                        "controllers": {r.controller if r.key == r.controller else r.key: dict(r.overrides)
                                        for r in sp.runs},
                        **_plain_meta(sp.meta)} for nm, sp in specs.items()}
    if robust:
        definitions["robustness"]["corner_scenarios"] = list(CORNER_SCENARIOS)
    settings = {"scenarios": names, "monte_carlo": int(monte_carlo), "jobs": int(jobs), "seed": int(seed),
                "time_scale": ts, "nominal_payload": nominal_payload}
    params_meta = {"params_input_hash": params.get("input_hash"), "name": params.get("name")}
    result = VerifyResult(all_passed(checks), checks, scen_out, lin_info, comparison, req, definitions,
                          settings, warnings, series, params_meta)
    result.params = params
    result.simulations = {"tasks": len(tasks), "simulated": len(run_idx)}
    if sensitivity:
        from .sensitivity import SWEEP_POINTS, sensitivity_study
        result.sensitivity = sensitivity_study(robot, sens_runs, req, FINAL_ERROR_LIMIT_RAD)
        settings["sensitivity"] = {"points": SWEEP_POINTS, "runs": len(sens_runs)}
    if report_dir is not None:
        from .report import write_report
        result.report_files = write_report(result, report_dir)
    return result


def joint_speed_limit(req) -> float:
    """The checked joint-speed limit ``max_joint_speed_rad_s (1 + velocity_tolerance)``, rad/s (inf: none).

    From the requirements alone (the robot file's V by default), never from the V of the set judged.
    """
    v, tol = req["max_joint_speed_rad_s"], req["velocity_tolerance"]
    return float(v) * (1.0 + float(tol)) if v is not None and tol is not None else math.inf


def nominal_checks(scen_out: dict, req) -> list[Check]:
    """Checks of the nominal scenarios (``fl-vb-psmc`` only); every limit from ``req``."""
    checks: list[Check] = []
    vlim = joint_speed_limit(req)
    vdet = f"max_joint_speed_rad_s = {req['max_joint_speed_rad_s']} rad/s x (1 + velocity_tolerance)"
    fl = "fl-vb-psmc"

    def add_max(name, value, key_or_limit, unit, detail):
        limit = req[key_or_limit] if isinstance(key_or_limit, str) else key_or_limit
        if limit is not None and math.isfinite(limit):
            checks.append(check_max(name, value, limit, unit, detail))
    if "free_motion" in scen_out:
        m = scen_out["free_motion"][fl]
        add_max(f"free_motion.{fl}.tip_error_max_m", m["tip_error_max_m"], "tip_error_m", "m",
                "max tip distance from the commanded ray after settling, every hold")
        add_max(f"free_motion.{fl}.max_joint_velocity_rad_s", m["max_joint_velocity_rad_s"], vlim, "rad/s", vdet)
        add_max(f"free_motion.{fl}.residual_vibration_strain", m["residual_vibration_strain"],
                "residual_vibration_strain", "1", "strain half peak-to-peak after settling (detrended)")
        checks.append(check_true(f"free_motion.{fl}.finite", m["finite"], "simulation stayed finite",
                                 kind="restated"))
    if "collision" in scen_out:
        m = scen_out["collision"][fl]
        add_max(f"collision.{fl}.max_free_joint_velocity_rad_s", m["max_free_joint_velocity_rad_s"], vlim, "rad/s",
                f"max |joint speed| before the first contact (t < {m['first_contact_s']:.3f} s) and from the "
                f"release on (t >= {m['contact_end_s']:.3f} s, spring-back included: "
                f"{m['springback_max_joint_velocity_rad_s']:.3g} rad/s in its first half first-mode period); "
                f"not checked: in contact ({m['max_joint_velocity_rad_s']:.3g} rad/s over the whole run); " + vdet)
        add_max(f"collision.{fl}.recovery_overshoot_rad", m["recovery_overshoot_rad"], "recovery_overshoot_rad",
                "rad", "past the final angle after the release")
        add_max(f"collision.{fl}.peak_contact_force_n", m["peak_contact_force_n"], "max_contact_force_n", "N",
                f"peak of the load cell at the tip through its {m['load_cell_bandwidth_hz']:g} Hz low-pass")
    if "human_push" in scen_out:
        m = scen_out["human_push"][fl]
        add_max(f"human_push.{fl}.recovery_overshoot_rad", m["recovery_overshoot_rad"], "recovery_overshoot_rad",
                "rad", "after the large push")
        add_max(f"human_push.{fl}.max_recovery_velocity_rad_s", m["max_recovery_velocity_rad_s"], vlim, "rad/s",
                "from the turning point after the large push; " + vdet)
        add_max(f"human_push.{fl}.residual_vibration_strain", m["residual_vibration_strain"],
                "residual_vibration_strain", "1", "after the large and the cyclic push (detrended)")
    for sc in ("free_motion", "collision", "human_push"):   # issue 12: the joint stays in range
        if fl in scen_out.get(sc, {}):
            add_max(f"{sc}.{fl}.joint_range_exceeded_rad", scen_out[sc][fl]["joint_range_exceeded_rad"],
                    "joint_range_exceeded_rad", "rad",
                    "largest excursion beyond joint.range (end-stop penetration); 0 = the joint stayed in range")
    return checks
