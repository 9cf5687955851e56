"""LTI models of the controlled flexible link (continuous and discrete), built with python-control.

The plant is the linearisation about rest (gravity removed by the feed-forward, Coriolis terms of second
order dropped) of the assumed-mode model of eq. 3 with the clamped-payload basis of
:mod:`fltune.model`::

    [J_rig  p^T] [theta'']   [b  0 ] [theta' ]   [0  0      ] [theta]   [1]
    [p      I  ] [eta''  ] + [0  D_f] [eta'   ] + [0  diag(w²)] [eta  ] = [0] tau

with ``J_rig`` the rigid inertia about the joint, ``p_j`` the participation factors, ``b`` the joint viscous
friction and ``D_f = diag(2 zeta_j omega_j)``. Outputs: ``theta``, ``theta_dot``, ``strain`` =
``sum eps_j eta_j`` (the gauge, eq. 12), ``tip_deflection`` = ``sum phi_j(L) eta_j`` (m) and
``tip_angle`` = ``theta + tip_deflection / L`` (rad, small-angle polar angle of the tip).

The controller is the unsaturated VB-PSMC with the massless proxy (discrete-controllers notes, eqs. 4-11
and 16-17): proxy ``theta_p' = theta_d' + v_c + (theta_d - theta_p)/H``, PID on ``e = theta_p - theta``
(eq. 8), strain feedback ``v_c = K_s BP(s) eps`` inserted at velocity level (eq. 32).
Its discrete counterpart is the *exact* linear form of steps 1-7 of the discrete algorithm (backward
Euler, F = V = inf), the plant is sampled with a zero-order hold, and an optional delay of a whole number
of samples can be put on the torque.

Signal names (python-control named signals) are shared by the continuous and discrete systems:
``theta_d``, ``theta_d_dot`` (continuous only), ``theta``, ``theta_dot``, ``strain``, ``v_c``, ``tau``,
``tau_dist`` (a disturbance torque at the joint), ``tip_deflection``, ``tip_angle``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["PlantData", "plant_data_from_model", "plant_ss", "controller_ss", "controller_dss",
           "JointSystem", "joint_system", "StrainLoop", "strain_loop", "joint_loop", "damping_of_poles",
           "s_from_z", "plant_matrices", "zoh_matrices", "DiscreteLoop", "discrete_loop"]


@dataclass(frozen=True)
class PlantData:
    """The numbers the linear plant needs (SI).

    Attributes
    ----------
    inertia : J_rig, rigid inertia about the joint (kg m^2).
    viscous : joint viscous friction b (N m s/rad).
    omega : modal angular frequencies omega_j (rad/s), clamped-payload basis.
    zeta : modal damping ratios.
    participation : p_j (sqrt(kg) m).
    strain_gain : eps_j, strain per modal coordinate (1/(sqrt(kg) m)).
    tip_gain : phi_j(L) (m per modal coordinate unit).
    length : L (m), for the tip angle.
    payload_mass : payload mass this data is for (kg), for reports.
    """
    inertia: float
    viscous: float
    omega: tuple[float, ...]
    zeta: tuple[float, ...]
    participation: tuple[float, ...]
    strain_gain: tuple[float, ...]
    tip_gain: tuple[float, ...]
    length: float = 1.0
    payload_mass: float = 0.0

    @property
    def n_modes(self) -> int:
        return len(self.omega)


def _output_matrix(pd, m: int) -> np.ndarray:
    """Rows theta, theta_dot, strain (m/m), tip deflection (m), tip angle (rad) of the state
    ``[theta, eta (m-1), theta_dot, eta_dot]`` (the joint system's outputs)."""
    C = np.zeros((5, 2 * m))
    C[0, 0] = 1.0
    C[1, m] = 1.0
    C[2, 1:m] = pd.strain_gain
    C[3, 1:m] = pd.tip_gain
    C[4, 0] = 1.0
    C[4, 1:m] = np.asarray(pd.tip_gain) / pd.length
    return C

def plant_data_from_model(model, n_modes: int | None = None) -> PlantData:
    """Extract :class:`PlantData` from a :class:`fltune.model.Model` (its clamped-payload basis).

    Parameters
    ----------
    model : fltune.model.Model
    n_modes : int, optional
        Use only the first ``n_modes`` modes (default: all of the basis).
    """
    modes = list(model.basis)[: (n_modes or len(model.basis))]
    robot = model.robot
    return PlantData(
        inertia=float(model.rigid.inertia_kg_m2),
        viscous=float(getattr(robot.joint, "viscous_friction_nm_s_rad", 0.0) or 0.0),
        omega=tuple(float(m.omega_rad_s) for m in modes),
        zeta=tuple(float(m.damping_ratio) for m in modes),
        participation=tuple(float(m.participation) for m in modes),
        strain_gain=tuple(float(m.strain_per_modal_coordinate) for m in modes),
        tip_gain=tuple(float(m.tip_displacement_per_modal_coordinate) for m in modes),
        length=float(robot.link.length_m),
        payload_mass=float(robot.payload.mass_kg),
    )


def plant_ss(pd: PlantData):
    """Continuous plant ``tau, tau_dist -> theta, theta_dot, strain, tip_deflection, tip_angle``.

    States ``[theta, eta_1..n, theta_dot, eta_dot_1..n]``.
    """
    import control as ct

    n = pd.n_modes
    p = np.asarray(pd.participation, float)
    w = np.asarray(pd.omega, float)
    M = np.zeros((n + 1, n + 1))
    M[0, 0] = pd.inertia
    M[0, 1:] = p
    M[1:, 0] = p
    M[1:, 1:] = np.eye(n)
    K = np.diag(np.concatenate([[0.0], w ** 2]))
    D = np.diag(np.concatenate([[pd.viscous], 2.0 * np.asarray(pd.zeta) * w]))
    Minv = np.linalg.inv(M)
    m = n + 1
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -Minv @ K
    A[m:, m:] = -Minv @ D
    Bq = np.zeros((m, 1))
    Bq[0, 0] = 1.0
    B1 = np.vstack([np.zeros((m, 1)), Minv @ Bq])
    B = np.hstack([B1, B1])
    C = _output_matrix(pd, m)
    return ct.ss(A, B, C, np.zeros((5, 2)), inputs=["tau", "tau_dist"],
                 outputs=["theta", "theta_dot", "strain", "tip_deflection", "tip_angle"],
                 states=["theta"] + [f"eta{j + 1}" for j in range(n)]
                 + ["theta_dot"] + [f"eta{j + 1}_dot" for j in range(n)], name="plant")


def controller_ss(kp: float, ki: float, kd: float, H: float):
    """Continuous unsaturated VB-PSMC (massless proxy), ``tau`` from
    ``theta_d, theta_d_dot, theta, theta_dot, v_c`` (eqs. 8, 16-17 with sat inactive).

    States: ``z = theta_p - theta_d`` (``z' = -z/H + v_c``) and ``a = int (theta_p - theta) dt`` (eq. 9).
    ``tau = kp e + ki a + kd e'`` with ``e = theta_d + z - theta``.
    """
    import control as ct

    A = np.array([[-1.0 / H, 0.0], [1.0, 0.0]])
    #            theta_d theta_d_dot theta theta_dot v_c
    B = np.array([[0.0, 0.0, 0.0, 0.0, 1.0],
                  [1.0, 0.0, -1.0, 0.0, 0.0]])
    C = np.array([[kp - kd / H, ki]])
    D = np.array([[kp, kd, -kp, -kd, kd]])
    states = ["z", "a"]
    if ki == 0:          # no integral action: drop the unobservable integrator state
        A, B, C, states = A[:1, :1], B[:1], C[:, :1], ["z"]
    return ct.ss(A, B, C, D, inputs=["theta_d", "theta_d_dot", "theta", "theta_dot", "v_c"],
                 outputs=["tau"], states=states, name="vbpsmc")


def controller_dss(kp: float, ki: float, kd: float, H: float, T: float):
    """Exact discrete VB-PSMC steps 1-7 (discrete-controllers notes) with F = V = inf, as an LTI system.

    ``tau(k)`` from ``theta_d(k), theta(k), v_c(k)``. States ``[theta_p(k-1), theta_d(k-1), a(k-1),
    e(k-1)]``. Derivation: step 2 unclamped gives ``w = Psi/(H+T)``; steps 3 and 7 give
    ``theta_p(k) = theta_p(k-1) + T w = H/(H+T) theta_p(k-1) + theta_d(k) - H/(H+T) theta_d(k-1)
    + T H/(H+T) v_c(k)``; ``e(k) = theta_p(k) - theta(k)``; step 4 unclamped:
    ``tau = (kp + ki T + kd/T) e(k) + ki a(k-1) - (kd/T) e(k-1)``; ``a(k) = a(k-1) + T e(k)``.
    The first sample after a reset (``theta_d(k-1) = theta_d(k)``) is an initial-state choice, not part
    of the LTI map. With ``ki = 0`` the (unobservable) integrator state is dropped.
    """
    import control as ct

    c = H / (H + T)
    # theta_p(k) = Ap x + Bp u ; x = [tp, tdp, a, ep], u = [theta_d, theta, v_c]
    Ap = np.array([c, -c, 0.0, 0.0])
    Bp = np.array([1.0, 0.0, T * c])
    # e(k) = theta_p(k) - theta(k)
    Ae = Ap
    Be = Bp + np.array([0.0, -1.0, 0.0])
    g = kp + ki * T + kd / T
    A = np.zeros((4, 4))
    B = np.zeros((4, 3))
    A[0], B[0] = Ap, Bp
    B[1] = [1.0, 0.0, 0.0]
    A[2] = Ae * T + np.array([0.0, 0.0, 1.0, 0.0])
    B[2] = Be * T
    A[3], B[3] = Ae, Be
    C = (g * Ae + np.array([0.0, 0.0, ki, -kd / T]))[None, :]
    D = (g * Be)[None, :]
    states = ["theta_p_prev", "theta_d_prev", "a_prev", "e_prev"]
    if ki == 0:          # no integral action: drop the unobservable integrator state a
        keep = [0, 1, 3]
        A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
        states = [states[i] for i in keep]
    return ct.ss(A, B, C, D, T, inputs=["theta_d", "theta", "v_c"], outputs=["tau"],
                 states=states, name="vbpsmc_d")


_JOINT_OUTPUTS = ["strain", "theta", "theta_dot", "tip_deflection", "tip_angle", "tau"]


def delay_samples(delay) -> int:
    """A torque delay given as samples (int >= 0) or as a flag (True: one sample)."""
    d = int(delay)
    if d < 0 or d != delay:
        raise ValueError(f"delay must be a whole number of samples >= 0, got {delay!r}")
    return d


def _delay(T, d: int = 1, inputs=("tau_c",), outputs=("tau",)):
    """A ``d``-sample shift register ``tau(k) = tau_c(k - d)`` at period ``T`` (d >= 1)."""
    import control as ct
    A = np.eye(d, k=1)                  # x_i(k+1) = x_{i+1}(k); x_d(k+1) = input
    B = np.zeros((d, 1))
    B[-1, 0] = 1.0
    C = np.zeros((1, d))
    C[0, 0] = 1.0
    return ct.ss(A, B, C, [[0.0]], T, inputs=list(inputs), outputs=list(outputs), name="delay")


@dataclass
class JointSystem:
    """The joint-controlled link (K_s = 0), ``v_c`` an external input.

    ``sys`` inputs: ``theta_d`` (+ ``theta_d_dot`` when continuous), ``v_c``, ``tau_dist``;
    outputs: ``strain``, ``theta``, ``theta_dot``, ``tip_deflection``, ``tip_angle``, ``tau``.
    ``dt`` is 0 (continuous) or the sample period.
    """
    sys: object
    dt: float
    plant: PlantData
    gains: tuple[float, float, float, float] = field(default=(0.0, 0.0, 0.0, 0.0))

    @property
    def discrete(self) -> bool:
        return self.dt > 0

    def G(self):
        """v_c -> strain (the ``G`` of the small-gain certificate, eqs. 33-35)."""
        return self.sys[self.sys.output_index["strain"], self.sys.input_index["v_c"]]

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(np.asarray(self.sys.A))

    def flexible_modes(self) -> list[tuple[float, float]]:
        """(natural frequency rad/s, damping ratio) of the closed-loop pole that IS flexible mode j,
        for j = 1..n: the oscillatory eigenvector with the largest share of mode j's energy
        ``|eta_j'|^2 + w_j^2 |eta_j|^2`` against the rigid ``J |theta'|^2`` and the other modes.
        (Discrete systems: same plant coordinates after the ZOH; poles mapped by s = ln z / T.)"""
        A = np.asarray(self.sys.A)
        lam, V = np.linalg.eig(A)
        pd = self.plant
        n = pd.n_modes
        m = n + 1
        T = self.dt
        if T > 0:
            ok = np.abs(lam) > 1e-12
            s = np.full(lam.shape, -np.inf + 0j)
            s[ok] = np.log(lam[ok].astype(complex)) / T
        else:
            s = lam.astype(complex)
        w = np.asarray(pd.omega)
        E = np.abs(V[m + 1:2 * m]) ** 2 + (w[:, None] ** 2) * np.abs(V[1:m]) ** 2   # (n, n_eig)
        Er = pd.inertia * np.abs(V[m]) ** 2
        share = E / np.maximum(E.sum(axis=0) + Er, 1e-300)
        osc = s.imag > 1e-9
        out = []
        for j in range(n):
            sc = np.where(osc, share[j], -1.0)
            i = int(np.argmax(sc))
            wn = float(abs(s[i]))
            out.append((wn, float(-s[i].real / wn)))
        return out


def joint_system(pd: PlantData, kp: float, ki: float, kd: float, H: float,
                 T: float | None = None, delay: int | bool = 0) -> JointSystem:
    """Plant + unsaturated VB-PSMC, continuous (``T=None``) or discrete at period ``T`` (ZOH plant,
    exact discrete controller, optional torque delay of whole samples).

    Parameters
    ----------
    pd : PlantData
    kp, ki, kd : PID gains (N m/rad, N m/(rad s), N m s/rad), eq. 8.
    H : proxy time constant (s), eq. 7.
    T : sample period (s); None for continuous time.
    delay : torque delay, samples (discrete only; True = 1).
    """
    import control as ct

    delay = delay_samples(delay)
    P = plant_ss(pd)
    if T is None:
        C = controller_ss(kp, ki, kd, H)
        ins = ["theta_d", "theta_d_dot", "v_c", "tau_dist"]
        sys = ct.interconnect([P, C], inplist=ins, outlist=_JOINT_OUTPUTS, inputs=ins,
                              outputs=_JOINT_OUTPUTS, name="joint")
        return JointSystem(sys, 0.0, pd, (kp, ki, kd, H))
    Pd = ct.sample_system(P, T, "zoh", name="plant_d")
    C = controller_dss(kp, ki, kd, H, T)
    parts = [Pd, C]
    if delay:
        C = ct.ss(C.A, C.B, C.C, C.D, T, inputs=C.input_labels, outputs=["tau_c"], name="vbpsmc_d")
        parts = [Pd, C, _delay(T, delay)]
    ins = ["theta_d", "v_c", "tau_dist"]
    sys = ct.interconnect(parts, inplist=ins, outlist=_JOINT_OUTPUTS, inputs=ins,
                          outputs=_JOINT_OUTPUTS, name="joint_d")
    return JointSystem(sys, float(T), pd, (kp, ki, kd, H))


def s_from_z(z: np.ndarray, T: float) -> np.ndarray:
    """Equivalent continuous poles ``s = ln(z)/T`` of discrete poles (principal branch)."""
    z = np.asarray(z, dtype=complex)
    return np.log(z) / T


def damping_of_poles(poles: np.ndarray, T: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency (rad/s) and damping ratio of continuous poles (or of discrete ones when
    ``T > 0``, through ``s = ln(z)/T``). A pole at the origin gets zeta = 1 (not oscillatory)."""
    s = s_from_z(poles, T) if T > 0 else np.asarray(poles, dtype=complex)
    wn = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(wn > 0, -s.real / np.where(wn > 0, wn, 1.0), 1.0)
    return wn, zeta


@dataclass
class StrainLoop:
    """The strain-feedback loop: joint system ``G`` (v_c -> strain) and the band-pass ``BP``.

    With ``v_c = K_s BP eps`` the closed-loop state matrix is affine in K_s (no algebraic loop because
    the strain output has no feedthrough), so poles for any K_s are one eigenvalue problem:
    ``A(K) = [[A_J + K B_v D_f C_e, K B_v C_f], [B_f C_e, A_f]]``.
    """
    joint: JointSystem
    bp: object              # python-control ss of the band-pass (same dt)

    def __post_init__(self):
        J = self.joint.sys
        iv = J.input_index["v_c"]
        ie = J.output_index["strain"]
        self._Aj = np.asarray(J.A)
        self._Bv = np.asarray(J.B)[:, [iv]]
        self._Ce = np.asarray(J.C)[[ie], :]
        if abs(float(np.asarray(J.D)[ie, iv])) > 0:
            raise ValueError("strain output must have no feedthrough from v_c")
        F = self.bp
        self._Af, self._Bf = np.asarray(F.A), np.asarray(F.B)
        self._Cf, self._Df = np.asarray(F.C), np.asarray(F.D)
        nj, nf = self._Aj.shape[0], self._Af.shape[0]
        self.n = nj + nf
        A0 = np.zeros((self.n, self.n))
        A0[:nj, :nj] = self._Aj
        A0[nj:, :nj] = self._Bf @ self._Ce
        A0[nj:, nj:] = self._Af
        A1 = np.zeros((self.n, self.n))
        A1[:nj, :nj] = self._Bv @ self._Df @ self._Ce
        A1[:nj, nj:] = self._Bv @ self._Cf
        self.A0, self.A1 = A0, A1

    @property
    def dt(self) -> float:
        return self.joint.dt

    def A(self, gain: float) -> np.ndarray:
        return self.A0 + gain * self.A1

    def poles(self, gain: float) -> np.ndarray:
        """Closed-loop poles at strain gain K_s = ``gain`` ((rad/s) per unit strain)."""
        return np.linalg.eigvals(self.A(gain))

    def loop(self):
        """``BP * G``: with ``v_c = K_s BP G v_c`` the loop closes with POSITIVE feedback; the
        negative-feedback loop transfer for margins is ``-K_s BP G``."""
        return self.bp * self.joint.G()

    def closed_loop(self, gain: float):
        """Closed-loop ss with the joint system's reference inputs; outputs the joint system's plus
        ``v_c``."""
        import control as ct

        J = self.joint.sys
        nj = self._Aj.shape[0]
        ref_inputs = [n for n in J.input_labels if n != "v_c"]
        Bref = np.asarray(J.B)[:, [J.input_index[n] for n in ref_inputs]]
        Dref = np.asarray(J.D)[:, [J.input_index[n] for n in ref_inputs]]
        B = np.vstack([Bref, np.zeros((self.n - nj, Bref.shape[1]))])
        Cj = np.asarray(J.C)
        Dv = np.asarray(J.D)[:, [J.input_index["v_c"]]]
        Cvc = gain * np.hstack([self._Df @ self._Ce, self._Cf])      # v_c row
        C = np.hstack([Cj, np.zeros((Cj.shape[0], self.n - nj))]) + Dv @ Cvc
        C = np.vstack([C, Cvc])
        D = np.vstack([Dref, np.zeros((1, Dref.shape[1]))])
        return ct.ss(self.A(gain), B, C, D, self.dt if self.dt > 0 else 0,
                     inputs=ref_inputs, outputs=list(J.output_labels) + ["v_c"], name="closed_loop")


def strain_loop(joint: JointSystem, bp) -> StrainLoop:
    """Assemble the strain loop from a joint system and a band-pass ss of the same time base."""
    return StrainLoop(joint, bp)


def joint_loop(pd: PlantData, kp: float, ki: float, kd: float, H: float, T: float | None = None,
               delay: int | bool = 0, strain_feedback=None):
    """Loop transfer broken at the torque (negative-feedback convention: closed loop = ``L/(1+L)``
    structure, python-control ``stability_margins`` applies directly). ``theta_d = 0``.

    ``strain_feedback``: optional ss ``strain -> v_c`` (``K_s BP``) kept closed inside the loop.
    Returns the SISO ss ``tau -> -tau_c``.
    """
    import control as ct

    P = plant_ss(pd)
    if T is None:
        C = controller_ss(kp, ki, kd, H)
    else:
        P = ct.sample_system(P, T, "zoh", name="plant_d")
        C = controller_dss(kp, ki, kd, H, T)
    C = ct.ss(C.A, C.B, -np.asarray(C.C), -np.asarray(C.D), C.dt, inputs=C.input_labels,
              outputs=["mtau"], name="ctrl")  # mtau = -tau_c
    parts = [P, C]
    if strain_feedback is not None:
        sf = ct.ss(strain_feedback.A, strain_feedback.B, strain_feedback.C, strain_feedback.D,
                   strain_feedback.dt, inputs=["strain"], outputs=["v_c"], name="sf")
        parts.append(sf)
    ins = ["tau"]
    delay = delay_samples(delay)
    if delay and T is not None:
        parts.append(_delay(T, delay, inputs=("tau_in",), outputs=("tau",)))
        ins = ["tau_in"]
    extra = ["theta_d"] + (["theta_d_dot"] if T is None else []) + ([] if strain_feedback is not None
                                                                    else ["v_c"])
    sys = ct.interconnect(parts, inplist=ins + extra + ["tau_dist"], outlist=["mtau"],
                          check_unused=False, name="joint_loop")
    return sys[0, 0]


# ------------------------------------------------------------------------------------ numpy assembly
def plant_matrices(pd: PlantData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of :func:`plant_ss` as plain arrays (no python-control object): the same
    states, inputs ``tau, tau_dist`` (two equal columns) and outputs ``theta, theta_dot, strain,
    tip_deflection, tip_angle``; D is zero."""
    n = pd.n_modes
    p = np.asarray(pd.participation, float)
    w = np.asarray(pd.omega, float)
    m = n + 1
    M = np.zeros((m, m))
    M[0, 0] = pd.inertia
    M[0, 1:] = p
    M[1:, 0] = p
    M[1:, 1:] = np.eye(n)
    Minv = np.linalg.inv(M)
    K = np.concatenate([[0.0], w ** 2])
    D = np.concatenate([[pd.viscous], 2.0 * np.asarray(pd.zeta) * w])
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -Minv * K[None, :]
    A[m:, m:] = -Minv * D[None, :]
    B = np.zeros((2 * m, 2))
    B[m:, 0] = B[m:, 1] = Minv[:, 0]
    C = _output_matrix(pd, m)
    return A, B, C


def zoh_matrices(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold sampling ``(Ad, Bd)`` at period ``T``: ``expm(T [[A, B], [0, 0]])``, as
    :func:`scipy.signal.cont2discrete` (``method="zoh"``, what ``control.sample_system`` runs)."""
    from scipy.linalg import expm
    nx, nu = B.shape
    em = np.zeros((nx + nu, nx + nu))
    em[:nx, :nx] = A
    em[:nx, nx:] = B
    ms = expm(T * em)[:nx]
    return ms[:, :nx], ms[:, nx:]


@dataclass
class DiscreteLoop:
    """The discrete joint-controlled link and its strain loop as arrays (:func:`discrete_loop`).

    ``A_joint`` is the state matrix of :func:`joint_system` (``T`` given; states: sampled plant,
    controller, delay), ``A0``/``A1`` those of :class:`StrainLoop` (``A(K_s) = A0 + K_s A1``; None
    without a band-pass)."""
    A_joint: np.ndarray
    A0: np.ndarray | None = None
    A1: np.ndarray | None = None

    def poles(self, gain: float | None = None) -> np.ndarray:
        """Eigenvalues of ``A0 + gain A1`` (``gain`` None or no band-pass: of ``A_joint``)."""
        if gain is None or self.A0 is None:
            return np.linalg.eigvals(self.A_joint)
        return np.linalg.eigvals(self.A0 + gain * self.A1)


def discrete_loop(pd: PlantData, controller: tuple, T: float, delay: int | bool = 0,
                  bandpass: tuple | None = None) -> DiscreteLoop:
    """The state matrices of ``strain_loop(joint_system(pd, ..., T=T, delay=delay), bp)`` with numpy.

    The same closed loop as :func:`joint_system` (ZOH plant, exact discrete VB-PSMC, optional
    torque delay of whole samples, ``theta_d = 0``) and :class:`StrainLoop` (``v_c = K_s BP strain``), in the
    same state order, assembled from blocks instead of python-control's ``interconnect`` (which
    linearises a nonlinear interconnection: ~5 ms per call). Only the plant blocks change from one
    model to the next; ``controller`` and ``bandpass`` are computed once per parameter set.

    Parameters
    ----------
    pd : PlantData
    controller : (A, B, C, D) of :func:`controller_dss` (inputs ``theta_d, theta, v_c``).
    T : sample period, s.
    delay : torque delay, samples (True = 1): ``tau(k) = tau_c(k - delay)``.
    bandpass : (A, B, C, D) of the digital band-pass (``strain -> bp``), or None.

    Returns
    -------
    DiscreteLoop
    """
    A, B, C = plant_matrices(pd)
    Ad, Bd = zoh_matrices(A, B, T)
    bd = Bd[:, [0]]
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(x, float)) for x in controller)
    nx, nc = Ad.shape[0], Ac.shape[0]
    nd = delay_samples(delay)
    nj = nx + nc + nd
    cth = C[[0], :]                              # theta = x[0]
    bth, bv = Bc[:, [1]], Bc[:, [2]]
    dth, dv = float(Dc[0, 1]), float(Dc[0, 2])
    Aj = np.zeros((nj, nj))
    Bv = np.zeros((nj, 1))
    if nd:                                       # tau = x_d1; x_di(k+1) = x_d(i+1)(k); x_dnd(k+1) = tau_c(k)
        o, last = nx + nc, nx + nc + nd - 1
        Aj[:nx, :nx] = Ad
        Aj[:nx, [o]] = bd
        Aj[o:last, o + 1:] += np.eye(nd - 1)
        Aj[last, :nx] = dth * cth
        Aj[last, nx:nx + nc] = Cc
        Bv[last, 0] = dv
    else:                                        # tau = tau_c
        Aj[:nx, :nx] = Ad + dth * (bd @ cth)
        Aj[:nx, nx:nx + nc] = bd @ Cc
        Bv[:nx] = dv * bd
    Aj[nx:nx + nc, :nx] = bth @ cth
    Aj[nx:nx + nc, nx:nx + nc] = Ac
    Bv[nx:nx + nc] = bv
    if bandpass is None:
        return DiscreteLoop(Aj)
    Af, Bf, Cf, Df = (np.atleast_2d(np.asarray(x, float)) for x in bandpass)
    Ce = np.zeros((1, nj))
    Ce[0, :nx] = C[2]
    nf = Af.shape[0]
    A0 = np.zeros((nj + nf, nj + nf))
    A0[:nj, :nj] = Aj
    A0[nj:, :nj] = Bf @ Ce
    A0[nj:, nj:] = Af
    A1 = np.zeros_like(A0)
    A1[:nj, :nj] = Bv @ (Df @ Ce)
    A1[:nj, nj:] = Bv @ Cf
    return DiscreteLoop(Aj, A0, A1)
