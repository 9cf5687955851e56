"""Nonlinear flexible-link dynamics (paper eq. 3), derived with CasADi from the Lagrangian.

Generalised coordinates ``q = [theta, eta_1..eta_n]`` with ``w(x, t) = sum_j phi_j(x) eta_j(t)`` (eq. 2),
``phi_j`` the clamped-payload modes of the model (``model.basis``, mass-normalised).

Kinetic energy (link point at ``(x, w)`` in the frame rotating with the hub,
``|v|^2 = (w_dot + theta_dot x)^2 + theta_dot^2 w^2``)::

    T = 1/2 J_h th'^2 + 1/2 int rhoA [(w' + th' x)^2 + th'^2 w^2] dx
        + 1/2 M [(w_L' + th' L)^2 + th'^2 w_L^2] + 1/2 J (th' + w'_L')^2
      = 1/2 (m_rr0 + eta^T M_w eta) th'^2 + th' m_rf^T eta' + 1/2 eta'^T M_ff eta'

    m_rr0 = J_h + rhoA L^3/3 + M L^2 + J,   J_h = hub + gear_ratio^2 rotor inertia
    m_rf_j = int rhoA x phi_j + M L phi_j(L) + J phi_j'(L)                     (participation)
    M_ff_ij = int rhoA phi_i phi_j + M phi_i(L) phi_j(L) + J phi_i'(L) phi_j'(L)  (= I, mass-normalised)
    M_w_ij  = int rhoA phi_i phi_j + M phi_i(L) phi_j(L)                      (eta-dependent M_rr)

Potential energy (world height ``y = x sin(theta) + w cos(theta)``)::

    V = 1/2 sum omega_j^2 eta_j^2 + g sin(theta) (rhoA L^2/2 + M L) + g cos(theta) k_g^T eta
    k_g_j = int rhoA phi_j + M phi_j(L)

Generalised forces: ``tau - b th' - F_c tanh(th'/v_eps)`` on theta, ``-2 zeta_j omega_j eta_j'`` on
eta_j, and for a force F normal to the link at x_c: ``F x_c`` on theta, ``F phi_j(x_c)`` on eta_j.
Lagrange: ``M(q) q'' = Q - (d/dq (dT/dq')) q' + dT/dq - dV/dq``; CasADi builds ``M = hess_q'(T)`` and the
rest by ``jacobian``/``gradient``. ``M_rr`` depends on eta (kept, not linearised); the other blocks are
constant, so ``M q'' = r`` is solved by the Schur complement on ``M_rr`` with ``M_ff^-1`` precomputed.

Neglected: axial foreshortening and geometric (centrifugal/gravity) stiffening of the beam, shear
deformation and rotary inertia of the cross-section (Euler-Bernoulli), the payload's centre-of-mass
offset from the tip, modes above n, gear backlash and compliance, motor electrical dynamics.

Modal integrals use Gauss-Legendre quadrature of ``Mode.shape`` on [0, L] (64 nodes).

Integration (``integrator``), torque, obstacle presence and push forces held over the control period:
"rk4", fixed-step RK4; with ``split_onset`` (the contact step size) a step in which an obstacle is
predicted to be touched is split at the linearly predicted onset. "etd", Krogstad's ETD-RK4 with the
plant linearised at q = 0 exact (:mod:`fltune.sim.exponential`; its matrices in the environment
vector ``e`` after :func:`env_params`' entries, one block per plant (``exp_slot``: 0 free, 1
contact)), and ``split_pieces`` RK4 sub-steps of the "rk4" scheme in a sub-step with an event
(docs/simulator.md, "Integration step").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "PlantParams", "plant_params", "PlantLayout", "build_plant", "Plant", "env_params",
    "default_substeps", "etd_substeps", "etd_contact_substeps", "linear_omega_max", "INTEGRATORS", "modal_integrals", "DEFAULT_FRICTION_VELOCITY_RAD_S", "LOAD_CELL_STATES",
]

#: Extra plant states when obstacles exist (appended to ``x``): the load cell's low-pass output
#: ``F_f`` (N) and its rate (N/s), the impulse ``J = int F dt`` (N s), and two per-period maxima
#: evaluated at every RK4 sub-step (raw ``F`` and ``F_f``, N; reset at the start of each period).
LOAD_CELL_STATES = 5

#: Integration schemes of :class:`Plant`: "etd" (exponential, linear part exact; fltune.sim.exponential)
#: and "rk4" (the classical fixed-step RK4 of earlier versions).
INTEGRATORS = ("etd", "rk4")

#: ``rate h`` bound of the exponential integrator's remainder (:func:`etd_substeps`).
ETD_OMEGA_H = 0.5
#: ``omega_max h`` bound of the exponential integrator's contact step (:func:`etd_contact_substeps`).
ETD_CONTACT_OMEGA_H = 1.0

#: Friction knee of the exponential step (:class:`Plant`): a sub-step whose linearly predicted drive
#: speed range reaches ``|w| < KNEE_BAND v_eps`` and moves by more than ``KNEE_FAST v_eps`` runs RK4
#: pieces instead.
KNEE_BAND = 3.0
KNEE_FAST = 0.5

#: Coulomb friction is regularised as ``F_c tanh(theta_dot / v_eps)``; v_eps default (rad/s). Raised
#: automatically when the regularised slope F_c/v_eps would make the joint stiff for the step size.
DEFAULT_FRICTION_VELOCITY_RAD_S = 1e-2

_SCALARS = ("m_rr0", "grav_r", "b_visc", "f_coul", "v_eps", "tau_peak", "length")
_VECTORS = ("m_rf", "k_g", "omega2", "dmp", "strain", "phi_L", "dphi_L")
_MATRICES = ("M_w", "M_ff", "M_ff_inv")
from .effects import BENCH_SCALARS as _BENCH, PlantEffects  # noqa: E402  (appended to the vector)


@dataclass(frozen=True)
class PlantParams:
    """Numeric plant constants (SI). Matrices n x n, vectors n."""
    n: int
    m_rr0: float
    grav_r: float
    b_visc: float
    f_coul: float
    v_eps: float
    tau_peak: float
    length: float
    m_rf: np.ndarray
    k_g: np.ndarray
    omega2: np.ndarray
    dmp: np.ndarray
    strain: np.ndarray
    phi_L: np.ndarray
    dphi_L: np.ndarray
    M_w: np.ndarray
    M_ff: np.ndarray
    M_ff_inv: np.ndarray
    shapes: tuple  # the Mode objects (for phi at contact/push points)
    encoder_resolution_rad: float | None = None
    # bench effects (fltune/sim/effects.py): constants, and which ones the plant includes
    effects: PlantEffects = PlantEffects()
    tau_stall: float = 0.0
    omega_0: float = 1.0
    omega_c: float = 0.0
    f_static: float = 0.0
    v_stribeck: float = 1.0
    stop_lo: float = 0.0
    stop_hi: float = 0.0
    stop_k: float = 0.0
    stop_c: float = 0.0
    backlash: float = 0.0
    gear_k: float = 0.0
    gear_c: float = 0.0
    j_motor: float = 0.0
    omega_aa: float = 0.0

    def phi(self, x: float) -> np.ndarray:
        """Mode shapes at x (m), shape (n,)."""
        return np.array([float(m.shape(x)) for m in self.shapes])

    def vector(self) -> np.ndarray:
        """Flat parameter vector in :class:`PlantLayout` order."""
        parts = [np.array([getattr(self, s) for s in _SCALARS], dtype=float)]
        parts += [np.asarray(getattr(self, v), dtype=float).reshape(-1) for v in _VECTORS]
        parts += [np.asarray(getattr(self, m), dtype=float).reshape(-1, order="F") for m in _MATRICES]
        parts.append(np.array([getattr(self, s) for s in _BENCH], dtype=float))
        return np.concatenate(parts)


class PlantLayout:
    """Slices of the flat plant parameter vector for n modes."""

    def __init__(self, n: int):
        self.n = n
        self.size = len(_SCALARS) + n * len(_VECTORS) + n * n * len(_MATRICES) + len(_BENCH)

    def unpack(self, p):
        """Symbolic (or numeric) unpacking: dict name -> scalar / column / n x n matrix."""
        import casadi as ca
        n, out, i = self.n, {}, 0
        for s in _SCALARS:
            out[s] = p[i]
            i += 1
        for v in _VECTORS:
            out[v] = p[i:i + n]
            i += n
        for m in _MATRICES:
            out[m] = ca.reshape(p[i:i + n * n], n, n)
            i += n * n
        for s in _BENCH:
            out[s] = p[i]
            i += 1
        return out


_LEGGAUSS: dict = {}


def _leggauss(n: int):
    """``numpy.polynomial.legendre.leggauss(n)``, cached (read-only arrays)."""
    hit = _LEGGAUSS.get(n)
    if hit is None:
        hit = tuple(np.polynomial.legendre.leggauss(n))
        for a in hit:
            a.flags.writeable = False
        _LEGGAUSS[n] = hit
    return hit


def modal_integrals(modes, rho_a: float, length: float, n_quad: int = 64):
    """Gauss-Legendre modal integrals over the link.

    Returns ``(int rhoA phi, int rhoA x phi, int rhoA phi phi^T)`` for the given modes.
    """
    xg, wg = _leggauss(n_quad)
    x = 0.5 * length * (xg + 1.0)
    w = 0.5 * length * wg * rho_a
    phi = np.array([np.asarray(m.shape(x), dtype=float) for m in modes])  # n x q
    return phi @ w, phi @ (w * x), (phi * w) @ phi.T


def plant_params(model, friction_velocity_rad_s: float | None = None,
                 effects: PlantEffects | None = None, anti_alias_hz: float = 0.0) -> PlantParams:
    """Plant constants from a :class:`fltune.model.Model` (uses ``model.basis`` and ``model.robot``).

    ``effects`` (default none: today's ideal plant) adds the bench effects' constants
    (:func:`fltune.sim.effects.bench_constants`); ``anti_alias_hz`` is the strain low-pass corner, Hz.
    """
    robot = model.robot
    modes = tuple(model.basis)
    n = len(modes)
    link, pay, joint = robot.link, robot.payload, robot.joint
    L, rho_a = link.length_m, link.mass_per_length_kg_m
    M, J = pay.mass_kg, pay.inertia_kg_m2
    g = robot.gravity_m_s2
    i_phi, i_xphi, i_phiphi = modal_integrals(modes, rho_a, L)
    phi_L = np.array([float(m.shape(L)) for m in modes])
    dphi_L = np.array([float(m.slope(L)) for m in modes])
    j_h = joint.hub_inertia_kg_m2 + joint.reflected_rotor_inertia_kg_m2
    m_w = i_phiphi + M * np.outer(phi_L, phi_L)
    m_ff = m_w + J * np.outer(dphi_L, dphi_L)
    omega = np.array([m.omega_rad_s for m in modes])
    zeta = np.array([m.damping_ratio for m in modes])
    peak = joint.peak_torque_nm
    base = PlantParams(
        n=n,
        m_rr0=j_h + rho_a * L ** 3 / 3.0 + M * L ** 2 + J,
        grav_r=g * (rho_a * L ** 2 / 2.0 + M * L),
        b_visc=joint.viscous_friction_nm_s_rad,
        f_coul=joint.coulomb_friction_nm,
        v_eps=DEFAULT_FRICTION_VELOCITY_RAD_S if friction_velocity_rad_s is None
        else float(friction_velocity_rad_s),
        tau_peak=peak if math.isfinite(peak) else 1e300,
        length=L,
        m_rf=i_xphi + M * L * phi_L + J * dphi_L,
        k_g=g * (i_phi + M * phi_L),
        omega2=omega ** 2,
        dmp=2.0 * zeta * omega,
        strain=np.array([m.strain_per_modal_coordinate for m in modes]),
        phi_L=phi_L,
        dphi_L=dphi_L,
        M_w=m_w,
        M_ff=m_ff,
        M_ff_inv=np.linalg.inv(m_ff),
        shapes=modes,
        encoder_resolution_rad=joint.encoder_resolution_rad,
    )
    if effects is not None and effects.any:
        import dataclasses
        from .effects import bench_constants
        return dataclasses.replace(base, **bench_constants(robot, base, effects, anti_alias_hz))
    return base


def env_params(pp: PlantParams, obstacles, pushes, load_cell=(2.0 * math.pi * 30.0, 0.7)) -> np.ndarray:
    """Flat environment vector: per obstacle [angle, x_c, k, c, phi(x_c)], per push [x_p, phi(x_p)],
    then, when there are obstacles, the load cell's ``[omega_lc (rad/s), zeta_lc]``."""
    parts = []
    for ob in obstacles:
        parts.append(np.concatenate([[ob.angle_rad, ob.position_m, ob.stiffness, ob.damping],
                                     pp.phi(ob.position_m)]))
    for pu in pushes:
        parts.append(np.concatenate([[pu.position_m], pp.phi(pu.position_m)]))
    if obstacles:
        parts.append(np.array([float(load_cell[0]), float(load_cell[1])]))
    return np.concatenate(parts) if parts else np.zeros(0)


def linear_omega_max(pp: PlantParams, obstacles=()) -> float:
    """Highest natural frequency (rad/s) of the plant linearised at q = 0, joint free, with every
    obstacle's contact spring ``k g g^T`` (``g = [x_c, phi(x_c)]``) added."""
    n = pp.n
    mass = np.zeros((n + 1, n + 1))
    mass[0, 0] = pp.m_rr0
    mass[0, 1:] = mass[1:, 0] = pp.m_rf
    mass[1:, 1:] = pp.M_ff
    k = np.zeros((n + 1, n + 1))
    k[1:, 1:] = np.diag(pp.omega2)
    for ob in obstacles:
        gvec = np.concatenate([[ob.position_m], pp.phi(ob.position_m)])
        k = k + ob.stiffness * np.outer(gvec, gvec)
    lam = np.linalg.eigvals(np.linalg.solve(mass, k)).real
    return math.sqrt(max(lam.max(), 0.0))


def etd_contact_substeps(pp: PlantParams, sample_period_s: float, obstacles,
                         omega_h: float = ETD_CONTACT_OMEGA_H) -> int:
    """Contact-step sub-steps of the exponential integrator: at least :func:`etd_substeps`, and
    ``omega_max h <= omega_h`` with the contact springs (the spring is exact inside the step, but the
    per-period force maxima are taken at the sub-step ends and 3 interior points, and contact
    bounces are shorter than a period)."""
    m = max(1, int(math.ceil(sample_period_s * linear_omega_max(pp, obstacles) / omega_h)))
    return _ladder(max(m, etd_substeps(pp, sample_period_s)))


def etd_substeps(pp: PlantParams, sample_period_s: float, omega_h: float = ETD_OMEGA_H) -> int:
    """Sub-steps per control period of the exponential integrator (``integrator="etd"``).

    The linear part (modes, contact springs, current-loop, anti-alias and load-cell lags) is exact,
    so only the remainder's rates count: the regularised friction slope ``F/(v_eps J)`` (Coulomb and
    Stribeck levels), the joint viscous rate, the end-stop and gear springs (penalty springs switched
    on by a state, not part of ``L``), each held to ``rate h <= omega_h``. Same ladder as
    :func:`default_substeps`.
    """
    from .effects import bench_rate
    f_level = max(pp.f_coul, pp.f_static if pp.effects.stribeck else 0.0)
    j = pp.j_motor if pp.effects.backlash else pp.m_rr0
    rate = max(f_level / (pp.v_eps * j) + pp.b_visc / j, bench_rate(pp, omega_h, lags=False), 1e-9)
    return _ladder(max(1, int(math.ceil(sample_period_s * rate / omega_h))))


def _ladder(m: int) -> int:
    ladder = (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 40, 50, 60, 80, 100)
    for v in ladder:
        if v >= m:
            return v
    return int(math.ceil(m / 25.0) * 25)


def default_substeps(pp: PlantParams, sample_period_s: float, obstacles=(),
                     omega_h: float = 0.2, load_cell_omega: float = 0.0) -> int:
    """RK4 sub-steps per control period so that ``omega_max * h <= omega_h``.

    ``omega_max`` is the highest natural frequency of the linearised plant at q = 0 with the joint free,
    with every obstacle's contact spring added (so the stiff penalty contact is resolved too), and the
    regularised Coulomb slope ``F_c/(v_eps m_rr0)`` and the load cell's ``load_cell_omega`` (rad/s,
    its low-pass is integrated with the plant) counted as rates. Rounded up to the ladder
    1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 40, ... (fewer distinct compiled structures).
    """
    w_max = linear_omega_max(pp, obstacles)
    rate = pp.f_coul / (pp.v_eps * pp.m_rr0) + pp.b_visc / pp.m_rr0 + float(np.max(pp.dmp, initial=0.0))
    from .effects import bench_rate
    w_max = max(w_max, rate, float(load_cell_omega), bench_rate(pp, omega_h), 1e-9)
    m = max(1, int(math.ceil(sample_period_s * w_max / omega_h)))
    # round up to a short ladder so perturbed (Monte Carlo) plants share compiled fast-path functions
    ladder = (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 40, 50, 60, 80, 100)
    for v in ladder:
        if v >= m:
            return v
    return int(math.ceil(m / 25.0) * 25)


class Plant:
    """CasADi functions of the plant for n modes, n_obs obstacles and n_push pushes.

    State ``x = [theta, eta (n), theta_dot, eta_dot (n)]``. All constants are inputs:
    ``p`` (:class:`PlantLayout`), ``e`` (:func:`env_params`).

    With obstacles, ``step``/``substep``/``step_call`` integrate the augmented state
    ``xa = [x, F_f, F_f', J, Fmax, F_fmax]`` (``nxa = 2(n+1) + LOAD_CELL_STATES``): the load cell + DAQ
    as the second-order low-pass ``F_f'' = omega_lc^2 (F - F_f) - 2 zeta_lc omega_lc F_f'`` of the total
    contact force ``F`` and the impulse ``J' = F``, integrated by the same RK4 steps as the plant (so
    they see the force at every sub-step, not only at the control instants), and the per-period
    maxima of ``F`` and ``F_f`` over the period's start and every sub-step end, and (``split_onset``)
    the force ``c * pen_rate`` just after a predicted contact onset, where the Kelvin-Voigt contact
    force jumps (reset by each ``step``). Without obstacles ``xa = x``.

    Attributes (casadi.Function)
    ----------------------------
    ode(x, tau, on, side, fpush, p, e) -> xdot
    contact(x, on, side, p, e) -> per-obstacle contact force (N, >= 0)
    coord(x, e) -> per-obstacle arc coordinate ``x_c theta + w(x_c)`` minus ``x_c alpha`` (m)
    energy(x, p) -> T + V (J)
    outputs(x, p) -> [strain_true, tip_x, tip_y, tip_angle, w_L]
    total_contact(x, on, side, p, e) -> total contact force F (N)
    step(xa, tau, on, side, fpush, p, e) -> xa after one control period (``substeps`` RK4 steps)
    substep(...) -> one RK4 step; :meth:`step_call` chains it on MX symbols (compact generated code)
    """

    def __init__(self, n: int, n_obs: int, n_push: int, sample_period_s: float, substeps: int,
                 split_onset: bool = False, effects: PlantEffects | None = None,
                 integrator: str = "rk4", exp_slot: int = 0, split_pieces: int = 1):
        import casadi as ca
        self.n, self.n_obs, self.n_push = n, n_obs, n_push
        if integrator not in INTEGRATORS:
            from fltune.errors import InputError
            raise InputError(f"must be one of {', '.join(INTEGRATORS)}, got {integrator!r}",
                             field="integrator")
        self.integrator, self.exp_slot = integrator, int(exp_slot)
        self.split_pieces = int(split_pieces)
        ef = self.effects = effects if effects is not None else PlantEffects()
        self.split_onset = bool(split_onset and n_obs)
        self.sample_period_s, self.substeps = float(sample_period_s), int(substeps)
        #: everything this plant's functions depend on (the loop caches of fltune.sim.prepared use it)
        self.cache_key = (n, n_obs, n_push, self.sample_period_s, self.substeps, self.split_onset, ef,
                          integrator, self.exp_slot, self.split_pieces)
        lay = PlantLayout(n)
        self.layout = lay
        nq = n + 1
        q = ca.SX.sym("q", nq)
        qd = ca.SX.sym("qd", nq)
        xe = ca.SX.sym("xe", ef.n_extra_states)   # bench-effect states (effects.n_extra_states)
        x = ca.vertcat(q, qd, xe)
        p = ca.SX.sym("p", lay.size)
        n_lc = LOAD_CELL_STATES if n_obs else 0
        self.nx = 2 * nq + ef.n_extra_states       # plant state incl. the bench-effect states
        self.nxa = self.nx + n_lc
        self.n_env = n_obs * (4 + n) + n_push * (1 + n) + (2 if n_obs else 0)
        if integrator == "etd":
            from .exponential import exp_layout
            self.exp_layout = exp_layout(n, ef, n_obs)
            n_e = self.n_env + 2 * self.exp_layout.block_size    # [env, free plant's, contact plant's]
        else:
            self.exp_layout, n_e = None, self.n_env
        e = ca.SX.sym("e", n_e)
        tau = ca.SX.sym("tau")
        on = ca.SX.sym("on", n_obs)
        side = ca.SX.sym("side", n_obs)
        fpush = ca.SX.sym("fpush", n_push)
        P = lay.unpack(p)
        th, eta, thd, etad = q[0], q[1:], qd[0], qd[1:]
        # energies
        m_rr = P["m_rr0"] + ca.dot(eta, ca.mtimes(P["M_w"], eta))
        kin = 0.5 * m_rr * thd ** 2 + thd * ca.dot(P["m_rf"], etad) \
            + 0.5 * ca.dot(etad, ca.mtimes(P["M_ff"], etad))
        pot = 0.5 * ca.dot(P["omega2"], eta ** 2) + P["grav_r"] * ca.sin(th) \
            + ca.cos(th) * ca.dot(P["k_g"], eta)
        # Lagrange: M qdd = Q - (d/dq dT/dqd) qd + dT/dq - dV/dq
        mass = ca.hessian(kin, qd)[0]
        mom = ca.gradient(kin, qd)
        bias = ca.jtimes(mom, q, qd) - ca.gradient(kin, q) + ca.gradient(pot, q)
        # generalised forces
        if not ef.any:
            fric = P["b_visc"] * thd + P["f_coul"] * ca.tanh(thd / P["v_eps"])
            gen = ca.vertcat(tau - fric, -P["dmp"] * etad)
            xe_dot, e_bench = ca.SX(0, 1), 0
        else:
            gen_th, xe_dot, e_bench = _bench_forces(ef, P, th, thd, eta, tau, xe)
            gen = ca.vertcat(gen_th, -P["dmp"] * etad)
        forces, coords = [], []
        for i in range(n_obs):
            o = i * (4 + n)
            alpha, xc, k, c = e[o], e[o + 1], e[o + 2], e[o + 3]
            phic = e[o + 4:o + 4 + n]
            s = xc * th + ca.dot(phic, eta) - xc * alpha    # arc coordinate relative to the stop
            sd = xc * thd + ca.dot(phic, etad)
            pen, pen_rate = side[i] * s, side[i] * sd
            f = on[i] * ca.if_else(pen > 0, ca.fmax(0, k * pen + c * pen_rate), 0)
            forces.append(f)
            coords.append(s)
            gen = gen - side[i] * f * ca.vertcat(xc, phic)
        o0 = n_obs * (4 + n)
        for i in range(n_push):
            o = o0 + i * (1 + n)
            gen = gen + fpush[i] * ca.vertcat(e[o], e[o + 1:o + 1 + n])
        rhs = gen - bias
        # Schur complement solve: M = [[m_rr, m_rf^T], [m_rf, M_ff]], M_ff constant
        mrf = mass[1:, 0]
        minv = P["M_ff_inv"]
        r_th, r_eta = rhs[0], rhs[1:]
        y = ca.mtimes(minv, r_eta)
        z = ca.mtimes(minv, mrf)
        thdd = (r_th - ca.dot(mrf, y)) / (mass[0, 0] - ca.dot(mrf, z))
        etadd = y - z * thdd
        xdot = ca.vertcat(qd, thdd, etadd, xe_dot)
        self.mass = ca.Function("mass", [x, p], [mass])
        self.ode = ca.Function("ode", [x, tau, on, side, fpush, p, e], [xdot])
        self.contact = ca.Function("contact", [x, on, side, p, e],
                                   [ca.vertcat(*forces) if forces else ca.SX(0, 1)])
        self.coord = ca.Function("coord", [x, e], [ca.vertcat(*coords) if coords else ca.SX(0, 1)])
        self.energy = ca.Function("energy", [x, p], [kin + pot + e_bench])
        w_l = ca.dot(P["phi_L"], eta)
        L = P["length"]
        tip_x = L * ca.cos(th) - w_l * ca.sin(th)
        tip_y = L * ca.sin(th) + w_l * ca.cos(th)
        self.outputs = ca.Function("outputs", [x, p], [ca.vertcat(
            ca.dot(P["strain"], eta), tip_x, tip_y, ca.atan2(tip_y, tip_x), w_l)])
        ftot = sum(forces[1:], forces[0]) if forces else ca.SX(0.0)
        self.total_contact = ca.Function("total_contact", [x, on, side, p, e], [ftot])
        if n_obs:
            # load cell + DAQ low-pass and impulse, integrated with the plant (bench-models.md, Instruments)
            o_lc = n_obs * (4 + n) + n_push * (1 + n)
            w_lc, z_lc = e[o_lc], e[o_lc + 1]
            lc = ca.SX.sym("lc", 3)
            xl = ca.vertcat(x, lc)
            xldot = ca.vertcat(xdot, lc[1], w_lc ** 2 * (ftot - lc[0]) - 2.0 * z_lc * w_lc * lc[1], ftot)
            f = ca.Function("ode_lc", [xl, tau, on, side, fpush, p, e], [xldot])
        else:
            f = self.ode
        # RK4 over one control period, torque and environment held (ZOH)
        h = self.sample_period_s / self.substeps
        nxl = self.nx + (3 if n_obs else 0)
        xk = ca.SX.sym("xk", self.nxa)
        xkl = xk[:nxl]
        def rk4(x0, hh, on_seg):
            k1 = f(x0, tau, on_seg, side, fpush, p, e)
            k2 = f(x0 + hh / 2 * k1, tau, on_seg, side, fpush, p, e)
            k3 = f(x0 + hh / 2 * k2, tau, on_seg, side, fpush, p, e)
            k4 = f(x0 + hh * k3, tau, on_seg, side, fpush, p, e)
            return x0 + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

        args = [xk, tau, on, side, fpush, p, e]

        def with_maxima(x_end, f_onset=None):
            """Append the running maxima of the raw and the filtered force at this sub-step's end."""
            if not n_obs:
                return x_end
            f_end = self.total_contact(x_end[:self.nx], on, side, p, e)
            if f_onset is not None:
                f_end = ca.fmax(f_end, f_onset)
            return ca.vertcat(x_end, ca.fmax(xk[nxl], f_end), ca.fmax(xk[nxl + 1], x_end[self.nx]))

        plain = ca.Function("rk4_plain", args, [with_maxima(rk4(xkl, h, on))])
        self._f_lc, self._veps, self._pj = f, P["v_eps"], P
        self._drive_index = 2 * nq + int(ef.current_loop) + 1 if ef.backlash else nq
        if integrator == "etd":
            self.substep = self._etd_substep(ca, args, h, with_maxima, nxl)
        elif not self.split_onset:
            self.substep = plain
        else:
            # Contact onset inside the step: the damper makes the force jump to c*pen_rate at
            # pen = 0+, which a fixed step integrates only to first order. Split the step at the
            # linearly predicted first onset: RK4 over [0, tau*] with the obstacles about to be hit
            # still off (the "before" branch, also at the end point), then over [tau*, h] with them on.
            # Only a sub-step with a predicted onset runs the two halves (a conditional, so the other
            # sub-steps cost one RK4 step); without an onset the split step equals the plain one
            # (t_split = h, the second half has length 0), so both give the same numbers.
            eta_k, etad_k = xk[1:nq], xk[nq + 1:2 * nq]
            t_split = ca.SX(h)
            conds = []
            for i in range(n_obs):
                o = i * (4 + n)
                alpha, xc, phic = e[o], e[o + 1], e[o + 4:o + 4 + n]
                pen = side[i] * (xc * xk[0] + ca.dot(phic, eta_k) - xc * alpha)
                rate = side[i] * (xc * xk[nq] + ca.dot(phic, etad_k))
                rate_safe = ca.if_else(rate > 0, rate, 1.0)
                cond = ca.logic_and(ca.logic_and(on[i] > 0, pen <= 0),
                                    ca.logic_and(rate > 0, pen + rate * h > 0))
                conds.append(cond)
                t_split = ca.if_else(cond, ca.fmin(t_split, -pen / rate_safe), t_split)
            t_split = ca.fmax(0.0, ca.fmin(t_split, h))
            on_before = ca.vertcat(*[ca.if_else(conds[i], 0.0, on[i]) for i in range(n_obs)])
            x_split = rk4(xkl, t_split, on_before)
            x_next = rk4(x_split, h - t_split, on)
            # the force just after the onset: the Kelvin-Voigt contact jumps to c * pen_rate at pen = 0+
            f_onset = ca.SX(0.0)
            for i in range(n_obs):
                o = i * (4 + n)
                xc, c, phic = e[o + 1], e[o + 3], e[o + 4:o + 4 + n]
                rate_s = side[i] * (xc * x_split[nq] + ca.dot(phic, x_split[nq + 1:2 * nq]))
                f_onset = ca.fmax(f_onset, ca.if_else(conds[i], ca.fmax(0.0, c * rate_s), 0.0))
            split = ca.Function("rk4_split", args, [with_maxima(x_next, f_onset)])
            any_onset = conds[0]
            for cnd in conds[1:]:
                any_onset = ca.logic_or(any_onset, cnd)
            onset = ca.Function("onset", args, [any_onset])
            am = [ca.MX.sym(f"a{j}", a.sparsity()) for j, a in enumerate(args)]
            self.substep = ca.Function("rk4", am, [ca.if_else(onset(*am), split(*am), plain(*am), True)])
        if n_obs:
            # a period starts its maxima from the force at its first instant
            f0 = self.total_contact(xk[:self.nx], on, side, p, e)
            self.period_start = ca.Function("period_start", [xk, on, side, p, e],
                                            [ca.vertcat(xkl, f0, xk[self.nx])])
        else:
            self.period_start = None
        am = [ca.MX.sym(f"a{j}", a.sparsity()) for j, a in enumerate(args)]
        self.step = ca.Function("step", am, [self.step_call(*am)])
        # one packed input: per-call argument conversion dominates small CasADi calls
        sizes = [self.nxa, 1, n_obs, n_obs, n_push, lay.size, e.numel()]
        z = ca.MX.sym("z", sum(sizes))
        offs = [0]
        for sz in sizes:
            offs.append(offs[-1] + sz)
        self.packed_offsets = offs
        self.step_packed = ca.Function("step_packed", [z], [self.step(*ca.vertsplit(z, offs))])
        self._x, self._p, self._e = x, p, e


    def _exp_data(self, ca, e, variant: int):
        """Symbolic matrices of one variant (0 free, i + 1 obstacle i) of this plant's block."""
        lay = self.exp_layout
        off = self.n_env + self.exp_slot * lay.block_size
        if variant:
            off += lay.free_size + (variant - 1) * lay.contact_size
        nc, ncc, r, nl, nn = lay.nx, len(lay.cc), len(lay.acc), len(lay.lc), len(lay.lcn)
        out, pos = {}, [off]

        def take(name, a, b):
            out[name] = ca.reshape(e[pos[0]:pos[0] + a * b], a, b)
            pos[0] += a * b
        take("E2", nc, ncc)
        take("E", nc, ncc)
        for nm in ("P1", "P2", "Q1", "Q2", "F1", "F2", "F3"):
            take(nm, nc, r)
        take("Ell", nl, nl)
        for nm in ("F1l", "F2l", "F3l"):
            take(nm, nl, nn)
        take("Lacc", r, ncc)
        if variant:
            take("Elc", nl, ncc)
            for nm in ("F1la", "F2la", "F3la"):
                take(nm, nl, r)
            take("flin", 1, ncc)
            from .exponential import INTERIOR
            for j in range(len(INTERIOR)):
                take(f"R{j}", 2, ncc)
                take(f"T{j}", 2, r)
        return out

    def _etd_variant(self, ca, args, h, with_maxima, nxl, variant: int):
        """One exponential (Krogstad ETD-RK4) step of length h with the linear part of ``variant``."""
        from .exponential import INTERIOR
        xk, tau, on, side, fpush, p, e = args
        lay, n, nx = self.exp_layout, self.n, self.nx
        D = self._exp_data(ca, e, variant)
        acc = lay.acc
        sd = side[variant - 1] if variant else None
        if self.n_obs:
            o_lc = self.n_obs * (4 + n) + self.n_push * (1 + n)
            w2 = e[o_lc] ** 2

        def N(xc_):
            """Remainder rows: accelerations (plant) and, with obstacles, [F_f'', J'] (load cell)."""
            xcc = ca.vertcat(xc_, tau, 1.0)
            fx = self.ode(xc_, tau, on, side, fpush, p, e)
            nu_a = ca.vertcat(*[fx[i] for i in acc]) - ca.mtimes(D["Lacc"], xcc)
            if not self.n_obs:
                return nu_a, None
            dF = self.total_contact(xc_, on, side, p, e)
            if variant:
                dF = dF - sd * ca.mtimes(D["flin"], xcc)
            return nu_a, ca.vertcat(w2 * dF, dF)

        x0 = xk[:nx]
        x0cc = ca.vertcat(x0, tau, 1.0)
        n1, l1 = N(x0)
        e2x = ca.mtimes(D["E2"], x0cc)
        ex = ca.mtimes(D["E"], x0cc)
        a = e2x + ca.mtimes(D["P1"], n1)
        na_, la = N(a)
        b = a + ca.mtimes(D["P2"], na_ - n1)
        nb, lb = N(b)
        c = ex + ca.mtimes(D["Q1"], n1) + ca.mtimes(D["Q2"], nb - n1)
        nc_, lc_ = N(c)
        x_core = ex + ca.mtimes(D["F1"], n1) + ca.mtimes(D["F2"], na_ + nb) + ca.mtimes(D["F3"], nc_)
        if not self.n_obs:
            return with_maxima(x_core)
        xl0 = xk[nx:nxl]
        x_lc = ca.mtimes(D["Ell"], xl0) + ca.mtimes(D["F1l"], l1) + ca.mtimes(D["F2l"], la + lb) \
            + ca.mtimes(D["F3l"], lc_)
        f_int = None
        if variant:
            x_lc = x_lc + sd * (ca.mtimes(D["Elc"], x0cc) + ca.mtimes(D["F1la"], n1)
                                + ca.mtimes(D["F2la"], na_ + nb) + ca.mtimes(D["F3la"], nc_))
            o = (variant - 1) * (4 + n)
            alpha, xc, k, cd = e[o], e[o + 1], e[o + 2], e[o + 3]
            f_int = ca.SX(0.0)
            for j in range(len(INTERIOR)):    # contact force inside the step (per-period maxima)
                s_ = ca.mtimes(D[f"R{j}"], x0cc) + ca.mtimes(D[f"T{j}"], n1)
                pen, rate = sd * (s_[0] - xc * alpha), sd * s_[1]
                fj = on[variant - 1] * ca.if_else(pen > 0, ca.fmax(0, k * pen + cd * rate), 0)
                f_int = ca.fmax(f_int, fj)
        return with_maxima(ca.vertcat(x_core, x_lc), f_int)

    def _etd_substeps(self, ca, f, args, h, with_maxima, nxl):
        """The exponential sub-step: the contact variant of the first obstacle in contact at the
        sub-step start (short-circuit switch), else the free variant."""
        free = ca.Function("etd_free", args, [self._etd_variant(ca, args, h, with_maxima, nxl, 0)])
        xk, tau, on, side, fpush, p, e = args
        n, nq = self.n, self.n + 1
        am = [ca.MX.sym(f"a{j}", a.sparsity()) for j, a in enumerate(args)]
        out = free(*am)
        for i in reversed(range(self.n_obs)):
            o = i * (4 + n)
            alpha, xc, phic = e[o], e[o + 1], e[o + 4:o + 4 + n]
            pen = side[i] * (xc * xk[0] + ca.dot(phic, xk[1:nq]) - xc * alpha)
            inc = ca.Function(f"in_contact{i}", args, [ca.logic_and(on[i] > 0, pen > 0)])
            var = ca.Function(f"etd_contact{i}", args,
                              [self._etd_variant(ca, args, h, with_maxima, nxl, i + 1)])
            out = ca.if_else(inc(*am), var(*am), out, True)
        return ca.Function("etd", am, [out])

    def _etd_substep(self, ca, args, h, with_maxima, nxl):
        """Exponential sub-step, or ``split_pieces`` sub-steps of the RK4 scheme (with its onset
        split) where the remainder changes within the step faster than the step resolves: a
        predicted contact onset or separation, the joint entering or leaving an end stop, the drive
        speed crossing the friction knee, the current loop carrying the torque across an envelope
        limit (:meth:`_events`)."""
        etd = self._etd_substeps(ca, None, args, h, with_maxima, nxl)
        rk = build_plant(self.n, self.n_obs, self.n_push, self.sample_period_s,
                         self.substeps * self.split_pieces, split_onset=self.split_onset,
                         effects=self.effects)
        self.rk4_plant = rk
        am = [ca.MX.sym(f"a{j}", a.sparsity()) for j, a in enumerate(args)]
        xm = am[0]
        e_rk = am[6][:self.n_env]
        for _ in range(self.split_pieces):
            xm = rk.substep(xm, am[1], am[2], am[3], am[4], am[5], e_rk)
        pieces = ca.Function("rk4_pieces", am, [xm])
        ev = ca.Function("events", args, [self._events(ca, args, h)])
        return ca.Function("etd_or_rk4", am, [ca.if_else(ev(*am), pieces(*am), etd(*am), True)])

    def _events(self, ca, args, h):
        """True where the sub-step [0, h] holds an event the exponential step resolves poorly."""
        xk, tau, on, side, fpush, p, e = args
        n, nq = self.n, self.n + 1
        xdot = self.ode(xk[:self.nx], tau, on, side, fpush, p, e)
        iw = self._drive_index
        w0, acc_w = xk[iw], xdot[iw]
        if self.effects.current_loop:   # the acceleration once the current loop has followed
            j_drive = self._pj["j_motor"] if self.effects.backlash else self._pj["m_rr0"]
            acc_2 = acc_w + (tau - xk[2 * nq]) / j_drive
        else:
            acc_2 = acc_w
        w1, w2 = w0 + h * acc_w, w0 + h * acc_2
        band = KNEE_BAND * self._veps
        lo, hi = ca.fmin(w0, ca.fmin(w1, w2)), ca.fmax(w0, ca.fmax(w1, w2))
        event = ca.logic_and(ca.logic_and(lo < band, hi > -band), (hi - lo) > KNEE_FAST * self._veps)
        if self.effects.envelope and self.effects.current_loop:
            from .actuator import torque_limits
            tlo, thi = torque_limits(w0, self._pj["tau_peak"], self._pj["tau_stall"], self._pj["omega_0"])
            tm = xk[2 * nq]
            event = ca.logic_or(event, ca.logic_or((tm - thi) * (tau - thi) < 0, (tm - tlo) * (tau - tlo) < 0))
        if self.effects.end_stops:
            # the joint in an end stop, entering or leaving it: the stop spring is in the remainder, and
            # against the hub side's inertia (the Schur complement of the free modes, far below m_rr0)
            # it is too stiff for the exponential step, so those sub-steps run the RK4 pieces
            th0, thd0 = xk[0], xk[nq]
            lo_b, hi_b = self._pj["stop_lo"], self._pj["stop_hi"]
            th_lin = th0 + h * thd0
            th_quad = th_lin + 0.5 * h * h * xdot[nq]
            inside = ca.logic_or(th0 >= hi_b, th0 <= lo_b)
            for b in (lo_b, hi_b):
                inside = ca.logic_or(inside, ca.logic_or((th0 - b) * (th_lin - b) <= 0,
                                                         (th0 - b) * (th_quad - b) <= 0))
            event = ca.logic_or(event, inside)
        for i in range(self.n_obs):     # onset or separation predicted (linear / quadratic in t)
            o = i * (4 + n)
            alpha, xc, k, c, phic = e[o], e[o + 1], e[o + 2], e[o + 3], e[o + 4:o + 4 + n]
            pen = side[i] * (xc * xk[0] + ca.dot(phic, xk[1:nq]) - xc * alpha)
            rate = side[i] * (xc * xk[nq] + ca.dot(phic, xk[nq + 1:2 * nq]))
            acc = side[i] * (xc * xdot[nq] + ca.dot(phic, xdot[nq + 1:2 * nq]))
            pen1 = pen + h * rate + 0.5 * h * h * acc
            rate1 = rate + h * acc
            onset = ca.logic_and(pen <= 0, ca.fmax(pen + h * rate, pen1) > 0)
            f0 = k * pen + c * rate
            sep = ca.logic_and(ca.logic_and(pen > 0, f0 > 0),
                               ca.logic_or(pen1 <= 0, k * pen1 + c * rate1 <= 0))
            event = ca.logic_or(event, ca.logic_and(on[i] > 0, ca.logic_or(onset, sep)))
        return event

    @staticmethod
    def _rk4_expr(ca, f, x0, hh, on_seg, tau, side, fpush, p, e):
        k1 = f(x0, tau, on_seg, side, fpush, p, e)
        k2 = f(x0 + hh / 2 * k1, tau, on_seg, side, fpush, p, e)
        k3 = f(x0 + hh / 2 * k2, tau, on_seg, side, fpush, p, e)
        k4 = f(x0 + hh * k3, tau, on_seg, side, fpush, p, e)
        return x0 + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def step_call(self, x, tau, on, side, fpush, p, e):
        """``substeps`` calls of the RK4 step on MX arguments (one body in the generated C)."""
        if self.period_start is not None:
            x = self.period_start(x, on, side, p, e)
        for _ in range(self.substeps):
            x = self.substep(x, tau, on, side, fpush, p, e)
        return x


def build_plant(n: int, n_obs: int, n_push: int, sample_period_s: float, substeps: int,
                split_onset: bool = False, effects: PlantEffects | None = None,
                integrator: str = "rk4", exp_slot: int = 0, split_pieces: int = 1) -> Plant:
    """Build (or fetch from the in-process cache) the CasADi plant functions."""
    key = (n, n_obs, n_push, float(sample_period_s), int(substeps), bool(split_onset and n_obs))
    eff = effects if effects is not None and effects.any else None
    key = key + (eff,)
    if integrator != "rk4":
        key = key + (integrator, int(exp_slot), int(split_pieces))
    pl = _CACHE.get(key)
    if pl is None:
        pl = Plant(*key[:7], *key[7:])
        _CACHE[key] = pl
    return pl


_CACHE: dict = {}


def _bench_forces(ef, P, th, thd, eta, tau, xe):
    """Joint generalised force, extra-state derivatives and extra energy of the bench effects.

    Drive chain: command ``tau`` -> current loop (state tau_m) -> torque-speed envelope at the motor
    speed -> motor side (backlash: own inertia, friction, gear dead zone to the link) -> link, with
    the end stops on the link angle. Extra states in :attr:`PlantEffects.n_extra_states` order.
    """
    import casadi as ca
    from .actuator import current_loop_rate, envelope_torque
    from .backlash import gear_energy, gear_torque
    from .endstop import end_stop_torque
    from .friction import friction_torque
    i, dots, energy = 0, [], 0
    tau_in = tau
    if ef.current_loop:
        tau_in = xe[i]
        dots.append(current_loop_rate(xe[i], tau, P["omega_c"]))
        i += 1
    omega_drive = thd
    if ef.backlash:
        th_mot, om_mot = xe[i], xe[i + 1]
        omega_drive = om_mot
    tau_del = envelope_torque(tau_in, omega_drive, P["tau_peak"], P["tau_stall"], P["omega_0"]) \
        if ef.envelope else tau_in
    fric = friction_torque(omega_drive, P["b_visc"], P["f_coul"], P["v_eps"],
                           P["f_static"] if ef.stribeck else None, P["v_stribeck"])
    if ef.backlash:
        delta = th_mot - th
        tau_g = gear_torque(delta, om_mot - thd, P["backlash"], P["gear_k"], P["gear_c"])
        dots += [om_mot, (tau_del - fric - tau_g) / P["j_motor"]]
        energy = energy + 0.5 * P["j_motor"] * om_mot ** 2 + gear_energy(delta, P["backlash"], P["gear_k"])
        gen_th = tau_g
        i += 2
    else:
        gen_th = tau_del - fric
    if ef.end_stops:
        gen_th = gen_th + end_stop_torque(th, thd, P["stop_lo"], P["stop_hi"], P["stop_k"], P["stop_c"])
        pen = ca.fmax(0, th - P["stop_hi"]) + ca.fmax(0, P["stop_lo"] - th)
        energy = energy + 0.5 * P["stop_k"] * pen ** 2
    if ef.anti_alias:
        dots.append(P["omega_aa"] * (ca.dot(P["strain"], eta) - xe[i]))
        i += 1
    return gen_th, (ca.vertcat(*dots) if dots else ca.SX(0, 1)), energy
