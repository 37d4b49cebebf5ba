"""numba kernels of the FRF sums (imported only through :func:`rbh.analysis.compiled.kernels`).

Each kernel is the arithmetic of its numpy counterpart as one loop over the
frequencies, with the same formulas in the same order, so that the results
agree to round-off:

* :func:`modal_sum`: :meth:`rbh.analysis.modal_expansion.ModalExpansion._block`
  (the real pole-pair / single-pole rows Z(omega) times G);
* :func:`block_grid` and :func:`block_squared`: :meth:`rbh.analysis.batch.BlockInverse._grid`
  (H = num / det of a 1- or 2-DOF block at s = i omega, or |H|^2);
* :func:`pair_sum`: :meth:`rbh.analysis.batch.Expansion._sum_pairs` (the batched
  real pole-pair sum of many designs);
* :func:`squared_peaks`: the local maxima of |H|^2 = |num / det|^2 on the grid,
  without storing the grid (for peaks alone).

Signatures are explicit, so compiling (or loading from numba's cache) happens
at import, where :func:`rbh.analysis.compiled.kernels` catches a failure.
``error_model="numpy"``: a division by zero gives inf or nan, as in numpy (a
pole on the imaginary axis), instead of raising.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

_OPTS = dict(cache=True, nogil=True, error_model="numpy")

_f8_1 = types.float64[::1]
_f8_2c = types.float64[:, ::1]
_f8_2a = types.float64[:, :]


#: Frequencies per block of the modal sum: its scratch rows stay in the L1 cache.
_BLOCK = 256


@njit(types.void(_f8_1, _f8_1, _f8_1, _f8_1, _f8_1, _f8_2c, _f8_2c), **_OPTS)
def modal_sum(w, p, q, alpha2, beta, G, out):
    """out[k] = Z(w[k]) @ G: pair rows (A, B, wA, wB) / den and single-pole rows (1, w - beta) / den.

    A pair's rows of G hold b (A/den -> re), -b (B/den -> im), a (wA/den -> im) and a (wB/den -> re)
    of each entry: the sum uses a and b alone.  The innermost loops run along a block of frequencies
    (contiguous scratch rows), where LLVM vectorises the division.
    """
    nf, npair, ns, nc = w.size, p.size, alpha2.size, G.shape[1]
    nio = nc // 2
    o = 4 * npair
    X = np.empty(_BLOCK)
    Y = np.empty(_BLOCK)
    re = np.empty((nio, _BLOCK))
    im = np.empty((nio, _BLOCK))
    for a0 in range(0, nf, _BLOCK):
        m = min(_BLOCK, nf - a0)
        re[:, :m] = 0.0
        im[:, :m] = 0.0
        for r in range(npair):
            pr, qr = p[r], q[r]
            for k in range(m):
                wk = w[a0 + k]
                A = qr - wk * wk
                B = pr * wk
                inv = 1.0 / (A * A + B * B)
                X[k] = A * inv
                Y[k] = B * inv
            for e in range(nio):
                b = G[r, 2 * e]
                a = G[2 * npair + r, 2 * e + 1]
                for k in range(m):
                    wk = w[a0 + k]
                    re[e, k] += b * X[k] + a * (wk * Y[k])
                    im[e, k] += a * (wk * X[k]) - b * Y[k]
        for r in range(ns):
            al2, be = alpha2[r], beta[r]
            for k in range(m):
                V = w[a0 + k] - be
                S = 1.0 / (V * V + al2)
                X[k] = S
                Y[k] = V * S
            for e in range(nio):
                g0r, g0i = G[o + r, 2 * e], G[o + r, 2 * e + 1]
                g1r, g1i = G[o + ns + r, 2 * e], G[o + ns + r, 2 * e + 1]
                for k in range(m):
                    re[e, k] += X[k] * g0r + Y[k] * g1r
                    im[e, k] += X[k] * g0i + Y[k] * g1i
        for k in range(m):
            for e in range(nio):
                out[a0 + k, 2 * e] = re[e, k]
                out[a0 + k, 2 * e + 1] = im[e, k]


@njit(types.void(types.float64[:], _f8_1, _f8_1, _f8_1, _f8_1, _f8_1, _f8_1), **_OPTS)
def _parts(c, w, DR, DI, NR, NI, T):
    """Real and imaginary parts of det and num at s = i w into contiguous rows; T = 1 / |det|^2.

    c = (n2, n1, n0, c0, c1, c2, c3, c4).  Contiguous rows: LLVM vectorises the loop and its division.
    """
    n2, n1, n0, c0, c1, c2, c3, c4 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    for k in range(w.size):
        wk = w[k]
        w2 = wk * wk
        dr = c0 * (w2 * w2) - c2 * w2 + c4
        di = (c3 - c1 * w2) * wk
        DR[k] = dr
        DI[k] = di
        NR[k] = n0 - n2 * w2
        NI[k] = n1 * wk
        T[k] = dr * dr + di * di


@njit(types.void(_f8_2a, _f8_2a, _f8_1, types.complex128[:, :]), **_OPTS)
def block_grid(num, det, w, out):
    """out[d, k] = num_d(i w_k) / det_d(i w_k), num (N, 3) and det (N, 5) highest power first."""
    N, nf = num.shape[0], w.size
    DR, DI, NR, NI, T = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    c = np.empty(8)
    for d in range(N):
        c[:3] = num[d]
        c[3:] = det[d]
        _parts(c, w, DR, DI, NR, NI, T)
        for k in range(nf):
            inv = 1.0 / T[k]
            out[d, k] = complex((NR[k] * DR[k] + NI[k] * DI[k]) * inv, (NI[k] * DR[k] - NR[k] * DI[k]) * inv)


@njit(types.void(_f8_2a, _f8_2a, _f8_1, _f8_2a), **_OPTS)
def block_squared(num, det, w, out):
    """out[d, k] = |num_d(i w_k) / det_d(i w_k)|^2."""
    N, nf = num.shape[0], w.size
    DR, DI, NR, NI, T = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    c = np.empty(8)
    for d in range(N):
        c[:3] = num[d]
        c[3:] = det[d]
        _parts(c, w, DR, DI, NR, NI, T)
        for k in range(nf):
            out[d, k] = (NR[k] * NR[k] + NI[k] * NI[k]) / T[k]


@njit(
    types.int64(_f8_2a, _f8_2a, _f8_1, types.int64[::1], types.int64[::1], types.float64[::1]),
    **_OPTS,
)
def squared_peaks(num, det, w, row, k_idx, value):
    """Grid maxima of |H|^2 (a point above its left and not below its right neighbour), design by design.

    Fills ``row`` (design), ``k_idx`` (grid index) and ``value`` (|H|^2 there) in the order of
    ``np.nonzero`` on the (N, nf) grid, and returns their number, or -1 when there are more than the
    arrays hold (the caller then evaluates the grid).
    """
    N, nf, cap = num.shape[0], w.size, row.size
    DR, DI, NR, NI, T = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    c = np.empty(8)
    count = 0
    for d in range(N):
        c[:3] = num[d]
        c[3:] = det[d]
        _parts(c, w, DR, DI, NR, NI, T)
        for k in range(nf):
            T[k] = (NR[k] * NR[k] + NI[k] * NI[k]) / T[k]
        for k in range(1, nf - 1):
            if T[k] > T[k - 1] and T[k] >= T[k + 1]:
                if count >= cap:
                    return -1
                row[count] = d
                k_idx[count] = k
                value[count] = T[k]
                count += 1
    return count


@njit(
    types.void(
        types.float64[:, :, :, :],
        types.float64[:, :, :, :],
        _f8_2a,
        _f8_2a,
        _f8_2a,
        types.complex128[:, :, :, :],
    ),
    **_OPTS,
)
def pair_sum(A, B, P, Q, w, H):
    """H[d, k] = sum_r (B_r (Q_r - w^2) + A_r w (P_r w) + i (A_r w (Q_r - w^2) - B_r P_r w)) / den_r.

    A, B (N, npair, nout, nin); P, Q (N, npair); w (1 or N, nf); H (N, nf, nout, nin), overwritten.
    """
    N, npair, nout, nin = A.shape
    nf = w.shape[1]
    per_design = w.shape[0] > 1
    for d in range(N):
        wd = d if per_design else 0
        for k in range(nf):
            wk = w[wd, k]
            ww = wk * wk
            for o in range(nout):
                for i in range(nin):
                    H[d, k, o, i] = 0.0
            for r in range(npair):
                re = Q[d, r] - ww
                im = P[d, r] * wk
                den = 1.0 / (re * re + im * im)
                g = re * den
                h = im * den
                gw = g * wk
                hw = h * wk
                for o in range(nout):
                    for i in range(nin):
                        ar, br = A[d, r, o, i], B[d, r, o, i]
                        H[d, k, o, i] += complex(br * g + ar * hw, ar * gw - br * h)


@njit(
    types.void(_f8_2a, _f8_2a, types.int64[::1], types.float64[::1], types.float64[::1], types.int64, _f8_1, _f8_1),
    **_OPTS,
)
def block_refine(num, det, d_idx, lo, hi, iterations, w_out, a_out):
    """The zero of d|H|^2/domega inside [lo, hi] of each candidate, H = num / det of design d_idx.

    The bracketed regula falsi with the Illinois modification of :func:`rbh.analysis.batch.peaks`, one
    candidate at a time (each stops when its own step is below 4 eps, as the numpy version freezes it):
    w_out the refined frequency (rad/s), a_out |H| there.
    """
    eps4 = 4 * 2.220446049250313e-16
    for j in range(d_idx.size):
        d = d_idx[j]
        n2, n1, n0 = num[d, 0], num[d, 1], num[d, 2]
        c0, c1, c2, c3, c4 = det[d, 0], det[d, 1], det[d, 2], det[d, 3], det[d, 4]
        a, b = lo[j], hi[j]
        g = np.empty(2)
        for e in range(2):
            s = 1j * (a if e == 0 else b)
            nv = (n2 * s + n1) * s + n0
            dn = 2 * n2 * s + n1
            dv = (((c0 * s + c1) * s + c2) * s + c3) * s + c4
            dd = ((4 * c0 * s + 3 * c1) * s + 2 * c2) * s + c3
            h = nv / dv
            dh = 1j * (dn * dv - nv * dd) / (dv * dv)
            g[e] = (h.conjugate() * dh).real
        g_lo, g_hi = g[0], g[1]
        w_best = 0.5 * (a + b)
        side = 0
        for _ in range(iterations):
            x = b - g_hi * (b - a) / (g_hi - g_lo)
            if not (np.isfinite(x) and x > a and x < b):
                x = 0.5 * (a + b)
            s = 1j * x
            nv = (n2 * s + n1) * s + n0
            dn = 2 * n2 * s + n1
            dv = (((c0 * s + c1) * s + c2) * s + c3) * s + c4
            dd = ((4 * c0 * s + 3 * c1) * s + 2 * c2) * s + c3
            h = nv / dv
            dh = 1j * (dn * dv - nv * dd) / (dv * dv)
            gx = (h.conjugate() * dh).real
            rising = gx > 0
            if rising and side == 1:
                g_hi = 0.5 * g_hi
            if not rising and side == -1:
                g_lo = 0.5 * g_lo
            if rising:
                a, g_lo = x, gx
            else:
                b, g_hi = x, gx
            side = 1 if rising else -1
            done = abs(x - w_best) <= eps4 * x or gx == 0
            w_best = x
            if done:
                break
        s = 1j * w_best
        a_out[j] = abs(((n2 * s + n1) * s + n0) / ((((c0 * s + c1) * s + c2) * s + c3) * s + c4))
        w_out[j] = w_best
