"""Exact Euler-Bernoulli modes of the link, and a Hermite-cubic finite-element cross-check.

Two boundary sets (``docs/theory-modal-model.md``):

``clamped``
    ``phi(0) = phi'(0) = 0`` at the hub; tip payload mass ``M`` and rotary inertia ``J`` (about the
    attachment point): ``EI phi''(L) = J w^2 phi'(L)``, ``EI phi'''(L) = -M w^2 phi(L)``. These are the
    assumed modes of eq. 2 (rotating frame): the basis of everything downstream.
``pinned-hub``
    ``phi(0) = 0``, ``EI phi''(0) = -J_h w^2 phi'(0)`` with ``J_h = hub_inertia + rotor_inertia N^2``:
    the free-joint (unconstrained) modes; the rigid-body mode ``w = 0`` is left out.

Shapes are written in the numerically stable basis

    phi(x) = a cos(bx) + b sin(bx) + c exp(-bx) + d exp(-b(L - x))

(no ``cosh`` overflow, O(1) coefficients for any mode number) and converted to the classic
``C1 cos + C2 sin + C3 cosh + C4 sinh`` coefficients for the model file. They are mass-normalised with
the tip-inclusive inner product ``int rhoA phi_i phi_j dx + M phi_i(L) phi_j(L) + J phi_i'(L) phi_j'(L)
(+ J_h phi_i'(0) phi_j'(0) for the pinned hub) = delta_ij`` and signed so that ``phi(L) > 0``.

Pure numerics: no printing, SI units, numpy/scipy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BeamData", "ExactMode", "boundary_matrix", "frequency_determinant", "eigenvalue_roots",
    "exact_modes", "fe_matrices", "fe_frequencies", "gauss_legendre_nodes", "inner_product",
    "stable_to_classic", "eval_stable", "BOUNDARIES", "MAX_MODES",
]

BOUNDARIES = ("clamped", "pinned-hub")
MAX_MODES = 10


@dataclass(frozen=True)
class BeamData:
    """Uniform link data for the modal problem (SI).

    Parameters
    ----------
    length_m : float
        Link length L, m.
    ei_n_m2 : float
        Bending stiffness EI, N m^2.
    rho_a_kg_m : float
        Mass per length rhoA, kg/m.
    tip_mass_kg : float
        Payload mass M at x = L, kg.
    tip_inertia_kg_m2 : float
        Payload rotary inertia J about the attachment point, kg m^2.
    hub_inertia_kg_m2 : float
        J_h = hub inertia + rotor inertia * N^2, kg m^2 (used by ``pinned-hub`` only).
    """

    length_m: float
    ei_n_m2: float
    rho_a_kg_m: float
    tip_mass_kg: float = 0.0
    tip_inertia_kg_m2: float = 0.0
    hub_inertia_kg_m2: float = 0.0

    @classmethod
    def from_robot(cls, robot) -> "BeamData":
        """Beam data of a :class:`fltune.robot.Robot`."""
        link = robot.link
        return cls(
            length_m=float(link.length_m),
            ei_n_m2=float(link.bending_stiffness_n_m2),
            rho_a_kg_m=float(link.mass_per_length_kg_m),
            tip_mass_kg=float(robot.payload.mass_kg),
            tip_inertia_kg_m2=float(robot.payload.inertia_kg_m2),
            hub_inertia_kg_m2=float(robot.joint.hub_inertia_kg_m2
                                    + robot.joint.reflected_rotor_inertia_kg_m2),
        )

    @property
    def link_mass_kg(self) -> float:
        return self.rho_a_kg_m * self.length_m

    @property
    def mu(self) -> float:
        """Payload mass ratio M / (rhoA L)."""
        return self.tip_mass_kg / self.link_mass_kg

    @property
    def j_bar(self) -> float:
        """Payload rotary inertia ratio J / (rhoA L^3)."""
        return self.tip_inertia_kg_m2 / (self.rho_a_kg_m * self.length_m ** 3)

    @property
    def j_hub_bar(self) -> float:
        """Hub inertia ratio J_h / (rhoA L^3)."""
        return self.hub_inertia_kg_m2 / (self.rho_a_kg_m * self.length_m ** 3)

    @property
    def omega_scale_rad_s(self) -> float:
        """sqrt(EI / (rhoA L^4)): omega = lambda^2 times this."""
        return math.sqrt(self.ei_n_m2 / (self.rho_a_kg_m * self.length_m ** 4))


# ----------------------------------------------------------------------------------------------
# frequency equation
# ----------------------------------------------------------------------------------------------

def boundary_matrix(lam, mu: float, j_bar: float, j_hub_bar: float | None = None) -> np.ndarray:
    """Scaled 4x4 boundary-condition matrix(es) in the stable basis.

    Rows: two hub conditions, then tip moment and tip shear; derivative rows are divided by
    ``lambda^k`` and the inertia rows by ``1 + (ratio) lambda^p`` so every entry is O(1).
    Columns: ``cos(lam s)``, ``sin(lam s)``, ``exp(-lam s)``, ``exp(-lam (1 - s))`` (``s = x/L``).

    Parameters
    ----------
    lam : float or array
        lambda = beta L (> 0).
    mu, j_bar : float
        Payload mass and rotary inertia ratios (see :class:`BeamData`).
    j_hub_bar : float or None
        None: clamped hub. A number: pinned hub with that inertia ratio (``inf`` = clamped).

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    lam = np.asarray(lam, dtype=float)
    c, s, e = np.cos(lam), np.sin(lam), np.exp(-lam)
    one, zero = np.ones_like(lam), np.zeros_like(lam)
    # values at s = 0 of phi, phi_s/lam, phi_ss/lam^2
    p0 = np.stack([one, zero, one, e], -1)
    d0 = np.stack([zero, one, -one, e], -1)
    dd0 = np.stack([-one, zero, one, e], -1)
    # values at s = 1 of phi, phi_s/lam, phi_ss/lam^2, phi_sss/lam^3
    p1 = np.stack([c, s, e, one], -1)
    d1 = np.stack([-s, c, -e, one], -1)
    dd1 = np.stack([-c, -s, e, one], -1)
    ddd1 = np.stack([s, -c, -e, one], -1)
    l3 = lam[..., None] ** 3
    if j_hub_bar is None or math.isinf(j_hub_bar):
        r2 = d0
    else:
        r2 = (dd0 + j_hub_bar * l3 * d0) / (1.0 + j_hub_bar * l3)
    r3 = (dd1 - j_bar * l3 * d1) / (1.0 + j_bar * l3)
    r4 = (ddd1 + mu * lam[..., None] * p1) / (1.0 + mu * lam[..., None])
    return np.stack([p0, r2, r3, r4], -2)


