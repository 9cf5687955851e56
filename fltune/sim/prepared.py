"""Prepared data shared by every closed-loop path (reference, fast, compiled; docs/simulator.md).

:func:`prepare` turns (model, controller, scenario) into the numbers every loop integrates: plant and
environment parameter vectors, sampled inputs, the CasADi plant functions for the free and the
contact step, the initial state and the sensor constants. :func:`near_contact` is the rule choosing
the step; :func:`post_outputs` and :func:`result` assemble a :class:`SimResult` from a recorded run.
The loops themselves live side by side in ``reference.py``, ``fast.py`` and ``compiled.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fltune.errors import InputError

from .results import SimResult
from .scenario import Scenario, sample_scenario

__all__ = ["prepare", "Prepared", "loop_structure_key", "quantise", "near_contact", "post_outputs", "result",
           "initial_state", "controller_sample_rate", "FREE_OMEGA_H", "NEAR_PERIODS", "NEAR_MARGIN_M"]


def _dot(a, b) -> float:
    """Left-to-right dot product, the evaluation order of CasADi's ``dot`` (bitwise-equal paths)."""
    acc = float(a[0]) * float(b[0])
    for i in range(1, len(a)):
        acc = acc + float(a[i]) * float(b[i])
    return acc


def quantise(x, quantum: float):
    """Round to the nearest multiple of ``quantum`` (half up); identity for quantum <= 0."""
    if not quantum or quantum <= 0:
        return x
    return quantum * np.floor(np.asarray(x) / quantum + 0.5)


def controller_sample_rate(controller, model) -> float:
    for obj in (controller, getattr(controller, "params", None)):
        fs = getattr(obj, "sample_rate_hz", None)
        if fs:
            return float(fs)
    return float(model.robot.controller.sample_rate_hz)


@dataclass
class Prepared:
    """Everything both simulation paths share (numeric constants, sampled inputs, plant functions)."""
    pp: object
    pvec: np.ndarray
    evec: np.ndarray
    sampled: object
    plant: object
    x0: np.ndarray
    enc_res: float
    strain_quantum: float
    delay: int
    substeps: int
    substeps_free: int
    plant_free: object
    n_obs: int
    n_push: int
    x0a: np.ndarray | None = None     # x0 with the load-cell states (zero) appended; see Plant
    enc_index: int = 0           # state the encoder reads (motor side with backlash)
    aa_index: int = 0            # state of the anti-aliased strain (0: none, the modal strain)
    integrator: str = "etd"      # fltune.sim.dynamics.INTEGRATORS


def loop_structure_key(prep: Prepared, mirror) -> tuple:
    """What a closed-loop sample function built from ``prep`` and ``mirror`` depends on, beside its
    inputs (:func:`fltune.sim.fast.sample_function`): the cache key of the compiled and fast loops.

    Both plants' own cache keys (sub-steps, RK4 pieces, effects, the integrator), the delay, the encoder
    and strain states, the vector sizes and the controller's structure. A key that left out one of
    them (the free plant's RK4 pieces, before) let a loop built for one plant run another in the same
    process, so a result depended on what the process had simulated before."""
    return (prep.plant.cache_key, prep.plant_free.cache_key, int(prep.delay), int(prep.enc_index),
            int(prep.aa_index), int(prep.pvec.size), int(prep.evec.size), mirror.structure)


def initial_state(pp, scenario: Scenario) -> np.ndarray:
    n = pp.n
    th0 = float(scenario.initial_theta_rad)
    ie = scenario.initial_eta
    if isinstance(ie, str):
        if ie == "static":
            eta0 = -math.cos(th0) * pp.k_g / pp.omega2
        elif ie == "zero":
            eta0 = np.zeros(n)
        else:
            raise InputError(f"must be 'static', 'zero' or a sequence of {n} numbers, got {ie!r}",
                             field="initial_eta", source=scenario.name or "<scenario>")
    else:
        eta0 = np.asarray(ie, dtype=float).reshape(-1)
        if eta0.size != n:
            raise InputError(f"needs {n} values, got {eta0.size}", field="initial_eta",
                             source=scenario.name or "<scenario>")
    ef = getattr(pp, "effects", None)
    x0 = np.zeros(2 * (n + 1) + (ef.n_extra_states if ef is not None else 0))
    x0[0] = th0
    x0[1:n + 1] = eta0
    x0[n + 1] = float(scenario.initial_theta_dot_rad_s)
    if ef is not None and ef.any:
        i = 2 * (n + 1) + int(ef.current_loop)   # tau_m starts at 0 (drive just enabled)
        if ef.backlash:                          # motor centred in the dead zone, same speed
            x0[i], x0[i + 1] = x0[0], x0[n + 1]
            i += 2
        if ef.anti_alias:                        # filter settled on the initial strain
            x0[i] = _dot(pp.strain, x0[1:n + 1])
    return x0


