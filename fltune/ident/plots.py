"""Plots of identification fits: data against fit, residuals, friction map (matplotlib, Agg).

Files are written atomically by :func:`fltune.plotting.save_png` (PNG bytes rendered in memory, then
:func:`fltune.fileio.atomic_write_bytes`); no timestamp metadata, so the same fit gives the same
bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_modal_fit", "plot_motor_fit"]


def _figure(rows: int):
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(rows, 1, figsize=(8.0, 2.6 * rows + 0.6), sharex=False)
    return plt, fig, np.atleast_1d(axes)


def _save(plt, fig, path) -> Path:
    from fltune.plotting import save_png
    fig.tight_layout()
    return save_png(fig, path, dpi=110)


def plot_modal_fit(fit, path, title: str = "strain ring-down") -> Path:
    """Data vs fit and residual of a :class:`fltune.ident.modal_fit.ModalFit` -> PNG at ``path``."""
    plt, fig, ax = _figure(2)
    t = fit.t
    ambient = getattr(fit, "excitation", "ringdown") == "ambient"
    k, unit = (1.0 / fit.y.std() if fit.y.std() > 0 else 1.0, "normalised") if ambient \
        else (1e6, "microstrain")
    what = "autocorrelation" if ambient else "strain"
    ax[0].plot(t, fit.y * k, lw=0.6, color="0.55", label="measured")
    ax[0].plot(t, fit.y_fit * k, lw=0.9, color="C0", label="fit")
    txt = ", ".join(f"f{i + 1} = {m.frequency_hz:.4g} Hz, zeta{i + 1} = {m.damping_ratio:.3g}"
                    for i, m in enumerate(fit.modes[:3]))
    ax[0].set_title(f"{title}: {txt}", fontsize=8)
    ax[0].set_ylabel(f"{what} [{unit}]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, (fit.y - fit.y_fit) * k, lw=0.5, color="C3")
    ax[1].set_title(f"residual: RMS {fit.residual_rms * k:.3g} {unit}, SNR {fit.snr_db:.1f} dB, "
                    f"R^2 {fit.r_squared:.4f}", fontsize=8)
    ax[1].set_ylabel(f"residual [{unit}]")
    ax[1].set_xlabel("lag [s]" if ambient else "time [s]")
    return _save(plt, fig, path)


def plot_motor_fit(fit, path, title: str = "motor log") -> Path:
    """Filtered torque vs model torque, residual and friction map of a MotorFit -> PNG."""
    plt, fig, ax = _figure(3)
    t = fit.t
    u = fit.used
    idx = np.flatnonzero(u)
    win = slice(int(idx[0]), int(idx[-1]) + 1)   # drop the filter start-up at both ends
    ax[0].plot(t[win], fit.torque_filtered[win], lw=0.7, color="0.5", label="measured (filtered)")
    ax[0].plot(t[win], fit.torque_model[win], lw=0.8, color="C0",
               label="J th'' + b th' + Fc sgn th'" + (" + c cos th" if fit.gravity_torque_nm
                                                      is not None else ""))
    ax[0].set_title(f"{title}: J = {fit.inertia_kg_m2:.4g} kg m^2, b = {fit.viscous_nm_s_rad:.4g} "
                    f"N m s/rad, Fc = {fit.coulomb_nm:.4g} N m (cut-off {fit.cutoff_hz:.3g} Hz)",
                    fontsize=8)
    ax[0].set_ylabel("torque [N m]")
    ax[0].legend(loc="upper right", fontsize=7)
    r = np.where(u, fit.torque_filtered - fit.torque_model, np.nan)
    ax[1].plot(t, r, lw=0.5, color="C3")
    ax[1].set_title(f"residual on the {int(u.sum())} samples used: RMS {fit.residual_rms_nm:.3g} "
                    f"N m, R^2 {fit.r_squared:.4f}", fontsize=8)
    ax[1].set_ylabel("residual [N m]")
    ax[1].set_xlabel("time [s]")
    fr = fit.friction_measured
    ax[2].plot(fit.velocity[u], fr[u], ".", ms=1.0, color="0.5", label="tau - J th'' (- c cos th)")
    v = np.linspace(float(np.min(fit.velocity[u])), float(np.max(fit.velocity[u])), 400)
    ax[2].plot(v, fit.viscous_nm_s_rad * v + fit.coulomb_nm * np.sign(v), color="C0",
               label="b th' + Fc sgn th'")
    ax[2].set_xlabel("joint speed [rad/s]")
    ax[2].set_ylabel("friction torque [N m]")
    ax[2].legend(loc="upper left", fontsize=7)
    return _save(plt, fig, path)
