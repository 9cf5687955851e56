"""Design plots: strain-loop Bode and Nyquist, root locus, damping vs K_s, joint-loop |S| and |T|,
deflection map. Each builder returns a matplotlib figure with a caption, units and readable names;
:func:`design_plot_pngs` gives ``{file name: PNG bytes}`` for reports (verify/tune embed them),
:func:`write_design_plots` writes the files. matplotlib is imported inside the functions.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PLOTS", "design_figures", "design_plot_pngs", "write_design_plots"]

STRAIN_LOOP = "FL-VB-PSMC strain loop  L = -K_s BP(z) G(z)"
JOINT_LOOP = "VB-PSMC joint loop (broken at the torque, strain feedback closed)"


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _caption(fig, text: str) -> None:
    fig.text(0.01, 0.005, text, fontsize=7, ha="left", va="bottom", wrap=True)
    fig.subplots_adjust(bottom=0.2)


def _payload_cases(result):
    p = result.params
    cases = result.cases
    m0 = p["model"]["robot"]["payload"]["mass"]
    nom = min(cases, key=lambda c: abs(c.payload_mass - m0))
    mb = p["strain_feedback"].get("optimum_worst_payload", {}).get("binding_payload_mass_kg")
    if mb is None:
        pm = [r["strain_loop_pm_deg"] for r in p["per_payload"]]
        mb = p["per_payload"][int(np.argmin(pm))]["payload_mass_kg"]
    worst = min(cases, key=lambda c: abs(c.payload_mass - mb))
    return nom, worst


def strain_loop_bode(result):
    """Bode of the strain loop at the nominal and the worst payload, phase wrapped to (-180, 180],
    gain and phase margins marked."""
    from fltune.strain_gain import margins_from_response
    plt = _plt()
    K = result.params["strain_feedback"]["gain"]
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    for c, style, what in zip(_payload_cases(result), ("-", "--"), ("nominal", "worst")):
        L = -K * c.L1
        f = c.freq / (2 * np.pi)
        m = margins_from_response(L, c.freq)
        lab = f"{what} payload {c.payload_mass:g} kg: GM {m['gm_db']:.3g} dB, PM {m['pm_deg']:.3g} deg"
        line, = axs[0].semilogx(f, 20 * np.log10(np.abs(L)), style, label=lab)
        axs[1].semilogx(f, np.degrees(np.angle(L)), style, color=line.get_color())
        if math.isfinite(m["wgc_rad_s"]):
            fc = m["wgc_rad_s"] / (2 * np.pi)
            ph = np.degrees(np.angle(np.interp(m["wgc_rad_s"], c.freq, L.real)
                                     + 1j * np.interp(m["wgc_rad_s"], c.freq, L.imag)))
            axs[1].annotate(f"PM {m['pm_deg']:.3g} deg", (fc, ph), fontsize=7, color=line.get_color())
            axs[1].plot([fc], [ph], "o", color=line.get_color())
        if math.isfinite(m["wpc_rad_s"]):
            fp = m["wpc_rad_s"] / (2 * np.pi)
            axs[0].plot([fp, fp], [0, -m["gm_db"]], color=line.get_color(), lw=2)
            axs[0].annotate(f"GM {m['gm_db']:.3g} dB", (fp, -m["gm_db"]), fontsize=7,
                            color=line.get_color())
    axs[0].axhline(0, color="k", lw=0.6)
    axs[1].axhline(-180, color="k", lw=0.6)
    axs[1].axhline(180, color="k", lw=0.6)
    axs[0].set_ylabel("magnitude |L| (dB)")
    axs[1].set_ylabel("phase of L (deg, wrapped)")
    axs[1].set_xlabel("frequency (Hz)")
    axs[0].set_title(f"{STRAIN_LOOP}, K_s = {K:.4g} (rad/s)/strain")
    axs[0].legend(fontsize=7)
    for a in axs:
        a.grid(True, which="both", alpha=0.4)
    _caption(fig, "Strain-loop Bode plot at the nominal payload and at the payload where the K_s "
                  "constraint binds. GM: distance below 0 dB at the -180 deg crossing; PM: distance "
                  "from -180 deg at the 0 dB crossover (dot).")
    return fig


def nyquist(result):
    """Nyquist plot of the strain loop at the nominal and the worst payload with the critical point."""
    plt = _plt()
    K = result.params["strain_feedback"]["gain"]
    fig, ax = plt.subplots(figsize=(6.5, 6.2))
    for c, style, what in zip(_payload_cases(result), ("-", "--"), ("nominal", "worst")):
        L = -K * c.L1
        line, = ax.plot(L.real, L.imag, style, label=f"{what} payload {c.payload_mass:g} kg (w > 0)")
        ax.plot(L.real, -L.imag, ":", color=line.get_color(), lw=0.8)
    ax.plot([-1], [0], "r+", ms=14, mew=2, label="critical point -1")
    t = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.6, label="unit circle")
    ax.set_xlim(-2.5, 1.5)
    ax.set_ylim(-2, 2)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L (1)")
    ax.set_ylabel("Im L (1)")
    ax.set_title(f"Nyquist: {STRAIN_LOOP}")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.4)
    _caption(fig, "Nyquist plot of the strain loop (dotted: negative frequencies). Stability: no "
                  "encirclement of -1 (the open loop is stable).")
    return fig


def _worst_damping_sweep(result, kmax, n=120):
    g = result.gain
    ks = np.linspace(0.0, kmax, n)
    return ks, np.array([min(c.zeta1(g.sign * k) for c in result.cases) for k in ks])


def root_locus(result):
    """Root locus over |K_s| with the chosen K_s, the sweep optimum and the constraint boundary."""
    plt = _plt()
    sf = result.params["strain_feedback"]
    K, g = sf["gain"], result.gain
    kmax = max(abs(g.feasible_max), abs(K)) * 2.0
    gains = np.linspace(0.0, kmax, 300)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))

    def s_of(c, k):
        p = c.loop.poles(k)
        return np.log(p[np.abs(p) > 1e-12].astype(complex)) / c.loop.dt

    marks = [(K, "x", "chosen K_s"), (sf["sweep_best_gain"], "o", "sweep optimum"),
             (g.feasible_max, "s", f"constraint boundary ({sf['optimum_worst_payload']['limit_constraint']})")]
    for c in result.cases:
        s = np.concatenate([s_of(c, g.sign * k) for k in gains])
        line, = ax.plot(s.real, s.imag / (2 * np.pi), ".", ms=1.5, label=f"payload {c.payload_mass:g} kg")
    for k, mk, lab in marks:
        for j, c in enumerate(result.cases):
            s = s_of(c, k)
            ax.plot(s.real, s.imag / (2 * np.pi), mk, color="k", mfc="none", ms=7,
                    label=f"{lab}: K_s = {k:.4g}" if j == 0 else None)
    w1 = max(c.w1 for c in result.cases)
    ax.set_xlim(-1.2 * w1, 0.1 * w1)
    ax.set_ylim(0, 1.6 * w1 / (2 * np.pi))
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s / 2 pi (Hz)")
    ax.set_title(f"Root locus of the {STRAIN_LOOP.split('  ')[0]} over K_s = 0..{kmax:.4g} (sign {g.sign:+d})")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, alpha=0.4)
    _caption(fig, "Closed-loop poles (s = ln z / T) of the discrete design loop for each payload as "
                  "K_s grows. x: chosen K_s; o: dense-sweep optimum; square: the largest K_s that meets "
                  "every constraint at every payload.")
    return fig


def damping_vs_gain(result):
    """Worst-case first-mode damping over the whole sweep with the binding limit drawn."""
    plt = _plt()
    sf = result.params["strain_feedback"]
    K, g = sf["gain"], result.gain
    user = (sf.get("user_gain") or {}).get("gain")
    kmax = 1.6 * max(abs(g.feasible_max), abs(K), abs(user or 0.0), sf["small_gain_bound"])
    ks, zs = _worst_damping_sweep(result, kmax)
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(ks, zs, "-", label="worst-case first-mode damping ratio over the payloads")
    ax.axvspan(abs(g.feasible_max), kmax, color="r", alpha=0.08)
    ax.axvline(abs(g.feasible_max), color="r", lw=1.5,
               label=f"binding limit: {sf['optimum_worst_payload']['limit_constraint']} at "
                     f"{abs(g.feasible_max):.4g}")
    ax.axvline(abs(K), color="k", ls="--", label=f"chosen K_s = {K:.4g}")
    ax.axvline(abs(sf["sweep_best_gain"]), color="C2", ls="-.",
               label=f"sweep optimum {sf['sweep_best_gain']:.4g}")
    ax.axvline(sf["small_gain_bound"], color="g", ls=":", label=f"small-gain bound {sf['small_gain_bound']:.4g}")
    if user is not None:
        ax.axvline(abs(user), color="m", ls=":", label=f"robot file K_s = {user:.4g}")
    ax.set_xlabel("|K_s| ((rad/s) per unit strain)")
    ax.set_ylabel("damping ratio (1)")
    ax.set_title("FL-VB-PSMC: first-mode damping versus strain gain")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.4)
    _caption(fig, "Worst-case (over the payload range) first-mode damping ratio of the discrete loop "
                  "versus |K_s|; shaded: K_s that violate a design constraint at some payload.")
    return fig


def joint_sensitivity(result):
    """|S| and |T| of the joint loop with their peaks; the delay margin in ms in the title."""
    plt = _plt()
    L = result.joint_loop_L
    w = result.joint_loop_w
    S = 1.0 / (1.0 + L)
    Tc = L / (1.0 + L)
    f = w / (2 * np.pi)
    mj = result.params["margins"]["joint_loop"]
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for y, lab in ((S, "|S| = |1/(1+L)|"), (Tc, "|T| = |L/(1+L)|")):
        db = 20 * np.log10(np.abs(y))
        i = int(np.argmax(db))
        line, = ax.semilogx(f, db, label=f"{lab}, peak {db[i]:.3g} dB at {f[i]:.3g} Hz")
        ax.plot([f[i]], [db[i]], "o", color=line.get_color())
    ax.axhline(6.0, color="0.5", ls=":", lw=0.8, label="6 dB")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("magnitude (dB)")
    ax.set_title(f"{JOINT_LOOP}\nGM {mj['gm_db']:.3g} dB, PM {mj['pm_deg']:.3g} deg, delay margin "
                 f"{mj.get('delay_margin_ms', math.nan):.3g} ms", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.4)
    _caption(fig, "Sensitivity |S| and complementary sensitivity |T| of the joint loop at the nominal "
                  "payload. Delay margin: extra loop delay that removes the phase margin (PM/crossover).")
    return fig


def filter_bode(result):
    """Band-pass Bode (the filter alone)."""
    plt = _plt()
    p = result.params
    f = np.logspace(-1, np.log10(0.49 * p["sample_rate_hz"]), 2000)
    h = result.bandpass.response(f)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    axs[0].semilogx(f, 20 * np.log10(np.abs(h)), label="band-pass BP(z)")
    for x in (p["filter"]["low_hz"], p["filter"]["high_hz"]):
        axs[0].axvline(x, color="0.5", ls=":")
    axs[1].semilogx(f, np.degrees(np.angle(h)))
    axs[0].set_ylabel("magnitude (dB)")
    axs[1].set_ylabel("phase (deg, wrapped)")
    axs[1].set_xlabel("frequency (Hz)")
    axs[0].set_title(f"Strain band-pass {p['filter']['low_hz']:.3g}-{p['filter']['high_hz']:.3g} Hz")
    for a in axs:
        a.grid(True, which="both", alpha=0.4)
    _caption(fig, "Band-pass on the strain (eq. 32); dotted: band edges.")
    return fig


def offset_map(result):
    """Deflection offset theta_e(theta_d): exact table, first order, payload schedule rows."""
    plt = _plt()
    d = result.params["deflection"]
    th = np.asarray(d["table"]["theta_rad"])
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(np.degrees(th), np.degrees(d["table"]["offset_rad"]), lw=2, label="exact table, nominal payload")
    ax.plot(np.degrees(th), np.degrees(d["coefficient_rad"] * np.cos(th)), "--",
            label="first order c cos(theta_d)")
    sch = d.get("payload_schedule")
    if sch:
        for m, row in zip(sch["payload_kg"], sch["offset_rad"]):
            ax.plot(np.degrees(th), np.degrees(row), color="0.6", lw=0.7)
        ax.plot([], [], color="0.6", lw=0.7, label=f"schedule rows {sch['payload_kg'][0]:g}-"
                                                    f"{sch['payload_kg'][-1]:g} kg ({len(sch['payload_kg'])})")
    ax.set_xlabel("commanded angle theta_d (deg)")
    ax.set_ylabel("offset theta_e (deg)")
    ax.set_title("Deflection compensation (eq. 15)")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.4)
    _caption(fig, "Joint offset that puts the gravity-deflected tip on the commanded ray; grey: the "
                  "rows of the payload schedule (set_payload interpolates between them).")
    return fig


#: file name -> builder
PLOTS = {"bode.png": strain_loop_bode, "nyquist.png": nyquist, "root_locus.png": root_locus,
         "damping_vs_gain.png": damping_vs_gain, "joint_sensitivity.png": joint_sensitivity,
         "filter_bode.png": filter_bode, "offset_map.png": offset_map}


def design_figures(result) -> dict:
    """``{file name: matplotlib figure}`` of a :class:`fltune.stages.design.DesignResult`."""
    return {name: build(result) for name, build in PLOTS.items()}


def design_plot_pngs(result, dpi: float = 110) -> dict:
    """``{file name: PNG bytes}`` (deterministic bytes, fltune.plotting.png_bytes), for HTML reports."""
    from fltune.plotting import png_bytes
    return {name: png_bytes(build(result), dpi) for name, build in PLOTS.items()}


def write_design_plots(result, out_dir) -> list:
    """Write every design plot as PNG into ``out_dir``; returns the paths."""
    from pathlib import Path
    from fltune.plotting import save_png
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [save_png(build(result), out / name, dpi=110) for name, build in PLOTS.items()]
