"""Synthetic measurement logs with a known truth (rehearsal data and test ground truth).

Closed forms, independent of the fitters in :mod:`fltune.ident.modal_fit` and
:mod:`fltune.ident.motor_fit`:

- strain ring-down with the joint held (clamped-payload modes, the model's ``basis``): after a tip
  tap of impulse ``I`` (N s) at ``t_event`` each modal coordinate is
  ``eta_j = I phi_j(L) / omega_dj * exp(-zeta_j omega_j tau) sin(omega_dj tau)``, after the release of
  a static tip load ``P`` (N) it starts from ``eta_j(0) = P phi_j(L) / omega_j**2`` at rest
  (free decay of a damped oscillator, closed form); strain = ``sum_j eps_j eta_j`` with
  ``eps_j = strain_per_modal_coordinate`` (eq. 12 of the paper with theta held);
- motor log: the rigid joint ``J theta'' + b theta' + Fc sgn(theta') = tau`` integrated with
  fixed-step RK4 under a Schroeder multisine torque held per sample (zero-order hold);
  ``sgn`` is regularised as ``tanh(theta'/v_eps)`` with ``v_eps = 1e-3 rad/s`` (stiction not
  modelled).

Noise: white Gaussian, standard deviation set from the requested SNR
``SNR_dB = 10 log10(mean(s**2) / sigma**2)`` with ``s`` the noise-free oscillatory part (strain) or
the joint torque (motor) over the whole log; then a DC offset and a linear drift are added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ModeTruth", "damped_modes", "strain_ringdown", "strain_ringdown_from_model",
           "add_noise", "multisine_fn", "rigid_joint_log", "format_csv", "SyntheticLog",
           "make_strain_log", "make_motor_log", "make_strain_log_sim", "make_motor_log_sim",
           "LOCKED_HUB_INERTIA_KG_M2", "ambient_response"]


@dataclass(frozen=True)
class ModeTruth:
    """One true mode of a synthetic ring-down: undamped natural frequency, damping ratio, and the
    strain component's initial cosine/sine amplitudes (m/m)."""
    frequency_hz: float
    damping_ratio: float
    cos_amplitude: float
    sin_amplitude: float



def _default_amplitude_nm(joint, inertia, viscous, coulomb, f_max_hz):
    """Default multisine amplitude, N m: ``4 F_c + 0.5 J (2 pi f_max) + b * (1 rad/s)``, at most half
    the actuator's peak torque (joint side, SI)."""
    amp = 4.0 * coulomb + inertia * (2 * math.pi * f_max_hz) * 0.5 + viscous * 1.0
    if math.isfinite(joint.peak_torque_nm):
        amp = min(amp, 0.5 * joint.peak_torque_nm)
    return amp

def damped_modes(t, modes, t_event: float = 0.0) -> np.ndarray:
    """Sum of damped sinusoids starting at ``t_event`` (zero before).

    ``y = sum exp(-zeta w tau) (a cos(w_d tau) + b sin(w_d tau))``, ``tau = t - t_event``,
    ``w_d = w sqrt(1 - zeta**2)``.
    """
    t = np.asarray(t, dtype=float)
    tau = t - t_event
    y = np.zeros_like(t)
    on = tau >= 0.0
    for m in modes:
        w = 2.0 * math.pi * m.frequency_hz
        wd = w * math.sqrt(1.0 - m.damping_ratio ** 2)
        e = np.exp(-m.damping_ratio * w * tau[on])
        y[on] += e * (m.cos_amplitude * np.cos(wd * tau[on]) + m.sin_amplitude * np.sin(wd * tau[on]))
    return y


def strain_ringdown(t, modes, t_event: float = 0.0) -> np.ndarray:
    """Alias of :func:`damped_modes` (noise-free strain of a ring-down)."""
    return damped_modes(t, modes, t_event)


