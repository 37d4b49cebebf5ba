"""Resonance peaks of |H| of N designs on a frequency grid, refined below the grid step.

:func:`peaks` finds the local maxima of |H| on the grid and refines each by a
bracketed regula falsi on d|H|^2/domega evaluated analytically (from poles and
residues, or the closed form of a small block); :class:`GridMaxima` carries
maxima found without storing the grid.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .modal_sums import Expansion

__all__ = ["GridMaxima", "peaks"]


class GridMaxima(NamedTuple):
    """The local maxima of |H|^2 on a grid (for :func:`peaks` ``squared=``), found without storing the grid.

    ``row`` (design) and ``k_idx`` (grid index) in the order of ``np.nonzero`` on the (N, nf) grid,
    ``value`` the |H|^2 there.
    """

    n_designs: int
    row: np.ndarray
    k_idx: np.ndarray
    value: np.ndarray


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
