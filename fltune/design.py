"""Assemble the design parameter set (PARAMS.yaml, schema ``fltune-params/1``) from a model.

Pipeline (docs/design.md): payload set -> PID (robot file or rule) -> joint-controlled systems (K_s = 0)
-> first modes -> band-pass (eq. 32) -> strain loops -> small-gain certificate (eqs. 33-35) -> K_s
(root locus + optimiser) -> joint-loop margins and circle criterion -> global checks -> deflection map
(eq. 15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fltune.errors import InfeasibleError, InputError

__all__ = ["PARAMS_SCHEMA", "DEFAULT_OPTIONS", "design_parameters", "design", "DesignResult",
           "load_params", "pid_rule"]

from fltune.params import PARAMS_SCHEMA  # noqa: E402  (one definition)
# re-exported: the reader moved to fltune.params (export/verify need not import design to read a file)
from fltune.params import load_params, _decode_nonfinite as _json_inf  # noqa: E402,F401

DEFAULT_OPTIONS: dict = {
    "order": 2,                   # band-pass order (even; 2 = one biquad)
    "human_band_hz": None,        # None: robot requirements.human_band_hz, else 2.3 (paper III-B)
    "band_ratio": 2.0,            # preferred half-band ratio r: edges f_c/r, f_c r
    "certified": False,           # restrict K_s to the small-gain certified range
    "payload_points": 5,          # payloads over payload.mass_range (nominal always included)
    "n_modes": None,              # modes of the model basis used (None: all)
    "delay": False,               # one-sample torque delay in the discrete design model
    "damping_floor": None,        # minimum damping ratio of every closed-loop pole (None: half the
                                  # smallest open-loop, K_s = 0, pole damping ratio, at most 0.005)
    "gm_db": 6.0,                 # strain-loop gain margin
    "pm_deg": 45.0,               # strain-loop phase margin
    "vc_fraction": 0.5,           # peak |v_c| <= vc_fraction * V during the manoeuvre
    "manoeuvre_rad": 0.5,         # reference step (limited by V) for the v_c bound
    "keep_strain_gain": False,    # use the robot file's controller.strain_gain as given
    "joint_bandwidth_ratio": 5.0, # PID rule: joint bandwidth = lowest first mode / this
    "sweep_points": 400,          # dense sweep verifying the optimiser
    "circle": True,               # circle criterion (KYP LMI)
}


#: Highest band-pass order accepted (4 biquads); higher orders only add phase lag at the mode.
MAX_FILTER_ORDER = 8


def _options(options: dict) -> dict:
    unknown = set(options) - set(DEFAULT_OPTIONS)
    if unknown:
        raise InputError(f"unknown design option(s) {sorted(unknown)}; known: "
                         f"{sorted(DEFAULT_OPTIONS)}", field="options")
    opt = dict(DEFAULT_OPTIONS)
    opt.update({k: v for k, v in options.items() if v is not None})
    if int(opt["order"]) < 2 or int(opt["order"]) % 2 or int(opt["order"]) > MAX_FILTER_ORDER:
        raise InputError(f"must be an even band-pass order in 2..{MAX_FILTER_ORDER}, got "
                         f"{opt['order']}", field="--filter-order")
    if int(opt["payload_points"]) < 1:
        raise InputError(f"must be >= 1, got {opt['payload_points']}", field="--payload-points")
    # real-valued options: (key, CLI option, test, what is expected); NaN fails every test
    checks = (("band_ratio", "--band-ratio", lambda v: 1.0 < v < math.inf, "a finite ratio > 1"),
              ("human_band_hz", "--human-band-hz", lambda v: 0.0 < v < math.inf,
               "a positive finite frequency in Hz"),
              ("damping_floor", "--damping-floor", lambda v: 0.0 <= v < 1.0,
               "a damping ratio in [0, 1)"),
              ("vc_fraction", "--vc-fraction", lambda v: 0.0 < v <= 1.0, "a fraction in (0, 1]"),
              ("gm_db", "gm_db", lambda v: 0.0 <= v < math.inf, "a finite margin >= 0 dB"),
              ("pm_deg", "pm_deg", lambda v: 0.0 <= v < 180.0, "a margin in [0, 180) deg"),
              ("manoeuvre_rad", "manoeuvre_rad", lambda v: 0.0 < v < math.inf,
               "a positive finite angle in rad"))
    for key, name, ok, what in checks:
        v = opt[key]
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not ok(float(v)):
            raise InputError(f"must be {what}, got {v!r}", field=name)
    return opt


def pid_rule(inertia: float, bandwidth_rad_s: float, viscous: float = 0.0) -> tuple[float, float, float]:
    """PID suggestion on the rigid model ``J theta'' + b theta' = tau``: closed-loop characteristic
    polynomial ``(s + w_b)^3`` (triple real pole, no overshoot, bandwidth ~ w_b):
    ``kd = 3 J w_b - b``, ``kp = 3 J w_b^2``, ``ki = J w_b^3``."""
    J, w = inertia, bandwidth_rad_s
    return 3.0 * J * w * w, J * w ** 3, max(3.0 * J * w - viscous, 0.0)


def recovery_deceleration_budget(velocity_limit: float, time_constant: float, torque_limit: float,
                                 gravity_torque: float, inertia: float,
                                 max_error_rad: float) -> tuple[float, float, float]:
    """Deceleration the sliding-mode recovery asks for versus what the torque limit provides.

    On the (velocity-bounded) sliding manifold of eqs. 6-7 the proxy approaches the reference at
    ``min(V, e/H)`` and then exponentially with time constant H; a joint that follows it must
    decelerate at up to ``min(V, e_max/H)/H``. The torque limit F, less the largest gravity torque,
    gives at most ``(F - tau_g)/J`` (rigid joint, friction neglected: it only helps). When the need
    exceeds the budget the joint cannot stay with the proxy and overshoots after a large error
    (the overdamped recovery of PSMC is lost). An estimate, not a certificate.

    Parameters
    ----------
    velocity_limit : float
        V, rad/s (inf for PSMC).
    time_constant : float
        H, s.
    torque_limit : float
        F, N m.
    gravity_torque : float
        Largest rigid gravity torque c (tau_gc = c cos theta), N m.
    inertia : float
        Rigid joint inertia J, kg m^2.
    max_error_rad : float
        Largest error to recover from (the joint range), rad.

    Returns
    -------
    needed_rad_s2, available_rad_s2, h_min_s : float
        The deceleration needed, the one available, and the smallest H that meets the budget
        (``min(V/a, sqrt(e_max/a))`` with ``a`` the available deceleration).

    Examples
    --------
    >>> recovery_deceleration_budget(3.0, 0.1, 7.9, 0.0, 0.1, 6.0)[:2]
    (30.0, 79.0)
    """
    need = min(velocity_limit, max_error_rad / time_constant) / time_constant
    have = max(torque_limit - gravity_torque, 0.0) / inertia
    if have <= 0.0:
        return need, have, math.inf
    return need, have, min(velocity_limit / have, math.sqrt(max_error_rad / have))


def coupling_velocity_peak_ratio(inertia: float, viscous: float, kp: float, ki: float,
                                 kd: float) -> float:
    """Peak joint speed over V when the proxy velocity steps to V (rigid joint, unsaturated).

    The virtual coupling (eq. 8) drives the rigid joint ``J s^2 theta + b s theta = PID(theta_p -
    theta)``, so ``theta/theta_p = (kd s^2 + kp s + ki)/(J s^3 + (kd + b) s^2 + kp s + ki)``; the same
    transfer maps proxy velocity to joint velocity. VB-PSMC bounds the proxy velocity by V (eq. 6);
    the joint speed peaks at (this ratio) x V after a velocity step of the proxy, the worst case of
    a move that asks for more than V.

    Parameters
    ----------
    inertia : float
        Rigid joint inertia J, kg m^2.
    viscous : float
        Joint viscous friction b, N m s/rad.
    kp, ki, kd : float
        PID coupling gains, N m/rad, N m/(rad s), N m s/rad.

    Returns
    -------
    float
        max over t of the unit-step response (>= 1 when the response overshoots).

    Examples
    --------
    >>> round(coupling_velocity_peak_ratio(1.0, 0.0, 0.0, 0.0, 1.0), 4)  # first order: no overshoot
    1.0
    """
    from scipy import signal

    sys = signal.lti([kd, kp, ki], [inertia, kd + viscous, kp, ki])
    poles = np.roots([inertia, kd + viscous, kp, ki])
    slow = float(np.min(np.abs(poles.real[np.abs(poles.real) > 0]))) if np.any(poles.real) else 1.0
    t = np.linspace(0.0, 12.0 / slow, 20001)
    _, y = signal.step(sys, T=t)
    return float(np.max(y))


def _payload_masses(robot, points: int) -> list[float]:
    m0 = float(robot.payload.mass_kg)
    rng = robot.payload.mass_range_kg
    if not rng or points <= 1 or rng[1] <= rng[0]:
        return [m0]
    ms = set(float(x) for x in np.linspace(rng[0], rng[1], points)) | {m0}
    return sorted(ms)


def _models_for_payloads(model, masses, n_modes):
    """The model at each payload mass: the nominal one as given, the others rebuilt from its robot.

    A measured calibration (``fltune identify --strain-log``) is already in ``model.robot`` (the
    effective bending stiffness and the measured damping ratios), so a rebuild carries it over; it
    must not be applied a second time (``fltune verify`` rebuilds its plants the same way).
    """
    from fltune.model import build_model

    out = []
    m0 = float(model.robot.payload.mass_kg)
    n = max(len(model.basis), n_modes or 0)
    for m in masses:
        out.append(model if m == m0 else build_model(model.robot.with_payload_mass(m), n_modes=n))
    return out


def _freq_grid(T: float, wmin: float, wmax: float, n: int = 3000) -> np.ndarray:
    if T > 0:
        wmax = min(wmax, 0.999 * math.pi / T)
    return np.logspace(math.log10(wmin), math.log10(wmax), n)


def _response(sys, w: np.ndarray) -> np.ndarray:
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    T = sys.dt if sys.dt not in (None, True, 0) else 0.0
    z = np.exp(1j * w * T) if T else 1j * w
    lam, Vm = np.linalg.eig(A)
    if np.linalg.cond(Vm) < 1e8:
        Bt = np.linalg.solve(Vm, B)[:, 0]
        Ct = (C @ Vm)[0]
        return (Ct * Bt) @ (1.0 / (z[None, :] - lam[:, None])) + D[0, 0]
    I = np.eye(A.shape[0])
    out = np.empty(len(w), complex)
    for k, zk in enumerate(z):
        out[k] = (C @ np.linalg.solve(zk * I - A, B))[0, 0] + D[0, 0]
    return out


@dataclass
class DesignResult:
    params: dict
    cases: list = field(default_factory=list)
    gain: object = None
    bandpass: object = None
    joint_loop: object = None
    joint_loop_w: np.ndarray = None
    joint_loop_L: np.ndarray = None


def design_parameters(model, **options) -> dict:
    """Model -> the PARAMS dict (every contract key of docs/contracts.md plus margins, poles, certificates,
    per-payload tables, warnings, the embedded model dict, fltune_version, input_hash).

    Parameters
    ----------
    model : fltune.model.Model
    **options : see :data:`DEFAULT_OPTIONS` (unknown keys raise InputError).

    Raises
    ------
    InfeasibleError : the band-pass or the strain gain cannot meet the specification (the message says
        what to change).
    """
    return design(model, **options).params


def design(model, **options) -> DesignResult:
    """Same as :func:`design_parameters` but keeps the intermediate objects (for plots)."""
    from fltune import __version__
    from fltune.fileio import canonical_hash
    from fltune.filters import design_bandpass
    from fltune.linear import plant_data_from_model, joint_system, strain_loop, joint_loop
    from fltune.strain_gain import (LoopCase, GainSpec, choose_strain_gain, evaluate_gain,
                                    margins_from_response, first_mode_damping)
    from fltune.certify import small_gain_bounds, circle_criterion

    opt = _options(options)
    robot = model.robot
    cs = robot.controller
    fs = float(cs.sample_rate_hz)
    T = 1.0 / fs
    F, V, H = float(cs.torque_limit_nm), float(cs.velocity_limit_rad_s), float(cs.time_constant_s)
    warnings: list[str] = list(getattr(model, "warnings", []) or [])
    human = opt["human_band_hz"]
    if human is None:
        human = (robot.requirements or {}).get("human_band_hz", 2.3)
        if isinstance(human, bool) or not isinstance(human, (int, float)) \
                or not 0.0 < float(human) < math.inf:
            raise InputError(f"must be a positive finite frequency in Hz, got {human!r}",
                             field="requirements.human_band_hz", source=robot.source or None)
        human = float(human)
    n_modes = opt["n_modes"]
    if n_modes is not None and (int(n_modes) < 1 or int(n_modes) > len(model.basis)):
        raise InputError(f"must be between 1 and {len(model.basis)} (modes in the model), got {n_modes}",
                         field="--modes")

    masses = _payload_masses(robot, int(opt["payload_points"]))
    models = _models_for_payloads(model, masses, n_modes)
    pds = [plant_data_from_model(m, n_modes) for m in models]
    i_nom = masses.index(float(robot.payload.mass_kg))

    f1_clamped_max = max(pd.omega[0] for pd in pds) / (2 * math.pi)
    if f1_clamped_max > fs / 8:
        raise InfeasibleError(
            f"first flexible mode {f1_clamped_max:.3g} Hz is above Nyquist/4 ({fs / 8:.3g} Hz): raise "
            f"controller.sample_rate to at least {8 * f1_clamped_max:.4g} Hz")

    # --- PID ------------------------------------------------------------------------------------
    w1_clamped_min = min(pd.omega[0] for pd in pds)
    if cs.pid is not None:
        kp, ki, kd = float(cs.pid.kp), float(cs.pid.ki), float(cs.pid.kd)
        pid_source = "robot file"
    else:
        wb = w1_clamped_min / float(opt["joint_bandwidth_ratio"])
        kp, ki, kd = pid_rule(pds[i_nom].inertia, wb, pds[i_nom].viscous)
        pid_source = (f"rule: (s + w_b)^3 on the rigid model, w_b = f1_min/{opt['joint_bandwidth_ratio']:g}"
                      f" = {wb / (2 * math.pi):.3g} Hz")

    # --- joint-controlled systems, first modes ---------------------------------------------------
    joints_d = [joint_system(pd, kp, ki, kd, H, T=T, delay=bool(opt["delay"])) for pd in pds]
    joints_c = [joint_system(pd, kp, ki, kd, H) for pd in pds]
    modes1, modes2 = [], []
    for pd, Jd in zip(pds, joints_d):
        pj = Jd.poles()
        if np.max(np.abs(pj)) >= 1.0:
            raise InfeasibleError(
                f"the joint loop (PID kp={kp:g}, ki={ki:g}, kd={kd:g}, H={H:g}) is unstable with the "
                f"flexible modes at payload {pd.payload_mass:g} kg and {fs:g} Hz: lower the PID gains "
                f"(kd/T = {kd * fs:.4g} N m/rad) or raise controller.sample_rate")
        fm = Jd.flexible_modes()
        w1, z1 = fm[0]
        w2 = fm[1][0] if pd.n_modes > 1 else math.inf
        modes1.append((w1, z1))
        modes2.append(w2)
    f1 = [w / (2 * math.pi) for w, _ in modes1]
    f2 = [w / (2 * math.pi) for w in modes2 if math.isfinite(w)]

    # --- band-pass --------------------------------------------------------------------------------
    bp = design_bandpass(f1, f2, fs, order=int(opt["order"]), human_band_hz=human,
                         band_ratio=float(opt["band_ratio"]))
    bp_d, bp_c = bp.digital_ss(), bp.analog_ss()

    # --- strain loops ------------------------------------------------------------------------------
    cases = []
    for m, pd, Jd, Jc, (w1, z1), w2 in zip(masses, pds, joints_d, joints_c, modes1, modes2):
        ld, lc = strain_loop(Jd, bp_d), strain_loop(Jc, bp_c)
        w = _freq_grid(T, w1 / 100.0, 0.999 * math.pi / T)
        L1 = _response(ld.loop(), w)
        cases.append(LoopCase(m, ld, lc, w1, w2, z1, freq=w, L1=L1))
    gain_scale = 1.0 / max(float(np.max(np.abs(c.L1))) for c in cases)

    # --- small-gain certificate (continuous, eqs. 33-35) ------------------------------------------
    # continuous model (the paper's setting) and the discrete design model; the bound is the smaller
    sg_rows, sgd_rows = [], []
    for c in cases:
        sg_rows.append(small_gain_bounds(bp_c, c.loop_c.joint.G()))
        sgd_rows.append(small_gain_bounds(bp_d, c.loop.joint.G()))
    sg_cont = min(r["bound"] for r in sg_rows)
    sg_disc = min(r["bound"] for r in sgd_rows)
    sg_bound = min(sg_cont, sg_disc)
    sg_loose = min(min(r["bound_loose"] for r in sg_rows), min(r["bound_loose"] for r in sgd_rows))

    # --- K_s --------------------------------------------------------------------------------------
    floor = opt["damping_floor"]
    if floor is None:
        from fltune.linear import damping_of_poles
        zmin = min(float(np.min(damping_of_poles(p[np.abs(p) > 1e-12], T)[1]))
                   for p in (c.loop.poles(0.0) for c in cases))
        floor = min(0.005, 0.5 * zmin)
    spec = GainSpec(damping_floor=float(floor), gm_db=float(opt["gm_db"]),
                    pm_deg=float(opt["pm_deg"]), vc_fraction=float(opt["vc_fraction"]),
                    velocity_limit=V, manoeuvre_rad=float(opt["manoeuvre_rad"]),
                    accel_limit=max(F - float(model.rigid.gravity_torque_nm), 0.0) / pds[i_nom].inertia,
                    sweep_points=int(opt["sweep_points"]),
                    certified_bound=0.999 * sg_bound if opt["certified"] else math.inf)
    gres = choose_strain_gain(cases, spec, gain_scale)
    warnings += gres.warnings
    K = gres.gain
    user_K = cs.strain_gain
    user_report = None
    if user_K is not None:
        evs = [evaluate_gain(c, float(user_K), spec) for c in cases]
        from fltune.strain_gain import constraint_violation
        viol = sorted({v for v in (constraint_violation(e, spec) for e in evs) if v})
        user_report = {"gain": float(user_K),
                       "worst_damping_ratio": min(e["damping_first_mode"] for e in evs),
                       "meets_constraints": not viol, "violations": viol,
                       "certified": abs(float(user_K)) < sg_bound}
        if np.sign(user_K) != gres.sign and user_K != 0:
            warnings.append(f"controller.strain_gain = {user_K:g} has the sign that removes damping "
                            f"with fltune's strain convention (eps = (h/2) w''); the design uses sign "
                            f"{gres.sign:+d}")
        if opt["keep_strain_gain"]:
            K = float(user_K)
            if viol:
                warnings.append(f"kept controller.strain_gain = {user_K:g} violates: {', '.join(viol)}")
    elif opt["keep_strain_gain"]:
        raise InputError("--keep-strain-gain needs controller.strain_gain in the robot file",
                         field="controller.strain_gain", source=getattr(robot, "source", None))
    certified = abs(K) < sg_bound
    if not certified:
        warnings.append(f"|K_s| = {abs(K):.4g} exceeds the small-gain bound {sg_bound:.4g} (eqs. 33-35): "
                        "stability rests on the linear analysis (root locus, margins), not on the "
                        "small-gain certificate; use --certified to restrict K_s")

    per_payload = []
    for c, (w1, z1) in zip(cases, modes1):
        e0 = evaluate_gain(c, 0.0, spec, with_vc=False)
        e1 = evaluate_gain(c, K, spec)
        zc = (first_mode_damping(c.loop_c.poles(K), 0.0, c.region) if K != 0 else
              first_mode_damping(c.loop_c.joint.poles(), 0.0, c.region))
        g, ph = bp.gain_phase_at(w1 / (2 * math.pi))
        row = {"payload_mass_kg": c.payload_mass, "first_mode_hz": w1 / (2 * math.pi),
               "second_mode_hz": c.w2 / (2 * math.pi) if math.isfinite(c.w2) else math.inf,
               "damping_ratio_open": e0["damping_first_mode"], "damping_ratio": e1["damping_first_mode"],
               "damping_ratio_continuous": zc, "min_damping_all_poles": e1["min_damping"],
               "strain_loop_gm_db": e1["gm_db"], "strain_loop_pm_deg": e1["pm_deg"],
               "vc_peak_rad_s": e1["vc_peak_rad_s"],
               "filter_gain_at_mode": float(g[0]), "filter_phase_at_mode_deg": float(ph[0])}
        if gres.feasible_max != 0:
            # root locus of this payload alone, unconstrained, over 0 < |K| <= 3 |K_feas|:
            # discrete by the eigenvalues of A(K) ...
            rl_gains = np.linspace(0.0, 3.0 * abs(gres.feasible_max), 301)[1:]
            zd = [c.zeta1(gres.sign * float(k)) for k in rl_gains]
            i = int(np.argmax(zd))
            row["root_locus_discrete_best_gain"] = float(gres.sign * rl_gains[i])
            row["root_locus_discrete_best_damping"] = float(zd[i])
            # ... continuous by python-control (polynomial roots; reliable in s, not in z)
            from fltune.strain_gain import root_locus
            loci, gains = root_locus(c.loop_c, rl_gains, gres.sign)
            zl = [first_mode_damping(r, 0.0, c.region) for r in loci]
            i = int(np.argmax(zl))
            row["root_locus_continuous_best_gain"] = float(gres.sign * gains[i])
            row["root_locus_continuous_best_damping"] = float(zl[i])
        if math.isfinite(c.w2):
            row["filter_attenuation_at_second_mode_db"] = float(
                -20 * math.log10(abs(bp.response(c.w2 / (2 * math.pi))[0])))
        per_payload.append(row)
    nom = per_payload[i_nom]
    if K != 0 and nom["damping_ratio"] < nom["damping_ratio_open"]:
        warnings.append(f"K_s = {K:.4g} raises the worst-case first-mode damping but lowers the nominal "
                        f"one ({nom['damping_ratio_open']:.3g} -> {nom['damping_ratio']:.3g}): strain "
                        "feedback at velocity level mostly shifts this mode's frequency; consider a "
                        "narrower payload.mass_range or a gauge closer to the hub")

    # --- joint loop margins (discrete, with the flexible modes and the chosen strain feedback) ----
    sf_d = K * bp_d
    Lj = joint_loop(pds[i_nom], kp, ki, kd, H, T=T, delay=bool(opt["delay"]), strain_feedback=sf_d)
    wj = _freq_grid(T, 1e-2, math.pi / T, 4000)
    Lj_resp = _response(Lj, wj)
    mj = margins_from_response(Lj_resp, wj)
    Lj0 = joint_loop(pds[i_nom], kp, ki, kd, H, T=T, delay=bool(opt["delay"]))
    mj0 = margins_from_response(_response(Lj0, wj), wj)
    # the same loop at every payload of the range: the worst margins are the ones to trust
    mj_all = [mj if i == i_nom else margins_from_response(_response(
        joint_loop(pd, kp, ki, kd, H, T=T, delay=bool(opt["delay"]), strain_feedback=sf_d), wj), wj)
        for i, pd in enumerate(pds)]
    i_gm = int(np.argmin([m["gm_upper_db"] for m in mj_all]))
    i_pm = int(np.argmin([m["pm_deg"] for m in mj_all]))
    mj_worst = {"gm_db": mj_all[i_gm]["gm_upper_db"], "gm_payload_mass_kg": masses[i_gm],
                "pm_deg": mj_all[i_pm]["pm_deg"], "pm_payload_mass_kg": masses[i_pm]}
    if mj_worst["gm_db"] < 6 or mj_worst["pm_deg"] < 30:
        warnings.append(f"joint loop margins are poor: GM {mj_worst['gm_db']:.3g} dB (payload "
                        f"{masses[i_gm]:g} kg), PM {mj_worst['pm_deg']:.3g} deg (payload "
                        f"{masses[i_pm]:g} kg); want >= 6 dB, >= 30 deg: lower kp/kd")

    # --- circle criterion (joint loop with the saturation): continuous and discrete -------------
    circle = circle_d = None
    if opt["circle"]:
        from fltune.errors import FltuneError

        def _circle(loop, what):
            try:
                return circle_criterion(loop, F).to_dict()
            except FltuneError as exc:
                warnings.append(f"{what} circle criterion not evaluated ({exc})")
                return {"certified": False, "sector_lower": math.nan,
                        "torque_demand_bound_nm": math.nan,
                        "detail": f"circle-criterion LMI not solved: {exc}"}

        circle = _circle(joint_loop(pds[i_nom], kp, ki, kd, H, strain_feedback=K * bp_c), "continuous")
        circle_d = _circle(Lj, "discrete")   # ZOH plant, exact discrete controller and filter

    # --- global checks ---------------------------------------------------------------------------
    joint = robot.joint
    grav = float(model.rigid.gravity_torque_nm)
    peak = float(joint.peak_torque_nm)
    # an unlimited actuator (.inf in the robot file) has infinite headroom, even against V = inf
    # (inf - inf would write NaN into the parameter file)
    vmax = float(joint.max_speed_rad_s)
    checks = {"torque_headroom_nm": math.inf if peak == math.inf else peak - grav - F,
              "velocity_headroom_rad_s": math.inf if vmax == math.inf else vmax - V}
    if F > peak - grav:
        warnings.append(f"torque_limit F = {F:g} N m exceeds the actuator peak {peak:g} N m minus the "
                        f"largest gravity torque {grav:.4g} N m (= {peak - grav:.4g} N m): the actuator "
                        f"clamp, not the proxy, will limit the torque near the horizontal")
    if V > float(joint.max_speed_rad_s):
        warnings.append(f"velocity_limit V = {V:g} rad/s exceeds the motor's max speed "
                        f"{joint.max_speed_rad_s:g} rad/s: lower controller.velocity_limit")
    # H: errors below V*H recover exponentially (time constant H), larger ones at speed V
    pj = joints_c[i_nom].poles()
    slow = np.abs(pj[(np.abs(pj) > 1e-9)])
    w_joint = float(np.min(slow)) if slow.size else math.nan
    checks.update({"linear_recovery_range_rad": V * H, "recovery_time_constant_s": H,
                   "recovery_time_1rad_s": (max(1.0 - V * H, 0.0) / V + 4 * H)})
    w_rigid = math.sqrt(kp / pds[i_nom].inertia)
    checks["joint_natural_frequency_hz"] = w_rigid / (2 * math.pi)
    if H * w_rigid < 1.0:
        warnings.append(f"time_constant H = {H:g} s is shorter than the PID loop's time scale "
                        f"1/sqrt(kp/J) = {1 / w_rigid:.3g} s: the proxy recovers faster than the joint can "
                        f"follow; raise H")
    if 4 * H > 2.0:
        warnings.append(f"time_constant H = {H:g} s implies a slow recovery (~{4 * H:.3g} s to settle "
                        "after a large error)")
    a_need, a_have, h_min = recovery_deceleration_budget(
        V, H, F, grav, pds[i_nom].inertia, float(joint.range_rad[1] - joint.range_rad[0]))
    checks.update({"recovery_deceleration_needed_rad_s2": a_need,
                   "recovery_deceleration_available_rad_s2": a_have,
                   "time_constant_min_s": h_min})
    if a_need > a_have:
        fix = f"raise H to >= {h_min:.3g} s"
        if math.isfinite(V):
            fix += f" or lower V to <= {a_have * H:.3g} rad/s"
        warnings.append(f"recovery deceleration budget exceeded: on the sliding manifold the joint must "
                        f"decelerate at up to min(V, e/H)/H = {a_need:.4g} rad/s^2 (errors up to the joint "
                        f"range), the torque limit gives (F - tau_g)/J = {a_have:.4g} rad/s^2: expect "
                        f"overshoot after large errors instead of PSMC's overdamped recovery; {fix}")
    ratio = coupling_velocity_peak_ratio(pds[i_nom].inertia, pds[i_nom].viscous, kp, ki, kd)
    checks["joint_speed_peak_ratio_rigid"] = ratio
    # the proxy bound that would keep the (rigid) joint itself within the requested V
    checks["velocity_limit_for_joint_bound_rad_s"] = V / ratio if ratio > 1.0 else V
    if math.isfinite(V) and ratio > 1.05:
        warnings.append(f"the PID coupling overshoots the proxy's velocity: for a proxy velocity step "
                        f"to V the rigid joint peaks at {ratio:.3g} V = {ratio * V:.3g} rad/s (rigid "
                        f"model, J = {pds[i_nom].inertia:.4g} kg m^2); the bound V holds for the proxy, "
                        f"not the joint. Raise kd, or lower V to {V / ratio:.3g} rad/s for a joint-speed "
                        f"bound of {V:g} rad/s")
    if f1 and w_rigid / (2 * math.pi) > min(f1) / 2:
        warnings.append(f"joint bandwidth ~{w_rigid / (2 * math.pi):.3g} Hz is not well below the first "
                        f"flexible mode {min(f1):.3g} Hz (want a factor >= 2)")

    # --- deflection compensation (eq. 15) --------------------------------------------------------
    g = model.gravity
    deflection = {"mode": "table", "coefficient_rad": float(g.coefficient_rad),
                  "first_order_max_error_rad": float(g.first_order_max_error_rad),
                  "table": {"theta_rad": [float(x) for x in g.table_theta_rad],
                            "offset_rad": [float(x) for x in g.table_offset_rad]}}

    # --- assemble ---------------------------------------------------------------------------------
    model_dict = model.to_dict()
    opts_plain = {k: opt[k] for k in sorted(opt)}
    opts_plain["human_band_hz"] = human
    params = {
        "schema": PARAMS_SCHEMA,
        "fltune_version": __version__,
        "input_hash": canonical_hash({"model": model_dict, "options": opts_plain}),
        "name": getattr(robot, "name", None),
        "sample_rate_hz": fs,
        "filter": bp.to_dict(),
        "strain_feedback": {
            "gain": float(K),
            "small_gain_bound": float(sg_bound),
            "small_gain_bound_loose": float(sg_loose),
            "small_gain_bound_continuous": float(sg_cont),
            "small_gain_bound_discrete": float(sg_disc),
            "certified": bool(certified),
            "damping_ratio": float(nom["damping_ratio"]),
            "damping_ratio_open": float(nom["damping_ratio_open"]),
            "worst_damping_ratio": float(min(r["damping_ratio"] for r in per_payload)),
            "sign": int(gres.sign),
            "proposed_gain": float(gres.gain),
            "feasible_max_gain": float(gres.feasible_max),
            "binding_constraint": gres.binding,
            "sweep_best_gain": float(gres.sweep_best_gain),
            "sweep_best_damping_ratio": float(gres.sweep_best_damping),
            "source": "robot file (--keep-strain-gain)" if opt["keep_strain_gain"] else "optimiser",
            "user_gain": user_report,
            "constraints": {"damping_floor": spec.damping_floor, "gm_db": spec.gm_db,
                            "pm_deg": spec.pm_deg, "vc_fraction": spec.vc_fraction,
                            "manoeuvre_rad": spec.manoeuvre_rad,
                            "manoeuvre_accel_rad_s2": spec.accel_limit,
                            "certified_only": bool(opt["certified"])},
        },
        "vbpsmc": {"kp": kp, "ki": ki, "kd": kd, "torque_limit": F, "velocity_limit": V,
                   "time_constant": H, "pid_source": pid_source},
        "deflection": deflection,
        "gravity_compensation_nm": grav,
        "actuator": {"peak_torque_nm": peak},
        "margins": {
            "joint_loop": {"gm_db": mj["gm_upper_db"], "gm_lower_db": mj["gm_lower_db"],
                           "pm_deg": mj["pm_deg"], "crossover_hz": mj["wgc_rad_s"] / (2 * math.pi)},
            "joint_loop_worst_payload": mj_worst,
            "joint_loop_no_strain_feedback": {"gm_db": mj0["gm_upper_db"], "gm_lower_db": mj0["gm_lower_db"],
                                              "pm_deg": mj0["pm_deg"],
                                              "crossover_hz": mj0["wgc_rad_s"] / (2 * math.pi)},
            "strain_loop": {"gm_db": nom["strain_loop_gm_db"], "pm_deg": nom["strain_loop_pm_deg"]},
        },
        "certificates": {
            "small_gain": [{"payload_mass_kg": c.payload_mass, "bound": min(r["bound"], rd["bound"]),
                            "continuous": r, "discrete": rd}
                           for c, r, rd in zip(cases, sg_rows, sgd_rows)],
            "circle": circle,
            "circle_discrete": circle_d,
        },
        "poles": _poles_table(cases[i_nom], K),
        "per_payload": per_payload,
        "checks": checks,
        "design_options": opts_plain,
        "warnings": warnings,
        "model": model_dict,
    }
    return DesignResult(params=params, cases=cases, gain=gres, bandpass=bp, joint_loop=Lj,
                        joint_loop_w=wj, joint_loop_L=Lj_resp)


def _poles_table(case, K):
    from fltune.linear import damping_of_poles
    T = case.loop.dt
    p = case.loop.poles(K)
    p = p[np.abs(p) > 1e-12]
    wn, z = damping_of_poles(p, T)
    s = np.log(p.astype(complex)) / T
    keep = s.imag >= 0
    rows = sorted(({"frequency_hz": float(a / (2 * math.pi)), "damping_ratio": float(b)}
                   for a, b in zip(wn[keep], z[keep])), key=lambda r: r["frequency_hz"])
    return {"discrete_equivalent_s_plane": rows}


def write_plots(result: DesignResult, out_dir) -> list:
    """PNG plots of a design (matplotlib, Agg): root locus with the chosen K_s, worst-case damping vs
    K_s, Bode of the filter and of the strain loop with margins, offset map. Returns the paths."""
    from pathlib import Path
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fltune.plotting import save_png

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = result.params
    K = p["strain_feedback"]["gain"]
    g = result.gain
    paths = []

    def save(fig, name):
        paths.append(save_png(fig, out / name, dpi=110))

    # root locus (continuous equivalent of the discrete design loop) for each payload
    fig, ax = plt.subplots(figsize=(7, 5))
    kmax = max(abs(g.feasible_max), abs(K)) * 2.0
    gains = np.linspace(0.0, kmax, 300)
    for c in result.cases:
        T = c.loop.dt
        loci = np.array([c.loop.poles(g.sign * k) for k in gains])
        loci = loci[np.abs(loci) > 1e-12]
        s = np.log(loci.astype(complex)) / T
        ax.plot(s.real.ravel(), s.imag.ravel() / (2 * np.pi), ".", ms=1.5,
                label=f"payload {c.payload_mass:g} kg")
        pk = c.loop.poles(K)
        sk = np.log(pk[np.abs(pk) > 1e-12].astype(complex)) / T
        ax.plot(sk.real, sk.imag / (2 * np.pi), "kx", ms=7)
    w1 = max(c.w1 for c in result.cases)
    ax.set_xlim(-1.2 * w1, 0.1 * w1)
    ax.set_ylim(0, 1.6 * w1 / (2 * np.pi))
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s / 2 pi (Hz)")
    ax.set_title(f"Root locus over K_s (sign {g.sign:+d}, 0..{kmax:.4g}); x: K_s = {K:.4g}")
    ax.legend(fontsize=7)
    ax.grid(True)
    save(fig, "root_locus.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(np.abs(g.sweep_gains), g.sweep_damping, "-", label="worst-case first-mode zeta (sweep)")
    ax.axvline(abs(K), color="k", ls="--", label=f"chosen K_s = {K:.4g}")
    ax.axvline(p["strain_feedback"]["small_gain_bound"], color="g", ls=":", label="small-gain bound")
    ax.set_xlabel("|K_s| ((rad/s)/strain)")
    ax.set_ylabel("damping ratio")
    ax.legend(fontsize=8)
    ax.grid(True)
    save(fig, "damping_vs_gain.png")

    bp = result.bandpass
    f = np.logspace(-1, np.log10(0.49 * p["sample_rate_hz"]), 2000)
    h = bp.response(f)
    m0 = p["model"]["robot"]["payload"]["mass"] if "payload" in p["model"].get("robot", {}) else None
    c0 = min(result.cases, key=lambda c: abs(c.payload_mass - (m0 if m0 is not None else 0.0)))
    Ls = -K * c0.L1
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    axs[0].semilogx(f, 20 * np.log10(np.abs(h)), label="band-pass")
    axs[0].semilogx(c0.freq / (2 * np.pi), 20 * np.log10(np.abs(Ls)), label="strain loop -K_s BP G")
    axs[0].axhline(0, color="k", lw=0.5)
    axs[0].set_ylabel("gain (dB)")
    m = p["margins"]["strain_loop"]
    axs[0].set_title(f"payload {c0.payload_mass:g} kg: strain loop GM {m['gm_db']:.3g} dB, "
                     f"PM {m['pm_deg']:.3g} deg")
    axs[0].legend(fontsize=8)
    axs[1].semilogx(f, np.degrees(np.unwrap(np.angle(h))))
    axs[1].semilogx(c0.freq / (2 * np.pi), np.degrees(np.unwrap(np.angle(Ls))))
    axs[1].set_ylabel("phase (deg)")
    axs[1].set_xlabel("frequency (Hz)")
    for a in axs:
        a.grid(True, which="both")
    save(fig, "bode.png")

    d = p["deflection"]
    fig, ax = plt.subplots(figsize=(7, 4))
    th = np.asarray(d["table"]["theta_rad"])
    ax.plot(np.degrees(th), np.degrees(d["table"]["offset_rad"]), label="exact (table)")
    ax.plot(np.degrees(th), np.degrees(d["coefficient_rad"] * np.cos(th)), "--",
            label="first order c cos(theta)")
    ax.set_xlabel("theta_d (deg)")
    ax.set_ylabel("offset theta_e (deg)")
    ax.legend()
    ax.grid(True)
    save(fig, "offset_map.png")
    return paths