#: omega_max*h of the free-motion step (the contact step uses 0.2 with the contact springs included).
FREE_OMEGA_H = 0.1
#: Contact look-ahead: an obstacle is "within reach" when side*s + NEAR_PERIODS*T*|s_dot| + NEAR_MARGIN_M > 0.
NEAR_PERIODS = 3.0
NEAR_MARGIN_M = 1e-3


def near_contact(x, n, on, side, geo, T) -> bool:
    """True when an active obstacle may be touched within the coming period (selects the fine step)."""
    for i, (xc, alpha, phic) in enumerate(geo):
        if on[i] > 0:
            s = xc * x[0] + _dot(phic, x[1:n + 1]) - xc * alpha
            sd = xc * x[n + 1] + _dot(phic, x[n + 2:])
            if side[i] * s + (NEAR_PERIODS * T) * abs(sd) + NEAR_MARGIN_M > 0:
                return True
    return False


def prepare(model, controller, scenario: Scenario, *, substeps=None,
            friction_velocity_rad_s: float | None = None, integrator: str = "etd") -> Prepared:
    """The numbers every loop integrates. ``integrator``: "etd" (exponential, default) or "rk4"
    (fltune.sim.dynamics.INTEGRATORS); ``substeps`` as in :func:`fltune.sim.simulate`."""
    from .dynamics import (INTEGRATORS, build_plant, default_substeps, env_params,
                           etd_contact_substeps, etd_substeps, plant_params)
    if integrator not in INTEGRATORS:
        raise InputError(f"must be one of {', '.join(INTEGRATORS)}, got {integrator!r}",
                         field="integrator")
    fs = controller_sample_rate(controller, model)
    T = 1.0 / fs
    from .effects import resolve_effects
    effects = resolve_effects(model.robot, getattr(scenario, "plant_effects", "robot"), scenario.sensors)
    if effects.backlash:
        # the gear spring and its dead zone are not in the exponential step's linear part, and the hub
        # side's effective inertia (the Schur complement of the mode block) makes the gear far stiffer
        # than the remainder's step allows: a plant with backlash is integrated by RK4 (review F1)
        integrator = "rk4"
    pp = plant_params(model, friction_velocity_rad_s, effects,
                      float(getattr(scenario.sensors, "anti_alias_hz", 0.0) or 0.0))
    lc = (2.0 * math.pi * float(scenario.sensors.load_cell_bandwidth_hz),
          float(scenario.sensors.load_cell_damping_ratio))
    w_lc = lc[0] if scenario.obstacles else 0.0      # the load-cell filter is integrated with the plant
    # RK4 sub-step counts: the RK4 scheme's default, and the resolution of the exponential scheme's
    # RK4 pieces (events: onsets, separations, friction knee, envelope limits)
    rk4_free = default_substeps(pp, T, (), omega_h=FREE_OMEGA_H, load_cell_omega=w_lc)
    rk4_contact = max(rk4_free, default_substeps(pp, T, scenario.obstacles, load_cell_omega=w_lc))
    explicit = substeps is not None
    if not explicit:
        substeps_free, substeps = rk4_free, rk4_contact
    elif np.ndim(substeps) == 0:
        substeps_free = substeps = int(substeps)
    else:
        substeps_free, substeps = (int(v) for v in substeps)
    if substeps < 1 or substeps_free < 1:
        raise InputError(f"must be >= 1, got {substeps!r}", field="substeps")
    # keep the regularised Coulomb slope resolvable by the RK4 step (documented in simulator.md); the
    # exponential scheme keeps the RK4 default's v_eps (the same plant for both schemes, whatever its
    # own step) and sizes its step by that slope (etd_substeps)
    h = T / (rk4_free if integrator == "etd" else min(substeps, substeps_free))
    f_level = max(pp.f_coul, pp.f_static if effects.stribeck else 0.0)
    if f_level > 0 and friction_velocity_rad_s is None:
        v_min = pp.f_coul * h / (0.5 * pp.m_rr0)
        if effects.any:   # the drive-side inertia and the static level set the slope
            j_drive = pp.j_motor if effects.backlash else pp.m_rr0
            v_min = f_level * h / (0.5 * j_drive)
        if pp.v_eps < v_min:
            import dataclasses
            pp = dataclasses.replace(pp, v_eps=v_min)
    if integrator == "etd" and not explicit:
        substeps_free = etd_substeps(pp, T)
        substeps = etd_contact_substeps(pp, T, scenario.obstacles) if scenario.obstacles else substeps_free
    sampled = sample_scenario(scenario, fs, pp.length)
    n_obs = len(scenario.obstacles)
    pieces = max(1, -(-rk4_contact // substeps)) if integrator == "etd" else 1
    plant = build_plant(pp.n, n_obs, len(scenario.pushes), T, substeps,
                        split_onset=True, effects=effects, integrator=integrator, exp_slot=1,
                        split_pieces=pieces)
    plant_free = build_plant(pp.n, n_obs, len(scenario.pushes), T, substeps_free,
                             effects=effects, integrator=integrator, exp_slot=0,
                             split_pieces=max(1, -(-rk4_free // substeps_free)) if integrator == "etd" else 1)
    evec = env_params(pp, scenario.obstacles, scenario.pushes, lc)
    if integrator == "etd":
        from .exponential import exp_vector
        lay = plant.exp_layout
        evec = np.concatenate([evec, exp_vector(pp, T / substeps_free, lay, scenario.obstacles, lc),
                               exp_vector(pp, T / substeps, lay, scenario.obstacles, lc)])
    nq2 = 2 * (pp.n + 1)
    enc_index = nq2 + int(effects.current_loop) if effects.backlash else 0
    aa_index = nq2 + int(effects.current_loop) + 2 * int(effects.backlash) if effects.anti_alias else 0
    res = pp.encoder_resolution_rad if scenario.sensors.quantise_encoder else None
    return Prepared(pp=pp, pvec=pp.vector(), evec=evec,
                    sampled=sampled, plant=plant, x0=initial_state(pp, scenario),
                    enc_res=float(res or 0.0), strain_quantum=float(scenario.sensors.strain_quantum),
                    delay=int(scenario.delay_samples), substeps=int(substeps),
                    substeps_free=int(substeps_free), plant_free=plant_free,
                    n_obs=len(scenario.obstacles), n_push=len(scenario.pushes),
                    x0a=np.concatenate([initial_state(pp, scenario),
                                        np.zeros(plant.nxa - plant.nx)]),
                    enc_index=enc_index, aa_index=aa_index, integrator=integrator)


def post_outputs(plant, X, active, sides, p, e):
    """Sensor-free outputs, contact forces and energy of a recorded trajectory (vectorised)."""
    N1 = X.shape[0]
    outs = np.asarray(plant.outputs.map(N1)(X.T, p)).T
    energy = np.asarray(plant.energy.map(N1)(X.T, p)).reshape(-1)
    if active.shape[1]:
        fc = np.asarray(plant.contact.map(N1)(X.T, active.T, sides.T, p, e)).T
    else:
        fc = np.zeros((N1, 0))
    return outs, fc, energy


def _result(s, X, theta_m, strain_m, outs, tau_cmd, tau_app, fc, energy, signals, method,
            prep, n, lc=None) -> SimResult:
    N1 = s.t.size
    nan = np.full(N1, np.nan)
    lc = np.zeros((N1, 4)) if lc is None else np.asarray(lc, dtype=float)
    return SimResult(
        t=s.t, theta=X[:, 0].copy(), theta_dot=X[:, n + 1].copy(), eta=X[:, 1:n + 1].copy(),
        eta_dot=X[:, n + 2:2 * n + 2].copy(), theta_meas=theta_m, strain=strain_m,
        strain_true=outs[:, 0].copy(), tip_x=outs[:, 1].copy(), tip_y=outs[:, 2].copy(),
        tip_angle=outs[:, 3].copy(), tip_deflection=outs[:, 4].copy(), theta_d=s.theta_d.copy(),
        torque_cmd=tau_cmd, torque_applied=tau_app, contact_force=fc.sum(axis=1),
        contact_forces=fc, external_force=s.push_force.sum(axis=1),
        proxy_angle=signals.get("proxy_angle", nan), v_c=signals.get("v_c", nan),
        energy=energy, signals=signals, method=method, substeps=prep.substeps,
        substeps_free=prep.substeps_free,
        contact_force_filtered=lc[:, 0].copy(), contact_impulse=lc[:, 1].copy(),
        contact_force_substep_max=lc[:, 2].copy(), contact_force_filtered_substep_max=lc[:, 3].copy())



result = _result