def frequency_determinant(lam, mu: float, j_bar: float, j_hub_bar: float | None = None):
    """Scaled frequency determinant (zero at the eigenvalues lambda_j); float or array."""
    return np.linalg.det(boundary_matrix(lam, mu, j_bar, j_hub_bar))


def _det_at(lam: float, mu: float, j_bar: float, j_hub_bar: float | None) -> float:
    """:func:`frequency_determinant` at one lambda, bit for bit, without the array stacking.

    The 4x4 determinant of :func:`_matrix_at` is the same LAPACK call as the array route's: the value,
    and so every brentq iterate, equals it (``tests/test_model_rebuild.py``)."""
    return float(np.linalg.det(_matrix_at(lam, mu, j_bar, j_hub_bar)))


def _matrix_at(lam: float, mu: float, j_bar: float, j_hub_bar: float | None) -> np.ndarray:
    """:func:`boundary_matrix` at one lambda, bit for bit: the entries come from the same numpy
    ufuncs (``cos``, ``sin``, ``exp`` and the power on a 1-element array, as the array route evaluates
    them) and the same IEEE operations in the same order."""
    la = np.asarray(lam, dtype=float)
    c, s, e = float(np.cos(la)), float(np.sin(la)), float(np.exp(-la))
    l3 = float((la[..., None] ** 3)[0])
    lf = float(la)
    if j_hub_bar is None or math.isinf(j_hub_bar):
        r2 = (0.0, 1.0, -1.0, e)
    else:
        a = j_hub_bar * l3
        q = 1.0 + a
        r2 = ((-1.0 + a * 0.0) / q, (0.0 + a * 1.0) / q, (1.0 + a * -1.0) / q, (e + a * e) / q)
    a = j_bar * l3
    q = 1.0 + a
    r3 = ((-c - a * -s) / q, (-s - a * c) / q, (e - a * -e) / q, (1.0 - a * 1.0) / q)
    b = mu * lf
    q = 1.0 + b
    r4 = ((s + b * c) / q, (-c + b * s) / q, (-e + b * e) / q, (1.0 + b * 1.0) / q)
    return np.array(((1.0, 0.0, 1.0, e), r2, r3, r4))


