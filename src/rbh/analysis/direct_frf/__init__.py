"""Direct FRF solve of D(omega) H = I for frequency-dependent models (and as the fall-back of constant ones).

D(omega) = K(omega) + i omega C(omega) - omega^2 M, eqs. (2)-(5) in the
frequency domain.  A model whose every link is diagonal in (x, y) never
couples the directions: per direction D is (nodes x nodes), assembled from
the links' diagonal entries z_l = k_l + i omega c_l as contiguous 1-D
arrays, and for two free nodes (the paper's model) inverted in closed form.
Any other coupling is solved per coupled block of D, a dense batched LU only
where x and y couple.

The link values over a grid (the layer law k*(omega) is the expensive part:
complex powers, square roots and hyperbolic functions of the material law)
are cached on the system for the most recent grid of
:data:`CACHE_POINTS` points, so that the same grid asked again (another
output, another kind, a transmissibility) solves without evaluating the law;
longer grids are evaluated in blocks of :data:`BLOCK` frequencies, so that
memory stays bounded and the temporaries stay in cache.

Two free nodes (the paper's model) take a planned solve
(:mod:`rbh.analysis.direct_frf.pair_plan`): the constant links' stiffness
and damping are summed once per system as Python numbers per entry of D,
so that over the frequencies only the frequency-dependent links are
evaluated and each entry is made in a few passes (kappa + i omega gamma -
omega^2 mu written into its real and imaginary parts, the link values
added), then the asked entries n / det; a kept grid keeps those link values
per block, and a repeated call solves from the same arrays (the same bits).

Only the work the asked DOFs need is done: each coefficient is evaluated
once per frequency, its diagonal only
(:meth:`~rbh.system.Coefficient2x2.diagonal_values`: an isotropic layer's
law once for x and y), a direction's entries of D are assembled when a DOF
of that direction is asked for, and only the asked entries of the 2x2
inverse are formed.  With the compiled kernels allowed
(:func:`rbh.analysis.compiled.law_kernels`: ``RBH_COMPILED=1`` or a work of
:data:`COMPILED_WORK` per point reaching the threshold), a fractional Zener
shear pad or thin-layer bushing on two free nodes is evaluated with the
solve in :mod:`rbh.analysis._numba_laws` (not kept on the system,
:mod:`rbh.analysis.direct_frf.compiled_pair`).

This package holds the dispatch and its tunables; the per-direction link
values and entries of D are :mod:`~rbh.analysis.direct_frf.entries`, the
dense and 2x2 inverses :mod:`~rbh.analysis.direct_frf.inverse`.  The
tunables are read here at each call and handed down, so that setting one
on this module (a test, a benchmark) takes effect.
"""

from __future__ import annotations

import numpy as np

from ...system import System, coupled_groups
from .. import compiled
from .compiled_pair import _compiled_pair
from .entries import _entries, _entries_in_blocks, _Entries, _xy_nodes
from .inverse import _inverse_2x2, dense_direct
from .pair_plan import _pair_direct, _pair_plan

__all__ = ["BLOCK", "CACHE_POINTS", "COMPILED_WORK", "direct", "direction_entries"]

#: Grids with this many points (inclusive range) keep their link values on the system.
CACHE_POINTS = (64, 262_144)

#: Frequencies per block of an uncached grid.
BLOCK = 16_384

#: Work per frequency of the compiled law + 2x2 solve, in the units of :data:`rbh.analysis.compiled.THRESHOLD`
#: (a one-pair FRF of the paper model counts 8 per point; the law and the solve are several times that).
COMPILED_WORK = 8

#: Grids up to this many points keep D's entries with their link values (:func:`.pair_plan._pair_block`).
MEMO_POINTS = 16_384

#: Frequencies per block of the compiled law kernels (their scratch arrays stay in cache).
COMPILED_BLOCK = 4096


