"""Joint (PID coupling) gains that hold the velocity bound V: ``fltune design --pid auto``.

VB-PSMC bounds the proxy velocity by V exactly (eq. 6); the joint follows the proxy through the PID
coupling (eq. 8). On the rigid joint ``J s^2 theta + b s theta = tau`` the joint speed's response to
a step of the proxy speed is the step response of (bench-models.md, "PID coupling")::

    T_c(s) = (kd s^2 + kp s + ki) / (J s^3 + (kd + b) s^2 + kp s + ki)

so the joint overshoots V by ``max_t y(t) - 1``. Auto chooses kp, ki, kd by pole placement
``J (s + p)(s^2 + 2 zeta w s + w^2)`` over a grid of (w, zeta, p/w) and keeps the candidate with the
highest rigid-loop gain crossover that meets, at once:

* overshoot ``max y - 1 <= requirements.velocity_tolerance`` (default 0.05);
* rigid joint loop ``L(s) = (kd s^2 + kp s + ki)/(J s^3 + b s^2)`` with the recipe's delay
  (``delay_samples`` T plus the zero-order hold's T/2) has PM >= 45 deg and GM >= 6 dB;
* joint bandwidth ``sqrt(kp/J) / 2 pi <= f1_min / bandwidth_ratio`` (``f1_min`` the lowest clamped
  first mode over the payload range; default ratio 2, the factor design has always warned about), so
  the flexible mode sits above the joint loop's band.

Among the candidates that pass, the stiffest coupling (largest kp) wins, then the smallest ki.

Design then checks the chosen gains on the full discrete loop with the flexible modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["coupling_velocity_peak_ratio", "pid_rule", "rigid_loop_margins", "AutoPID", "auto_pid",
           "pid_constraint_violations", "DEFAULT_CROSSOVER_RATIO"]

#: joint bandwidth sqrt(kp/J) <= lowest first mode / this (documented in docs/design.md)
DEFAULT_CROSSOVER_RATIO = 2.0


def pid_rule(inertia: float, bandwidth_rad_s: float, viscous: float = 0.0) -> tuple[float, float, float]:
    """PID suggestion on the rigid model ``J theta'' + b theta' = tau``: closed-loop characteristic
    polynomial ``(s + w_b)^3`` (triple real pole, bandwidth ~ w_b):
    ``kd = 3 J w_b - b``, ``kp = 3 J w_b^2``, ``ki = J w_b^3``. Returns (kp, ki, kd)."""
    J, w = inertia, bandwidth_rad_s
    return 3.0 * J * w * w, J * w ** 3, max(3.0 * J * w - viscous, 0.0)


def coupling_velocity_peak_ratio(inertia: float, viscous: float, kp: float, ki: float,
                                 kd: float) -> float:
    """Peak joint speed over V when the proxy velocity steps to V (rigid joint, unsaturated).

    The virtual coupling (eq. 8) drives the rigid joint ``J s^2 theta + b s theta = PID(theta_p -
    theta)``, so ``theta/theta_p = (kd s^2 + kp s + ki)/(J s^3 + (kd + b) s^2 + kp s + ki)``; the same
    transfer maps proxy velocity to joint velocity (eq. 6 bounds the proxy by V).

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
    from fltune.stages.design.recursion import step_response

    poles = np.roots([inertia, kd + viscous, kp, ki])
    slow = float(np.min(np.abs(poles.real[np.abs(poles.real) > 0]))) if np.any(poles.real) else 1.0
    t = np.linspace(0.0, 12.0 / slow, 20001)
    y = step_response([kd, kp, ki], [inertia, kd + viscous, kp, ki], t)   # as scipy.signal.step
    return float(np.max(y))


def rigid_loop_margins(inertia: float, viscous: float, kp: float, ki: float, kd: float,
                       delay_s: float) -> dict:
    """Margins of ``L(s) = (kd s^2 + kp s + ki) e^{-s delay} / (J s^3 + b s^2)``.

    ``delay_s`` is the loop delay (``delay_samples T + T/2`` for a sampled loop with a zero-order hold).
    Returns :func:`fltune.strain_gain.margins_from_response` plus ``crossover_hz`` and
    ``delay_margin_s`` (PM / crossover).
    """
    from fltune.strain_gain import margins_from_response

    w = np.logspace(-2, 5, 2500)
    s = 1j * w
    L = (kd * s ** 2 + kp * s + ki) / (inertia * s ** 3 + viscous * s ** 2) * np.exp(-s * delay_s)
    m = margins_from_response(L, w)
    wc = m["wgc_rad_s"]
    m["crossover_hz"] = wc / (2 * math.pi) if math.isfinite(wc) else math.nan
    m["delay_margin_s"] = math.radians(m["pm_deg"]) / wc if math.isfinite(wc) and wc > 0 else math.inf
    return m


def _peaks_fast(J, b, kp, ki, kd) -> float:
    """Step-response peak of T_c on a coarser grid (screening; the final figure is
    :func:`coupling_velocity_peak_ratio`)."""
    from fltune.stages.design.recursion import step_response

    poles = np.roots([J, kd + b, kp, ki])
    if np.any(poles.real >= 0):
        return math.inf
    t = np.linspace(0.0, 12.0 / float(np.min(-poles.real)), 2500)
    return float(np.max(step_response([kd, kp, ki], [J, kd + b, kp, ki], t)))   # as scipy.signal.step