_GRID_CACHE: dict = {}


def _scan_grid(upper: float, hi: float, step: float, grid: np.ndarray) -> np.ndarray:
    """``concatenate([grid, arange(upper, hi, step)])``, cached (the scan grid is the same for
    every beam)."""
    key = (upper, hi, step, grid.size)
    g = _GRID_CACHE.get(key)
    if g is None:
        g = np.concatenate([grid, np.arange(upper, hi, step)])
        g.flags.writeable = False
        if len(_GRID_CACHE) < 64:
            _GRID_CACHE[key] = g
    return g


_LO_GRID = np.geomspace(1e-3, 0.5, 120, endpoint=False)
_LO_GRID.flags.writeable = False
#: grid points per determinant batch of the root scan (after the geometric part below 0.5)
_SCAN_CHUNK = 384


def eigenvalue_roots(n: int, mu: float, j_bar: float, j_hub_bar: float | None = None,
                     step: float = 0.01, xtol: float = 1e-14) -> np.ndarray:
    """The first ``n`` positive roots lambda_j of the frequency determinant.

    Bracketed by sign changes on a grid (geometric below 0.5, then ``step``) and refined by
    :func:`scipy.optimize.brentq`. The rigid-body root lambda = 0 of the pinned hub is excluded.
    The sign changes are found in one vectorised pass and brentq evaluates the determinant through
    :func:`_det_at` (the same value as :func:`frequency_determinant`): the roots are those of the
    element-by-element scan, bit for bit.

    Raises
    ------
    RuntimeError
        If fewer than ``n`` roots are found (should not happen for physical data).
    """
    from scipy.optimize import brentq

    def f(x):
        return _det_at(x, mu, j_bar, j_hub_bar)

    upper = 0.5
    grid = _LO_GRID
    rtol = 4 * np.finfo(float).eps
    while True:
        hi = upper + math.pi * (n + 2)
        grid = _scan_grid(upper, hi, step, grid)
        # the first n sign changes, scanning in chunks: a sign change needs only its two grid values,
        # so the scan can stop at the chunk holding the n-th one (same brackets as the full scan)
        vals = np.empty(0)
        hits = np.zeros(0, dtype=int)
        while vals.size < grid.size and hits.size < n:
            stop = min(grid.size, vals.size + _SCAN_CHUNK if vals.size else _LO_GRID.size + _SCAN_CHUNK)
            vals = np.concatenate([vals, frequency_determinant(grid[vals.size:stop], mu, j_bar, j_hub_bar)])
            a, b = vals[:-1], vals[1:]
            hits = np.flatnonzero((a == 0.0) | (a * b < 0.0))[:n]
        if hits.size >= n:
            return np.array([float(grid[i]) if vals[i] == 0.0 else
                             brentq(f, grid[i], grid[i + 1], xtol=xtol, rtol=rtol) for i in hits])
        if hi > 40.0 * (n + 2):  # pragma: no cover - defensive
            raise RuntimeError(f"found only {hits.size} of {n} eigenvalues")
        upper = hi


# ----------------------------------------------------------------------------------------------
# mode shapes
# ----------------------------------------------------------------------------------------------

_GL_CACHE: dict = {}


def gauss_legendre_nodes(length_m: float, panels: int = 16, order: int = 24):
    """Composite Gauss-Legendre nodes and weights on [0, L] (exact for the smooth mode shapes).

    Cached per ``(length_m, panels, order)`` (read-only arrays: the same numbers every call)."""
    key = (float(length_m), int(panels), int(order))
    hit = _GL_CACHE.get(key)
    if hit is not None:
        return hit
    t, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, length_m, panels + 1)
    h = np.diff(edges)
    x = (edges[:-1, None] + 0.5 * h[:, None] * (t[None, :] + 1.0)).ravel()
    wt = (0.5 * h[:, None] * w[None, :]).ravel()
    x.flags.writeable = False
    wt.flags.writeable = False
    if len(_GL_CACHE) < 256:
        _GL_CACHE[key] = (x, wt)
    return x, wt


