"""The paper's experiments (Sec. V, Figs. 4-7) as :class:`fltune.sim.Scenario` objects.

Each builder returns a :class:`ScenarioSpec`: the scenario, the controller runs to compare on it
(all from ONE :class:`~fltune.params.ControllerParams` through ``fltune.control.make_controller``; a run
may override shared fields, e.g. the collision torque limit, identically for every controller), and
the instants the metrics need (hold windows, release times). Geometry scales with the robot's joint
range and V so that any arm gets a meaningful test; the numbers for the paper recipe are given in
docs/verify.md. Nothing here looks at a simulation result: scenarios are fixed before anything runs.

Everything in a spec is picklable (references and push profiles are top-level dataclasses), so specs
travel to worker processes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "SmoothSteps", "HalfSine", "SineBurst", "Run", "ScenarioSpec", "SCENARIO_NAMES",
    "free_motion_spec", "collision_spec", "human_push_spec", "robustness_motion_spec",
    "size_large_push", "collision_windows", "COLLISION_WINDOW_DEFINITIONS",
]

SCENARIO_NAMES = ("free_motion", "collision", "human_push", "robustness")

#: damping ratio of the load cell + DAQ low-pass (bench-models.md, "Instruments")
LOAD_CELL_DAMPING_RATIO = 0.7

#: What each collision window is (copied into the report's scenario definitions).
COLLISION_WINDOW_DEFINITIONS = {
    "contact": "from the start of the first control period in which the contact force is > 0 at any "
               "RK4 sub-step to the end of the last such period before the release (bounces included)",
    "approach": "before the contact (the joint speed V governs)",
    "impact_transient": "the first impact_transient_s = 3 max(1/f_1, H) s of the contact",
    "quasi_static": "from the end of the impact transient to the end of the contact: quasi-static force "
                    "(impulse over the window / its length), static strain, joint angle reached",
    "springback": "the first springback_s = 1/(2 f_1) s after the release: the bent link relaxing "
                  "drives the joint (springback_max_joint_velocity_rad_s)",
    "recovery": "from the release to the end of the run (spring-back included); recovery_* metrics "
                "start at the largest error after the release",
    "load_cell": "contact force through a second-order low-pass at load_cell_bandwidth_hz "
                 "(damping load_cell_damping_ratio), integrated with the plant at every sub-step; "
                 "peak_contact_force_n is its peak, raw_peak_contact_force_n the unfiltered sub-step "
                 "peak, contact_impulse_n_s the integral of the force over the contact",
}


# --------------------------------------------------------------------------------------- references
@dataclass(frozen=True)
class SmoothSteps:
    """Step-like reference: holds joined by minimum-jerk (quintic) transitions.

    ``theta_d(t) = a_i + (b_i - a_i) s(u)``, ``s(u) = 10u^3 - 15u^4 + 6u^5``, ``u = (t - t_i)/D_i``;
    peak demanded speed of a transition ``1.875 |b_i - a_i| / D_i`` (rad/s).

    Attributes
    ----------
    theta0 : initial angle, rad. targets : angle after each transition, rad.
    starts : transition start times, s. durations : transition durations D_i, s.
    """
    theta0: float
    targets: tuple[float, ...]
    starts: tuple[float, ...]
    durations: tuple[float, ...]

    def sample(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        y = np.full(t.shape, float(self.theta0))
        a = float(self.theta0)
        for b, t0, d in zip(self.targets, self.starts, self.durations):
            u = np.clip((t - t0) / d, 0.0, 1.0)
            s = u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)
            y = np.where(t >= t0, a + (b - a) * s, y)
            a = float(b)
        return y

    def velocity(self, t) -> np.ndarray:
        """Desired velocity d theta_d / dt, rad/s (for plots and the demanded-speed figure)."""
        t = np.asarray(t, dtype=float)
        v = np.zeros(t.shape)
        a = float(self.theta0)
        for b, t0, d in zip(self.targets, self.starts, self.durations):
            u = (t - t0) / d
            inside = (u >= 0.0) & (u <= 1.0)
            ds = 30.0 * u ** 2 * (1.0 - u) ** 2 / d
            v = np.where(inside, (b - a) * ds, v)
            a = float(b)
        return v

    def __call__(self, t: float) -> float:
        return float(self.sample(np.array([t]))[0])

    def peak_speeds(self) -> tuple[float, ...]:
        """Peak demanded speed of each transition, rad/s."""
        a = [self.theta0, *self.targets[:-1]]
        return tuple(1.875 * abs(b - x) / d for x, b, d in zip(a, self.targets, self.durations))


@dataclass(frozen=True)
class HalfSine:
    """Push force profile ``F(t) = peak * sin(pi (t - t_on) / duration)`` on [t_on, t_on + duration], N."""
    peak_n: float
    t_on_s: float
    duration_s: float

    def __call__(self, t: float) -> float:
        u = (t - self.t_on_s) / self.duration_s
        return float(self.peak_n * math.sin(math.pi * u)) if 0.0 <= u <= 1.0 else 0.0


@dataclass(frozen=True)
class SineBurst:
    """Cyclic push ``F(t) = amplitude * sin(2 pi f (t - t_on))``, both directions, N (Fig. 7 region C)."""
    amplitude_n: float
    frequency_hz: float
    t_on_s: float

    def __call__(self, t: float) -> float:
        return float(self.amplitude_n * math.sin(2.0 * math.pi * self.frequency_hz * (t - self.t_on_s)))


# --------------------------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class Run:
    """One controller on a scenario: result key, fltune.control name, ControllerParams overrides."""
    key: str
    controller: str
    overrides: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class ScenarioSpec:
    """A scenario, the controllers to run on it and the instants its metrics need (``meta``)."""
    name: str
    scenario: Any                # fltune.sim.Scenario
    runs: tuple[Run, ...]
    meta: dict = field(default_factory=dict)


def _range(robot) -> tuple[float, float]:
    lo, hi = robot.joint.range_rad
    lo = max(float(lo), -math.pi)
    hi = min(float(hi), math.pi)
    return lo, hi


def _sim():
    from fltune import sim
    return sim


def bench_conditions(robot, scen, *, seed: int = 0):
    """A nominal scenario as on the bench: the recipe's computation delay
    (``controller.delay_samples``) and strain chain (noise, ADC step, anti-alias; fltune/sim/sensors.py)."""
    import dataclasses
    from fltune.sim.sensors import sensor_options
    chain = sensor_options(robot, seed=seed)      # only the strain-chain fields; the rest is kept
    sensors = dataclasses.replace(scen.sensors, strain_noise_std=chain.strain_noise_std,
                                  strain_quantum=chain.strain_quantum, anti_alias_hz=chain.anti_alias_hz,
                                  seed=chain.seed)
    return dataclasses.replace(scen, delay_samples=int(getattr(robot.controller, "delay_samples", 1)),
                               sensors=sensors)


def free_motion_spec(robot, params: dict, *, hold_s: float = 2.5, settle_s: float = 1.5,
                     speed_ratios=(0.6, 1.5, 2.0, 0.8), n_steps: int | None = None) -> ScenarioSpec:
    """Fig. 4-5: step-like trajectory through several angles, nominal payload.

    Targets (relative to the middle of the joint range c and its half-span h, amplitude
    ``A = min(0.8 rad, 0.5 h)``): ``c + A (0.5, -0.5, 1, 0)``. Transition ``i`` lasts
    ``D_i = 1.875 |delta_i| / (r_i V)``, so it demands ``r_i V`` at its peak: ``speed_ratios`` default
    (0.6, 1.5, 2.0, 0.8) -- two steps ask for more than V. Each transition is followed by a hold of
    ``hold_s``; metrics use the window ``[end of transition + settle_s, end of hold]``.
    Controllers: fl-vb-psmc, vb-psmc-no-deflection, vb-psmc (paper Fig. 4 a).
    """
    sim = _sim()
    lo, hi = _range(robot)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    amp = min(0.8, 0.5 * h)
    rel = (0.5, -0.5, 1.0, 0.0)
    ratios = tuple(speed_ratios)
    if n_steps is not None:
        rel, ratios = rel[:n_steps], ratios[:n_steps]
    v = float(params["vbpsmc"]["velocity_limit"])
    v_eff = v if math.isfinite(v) else float(robot.joint.max_speed_rad_s if math.isfinite(
        robot.joint.max_speed_rad_s) else 3.0)
    theta0 = c
    targets, starts, durs, holds = [], [], [], []
    t, prev = 0.5, theta0
    for r, ratio in zip(rel, ratios):
        b = c + amp * r
        d = max(0.05, 1.875 * abs(b - prev) / (ratio * v_eff))
        targets.append(b)
        starts.append(t)
        durs.append(d)
        holds.append((t + d, t + d + hold_s, b))
        t += d + hold_s
        prev = b
    ref = SmoothSteps(theta0, tuple(targets), tuple(starts), tuple(durs))
    scen = bench_conditions(robot, sim.Scenario(duration_s=t, reference=ref, initial_theta_rad=theta0,
                                                name="free_motion"))
    runs = (Run("fl-vb-psmc", "fl-vb-psmc"), Run("vb-psmc-no-deflection", "vb-psmc-no-deflection"),
            Run("vb-psmc", "vb-psmc"))
    steps = [{"t_start_s": t0, "t_end_move_s": h0, "t_end_hold_s": h1, "from_rad": a, "to_rad": b,
              "demanded_peak_rad_s": pk}
             for t0, (h0, h1, b), a, pk in zip(starts, holds, [theta0, *targets[:-1]], ref.peak_speeds())]
    meta = {"steps": steps, "settle_s": settle_s, "velocity_limit_rad_s": v,
            "demanded_peak_speeds_rad_s": list(ref.peak_speeds()), "theta0_rad": theta0}
    return ScenarioSpec("free_motion", scen, runs, meta)


def robustness_motion_spec(robot, params: dict, *, hold_s: float = 2.0, settle_s: float = 1.2,
                           delay_samples: int = 1) -> ScenarioSpec:
    """Short free-motion test for each robustness sample: two transitions of :func:`free_motion_spec`
    (one within V, one asking 1.5 V) with the one-sample computation delay; fl-vb-psmc only."""
    base = free_motion_spec(robot, params, hold_s=hold_s, settle_s=settle_s, speed_ratios=(0.6, 1.5),
                            n_steps=2)
    import dataclasses
    scen = dataclasses.replace(base.scenario, delay_samples=int(delay_samples), name="robustness")
    return ScenarioSpec("robustness", scen, (Run("fl-vb-psmc", "fl-vb-psmc"),), base.meta)


def _first_mode_hz(robot, params: dict) -> float:
    """Frequency of the link's first flexible mode (Hz), from the parameter set's model."""
    try:
        return float(params["model"]["modes"][0]["frequency_hz"])
    except (KeyError, IndexError, TypeError, ValueError):
        from fltune.model import build_model
        return float(build_model(robot, n_modes=1).basis[0].omega_rad_s / (2.0 * math.pi))


def collision_windows(first_mode_hz: float, time_constant_s: float) -> dict:
    """Physics-defined windows of the collision scenario (s), fixed before any simulation.

    ``impact_transient_s = 3 max(1/f_1, H)``: the impact excites the link's modes (with the tip held by
    the load cell they are stiffer than the free first mode, so this covers at least 3 of their periods)
    and the proxy's sliding-mode dynamics (time constant H, eq. 10) settle the controller against the
    obstacle; the quasi-static force and strain are means from there to the end of the contact.
    ``springback_s = 1/(2 f_1)``: after the release the bent link relaxes through its undeflected shape
    within half a period of its first mode; the joint speed in that window is the spring-back.
    """
    t1 = 1.0 / float(first_mode_hz)
    h = float(time_constant_s) if math.isfinite(float(time_constant_s)) else 0.0
    return {"impact_transient_s": 3.0 * max(t1, h), "springback_s": 0.5 * t1}


def collision_spec(robot, params: dict, *, torque_limit_nm: float, high_velocity_rad_s: float,
                   contact_s: float = 3.0, recovery_s: float = 3.5,
                   load_cell_bandwidth_hz: float = 30.0) -> ScenarioSpec:
    """Fig. 6: the tip hits a load cell during a fast move; the obstacle is removed after ``contact_s``.

    Move from ``c - 0.3 h`` to ``c + 0.45 h`` (c, h: middle and half-span of the joint range) as a
    0.1 s minimum-jerk transition (a near-step: every controller is torque- or velocity-limited), the
    load cell (default stiffness of fltune.sim) at the tip at 60 % of the way. Obstacle present from
    t = 0 to the release at ``0.5 + contact_s``; then ``recovery_s`` of free recovery to the target.
    Every controller gets the same torque limit ``torque_limit_nm`` (paper: 2 N m). Controllers:
    fl-vb-psmc at the design V and at ``high_velocity_rad_s``, psmc, pd-sat. The contact force is read
    through the load cell + DAQ low-pass at ``load_cell_bandwidth_hz`` (damping 0.7); the windows the
    metrics use are :func:`collision_windows` (in ``meta``).
    """
    sim = _sim()
    lo, hi = _range(robot)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    th0, th1 = c - 0.3 * h, c + 0.45 * h
    th_obs = th0 + 0.6 * (th1 - th0)
    t_move = 0.5
    t_release = t_move + contact_s
    ref = SmoothSteps(th0, (th1,), (t_move,), (0.1,))
    L = robot.link.length_m
    obs = sim.Obstacle(angle_rad=th_obs, position_m=L, t_on_s=0.0, t_off_s=t_release)
    sensors = sim.SensorOptions(load_cell_bandwidth_hz=float(load_cell_bandwidth_hz),
                                load_cell_damping_ratio=LOAD_CELL_DAMPING_RATIO)
    scen = sim.Scenario(duration_s=t_release + recovery_s, reference=ref, obstacles=(obs,),
                        initial_theta_rad=th0, name="collision", sensors=sensors)
    scen = bench_conditions(robot, scen)   # issue 12: recipe delay + strain chain (keeps the load cell)
    f1 = _first_mode_hz(robot, params)
    windows = collision_windows(f1, float(params["vbpsmc"]["time_constant"]))
    F = ("torque_limit_nm", float(torque_limit_nm))
    runs = (Run("fl-vb-psmc", "fl-vb-psmc", (F,)),
            Run("fl-vb-psmc-high-v", "fl-vb-psmc", (F, ("velocity_limit_rad_s", float(high_velocity_rad_s)))),
            Run("psmc", "psmc", (F,)),
            Run("pd-sat", "pd-sat", (F,)))
    meta = {"t_move_s": t_move, "t_release_s": t_release, "target_rad": th1, "obstacle_rad": th_obs,
            "theta0_rad": th0, "torque_limit_nm": float(torque_limit_nm),
            "velocity_limit_rad_s": float(params["vbpsmc"]["velocity_limit"]),
            "high_velocity_rad_s": float(high_velocity_rad_s),
            "load_cell_bandwidth_hz": float(load_cell_bandwidth_hz),
            "load_cell_damping_ratio": LOAD_CELL_DAMPING_RATIO, "first_mode_hz": f1, **windows,
            "windows": COLLISION_WINDOW_DEFINITIONS}
    return ScenarioSpec("collision", scen, runs, meta)


def size_large_push(inertia_kg_m2: float, torque_limit_nm: float, position_m: float,
                    displacement_rad: float, *, peak_factor: float = 1.5) -> tuple[float, float]:
    """Half-sine push (peak, duration) that displaces a rigid arm held by a saturated controller.

    Rigid model: ``J theta'' = P(t) x - F sgn(theta')`` while moving (the controller saturated at its
    limit F opposes, gravity compensated), ``P(t) = P0 sin(pi t / D)``, ``P0 = peak_factor F / x``. The
    duration D is found by bisection so that the turning point lies ``displacement_rad`` away. This
    only sizes the scenario (before any simulation); the nonlinear simulation then shows what the
    flexible arm does.

    Returns
    -------
    (peak force P0 in N, duration D in s)
    """
    J, F, x = float(inertia_kg_m2), float(torque_limit_nm), float(position_m)
    p0 = peak_factor * F / x

    def travel(d: float) -> float:
        n = 4000
        dt = 4.0 * d / n
        th = om = 0.0
        for k in range(n):
            tk = k * dt
            push = p0 * x * math.sin(math.pi * tk / d) if tk <= d else 0.0
            if om > 0.0 or push > F:
                om += dt * (push - F) / J
                th += dt * om
                if om <= 0.0 and tk > d:
                    break
            if om < 0.0:
                om = 0.0
        return th

    a, b = 1e-3, 0.05
    while travel(b) < displacement_rad and b < 50.0:
        b *= 2.0
    for _ in range(50):
        m = 0.5 * (a + b)
        if travel(m) < displacement_rad:
            a = m
        else:
            b = m
    return p0, 0.5 * (a + b)


def human_push_spec(robot, params: dict, inertia_kg_m2: float, *, seed: int = 0,
                    displacement_rad: float = 2.5, recovery_s: float = 5.0,
                    settle_s: float = 1.5) -> ScenarioSpec:
    """Fig. 7: pushes at seeded random positions along the link, one large, then a cyclic push at the tip.

    Reference held at ``lo + 0.15 (hi - lo)`` of the joint range (the arm low, room to push it up).
    Two moderate half-sine pushes (peak torque 0.5 F at the push point, 0.6 s) at positions drawn
    uniformly in [0.3 L, 0.9 L] from ``numpy.random.default_rng(seed)``; then the large push at a drawn
    position in [0.7 L, L], sized by :func:`size_large_push` to displace the arm by
    ``min(displacement_rad, 0.85 (hi - theta_ref))`` (the paper reached 144 deg = 2.51 rad), released,
    ``recovery_s`` of recovery; finally a 1 Hz cyclic push at the tip (peak torque 0.5 F, 3 s) and 3 s
    of rest. Residual vibration is measured from 1.5 s (``settle_s``, as in free motion) after each
    release. Controllers: fl-vb-psmc and pd-sat.
    """
    sim = _sim()
    lo, hi = _range(robot)
    L = robot.link.length_m
    F = float(params["vbpsmc"]["torque_limit"])
    if not math.isfinite(F):
        F = float(robot.joint.peak_torque_nm)
    rng = np.random.default_rng(seed)
    th_ref = lo + 0.15 * (hi - lo)
    x1, x2 = rng.uniform(0.3 * L, 0.9 * L, size=2)
    x3 = float(rng.uniform(0.7 * L, L))
    disp = min(displacement_rad, 0.85 * (hi - th_ref))
    p0, d_big = size_large_push(inertia_kg_m2, F, x3, disp)
    pushes = []
    t = 0.5
    for x in (x1, x2):
        pushes.append(sim.Push(float(x), t, t + 0.6, HalfSine(0.5 * F / float(x), t, 0.6)))
        t += 2.0
    t_big = t
    pushes.append(sim.Push(x3, t_big, t_big + d_big, HalfSine(p0, t_big, d_big)))
    t_release = t_big + d_big
    t_cyc = t_release + recovery_s
    pushes.append(sim.Push(L, t_cyc, t_cyc + 3.0, SineBurst(0.5 * F / L, 1.0, t_cyc)))
    duration = t_cyc + 3.0 + settle_s + 1.5
    scen = bench_conditions(robot, sim.Scenario(duration_s=duration, reference=float(th_ref),
                                                pushes=tuple(pushes), initial_theta_rad=float(th_ref),
                                                name="human_push"), seed=seed)
    runs = (Run("fl-vb-psmc", "fl-vb-psmc"), Run("pd-sat", "pd-sat"))
    meta = {"theta_ref_rad": float(th_ref), "push_positions_m": [float(x1), float(x2), x3, L],
            "large_push": {"position_m": x3, "peak_n": p0, "duration_s": d_big, "t_on_s": t_big,
                           "t_release_s": t_release, "design_displacement_rad": disp},
            "small_pushes_t_s": [[0.5, 1.1], [2.5, 3.1]], "cyclic_t_s": [t_cyc, t_cyc + 3.0],
            "vibration_window_s": [t_release + settle_s, t_cyc], "settle_s": settle_s,
            "seed": int(seed),
            "velocity_limit_rad_s": float(params["vbpsmc"]["velocity_limit"])}
    return ScenarioSpec("human_push", scen, runs, meta)
