"""Exponential integrator of the plant: Krogstad's ETD-RK4 with the linearised plant exact
(docs/simulator.md, "Integration step").

The plant ODE is split as ``x' = f(x) = L x_a + N(x)`` on the augmented state ``x_a = [x, tau, 1]``
(the held torque and a constant 1 appended, both with zero derivative, so that the input and the
affine terms are part of the exactly integrated linear part). ``L`` is the plant linearised at
``q = 0``, ``q_dot = 0`` (:func:`linear_part`): mass with ``eta = 0``, modal stiffness and damping,
joint viscous friction, gravity's constant generalised force, the current-loop and anti-alias lags,
the load cell's filter and, in a contact variant, one obstacle's spring and damper. The remainder
``N = f - L x_a`` is non-zero only in the acceleration rows (and the load cell's force rows): the
friction's tanh, the envelope, the end stops, gravity's and the inertia's nonlinear parts, the
contact's deviation from its linear law.

One step of length h (Krogstad 2005, "Generalized integrating factor methods for stiff PDEs", eq. 3.4;
Hochbruck & Ostermann 2010, Acta Numerica 19, table 5.2 "Krogstad")::

    a  = E(h/2) x + h/2 phi1(hL/2) N(x)
    b  = a + h phi2(hL/2) (N(a) - N(x))
    c  = E(h) x + h phi1(hL) N(x) + 2h phi2(hL) (N(b) - N(x))
    x+ = E(h) x + h (phi1 - 3 phi2 + 4 phi3) N(x) + h (2 phi2 - 4 phi3) (N(a) + N(b))
         + h (4 phi3 - phi2) N(c)                                   (phi_k at hL)

``phi_k(z) = sum_j z^j / (j + k)!``; with ``N = 0`` the step is ``E(h) x`` exactly. The matrices are
computed here (scipy ``expm`` of one block matrix per step length, Al-Mohy & Higham's augmented form)
from the numeric plant constants and passed to the compiled step as part of the environment vector,
so a perturbed plant needs no new compiled structure. Only the rows and columns the step reads are
packed (:class:`ExpLayout`): the plant ("core") states never depend on the load-cell states, and the
load cell's response to the core is proportional to the obstacle's ``side`` (packed for side = +1).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ExpLayout", "exp_layout", "linear_part", "exp_block", "exp_vector", "INTERIOR"]

#: Interior points of a contact sub-step at which the contact force is evaluated for the per-period
#: maxima (first-order dense output of the exponential step: exact for the linear part).
INTERIOR = (0.25, 0.5, 0.75)


class ExpLayout:
    """Index sets and packed sizes of the exponential step for one plant structure.

    ``core``: the plant states incl. the bench-effect states (``nx``); with obstacles the load cell
    ``[F_f, F_f', J]`` follows (``nxl = nx + 3``); the augmented columns ``tau`` (``nxl``) and ``1``
    (``nxl + 1``). ``acc``: rows of ``N`` from the plant (generalised accelerations, the motor's with
    backlash); ``lcn``: rows of ``N`` of the load cell (``F_f'`` and ``J``, the force).
    Built by :func:`exp_layout`.
    """


def exp_layout(n: int, effects, n_obs: int) -> ExpLayout:
    """The :class:`ExpLayout` of a plant structure (``effects``: :class:`PlantEffects`)."""
    lay = ExpLayout()
    nq = n + 1
    lay.n, lay.n_obs = n, n_obs
    lay.nx = 2 * nq + effects.n_extra_states
    lay.nxl = lay.nx + (3 if n_obs else 0)
    lay.na = lay.nxl + 2
    lay.acc = list(range(nq, 2 * nq))
    if effects.backlash:
        lay.acc.append(2 * nq + int(effects.current_loop) + 1)
    lay.cc = list(range(lay.nx)) + [lay.nxl, lay.nxl + 1]
    lay.lc = list(range(lay.nx, lay.nxl))
    lay.lcn = [lay.nx + 1, lay.nx + 2] if n_obs else []
    nc, ncc, r = lay.nx, len(lay.cc), len(lay.acc)
    nl, nn = len(lay.lc), len(lay.lcn)
    lay.free_size = 2 * nc * ncc + 7 * nc * r + nl * nl + 3 * nl * nn + r * ncc
    lay.contact_size = lay.free_size + nl * ncc + 3 * nl * r + ncc \
        + len(INTERIOR) * (2 * ncc + 2 * r)
    lay.block_size = lay.free_size + n_obs * lay.contact_size
    return lay


def linear_part(pp, obstacle=None, load_cell=None, n_obs: int = 0) -> np.ndarray:
    """``L`` (na x na) of the augmented state ``[x, (F_f, F_f', J), tau, 1]`` at ``q = 0``.

    ``obstacle``: ``(x_c, alpha, k, c, phi(x_c))`` of the contacting obstacle (side = +1) or None;
    ``load_cell``: ``(omega_lc, zeta_lc)`` (used when ``n_obs``).
    """
    ef = pp.effects
    lay = exp_layout(pp.n, ef, n_obs)
    n, nq = pp.n, pp.n + 1
    L = np.zeros((lay.na, lay.na))
    t_col, one = lay.nxl, lay.nxl + 1
    L[:nq, nq:2 * nq] = np.eye(nq)
    mass = np.zeros((nq, nq))
    mass[0, 0] = pp.m_rr0
    mass[0, 1:] = mass[1:, 0] = pp.m_rf
    mass[1:, 1:] = pp.M_ff
    minv = np.linalg.inv(mass)
    gen = np.zeros((nq, lay.na))          # generalised force on [theta, eta], linear in x_a
    gen[1:, 1:nq] = -np.diag(pp.omega2)
    gen[1:, nq + 1:2 * nq] = -np.diag(pp.dmp)
    gen[0, one] = -pp.grav_r
    gen[1:, one] = -np.asarray(pp.k_g)
    i = 2 * nq
    drive = t_col                          # column of the torque reaching the drive
    if ef.current_loop:
        L[i, i], L[i, t_col] = -pp.omega_c, pp.omega_c
        drive = i
        i += 1
    if ef.backlash:
        im, jm = i, pp.j_motor
        L[im, im + 1] = 1.0
        L[im + 1, drive] = 1.0 / jm
        L[im + 1, im + 1] = -pp.b_visc / jm
        i += 2
    else:
        gen[0, drive] += 1.0
        gen[0, nq] += -pp.b_visc
    if ef.anti_alias:
        L[i, 1:nq] = pp.omega_aa * np.asarray(pp.strain)
        L[i, i] = -pp.omega_aa
        i += 1
    f_lin = np.zeros(lay.na)
    if obstacle is not None:
        xc, alpha, k, c, phic = obstacle
        g = np.concatenate([[xc], phic])
        f_lin[:nq] = k * g
        f_lin[nq:2 * nq] = c * g
        f_lin[one] = -k * xc * alpha
        gen -= np.outer(g, f_lin)
    L[nq:2 * nq] = minv @ gen
    if n_obs:
        w, z = load_cell
        o = lay.nx
        L[o, o + 1] = 1.0
        L[o + 1] = w * w * f_lin
        L[o + 1, o] += -w * w
        L[o + 1, o + 1] += -2.0 * z * w
        L[o + 2] = f_lin
    return L


def _phis(L: np.ndarray, t: float, k: int = 3, cols=None):
    """``(E, phi_1 S, .., phi_k S)`` of ``t L`` from one expm of the augmented matrix
    ``[[tL, S, 0..], [0, 0, I, ..], ..]`` (Al-Mohy & Higham 2011, eq. 2.1); ``S`` the unit columns
    ``cols`` (default all: na x na blocks)."""
    from scipy.linalg import expm
    na = L.shape[0]
    S = np.eye(na) if cols is None else np.eye(na)[:, cols]
    r = S.shape[1]
    W = np.zeros((na + k * r, na + k * r))
    W[:na, :na] = t * L
    W[:na, na:na + r] = S
    for j in range(1, k):
        W[na + (j - 1) * r:na + j * r, na + j * r:na + (j + 1) * r] = np.eye(r)
    X = expm(W)
    return (X[:na, :na],) + tuple(X[:na, na + j * r:na + (j + 1) * r] for j in range(k))


def exp_block(pp, h: float, lay: ExpLayout, obstacle=None, load_cell=None) -> np.ndarray:
    """Packed matrices of one variant (free: ``obstacle`` None) for step ``h`` (s), in the order
    :func:`fltune.sim.dynamics` reads them."""
    L = linear_part(pp, obstacle, load_cell, lay.n_obs)
    core, cc, acc, lc, lcn = list(range(lay.nx)), lay.cc, lay.acc, lay.lc, lay.lcn
    S = acc + lcn                  # the rows of N (its columns in the phi products)
    E2, p12, p22 = _phis(L, 0.5 * h, 2, S)
    E, p1, p2, p3 = _phis(L, h, 3, S)
    F1, F2, F3 = h * (p1 - 3 * p2 + 4 * p3), h * (2 * p2 - 4 * p3), h * (4 * p3 - p2)
    pos = {j: i for i, j in enumerate(S)}

    def blk(M, rows, cols):
        if M.shape[1] != lay.na:   # a phi_k S block: columns indexed by S
            cols = [pos[j] for j in cols]
        return M[np.ix_(rows, cols)].reshape(-1, order="F")

    parts = [blk(E2, core, cc), blk(E, core, cc), blk(0.5 * h * p12, core, acc), blk(h * p22, core, acc),
             blk(h * p1, core, acc), blk(2 * h * p2, core, acc),
             blk(F1, core, acc), blk(F2, core, acc), blk(F3, core, acc),
             blk(E, lc, lc), blk(F1, lc, lcn), blk(F2, lc, lcn), blk(F3, lc, lcn),
             blk(L, acc, cc)]
    if obstacle is not None:   # the load cell's response to the core (side = +1), the linear force law
        parts += [blk(E, lc, cc), blk(F1, lc, acc), blk(F2, lc, acc), blk(F3, lc, acc),
                  blk(L, [lay.nx + 2], cc)]
        xc, alpha, k, c, phic = obstacle
        nq = lay.n + 1
        G = np.zeros((2, lay.na))
        G[0, :nq] = np.concatenate([[xc], phic])
        G[1, nq:2 * nq] = G[0, :nq]
        for th in INTERIOR:
            Et, p1t = _phis(L, th * h, 1, acc)
            parts += [(G @ Et)[:, cc].reshape(-1, order="F"), (th * h * (G @ p1t)).reshape(-1, order="F")]
    out = np.concatenate(parts)
    assert out.size == (lay.contact_size if obstacle is not None else lay.free_size)
    return out


def exp_vector(pp, h: float, lay: ExpLayout, obstacles=(), load_cell=None) -> np.ndarray:
    """The free variant and one contact variant per obstacle for step ``h`` (one plant's block).

    Blocks are cached in-process by the plant vector, the variant's numbers and ``h`` (the
    scenarios of one verify run share the plant)."""
    pv = pp.vector().tobytes()
    lcv = None if load_cell is None else (float(load_cell[0]), float(load_cell[1]))
    parts = [_cached(pp, pv, h, lay, None, lcv)]
    for ob in obstacles:
        parts.append(_cached(pp, pv, h, lay, (float(ob.position_m), float(ob.angle_rad),
                                              float(ob.stiffness), float(ob.damping)), lcv))
    return np.concatenate(parts)


_BLOCKS: dict = {}


def _cached(pp, pv, h, lay, ob, lcv):
    key = (pv, pp.n, pp.effects, float(h), lay.n_obs, ob, lcv)
    out = _BLOCKS.get(key)
    if out is None:
        full = None if ob is None else ob + (pp.phi(ob[0]),)
        out = exp_block(pp, h, lay, full, lcv)
        if len(_BLOCKS) > 256:
            _BLOCKS.clear()
        _BLOCKS[key] = out
    return out
