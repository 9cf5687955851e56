"""CasADi mirrors of the fltune.control controllers, for the compiled fast path.

Each mirror is one control sample written in CasADi operations (``if_else``/``fmin``/``fmax``) in the
same order and grouping as the Python reference (fltune/control/vbpsmc.py, baselines.py), so the
fast path reproduces the Python controller's torque sample by sample (tests: test_sim_fast.py).
The deflection compensation (eq. 15) depends on the reference only, so it is evaluated beforehand by
the controller's own Python :class:`fltune.control.DeflectionCompensator` and enters as an input.

Not mirrored (they never occur on finite simulated signals; the fast path checks its output and falls
back to the reference loop on any non-finite value): the fault-hold branches (non-finite inputs or
state).

A mirror exposes ``structure`` (hashable, what the compiled code depends on), ``param_vector()``,
``initial_state(theta0)``, ``signal_names`` and ``build()`` -> CasADi Function
``(state, theta_d_comp, theta_m, strain_m, c) -> (state', torque, signals)``.
"""

from __future__ import annotations


import numpy as np

__all__ = ["mirror_for", "VBPSMCMirror", "PDSatMirror", "MIRROR_SIGNALS"]

#: Signals the mirrors output (the Python controllers' signal keys, same meaning).
MIRROR_SIGNALS = ("proxy_angle", "proxy_velocity", "sliding_velocity", "coupling_error", "integral",
                  "v_c", "theta_d_compensated", "torque_star", "torque_vb", "torque_gc",
                  "torque_unclamped", "saturated", "actuator_saturated")


def _sos(params) -> np.ndarray:
    sos = np.asarray(params.filter_sos, dtype=float).reshape(-1, 6)
    return sos


def identity_reference(theta_d: float) -> float:
    """The uncompensated reference (controllers without eq. 15)."""
    return theta_d


class VBPSMCMirror:
    """Mirror of :class:`fltune.control.vbpsmc.VBPSMC` (fl-vb-psmc, vb-psmc*, psmc, pid)."""

    signal_names = MIRROR_SIGNALS
    nan_signals = ()

    def __init__(self, controller):
        p = controller.params
        self.params = p
        self.has_filter = p.strain_gain != 0.0
        self.n_sec = _sos(p).shape[0] if self.has_filter else 0
        self.proxy_from_reference = getattr(controller, "proxy_start", "measurement") == "reference"
        self.tf = p.derivative_time_constant_s      # derivative filter (None: off, today's law)
        self.structure = ("vbpsmc", self.has_filter, self.n_sec, self.proxy_from_reference)
        if self.tf is not None:
            self.structure = self.structure + ("dfilter",)
        from fltune.control import DeflectionCompensator
        comp = getattr(controller, "_comp", None)    # the controller's own map: keeps its set_payload
        self.compensate = comp if isinstance(comp, DeflectionCompensator) else DeflectionCompensator(p)

    def param_vector(self) -> np.ndarray:
        p = self.params
        T = p.sample_period_s
        den = p.kp + p.ki * T + p.kd / T if self.tf is None else p.kp + p.ki * T + p.kd / (self.tf + T)
        head = [T, p.kp, p.ki, p.kd, p.torque_limit_nm, p.velocity_limit_rad_s, p.time_constant_s,
                p.strain_gain, p.gravity_compensation_nm, p.actuator_peak_torque_nm, den]
        sos = _sos(p)[:, [0, 1, 2, 4, 5]].reshape(-1) if self.has_filter else np.zeros(0)
        tail = np.zeros(0) if self.tf is None else np.array([self.tf, self.tf + T])
        return np.concatenate([np.array(head, dtype=float), sos, tail])

    def initial_state(self, theta0: float) -> np.ndarray:
        # thp, e, a, thd_prev, theta_reset, first, filter z, [filtered derivative d]
        return np.concatenate([[theta0, 0.0, 0.0, theta0, theta0, 1.0], np.zeros(2 * self.n_sec),
                               np.zeros(0 if self.tf is None else 1)])

    @property
    def n_state(self) -> int:
        return 6 + 2 * self.n_sec + (0 if self.tf is None else 1)

    def build(self):
        import casadi as ca
        ns = self.n_sec
        s = ca.SX.sym("s", self.n_state)
        thd = ca.SX.sym("thd")
        theta = ca.SX.sym("theta")
        strain = ca.SX.sym("strain")
        nd = 0 if self.tf is None else 2
        c = ca.SX.sym("c", 11 + 5 * ns + nd)
        T, kp, ki, kd, F, V, H, ks, cgc, tmax, den = [c[i] for i in range(11)]
        thp0, e_prev0, a, thd_prev0, th_reset, first = [s[i] for i in range(6)]
        # 0a. strain band-pass (DF2T, scipy sosfilt order), v_c = K_s * BP(eps)
        z_new = []
        if self.has_filter:          # an empty cascade passes the strain through (BiquadCascade)
            x = strain
            for i in range(ns):
                b0, b1, b2, a1, a2 = [c[11 + 5 * i + j] for j in range(5)]
                z0, z1 = s[6 + 2 * i], s[7 + 2 * i]
                y = b0 * x + z0
                z_new += [b1 * x - a1 * y + z1, b2 * x - a2 * y]
                x = y
            v_c = ks * x
        else:
            v_c = ca.SX(0.0)
        is_first = first > 0.5
        thd_prev = ca.if_else(is_first, thd, thd_prev0)
        if self.proxy_from_reference:
            thp = ca.if_else(is_first, thd, thp0)
            e_prev = ca.if_else(is_first, thd - th_reset, e_prev0)
        else:
            thp, e_prev = thp0, e_prev0
        # 1-2
        psi = thd - thp + H * ((thd - thd_prev) / T + v_c)
        w0 = psi / (H + T)
        w = ca.if_else(w0 > V, V, ca.if_else(w0 < -V, -V, w0))
        # 3-4
        e_star = thp + T * w - theta
        if self.tf is None:
            tau_star = kp * e_star + ki * (a + T * e_star) + kd * (e_star - e_prev) / T
        else:
            tf, tfT, dk = c[11 + 5 * ns], c[12 + 5 * ns], s[6 + 2 * ns]
            tau_star = kp * e_star + ki * (a + T * e_star) + (tf * dk + kd * (e_star - e_prev)) / tfT
        # 5-6
        sat = ca.logic_or(tau_star > F, tau_star < -F)
        tau_vb = ca.if_else(tau_star > F, F, ca.if_else(tau_star < -F, -F, tau_star))
        if self.tf is None:
            e = ca.if_else(sat, (tau_vb - ki * a + (kd / T) * e_prev) / den, e_star)
        else:
            e = ca.if_else(sat, (tau_vb - ki * a - (tf * dk - kd * e_prev) / tfT) / den, e_star)
            z_new.append((tf * dk + kd * (e - e_prev)) / tfT)
        # 7
        a_new = a + T * e
        thp_new = theta + e
        # 8
        tau_gc = cgc * ca.cos(theta)
        tau_u = tau_vb + tau_gc
        tau = ca.if_else(tau_u > tmax, tmax, ca.if_else(tau_u < -tmax, -tmax, tau_u))
        s_new = ca.vertcat(thp_new, e, a_new, thd, th_reset, 0.0, *z_new)
        sig = ca.vertcat(thp_new, (thp_new - thp) / T, w, e, a_new, v_c, thd, tau_star, tau_vb,
                         tau_gc, tau_u, sat, tau != tau_u)
        return ca.Function("ctrl", [s, thd, theta, strain, c], [s_new, tau, sig])


