"""Robustness: the requirements over the declared uncertainty, at corners and Monte Carlo samples.

Each sample is a perturbed :class:`~fltune.robot.Robot` (``dataclasses.replace``) rebuilt into a model
by :func:`fltune.model.rebuild_model` (equal to ``build_model(robot, fe_check=False)``, same number of
modes, reusing the nominal mode shapes the perturbation leaves); the controller keeps the nominal
parameters. The uncertain quantities are data: the robot file's ``uncertainty`` section, or its defaults
(fltune.uncertainty.default_uncertainty: rotor inertia x [0.7, 1.3], payload over ``payload.mass_range``,
E x [0.95, 1.05], modal damping x log-uniform [0.5, 2], each friction term x [0.5, 1.5], delay 0-2
samples, gauge scale x [0.95, 1.05]); :func:`uncertain_quantities` turns it into the table.
Every perturbation carries one key per quantity, named by its robot-file path (absolute value), beside
today's keys (``payload_mass_kg``, ``youngs_factor``, ``damping_factor``, ``friction_factor`` = the
viscous-friction factor, ``delay_samples``).

**Corners** (:func:`corner_perturbations`): the nominal point, then each uncertain quantity at each end
of its range, one at a time, the others nominal (``1 + 2 n`` points at most, not the ``2^n`` vertices).
Monte Carlo sample ``i`` draws from ``numpy.random.default_rng([seed, i])``, so a sample does not depend
on which worker runs it or on how many there are. A new uncertain quantity is one more entry of the
robot's ``uncertainty`` section.

Every limit of :func:`robustness_checks` comes from the requirements alone: the same number judges
every sample; nothing is scaled by the sample it judges. A relative damping floor is its own
requirement (``min_damping_ratio_relative``) with its own check.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .checks import Check, check_max, check_min, check_true

__all__ = ["Uncertain", "UNCERTAIN", "uncertain_quantities", "LEGACY_KEYS", "sample_perturbation", "corner_perturbations", "perturbed_robot",
           "structural_damping_floor", "aggregate", "robustness_checks", "TOLERANCES", "WORST",
           "CORNER_WORST"]

TOLERANCES = {"youngs_modulus": (0.95, 1.05), "damping": (0.5, 2.0), "friction": (0.5, 1.5),
              "delay_samples": 1}   # former fixed table (kept for callers); the robot's uncertainty rules

#: today's perturbation keys -> the robot-file path they come from (value: absolute, or factor "f")
LEGACY_KEYS = {"payload_mass_kg": ("payload.mass", "abs"), "youngs_factor": ("link.youngs_modulus", "f"),
               "damping_factor": ("link.damping_ratio", "f"), "friction_factor": ("joint.viscous_friction", "f"),
               "delay_samples": ("controller.delay_samples", "abs")}


@dataclass(frozen=True)
class Uncertain:
    """One uncertain quantity of the plant, from the robot's ``uncertainty`` section.

    Attributes
    ----------
    key : the robot-file path (``scenarios.robustness.samples[i].perturbation[key]``, absolute SI value).
    label : words for the report.
    nominal : robot -> nominal value. bounds : robot -> (low, high).
    draw : ``"uniform"``, ``"normal"`` or ``"log-uniform"`` (Monte Carlo distribution over the bounds).
    apply : (robot, value) -> perturbed robot.
    integer : whole numbers only (the delay in samples).
    """
    key: str
    label: str
    nominal: Callable
    bounds: Callable
    draw: str
    apply: Callable
    integer: bool = False


def uncertain_quantities(robot) -> tuple[Uncertain, ...]:
    """The table of uncertain quantities of ``robot`` (its ``uncertainty`` section or the defaults,
    fltune.uncertainty), in the Monte Carlo draw order."""
    from fltune.uncertainty import QUANTITIES, entries_of
    out = []
    for e in entries_of(robot):
        q = QUANTITIES[e.path]
        out.append(Uncertain(e.path, f"{q.label} ({q.unit})", lambda r, q=q: float(q.nominal(r)),
                             lambda r, e=e: e.bounds(r), e.distribution, q.apply, q.integer))
    return tuple(out) + tuple(UNCERTAIN)


#: extra quantities beside the robot's section (empty; tests and plug-ins may add entries)
UNCERTAIN: tuple[Uncertain, ...] = ()


def _nominal(robot, table=None) -> dict[str, float]:
    return {q.key: float(q.nominal(robot)) for q in (table or uncertain_quantities(robot))}


def _with_legacy(robot, values: dict[str, float]) -> dict[str, Any]:
    """Today's keys (payload_mass_kg, youngs_factor, damping_factor, friction_factor, delay_samples)
    from the path values; friction_factor is the viscous-friction factor (docs/verify.md)."""
    from fltune.uncertainty import QUANTITIES
    out: dict[str, Any] = {}
    for key, (path, how) in LEGACY_KEYS.items():
        n = float(QUANTITIES[path].nominal(robot))
        v = float(values.get(path, n))
        out[key] = (int(round(v)) if key == "delay_samples" else v) if how == "abs" else (v / n if n else 1.0)
    return out


def _point(robot, values: dict[str, float], head: dict) -> dict[str, Any]:
    return {**head, **_with_legacy(robot, values), **values}


def _draw(rng, q: Uncertain, lo: float, hi: float) -> float:
    if q.draw == "log-uniform" and lo > 0:
        v = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    elif q.draw == "normal":
        v = min(hi, max(lo, rng.normal(0.5 * (lo + hi), 0.25 * (hi - lo))))
    else:
        v = rng.uniform(lo, hi)
    return float(round(v)) if q.integer else float(v)


def sample_perturbation(robot, seed: int, index: int) -> dict[str, Any]:
    """Monte Carlo sample ``index`` (reproducible from ``(seed, index)`` alone)."""
    rng = np.random.default_rng([int(seed), int(index)])
    vals = {}
    for q in uncertain_quantities(robot):
        lo, hi = q.bounds(robot)
        vals[q.key] = _draw(rng, q, float(lo), float(hi))
    return _point(robot, vals, {"kind": "monte-carlo", "index": int(index)})


def corner_perturbations(robot) -> list[dict[str, Any]]:
    """The nominal point, then each uncertain quantity at each end of its range, one at a time.

    An end equal to the nominal value (e.g. a range starting at the nominal) adds no corner, so there
    are ``1 + 2 n`` corners for ``n`` quantities with both ends off nominal. ``corner`` names it:
    ``"nominal"`` or ``"<path>=min"`` / ``"<path>=max"``.
    """
    table = uncertain_quantities(robot)
    nom = _nominal(robot, table)
    out = [_point(robot, nom, {"kind": "corner", "index": 0, "corner": "nominal"})]
    for q in table:
        for end, v in zip(("min", "max"), q.bounds(robot)):
            if abs(float(v) - nom[q.key]) <= 1e-12 * max(1.0, abs(nom[q.key])):
                continue
            out.append(_point(robot, {**nom, q.key: float(v)},
                              {"kind": "corner", "index": len(out), "corner": f"{q.key}={end}"}))
    return out


def perturbed_robot(robot, pert: dict[str, Any]):
    """The robot with a perturbation applied (a new frozen Robot); missing keys stay nominal.

    Path keys (``joint.rotor_inertia``, ...) rule; today's keys (``payload_mass_kg``, ``youngs_factor``,
    ``damping_factor``, ``friction_factor``: viscous and Coulomb) apply where their path is absent.
    The delay and the gauge scale are not robot fields (the scenario and the model take them).
    """
    from fltune.uncertainty import QUANTITIES
    out = robot
    for key, (path, how) in LEGACY_KEYS.items():
        if key in pert and path not in pert and key != "delay_samples":
            v = float(pert[key])
            if how == "abs":
                out = QUANTITIES[path].apply(out, v)
            elif v != 1.0:
                n = float(QUANTITIES[path].nominal(out))
                out = QUANTITIES[path].apply(out, n * v)
                if key == "friction_factor" and "joint.coulomb_friction" not in pert:
                    out = QUANTITIES["joint.coulomb_friction"].apply(
                        out, QUANTITIES["joint.coulomb_friction"].nominal(out) * v)
    table = uncertain_quantities(robot)
    for q in table:
        if q.key in pert and pert[q.key] is not None:
            v = float(pert[q.key])
            if v != float(q.nominal(robot)) or q.key == "payload.mass":
                out = q.apply(out, v)
    keys = {q.key for q in table}
    for path, qq in QUANTITIES.items():     # path keys outside the robot's table (e.g. a sweep)
        if path in pert and pert[path] is not None and path not in keys:
            out = qq.apply(out, float(pert[path]))
    return out


def structural_damping_floor(robot) -> float:
    """Smallest positive structural damping ratio of the robot's link (1; 0 when none)."""
    zs = [float(z) for z in robot.link.damping_ratio if z > 0]
    return min(zs) if zs else 0.0


