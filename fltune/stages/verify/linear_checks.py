"""Linear checks of a parameter set: the discrete closed loop, margins, filter band, certificates.

Recomputed here through :mod:`fltune.linear` (E5's LTI models) from the PARAMS content, independently
of what design reported, for the nominal payload and for the ends of ``payload.mass_range``:

- closed-loop poles of the discrete loop (ZOH plant, exact discrete unsaturated VB-PSMC, discrete
  band-pass and K_s as in the PARAMS): all inside the unit circle, damping ratio of every pole through
  ``s = ln(z)/T`` (poles at z = 0 count as critically damped), the first flexible mode's damping;
  the same with the one-sample computation delay;
- joint-loop margins (loop broken at the torque, strain feedback closed inside; the gain margin is the
  upper one, crossings with |L| < 1, as in design) and strain-loop margins
  (``-K_s BP G`` broken at v_c), from the frequency response on a dense grid up to Nyquist
  (:func:`fltune.strain_gain.margins_from_response`);
- the band-pass contains the first flexible mode of the joint-controlled link (K_s = 0) for every payload;
- check kinds (:mod:`fltune.stages.verify.checks`): the band, the strain-loop margins and the pole damping
  floor restate design's own constraints on the same model (``restated``); stability with and without
  the delay, the first-mode damping and the joint-loop margins are ``linear``;
- the small-gain and circle-criterion status as design recorded them (informational: the paper's own
  K_s is not small-gain certified in general, and the circle criterion cannot certify a PID with an
  integrator globally).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .checks import Check, check_min, check_true

__all__ = ["loop_analysis", "linear_checks", "payload_masses"]


def payload_masses(robot) -> list[float]:
    """Nominal payload first, then the ends of ``payload.mass_range`` (distinct values), kg."""
    out = [float(robot.payload.mass_kg)]
    rng = robot.payload.mass_range_kg
    if rng:
        for m in rng:
            if all(abs(m - o) > 1e-12 for o in out):
                out.append(float(m))
    return out


_BP_CACHE: dict = {}


def _sos_key(params: dict) -> tuple:
    f = params["filter"]
    sos = np.asarray(f["sos"], dtype=float)
    return sos.shape, sos.tobytes(), float(params["sample_rate_hz"])


def _bandpass(params: dict):
    """The band-pass the runtime runs: the SOS, with its own -3 dB edges (not the file's labels).

    Cached per SOS and sample rate (the edges are a brentq search on the SOS response)."""
    from fltune.filters import BandPass
    from fltune.params import sos_band_edges
    key = ("bp",) + _sos_key(params)
    hit = _BP_CACHE.get(key)
    if hit is None:
        sos = np.asarray(params["filter"]["sos"], dtype=float)
        fs = float(params["sample_rate_hz"])
        lo, hi, _ = sos_band_edges(sos, fs)
        hit = BandPass(lo, hi, math.sqrt(lo * hi), 2 * int(sos.shape[0]), fs, sos)
        _BP_CACHE[key] = hit
        _trim(_BP_CACHE)
    return hit


def _trim(cache: dict, size: int = 32) -> None:
    while len(cache) > size:
        del cache[next(iter(cache))]


def _loop_blocks(params: dict, bp) -> tuple:
    """The numbers of the closed loop that come from the parameter set alone, computed once per set:
    the discrete controller's (A, B, C, D) (:func:`fltune.linear.controller_dss`), the band-pass's
    (:meth:`fltune.filters.BandPass.digital_ss`; None without a filter)."""
    v = params["vbpsmc"]
    gains = tuple(float(v[k]) for k in ("kp", "ki", "kd", "time_constant"))
    T = 1.0 / float(params["sample_rate_hz"])
    key = ("blocks", gains, T) + (_sos_key(params) if bp is not None else ())
    hit = _BP_CACHE.get(key)
    if hit is None:
        from fltune.linear import controller_dss
        c = controller_dss(*gains, T)
        ctrl = tuple(np.asarray(x, float) for x in (c.A, c.B, c.C, c.D))
        bpm = None
        if bp is not None:
            f = bp.digital_ss()
            bpm = tuple(np.asarray(x, float) for x in (f.A, f.B, f.C, f.D))
        hit = (ctrl, bpm)
        _BP_CACHE[key] = hit
        _trim(_BP_CACHE)
    return hit


def _sos_edges(params: dict) -> tuple[float, float]:
    bp = _bandpass(params)
    return bp.low_hz, bp.high_hz


def _oscillatory(poles: np.ndarray, T: float):
    from fltune.linear import damping_of_poles
    z = np.asarray(poles, complex)
    keep = np.abs(z) > 1e-8
    wn, zeta = damping_of_poles(z[keep], T)
    osc = np.abs(np.log(z[keep]).imag) > 1e-9
    return wn, zeta, osc


def loop_analysis(model, params: dict, *, delay: int | bool = 0, n_grid: int = 3000,
                  margins: bool = True, interconnect: bool | None = None) -> dict[str, Any]:
    """Discrete closed-loop analysis of one model (one payload) with the PARAMS gains.

    ``interconnect`` (default: only when ``margins``): build the loop with python-control's
    ``interconnect`` (:func:`fltune.linear.joint_system`, :func:`fltune.linear.strain_loop`); otherwise
    the same state matrices are assembled with numpy (:func:`fltune.linear.discrete_loop`, ~20x faster:
    what every robustness sample runs). Both give the same poles to rounding
    (``tests/test_loop_fast.py``). The margins need the python-control route.

    Returns
    -------
    dict: ``payload_mass_kg``, ``stable`` (all |z| < 1), ``spectral_radius``, ``min_damping_ratio``
    (over every pole with |z| > 1e-8), ``modes`` (oscillatory poles, upper half plane: ``frequency_hz``,
    ``damping_ratio``), ``first_mode_open_hz`` (joint-controlled first flexible mode at K_s = 0),
    ``first_mode_damping_ratio`` / ``first_mode_damping_ratio_open``, ``in_band`` (filter band contains
    it), ``joint_margins`` / ``strain_margins`` (``gm_db``, ``pm_deg``).
    """
    from fltune.linear import joint_loop, joint_system, plant_data_from_model, strain_loop
    from fltune.strain_gain import first_mode_damping, margins_from_response

    v = params["vbpsmc"]
    kp, ki, kd, H = (float(v[k]) for k in ("kp", "ki", "kd", "time_constant"))
    fs = float(params["sample_rate_hz"])
    T = 1.0 / fs
    ks = float(params["strain_feedback"]["gain"])
    pd = plant_data_from_model(model)
    has_filter = bool(params.get("filter", {}).get("sos"))
    bp = _bandpass(params) if has_filter else None
    if not has_filter:  # no band-pass: no strain feedback possible (K_s is then irrelevant)
        ks = 0.0
    if interconnect is None:
        interconnect = margins
    if interconnect:
        js = joint_system(pd, kp, ki, kd, H, T=T, delay=delay)
        if has_filter:
            bp_ss = bp.digital_ss()
            sl = strain_loop(js, bp_ss)
            p_open = sl.poles(0.0)
            p_cl = sl.poles(ks)
        else:
            p_open = p_cl = js.poles()
    else:
        from fltune.linear import discrete_loop
        ctrl, bpm = _loop_blocks(params, bp)
        dl = discrete_loop(pd, ctrl, T, delay=delay, bandpass=bpm)
        p_open = dl.poles(0.0 if has_filter else None)
        p_cl = dl.poles(ks) if has_filter else p_open
    # joint-controlled first flexible mode at K_s = 0: the oscillatory pole nearest the clamped mode 1
    wn_o, z_o, osc_o = _oscillatory(p_open, T)
    w_cl1 = model.basis[0].omega_rad_s
    cand = np.nonzero(osc_o)[0]
    w1 = float(wn_o[cand[np.argmin(np.abs(np.log(wn_o[cand] / w_cl1)))]]) if cand.size else w_cl1
    w2 = model.basis[1].omega_rad_s if len(model.basis) > 1 else math.inf
    rho = math.sqrt(w2 / w1) if math.isfinite(w2) and w2 > w1 else 3.0
    region = (w1 / rho, w1 * rho)
    wn, zeta, osc = _oscillatory(p_cl, T)
    upper = np.log(np.asarray(p_cl, complex)[np.abs(p_cl) > 1e-8]).imag > 1e-9
    modes = sorted(({"frequency_hz": float(a / (2 * math.pi)), "damping_ratio": float(b)}
                    for a, b, u in zip(wn, zeta, upper) if u), key=lambda d: d["frequency_hz"])
    out = {
        "payload_mass_kg": float(model.robot.payload.mass_kg),
        "delay_samples": int(delay),
        "stable": bool(np.max(np.abs(p_cl)) < 1.0),
        "spectral_radius": float(np.max(np.abs(p_cl))),
        "min_damping_ratio": float(np.min(zeta)) if zeta.size else 1.0,
        "modes": modes,
        "first_mode_open_hz": w1 / (2 * math.pi),
        "first_mode_clamped_hz": float(model.basis[0].frequency_hz),
        "first_mode_damping_ratio": first_mode_damping(p_cl, T, region),
        "first_mode_damping_ratio_open": first_mode_damping(p_open, T, region),
        "in_band": bool(bp.low_hz <= w1 / (2 * math.pi) <= bp.high_hz) if bp else False,
        "filter_gain_at_mode": float(abs(bp.response(w1 / (2 * math.pi))[0])) if bp else math.nan,
    }
    if not margins:
        return out
    if not interconnect:
        raise ValueError("loop_analysis: the margins need interconnect=True")
    # margins on a dense log grid up to Nyquist
    w = np.logspace(math.log10(0.05), math.log10(0.999 * math.pi * fs), n_grid)
    zg = np.exp(1j * w * T)
    jl = joint_loop(pd, kp, ki, kd, H, T=T, delay=delay, strain_feedback=ks * bp_ss if ks != 0 else None)
    jm = margins_from_response(np.asarray(jl(zg)).reshape(-1), w)
    sm = margins_from_response(-ks * np.asarray(sl.loop()(zg)).reshape(-1), w) if ks != 0 else \
        {"gm_db": math.inf, "pm_deg": math.inf}
    out.update({
        "joint_margins": {"gm_db": jm["gm_upper_db"], "gm_lower_db": jm["gm_lower_db"],
                          "pm_deg": jm["pm_deg"]},
        "strain_margins": {"gm_db": sm["gm_db"], "pm_deg": sm["pm_deg"]},
    })
    return out


def linear_checks(models: list, params: dict, req) -> tuple[dict[str, Any], list[Check]]:
    """Run :func:`loop_analysis` for every model (nominal first) with and without the delay; checks.

    Parameters
    ----------
    models : list of fltune.model.Model, nominal payload first.
    params : the PARAMS dict.
    req : :class:`fltune.stages.verify.requirements.Requirements`.
    """
    cases = [loop_analysis(m, params) for m in models]
    delayed = [loop_analysis(m, params, delay=True, margins=False) for m in models]
    checks: list[Check] = []

    def add_min(name, value, limit, unit, detail, kind="linear"):  # a disabled requirement (None) is skipped
        if limit is not None:
            checks.append(check_min(name, value, limit, unit, detail, kind=kind))
    fmt = lambda c: f"payload {c['payload_mass_kg']:g} kg"  # noqa: E731
    checks.append(check_true("linear.stable", all(c["stable"] for c in cases),
                             "discrete closed loop, every payload: max |z| = "
                             + ", ".join(f"{c['spectral_radius']:.6f}" for c in cases), kind="linear"))
    checks.append(check_true("linear.stable_with_delay", all(c["stable"] for c in delayed),
                             "same with a one-sample torque delay", kind="linear"))
    worst = min(cases, key=lambda c: c["min_damping_ratio"])
    add_min("linear.min_damping_ratio", worst["min_damping_ratio"],
            req["min_damping_ratio"], "1", f"every closed-loop pole, worst: {fmt(worst)}",
            kind="restated")       # design's damping floor on the same model
    ks = float(params["strain_feedback"]["gain"])
    if ks != 0.0:
        worst1 = min(cases, key=lambda c: c["first_mode_damping_ratio"])
        add_min("linear.first_mode_damping_ratio", worst1["first_mode_damping_ratio"],
                req["first_mode_damping_ratio"], "1",
                f"first flexible mode with K_s = {ks:g}, worst: {fmt(worst1)} "
                f"(open loop {worst1['first_mode_damping_ratio_open']:.4f})")
        checks.append(check_true("linear.filter_band_contains_first_mode", all(c["in_band"] for c in cases),
                                 "band {:.3g}-{:.3g} Hz (-3 dB edges of filter.sos); first mode "
                                 "(K_s = 0): ".format(*_sos_edges(params))
                                 + ", ".join(f"{c['first_mode_open_hz']:.3f} Hz ({fmt(c)})" for c in cases),
                                 kind="restated"))
        wsm = min(cases, key=lambda c: c["strain_margins"]["gm_db"])
        add_min("linear.strain_gain_margin_db", wsm["strain_margins"]["gm_db"],
                req["strain_gain_margin_db"], "dB", f"-K_s BP G at v_c, worst: {fmt(wsm)}", kind="restated")
        wsp = min(cases, key=lambda c: c["strain_margins"]["pm_deg"])
        add_min("linear.strain_phase_margin_deg", wsp["strain_margins"]["pm_deg"],
                req["strain_phase_margin_deg"], "deg", f"worst: {fmt(wsp)}", kind="restated")
    wjm = min(cases, key=lambda c: c["joint_margins"]["gm_db"])
    add_min("linear.joint_gain_margin_db", wjm["joint_margins"]["gm_db"],
            req["joint_gain_margin_db"], "dB",
            f"loop broken at the torque, strain loop closed, worst: {fmt(wjm)}")
    wjp = min(cases, key=lambda c: c["joint_margins"]["pm_deg"])
    add_min("linear.joint_phase_margin_deg", wjp["joint_margins"]["pm_deg"],
            req["joint_phase_margin_deg"], "deg", f"worst: {fmt(wjp)}")
    sf = params.get("strain_feedback", {})
    info = {
        "cases": cases,
        "cases_with_delay": delayed,
        "small_gain": {"bound": sf.get("small_gain_bound"), "certified": sf.get("certified"),
                       "gain": ks, "source": "design (PARAMS strain_feedback)"},
        "circle_criterion": params.get("circle_criterion", params.get("certificates", {}).get("circle")
                                       if isinstance(params.get("certificates"), dict) else None),
    }
    return info, checks