class PDSatMirror:
    """Mirror of :class:`fltune.control.baselines.PDSat`."""

    signal_names = MIRROR_SIGNALS
    nan_signals = ("proxy_angle", "proxy_velocity", "sliding_velocity", "coupling_error", "integral")

    def __init__(self, controller):
        self.params = controller.params
        self.tf = controller.params.derivative_time_constant_s
        self.n_state = 3 if self.tf is None else 4   # err_prev, theta_reset, first, [d]
        self.structure = ("pdsat",) if self.tf is None else ("pdsat", "dfilter")
        self.compensate = identity_reference      # PD-sat uses the raw reference

    def param_vector(self) -> np.ndarray:
        p = self.params
        head = [p.sample_period_s, p.kp, p.kd, p.torque_limit_nm, p.gravity_compensation_nm,
                p.actuator_peak_torque_nm]
        return np.array(head if self.tf is None else head + [self.tf, self.tf + p.sample_period_s],
                        dtype=float)

    def initial_state(self, theta0: float) -> np.ndarray:
        return np.array([0.0, theta0, 1.0] if self.tf is None else [0.0, theta0, 1.0, 0.0])

    def build(self):
        import casadi as ca
        s = ca.SX.sym("s", self.n_state)
        thd = ca.SX.sym("thd")
        theta = ca.SX.sym("theta")
        strain = ca.SX.sym("strain")
        c = ca.SX.sym("c", 6 if self.tf is None else 8)
        T, kp, kd, F, cgc, tmax = [c[i] for i in range(6)]
        is_first = s[2] > 0.5
        err = thd - theta
        err_prev = ca.if_else(is_first, thd - s[1], s[0])
        if self.tf is None:
            tau_star = kp * err + kd * (err - err_prev) / T
            s_new = ca.vertcat(err, s[1], 0.0)
        else:
            d_new = (c[6] * s[3] + kd * (err - err_prev)) / c[7]
            tau_star = kp * err + d_new
            s_new = ca.vertcat(err, s[1], 0.0, d_new)
        tau_pd = ca.if_else(tau_star > F, F, ca.if_else(tau_star < -F, -F, tau_star))
        tgc = cgc * ca.cos(theta)
        tau_u = tau_pd + tgc
        tau = ca.if_else(tau_u > tmax, tmax, ca.if_else(tau_u < -tmax, -tmax, tau_u))
        sig = ca.vertcat(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, thd, tau_star, tau_pd, tgc, tau_u,
                         tau_pd != tau_star, tau != tau_u)
        return ca.Function("ctrl", [s, thd, theta, strain, c], [s_new, tau, sig])


def mirror_for(controller):
    """The CasADi mirror of a known fltune.control controller, or None (-> reference loop)."""
    try:
        from fltune.control import CONTROLLER_NAMES, PDSat, VBPSMC
    except ImportError:  # pragma: no cover - controllers not installed
        return None
    name = getattr(controller, "name", None)
    if name not in CONTROLLER_NAMES:
        return None
    if type(controller) is VBPSMC:
        return VBPSMCMirror(controller)
    if type(controller) is PDSat:
        return PDSatMirror(controller)
    return None