#: free-motion metric -> "max" | "min" (worst over every sample and corner)
WORST = {
    "tip_error_max_m": "max", "tip_error_max_m_nominal_payload": "max", "residual_vibration_strain": "max", "max_joint_velocity_rad_s": "max",
    "overshoot_rad": "max", "peak_torque_nm": "max", "final_error_rad": "max",
    "linear_min_damping_ratio": "min", "linear_min_damping_ratio_relative": "min",
    "linear_first_mode_damping_ratio": "min",
    "linear_spectral_radius": "max",
}
_WORST = WORST  # former name

#: scenario run at the corners -> {metric: "max" | "min"}
CORNER_WORST = {
    "collision": {"max_free_joint_velocity_rad_s": "max", "recovery_overshoot_rad": "max",
                  "peak_contact_force_n": "max", "contact_strain_max": "max"},
    "human_push": {"max_recovery_velocity_rad_s": "max", "recovery_overshoot_rad": "max",
                   "residual_vibration_strain": "max", "max_displacement_rad": "max"},
}


def aggregate(samples: list[dict], table: dict | None = None) -> dict[str, Any]:
    """Worst case of every metric of ``table`` over the samples, with the sample that gave it.

    ``all_finite`` (every run stayed finite) and, for the free-motion samples, ``all_linear_stable``.
    """
    table = WORST if table is None else table
    worst: dict[str, Any] = {}
    for key, how in table.items():
        vals = [(s["metrics"].get(key, math.nan), i) for i, s in enumerate(samples)]
        vals = [(v, i) for v, i in vals if v is not None and not math.isnan(v)]
        if not vals:
            continue
        v, i = (max if how == "max" else min)(vals)
        worst[key] = {"value": float(v), "sample": samples[i]["perturbation"]}
    worst["all_finite"] = all(s["metrics"].get("finite", False) for s in samples)
    if table is WORST:
        worst["all_linear_stable"] = all(s["metrics"].get("linear_stable", False) for s in samples)
    return worst


