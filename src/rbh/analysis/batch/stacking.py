"""Stacked matrices of N designs: their shape, M^-1 products, state matrices, uncoupled DOF groups.

The helpers every kernel of :mod:`rbh.analysis.batch` shares.  ``M``, ``C``,
``K`` are stacked as (N, n, n), the design axis first; one design is the
N = 1 case.
"""

from __future__ import annotations

import numpy as np

from ...system import coupled_groups

__all__ = ["MAX_BYTES", "blocks", "state_matrices"]


#: Largest temporary array (bytes) made by the frequency sums; chunks of designs are sized by it.
MAX_BYTES = 64 * 2**20


def _stack(M, C, K):
    M = np.asarray(M, dtype=float)
    C = np.asarray(C)
    K = np.asarray(K)
    if M.ndim == 2:
        M, C, K = M[None], C[None], K[None]
    if not (M.ndim == 3 and M.shape[1] == M.shape[2] and C.shape == M.shape and K.shape == M.shape):
        raise ValueError(f"M, C, K need one shape (N, n, n), got {M.shape}, {C.shape}, {K.shape}")
    return M, C, K


def _diagonal(M: np.ndarray) -> np.ndarray | None:
    """The diagonals (N, n) if every M is diagonal, else None."""
    d = np.diagonal(M, axis1=1, axis2=2)
    off = M - d[:, :, None] * np.eye(M.shape[1])
    return d.copy() if not np.any(off) else None


def _minv(M: np.ndarray, X: np.ndarray) -> np.ndarray:
    d = _diagonal(M)
    return X / d[:, :, None] if d is not None else np.linalg.solve(M, X)


def state_matrices(M, C, K) -> np.ndarray:
    """A = [[0, I], [-M^-1 K, -M^-1 C]] for every design: (N, 2n, 2n)."""
    M, C, K = _stack(M, C, K)
    N, n, _ = M.shape
    A = np.zeros((N, 2 * n, 2 * n), dtype=np.result_type(K, C, float))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -_minv(M, K)
    A[:, n:, n:] = -_minv(M, C)
    return A


def _oscillatory_mask(lam: np.ndarray) -> np.ndarray:
    scale = np.maximum(np.max(np.abs(lam), axis=1, keepdims=True), 1.0)
    return lam.imag > 1e-12 * scale


def blocks(M, C, K) -> list[list[int]]:
    """Groups of DOFs coupled through M, C or K in any design (x and y of an isotropic model are two).

    Decomposing each group alone is exact and cheaper (eig costs ~ n^3).
    """
    pattern = np.any((M != 0) | (C != 0) | (K != 0), axis=0)
    return coupled_groups(pattern)
