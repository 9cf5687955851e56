"""Robustness: perturbed plants against the nominal controller, Monte Carlo and payload corners.

Each sample is a perturbed :class:`~fltune.robot.Robot` (``dataclasses.replace``) rebuilt into a model
with :func:`fltune.model.build_model` (same number of modes); the controller keeps the nominal
parameters. Tolerances (docs/verify.md):

- payload mass uniform over ``payload.mass_range`` (the nominal mass when no range is given);
- Young's modulus x U(0.95, 1.05);
- modal damping ratios x log-uniform(0.5, 2);
- joint viscous and Coulomb friction x U(0.5, 1.5);
- a one-sample computation delay in every robustness run (the conservative end).

Sample ``i`` draws from ``numpy.random.default_rng([seed, i])``, so a sample does not depend on which
worker runs it or on how many there are: results are identical with 1 or 2 jobs. Without Monte Carlo
(N = 0) the payload corners (nominal, min, max of the range) with nominal tolerances are run.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .checks import Check, check_max, check_min, check_true

__all__ = ["sample_perturbation", "corner_perturbations", "perturbed_robot", "aggregate", "robustness_checks",
           "TOLERANCES"]

TOLERANCES = {"youngs_modulus": (0.95, 1.05), "damping": (0.5, 2.0), "friction": (0.5, 1.5),
              "delay_samples": 1}


def _mass_range(robot) -> tuple[float, float]:
    r = robot.payload.mass_range_kg
    m = float(robot.payload.mass_kg)
    return (float(r[0]), float(r[1])) if r else (m, m)


def sample_perturbation(robot, seed: int, index: int) -> dict[str, Any]:
    """Monte Carlo sample ``index`` (reproducible from ``(seed, index)`` alone)."""
    rng = np.random.default_rng([int(seed), int(index)])
    lo, hi = _mass_range(robot)
    e_lo, e_hi = TOLERANCES["youngs_modulus"]
    d_lo, d_hi = TOLERANCES["damping"]
    f_lo, f_hi = TOLERANCES["friction"]
    return {"kind": "monte-carlo", "index": int(index),
            "payload_mass_kg": float(rng.uniform(lo, hi)),
            "youngs_factor": float(rng.uniform(e_lo, e_hi)),
            "damping_factor": float(math.exp(rng.uniform(math.log(d_lo), math.log(d_hi)))),
            "friction_factor": float(rng.uniform(f_lo, f_hi)),
            "delay_samples": int(TOLERANCES["delay_samples"])}


def corner_perturbations(robot) -> list[dict[str, Any]]:
    """Payload corners (nominal, range min, range max) with nominal tolerances and the delay."""
    from .linear_checks import payload_masses
    return [{"kind": "payload-corner", "index": i, "payload_mass_kg": m, "youngs_factor": 1.0,
             "damping_factor": 1.0, "friction_factor": 1.0,
             "delay_samples": int(TOLERANCES["delay_samples"])}
            for i, m in enumerate(payload_masses(robot))]


def perturbed_robot(robot, pert: dict[str, Any]):
    """The robot with a perturbation applied (a new frozen Robot)."""
    link = dataclasses.replace(
        robot.link, youngs_modulus_pa=robot.link.youngs_modulus_pa * pert["youngs_factor"],
        damping_ratio=tuple(z * pert["damping_factor"] for z in robot.link.damping_ratio))
    joint = dataclasses.replace(
        robot.joint,
        viscous_friction_nm_s_rad=robot.joint.viscous_friction_nm_s_rad * pert["friction_factor"],
        coulomb_friction_nm=robot.joint.coulomb_friction_nm * pert["friction_factor"])
    payload = dataclasses.replace(robot.payload, mass_kg=float(pert["payload_mass_kg"]))
    return dataclasses.replace(robot, link=link, joint=joint, payload=payload)


_WORST = {  # metric -> "max" | "min"
    "tip_error_max_m": "max", "residual_vibration_strain": "max", "max_joint_velocity_rad_s": "max",
    "overshoot_rad": "max", "peak_torque_nm": "max", "final_error_rad": "max",
    "linear_min_damping_ratio": "min", "linear_min_damping_ratio_normalised": "min",
    "linear_first_mode_damping_ratio": "min",
    "linear_spectral_radius": "max",
}


def aggregate(samples: list[dict]) -> dict[str, Any]:
    """Worst case of every metric over the samples, with the index of the sample that gave it."""
    worst: dict[str, Any] = {}
    for key, how in _WORST.items():
        vals = [(s["metrics"].get(key, math.nan), i) for i, s in enumerate(samples)]
        vals = [(v, i) for v, i in vals if v is not None and not math.isnan(v)]
        if not vals:
            continue
        v, i = (max if how == "max" else min)(vals)
        worst[key] = {"value": float(v), "sample": samples[i]["perturbation"]}
    worst["all_finite"] = all(s["metrics"].get("finite", False) for s in samples)
    worst["all_linear_stable"] = all(s["metrics"].get("linear_stable", False) for s in samples)
    return worst


def robustness_checks(worst: dict, req, velocity_limit: float, final_error_limit_rad: float,
                      damping_normalised: bool = True) -> list[Check]:
    """Worst-case checks (docs/verify.md, "robustness").

    With ``damping_normalised`` (the derived ``min_damping_ratio``: half the structural damping), each
    sample's smallest pole damping is divided by its damping factor before the comparison, so that a
    plant with half the structural damping is held to half the floor.
    """
    out = [check_true("robustness.all_finite", worst.get("all_finite", False), "every sample's simulation "
                      "stayed finite"),
           check_true("robustness.linear_stable", worst.get("all_linear_stable", False),
                      "discrete closed loop of every perturbed plant (with the delay) inside the unit circle")]
    vt = velocity_limit * (1.0 + req["velocity_tolerance"]) if req["velocity_tolerance"] is not None else math.inf
    if "max_joint_velocity_rad_s" in worst and math.isfinite(vt):
        out.append(check_max("robustness.max_joint_velocity_rad_s", worst["max_joint_velocity_rad_s"]["value"],
                             vt, "rad/s", "worst sample; limit V (1 + velocity_tolerance)"))
    if "residual_vibration_strain" in worst and req["residual_vibration_strain"] is not None:
        out.append(check_max("robustness.residual_vibration_strain", worst["residual_vibration_strain"]["value"],
                             req["residual_vibration_strain"], "1", "worst sample"))
    if "final_error_rad" in worst:
        out.append(check_max("robustness.final_error_rad", worst["final_error_rad"]["value"],
                             final_error_limit_rad, "rad", "joint error at the end (converged)"))
    key = "linear_min_damping_ratio_normalised" if damping_normalised else "linear_min_damping_ratio"
    if key in worst and req["min_damping_ratio"] is not None:
        out.append(check_min("robustness.min_damping_ratio", worst[key]["value"], req["min_damping_ratio"], "1",
                             "every closed-loop pole, worst sample" + (
                                 ", divided by the sample's damping factor" if damping_normalised else "")))
    if req["robust_tip_error_m"] is not None and "tip_error_max_m" in worst:
        out.append(check_max("robustness.tip_error_max_m", worst["tip_error_max_m"]["value"],
                             req["robust_tip_error_m"], "m", "worst sample"))
    return out