@dataclass(frozen=True)
class ExactMode:
    """One exact mode, mass-normalised.

    ``phi(x) = a cos(bx) + b sin(bx) + c exp(-bx) + d exp(-b(L - x))`` with
    ``stable = (a, b, c, d)`` in 1/sqrt(kg).
    """

    index: int
    lam: float
    beta_per_m: float
    omega_rad_s: float
    length_m: float
    stable: tuple[float, float, float, float]

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        """Classic ``(C1, C2, C3, C4)`` of ``C1 cos + C2 sin + C3 cosh + C4 sinh``."""
        return stable_to_classic(self.stable, self.lam)

    def derivative(self, x, k: int = 0) -> np.ndarray:
        """k-th x-derivative of phi (k = 0..4)."""
        return eval_stable(self.stable, self.beta_per_m, self.length_m, x, k)

    def shape(self, x):
        return self.derivative(x, 0)

    def slope(self, x):
        return self.derivative(x, 1)

    def curvature(self, x):
        return self.derivative(x, 2)


def stable_to_classic(stable, lam: float) -> tuple[float, float, float, float]:
    """(a, b, c, d) of the stable basis -> (C1, C2, C3, C4) of cos, sin, cosh, sinh."""
    a, b, c, d = (float(v) for v in stable)
    e = math.exp(-lam)
    return (a, b, c + d * e, -c + d * e)


def eval_stable(stable, beta: float, length_m: float, x, k: int = 0) -> np.ndarray:
    """k-th derivative of ``a cos(bx) + b sin(bx) + c exp(-bx) + d exp(-b(L-x))``."""
    a, b, c, d = stable
    x = np.asarray(x, dtype=float)
    bx = beta * x
    ph = k * math.pi / 2.0
    bk = beta ** k
    return bk * (a * np.cos(bx + ph) + b * np.sin(bx + ph) + c * (-1.0) ** k * np.exp(-bx)
                 + d * np.exp(beta * (x - length_m)))


def inner_product(beam: BeamData, f, g, boundary: str = "clamped") -> float:
    """Tip-inclusive inner product of two shape objects (with ``derivative(x, k)``)."""
    x, w = gauss_legendre_nodes(beam.length_m)
    L = beam.length_m

    def both(xx, k):      # the norm (f is g): one evaluation, the same numbers
        a = f.derivative(xx, k)
        return a, (a if g is f else g.derivative(xx, k))
    fx, gx = both(x, 0)
    val = beam.rho_a_kg_m * float(np.sum(w * fx * gx))
    val += beam.tip_mass_kg * float(np.multiply(*both(L, 0)))
    val += beam.tip_inertia_kg_m2 * float(np.multiply(*both(L, 1)))
    if boundary == "pinned-hub":
        val += beam.hub_inertia_kg_m2 * float(np.multiply(*both(0.0, 1)))
    return val


def exact_modes(beam: BeamData, n: int = 3, boundary: str = "clamped") -> list[ExactMode]:
    """Exact mass-normalised Euler-Bernoulli modes.

    Parameters
    ----------
    beam : BeamData
    n : int
        Number of modes (1..MAX_MODES).
    boundary : {"clamped", "pinned-hub"}
        Hub condition; ``pinned-hub`` uses ``beam.hub_inertia_kg_m2`` and its normalisation includes
        ``J_h phi'(0)^2``.

    Returns
    -------
    list of ExactMode
        Sorted by frequency, ``phi(L) > 0``.
    """
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    jh = None if boundary == "clamped" else beam.j_hub_bar
    lams = eigenvalue_roots(n, beam.mu, beam.j_bar, jh)
    L = beam.length_m
    modes = []
    for i, lam in enumerate(lams):
        mat = _matrix_at(lam, beam.mu, beam.j_bar, jh)     # == boundary_matrix(lam, ...)
        _, _, vh = np.linalg.svd(mat)
        v = vh[-1]
        beta = lam / L
        raw = ExactMode(i, float(lam), float(beta), float(lam ** 2 * beam.omega_scale_rad_s), L,
                        tuple(float(c) for c in v))
        norm = math.sqrt(inner_product(beam, raw, raw, boundary))
        tip = float(raw.shape(L))
        sgn = 1.0 if tip > 0 else -1.0
        if abs(tip) < 1e-12 * np.max(np.abs(v)):  # pragma: no cover - degenerate (tip node)
            sgn = 1.0 if float(raw.slope(L)) > 0 else -1.0
        stable = tuple(float(sgn * c / norm) for c in v)
        modes.append(ExactMode(i, float(lam), float(beta), raw.omega_rad_s, L, stable))
    return modes


