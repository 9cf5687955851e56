"""Simulation scenarios: reference trajectory, obstacles, pushes, sensor options.

Plain dataclasses (the ``fltune.sim`` contract) plus :func:`sample_scenario`, which turns a scenario
into per-control-sample arrays shared by the reference loop and the compiled fast path, so both see
bit-identical inputs.

Conventions: time in s, angles in rad (polar angle from the horizontal, counter-clockwise positive),
positions along the link in m from the hub, forces in N normal to the link (positive towards
increasing theta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from fltune.errors import InputError

__all__ = [
    "Scenario", "Obstacle", "Push", "SensorOptions", "SampledScenario", "sample_scenario",
    "DEFAULT_CONTACT_STIFFNESS_N_M", "DEFAULT_CONTACT_DAMPING_N_S_M",
]

#: Default obstacle stiffness: a small S-beam load cell (50 N full scale, ~0.25 mm full-scale
#: deflection) is ~2e5 N/m; the paper's collision test hits a load cell with the tip.
DEFAULT_CONTACT_STIFFNESS_N_M = 2.0e5
#: Default obstacle damping: 100 N s/m, a contact damping ratio of ~0.5 for ~0.05 kg effective tip mass
#: on 2e5 N/m (2*0.5*sqrt(2e5*0.05) = 100): an impact rebounds little, as on a mounted load cell.
DEFAULT_CONTACT_DAMPING_N_S_M = 100.0


@dataclass(frozen=True)
class Obstacle:
    """Unilateral compliant stop at polar angle ``angle_rad`` touching the link at ``position_m``.

    Present for ``t_on_s <= t < t_off_s`` (evaluated at the control instants). It blocks motion towards
    increasing angle when it lies ahead of the link (at ``position_m``) at the instant it is placed,
    and towards decreasing angle otherwise. Penalty force ``F = max(0, k*pen + c*pen_rate)`` when
    ``pen > 0``, else 0 (never pulling).
    """
    angle_rad: float
    position_m: float
    t_on_s: float = 0.0
    t_off_s: float = math.inf
    stiffness_n_m: float | None = None
    damping_n_s_m: float | None = None

    @property
    def stiffness(self) -> float:
        return DEFAULT_CONTACT_STIFFNESS_N_M if self.stiffness_n_m is None else float(self.stiffness_n_m)

    @property
    def damping(self) -> float:
        return DEFAULT_CONTACT_DAMPING_N_S_M if self.damping_n_s_m is None else float(self.damping_n_s_m)


@dataclass(frozen=True)
class Push:
    """Prescribed force normal to the link at ``position_m`` (a human push), on in [t_on_s, t_off_s).

    ``force_n`` is a number (N) or a callable ``t -> N``; positive towards increasing theta. The force
    is sampled at the control instants and held over each control period.
    """
    position_m: float
    t_on_s: float
    t_off_s: float
    force_n: float | Callable[[float], float]


@dataclass(frozen=True)
class SensorOptions:
    """Sensor imperfections. ``quantise_encoder`` uses ``robot.joint.encoder_resolution_rad``.

    Measured strain = quantise(strain_true + strain_bias + N(0, strain_noise_std)), quantised to
    ``strain_quantum`` (0: none); noise from ``numpy.random.default_rng(seed)``.

    The load cell and its DAQ (what a bench records of the contact force) are a second-order low-pass
    with natural frequency ``2 pi load_cell_bandwidth_hz`` and damping ``load_cell_damping_ratio``
    (bench-models.md, "Instruments": DAQ chains filter at 10-100 Hz, zeta ~ 0.7), integrated with the
    plant at every sub-step (``SimResult.contact_force_filtered``).
    """
    quantise_encoder: bool = True
    strain_noise_std: float = 0.0
    strain_bias: float = 0.0
    strain_quantum: float = 0.0
    seed: int = 0
    load_cell_bandwidth_hz: float = 30.0
    load_cell_damping_ratio: float = 0.7
    #: first-order analogue low-pass of the strain signal before sampling, Hz (0: none); integrated
    #: with the plant at its sub-steps (fltune.sim.effects, "anti_alias")
    anti_alias_hz: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment.

    ``reference`` is a callable ``t -> theta_d`` (rad) or an object with ``.sample(t_array)``, sampled at
    the control instants ``t_k = k/f_s``, ``k = 0..N`` with ``N = round(duration_s*f_s)``.
    ``initial_eta`` = "static" starts the link at its static gravity deflection at
    ``initial_theta_rad`` (no start-up ringing), "zero" undeflected, or an explicit sequence.
    """
    duration_s: float
    reference: Any
    obstacles: tuple[Obstacle, ...] = ()
    pushes: tuple[Push, ...] = ()
    sensors: SensorOptions = field(default_factory=SensorOptions)
    initial_theta_rad: float = 0.0
    delay_samples: int = 0
    name: str = ""
    initial_eta: Any = "static"
    initial_theta_dot_rad_s: float = 0.0
    #: bench effects of the plant (fltune.sim.effects): "robot" = every effect the robot file
    #: describes (actuator envelope, current loop, Stribeck, end stops, backlash), "ideal" = none
    #: (today's ideal motor), or a PlantEffects (that subset of the robot's)
    plant_effects: Any = "robot"


