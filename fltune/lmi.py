"""Small semidefinite programs handed to Clarabel directly (no modelling layer).

Every LMI of :mod:`fltune.certify` is affine in its decision variables: a symmetric ``P`` (n x n), and
a few scalars. This module writes such a program in Clarabel's standard form

    minimise q'x   subject to   A x + s = b,   s in K

once per call from numpy arrays: the PSD blocks ``F(x) = F0 + sum_k x_k F_k >= 0`` become rows
``s = svec(F(x))``, i.e. ``b = svec(F0)``, ``A[:, k] = -svec(F_k)``. ``svec`` is Clarabel's
triangle (upper triangle by columns = lower triangle by rows, off-diagonal entries times sqrt 2) and
``P = smat(p)`` uses the same scaling, so the rows of ``P >= 0`` are ``-I``. There is no
canonicalisation step (cvxpy spent ~60 % of the certificate time there); the numbers of every
operator come from a few ``einsum`` over the basis of symmetric matrices.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["sym_basis", "svec", "solve_conic", "CLARABEL_STATUS"]

_SQRT2 = math.sqrt(2.0)

#: Clarabel status -> the cvxpy status names the certificates reported before (error messages).
CLARABEL_STATUS = {"Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
                   "PrimalInfeasible": "infeasible", "DualInfeasible": "unbounded",
                   "AlmostPrimalInfeasible": "infeasible_inaccurate",
                   "AlmostDualInfeasible": "unbounded_inaccurate", "MaxIterations": "user_limit",
                   "MaxTime": "user_limit", "NumericalError": "solver_error",
                   "InsufficientProgress": "solver_error"}

_BASES: dict = {}


def sym_basis(n: int) -> np.ndarray:
    """The basis ``E_k = smat(e_k)`` of symmetric n x n matrices, shape (n(n+1)/2, n, n), in svec
    order; ``P = sum_k p_k E_k`` has ``svec(P) = p`` (cached per n, read-only)."""
    E = _BASES.get(n)
    if E is None:
        i, j = np.tril_indices(n)
        N = i.size
        E = np.zeros((N, n, n))
        k = np.arange(N)
        v = np.where(i == j, 1.0, 1.0 / _SQRT2)
        E[k, i, j] = v
        E[k, j, i] = v
        E.setflags(write=False)
        _BASES[n] = E
    return E


def svec(F: np.ndarray) -> np.ndarray:
    """Clarabel's scaled triangle of the symmetric matrix (or stack of matrices, last two axes)."""
    d = F.shape[-1]
    i, j = np.tril_indices(d)
    return F[..., i, j] * np.where(i == j, 1.0, _SQRT2)


def solve_conic(q, psd_blocks, zero=None, nonneg=None):
    """Solve ``min q'x`` s.t. ``F0 + sum_k x_k F_k >= 0`` for every ``(F0, F)`` of ``psd_blocks``
    (``F`` of shape (len(x), d, d)), ``Aeq x = beq`` (``zero``) and ``G x <= h`` (``nonneg``).

    Returns ``(status, x)`` with ``status`` the cvxpy-style name of :data:`CLARABEL_STATUS`
    ("solver_error" for anything else) and ``x`` Clarabel's primal iterate (None when it has none).
    """
    import clarabel
    from scipy import sparse

    q = np.asarray(q, float)
    rows, rhs, cones = [], [], []
    if zero is not None:
        rows.append(np.atleast_2d(zero[0]))
        rhs.append(np.atleast_1d(zero[1]))
        cones.append(clarabel.ZeroConeT(rows[-1].shape[0]))
    if nonneg is not None:
        rows.append(np.atleast_2d(nonneg[0]))
        rhs.append(np.atleast_1d(nonneg[1]))
        cones.append(clarabel.NonnegativeConeT(rows[-1].shape[0]))
    for F0, F in psd_blocks:
        rows.append(-svec(F).T)
        rhs.append(svec(F0))
        cones.append(clarabel.PSDTriangleConeT(F0.shape[0]))
    A = sparse.csc_matrix(np.vstack(rows))
    b = np.concatenate(rhs).astype(float)
    P = sparse.csc_matrix((q.size, q.size))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    status = CLARABEL_STATUS.get(str(sol.status), "solver_error")
    x = np.asarray(sol.x, float) if sol.x is not None and len(sol.x) == q.size else None
    return status, x