def strain_ringdown_from_model(model, *, excitation: str = "tap", amplitude: float = 1e-4,
                               t_event: float = 0.2, n_modes: int | None = None) -> list[ModeTruth]:
    """True modes of a joint-held ring-down of ``model`` (clamped-payload basis).

    Parameters
    ----------
    model : fltune.model.Model
        Uses ``model.basis`` (frequency_hz, damping_ratio, strain_per_modal_coordinate,
        tip_displacement_per_modal_coordinate).
    excitation : {"tap", "release"}
        Tip impulse or release of a static tip load.
    amplitude : float
        Peak strain of the first mode's component, m/m (sets the impulse or the load).
    t_event : float
        Not used here (kept for symmetry); the caller passes it to :func:`damped_modes`.
    n_modes : int, optional
        Keep the first ``n_modes`` modes (default all of the basis).

    Returns
    -------
    list of ModeTruth
    """
    modes = list(model.basis)[: n_modes or None]
    out = []
    raw = []
    for m in modes:
        w = 2.0 * math.pi * m.frequency_hz
        z = m.damping_ratio
        wd = w * math.sqrt(1.0 - z * z)
        g = m.strain_per_modal_coordinate * m.tip_displacement_per_modal_coordinate
        if excitation == "tap":
            raw.append((0.0, g / wd))           # per unit impulse
        elif excitation == "release":
            c = g / w ** 2                       # per unit tip load
            raw.append((c, c * z * w / wd))      # eta(0) = c, eta'(0) = 0
        else:
            raise ValueError(f"excitation must be 'tap' or 'release', got {excitation!r}")
    a0 = math.hypot(*raw[0])
    scale = amplitude / a0 if a0 > 0 else 0.0
    for m, (a, b) in zip(modes, raw):
        out.append(ModeTruth(m.frequency_hz, m.damping_ratio, a * scale, b * scale))
    return out


def add_noise(y_clean, t, *, snr_db: float | None, offset: float = 0.0, drift: float = 0.0,
              seed: int = 0, reference=None):
    """Add white noise at ``snr_db`` (relative to ``mean(reference**2)``), an offset and a drift.

    Returns ``(y_noisy, sigma)``. ``reference`` defaults to ``y_clean``.
    """
    y_clean = np.asarray(y_clean, dtype=float)
    ref = y_clean if reference is None else np.asarray(reference, dtype=float)
    rng = np.random.default_rng(seed)
    if snr_db is None or not math.isfinite(snr_db):
        sigma = 0.0
    else:
        sigma = math.sqrt(float(np.mean(ref ** 2)) / 10.0 ** (snr_db / 10.0))
    t = np.asarray(t, dtype=float)
    y = y_clean + sigma * rng.standard_normal(y_clean.size) + offset + drift * (t - t[0])
    return y, sigma


def rigid_joint_log(t, torque, *, inertia: float, viscous: float, coulomb: float,
                    v_eps: float = 1e-3, theta0: float = 0.0, gravity_torque: float = 0.0,
                    feedback=None):
    """Integrate ``J th'' + b th' + Fc tanh(th'/v_eps) + c cos(th) = u`` from rest.

    ``u_k = torque[k] + feedback(theta_k, theta_dot_k)`` (``feedback`` optional, e.g. gravity
    compensation and a weak centring PD) is applied from ``t[k]`` to ``t[k+1]`` (zero-order hold,
    as a drive applies a commanded torque) and logged at ``t[k]``. Classical RK4 with enough
    sub-steps per sample that ``h (Fc/(J v_eps) + b/J) <= 0.5`` and at least 20 (stable; accurate
    to ~1e-9 relative). Returns ``(theta, theta_dot, u)`` at the samples ``t`` (rad, rad/s, N m).
    """
    t = np.asarray(t, dtype=float)
    tau = np.asarray(torque, dtype=float)
    T = float(np.median(np.diff(t)))
    stiff = coulomb / (inertia * v_eps) + viscous / inertia
    nsub = max(20, int(math.ceil(T * stiff / 0.5)))
    h = T / nsub
    J, b, Fc, c = float(inertia), float(viscous), float(coulomb), float(gravity_torque)

    def acc(th, w, u):
        return (u - b * w - Fc * math.tanh(w / v_eps) - c * math.cos(th)) / J

    theta = np.empty_like(t)
    omega = np.empty_like(t)
    applied = np.empty_like(t)
    th, w = float(theta0), 0.0
    for k in range(t.size):
        u = float(tau[k]) + (float(feedback(th, w)) if feedback is not None else 0.0)
        theta[k], omega[k], applied[k] = th, w, u
        if k == t.size - 1:
            break
        for _ in range(nsub):
            k1t, k1w = w, acc(th, w, u)
            k2t, k2w = w + 0.5 * h * k1w, acc(th + 0.5 * h * k1t, w + 0.5 * h * k1w, u)
            k3t, k3w = w + 0.5 * h * k2w, acc(th + 0.5 * h * k2t, w + 0.5 * h * k2w, u)
            k4t, k4w = w + h * k3w, acc(th + h * k3t, w + h * k3w, u)
            th += h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t)
            w += h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w)
    return theta, omega, applied