def pid_constraint_violations(inertia, viscous, kp, ki, kd, *, velocity_tolerance, delay_s,
                              f1_min_hz, crossover_ratio=DEFAULT_CROSSOVER_RATIO, pm_deg=45.0,
                              gm_db=6.0) -> tuple[list[str], dict]:
    """The auto-PID constraints (module docstring) evaluated for given gains: (violations, figures)."""
    ratio = coupling_velocity_peak_ratio(inertia, viscous, kp, ki, kd)
    m = rigid_loop_margins(inertia, viscous, kp, ki, kd, delay_s)
    fig = {"velocity_peak_ratio": ratio, "pm_deg": m["pm_deg"], "gm_db": m["gm_upper_db"],
           "crossover_hz": m["crossover_hz"], "delay_margin_s": m["delay_margin_s"],
           "bandwidth_hz": math.sqrt(kp / inertia) / (2 * math.pi),
           "bandwidth_limit_hz": f1_min_hz / crossover_ratio}
    v = []
    if ratio - 1.0 > velocity_tolerance:
        v.append(f"velocity overshoot {100 * (ratio - 1):.1f} % > {100 * velocity_tolerance:g} %")
    if m["pm_deg"] < pm_deg:
        v.append(f"rigid joint-loop PM {m['pm_deg']:.3g} deg < {pm_deg:g} deg")
    if m["gm_upper_db"] < gm_db:
        v.append(f"rigid joint-loop GM {m['gm_upper_db']:.3g} dB < {gm_db:g} dB")
    if fig["bandwidth_hz"] > fig["bandwidth_limit_hz"] * (1 + 1e-9):
        v.append(f"joint bandwidth sqrt(kp/J) {fig['bandwidth_hz']:.3g} Hz > f1_min/{crossover_ratio:g} = "
                 f"{fig['bandwidth_limit_hz']:.3g} Hz (f1_min = {f1_min_hz:.3g} Hz, the lowest first flexible "
                 f"mode over payload.mass_range)")
    return v, fig


@dataclass(frozen=True)
class AutoPID:
    """Result of :func:`auto_pid`: gains, the figures they were chosen on, the pole placement."""
    kp: float
    ki: float
    kd: float
    velocity_peak_ratio: float
    pm_deg: float
    gm_db: float
    crossover_hz: float
    delay_margin_s: float
    natural_frequency_rad_s: float
    damping_ratio: float
    integral_pole_ratio: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def auto_pid(inertia: float, viscous: float, f1_min_hz: float, sample_period_s: float,
             delay_samples: int = 1, velocity_tolerance: float = 0.05,
             crossover_ratio: float = DEFAULT_CROSSOVER_RATIO, pm_deg: float = 45.0,
             gm_db: float = 6.0) -> AutoPID:
    """Choose kp, ki, kd meeting the constraints of the module docstring (highest crossover wins).

    Parameters
    ----------
    inertia, viscous : rigid joint J (kg m^2) and b (N m s/rad) at the nominal payload.
    f1_min_hz : lowest first flexible mode over the payload range, Hz.
    sample_period_s : T, s.
    delay_samples : torque delay of the recipe, samples (``controller.delay_samples``).
    velocity_tolerance : allowed joint-speed overshoot over V (fraction).

    Raises
    ------
    fltune.errors.InfeasibleError : no candidate of the grid meets every constraint.
    """
    from fltune.errors import InfeasibleError

    J, b = float(inertia), float(viscous)
    tau = (int(delay_samples) + 0.5) * float(sample_period_s)
    wb_max = 2 * math.pi * f1_min_hz / crossover_ratio          # sqrt(kp/J) cap, rad/s
    best = None
    for wb in np.geomspace(wb_max / 30.0, wb_max, 25)[::-1]:
        for pr in (0.05, 0.1, 0.2, 0.35):
            for zeta in (0.7, 0.85, 1.02, 1.3, 1.7, 2.2, 3.0, 4.0):
                # pole placement J (s + p)(s^2 + 2 zeta w s + w^2) with kp = J w^2 (1 + 2 zeta p/w) = J wb^2
                w = wb / math.sqrt(1.0 + 2.0 * zeta * pr)
                p = pr * w
                kd = J * (p + 2 * zeta * w) - b
                if kd < 0:
                    continue
                kp = J * (2 * zeta * w * p + w * w)
                ki = J * p * w * w
                if _peaks_fast(J, b, kp, ki, kd) - 1.0 > 0.9 * velocity_tolerance:
                    continue
                m = rigid_loop_margins(J, b, kp, ki, kd, tau)
                if not (m["pm_deg"] >= pm_deg + 2 and m["gm_upper_db"] >= gm_db + 1):
                    continue
                # same kp: the smaller integral gain wins (less wind-up in contact: verify measured the
                # collision recovery overshoot 0.028 rad against 0.049 with the larger one), then lower kd
                if best is None or (-ki, -kd) > (-best[0][1], -best[0][2]):
                    best = ((kp, ki, kd, w, zeta, pr), m)
                break   # higher zeta at this (wb, pr) only raises kd
        if best is not None:
            break
    if best is None:
        raise InfeasibleError(
            f"no PID gains hold the joint within V (1 + {velocity_tolerance:g}) with PM >= {pm_deg:g} "
            f"deg, GM >= {gm_db:g} dB at {delay_samples} sample(s) delay and bandwidth <= "
            f"{wb_max / (2 * math.pi):.3g} Hz: raise controller.sample_rate or give controller.pid")
    (kp, ki, kd, w, zeta, pr), m = best
    ratio = coupling_velocity_peak_ratio(J, b, kp, ki, kd)
    return AutoPID(kp=float(kp), ki=float(ki), kd=float(kd), velocity_peak_ratio=ratio,
                   pm_deg=m["pm_deg"], gm_db=m["gm_upper_db"], crossover_hz=m["crossover_hz"],
                   delay_margin_s=m["delay_margin_s"], natural_frequency_rad_s=float(w),
                   damping_ratio=float(zeta), integral_pole_ratio=float(pr))