def direct(system: System, omega: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Receptance by solving D(omega) H = I at every frequency, block by block of coupled DOFs.

    The coupling is read from D itself over these frequencies, so it is exact:
    an output that no non-zero entry links to an input has H = 0.  A singular
    D (an undamped resonance on the grid) gives inf there, never NaN.
    """
    X = _direct_xy(system, omega, in_idx, out_idx)
    if X is not None:
        return X
    D = system.dynamic_stiffness(omega)
    groups = coupled_groups(np.any(D != 0, axis=0))
    if len(groups) == 1:
        return dense_direct(D, in_idx, out_idx)
    X = np.zeros((omega.size, len(out_idx), len(in_idx)), dtype=complex)
    for g in groups:
        cols = [c for c, j in enumerate(in_idx) if j in g]
        rows = [r for r, j in enumerate(out_idx) if j in g]
        if not cols or not rows:
            continue  # no input here, or no output: those entries do not move
        loc_in, loc_out = [g.index(in_idx[c]) for c in cols], [g.index(out_idx[r]) for r in rows]
        Dg = D[:, g][:, :, g]
        if len(g) == 2:
            Xg = _inverse_2x2({(0, 0): Dg[:, 0, 0], (0, 1): Dg[:, 0, 1], (1, 0): Dg[:, 1, 0], (1, 1): Dg[:, 1, 1]})
            Xg = np.stack([np.stack([Xg[(p, q)] for q in loc_in], axis=-1) for p in loc_out], axis=-2)
        else:
            Xg = dense_direct(Dg, loc_in, loc_out)
        X[:, np.array(rows)[:, None], np.array(cols)[None, :]] = Xg
    return X


def direction_entries(system: System, omega: np.ndarray, evaluate: bool = True):
    """Per direction (x, y), D's entries {(p, q): (nf,) complex} over free nodes p, q; None if x and y couple.

    Also, per direction, the link values z = k + i omega c (a number or an
    (nf,) array) of the links to the foundation, by link (for the
    transmissibility), keyed by ``id(link)``.  Returned as ``entries`` with
    ``entries[0][axis]`` the entries of D and ``entries[1][axis]`` the
    foundation links' values of direction ``axis`` (0: x, 1: y).  The link
    values are evaluated once per frequency (both directions of an
    isotropic layer from one law evaluation); a direction's entries are
    assembled when first asked for, so that a pair in one direction does
    not assemble the other.  Cached on the system for the most recent grid
    of :data:`CACHE_POINTS` points, evaluated in blocks of :data:`BLOCK`
    frequencies; ``evaluate=False`` returns only a cached grid's values
    (None when this grid is not the one kept).
    """
    omega = np.asarray(omega, dtype=float)
    lo, hi = CACHE_POINTS
    use_cache = lo <= omega.size <= hi
    if use_cache:
        hit = system.cache.get("frf-direction-entries")
        key = omega.tobytes()
        if hit is not None and hit[0] == key:
            return hit[1]
    if not evaluate:
        return None
    out = _entries_in_blocks(system, omega, BLOCK)
    if use_cache:
        system.cache["frf-direction-entries"] = (key, out)
    return out


def _direct_xy(system: System, omega: np.ndarray, in_idx, out_idx) -> "np.ndarray | None":
    """The direct solve of a model whose every link is diagonal in (x, y) at these frequencies; else None."""
    pos = _xy_nodes(system)
    if pos is None:
        return None
    nf = omega.size
    if len(pos) == 2:
        kernel = compiled.law_kernels(COMPILED_WORK * nf)
        # also on a kept grid: the compiled solve gives the same bits whether or not the grid was seen before
        if kernel is not None:
            X = _compiled_pair(
                kernel, system, omega, pos, in_idx, out_idx, cache_points=CACHE_POINTS, block=COMPILED_BLOCK
            )
            if X is not None:
                return X
        plan = _pair_plan(system, pos)
        if plan is not None:
            X = _pair_direct(
                system,
                plan,
                omega,
                in_idx,
                out_idx,
                cache_points=CACHE_POINTS,
                block=BLOCK,
                memo_points=MEMO_POINTS,
            )
            if X is not None:
                return X
    X = np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    if nf > CACHE_POINTS[1]:
        for a in range(0, nf, BLOCK):
            ent = _entries(system, omega[a : a + BLOCK])
            if ent is None:
                return None
            _solve(ent, len(pos), in_idx, out_idx, X[a : a + BLOCK], slice(None))
        return X
    ent = direction_entries(system, omega)
    if ent is None:
        return None
    if nf <= BLOCK:
        _solve(ent, len(pos), in_idx, out_idx, X, slice(None))
        return X
    for a in range(0, nf, BLOCK):
        _solve(ent, len(pos), in_idx, out_idx, X[a : a + BLOCK], slice(a, a + BLOCK))
    return X


def _solve(ent: _Entries, nn, in_idx, out_idx, X, part: slice):
    """Fill X (nf, nout, nin) from the per-direction entries of D (their frequencies ``part``).

    Only the directions of the asked DOFs are assembled, and for two free
    nodes only the asked entries of the closed-form inverse are formed.
    """
    for axis in (0, 1):
        cols = [c for c, j in enumerate(in_idx) if j % 2 == axis]
        rows = [r for r, j in enumerate(out_idx) if j % 2 == axis]
        if not cols or not rows:
            continue
        Z = ent.axis(axis)[0]
        if part != slice(None):
            Z = {k: v[part] for k, v in Z.items()}
        nf = X.shape[0]
        if nn == 2:
            wanted = {(out_idx[r] // 2, in_idx[col] // 2) for r in rows for col in cols}
            E = {key: Z[key] if key in Z else np.zeros(nf, dtype=complex) for key in ((0, 0), (0, 1), (1, 0), (1, 1))}
            # one formula whatever else is asked: an entry has the same bits alone or with others
            inv = _inverse_2x2(E, sorted(wanted))
            for r in rows:
                for col in cols:
                    X[:, r, col] = inv[(out_idx[r] // 2, in_idx[col] // 2)]
        else:
            Dn = np.zeros((nf, nn, nn), dtype=complex)
            for (p, q), z in Z.items():
                Dn[:, p, q] = z
            X[:, np.array(rows)[:, None], np.array(cols)[None, :]] = dense_direct(
                Dn, [in_idx[col] // 2 for col in cols], [out_idx[r] // 2 for r in rows]
            )
