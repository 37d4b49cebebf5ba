"""Direct solves of the dynamic stiffness D = K + i omega C - omega^2 M of N designs.

* :func:`direct_receptance`: H = D(omega)^-1 on a frequency grid shared by the
  designs (the reference the modal sums are checked against);
* :func:`static_deflection`: K(0) q = f;
* :func:`synchronous_response`: the unbalance response D(Omega) Q = F over
  designs and speeds (eq. 5), per uncoupled group of DOFs.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from .stacking import MAX_BYTES, _stack, blocks

__all__ = ["direct_receptance", "static_deflection", "synchronous_response"]


def direct_receptance(M, C, K, omega, in_idx, out_idx) -> np.ndarray:
    """Receptance by a direct solve of D = K + i omega C - omega^2 M: (N, nf, nout, nin).

    Raises
    ------
    InputError
        When D is singular at some frequency (an undamped resonance on the grid).
    """
    M, C, K = _stack(M, C, K)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    w = omega[None, :, None, None]
    D = K[:, None] + 1j * w * C[:, None] - w**2 * M[:, None]
    n = M.shape[1]
    rhs = np.zeros((n, len(in_idx)), dtype=complex)
    rhs[list(in_idx), np.arange(len(in_idx))] = 1.0
    try:
        X = np.linalg.solve(D, np.broadcast_to(rhs, D.shape[:2] + rhs.shape))
    except np.linalg.LinAlgError:
        raise InputError(
            "f_hz",
            "the frequency grid",
            "frequencies away from an undamped resonance (D(omega) "
            "is singular there: the response is unbounded; add damping)",
        ) from None
    return X[:, :, list(out_idx), :]


def _direct_per_design(M, C, K, omega, in_idx, out_idx) -> np.ndarray:
    """Direct receptance with one frequency set per design, omega (N, k): (N, k, nout, nin)."""
    w = omega[:, :, None, None]
    D = K[:, None] + 1j * w * C[:, None] - w**2 * M[:, None]
    n = M.shape[1]
    rhs = np.zeros((n, len(in_idx)), dtype=complex)
    rhs[in_idx, np.arange(len(in_idx))] = 1.0
    X = np.linalg.solve(D, np.broadcast_to(rhs, D.shape[:2] + rhs.shape))
    return X[:, :, out_idx, :]


def static_deflection(K0, f) -> np.ndarray:
    """q solving K(0) q = f for every design: K0 (N, n, n) real, f (N, n) or (n,) -> (N, n)."""
    K0 = np.asarray(K0, dtype=float)
    f = np.broadcast_to(np.asarray(f, dtype=float), K0.shape[:2])
    return np.linalg.solve(K0, f[:, :, None])[:, :, 0]


def synchronous_response(M, C, K, omega, F, max_bytes: int = MAX_BYTES) -> np.ndarray:
    """Steady synchronous response Q = D(omega)^-1 F of every design at every speed (eq. 5).

    Each group of DOFs that no design couples (:func:`blocks`; x and y of an isotropic model) is
    solved alone: groups of 1 or 2 DOFs by the closed-form inverse (Cramer's rule, a few complex
    operations per point), larger ones by a batched ``numpy.linalg.solve``; a group without force
    stays at rest.

    Parameters
    ----------
    M, C, K : ndarray (N, n, n)
        Stacked constant matrices (K and C may be complex: hysteretic layers).
    omega : ndarray (ns,) or (N, ns)
        Shaft speeds, rad/s, shared by the designs or per design; D = K + i omega C - omega^2 M at each.
    F : ndarray (N, ns, n) or broadcastable to it
        Complex force amplitudes per design and speed (a pattern (n,) is not copied per point).
    max_bytes : int
        Largest stacked D (N_slab, ns, k, k) of a group formed at once; designs are taken in slabs.

    Returns
    -------
    ndarray (N, ns, n), complex
        Non-finite where D is singular in a group of <= 2 DOFs (the caller checks); a singular
        larger group raises ``numpy.linalg.LinAlgError``.
    """
    M, C, K = (np.asarray(a) for a in (M, C, K))
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    N, n = K.shape[0], K.shape[-1]
    ns = omega.shape[-1]
    loaded = np.any(np.asarray(F) != 0, axis=tuple(range(np.ndim(F) - 1)))  # on the input: no broadcast copy
    F = np.broadcast_to(F, (N, ns, n))
    Q = np.zeros((N, ns, n), dtype=complex)
    w = np.broadcast_to(omega, (N, ns))[:, :, None, None]
    for g in blocks(M, C, K):
        if not loaded[g].any():
            continue  # no force on this group: it stays at rest
        k = len(g)
        ix = np.ix_(range(N), g, g)
        Mg, Cg, Kg = M[ix], C[ix], K[ix]
        # a slab's D, its LU copy (larger groups) and the right-hand sides, complex
        slab = max(1, int(max_bytes // max(1, ns * (2 * k * k + 2 * k) * 16)))
        for a in range(0, N, slab):
            b = min(N, a + slab)
            wa = w[a:b]
            D = Kg[a:b, None] + 1j * wa * Cg[a:b, None] - wa**2 * Mg[a:b, None]
            f = F[a:b][..., g]
            if k <= 2:
                with np.errstate(divide="ignore", invalid="ignore"):  # a singular D: non-finite, as documented
                    if k == 1:
                        Q[a:b, :, g[0]] = f[..., 0] / D[..., 0, 0]
                    else:
                        det = D[..., 0, 0] * D[..., 1, 1] - D[..., 0, 1] * D[..., 1, 0]
                        Q[a:b, :, g[0]] = (D[..., 1, 1] * f[..., 0] - D[..., 0, 1] * f[..., 1]) / det
                        Q[a:b, :, g[1]] = (D[..., 0, 0] * f[..., 1] - D[..., 1, 0] * f[..., 0]) / det
            else:
                Q[a:b][..., g] = np.linalg.solve(D, f[..., None])[..., 0]
    return Q
