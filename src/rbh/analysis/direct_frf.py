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
"""

from __future__ import annotations

import numpy as np

from ..system import System, coupled_groups, dof_names

__all__ = ["BLOCK", "CACHE_POINTS", "direct", "direction_entries"]

#: Grids with this many points (inclusive range) keep their link values on the system.
CACHE_POINTS = (64, 262_144)

#: Frequencies per block of an uncached grid.
BLOCK = 16_384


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

    1/det is formed in real arithmetic (conj(det) / |det|^2): a complex division costs several real ones.
    """
    a, b, c, d = E[(0, 0)], E[(0, 1)], E[(1, 0)], E[(1, 1)]
    det = a * d
    det -= b * c
    dr, di = det.real, det.imag
    abs2 = dr * dr
    abs2 += di * di
    inv = np.empty(det.shape, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(dr, abs2, out=inv.real)
        np.divide(di, abs2, out=inv.imag)
    np.negative(inv.imag, out=inv.imag)
    num = {(0, 0): d, (1, 1): a, (0, 1): b, (1, 0): c}
    out = {}
    singular = abs2 == 0
    for key in wanted:
        h = num[key] * inv
        if key[0] != key[1]:
            np.negative(h, out=h)
        if singular.any():
            h[singular] = np.inf  # an undamped resonance on the grid: unbounded, never NaN
        out[key] = h
    return out


def _xy_nodes(system: System):
    """Free nodes and their positions when the DOFs are (x, y) per free node in order (else None); cached."""
    key = "frf-xy-nodes"
    if key not in system.cache:
        free = [node for node in system.nodes if node not in system.fixed]
        ok = 2 * len(free) == system.n and system.dofs == tuple(d for node in free for d in dof_names(node))
        system.cache[key] = {node: p for p, node in enumerate(free)} if ok else None
    return system.cache[key]


def direction_entries(system: System, omega: np.ndarray, evaluate: bool = True):
    """Per direction (x, y), D's entries {(p, q): (nf,) complex} over free nodes p, q; None if x and y couple.

    Also, per direction, the link values z = k + i omega c (a number or an
    (nf,) array) of the links to the foundation, by link (for the
    transmissibility), keyed by ``id(link)``.  Cached on the system for the
    most recent grid of :data:`CACHE_POINTS` points, evaluated in blocks of
    :data:`BLOCK` frequencies; ``evaluate=False`` returns only a cached
    grid's values (None when this grid is not the one kept).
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
    out = _entries_in_blocks(system, omega)
    if use_cache:
        system.cache["frf-direction-entries"] = (key, out)
    return out


def _entries_in_blocks(system: System, omega: np.ndarray):
    """:func:`_entries` over blocks of :data:`BLOCK` frequencies, joined: a law's temporaries stay bounded
    (the rectangular pad's series makes (nf, terms) complex arrays)."""
    nf = omega.size
    if nf <= BLOCK:
        return _entries(system, omega)
    parts = []
    for a in range(0, nf, BLOCK):
        part = _entries(system, omega[a : a + BLOCK])
        if part is None:
            return None
        parts.append(part)

    def join(values):
        return values[0] if np.ndim(values[0]) == 0 else np.concatenate(values)

    axes = [{key: join([p[0][axis][key] for p in parts]) for key in parts[0][0][axis]} for axis in (0, 1)]
    ground = [{key: join([p[1][axis][key] for p in parts]) for key in parts[0][1][axis]} for axis in (0, 1)]
    return axes, ground


def _entries(system: System, omega: np.ndarray):
    pos = _xy_nodes(system)
    if pos is None:
        return None
    nf = omega.size
    w2 = omega * omega
    links = []
    for link in system.links:
        values = []
        for coef in (link.stiffness, link.damping):
            if coef.is_constant:
                v = coef.constant
                if v[0, 1] != 0 or v[1, 0] != 0:
                    return None  # a cross term couples x and y
                values.append(v)
            else:
                v = coef(omega)
                if np.any(v[:, 0, 1]) or np.any(v[:, 1, 0]):
                    return None
                values.append(v)
        links.append((link, pos.get(link.a), pos.get(link.b), values[0], values[1]))
    axes, ground = [], []
    for axis in (0, 1):
        Z, G = {}, {}

        def add(key, z):
            Z[key] = Z[key] + z if key in Z else z

        for link, a, b, k, c in links:
            z = _z(k, c, omega, axis, nf)
            if a is not None:
                add((a, a), z)
            if b is not None:
                add((b, b), z)
            if a is not None and b is not None:
                add((a, b), -z)
                add((b, a), -z)
            if (a is None) != (b is None):
                G[id(link)] = z  # the system keeps its links alive: ids are stable
        for node, p in pos.items():
            add((p, p), -w2 * system.masses[node])
        for key, z in Z.items():  # every entry a contiguous (nf,) complex array
            if np.ndim(z) == 0:
                Z[key] = np.full(nf, z, dtype=complex)
        axes.append(Z)
        ground.append(G)
    return axes, ground


def _z(k, c, omega, axis, nf):
    """k + i omega c of one direction: complex (nf,) array, or a number when constant and undamped."""
    if k.ndim == 2:
        kz = complex(k[axis, axis])
    else:
        kz = np.ascontiguousarray(k[:, axis, axis])
    if c.ndim == 2:
        cc = complex(c[axis, axis])
        if cc == 0:
            return kz
        z = np.empty(nf, dtype=complex)
        if cc.imag == 0:
            np.multiply(omega, cc.real, out=z.imag)
            z.real = 0.0
        else:
            z[...] = 1j * cc * omega
    else:
        z = 1j * omega * c[:, axis, axis]
    z += kz
    return z


def _direct_xy(system: System, omega: np.ndarray, in_idx, out_idx) -> "np.ndarray | None":
    """The direct solve of a model whose every link is diagonal in (x, y) at these frequencies; else None."""
    pos = _xy_nodes(system)
    if pos is None:
        return None
    nf = omega.size
    X = np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    if nf > CACHE_POINTS[1]:
        for a in range(0, nf, BLOCK):
            ent = _entries(system, omega[a : a + BLOCK])
            if ent is None:
                return None
            _solve(ent[0], len(pos), in_idx, out_idx, X[a : a + BLOCK])
        return X
    ent = direction_entries(system, omega)
    if ent is None:
        return None
    for a in range(0, nf, BLOCK):
        _solve(
            [{k: v[a : a + BLOCK] for k, v in Z.items()} for Z in ent[0]], len(pos), in_idx, out_idx, X[a : a + BLOCK]
        )
    return X


def _solve(axes, nn, in_idx, out_idx, X):
    """Fill X (nf, nout, nin) from the per-direction entries of D."""
    for axis, Z in enumerate(axes):
        cols = [c for c, j in enumerate(in_idx) if j % 2 == axis]
        rows = [r for r, j in enumerate(out_idx) if j % 2 == axis]
        if not cols or not rows:
            continue
        nf = X.shape[0]
        zero = np.zeros(nf, dtype=complex)
        if nn == 2:
            wanted = sorted({(out_idx[r] // 2, in_idx[col] // 2) for r in rows for col in cols})
            inv = _inverse_2x2({key: Z.get(key, zero) for key in ((0, 0), (0, 1), (1, 0), (1, 1))}, wanted)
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
