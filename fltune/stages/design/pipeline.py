"""``design()``: the steps of :mod:`fltune.stages.design.steps` chained, and the PARAMS dict assembled."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fltune.errors import InfeasibleError, InputError
from fltune.params import PARAMS_SCHEMA

__all__ = ["DesignResult", "design", "design_parameters"]


@dataclass
class DesignResult:
    """Outcome of :func:`design` (and of ``fltune.design``).

    Attributes
    ----------
    params : dict
        The parameter set (schema ``fltune-params/1``, docs/contracts.md): band-pass (Hz, SOS), K_s in
        (rad/s) per m/m and in the signal's unit, PID gains, F (N m), V (rad/s), H (s), deflection map
        (rad), margins and certificates.
    cases, gain, bandpass, joint_loop, joint_loop_w, joint_loop_L, steps
        The intermediate results of the named steps (for the plots and the report).
    """

    params: dict
    cases: list = field(default_factory=list)
    gain: object = None
    bandpass: object = None
    joint_loop: object = None
    joint_loop_w: np.ndarray = None
    joint_loop_L: np.ndarray = None
    steps: dict = field(default_factory=dict)   # the step results by name (plots, reports)

    def to_dict(self) -> dict:
        """The parameter set (what ``fltune design --json`` prints)."""
        return self.params

    def figures(self) -> dict:
        """The design plots as matplotlib figures, by file stem: strain-loop Bode with GM/PM, Nyquist,
        root locus, damping against K_s, joint-loop |S| and |T|, band-pass, offset map."""
        from fltune.design_plots import design_figures
        return design_figures(self)


def design_parameters(model, **options) -> dict:
    """Model -> the PARAMS dict (every contract key of docs/contracts.md plus margins, poles, certificates,
    per-payload tables, warnings, the embedded model dict, fltune_version, input_hash).

    Parameters
    ----------
    model : fltune.model.Model
    **options : see :data:`fltune.stages.design.DEFAULT_OPTIONS` (unknown keys raise InputError).

    Raises
    ------
    InfeasibleError : the band-pass or the strain gain cannot meet the specification (the message says
        what to change).
    """
    return design(model, **options).params


def _human_band(robot, opt) -> float:
    human = opt["human_band_hz"]
    if human is None:
        human = (robot.requirements or {}).get("human_band_hz", 2.3)
        if isinstance(human, bool) or not isinstance(human, (int, float)) \
                or not 0.0 < float(human) < math.inf:
            raise InputError(f"must be a positive finite frequency in Hz, got {human!r}",
                             field="requirements.human_band_hz", source=robot.source or None)
    return float(human)


def design(model, progress=None, **options) -> DesignResult:
    """Same as :func:`design_parameters` but keeps the step results (for plots and reports).

    Steps (docs/design.md): payload set -> joint gains -> modes -> band -> strain loops ->
    certificates -> K_s -> margins -> deflection map. ``progress`` (optional, an object with a
    ``step(name)`` context manager, e.g. ``fltune.cli.progress.StepProgress``) reports each step as it
    starts and ends (:mod:`fltune.stages.design.reported`); nothing is reported before the options
    and the requirements are validated.
    """
    from fltune.stages.design import steps as S
    from fltune.stages.design.options import validate_options
    from fltune.stages.design.checks import global_checks
    from fltune.stages.design.tables import per_payload_table, poles_table, nominal_damping_warning
    from fltune.strain_signal import robot_signal, strain_gain_in_m_per_m

    opt = validate_options(options)
    robot = model.robot
    cs = robot.controller
    fs = float(cs.sample_rate_hz)
    T = 1.0 / fs
    F, V, H = float(cs.torque_limit_nm), float(cs.velocity_limit_rad_s), float(cs.time_constant_s)
    warnings: list[str] = list(getattr(model, "warnings", []) or [])
    human = _human_band(robot, opt)
    n_modes = opt["n_modes"]
    if n_modes is not None and (int(n_modes) < 1 or int(n_modes) > len(model.basis)):
        raise InputError(f"must be between 1 and {len(model.basis)} (modes in the model), got {n_modes}",
                         field="--modes")
    delay = S.delay_samples_of(robot, opt["delay"])   # every sample of it, in every loop design builds
    signal = robot_signal(robot)
    from fltune.stages.design.reported import reported_steps
    S = reported_steps(S, progress)   # inputs validated: from here on each step reports (progress hook)

    ps = S.payload_set(model, int(opt["payload_points"]), n_modes)
    f1_clamped_max = max(pd.omega[0] for pd in ps.plants) / (2 * math.pi)
    if f1_clamped_max > fs / 8:
        raise InfeasibleError(
            f"first flexible mode {f1_clamped_max:.3g} Hz is above Nyquist/4 ({fs / 8:.3g} Hz): raise "
            f"controller.sample_rate to at least {8 * f1_clamped_max:.4g} Hz")
    g = S.joint_gains(robot, ps, opt, T, delay)
    warnings += g.warnings
    md = S.modes(ps, g, H, T, delay)
    bd = S.band(md, fs, int(opt["order"]), human, float(opt["band_ratio"]), masses=ps.masses)
    cases, gain_scale = S.strain_loops(ps, md, bd, T)
    cert = S.certificates(bd, cases)
    pd0 = ps.plants[ps.i_nom]
    spec_kw = dict(gm_db=float(opt["gm_db"]), pm_deg=float(opt["pm_deg"]),
                   vc_fraction=float(opt["vc_fraction"]), velocity_limit=V,
                   manoeuvre_rad=float(opt["manoeuvre_rad"]),
                   accel_limit=max(F - float(model.rigid.gravity_torque_nm), 0.0) / pd0.inertia,
                   sweep_points=int(opt["sweep_points"]))
    ks = S.strain_gain(cases, ps, cert, opt, strain_gain_in_m_per_m(robot), spec_kw, gain_scale, signal)
    warnings += ks.warnings
    K = ks.gain
    certified = abs(K) < cert.bound
    if not certified:
        warnings.append(f"|K_s| = {abs(K):.4g} exceeds the small-gain bound {cert.bound:.4g} (eqs. 33-35): "
                        "stability rests on the linear analysis (root locus, margins), not on the "
                        "small-gain certificate; use --certified to restrict K_s")
    per_payload, w_pp = per_payload_table(cases, md.first, bd.bp, ks.result, ks.spec, K)
    nom = per_payload[ps.i_nom]
    warnings += w_pp + nominal_damping_warning(nom, K)
    mg = S.margins(ps, g, H, T, delay, bd, K, F, bool(opt["circle"]))
    warnings += mg.warnings
    checks, w_chk = global_checks(model, ps, g, md, F, V, H)
    warnings += w_chk
    deflection = S.deflection_map(model)

    params = _assemble(model, opt, human, fs, bd, ks, cert, certified, per_payload, nom, g, deflection,
                       mg, cases, ps, checks, warnings, delay, signal, poles_table(cases[ps.i_nom], K))
    return DesignResult(params=params, cases=cases, gain=ks.result, bandpass=bd.bp, joint_loop=mg.loop,
                        joint_loop_w=mg.w, joint_loop_L=mg.L,
                        steps={"payload_set": ps, "joint_gains": g, "modes": md, "band": bd,
                               "certificates": cert, "strain_gain": ks, "margins": mg})


def _assemble(model, opt, human, fs, bd, ks, cert, certified, per_payload, nom, g, deflection, mg, cases,
              ps, checks, warnings, delay, signal, poles) -> dict:
    """The PARAMS dict (schema fltune-params/1, docs/contracts.md)."""
    from fltune import __version__
    from fltune.fileio import canonical_hash

    robot = model.robot
    cs = robot.controller
    K, gres, spec = ks.gain, ks.result, ks.spec
    model_dict = model.to_dict()
    opts_plain = {k: opt[k] for k in sorted(opt)}
    opts_plain["human_band_hz"] = human
    spc = float(signal.signal_per_strain)
    mj, mj0 = mg.nominal, mg.no_strain
    return {
        "schema": PARAMS_SCHEMA,
        "fltune_version": __version__,
        "input_hash": canonical_hash({"model": model_dict, "options": opts_plain}),
        "name": getattr(robot, "name", None),
        "sample_rate_hz": fs,
        "filter": bd.bp.to_dict(),
        "strain_feedback": {
            "gain": float(K),
            "gain_signal": float(K) / spc,
            "signal_unit": signal.unit,
            "signal_per_strain": spc,
            "signal_offset": float(signal.offset),
            "signal_sign": int(signal.sign),
            "small_gain_bound": float(cert.bound),
            "small_gain_bound_loose": float(cert.bound_loose),
            "small_gain_bound_continuous": float(cert.bound_continuous),
            "small_gain_bound_discrete": float(cert.bound_discrete),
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
            "optimum_nominal_payload": ks.optimum_nominal,
            "optimum_worst_payload": ks.optimum_worst,
            "source": ks.source,
            "user_gain": ks.user,
            "constraints": {"damping_floor": spec.damping_floor, "gm_db": spec.gm_db,
                            "pm_deg": spec.pm_deg, "vc_fraction": spec.vc_fraction,
                            "manoeuvre_rad": spec.manoeuvre_rad,
                            "manoeuvre_accel_rad_s2": spec.accel_limit,
                            "certified_only": bool(opt["certified"])},
        },
        "vbpsmc": {"kp": g.kp, "ki": g.ki, "kd": g.kd, "torque_limit": float(cs.torque_limit_nm),
                   "velocity_limit": float(cs.velocity_limit_rad_s),
                   "time_constant": float(cs.time_constant_s), "pid_source": g.source,
                   "pid_mode": g.mode, "pid_checks": g.checks, "pid_violations": g.violations,
                   "pid_auto": g.auto},
        "deflection": deflection,
        "gravity_compensation_nm": float(model.rigid.gravity_torque_nm),
        "actuator": {"peak_torque_nm": float(robot.joint.peak_torque_nm)},
        "design_model": {"delay_samples": int(delay)},
        "margins": {
            "joint_loop": {"gm_db": mj["gm_upper_db"], "gm_lower_db": mj["gm_lower_db"],
                           "pm_deg": mj["pm_deg"], "crossover_hz": mj["wgc_rad_s"] / (2 * math.pi),
                           "delay_margin_ms": 1e3 * mj["delay_margin_s"]},
            "joint_loop_worst_payload": mg.worst,
            "joint_loop_no_strain_feedback": {"gm_db": mj0["gm_upper_db"], "gm_lower_db": mj0["gm_lower_db"],
                                              "pm_deg": mj0["pm_deg"],
                                              "crossover_hz": mj0["wgc_rad_s"] / (2 * math.pi)},
            "strain_loop": {"gm_db": nom["strain_loop_gm_db"], "pm_deg": nom["strain_loop_pm_deg"]},
        },
        "certificates": {
            "small_gain": [{"payload_mass_kg": c.payload_mass, "bound": min(r["bound"], rd["bound"]),
                            "continuous": r, "discrete": rd}
                           for c, r, rd in zip(cases, cert.rows_continuous, cert.rows_discrete)],
            "circle": mg.circle,
            "circle_discrete": mg.circle_discrete,
        },
        "poles": poles,
        "per_payload": per_payload,
        "checks": checks,
        "design_options": opts_plain,
        "warnings": warnings,
        "model": model_dict,
    }