def multisine_fn(*, amplitude_nm: float = 1.0, f_min_hz: float = 0.2, f_max_hz: float = 3.0,
                 n_lines: int = 10, bias_nm: float = 0.0):
    """A Schroeder-phased multisine torque ``t -> tau`` (N m) with peak about ``amplitude_nm``."""
    freqs = np.linspace(f_min_hz, f_max_hz, n_lines)
    k = np.arange(1, n_lines + 1)
    phases = -np.pi * k * (k - 1) / n_lines
    grid = np.linspace(0.0, 20.0 / f_min_hz, 20001)
    peak = float(np.max(np.abs(np.sum(np.sin(2 * np.pi * freqs[:, None] * grid + phases[:, None]),
                                      axis=0))))
    w = 2 * np.pi * freqs
    gain = amplitude_nm / peak

    def fn(tt):
        return bias_nm + gain * float(np.sum(np.sin(w * tt + phases)))
    return fn


def format_csv(columns: dict[str, np.ndarray], precision: int = 10) -> str:
    """Deterministic CSV text: header row then ``%.{precision}g`` values."""
    names = list(columns)
    arrs = [np.asarray(columns[n], dtype=float) for n in names]
    lines = [",".join(names)]
    fmt = f"{{:.{precision}g}}"
    for row in zip(*arrs):
        lines.append(",".join(fmt.format(float(v)) for v in row))
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class SyntheticLog:
    """A synthetic log: CSV columns and the truth it was generated from."""
    columns: dict
    truth: dict


def make_strain_log(model, *, duration_s: float = 4.0, sample_rate_hz: float | None = None,
                    excitation: str = "tap", amplitude: float = 1e-4, t_event_s: float = 0.2,
                    snr_db: float | None = 30.0, offset: float = 0.0, drift_per_s: float = 0.0,
                    seed: int = 0, microstrain: bool = False, n_modes: int | None = None
                    ) -> SyntheticLog:
    """Joint-held strain ring-down of ``model`` (closed form, see module docstring).

    Parameters
    ----------
    model : fltune.model.Model
        Truth (clamped basis: frequencies, damping, strain and tip gains).
    duration_s, sample_rate_hz : float
        Log length (s) and rate (Hz; default the robot's controller rate).
    excitation : {"tap", "release"}
        Tip tap (impulse) or release of a static tip load at ``t_event_s``.
    amplitude : float
        Initial strain amplitude of mode 1, m/m.
    snr_db : float or None
        Noise level (see module docstring); None: no noise.
    offset, drift_per_s : float
        Gauge DC offset (m/m) and linear drift (m/m per s).
    seed : int
        Noise seed.
    microstrain : bool
        Write the ``strain`` column in microstrain.
    n_modes : int, optional
        Use the first ``n_modes`` modes of the basis (default all).
    """
    fs = float(sample_rate_hz or model.robot.controller.sample_rate_hz)
    n = int(round(duration_s * fs))
    t = np.arange(n) / fs
    modes = strain_ringdown_from_model(model, excitation=excitation, amplitude=amplitude,
                                       n_modes=n_modes)
    clean = damped_modes(t, modes, t_event=t_event_s)
    if excitation == "release":
        # static strain before the release equals the initial condition of the free decay
        pre = sum(m.cos_amplitude for m in modes)
        clean = np.where(t < t_event_s, pre, clean)
    y, sigma = add_noise(clean, t, snr_db=snr_db, offset=offset, drift=drift_per_s, seed=seed)
    scale = 1e6 if microstrain else 1.0
    truth = {"excitation": excitation, "t_event_s": t_event_s, "noise_std": sigma,
             "snr_db": snr_db, "offset": offset, "drift_per_s": drift_per_s, "seed": seed,
             "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                        "amplitude": math.hypot(m.cos_amplitude, m.sin_amplitude)}
                       for m in modes]}
    return SyntheticLog(columns={"time": t, "strain": y * scale}, truth=truth)


