"""Batched linear analyses over many designs: the design axis first.

The functions here take stacked matrices of N designs, ``M``, ``C``, ``K`` of
shape (N, n, n) (K may be complex only where stated), and return arrays whose
first axis is the design.  One design is the N = 1 case.  They are the
numerical kernel of :func:`rbh.study.sweep.sweep`; nothing here knows about
configurations, units or DOF names.

Method (the same equations as the one-design analyses, eqs. 2-5):

* modes: the poles of every group of DOFs that no design couples
  (:func:`blocks`; x and y of an isotropic model are two).  Groups of 1 or 2
  DOFs: the roots of det(M s^2 + C s + K) in closed form, polished by Newton
  and checked (:func:`block_poles`; a design that fails the check is
  decomposed by ``numpy.linalg.eigvals``); larger groups: a batched
  ``eigvals`` of the state matrices A = [[0, I], [-M^-1 K, -M^-1 C]];
* receptance of a pair whose input lies in a group of <= 2 DOFs: the
  closed-form inverse H = adj(D)_oi / det D (:class:`BlockInverse`, a direct
  solve in a few real operations per point); otherwise modal superposition
  H_jk(omega) = sum_r R_jkr / (i omega - lambda_r) with residues from a
  batched eigen-decomposition (:class:`Expansion`), evaluated over chunks of
  designs and checked against a batched direct solve of D(omega) at three
  frequencies per design; a design that fails the check (ill-conditioned
  eigenvectors) is solved directly;
* peaks: local maxima of |H| on the grid, refined by a bracketed regula falsi
  on d|H|^2/domega evaluated analytically (closed form, or poles and residues);
* static: a batched solve of K(0) q = f;
* synchronous (unbalance) response: a batched solve of D(Omega) Q = F over
  designs and speeds (:func:`synchronous_response`).

With numba installed (``rbh[fast]``) the closed-form H and |H|^2, the pole-pair
sum, the grid maxima and the peak refinement of large batches run as compiled
loops (:mod:`rbh.analysis.compiled`; the same answers to round-off).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InputError
from . import compiled
from ..system import coupled_groups

__all__ = [
    "BlockInverse",
    "Expansion",
    "GridMaxima",
    "block_inverse",
    "block_poles",
    "direct_receptance",
    "expansion",
    "modes",
    "peaks",
    "receptance_block",
    "receptance_squared",
    "static_deflection",
    "state_matrices",
    "synchronous_response",
]

#: Relative agreement of the modal expansion with the direct solve at the check frequencies.
SELF_CHECK_RTOL = 1e-9

#: Largest temporary array (bytes) made by the frequency sums; chunks of designs are sized by it.
MAX_BYTES = 64 * 2**20

#: Designs summed together by the real pole-pair formula (small: temporaries stay in cache).
PAIR_ROWS = 8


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


def _block_eig(M, C, K, block, cache=None):
    key = tuple(block)
    if cache is not None and key in cache:
        return cache[key]
    ix = np.ix_(range(M.shape[0]), block, block)
    out = np.linalg.eig(state_matrices(M[ix], C[ix], K[ix]))
    if cache is not None:
        cache[key] = out
    return out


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


class Expansion:
    """Poles and residues of N designs for chosen outputs and inputs.

    Attributes
    ----------
    lam : ndarray (N, 2n)
        Poles (rad/s).
    R : ndarray (N, 2n, nout, nin)
        Residues: H(omega) = sum_r R_r / (i omega - lambda_r).
    ok : ndarray (N,) of bool
        The expansion agrees with the direct solve at the check frequencies.
    """

    def __init__(self, lam, R, ok, M, C, K, in_idx, out_idx):
        self.lam, self.R, self.ok = lam, R, ok
        self._mck = (M, C, K)
        self.in_idx, self.out_idx = list(in_idx), list(out_idx)

    @property
    def N(self) -> int:
        return self.lam.shape[0]

    def __call__(self, omega, max_bytes: int = MAX_BYTES, designs=None) -> np.ndarray:
        """H at ``omega`` (rad/s, shape (nf,) or (N, nf) per design): (N, nf, nout, nin)."""
        omega = np.asarray(omega, dtype=float)
        lam, R = self.lam, self.R
        if designs is not None:
            lam, R = lam[designs], R[designs]
            if omega.ndim == 2:
                omega = omega[designs]
        N, npole, nout, nin = R.shape
        nf = omega.shape[-1]
        H = np.zeros((N, nf, nout, nin), dtype=complex)
        rows = max(1, int(max_bytes // (8 * nf * 8 + 1)))
        paired = self._pairs() if designs is None else None
        fast = compiled.kernels(N * nf * npole * nout * nin) if paired is not None else None
        if fast is not None and np.all(paired[0]):
            # every design in real pole pairs: one compiled loop over designs and points
            w = omega if omega.ndim == 2 else omega[None, :]
            fast.pair_sum(*(np.asarray(x, dtype=float) for x in paired[1:]), w, H)
            N_done = N  # the designs without a trustworthy expansion are solved directly below
        else:
            N_done = 0
        for a in range(N_done, N, rows):
            b = min(N, a + rows)
            w = omega[a:b] if omega.ndim == 2 else omega[None, :]  # (nb|1, nf)
            if paired is not None and np.all(paired[0][a:b]):
                self._sum_pairs(H, a, b, w, paired)
                continue
            s = 1j * w
            for r in range(npole):
                g = 1.0 / (s - lam[a:b, r, None])  # (nb, nf)
                H[a:b] += g[:, :, None, None] * R[a:b, r, None, :, :]
        bad = ~self.ok if designs is None else ~self.ok[designs]
        if np.any(bad):
            idx = np.flatnonzero(bad)
            sel = idx if designs is None else np.asarray(designs)[idx]
            M, C, K = (X[sel] for X in self._mck)
            if omega.ndim == 2:
                for k, d in enumerate(idx):
                    H[d] = direct_receptance(
                        M[k : k + 1], C[k : k + 1], K[k : k + 1], omega[d], self.in_idx, self.out_idx
                    )[0]
            else:
                H[idx] = direct_receptance(M, C, K, omega, self.in_idx, self.out_idx)
        return H

    def _pairs(self):
        """Real-coefficient pole pairs of real systems, or None.

        For real M, C, K the poles of an underdamped design come in
        conjugate pairs with conjugate residues; each pair sums to
        (a s + b) / (s^2 + p s + q) with a = 2 Re R, b = -2 Re(R conj lambda),
        p = -2 Re lambda, q = |lambda|^2: real arithmetic, half the work.
        """
        if getattr(self, "_pair_cache", False) is not False:
            return self._pair_cache
        M, C, K = self._mck
        out = None
        if not (np.iscomplexobj(K) or np.iscomplexobj(C)):
            lam = self.lam
            upper = _oscillatory_mask(lam)
            n = lam.shape[1] // 2
            usable = upper.sum(axis=1) == n
            if np.any(usable):
                order = np.argsort(~upper, axis=1, kind="stable")[:, :n]  # the upper-half poles first
                lu = np.take_along_axis(lam, order, axis=1)  # (N, n)
                Ru = np.take_along_axis(self.R, order[:, :, None, None], axis=1)  # (N, n, nout, nin)
                a = 2 * Ru.real
                b = -2 * (Ru * np.conj(lu)[:, :, None, None]).real
                out = (usable, a, b, -2 * lu.real, np.abs(lu) ** 2)
        self._pair_cache = out
        return out

    @staticmethod
    def _sum_pairs(H, a0, b0, w, paired):
        _, A, B, P, Q = paired
        nout, nin = H.shape[2:]
        # a few designs at a time: the temporaries stay in cache (measured ~3x faster than one big block)
        step = max(1, PAIR_ROWS)
        for c0 in range(a0, b0, step):
            c1 = min(b0, c0 + step)
            wc = w if w.shape[0] == 1 else w[c0 - a0 : c1 - a0]
            ww = wc * wc
            Hr = np.zeros((c1 - c0, ww.shape[1], nout, nin))
            Hi = np.zeros_like(Hr)
            for r in range(P.shape[1]):
                re = Q[c0:c1, r, None] - ww  # (nc, nf)
                im = P[c0:c1, r, None] * wc
                d = re * re + im * im
                np.reciprocal(d, out=d)
                g = re * d
                h = im * d
                gw = g * wc
                hw = h * wc
                for o in range(nout):
                    for i in range(nin):
                        ar, br = A[c0:c1, r, o, i, None], B[c0:c1, r, o, i, None]
                        Hr[:, :, o, i] += br * g + ar * hw
                        Hi[:, :, o, i] += ar * gw - br * h
            H[c0:c1].real = Hr
            H[c0:c1].imag = Hi

    def candidate(self, d_idx, o_idx, i_idx):
        """``w -> (H, dH/domega)`` of entries (design, output, input) at one frequency each (for :func:`peaks`)."""
        Rp = self.R[d_idx, :, o_idx, i_idx]  # (P, 2n)
        lam = self.lam[d_idx]

        def h_dh(w):
            s = 1j * w
            g = 1.0 / (s[:, None] - lam)
            return np.sum(Rp * g, axis=1), np.sum(-1j * Rp * g * g, axis=1)

        return h_dh

    def derivative(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """H and dH/domega at one frequency per design, omega (N, k): both (N, k, nout, nin)."""
        s = 1j * np.asarray(omega, dtype=float)
        H = np.zeros(s.shape + self.R.shape[2:], dtype=complex)
        dH = np.zeros_like(H)
        for r in range(self.lam.shape[1]):
            g = 1.0 / (s - self.lam[:, r, None])
            H += g[..., None, None] * self.R[:, r, None]
            dH += (-1j * g * g)[..., None, None] * self.R[:, r, None]
        return H, dH


def expansion(M, C, K, in_idx, out_idx, check: bool = True, cache=None) -> Expansion:
    """The modal expansion of N designs (one batched eigen-decomposition), self-checked.

    Parameters
    ----------
    M, C, K : array_like (N, n, n)
        Constant matrices; K and C may be complex (a constant hysteretic K
        is exact in the direct solve; its expansion is exact too, since the
        state matrix is then complex and constant).
    in_idx, out_idx : sequence of int
        Input (force) and output (displacement) DOF indices.
    check : bool
        Compare with a direct solve at 0, 0.5 and 2 times the largest
        |lambda| of each design; designs outside ``SELF_CHECK_RTOL`` are
        marked not ``ok`` and solved directly wherever they are evaluated.
    """
    M, C, K = _stack(M, C, K)
    in_idx, out_idx = list(in_idx), list(out_idx)
    groups = [b for b in blocks(M, C, K) if any(j in b for j in in_idx)]
    sub = sorted(j for b in groups for j in b)
    if len(groups) == 1:
        lam, V = _block_eig(M, C, K, sub, cache)
    else:
        lam, V = _block_eig(M, C, K, sub)
    return _expansion_from(lam, V, M, C, K, in_idx, out_idx, check, sub)


def _expansion_from(lam, V, M, C, K, in_idx, out_idx, check=True, sub=None) -> Expansion:
    """Residues from a decomposition of the DOFs ``sub`` (default all); outputs outside it get 0."""
    N, n_all, _ = M.shape
    in_idx, out_idx = list(in_idx), list(out_idx)
    sub = list(range(n_all)) if sub is None else list(sub)
    n = len(sub)
    W = np.zeros_like(V)
    good = np.ones(N, dtype=bool)
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:  # some V singular (defective): invert the others one by one
        for d in range(N):
            try:
                W[d] = np.linalg.inv(V[d])
            except np.linalg.LinAlgError:
                good[d] = False
    with np.errstate(all="ignore"):
        # 1-norm condition number from V and its inverse (an SVD per design would cost 4x the inverse)
        cond = np.abs(V).sum(axis=1).max(axis=1) * np.abs(W).sum(axis=1).max(axis=1)
    good &= np.isfinite(cond) & (cond < 1e8)
    # the force enters the velocity rows through M^-1: B = [0; M^-1 e_k]
    Ms = M[np.ix_(range(N), sub, sub)]
    B = np.zeros((N, n, len(in_idx)))
    B[:, [sub.index(j) for j in in_idx], np.arange(len(in_idx))] = 1.0
    Binv = _minv(Ms, B)  # (N, n, nin)
    right = W[:, :, n:] @ Binv  # (N, 2n, nin)
    left = np.zeros((N, len(out_idx), 2 * n), dtype=V.dtype)  # outputs not coupled to the inputs stay 0
    for r, j in enumerate(out_idx):
        if j in sub:
            left[:, r] = V[:, sub.index(j), :]
    R = left.transpose(0, 2, 1)[:, :, :, None] * right[:, :, None, :]  # (N, 2n, nout, nin)
    ok = good.copy()
    exp = Expansion(lam, R, ok, M, C, K, in_idx, out_idx)
    if check and np.any(good):
        scale_w = np.max(np.abs(lam), axis=1)
        probe = np.array([0.0, 0.5, 2.0])[None, :] * scale_w[:, None]  # (N, 3)
        g = np.flatnonzero(good)
        try:
            ref = _direct_per_design(M[g], C[g], K[g], probe[g], in_idx, out_idx)
        except np.linalg.LinAlgError:
            # some D singular at a check frequency (e.g. K(0) of a free body): check design by design
            ref = np.full((g.size, 3, len(out_idx), len(in_idx)), np.nan + 0j)
            for k, d in enumerate(g):
                try:
                    ref[k] = _direct_per_design(
                        M[d : d + 1], C[d : d + 1], K[d : d + 1], probe[d : d + 1], in_idx, out_idx
                    )[0]
                except np.linalg.LinAlgError:
                    pass  # unverifiable: NaN fails the comparison below, the design is solved directly
        got, _ = exp.derivative(probe)
        got = got[g]
        scale = np.max(np.abs(ref), axis=(1, 2, 3))
        scale = np.where(scale > 0, scale, 1.0)
        with np.errstate(invalid="ignore"):
            err = np.max(np.abs(got - ref), axis=(1, 2, 3))
            exp.ok[g] = err <= SELF_CHECK_RTOL * scale  # NaN (unverifiable) is not ok
    return exp


def _direct_per_design(M, C, K, omega, in_idx, out_idx) -> np.ndarray:
    """Direct receptance with one frequency set per design, omega (N, k): (N, k, nout, nin)."""
    w = omega[:, :, None, None]
    D = K[:, None] + 1j * w * C[:, None] - w**2 * M[:, None]
    n = M.shape[1]
    rhs = np.zeros((n, len(in_idx)), dtype=complex)
    rhs[in_idx, np.arange(len(in_idx))] = 1.0
    X = np.linalg.solve(D, np.broadcast_to(rhs, D.shape[:2] + rhs.shape))
    return X[:, :, out_idx, :]


#: Designs per block of the closed-form |H|^2 (temporaries of rows x frequencies stay in cache).
MAG_ROWS = 16


class GridMaxima(NamedTuple):
    """The local maxima of |H|^2 on a grid (for :func:`peaks` ``squared=``), found without storing the grid.

    ``row`` (design) and ``k_idx`` (grid index) in the order of ``np.nonzero`` on the (N, nf) grid,
    ``value`` the |H|^2 there.
    """

    n_designs: int
    row: np.ndarray
    k_idx: np.ndarray
    value: np.ndarray


class BlockInverse:
    """H_out,in of N designs as the rational function adj(D)_oi / det D of the input's 1- or 2-DOF block.

    D(s) = M s^2 + C s + K of the DOFs coupled to the input
    (:func:`blocks`): H = num(s) / det(s) with num a quadratic (an entry of
    D, signed) and det a quartic (or quadratic) with real coefficients.  At
    s = i omega both split into real polynomials in omega^2, so that |H|^2 or
    H cost a few real operations per point and no decomposition.  This is
    the direct solve of :func:`direct_receptance` in closed form, exact.

    Attributes
    ----------
    num : ndarray (N, 3)
        Coefficients of num(s), highest power first.
    det : ndarray (N, 5)
        Coefficients of det(s), highest power first (a 1-DOF block padded with zeros).
    ok : ndarray (N,) of bool
        False for an undamped block (:func:`peaks` keeps the grid values there: the refined peak
        would lie on a pole).
    """

    def __init__(self, num, det):
        self.num, self.det = num, det
        self.ok = np.ones(num.shape[0], dtype=bool)

    def _grid(self, omega, out, squared):
        N = self.num.shape[0]
        w = np.asarray(omega, dtype=float)[None, :]
        nf = w.shape[1]
        w2 = w * w
        w4 = w2 * w2
        if out is None:
            out = np.empty((N, nf), dtype=float if squared else complex)
        fast = compiled.kernels(2 * N * nf)  # a quartic: the work of two pole pairs per point
        if fast is not None:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                kernel = fast.block_squared if squared else fast.block_grid
                kernel(self.num.astype(float, copy=False), self.det.astype(float, copy=False), w[0].copy(), out)
            return out
        # scratch rows reused for every block: temporaries of this size would each be a fresh mmap
        dr, di, nr, ni, t, u = (np.empty((MAG_ROWS, nf)) for _ in range(6))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for a in range(0, N, MAG_ROWS):
                b = min(N, a + MAG_ROWS)
                k = b - a
                DR, DI, NR, NI, T, U = dr[:k], di[:k], nr[:k], ni[:k], t[:k], u[:k]
                c0, c1, c2, c3, c4 = (self.det[a:b, p, None] for p in range(5))
                n2, n1, n0 = (self.num[a:b, p, None] for p in range(3))
                # at s = i w: det = (c0 w^4 - c2 w^2 + c4) + i w (c3 - c1 w^2), num = (n0 - n2 w^2) + i n1 w
                np.multiply(c0, w4, out=DR)
                np.multiply(c2, w2, out=T)
                DR -= T
                DR += c4
                np.multiply(c1, w2, out=DI)
                np.subtract(c3, DI, out=DI)
                DI *= w
                np.multiply(n2, w2, out=NR)
                np.subtract(n0, NR, out=NR)
                np.multiply(n1, w, out=NI)
                if squared:
                    NR *= NR
                    NI *= NI
                    NR += NI
                    DR *= DR
                    DI *= DI
                    DR += DI
                    np.divide(NR, DR, out=out[a:b])
                    continue
                # H = num conj(det) / |det|^2 in real arithmetic, into the real and imaginary parts
                o = out[a:b]
                np.multiply(DR, DR, out=T)
                np.multiply(DI, DI, out=U)
                T += U
                np.reciprocal(T, out=T)
                np.multiply(NR, DR, out=U)
                np.multiply(NI, DI, out=o.imag)  # o.imag as scratch before its own value
                U += o.imag
                U *= T
                NI *= DR
                NR *= DI
                NI -= NR
                NI *= T
                o.real = U
                o.imag = NI
        return out

    def __call__(self, omega, out=None) -> np.ndarray:
        """H at ``omega`` (rad/s, (nf,)): (N, nf) complex, written into ``out`` when given."""
        return self._grid(omega, out, squared=False)

    def squared(self, omega, out=None) -> np.ndarray:
        """|H|^2 at ``omega`` (rad/s, (nf,)): (N, nf)."""
        return self._grid(omega, out, squared=True)

    def peak_input(self, omega):
        """What :func:`peaks` needs as ``squared`` for the peaks alone: |H|^2 on the grid (numpy path), or
        its :class:`GridMaxima` by the compiled kernel (no (N, nf) array)."""
        N, nf = self.num.shape[0], np.size(omega)
        fast = compiled.kernels(2 * N * nf)
        if fast is None or type(self) is not BlockInverse or nf < 3:
            return self.squared(omega)
        w = np.ascontiguousarray(omega, dtype=float)
        num, det = self.num.astype(float, copy=False), self.det.astype(float, copy=False)
        cap = 8 * N + 64
        while True:
            row, k_idx, value = np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64), np.empty(cap)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                n = fast.squared_peaks(num, det, w, row, k_idx, value)
            if n >= 0:
                return GridMaxima(N, row[:n], k_idx[:n], value[:n])
            if cap >= N * nf:  # cannot happen (at most one maximum per point): the grid, rather than a loop
                return self.squared(omega)
            cap = min(4 * cap, N * nf)

    def refine(self, d_idx, lo, hi, iterations: int):
        """(omega, |H|) of the peaks of :func:`peaks` refined by the compiled kernel, or None (numpy path)."""
        fast = compiled.kernels(60 * np.size(d_idx))
        if fast is None or type(self) is not BlockInverse:
            return None
        w_best, a_best = np.empty(np.size(d_idx)), np.empty(np.size(d_idx))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            fast.block_refine(
                self.num.astype(float, copy=False),
                self.det.astype(float, copy=False),
                np.ascontiguousarray(d_idx, dtype=np.int64),
                np.ascontiguousarray(lo, dtype=float),
                np.ascontiguousarray(hi, dtype=float),
                int(iterations),
                w_best,
                a_best,
            )
        return w_best, a_best

    def candidate(self, d_idx, o_idx=None, i_idx=None):
        """``w -> (H, dH/domega)`` at one frequency per entry of ``d_idx`` (designs), for :func:`peaks`."""
        n, c = self.num[d_idx], self.det[d_idx]

        def h_dh(w):
            s = 1j * w
            nv = (n[:, 0] * s + n[:, 1]) * s + n[:, 2]
            dn = 2 * n[:, 0] * s + n[:, 1]
            dv = (((c[:, 0] * s + c[:, 1]) * s + c[:, 2]) * s + c[:, 3]) * s + c[:, 4]
            dd = ((4 * c[:, 0] * s + 3 * c[:, 1]) * s + 2 * c[:, 2]) * s + c[:, 3]
            h = nv / dv
            return h, 1j * (dn * dv - nv * dd) / (dv * dv)

        return h_dh


class _Zero(BlockInverse):
    """An output the input's block does not reach: H = 0 everywhere."""

    def _grid(self, omega, out, squared):
        N = self.num.shape[0]
        if out is None:
            out = np.empty((N, np.size(omega)), dtype=float if squared else complex)
        out[...] = 0
        return out


