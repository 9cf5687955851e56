"""The design plots of the judged parameter set, for verify's report.

verify receives a parameter set, not a :class:`fltune.stages.design.DesignResult`. The design plots
(:mod:`fltune.design_plots`) need the design's loops, so :func:`design_view` rebuilds them from the
set itself: the embedded model at the payloads of the set's ``per_payload`` table, the set's PID gains,
F/V/H, band-pass sections, K_s and delay, through the same design steps (:mod:`fltune.stages.design.steps`:
payload set, modes, strain loops, margins). It does not re-run the optimisers (auto PID, K_s, small
gain, circle criterion), so it costs a few seconds and draws the set that was judged, a hand-edited one
included. The design's own figures that the plots quote (sweep optimum, feasible maximum, small-gain
bound) come from the set. A caller that holds the DesignResult (``fltune tune``) can pass it instead
(``design_result``).
"""

from __future__ import annotations

import types

import numpy as np

__all__ = ["design_view", "design_pngs"]


def design_view(params: dict):
    """A DesignResult-shaped object for :mod:`fltune.design_plots`, rebuilt from ``params``.

    Parameters
    ----------
    params : dict
        A parameter set (``fltune design`` output, schema ``fltune-params/1``).

    Returns
    -------
    fltune.stages.design.DesignResult
        ``params`` is the judged set, with ``margins.joint_loop`` recomputed on the rebuilt loop.
    """
    import copy

    from fltune.stages.design import steps as S
    from fltune.stages.design.pipeline import DesignResult
    from fltune.filters import BandPass
    from fltune.linear import plant_data_from_model
    from fltune.model import Model

    model = Model.from_dict(params["model"], source="<params>.model")
    masses = [float(r["payload_mass_kg"]) for r in params["per_payload"]]
    n_modes = (params.get("design_options") or {}).get("n_modes")
    models = S.models_for_payloads(model, masses, n_modes)
    plants = [plant_data_from_model(m, n_modes) for m in models]
    m0 = float(model.robot.payload.mass_kg)
    i_nom = int(np.argmin([abs(m - m0) for m in masses]))
    ps = S.PayloadSet(masses, models, plants, i_nom)
    v = params["vbpsmc"]
    g = S.JointGains(float(v["kp"]), float(v["ki"]), float(v["kd"]), "params", "keep")
    fs = float(params["sample_rate_hz"])
    T, H = 1.0 / fs, float(v["time_constant"])
    delay = int((params.get("design_model") or {}).get("delay_samples", 1))
    md = S.modes(ps, g, H, T, delay)
    f = params["filter"]
    bp = BandPass(float(f["low_hz"]), float(f["high_hz"]), float(f["center_hz"]), int(f["order"]), fs,
                  np.asarray(f["sos"], dtype=float))
    bd = S.Band(bp, bp.digital_ss(), bp.analog_ss())
    cases, _ = S.strain_loops(ps, md, bd, T)
    sf = params["strain_feedback"]
    mg = S.margins(ps, g, H, T, delay, bd, float(sf["gain"]), float(v["torque_limit"]), False)
    view = copy.deepcopy({k: val for k, val in params.items() if k != "model"})
    view["model"] = params["model"]
    jl = view.setdefault("margins", {}).setdefault("joint_loop", {})
    jl.update({"gm_db": mg.nominal["gm_upper_db"], "pm_deg": mg.nominal["pm_deg"],
               "delay_margin_ms": 1e3 * mg.nominal["delay_margin_s"]})
    gain = types.SimpleNamespace(sign=int(sf["sign"]), feasible_max=float(sf["feasible_max_gain"]))
    return DesignResult(params=view, cases=cases, gain=gain, bandpass=bp, joint_loop=mg.loop,
                        joint_loop_w=mg.w, joint_loop_L=mg.L)


def design_pngs(params: dict | None, design_result=None, dpi: float = 90) -> tuple[dict, str]:
    """``({file name: PNG bytes}, note)`` of the design plots; empty with the reason in ``note`` when
    they cannot be drawn (no parameter set, or a set without the design's tables)."""
    from fltune.design_plots import design_plot_pngs
    from fltune.errors import FltuneError

    # a set verify can judge may still be one the design loops cannot be rebuilt from (a hand-edited,
    # unstable or non-finite set): the report then says why its design plots are missing
    expected = (KeyError, TypeError, ValueError, IndexError, ArithmeticError, RuntimeError, FltuneError,
                np.linalg.LinAlgError)
    if design_result is None:
        if not params:
            return {}, "No parameter set was given to the report: the design plots are left out."
        try:
            design_result = design_view(params)
        except expected as exc:
            return {}, (f"The design plots are left out: the design loops cannot be rebuilt from this parameter "
                        f"set ({type(exc).__name__}: {str(exc).splitlines()[0][:200] if str(exc) else ''}).")
    try:
        return design_plot_pngs(design_result, dpi=dpi), ""
    except expected as exc:
        return {}, f"The design plots are left out: {type(exc).__name__}: {str(exc).splitlines()[0][:200] if str(exc) else ''}."
