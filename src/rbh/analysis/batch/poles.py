"""Damped modes of N designs: closed-form poles of small DOF blocks, batched eigenvalues, iterated modes.

* :func:`modes`: the poles of every group of DOFs that no design couples
  (:func:`~rbh.analysis.batch.stacking.blocks`), sorted into natural
  frequencies and damping ratios;
* :func:`block_poles`: the roots of det(M s^2 + C s + K) of a 1- or 2-DOF
  block in closed form (Ferrari), polished by Newton and checked, a design
  that fails the check decomposed by ``numpy.linalg.eigvals``;
* :func:`iterated_modes`: modes of frequency-dependent (or hysteretic)
  coefficients, each iterated at its own frequency.
"""

from __future__ import annotations

import numpy as np

from .stacking import _minv, _oscillatory_mask, _stack, blocks, state_matrices

__all__ = ["POLISH_RTOL", "POLISH_STEPS", "block_poles", "iterated_modes", "modes"]


def modes(M, C, K, cache=None) -> dict:
    """Damped modes of N designs with constant, real M, C, K.

    Returns
    -------
    dict of ndarray (N, n)
        ``f_n_hz`` (undamped natural frequency |lambda| / 2 pi), ``f_d_hz``
        (damped, Im lambda / 2 pi) and ``zeta`` (-Re lambda / |lambda|) of the
        oscillatory roots (Im lambda > 0), sorted by f_n per design.  A
        design with fewer than n oscillatory roots (overdamped modes) has NaN
        in the missing places; ``n_modes`` (N,) counts the roots found.
        Also ``eigenvalues`` (N, 2n), unsorted.  Groups of DOFs that no
        design couples (:func:`blocks`) are decomposed separately.
    """
    M, C, K = _stack(M, C, K)
    if np.iscomplexobj(K) or np.iscomplexobj(C):
        raise ValueError("modes() needs real K and C (hysteretic damping: use rbh.modal per design)")
    parts = []
    for b in blocks(M, C, K):
        key = tuple(b)
        if cache is not None and key in cache:
            parts.append(cache[key][0])  # the eigenvalues of a decomposition the FRF already made
        elif len(b) <= 2:
            ix = np.ix_(range(M.shape[0]), b, b)
            parts.append(block_poles(M[ix], C[ix], K[ix]))
        else:
            ix = np.ix_(range(M.shape[0]), b, b)
            parts.append(np.linalg.eigvals(state_matrices(M[ix], C[ix], K[ix])))
    lam = np.concatenate(parts, axis=1)
    return _modes_from(lam, M.shape[1])


#: Newton steps that polish the closed-form roots of a block's characteristic polynomial.
POLISH_STEPS = 2

#: Largest relative last Newton step (and smallest relative root separation) for a closed-form root to be
#: kept; designs outside fall back to ``numpy.linalg.eigvals`` of the state matrix.
POLISH_RTOL = 1e-12


def _char_poly(M, C, K) -> np.ndarray:
    """Coefficients (N, 2n + 1), highest power first, of det(M s^2 + C s + K) for n = 1 or 2."""
    n = M.shape[1]
    q = np.stack([M, C, K], axis=-1)  # (N, n, n, 3): entry polynomials in s, highest power first
    if n == 1:
        return q[:, 0, 0]

    def mul(a, b):  # product of quadratics (N, 3) x (N, 3) -> (N, 5)
        out = np.zeros(a.shape[:-1] + (5,))
        for i in range(3):
            out[..., i : i + 3] += a[..., i, None] * b
        return out

    return mul(q[:, 0, 0], q[:, 1, 1]) - mul(q[:, 0, 1], q[:, 1, 0])


