"""Frequency responses of state-space models on a whole grid at once (numpy/scipy, no per-frequency
Python loop).

:func:`response_schur` is the general route (any A, defective or not: the joint loop's double
integrator makes the eigenvector basis singular); :func:`response_solve` is the same LU solve per
point as a Python loop of ``np.linalg.solve``, stacked.
"""

from __future__ import annotations

import numpy as np

__all__ = ["response_schur", "response_solve"]


def response_schur(A, B, C, D, z: np.ndarray) -> np.ndarray:
    """``C (z_k I - A)^-1 B + D`` (SISO) at every point of ``z`` through one complex Schur form
    ``A = Z T Z^H`` (backward stable, also for the defective double integrator of a joint loop):
    ``(zI - T) y = Z^H b`` is upper triangular, so the back substitution runs over the n states with
    every frequency at once; the response is ``(c Z) y + d``."""
    from scipy.linalg import schur

    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    Tm, Z = schur(A, output="complex")
    bt = Z.conj().T @ np.asarray(B, dtype=float)[:, 0]
    ct = np.asarray(C, dtype=float)[0] @ Z
    z = np.asarray(z, dtype=complex)
    Y = np.empty((n, z.size), complex)
    for i in range(n - 1, -1, -1):
        r = bt[i] + Tm[i, i + 1:] @ Y[i + 1:] if i + 1 < n else np.full(z.size, bt[i])
        Y[i] = r / (z - Tm[i, i])
    return ct @ Y + np.asarray(D, dtype=float)[0, 0]


def response_solve(A, B, C, D, z: np.ndarray, chunk: int = 512) -> np.ndarray:
    """``C (z_k I - A)^-1 B + D`` (SISO) for every point of ``z`` by one stacked ``np.linalg.solve``
    per chunk of points (the same LAPACK solve per point as a Python loop, without the loop)."""
    A = np.asarray(A)
    n = A.shape[0]
    I = np.eye(n)
    b = np.asarray(B)[:, 0]
    c = np.asarray(C)[0]
    out = np.empty(len(z), complex)
    for k0 in range(0, len(z), chunk):
        zk = z[k0:k0 + chunk]
        M = zk[:, None, None] * I[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(b.astype(complex), (len(zk), n))[..., None])[..., 0]
        out[k0:k0 + chunk] = X @ c + np.asarray(D)[0, 0]
    return out