def make_motor_log(model, *, duration_s: float = 10.0, sample_rate_hz: float | None = None,
                   amplitude_nm: float | None = None, f_min_hz: float = 0.3,
                   f_max_hz: float = 4.0, snr_db: float | None = 30.0, seed: int = 0,
                   link_attached: bool = True, quantise_encoder: bool = True,
                   centring_hz: float = 0.2) -> SyntheticLog:
    """Motor log of the rigid joint under a multisine torque (closed form ODE, RK4).

    The joint inertia is ``model.rigid.inertia_kg_m2`` (link attached, valid for excitation well
    below the first mode) or ``hub + J_m N**2`` (link removed); friction from the robot file;
    with the link attached and gravity on, the gravity torque ``c cos(theta)`` acts and is
    compensated by the drive. A weak centring PD (natural frequency ``centring_hz``, damping 0.7)
    keeps the joint near 0; the logged torque is the total commanded torque (held per sample).
    Torque noise at ``snr_db`` (relative to the torque's mean square); angle quantised to the
    encoder resolution when given.
    """
    r = model.robot
    j = r.joint
    fs = float(sample_rate_hz or r.controller.sample_rate_hz)
    n = int(round(duration_s * fs))
    t = np.arange(n) / fs
    J = model.rigid.inertia_kg_m2 if link_attached else (j.hub_inertia_kg_m2
                                                         + j.reflected_rotor_inertia_kg_m2)
    c = model.rigid.gravity_torque_nm if link_attached else 0.0
    b, Fc = j.viscous_friction_nm_s_rad, j.coulomb_friction_nm
    if amplitude_nm is None:
        amplitude_nm = _default_amplitude_nm(j, J, b, Fc, f_max_hz)
    fn = multisine_fn(amplitude_nm=amplitude_nm, f_min_hz=f_min_hz, f_max_hz=f_max_hz)
    u = np.array([fn(x) for x in t])
    wn = 2 * math.pi * centring_hz
    kp, kd = J * wn * wn, 2 * 0.7 * wn * J

    def fb(th, w):
        return c * math.cos(th) - kp * th - kd * w

    th, w, applied = rigid_joint_log(t, u, inertia=J, viscous=b, coulomb=Fc, gravity_torque=c,
                                     feedback=fb)
    res = j.encoder_resolution_rad
    angle = np.round(th / res) * res if (quantise_encoder and res) else th
    tau, sigma = add_noise(applied, t, snr_db=snr_db, seed=seed)
    truth = {"inertia_kg_m2": J, "viscous_nm_s_rad": b, "coulomb_nm": Fc, "gravity_torque_nm": c,
             "link_attached": link_attached, "torque_noise_std": sigma, "snr_db": snr_db,
             "encoder_resolution_rad": res if quantise_encoder else None, "seed": seed,
             "amplitude_nm": amplitude_nm, "band_hz": [f_min_hz, f_max_hz]}
    return SyntheticLog(columns={"time": t, "angle": angle, "torque": tau}, truth=truth)


class _ZeroTorque:
    """Stand-in controller for a held joint: no torque (the joint is locked by its inertia)."""
    name = "zero-torque"
    signals: dict = {}

    def reset(self, theta):  # noqa: D401 - simulator protocol
        pass

    def step(self, theta_d, theta, strain):
        return 0.0


#: hub inertia that locks the joint in the simulator (kg m^2): 1e6 x any realistic link inertia
LOCKED_HUB_INERTIA_KG_M2 = 1.0e7


