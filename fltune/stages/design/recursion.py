"""Forced response of a discrete linear system by a blocked recursion (replaces ``scipy.signal.dlsim``
in the K_s search; same system, same zero initial state).

For ``x_{k+1} = A x_k + b u_k``, ``y_k = c x_k + d u_k`` (x_0 = 0), blocks of ``m`` samples obey
``y[k0:k0+m] = O x_{k0} + H u[k0:k0+m]`` and ``x_{k0+m} = A^m x_{k0} + R u[k0:k0+m]`` with the
observability block ``O = [c A^i]``, the lower-triangular Toeplitz matrix ``H`` of the Markov
parameters ``h_0 = d, h_j = c A^{j-1} b`` and ``R = [A^{m-1} b ... b]``. The samples of a block are one
matrix product instead of ``m`` Python-level steps; only the summation order differs from the
step-by-step recursion (rounding, ~1e-15 relative for a stable loop; tests/test_design_speed.py).
"""

from __future__ import annotations

import numpy as np

__all__ = ["forced_response_siso"]


def forced_response_siso(A, b, c, d: float, u, block: int = 64) -> np.ndarray:
    """Output ``y`` (one value per sample of ``u``) of the discrete SISO system from rest.

    Parameters
    ----------
    A : (n, n) array; b : (n,) input column; c : (n,) output row; d : feedthrough
    u : (N,) input samples
    block : samples per block (matrix products of size ``block`` x ``block``)
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    c = np.asarray(c, dtype=float).reshape(-1)
    u = np.asarray(u, dtype=float).reshape(-1)
    n, N = A.shape[0], u.size
    m = max(1, min(int(block), N))
    # O = [c A^i], K = [A^i b] (i < m) by doubling: [O; O A^k], [K, A^k K], A^k squared each step
    O = c[None, :]
    K = b[:, None]
    Ak = A
    while O.shape[0] < m:
        O = np.vstack([O, O @ Ak])
        K = np.hstack([K, Ak @ K])
        Ak = Ak @ Ak
    O, K = O[:m], K[:, :m]
    R = K[:, ::-1]
    h = np.empty(m)
    h[0] = d
    h[1:] = O[:m - 1] @ b
    Am = np.linalg.matrix_power(A, m)
    idx = np.arange(m)
    lag = idx[:, None] - idx[None, :]
    H = np.where(lag >= 0, h[np.clip(lag, 0, m - 1)], 0.0)
    nb = -(-N // m)
    up = np.zeros(nb * m)
    up[:N] = u
    U = up.reshape(nb, m)
    Y = U @ H.T                                   # the input's own part of every block
    x = np.zeros(n)
    for j in range(1, nb):                        # the state carried into block j
        x = Am @ x + R @ U[j - 1]
        Y[j] += O @ x
    return Y.reshape(-1)[:N]


def step_response(num, den, t) -> np.ndarray:
    """Unit-step response of the continuous transfer function ``num/den`` on the uniform grid ``t``
    (from rest), as ``scipy.signal.step``: the same state-space realisation and zero-order-hold
    discretisation (``expm`` of the augmented matrix), the recursion blocked
    (:func:`forced_response_siso`) instead of stepped sample by sample."""
    from scipy import linalg, signal
    ss = signal.lti(num, den)._as_ss()
    A, B, C, D = (np.asarray(v, dtype=float) for v in (ss.A, ss.B, ss.C, ss.D))
    t = np.asarray(t, dtype=float)
    n = A.shape[0]
    if t.size < 2 or n == 0:
        return np.full(t.size, float(D[0, 0]) if D.size else 0.0)
    dt = t[1] - t[0]
    M = np.vstack([np.hstack([A * dt, B * dt]), np.zeros((1, n + 1))])
    E = linalg.expm(M.T)
    Ad, bd = E[:n, :n].T, E[n:, :n][0]
    # lsim: x_i = x_{i-1} Ad^T + u bd (row vectors), y_i = x_i C^T + D u with u = 1
    return forced_response_siso(Ad, bd, C[0], float(D[0, 0]), np.ones(t.size))
