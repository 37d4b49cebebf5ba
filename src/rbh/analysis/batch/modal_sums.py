"""Receptances of N designs by modal superposition: poles and residues of a batched eigen-decomposition.

H_jk(omega) = sum_r R_jkr / (i omega - lambda_r), with the residues from the
eigenvectors of the state matrices (:class:`Expansion`, made by
:func:`expansion`), evaluated over chunks of designs (real pole pairs in
real arithmetic, or compiled with numba) and checked against a direct solve
of D(omega) at three frequencies per design; a design that fails the check
(ill-conditioned eigenvectors) is solved directly.
"""

from __future__ import annotations

import numpy as np

from .. import compiled
from .direct_solves import _direct_per_design, direct_receptance
from .stacking import MAX_BYTES, _minv, _oscillatory_mask, _stack, blocks, state_matrices

__all__ = ["Expansion", "SELF_CHECK_RTOL", "expansion"]


#: Relative agreement of the modal expansion with the direct solve at the check frequencies.
SELF_CHECK_RTOL = 1e-9


#: Designs summed together by the real pole-pair formula (small: temporaries stay in cache).
PAIR_ROWS = 8


def _block_eig(M, C, K, block, cache=None):
    key = tuple(block)
    if cache is not None and key in cache:
        return cache[key]
    ix = np.ix_(range(M.shape[0]), block, block)
    out = np.linalg.eig(state_matrices(M[ix], C[ix], K[ix]))
    if cache is not None:
        cache[key] = out
    return out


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