def make_strain_log_sim(model, *, duration_s: float = 4.0, excitation: str = "tap",
                        amplitude: float = 1e-4, t_event_s: float = 0.2,
                        snr_db: float | None = 30.0, offset: float = 0.0,
                        drift_per_s: float = 0.0, seed: int = 0,
                        microstrain: bool = False) -> SyntheticLog:
    """Joint-held ring-down from the nonlinear simulator (``fltune.sim.simulate``, eq. 3).

    The joint is held by giving the hub an inertia of ``LOCKED_HUB_INERTIA_KG_M2`` with zero
    torque (the same device as the simulator's own locked-joint validation); gravity stays on, so
    the static strain appears as part of the offset. ``tap``: a tip force over one control period
    ``F = I fs`` with the impulse ``I`` that gives mode 1 the strain ``amplitude`` (closed form,
    as :func:`strain_ringdown_from_model`); ``release``: the link starts from the modal
    coordinates of a static tip load, at rest, at ``t = 0`` (``t_event_s`` ignored). Noise, offset
    and drift as :func:`make_strain_log`. The sample rate is the robot's controller rate.
    """
    import dataclasses

    from fltune.model import build_model
    from fltune.sim import Push, Scenario, SensorOptions, simulate

    r = model.robot
    locked = dataclasses.replace(r, joint=dataclasses.replace(
        r.joint, hub_inertia_kg_m2=LOCKED_HUB_INERTIA_KG_M2, viscous_friction_nm_s_rad=0.0,
        coulomb_friction_nm=0.0))
    mlock = build_model(locked, len(model.basis))
    fs = float(r.controller.sample_rate_hz)
    m1 = mlock.basis[0]
    w1 = 2 * math.pi * m1.frequency_hz
    wd1 = w1 * math.sqrt(1 - m1.damping_ratio ** 2)
    g1 = m1.strain_per_modal_coordinate * m1.tip_displacement_per_modal_coordinate
    L = r.link.length_m
    pushes = ()
    eta0: Any = "static"
    if excitation == "tap":
        impulse = amplitude * wd1 / abs(g1)
        # on at one control instant only: the simulator holds it over that period (ZOH)
        pushes = (Push(position_m=L, t_on_s=t_event_s, t_off_s=t_event_s + 0.5 / fs,
                       force_n=impulse * fs),)
    elif excitation == "release":
        load = amplitude * w1 ** 2 / abs(g1)
        static = [(m.gravity_load_factor * -r.gravity_m_s2 + load
                   * m.tip_displacement_per_modal_coordinate) / (2 * math.pi * m.frequency_hz) ** 2
                  for m in mlock.basis]
        eta0 = tuple(static)
    else:
        raise ValueError(f"excitation must be 'tap' or 'release', got {excitation!r}")
    scen = Scenario(duration_s=duration_s - 1.0 / fs, reference=0.0, pushes=pushes,
                    sensors=SensorOptions(quantise_encoder=False), initial_eta=eta0,
                    name="joint-held ring-down")
    res = simulate(mlock, _ZeroTorque(), scen, method="reference")
    t = np.asarray(res.t, dtype=float)
    s = np.asarray(res.strain_true, dtype=float)
    # gravity-only static strain in the simulator's own modal truncation (the level it rings about)
    static = float(sum(m.strain_per_modal_coordinate * m.gravity_load_factor * -r.gravity_m_s2
                       / (2 * math.pi * m.frequency_hz) ** 2 for m in mlock.basis))
    osc = s - static
    if excitation == "tap":
        osc = np.where(t < t_event_s, 0.0, osc)
    y, sigma = add_noise(s, t, snr_db=snr_db, offset=offset, drift=drift_per_s, seed=seed,
                         reference=osc)
    truth = {"generator": "fltune.sim (joint locked by hub inertia)", "excitation": excitation,
             # the force acts over one control period: its centroid is half a period later
             "t_event_s": t_event_s + 0.5 / fs if excitation == "tap" else 0.0,
             "noise_std": sigma,
             "snr_db": snr_db, "offset": offset, "drift_per_s": drift_per_s, "seed": seed,
             "static_strain": static,
             "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio}
                       for m in mlock.basis]}
    scale = 1e6 if microstrain else 1.0
    return SyntheticLog(columns={"time": t, "strain": y * scale}, truth=truth)


class _MultisineDrive:
    """Open-loop multisine torque + gravity compensation + weak centring PD (simulator protocol).

    The speed for the PD is the backward difference of the measured angle; the sample index is
    counted by ``step`` calls (one per control period).
    """
    name = "multisine-drive"

    def __init__(self, fn, fs, gravity_nm, kp, kd):
        self.fn, self.fs, self.c, self.kp, self.kd = fn, fs, gravity_nm, kp, kd
        self.signals: dict = {}
        self.reset(0.0)

    def reset(self, theta):
        self.k = 0
        self.prev = float(theta)

    def step(self, theta_d, theta, strain):
        w = (theta - self.prev) * self.fs
        self.prev = theta
        u = self.fn(self.k / self.fs) + self.c * math.cos(theta) - self.kp * theta - self.kd * w
        self.k += 1
        return u