def _where(w: dict) -> str:
    p = w["sample"]
    return f"worst at {p.get('corner') or p['kind'] + ' #' + str(p['index'])}"


def robustness_checks(worst: dict, req, final_error_limit_rad: float, corners: dict | None = None,
                      **_ignored) -> list[Check]:
    """Worst-case checks over every sample and corner (docs/verify.md, "Requirements over the uncertainty").

    Parameters
    ----------
    worst : :func:`aggregate` of the free-motion samples (corners and Monte Carlo).
    req : :class:`fltune.stages.verify.requirements.Requirements`; every limit comes from it (and
        ``final_error_limit_rad``, a constant), never from a sample.
    final_error_limit_rad : joint error at the end that counts as converged, rad.
    corners : scenario -> :func:`aggregate` of the corner runs of that scenario (``collision``,
        ``human_push``), optional.

    A requirement marked ``nominal_only`` gives no check here (the report says so beside it).
    """
    out = [check_true("robustness.all_finite", worst.get("all_finite", False), "every sample's simulation "
                      "stayed finite", kind="restated"),
           check_true("robustness.linear_stable", worst.get("all_linear_stable", False),
                      "discrete closed loop of every perturbed plant (with the delay) inside the unit circle",
                      kind="linear")]
    vmax, vtol = req["max_joint_speed_rad_s"], req["velocity_tolerance"]
    speed_robust = req.robust("max_joint_speed_rad_s") and req.robust("velocity_tolerance")
    vt = vmax * (1.0 + vtol) if (vmax is not None and vtol is not None and speed_robust) else math.inf
    vdet = f"limit max_joint_speed_rad_s {vmax} rad/s x (1 + velocity_tolerance)"

    def add_max(name, w, key, limit, unit, detail, robust_key):
        if key in w and limit is not None and math.isfinite(limit) and req.robust(robust_key):
            out.append(check_max(name, w[key]["value"], limit, unit, f"{detail}; {_where(w[key])}"))
    add_max("robustness.max_joint_velocity_rad_s", worst, "max_joint_velocity_rad_s", vt, "rad/s",
            "free motion, every sample; " + vdet, "max_joint_speed_rad_s")
    add_max("robustness.residual_vibration_strain", worst, "residual_vibration_strain",
            req["residual_vibration_strain"], "1", "free motion, every sample", "residual_vibration_strain")
    if "final_error_rad" in worst:
        out.append(check_max("robustness.final_error_rad", worst["final_error_rad"]["value"],
                             final_error_limit_rad, "rad",
                             f"joint error at the end (converged); {_where(worst['final_error_rad'])}"))
    # an explicit robust_tip_error_m always applies; the derived one (= tip_error_m) unless nominal_only
    tip_explicit = req.sources.get("robust_tip_error_m") not in ("derived", "default")
    if "tip_error_max_m" in worst and req["robust_tip_error_m"] is not None \
            and (tip_explicit or req.robust("tip_error_m")):
        w = worst["tip_error_max_m"]
        out.append(check_max("robustness.tip_error_max_m", w["value"], req["robust_tip_error_m"], "m",
                             "free motion, every sample (requirement robust_tip_error_m, default "
                             f"tip_error_m); {_where(w)}"))
    if req.robust("min_damping_ratio") and "linear_min_damping_ratio" in worst and req["min_damping_ratio"] is not None:
        w = worst["linear_min_damping_ratio"]
        out.append(check_min("robustness.min_damping_ratio", w["value"], req["min_damping_ratio"], "1",
                             f"every closed-loop pole of every sample (with the delay), raw; {_where(w)}",
                             kind="linear"))
    if req.robust("min_damping_ratio_relative") and "linear_min_damping_ratio_relative" in worst \
            and req["min_damping_ratio_relative"] is not None:
        w = worst["linear_min_damping_ratio_relative"]
        out.append(check_min("robustness.min_damping_ratio_relative", w["value"],
                             req["min_damping_ratio_relative"], "1",
                             "min pole damping / smallest structural damping ratio of the same sample; "
                             + _where(w), kind="linear"))
    corners = corners or {}
    co = corners.get("collision")
    if co:
        add_max("robustness.collision.max_free_joint_velocity_rad_s", co, "max_free_joint_velocity_rad_s", vt,
                "rad/s", "collision at every corner, approach and recovery; " + vdet, "max_joint_speed_rad_s")
        add_max("robustness.collision.recovery_overshoot_rad", co, "recovery_overshoot_rad",
                req["recovery_overshoot_rad"], "rad", "collision at every corner, after the release",
                "recovery_overshoot_rad")
    hp = corners.get("human_push")
    if hp:
        add_max("robustness.human_push.max_recovery_velocity_rad_s", hp, "max_recovery_velocity_rad_s", vt,
                "rad/s", "human push at every corner, from the turning point; " + vdet, "max_joint_speed_rad_s")
        add_max("robustness.human_push.recovery_overshoot_rad", hp, "recovery_overshoot_rad",
                req["recovery_overshoot_rad"], "rad", "human push at every corner, after the large push",
                "recovery_overshoot_rad")
        add_max("robustness.human_push.residual_vibration_strain", hp, "residual_vibration_strain",
                req["residual_vibration_strain"], "1", "human push at every corner",
                "residual_vibration_strain")
    return out
