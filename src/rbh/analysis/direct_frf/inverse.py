"""D(omega)'s solves: a batched LU of a dense block and the closed-form inverse of a 2x2 one.

Both give inf where D is singular at a frequency (an undamped resonance on
the grid), never NaN.
"""

from __future__ import annotations

import numpy as np


def dense_direct(D: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Batched LU solve of D X = E_in for the outputs (inf where D is singular)."""
    rhs = np.zeros((D.shape[0], D.shape[1], len(in_idx)), dtype=complex)
    for c, j in enumerate(in_idx):
        rhs[:, j, c] = 1.0
    try:
        X = np.linalg.solve(D, rhs)
    except np.linalg.LinAlgError:
        # singular D at some frequency: an undamped resonance on the grid; report it, never NaN
        X = np.full(rhs.shape, np.inf + 0j)
        ok = np.abs(np.linalg.det(D)) > 0
        if np.any(ok):
            X[ok] = np.linalg.solve(D[ok], rhs[ok])
    return X[:, out_idx, :]


def _inverse_2x2(E: dict, wanted=((0, 0), (0, 1), (1, 0), (1, 1))) -> dict:
    """Entries of the inverse of [[a, b], [c, d]] (each (nf,) complex) in closed form; inf where singular.

    1/det as one reciprocal pass, the asked entries as products with it (the same formula whatever else is
    asked, so that an entry has the same bits alone or with others).
    """
    a, b, c, d = E[(0, 0)], E[(0, 1)], E[(1, 0)], E[(1, 1)]
    det = a * d
    det -= b * c
    zero = det == 0
    singular = bool(zero.any())
    if singular:
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.reciprocal(det, out=det)  # det is a temporary of its own
    else:
        inv = np.reciprocal(det, out=det)
    num = {(0, 0): d, (1, 1): a, (0, 1): b, (1, 0): c}
    out = {}
    for key in wanted:
        h = num[key] * inv
        if key[0] != key[1]:
            np.negative(h, out=h)
        if singular:
            h[zero] = np.inf  # an undamped resonance on the grid: unbounded, never NaN
        out[key] = h
    return out