def make_motor_log_sim(model, *, duration_s: float = 10.0, amplitude_nm: float | None = None,
                       f_min_hz: float = 0.3, f_max_hz: float = 4.0, snr_db: float | None = 30.0,
                       seed: int = 0, centring_hz: float = 0.2, with_strain: bool = False,
                       strain_noise_std: float = 0.0) -> SyntheticLog:
    """Motor log from the nonlinear simulator with the flexible link attached (eq. 3).

    Same drive as :func:`make_motor_log` (multisine + gravity compensation + centring PD, torque
    held per sample), but the plant is ``fltune.sim`` with the model's modes, friction (tanh
    regularised), gravity and encoder quantisation. The logged torque is the applied torque plus
    white noise at ``snr_db``. Truth: ``model.rigid.inertia_kg_m2`` and the robot's friction (the
    rigid-body values the fit should find for excitation below the first mode). ``with_strain``
    adds the simulated gauge strain as a ``strain`` column (m/m, white noise of std
    ``strain_noise_std``), for the gauge sign and scale check.
    """
    from fltune.sim import Scenario, SensorOptions, simulate

    r = model.robot
    j = r.joint
    fs = float(r.controller.sample_rate_hz)
    J = model.rigid.inertia_kg_m2
    c = model.rigid.gravity_torque_nm
    b, Fc = j.viscous_friction_nm_s_rad, j.coulomb_friction_nm
    if amplitude_nm is None:
        amplitude_nm = _default_amplitude_nm(j, J, b, Fc, f_max_hz)
    fn = multisine_fn(amplitude_nm=amplitude_nm, f_min_hz=f_min_hz, f_max_hz=f_max_hz)
    wn = 2 * math.pi * centring_hz
    drive = _MultisineDrive(fn, fs, c, J * wn * wn, 2 * 0.7 * wn * J)
    scen = Scenario(duration_s=duration_s - 1.0 / fs, reference=0.0,
                    sensors=SensorOptions(quantise_encoder=True, strain_noise_std=strain_noise_std,
                                          seed=seed), name="motor excitation")
    res = simulate(model, drive, scen, method="reference")
    t = np.asarray(res.t, dtype=float)
    applied = np.asarray(res.torque_applied, dtype=float)
    tau, sigma = add_noise(applied, t, snr_db=snr_db, seed=seed)
    truth = {"generator": "fltune.sim (flexible link attached)", "inertia_kg_m2": J,
             "viscous_nm_s_rad": b, "coulomb_nm": Fc, "gravity_torque_nm": c,
             "link_attached": True, "torque_noise_std": sigma, "snr_db": snr_db, "seed": seed,
             "amplitude_nm": amplitude_nm, "band_hz": [f_min_hz, f_max_hz]}
    columns = {"time": t, "angle": np.asarray(res.theta_meas, dtype=float), "torque": tau}
    if with_strain:
        columns["strain"] = np.asarray(res.strain, dtype=float)
    return SyntheticLog(columns=columns, truth=truth)


def ambient_response(t, modes, *, seed: int = 0) -> np.ndarray:
    """Strain of modes driven by white-noise forcing (exact ZOH discretisation per mode).

    ``modes``: sequence of ``(frequency_hz, damping_ratio, gain)``; each modal coordinate obeys
    ``x'' + 2 zeta w x' + w**2 x = u(t)`` with ``u`` white, unit variance, held per sample;
    strain = ``sum gain * x`` (``scipy.signal.cont2discrete`` + ``lfilter``: exact for the held
    input, independent of the fitters).
    """
    from scipy import signal

    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t)))
    rng = np.random.default_rng(seed)
    y = np.zeros_like(t)
    for f, z, g in modes:
        w = 2 * math.pi * f
        num, den, _ = signal.cont2discrete(([1.0], [1.0, 2 * z * w, w * w]), dt, method="zoh")
        u = rng.standard_normal(t.size)
        y += g * signal.lfilter(np.ravel(num), den, u)
    return y
