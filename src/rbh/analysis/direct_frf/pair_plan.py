"""The planned direct solve of two free nodes (the paper's model): D's constant parts summed once per system.

The constant links' stiffness and damping are summed as Python numbers per
entry of D (:func:`_pair_plan`, cached on the system), so that over the
frequencies only the frequency-dependent links are evaluated and each entry
is made in a few passes, then the asked entries n / det
(:func:`_pair_block`); a kept grid keeps those link values per block.
"""

from __future__ import annotations

import numpy as np

from ...system import System
from .entries import _LateEntries, _same, _z

#: entries of a direction's 2x2 D in the order of the plan: (0, 0), (0, 1), (1, 0), (1, 1)
_KEYS = ((0, 0), (0, 1), (1, 0), (1, 1))


class _PairPlan:
    """What a direction's D = [[d00, d01], [d10, d11]] of two free nodes is made of, read once from the links.

    Per direction and entry: the constant links' stiffness kappa and damping gamma summed as Python numbers,
    the mass mu (diagonal entries), and the indices of the frequency-dependent links whose values enter it.
    The off-diagonal entries are kept negated (-d01, -d10: the numerators of the inverse's off-diagonal
    entries), so that every link's value enters with a plus sign and no array is negated.
    """

    __slots__ = ("varying", "specs", "pos", "values")

    def __init__(self, varying, specs, pos, values):
        self.varying, self.specs, self.pos = varying, specs, pos
        # per link (link, node a, node b, its index in varying or None): the kept grid's values, made on use
        self.values = values


#: the entries e = 2 row + column of a direction's D that a link between free-node positions (p, q) enters
#: (None: the foundation or a fixed node): +1 on its nodes' diagonal, -1 between them (stored negated: +1)
_TOUCHED = {
    (p, q): tuple(2 * r + c for r, c in ((p, p), (q, q), (p, q), (q, p)) if r is not None and c is not None)
    for p in (None, 0, 1)
    for q in (None, 0, 1)
}


def _pair_plan(system: System, pos):
    """The :class:`_PairPlan` of a model with two free nodes (cached), or None when a constant link couples x
    and y (the dense solve).  In Python numbers: a handful of links, where each array call would cost more."""
    cache = system.cache
    plan = cache.get("frf-pair-plan", False)
    if plan is not False:
        return plan
    kx, ky, cx, cy = [0j] * 4, [0j] * 4, [0j] * 4, [0j] * 4
    terms = [[], [], [], []]  # the same in x and y: a link's values enter both directions' entries alike
    varying, values = [], []
    get = pos.get
    for link in system.links:
        a, b = get(link.a), get(link.b)
        touched = _TOUCHED[a, b]
        k, c = link.stiffness._constant, link.damping._constant
        if k is None or c is None:
            j = len(varying)
            varying.append(link)
            values.append((link, a, b, j))
            for e in touched:
                terms[e].append(j)
            continue
        values.append((link, a, b, None))
        (k00, k01), (k10, k11) = link.stiffness.constant_list[0]
        (c00, c01), (c10, c11) = link.damping.constant_list[0]
        if k01 or k10 or c01 or c10:
            plan = None  # x and y couple: no plan
            break
        for e in touched:
            kx[e] += k00
            ky[e] += k11
            cx[e] += c00
            cy[e] += c11
    else:
        mu = [0.0] * 4
        for node, r in pos.items():
            mu[3 * r] = float(system.masses[node])
        t = [tuple(v) for v in terms]
        plan = _PairPlan(
            tuple(varying),
            (
                tuple(zip(kx, cx, mu, t, strict=True)),
                tuple(zip(ky, cy, mu, t, strict=True)),
            ),
            pos,
            values,
        )
    cache["frf-pair-plan"] = plan
    return plan


def _pair_values(varying, w):
    """[(z_x, z_y)] of the frequency-dependent links at ``w`` (z = k + i omega c); None when one couples x and y."""
    out = []
    for link in varying:
        k = link.stiffness.diagonal_values(w)
        if k is None:
            return None
        c = link.damping.diagonal_values(w)
        if c is None:
            return None
        zx = _z(k[0], c[0], w)
        out.append((zx, zx if _same(k[0], k[1]) and _same(c[0], c[1]) else _z(k[1], c[1], w)))
    return out


def _pair_entry(spec, w, w2, zs, axis):
    """One entry of D (the off-diagonal ones negated) over ``w``: a complex (nf,) array, or a number.

    kappa + i omega gamma - omega^2 mu is written into the real and imaginary parts of a new array (no
    complex pass), the frequency-dependent links' values then added or subtracted.
    """
    kappa, gamma, mu, terms = spec
    if not terms and not mu and not gamma:
        return kappa
    out = np.empty(w.size, dtype=complex)
    re, im = out.real, out.imag
    kr, ki, gr, gi = kappa.real, kappa.imag, gamma.real, gamma.imag
    # Re = kr - mu omega^2 - gi omega, Im = ki + gr omega
    if mu:
        np.multiply(w2, -mu, out=re)
        if gi:
            re -= gi * w
        if kr:
            re += kr
    elif gi:
        np.multiply(w, -gi, out=re)
        if kr:
            re += kr
    else:
        re.fill(kr)
    if gr:
        np.multiply(w, gr, out=im)
        if ki:
            im += ki
    else:
        im.fill(ki)
    for j in terms:
        np.add(out, zs[j][axis], out=out)
    return out