def block_inverse(M, C, K, in_idx: int, out_idx: int) -> BlockInverse | None:
    """The :class:`BlockInverse` of a DOF pair, or None when the input's block has more than 2 DOFs or M, C, K
    are complex (then use :class:`Expansion`)."""
    M, C, K = _stack(M, C, K)
    if np.iscomplexobj(K) or np.iscomplexobj(C):
        return None
    group = next(b for b in blocks(M, C, K) if in_idx in b)
    N = M.shape[0]
    if out_idx not in group:
        return _Zero(np.zeros((N, 3)), np.zeros((N, 5)))
    if len(group) > 2:
        return None
    ix = np.ix_(range(N), group, group)
    Mb, Cb, Kb = M[ix], C[ix], K[ix]
    det = _char_poly(Mb, Cb, Kb)  # highest power first
    if len(group) == 1:
        num = np.stack([np.zeros(N), np.zeros(N), np.ones(N)], axis=1)
        det = np.concatenate([np.zeros((N, 2)), det], axis=1)  # a quadratic in the quartic's form
    else:
        i, o = group.index(in_idx), group.index(out_idx)
        sign = 1.0 if i == o else -1.0
        j, k = (1 - i, 1 - i) if i == o else (o, i)  # adj of a 2x2: the other diagonal entry, or minus the entry
        num = sign * np.stack([Mb[:, j, k], Cb[:, j, k], Kb[:, j, k]], axis=1)
    out = BlockInverse(num, det)
    # an undamped block has its poles on the axis: the refined peak would be round-off near a pole, so the
    # grid value is kept (as with an expansion that is not ok)
    out.ok = np.any(Cb != 0, axis=(1, 2))
    return out