@dataclass(frozen=True)
class SampledScenario:
    """Per-sample inputs on the control grid (arrays of length N+1)."""
    t: np.ndarray                   # (N+1,)
    theta_d: np.ndarray             # (N+1,)
    obstacle_active: np.ndarray     # (N+1, n_obs) 0/1
    push_force: np.ndarray          # (N+1, n_push) N, 0 when off
    strain_noise: np.ndarray        # (N+1,) noise + bias (before quantisation)
    sample_period_s: float


def _validate(scenario: Scenario, link_length_m: float) -> None:
    src = scenario.name or "<scenario>"
    if not (np.isfinite(scenario.duration_s) and scenario.duration_s > 0):
        raise InputError(f"must be a positive duration in s, got {scenario.duration_s!r}",
                         field="duration_s", source=src)
    if int(scenario.delay_samples) != scenario.delay_samples or scenario.delay_samples < 0:
        raise InputError(f"must be a non-negative integer, got {scenario.delay_samples!r}",
                         field="delay_samples", source=src)
    for i, ob in enumerate(scenario.obstacles):
        if not (0.0 < ob.position_m <= link_length_m * (1 + 1e-12)):
            raise InputError(f"must lie on the link (0, {link_length_m}] m, got {ob.position_m!r}",
                             field=f"obstacles[{i}].position_m", source=src)
        if ob.stiffness < 0 or ob.damping < 0:
            raise InputError("stiffness and damping must be >= 0", field=f"obstacles[{i}]", source=src)
    for i, pu in enumerate(scenario.pushes):
        if not (0.0 <= pu.position_m <= link_length_m * (1 + 1e-12)):
            raise InputError(f"must lie on the link [0, {link_length_m}] m, got {pu.position_m!r}",
                             field=f"pushes[{i}].position_m", source=src)
    s = scenario.sensors
    if s.strain_noise_std < 0 or s.strain_quantum < 0:
        raise InputError("strain_noise_std and strain_quantum must be >= 0", field="sensors", source=src)
    for name in ("load_cell_bandwidth_hz", "load_cell_damping_ratio"):
        v = getattr(s, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"must be a finite positive number, got {v!r}", field=f"sensors.{name}",
                             source=src)


def _sample_reference(reference, t: np.ndarray) -> np.ndarray:
    if hasattr(reference, "sample"):
        out = np.asarray(reference.sample(t), dtype=float).reshape(-1)
    elif callable(reference):
        out = np.array([float(reference(float(tk))) for tk in t])
    else:  # a constant
        out = np.full(t.shape, float(reference))
    if out.shape != t.shape:
        raise InputError(f"reference returned {out.shape[0]} samples for {t.shape[0]} instants",
                         field="reference")
    return out


def sample_scenario(scenario: Scenario, sample_rate_hz: float, link_length_m: float) -> SampledScenario:
    """Evaluate a scenario on the control grid.

    Parameters
    ----------
    scenario : Scenario
    sample_rate_hz : float
        Control rate f_s, Hz.
    link_length_m : float
        For validating positions along the link, m.
    """
    _validate(scenario, link_length_m)
    T = 1.0 / float(sample_rate_hz)
    n = int(round(scenario.duration_s * sample_rate_hz))
    t = np.arange(n + 1) * T
    theta_d = _sample_reference(scenario.reference, t)
    act = np.zeros((n + 1, len(scenario.obstacles)))
    for i, ob in enumerate(scenario.obstacles):
        act[:, i] = (t >= ob.t_on_s) & (t < ob.t_off_s)
    pf = np.zeros((n + 1, len(scenario.pushes)))
    for i, pu in enumerate(scenario.pushes):
        on = (t >= pu.t_on_s) & (t < pu.t_off_s)
        if callable(pu.force_n):
            vals = np.array([float(pu.force_n(float(tk))) if o else 0.0 for tk, o in zip(t, on)])
        else:
            vals = np.where(on, float(pu.force_n), 0.0)
        pf[:, i] = vals
    s = scenario.sensors
    noise = np.full(n + 1, float(s.strain_bias))
    if s.strain_noise_std > 0:
        noise = noise + np.random.default_rng(s.seed).normal(0.0, s.strain_noise_std, n + 1)
    return SampledScenario(t=t, theta_d=theta_d, obstacle_active=act, push_force=pf,
                           strain_noise=noise, sample_period_s=T)