def _pair_block(plan, w, zs, axes, X, a, single, memo=None):
    """The asked entries of D^-1 over one block of frequencies ``w`` (X rows a:a + w.size), per direction.

    h = n / det with n = d11, d00, -d01, -d10 and det = d00 d11 - d01 d10, one division per asked entry (the
    same formula whatever else is asked, so that an entry has the same bits alone or with others; one pass
    fewer than a reciprocal and a product for the usual single pair); inf where det = 0 (an undamped
    resonance on the grid), never NaN.
    Returns the one entry itself when ``single`` (X is then not written).  ``memo`` (a kept grid's dict for
    this block) keeps each direction's entries of D once made, so that the same grid again does only the
    determinant and the divisions, from the same arrays (the same bits).
    """
    w2 = None
    for axis, pairs in axes:
        wanted = {e for _, _, e in pairs}
        d = None if memo is None else memo.get(axis)
        if d is None:
            if w2 is None:
                w2 = w * w
            specs = plan.specs[axis]
            d = [None] * 4
            d[0] = _pair_entry(specs[0], w, w2, zs, axis)
            d[3] = _pair_entry(specs[3], w, w2, zs, axis)
            d[1] = _pair_entry(specs[1], w, w2, zs, axis)
            d[2] = d[1] if specs[2] == specs[1] else _pair_entry(specs[2], w, w2, zs, axis)
            if memo is not None:
                memo[axis] = d  # only read from here on
        det = d[0] * d[3]
        det -= d[1] * d[2]
        zero = None if det.all() else det == 0  # (all: cheaper than a count or a comparison)
        num = (d[3], d[1], d[2], d[0])
        h = {}
        last = max(wanted)
        for e in sorted(wanted):
            out = det if e == last else None  # det is a temporary of its own: the last entry written into it
            if zero is None:
                he = np.divide(num[e], det, out=out)
            else:
                with np.errstate(divide="ignore", invalid="ignore"):
                    he = np.divide(num[e], det, out=out)
                he[zero] = np.inf  # an undamped resonance on the grid: unbounded, never NaN
            h[e] = he
        if single:
            return h[pairs[0][2]]
        b = a + w.size
        for r, col, e in pairs:
            X[a:b, r, col] = h[e]
    return None


def _pair_direct(
    system: System, plan: _PairPlan, omega: np.ndarray, in_idx, out_idx, *, cache_points, block, memo_points
) -> "np.ndarray | None":
    """The direct solve of two free nodes by the plan, block by block; None when a link couples x and y.

    The frequency-dependent links' values of a kept grid (``cache_points``: the inclusive range of its sizes)
    are kept on the system per block (another output, kind or a transmissibility on the same grid does not
    evaluate the law again, and solves from the same arrays: the same bits as the first call); blocks of
    ``block`` frequencies, D's entries kept too up to ``memo_points`` points.
    """
    nf = omega.size
    axes = []
    for axis in (0, 1):
        cols = [c for c, j in enumerate(in_idx) if j % 2 == axis]
        rows = [r for r, j in enumerate(out_idx) if j % 2 == axis]
        if cols and rows:
            axes.append(
                (axis, [(r, col, _KEYS.index((out_idx[r] // 2, in_idx[col] // 2))) for r in rows for col in cols])
            )
    lo, hi = cache_points
    keep = lo <= nf <= hi
    parts = None
    if keep:
        key = omega.tobytes()
        hit = system.cache.get("frf-direction-entries")
        if hit is not None and hit[0] == key:
            parts = getattr(hit[1], "parts", None)
    w_all = np.ascontiguousarray(omega, dtype=float)
    if not axes or nf == 0:
        # nothing of D is needed (an output that no input moves); the values are still evaluated, so that a
        # coupling of x and y is found as on any other call
        if parts is None:
            for a in range(0, nf, block):
                if _pair_values(plan.varying, w_all[a : a + block]) is None:
                    return None
        return np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    single = len(axes) == 1 and len(axes[0][1]) == 1 and len(in_idx) == len(out_idx) == 1 and nf <= block
    X = None if single else np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    made = parts is None
    if made:
        parts = []
    blocks = parts if not made else ((a, min(nf, a + block), None, None) for a in range(0, nf, block))
    for a, b, zs, memo in blocks:
        w = w_all if b - a == nf else w_all[a:b]
        if zs is None:
            zs = _pair_values(plan.varying, w)
            if zs is None:
                return None
            if keep:
                # D's entries kept too where the grid is one block (a long grid would hold three more arrays per
                # block of fresh memory: its first call pays the page faults, measured ~10 % at 200 000 points)
                memo = {} if nf <= memo_points else None
                parts.append((a, b, zs, memo))
        h = _pair_block(plan, w, zs, axes, X, a, single, memo)
        if single:
            X = h.reshape(nf, 1, 1)
    if keep and made:
        system.cache["frf-direction-entries"] = (key, _LateEntries(system, w_all, plan.pos, plan.values, parts))
    return X
