"""The named steps of ``fltune design`` (docs/design.md), each a small function with a small result.

payload set -> joint gains -> modes -> band -> strain loops -> certificates -> K_s -> margins ->
deflection map. :func:`fltune.stages.design.pipeline.design` chains them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fltune.errors import InfeasibleError, InputError

__all__ = ["PayloadSet", "payload_set", "JointGains", "joint_gains", "Modes", "modes", "Band", "band",
           "strain_loops", "Certificates", "certificates", "StrainGainChoice", "strain_gain",
           "Margins", "margins", "deflection_map", "delay_samples_of", "freq_grid", "response"]


def delay_samples_of(robot, option) -> int:
    """Torque delay of the design model, samples: the option when given (True = 1, False = 0), else
    the recipe's ``controller.delay_samples`` (default 1: the sample the firmware needs to compute)."""
    if option is not None:
        return int(bool(option)) if isinstance(option, bool) else int(option)
    return int(getattr(robot.controller, "delay_samples", 1))


def freq_grid(T: float, wmin: float, wmax: float, n: int = 3000) -> np.ndarray:
    if T > 0:
        wmax = min(wmax, 0.999 * math.pi / T)
    return np.logspace(math.log10(wmin), math.log10(wmax), n)


def response(sys, w: np.ndarray) -> np.ndarray:
    """Frequency response of a SISO ss on ``w`` (rad/s; discrete: z = e^{j w T})."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    T = 0.0 if sys.dt is None or sys.dt is True or sys.dt == 0 else float(sys.dt)
    z = np.exp(1j * w * T) if T else 1j * w
    lam, Vm = np.linalg.eig(A)
    if np.linalg.cond(Vm) < 1e8:
        Bt = np.linalg.solve(Vm, B)[:, 0]
        Ct = (C @ Vm)[0]
        return (Ct * Bt) @ (1.0 / (z[None, :] - lam[:, None])) + D[0, 0]
    from fltune.freqresp import response_schur
    return response_schur(A, B, C, D, z)


# ----------------------------------------------------------------------------------------- 1
@dataclass
class PayloadSet:
    masses: list
    models: list
    plants: list          # linear.PlantData per payload
    i_nom: int


def payload_masses(robot, points: int) -> list[float]:
    m0 = float(robot.payload.mass_kg)
    rng = robot.payload.mass_range_kg
    if not rng or points <= 1 or rng[1] <= rng[0]:
        return [m0]
    ms = set(float(x) for x in np.linspace(rng[0], rng[1], points)) | {m0}
    return sorted(ms)


def models_for_payloads(model, masses, n_modes):
    """The model at each payload mass: the nominal one as given, the others rebuilt from its robot.

    A measured calibration (``fltune identify --strain-log``) is already in ``model.robot``, so a
    rebuild carries it over; it must not be applied a second time.
    """
    from fltune.model import build_model

    out = []
    m0 = float(model.robot.payload.mass_kg)
    n = max(len(model.basis), n_modes or 0)
    for m in masses:
        out.append(model if m == m0 else build_model(model.robot.with_payload_mass(m), n_modes=n))
    return out


def payload_set(model, points: int, n_modes) -> PayloadSet:
    """Payloads sampled over ``payload.mass_range`` (nominal included) and the modal model at each
    (eqs. 1-2: clamped modes with the payload as tip mass)."""
    from fltune.linear import plant_data_from_model

    masses = payload_masses(model.robot, points)
    models = models_for_payloads(model, masses, n_modes)
    pds = [plant_data_from_model(m, n_modes) for m in models]
    return PayloadSet(masses, models, pds, masses.index(float(model.robot.payload.mass_kg)))


# ----------------------------------------------------------------------------------------- 2
@dataclass
class JointGains:
    kp: float
    ki: float
    kd: float
    source: str
    mode: str                       # "keep" | "auto" | "rule"
    checks: dict = field(default_factory=dict)   # auto-PID constraints evaluated on the chosen gains
    violations: list = field(default_factory=list)
    auto: dict | None = None        # what auto chooses (always computed when feasible)
    warnings: list = field(default_factory=list)


def joint_gains(robot, ps: PayloadSet, opt: dict, T: float, delay: int) -> JointGains:
    """PID coupling gains (eq. 8): ``keep`` the robot file's, or ``auto`` (fltune.joint_gains: rigid
    coupling overshoot <= velocity_tolerance, PM/GM with the delay, bandwidth below the first mode).

    ``--pid`` default: keep when the file gives ``controller.pid``, auto when it gives none."""
    from fltune.joint_gains import auto_pid, pid_constraint_violations

    pd0 = ps.plants[ps.i_nom]
    J, b = pd0.inertia, pd0.viscous
    f1_min = min(pd.omega[0] for pd in ps.plants) / (2 * math.pi)
    tol = (robot.requirements or {}).get("velocity_tolerance", 0.05)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0.0 <= float(tol) < 1.0:
        raise InputError(f"must be a fraction in [0, 1), got {tol!r}",
                         field="requirements.velocity_tolerance", source=robot.source or None)
    kw = dict(velocity_tolerance=float(tol), crossover_ratio=float(opt["auto_bandwidth_ratio"]),
              pm_deg=float(opt["joint_pm_deg"]), gm_db=float(opt["joint_gm_db"]))
    mode = opt["pid"] or ("keep" if robot.controller.pid is not None else "auto")
    if mode == "keep" and robot.controller.pid is None:
        raise InputError("--pid keep needs controller.pid {kp, ki, kd} in the robot file",
                         field="controller.pid", source=robot.source or None)
    share = float(opt["auto_overshoot_share"])
    try:
        auto = _auto_on_full_loop(ps, float(robot.controller.time_constant_s), T, delay, f1_min,
                                  dict(kw, velocity_tolerance=share * kw["velocity_tolerance"]))
    except InfeasibleError:
        if mode == "auto":
            raise
        auto = None
    if mode == "auto":
        kp, ki, kd = auto.kp, auto.ki, auto.kd
        source = (f"auto: rigid coupling overshoot <= {100 * share * kw['velocity_tolerance']:g} % "
                  f"({share:g} x velocity_tolerance), PM >= "
                  f"{kw['pm_deg']:g} deg, GM >= {kw['gm_db']:g} dB at {delay} sample(s) delay, "
                  f"sqrt(kp/J) <= f1_min/{kw['crossover_ratio']:g}")
    else:
        p = robot.controller.pid
        kp, ki, kd, source = float(p.kp), float(p.ki), float(p.kd), "robot file"
    viol, fig = pid_constraint_violations(J, b, kp, ki, kd, delay_s=(delay + 0.5) * T,
                                          f1_min_hz=f1_min, **kw)
    warnings = []
    if mode == "keep" and viol:
        what = (f"auto would choose kp {auto.kp:.4g}, ki {auto.ki:.4g}, kd {auto.kd:.4g} (overshoot "
                f"{100 * (auto.velocity_peak_ratio - 1):.1f} %); use --pid auto" if auto else
                "auto finds no gains that meet them")
        warnings.append(f"controller.pid (kp {kp:g}, ki {ki:g}, kd {kd:g}) violates: "
                        f"{'; '.join(viol)}; {what}")
    return JointGains(kp, ki, kd, source, mode, checks=fig, violations=viol,
                      auto=auto.to_dict() if auto else None, warnings=warnings)


def _auto_on_full_loop(ps: PayloadSet, H: float, T: float, delay: int, f1_min: float, kw: dict):
    """:func:`fltune.joint_gains.auto_pid` on the rigid joint, then checked on the discrete joint loop
    with the flexible modes and the delay at every payload (stable, PM and GM as required); the
    bandwidth cap is lowered by 1.5x until it holds (at most 8 times)."""
    from fltune.joint_gains import auto_pid
    from fltune.linear import joint_loop, joint_system
    from fltune.strain_gain import margins_from_response

    pd0 = ps.plants[ps.i_nom]
    w = freq_grid(T, 1e-2, math.pi / T, 2000)
    ratio = kw["crossover_ratio"]
    for _ in range(8):
        a = auto_pid(pd0.inertia, pd0.viscous, f1_min, T, delay_samples=delay,
                     **dict(kw, crossover_ratio=ratio))
        ok = True
        for pd in ps.plants:
            # closed loop stable (the open loop has the rigid double integrator at z = 1)
            if np.max(np.abs(joint_system(pd, a.kp, a.ki, a.kd, H, T=T, delay=delay).poles())) >= 1.0:
                ok = False
                break
            m = margins_from_response(response(joint_loop(pd, a.kp, a.ki, a.kd, H, T=T, delay=delay),
                                               w), w)
            if m["pm_deg"] < kw["pm_deg"] or m["gm_upper_db"] < kw["gm_db"]:
                ok = False
                break
        if ok:
            return a
        ratio *= 1.5
    raise InfeasibleError("auto PID: no gains keep the joint loop with the flexible modes within PM >= "
                          f"{kw['pm_deg']:g} deg, GM >= {kw['gm_db']:g} dB: raise controller.sample_rate "
                          "or give controller.pid")


# ----------------------------------------------------------------------------------------- 3
@dataclass
class Modes:
    joints_d: list
    joints_c: list
    first: list            # (w1 rad/s, zeta1) per payload, joint-controlled
    second: list           # w2 rad/s (inf when one mode)

    @property
    def f1_hz(self) -> list:
        return [w / (2 * math.pi) for w, _ in self.first]

    @property
    def f2_hz(self) -> list:
        return [w / (2 * math.pi) for w in self.second if math.isfinite(w)]


def modes(ps: PayloadSet, g: JointGains, H: float, T: float, delay: int) -> Modes:
    """Joint-controlled systems at K_s = 0 (plant + VB-PSMC, eqs. 6-10) and their first two flexible
    modes, discrete (design model, ZOH, the recipe's delay) and continuous."""
    from fltune.linear import joint_system

    jd = [joint_system(pd, g.kp, g.ki, g.kd, H, T=T, delay=delay) for pd in ps.plants]
    jc = [joint_system(pd, g.kp, g.ki, g.kd, H) for pd in ps.plants]
    first, second = [], []
    for pd, Jd in zip(ps.plants, jd):
        if np.max(np.abs(Jd.poles())) >= 1.0:
            raise InfeasibleError(
                f"the joint loop (PID kp={g.kp:g}, ki={g.ki:g}, kd={g.kd:g}, H={H:g}) is unstable with "
                f"the flexible modes at payload {pd.payload_mass:g} kg and {1 / T:g} Hz: lower the PID "
                f"gains (kd/T = {g.kd / T:.4g} N m/rad) or raise controller.sample_rate")
        fm = Jd.flexible_modes()
        first.append(fm[0])
        second.append(fm[1][0] if pd.n_modes > 1 else math.inf)
    return Modes(jd, jc, first, second)


# ----------------------------------------------------------------------------------------- 4
@dataclass
class Band:
    bp: object
    digital: object
    analog: object


def band(md: Modes, fs: float, order: int, human_hz: float, band_ratio: float, masses=None) -> Band:
    """Band-pass around the first modes of every payload, above the human band (eq. 32); ``masses``
    (kg, one per mode entry) name the payload of each frequency an error quotes."""
    from fltune.filters import design_bandpass

    bp = design_bandpass(md.f1_hz, md.f2_hz, fs, order=order, human_band_hz=human_hz,
                         band_ratio=band_ratio, payloads_kg=masses)
    return Band(bp, bp.digital_ss(), bp.analog_ss())


# ----------------------------------------------------------------------------------------- 5
def strain_loops(ps: PayloadSet, md: Modes, bd: Band, T: float) -> tuple[list, float]:
    """Strain loops ``v_c = K_s BP(eps)`` closed around each joint system (eq. 32); returns the
    :class:`fltune.strain_gain.LoopCase` list and a reference gain scale ``1/max |BP G|``."""
    from fltune.linear import strain_loop
    from fltune.strain_gain import LoopCase

    cases = []
    for m, Jd, Jc, (w1, z1), w2 in zip(ps.masses, md.joints_d, md.joints_c, md.first, md.second):
        ld, lc = strain_loop(Jd, bd.digital), strain_loop(Jc, bd.analog)
        w = freq_grid(T, w1 / 100.0, 0.999 * math.pi / T)
        cases.append(LoopCase(m, ld, lc, w1, w2, z1, freq=w, L1=response(ld.loop(), w)))
    return cases, 1.0 / max(float(np.max(np.abs(c.L1))) for c in cases)


# ----------------------------------------------------------------------------------------- 6
@dataclass
class Certificates:
    rows_continuous: list
    rows_discrete: list
    bound_continuous: float
    bound_discrete: float
    bound: float
    bound_loose: float


def certificates(bd: Band, cases: list) -> Certificates:
    """Small-gain bound on |K_s| (eqs. 33-35) for the continuous model (the paper's setting) and the
    discrete design model; the certified bound is the smaller over payloads and both."""
    from fltune.certify import hinf_norm, small_gain_bounds

    # ||BP|| is the same filter at every payload: one SDP per time base
    nbc, nbd = hinf_norm(bd.analog), hinf_norm(bd.digital)
    rc = [small_gain_bounds(bd.analog, c.loop_c.joint.G(), norm_bp=nbc) for c in cases]
    rd = [small_gain_bounds(bd.digital, c.loop.joint.G(), norm_bp=nbd) for c in cases]
    bc, bdd = min(r["bound"] for r in rc), min(r["bound"] for r in rd)
    loose = min(min(r["bound_loose"] for r in rc), min(r["bound_loose"] for r in rd))
    return Certificates(rc, rd, bc, bdd, min(bc, bdd), loose)


# ----------------------------------------------------------------------------------------- 7
@dataclass
class StrainGainChoice:
    gain: float
    source: str
    result: object                  # strain_gain.GainResult over the payload range
    spec: object
    user: dict | None
    optimum_nominal: dict
    optimum_worst: dict
    warnings: list = field(default_factory=list)


def _damping_floor(cases, opt, T) -> float:
    floor = opt["damping_floor"]
    if floor is None:
        from fltune.linear import damping_of_poles
        zmin = min(float(np.min(damping_of_poles(p[np.abs(p) > 1e-12], T)[1]))
                   for p in (c.loop.poles(0.0) for c in cases))
        floor = min(0.005, 0.5 * zmin)
    return float(floor)


def first_violation(cases, gain, spec) -> dict | None:
    """The first constraint ``gain`` violates, with the payload and the figure, or None."""
    from fltune.strain_gain import evaluate_gain, constraint_violation

    if abs(gain) >= spec.certified_bound:
        return {"constraint": "small-gain certificate", "payload_mass_kg": None,
                "detail": f"|K_s| >= {spec.certified_bound:.4g}"}
    for c in cases:
        ev = evaluate_gain(c, gain, spec)
        v = constraint_violation(ev, spec)
        if v:
            detail = {"stability": "unstable closed loop",
                      "damping floor (spillover)": f"min zeta {ev['min_damping']:.3g} < "
                                                   f"{spec.damping_floor:.3g}",
                      "gain margin": f"GM {ev['gm_db']:.3g} dB < {spec.gm_db:g} dB",
                      "phase margin": f"PM {ev['pm_deg']:.3g} deg < {spec.pm_deg:g} deg",
                      "v_c peak": f"|v_c| {ev.get('vc_peak_rad_s', math.nan):.3g} rad/s > "
                                  f"{spec.vc_fraction * spec.velocity_limit:.3g} rad/s"}[v]
            return {"constraint": v, "payload_mass_kg": c.payload_mass, "detail": detail}
    return None


def strain_gain(cases, ps: PayloadSet, cert: Certificates, opt: dict, user_K, spec_kw: dict,
                gain_scale: float, signal) -> StrainGainChoice:
    """K_s (eq. 32): the root-locus optimum of the worst-case first-mode damping under the
    constraints (fltune.strain_gain), reported at the nominal payload alone and over the range.

    A K_s from the robot file is kept when it meets every constraint at every payload; otherwise the
    optimiser's value is used and ONE warning says both values and what failed where.
    ``--keep-strain-gain`` keeps it regardless."""
    from fltune.strain_gain import GainSpec, choose_strain_gain, evaluate_gain, constraint_violation

    T = cases[0].loop.dt
    spec = GainSpec(damping_floor=_damping_floor(cases, opt, T),
                    certified_bound=0.999 * cert.bound if opt["certified"] else math.inf, **spec_kw)
    gres = choose_strain_gain(cases, spec, gain_scale)
    warnings = list(gres.warnings)
    # which payload binds: the first violation just above the feasible maximum
    over = first_violation(cases, gres.feasible_max * 1.0005, spec) if gres.feasible_max else None
    worst = {"gain": float(gres.gain), "damping_ratio": float(gres.worst_damping),
             "feasible_max_gain": float(gres.feasible_max), "binding_constraint": gres.binding,
             "binding_payload_mass_kg": over["payload_mass_kg"] if over else None,
             "limit_constraint": over["constraint"] if over else None}
    c0 = cases[ps.i_nom]
    if len(cases) > 1:
        gnom = choose_strain_gain([c0], spec, gain_scale)
        over0 = first_violation([c0], gnom.feasible_max * 1.0005, spec) if gnom.feasible_max else None
        nominal = {"payload_mass_kg": c0.payload_mass, "gain": float(gnom.gain),
                   "damping_ratio": float(gnom.worst_damping),
                   "feasible_max_gain": float(gnom.feasible_max), "binding_constraint": gnom.binding,
                   "limit_constraint": over0["constraint"] if over0 else None}
    else:
        nominal = dict(worst, payload_mass_kg=c0.payload_mass)
    K, source, user = gres.gain, "optimiser", None
    if user_K is not None:
        uK = float(user_K)
        evs = [evaluate_gain(c, uK, spec) for c in cases]
        viol = sorted({v for v in (constraint_violation(e, spec) for e in evs) if v})
        first = first_violation(cases, uK, spec)
        user = {"gain": uK, "worst_damping_ratio": min(e["damping_first_mode"] for e in evs),
                "meets_constraints": first is None, "violations": viol,
                "first_violation": first, "certified": abs(uK) < cert.bound,
                "gain_signal": uK / signal.signal_per_strain}
        if np.sign(uK) != gres.sign and uK != 0:
            warnings.append(f"controller.strain_gain = {uK:g} has the sign that removes damping with "
                            f"fltune's strain convention (eps = (h/2) w''); the design uses sign "
                            f"{gres.sign:+d}")
        if opt["keep_strain_gain"]:
            K, source = uK, "robot file (--keep-strain-gain)"
            if first:
                warnings.append(f"kept controller.strain_gain = {uK:g} violates: {', '.join(viol)}")
        elif first is None:
            K, source = uK, "robot file (meets the constraints)"
        else:
            where = (f" at payload {first['payload_mass_kg']:g} kg"
                     if first["payload_mass_kg"] is not None else "")
            also = [v for v in viol if v != first["constraint"]]
            user["warning"] = (f"controller.strain_gain K_s = {uK:.5g} (m/m) fails the {first['constraint']}"
                               f"{where} ({first['detail']}"
                               f"{'; also ' + ', '.join(also) if also else ''}); design uses K_s = {gres.gain:.5g} "
                               f"(optimum over the payload range; {nominal['gain']:.5g} at the nominal "
                               f"payload alone); --keep-strain-gain keeps {uK:.5g}")
            warnings.append(user["warning"])
    elif opt["keep_strain_gain"]:
        raise InputError("--keep-strain-gain needs controller.strain_gain in the robot file",
                         field="controller.strain_gain", source=getattr(ps.models[0].robot, "source", None))
    return StrainGainChoice(float(K), source, gres, spec, user, nominal, worst, warnings)


# ----------------------------------------------------------------------------------------- 8
@dataclass
class Margins:
    nominal: dict
    worst: dict
    no_strain: dict
    circle: dict | None
    circle_discrete: dict | None
    loop: object
    w: np.ndarray
    L: np.ndarray
    warnings: list = field(default_factory=list)


def margins(ps: PayloadSet, g: JointGains, H: float, T: float, delay: int, bd: Band, K: float,
            F: float, circle: bool) -> Margins:
    """Joint-loop margins (broken at the torque, flexible modes and the chosen strain feedback in the
    loop, discrete with the delay) at every payload, and the circle criterion for the saturation."""
    from fltune.linear import joint_loop
    from fltune.strain_gain import margins_from_response
    from fltune.certify import circle_criterion
    from fltune.errors import FltuneError

    sf_d = K * bd.digital
    pd0 = ps.plants[ps.i_nom]
    Lj = joint_loop(pd0, g.kp, g.ki, g.kd, H, T=T, delay=delay, strain_feedback=sf_d)
    wj = freq_grid(T, 1e-2, math.pi / T, 4000)
    Lr = response(Lj, wj)
    mj = margins_from_response(Lr, wj)
    mj0 = margins_from_response(response(joint_loop(pd0, g.kp, g.ki, g.kd, H, T=T, delay=delay), wj),
                                wj)
    mall = [mj if i == ps.i_nom else margins_from_response(response(
        joint_loop(pd, g.kp, g.ki, g.kd, H, T=T, delay=delay, strain_feedback=sf_d), wj), wj)
        for i, pd in enumerate(ps.plants)]
    i_gm = int(np.argmin([m["gm_upper_db"] for m in mall]))
    i_pm = int(np.argmin([m["pm_deg"] for m in mall]))
    worst = {"gm_db": mall[i_gm]["gm_upper_db"], "gm_payload_mass_kg": ps.masses[i_gm],
             "pm_deg": mall[i_pm]["pm_deg"], "pm_payload_mass_kg": ps.masses[i_pm]}
    warnings = []
    if worst["gm_db"] < 6 or worst["pm_deg"] < 30:
        warnings.append(f"joint loop margins are poor: GM {worst['gm_db']:.3g} dB (payload "
                        f"{ps.masses[i_gm]:g} kg), PM {worst['pm_deg']:.3g} deg (payload "
                        f"{ps.masses[i_pm]:g} kg); want >= 6 dB, >= 30 deg: lower kp/kd")
    c = cd = None
    if circle:
        def _circle(loop, what):
            try:
                return circle_criterion(loop, F).to_dict()
            except FltuneError as exc:
                warnings.append(f"{what} circle criterion not evaluated ({exc})")
                return {"certified": False, "sector_lower": math.nan, "torque_demand_bound_nm": math.nan,
                        "detail": f"circle-criterion LMI not solved: {exc}"}

        c = _circle(joint_loop(pd0, g.kp, g.ki, g.kd, H, strain_feedback=K * bd.analog), "continuous")
        cd = _circle(Lj, "discrete")
    wc = mj["wgc_rad_s"]
    mj = dict(mj, delay_margin_s=(math.radians(mj["pm_deg"]) / wc
                                  if math.isfinite(wc) and wc > 0 and math.isfinite(mj["pm_deg"])
                                  else math.inf))
    return Margins(mj, worst, mj0, c, cd, Lj, wj, Lr, warnings)


# ----------------------------------------------------------------------------------------- 9
def deflection_map(model, payload_points: int = 5) -> dict:
    """Deflection compensation (eq. 15): the exact offset table theta_e(theta_d) at the nominal payload,
    the first-order coefficient, and the payload schedule (fltune.deflection_schedule)."""
    from fltune.deflection_schedule import payload_schedule

    g = model.gravity
    out = {"mode": "table", "coefficient_rad": float(g.coefficient_rad),
           "first_order_max_error_rad": float(g.first_order_max_error_rad),
           "table": {"theta_rad": [float(x) for x in g.table_theta_rad],
                     "offset_rad": [float(x) for x in g.table_offset_rad]}}
    sched = payload_schedule(model.robot, [float(x) for x in g.table_theta_rad], payload_points)
    if sched is not None:
        out["payload_schedule"] = sched
    return out