# ----------------------------------------------------------------------------------------------
# finite elements
# ----------------------------------------------------------------------------------------------

def fe_matrices(beam: BeamData, boundary: str = "clamped", n_elements: int = 200):
    """Hermite-cubic FE stiffness and consistent mass matrices with the boundary applied.

    DOFs per node: (w, w'). Payload mass/inertia are lumped on the tip DOFs; the pinned hub keeps
    the hub rotation DOF with ``J_h`` on it; the clamped hub removes both hub DOFs.

    Returns
    -------
    K, M : ndarray
        Reduced matrices.
    x_nodes : ndarray
        Node positions, m.
    free : ndarray of int
        Indices of the kept DOFs in the full ``2 (n_elements + 1)`` vector.
    """
    ne = int(n_elements)
    L = beam.length_m
    le = L / ne
    EI, rA = beam.ei_n_m2, beam.rho_a_kg_m
    ke = EI / le ** 3 * np.array([
        [12, 6 * le, -12, 6 * le],
        [6 * le, 4 * le ** 2, -6 * le, 2 * le ** 2],
        [-12, -6 * le, 12, -6 * le],
        [6 * le, 2 * le ** 2, -6 * le, 4 * le ** 2]])
    me = rA * le / 420.0 * np.array([
        [156, 22 * le, 54, -13 * le],
        [22 * le, 4 * le ** 2, 13 * le, -3 * le ** 2],
        [54, 13 * le, 156, -22 * le],
        [-13 * le, -3 * le ** 2, -22 * le, 4 * le ** 2]])
    ndof = 2 * (ne + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for e in range(ne):
        sl = slice(2 * e, 2 * e + 4)
        K[sl, sl] += ke
        M[sl, sl] += me
    M[ndof - 2, ndof - 2] += beam.tip_mass_kg
    M[ndof - 1, ndof - 1] += beam.tip_inertia_kg_m2
    if boundary == "clamped":
        free = np.arange(2, ndof)
    elif boundary == "pinned-hub":
        M[1, 1] += beam.hub_inertia_kg_m2
        free = np.arange(1, ndof)
    else:
        raise ValueError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    x_nodes = np.linspace(0.0, L, ne + 1)
    return K[np.ix_(free, free)], M[np.ix_(free, free)], x_nodes, free


def fe_frequencies(beam: BeamData, n: int = 3, boundary: str = "clamped",
                   n_elements: int = 200) -> np.ndarray:
    """First ``n`` FE natural frequencies omega (rad/s), rigid-body mode excluded (pinned hub).

    Sparse shift-invert Lanczos (:func:`scipy.sparse.linalg.eigsh`, shift ``-EI/(rhoA L^4)`` so
    that ``K - s M`` is positive definite also for the pinned hub, fixed start vector: the result
    is deterministic), then the Rayleigh quotient ``v^T K v / v^T M v`` of each eigenvector: its
    error is quadratic in the eigenvector error, which keeps the low modes accurate although
    ``K``'s condition number grows like ``n_elements^4``. Falls back to dense
    :func:`scipy.linalg.eigh` if ARPACK does not converge.
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh

    K, M, _, _ = fe_matrices(beam, boundary, n_elements)
    skip = 1 if boundary == "pinned-hub" else 0
    k = n + skip
    sigma = -beam.omega_scale_rad_s ** 2
    try:
        _, vecs = eigsh(sp.csc_matrix(K), k=k, M=sp.csc_matrix(M), sigma=sigma, which="LM",
                        v0=np.ones(K.shape[0]), tol=0.0)
    except ArpackNoConvergence:  # pragma: no cover - defensive
        from scipy.linalg import eigh
        _, vecs = eigh(K - sigma * M, M, subset_by_index=[0, k - 1])
    rq = np.einsum("ij,ij->j", vecs, K @ vecs) / np.einsum("ij,ij->j", vecs, M @ vecs)
    vals = np.sort(rq)[skip:]
    return np.sqrt(np.maximum(vals, 0.0))