def receptance_block(M, C, K, omega, in_idx: int, out_idx: int, out=None) -> np.ndarray | None:
    """H_out,in(omega) of N designs by :class:`BlockInverse`: (N, nf) complex (into ``out`` when given), or None
    where it does not apply."""
    b = block_inverse(M, C, K, in_idx, out_idx)
    return None if b is None else b(omega, out)


def receptance_squared(M, C, K, omega, in_idx: int, out_idx: int) -> np.ndarray | None:
    """|H_out,in(omega)|^2 of N designs by :class:`BlockInverse`: (N, nf), or None where it does not apply."""
    b = block_inverse(M, C, K, in_idx, out_idx)
    return None if b is None else b.squared(omega)


def peaks(
    exp: Expansion, f_hz: np.ndarray, H: np.ndarray | None, max_peaks: int, iterations: int = 60, squared=None
) -> dict:
    """Resonance peaks of |H| per design and DOF pair, refined below the grid step.

    Parameters
    ----------
    exp : Expansion or BlockInverse
        The poles and residues behind ``H`` (or its closed form): anything with
        ``candidate(d_idx, o_idx, i_idx)`` and ``ok``.
    f_hz : ndarray (nf,)
    H : ndarray (N, nf, nout, nin) or None
        ``exp`` evaluated on ``f_hz`` (None: give ``squared``).
    max_peaks : int
        Room for peaks per pair (extra peaks beyond it are dropped, the
        lowest frequencies kept); missing ones are NaN.
    iterations : int
        Most steps of the bracketed search for the zero of d|H|^2/domega
        (regula falsi with the Illinois modification: superlinear, and the
        bracket of two grid steps is never left).
    squared : ndarray (N, nf) or GridMaxima, optional
        Instead of ``H``: |H|^2 on the grid of one output/input pair (e.g.
        :func:`receptance_squared`), or only its grid maxima
        (:meth:`BlockInverse.peak_input`); the peaks are those of |H|.

    Returns
    -------
    dict
        ``f_hz`` and ``amplitude`` (N, nout, nin, max_peaks), ``n_peaks``
        (N, nout, nin).  As in :meth:`rbh.analysis.frf.FRFResult.peaks`, a
        peak is a grid point above its left and not below its right
        neighbour; it is refined inside its two neighbours, and the grid
        value is kept if the refinement does not exceed it.
    """
    grid = squared if isinstance(squared, GridMaxima) else None
    if grid is not None:  # the maxima of |H|^2 found without the grid (compiled): their rows and values alone
        N, nout, nin = grid.n_designs, 1, 1
        row, k_idx = grid.row, grid.k_idx - 1
    elif H is None:
        N, nf = squared.shape
        nout = nin = 1
        mag = squared  # |H|^2: the same maxima as |H|; square roots only where a peak is kept
    else:
        N, nf, nout, nin = H.shape
        # one row per (design, output, input), frequency contiguous: the comparisons and nonzero run on 2-D data
        mag = np.abs(H.transpose(0, 2, 3, 1)).reshape(N * nout * nin, nf)
    if grid is None:
        interior = (mag[:, 1:-1] > mag[:, :-2]) & (mag[:, 1:-1] >= mag[:, 2:])  # (N nout nin, nf-2)
        # one flat list of (design, grid index, pair) candidates, refined all together (flat indices: one pass
        # over the few True entries instead of a 2-D nonzero and a row sum)
        row, k_idx = np.divmod(np.flatnonzero(interior), nf - 2)
    f_out = np.full((N, nout, nin, max_peaks), np.nan)
    a_out = np.full((N, nout, nin, max_peaks), np.nan)
    count = np.bincount(row, minlength=N * nout * nin).reshape(N, nout, nin)
    d_idx, o_idx, i_idx = np.unravel_index(row, (N, nout, nin))
    k_idx = k_idx + 1
    rank = np.zeros(d_idx.size, dtype=int)
    if d_idx.size:
        # rank of each peak within its (design, pair), by frequency: np.nonzero orders by design then grid index
        key = (d_idx * nout + o_idx) * nin + i_idx
        order = np.lexsort((k_idx, key))
        ks = key[order]
        start = np.r_[0, np.flatnonzero(np.diff(ks)) + 1]
        run = np.arange(ks.size) - np.repeat(start, np.diff(np.r_[start, ks.size]))
        rank[order] = run
    keep = rank < max_peaks
    d_idx, k_idx, o_idx, i_idx, rank = (x[keep] for x in (d_idx, k_idx, o_idx, i_idx, rank))
    lo = 2 * np.pi * f_hz[k_idx - 1]
    hi = 2 * np.pi * f_hz[k_idx + 1]
    refined = getattr(exp, "refine", None)
    refined = refined(d_idx, lo, hi, iterations) if refined is not None and d_idx.size else None
    if refined is not None:  # the same search, compiled (the closed form of a 1- or 2-DOF block)
        w_best, a_best = refined
    elif d_idx.size:
        h_dh = exp.candidate(d_idx, o_idx, i_idx)

        def slope(w):
            h, dh = h_dh(w)
            return (np.conj(h) * dh).real  # d|H|^2/dw / 2

        g_lo, g_hi = slope(lo), slope(hi)
        # a zero of the slope inside the bracket (rising at lo, falling at hi); where the grid point itself is the
        # top (no sign change) the search ends at a bracket end and the grid value is kept below
        w_best = 0.5 * (lo + hi)
        side = np.zeros(lo.size, dtype=int)
        frozen = np.zeros(lo.size, dtype=bool)  # converged candidates stop moving: a result is its own, not its chunk's
        for _ in range(iterations):
            with np.errstate(divide="ignore", invalid="ignore"):
                x = hi - g_hi * (hi - lo) / (g_hi - g_lo)
            x = np.where(np.isfinite(x) & (x > lo) & (x < hi), x, 0.5 * (lo + hi))
            x = np.where(frozen, w_best, x)
            gx = slope(x)
            rising = gx > 0
            # Illinois: halve the stale end's slope when the same end is kept twice (superlinear, bracketed)
            g_hi = np.where(rising & (side == 1), 0.5 * g_hi, g_hi)
            g_lo = np.where(~rising & (side == -1), 0.5 * g_lo, g_lo)
            lo, g_lo = np.where(rising, x, lo), np.where(rising, gx, g_lo)
            hi, g_hi = np.where(rising, hi, x), np.where(rising, g_hi, gx)
            side = np.where(rising, 1, -1)
            frozen |= (np.abs(x - w_best) <= 4 * np.finfo(float).eps * x) | (gx == 0)
            w_best = x
            if np.all(frozen):
                break
        a_best = np.abs(h_dh(w_best)[0])
    if d_idx.size:
        if grid is not None:
            grid_a = np.sqrt(grid.value[keep])
        else:
            grid_a = mag[row[keep], k_idx] if H is not None else np.sqrt(mag[row[keep], k_idx])
        better = a_best >= grid_a
        f_val = np.where(better, w_best / (2 * np.pi), f_hz[k_idx])
        a_val = np.where(better, a_best, grid_a)
        direct = ~exp.ok[d_idx]
        if np.any(direct):  # no trustworthy expansion: keep the grid maximum
            f_val[direct] = f_hz[k_idx[direct]]
            a_val[direct] = grid_a[direct]
        f_out[d_idx, o_idx, i_idx, rank] = f_val
        a_out[d_idx, o_idx, i_idx, rank] = a_val
    return {"f_hz": f_out, "amplitude": a_out, "n_peaks": count}


def static_deflection(K0, f) -> np.ndarray:
    """q solving K(0) q = f for every design: K0 (N, n, n) real, f (N, n) or (n,) -> (N, n)."""
    K0 = np.asarray(K0, dtype=float)
    f = np.broadcast_to(np.asarray(f, dtype=float), K0.shape[:2])
    return np.linalg.solve(K0, f[:, :, None])[:, :, 0]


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
