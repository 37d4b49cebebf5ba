"""Critical speeds of response curves: refined peaks, half-power amplification factor, API 684 margins.

A critical speed is a peak of the response amplitude over speed, refined
below the grid step; its amplification factor is N_c / (N_2 - N_1) with N_1,
N_2 the half-power speeds (amplitude peak / sqrt 2) either side (API 684).
The separation margin from an operating band and the margin API 617 / API
684 ask for given AF are defined in :mod:`rbh.analysis.unbalance`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["batch_criticals", "critical_speeds", "required_margin", "separation_margin"]

_HALF_POWER = 1 / math.sqrt(2)
_GOLDEN_ITERATIONS = 48  # the bracket (two grid steps) shrinks by 0.618^48 ~ 1e-10
_BISECT_ITERATIONS = 40  # one grid step / 2^40 ~ 1e-12 of it
_SLOPE_ITERATIONS = 60  # two grid steps / 2^60: the sign of the slope locates a peak to round-off


def required_margin(af, below: bool):
    """Separation margin (fraction) API 617 / API 684 ask for given AF; 0 for AF < 2.5 or unknown AF."""
    if af is None or not math.isfinite(af) or af < 2.5:
        return 0.0
    base = 17.0 * (1.0 - 1.0 / (af - 1.5))
    return (min(16.0, base) if below else min(26.0, 10.0 + base)) / 100.0


def separation_margin(nc, n_min: float, n_max: float):
    """Signed separation margin of critical speed(s) ``nc`` from the band [n_min, n_max] (see module notes)."""
    nc = np.asarray(nc, dtype=float)
    below = (n_min - nc) / nc
    above = (nc - n_max) / n_max
    return np.where(nc < n_min, below, np.where(nc > n_max, above, -np.minimum(nc - n_min, n_max - nc) / nc))


def batch_criticals(speeds: np.ndarray, amp: np.ndarray, evaluate, slope=None) -> list[list[dict]]:
    """Refined peaks and half-power amplification factors of amplitude curves, vectorised over curves.

    Parameters
    ----------
    speeds : ndarray (ns,)
        Speed grid, Hz, increasing.
    amp : ndarray (N, ns)
        Amplitude of each curve (design) on the grid.
    evaluate : callable
        ``evaluate(curve_index (P,), speed_hz (P,)) -> amplitude (P,)``: the model between grid points.
    slope : callable, optional
        ``slope(curve_index (P,), speed_hz (P,)) -> d amplitude / d speed (P,)``, analytic.  Given, a
        peak is refined by bisection on the sign of the slope (to round-off); else by golden-section
        search on the amplitude, which compares nearly equal values near the top and so locates the
        peak only to about sqrt(machine epsilon) of its width.

    Returns
    -------
    list (N) of lists of dict
        ``speed_hz``, ``peak``, ``n1_hz``, ``n2_hz`` (None when the half-power point lies outside the
        sweep), ``amplification_factor`` (None likewise).
    """
    amp = np.atleast_2d(amp)
    N, ns = amp.shape
    interior = (amp[:, 1:-1] > amp[:, :-2]) & (amp[:, 1:-1] >= amp[:, 2:])
    ci, kk = np.nonzero(interior)
    kk = kk + 1
    out: list[list[dict]] = [[] for _ in range(N)]
    if ci.size == 0:
        return out
    a, b = speeds[kk - 1].copy(), speeds[kk + 1].copy()
    if slope is not None:
        # bisection on the sign of d amplitude / d speed inside [k-1, k+1], all peaks at once
        for _ in range(_SLOPE_ITERATIONS):
            mid = (a + b) / 2
            rising = slope(ci, mid) > 0
            a = np.where(rising, mid, a)
            b = np.where(rising, b, mid)
    else:
        # golden-section search for the maximum inside [k-1, k+1], all peaks at once
        g = (math.sqrt(5) - 1) / 2
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = evaluate(ci, c), evaluate(ci, d)
        for _ in range(_GOLDEN_ITERATIONS):
            left = fc > fd
            b = np.where(left, d, b)
            a = np.where(left, a, c)
            c_new = b - g * (b - a)
            d_new = a + g * (b - a)
            c_eval = np.where(left, c_new, d)  # reuse the kept interior point
            d_eval = np.where(left, c, d_new)
            f_keep = np.where(left, fc, fd)
            f_new = evaluate(ci, np.where(left, c_new, d_new))
            fc = np.where(left, f_new, f_keep)
            fd = np.where(left, f_keep, f_new)
            c, d = c_eval, d_eval
    n_c = (a + b) / 2
    peak = evaluate(ci, n_c)
    grid_peak = amp[ci, kk]
    worse = peak < grid_peak
    n_c = np.where(worse, speeds[kk], n_c)
    peak = np.where(worse, grid_peak, peak)
    half = peak * _HALF_POWER
    # half-power points: the first grid crossing either side, then bisection on the model
    n1 = np.full(ci.size, np.nan)
    n2 = np.full(ci.size, np.nan)
    under = amp[ci] < half[:, None]  # (P, ns): below half power on the grid
    col = np.arange(ns)[None, :]
    brackets = []  # per side: (which peaks, lower, upper)
    for side in (-1, 1):
        lo = np.full(ci.size, np.nan)
        hi = np.full(ci.size, np.nan)
        if side < 0:  # the last grid point below half power before the peak
            m = under & (col < kk[:, None])
            j = ns - 1 - np.argmax(m[:, ::-1], axis=1)
            has = m.any(axis=1)
            lo[has] = speeds[j[has]]
            hi[has] = np.minimum(speeds[np.minimum(j[has] + 1, ns - 1)], n_c[has])
        else:  # the first one after it
            m = under & (col > kk[:, None])
            j = np.argmax(m, axis=1)
            has = m.any(axis=1)
            lo[has] = np.maximum(speeds[j[has] - 1], n_c[has])
            hi[has] = speeds[j[has]]
        ok = np.flatnonzero(np.isfinite(lo))
        brackets.append((ok, lo[ok], hi[ok]))
    # both sides bisected together, one model evaluation per step (each point's arithmetic is its own)
    (left, lo_l, hi_l), (right, lo_r, hi_r) = brackets
    if left.size or right.size:
        idx = np.concatenate([ci[left], ci[right]])
        x0, x1 = np.concatenate([lo_l, lo_r]), np.concatenate([hi_l, hi_r])
        target = np.concatenate([half[left], half[right]])
        rising = np.arange(idx.size) < left.size  # left side: amplitude rises with speed; right side: it falls
        for _ in range(_BISECT_ITERATIONS):
            mid = (x0 + x1) / 2
            above = evaluate(idx, mid) >= target
            up = above == rising  # the crossing lies below mid
            x1 = np.where(up, mid, x1)
            x0 = np.where(up, x0, mid)
        n1[left] = ((x0 + x1) / 2)[: left.size]
        n2[right] = ((x0 + x1) / 2)[left.size :]
    for p in range(ci.size):
        has = np.isfinite(n1[p]) and np.isfinite(n2[p]) and n2[p] > n1[p]
        out[ci[p]].append(
            {
                "speed_hz": float(n_c[p]),
                "peak": float(peak[p]),
                "n1_hz": float(n1[p]) if np.isfinite(n1[p]) else None,
                "n2_hz": float(n2[p]) if np.isfinite(n2[p]) else None,
                "amplification_factor": float(n_c[p] / (n2[p] - n1[p])) if has else None,
            }
        )
    return out


def critical_speeds(speeds_hz, amp, evaluate, operating=None) -> list[dict]:
    """Criticals of one response curve with margins against ``operating`` = (n_min, n_max) Hz."""
    found = batch_criticals(np.asarray(speeds_hz), np.asarray(amp)[None, :], lambda i, s: evaluate(s))[0]
    for c in found:
        c["speed_rpm"] = 60 * c["speed_hz"]
        if operating is not None:
            lo, hi = operating
            sm = float(separation_margin(c["speed_hz"], lo, hi))
            below = c["speed_hz"] < lo
            req = required_margin(c["amplification_factor"], below)
            inside = lo <= c["speed_hz"] <= hi
            c.update(
                {
                    "separation_margin": sm,
                    "required_margin": req,
                    "position": "inside" if inside else ("below" if below else "above"),
                    "ok": bool(
                        (not inside and sm >= req)
                        or (inside and c["amplification_factor"] is not None and c["amplification_factor"] < 2.5)
                    ),
                }
            )
        else:
            c.update({"separation_margin": None, "required_margin": None, "position": None, "ok": None})
    return found
