"""Receptances of N designs in closed form: adj(D) / det D of the input's 1- or 2-DOF block.

:class:`BlockInverse` (made by :func:`block_inverse`) evaluates H or |H|^2 of
one output/input pair in a few real operations per frequency point, without
a decomposition; :func:`receptance_block` and :func:`receptance_squared`
apply it.  With numba installed the grid, its maxima and the peak refinement
run as compiled loops (:mod:`rbh.analysis.compiled`).
"""

from __future__ import annotations

import numpy as np

from .. import compiled
from .peak_search import GridMaxima
from .poles import _char_poly
from .stacking import _stack, blocks

__all__ = ["BlockInverse", "block_inverse", "receptance_block", "receptance_squared"]


#: Designs per block of the closed-form |H|^2 (temporaries of rows x frequencies stay in cache).
MAG_ROWS = 16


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
