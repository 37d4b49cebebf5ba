"""Refinement of the design grid: bisection at the feasibility boundaries, compass search at the optimum.

Both work on one category ``ci`` through two callbacks of
:func:`rbh.design.study.run_design`: ``arrays()`` returns every design
evaluated so far (category index, values, metrics, violations, feasibility)
and ``evaluate(ci, points)`` evaluates new points (tuples of the continuous
values, SI), skipping the ones already seen.

* boundaries: every pair of neighbouring grid points (along one axis) of
  which one is feasible and the other not is bisected ``refine`` times,
  keeping the half that straddles the boundary, so the boundary is located
  to ``step / 2**refine`` along that axis;
* optimum: around the best feasible point (lowest ``score``) a compass
  search halves its step ``refine`` times along each axis.
"""

from __future__ import annotations

import numpy as np

__all__ = ["compass_search", "refine_boundaries"]


def refine_boundaries(ci: int, cont, step: dict, refine: int, arrays, evaluate) -> None:
    """Bisect the neighbour pairs of category ``ci`` that straddle the feasibility boundary."""
    pairs = []
    cat, vals, mets, viol, feas = arrays()
    idx = np.flatnonzero(cat == ci)
    lookup = {tuple(round(vals[v.key][i], 15) for v in cont): i for i in idx}
    for p, i in lookup.items():
        for j, v in enumerate(cont):
            q = list(p)
            q[j] = round(p[j] + step[v.key], 15)
            k = lookup.get(tuple(q))
            if k is not None and feas[i] != feas[k]:
                pairs.append((np.array(p), np.array(q, dtype=float), bool(feas[i])))
    for _ in range(refine):
        if not pairs:
            break
        mids = [tuple((a + b) / 2) for a, b, _ in pairs]
        evaluate(ci, mids)
        cat, vals, mets, viol, feas = arrays()
        lookup_f = {tuple(round(vals[v.key][i], 15) for v in cont): feas[i] for i in np.flatnonzero(cat == ci)}
        new = []
        for (a, b, fa), m in zip(pairs, mids, strict=True):
            fm = lookup_f[tuple(round(x, 15) for x in m)]
            new.append((a, np.array(m), fa) if fm != fa else (np.array(m), b, fa))
        pairs = new


def compass_search(ci: int, cont, step: dict, refine: int, arrays, evaluate, score) -> None:
    """Compass search around the best feasible design of category ``ci`` (``score``: lower is better)."""
    h = dict(step)
    for _ in range(refine):
        cat, vals, mets, viol, feas = arrays()
        idx = np.flatnonzero((cat == ci) & feas)
        if not idx.size:
            break
        b = idx[np.argmin(score(mets)[idx])]
        centre = [vals[v.key][b] for v in cont]
        trial = []
        for j, v in enumerate(cont):
            h[v.key] /= 2
            for sgn in (-1, 1):
                p = list(centre)
                p[j] = min(max(p[j] + sgn * h[v.key], v.low), v.high)
                trial.append(tuple(p))
        evaluate(ci, trial)