def _quartic_roots(c: np.ndarray) -> np.ndarray:
    """All roots (N, 4) of monic quartics s^4 + c1 s^3 + c2 s^2 + c3 s + c4 (Ferrari; complex arithmetic)."""
    b, cc, d, e = (c[:, j].astype(complex) for j in range(1, 5))
    # depressed quartic y^4 + p y^2 + q y + r, s = y - b/4
    p = cc - 3 * b * b / 8
    q = d - b * cc / 2 + b**3 / 8
    r = e - b * d / 4 + b * b * cc / 16 - 3 * b**4 / 256
    # resolvent cubic 8 m^3 + 8 p m^2 + (2 p^2 - 8 r) m - q^2 = 0, as m^3 + A m^2 + B m + Cc = 0
    A, B, Cc = p, p * p / 4 - r, -q * q / 8
    # its largest root by Cardano (m = t - A/3): t^3 + P t + Q = 0
    P = B - A * A / 3
    Q = 2 * A**3 / 27 - A * B / 3 + Cc
    disc = np.sqrt(Q * Q / 4 + P**3 / 27)
    u3 = np.where(np.abs(-Q / 2 + disc) >= np.abs(-Q / 2 - disc), -Q / 2 + disc, -Q / 2 - disc)
    u = u3 ** (1 / 3)
    w = np.exp(2j * np.pi / 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        cand = np.stack([u * w**k - np.where(u != 0, P / (3 * u * w**k), 0) for k in range(3)], axis=1) - A[:, None] / 3
    m = np.take_along_axis(cand, np.argmax(np.abs(cand), axis=1)[:, None], axis=1)[:, 0]
    s2m = np.sqrt(2 * m)
    with np.errstate(divide="ignore", invalid="ignore"):
        half = np.where(s2m != 0, q / (2 * s2m), 0)
    roots = []
    for sign in (1, -1):
        # y^2 + sign s2m y + (p/2 + m - sign half) = 0
        bb, c0 = sign * s2m, p / 2 + m - sign * half
        dq = np.sqrt(bb * bb - 4 * c0)
        roots += [(-bb + dq) / 2, (-bb - dq) / 2]
    return np.stack(roots, axis=1) - b[:, None] / 4


def block_poles(M, C, K) -> np.ndarray:
    """Poles (N, 2n) of blocks of n = 1 or 2 DOFs with real constant M, C, K: exact, without eig.

    The poles are the roots of det(M s^2 + C s + K), a quadratic or quartic
    with real coefficients (eqs. 2-5 of one direction).  Scaled by
    omega_0 = sqrt(tr K / tr M) so that its coefficients are O(1), the
    quartic is solved in closed form (Ferrari) and each root polished by
    Newton's method on the polynomial; a design whose polished roots are not
    converged to :data:`POLISH_RTOL` or lie closer together than that (a
    double root, where Newton converges slowly) is decomposed by
    ``numpy.linalg.eigvals`` of its state matrix instead.  The result equals
    the eigenvalues of the state matrix A (tests/test_sweep.py compares them
    with ``numpy.linalg.eig``).
    """
    M, C, K = _stack(M, C, K)
    N, n, _ = M.shape
    with np.errstate(all="ignore"):
        w0 = np.sqrt(np.abs(np.trace(K, axis1=1, axis2=2) / np.trace(M, axis1=1, axis2=2)))
        w0 = np.where(np.isfinite(w0) & (w0 > 0), w0, 1.0)
        # scaled pencil: M z^2 + (C / w0) z + K / w0^2 with s = w0 z
        coef = _char_poly(M, C / w0[:, None, None], K / w0[:, None, None] ** 2)
        coef = coef / coef[:, :1]
        if n == 1:
            disc = np.sqrt((coef[:, 1] ** 2 - 4 * coef[:, 2]).astype(complex))
            z = np.stack([(-coef[:, 1] + disc) / 2, (-coef[:, 1] - disc) / 2], axis=1)
        else:
            z = _quartic_roots(coef)
        deg = 2 * n
        dcoef = coef[:, :-1] * np.arange(deg, 0, -1)
        step = np.zeros_like(z)
        for _ in range(POLISH_STEPS):
            pv = np.zeros_like(z) + coef[:, :1]
            dv = np.zeros_like(z) + dcoef[:, :1]
            for j in range(1, deg + 1):
                pv = pv * z + coef[:, j, None]
                if j < deg:
                    dv = dv * z + dcoef[:, j, None]
            step = np.where(dv != 0, pv / dv, 0)
            z = z - step
        # squared magnitudes (no square roots); the scaled roots are O(1), size >= 1
        size2 = np.maximum(z.real**2 + z.imag**2, 1.0)
        ok = np.all(np.isfinite(z), axis=1) & np.all(step.real**2 + step.imag**2 <= POLISH_RTOL**2 * size2, axis=1)
        for a in range(deg):
            for b in range(a + 1, deg):
                dz = z[:, a] - z[:, b]
                ok &= dz.real**2 + dz.imag**2 > 1e-12 * np.maximum(size2[:, a], size2[:, b])
    lam = z * w0[:, None]
    bad = np.flatnonzero(~ok)
    if bad.size:
        lam[bad] = np.linalg.eigvals(state_matrices(M[bad], C[bad], K[bad]))
    return lam


def _modes_from(lam, n) -> dict:
    osc = _oscillatory_mask(lam)
    wn = np.abs(lam)
    key = np.where(osc, wn, np.inf)
    order = np.argsort(key, axis=1, kind="stable")[:, :n]
    sel = np.take_along_axis(lam, order, axis=1)
    ok = np.take_along_axis(osc, order, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.abs(sel)
        f_n = np.where(ok, w / (2 * np.pi), np.nan)
        f_d = np.where(ok, sel.imag / (2 * np.pi), np.nan)
        zeta = np.where(ok, -sel.real / w, np.nan)
    return {"f_n_hz": f_n, "f_d_hz": f_d, "zeta": zeta, "n_modes": ok.sum(axis=1), "eigenvalues": lam}


def iterated_modes(M, evaluate, rtol: float = 1e-13, maxiter: int = 100) -> dict:
    """Damped modes of N designs with frequency-dependent (or hysteretic) coefficients, batched.

    Each mode r is iterated at its own frequency, as :func:`rbh.modal` does:
    the storage stiffness Re K(omega_r) and the damping C(omega_r) + Im K(omega_r) / omega_r
    give a state matrix whose r-th oscillatory root lambda_r (by |lambda|) sets
    omega_r = |lambda_r| for the next step, until omega_r changes by less than
    ``rtol`` of itself.  All designs and modes are decomposed together, one
    (N n, 2n, 2n) batch per step.

    Parameters
    ----------
    M : ndarray (N, n, n)
    evaluate : callable
        ``evaluate(omega (N, m)) -> (K, C)``, each (N, m, n, n): the
        coefficients of every design at its m frequencies (rad/s).
    rtol : float
    maxiter : int

    Returns
    -------
    dict
        ``f_n_hz``, ``f_d_hz``, ``zeta`` (N, n) sorted by f_n, and ``ok`` (N,):
        False where a design did not converge or lost an oscillatory root
        (its values are NaN; the caller solves it otherwise).  Modes are
        identified by their rank in |lambda|, not followed by shape: where
        two modes of one design cross (as they may with cross-coupled
        stiffness) the caller should compare with the one-design analysis.
    """
    M = np.asarray(M, dtype=float)
    N, n, _ = M.shape
    K0, _ = evaluate(np.zeros((N, 1)))
    # start: the undamped frequencies of the storage stiffness at 0 Hz
    w2 = np.linalg.eigvals(_minv(M, K0[:, 0].real))
    w = np.sort(np.sqrt(np.maximum(w2.real, 0.0)), axis=1)  # (N, n)
    ok = np.all(np.isfinite(w), axis=1)
    lam_sel = np.full((N, n), np.nan + 0j)
    Mr = np.repeat(M, n, axis=0)
    converged = np.zeros(N, dtype=bool)
    for _ in range(maxiter):
        K, C = evaluate(w)
        with np.errstate(divide="ignore", invalid="ignore"):
            Ceff = C.real + np.where(w[:, :, None, None] > 0, K.imag / w[:, :, None, None], 0.0)
        lam = np.linalg.eigvals(state_matrices(Mr, Ceff.reshape(N * n, n, n), K.real.reshape(N * n, n, n)))
        osc = _oscillatory_mask(lam)
        key = np.where(osc, np.abs(lam), np.inf)
        order = np.argsort(key, axis=1, kind="stable")
        j = np.tile(np.arange(n), N)  # mode r of each design takes the r-th root of its own matrix
        pick = order[np.arange(N * n), j]
        sel = lam[np.arange(N * n), pick].reshape(N, n)
        has = osc[np.arange(N * n), pick].reshape(N, n)
        ok &= np.all(has, axis=1)
        new = np.where(has, np.abs(sel), w)
        step = np.abs(new - w)
        lam_sel = sel
        w = new
        converged = np.all(step <= rtol * np.maximum(new, 1e-300), axis=1)
        if np.all(converged | ~ok):
            break
    ok &= converged
    wn = np.abs(lam_sel)
    order = np.argsort(wn, axis=1)
    lam_sel = np.take_along_axis(lam_sel, order, axis=1)
    wn = np.abs(lam_sel)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"f_n_hz": wn / (2 * np.pi), "f_d_hz": lam_sel.imag / (2 * np.pi), "zeta": -lam_sel.real / wn}
    for k in out:
        out[k][~ok] = np.nan
    out["ok"] = ok
    return out
