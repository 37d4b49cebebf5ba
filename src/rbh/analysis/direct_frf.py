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
(:func:`_pair_plan`, :func:`_pair_direct`): the constant links' stiffness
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
solve in :mod:`rbh.analysis._numba_laws` (not kept on the system).
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from ..system import System, coupled_groups, dof_names
from . import compiled

__all__ = ["BLOCK", "CACHE_POINTS", "COMPILED_WORK", "direct", "direction_entries"]

#: Grids with this many points (inclusive range) keep their link values on the system.
CACHE_POINTS = (64, 262_144)

#: Frequencies per block of an uncached grid.
BLOCK = 16_384

#: Work per frequency of the compiled law + 2x2 solve, in the units of :data:`rbh.analysis.compiled.THRESHOLD`
#: (a one-pair FRF of the paper model counts 8 per point; the law and the solve are several times that).
COMPILED_WORK = 8

#: Grids up to this many points keep D's entries with their link values (:func:`_pair_block`).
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


def _xy_nodes(system: System):
    """Free nodes and their positions when the DOFs are (x, y) per free node in order (else None); cached."""
    key = "frf-xy-nodes"
    cache = system.cache
    if key not in cache:
        fixed = system.fixed
        free = [node for node in system.masses if node not in fixed]
        if type(system).dofs is System.dofs:
            ok = True  # System.dofs is (x_<node>, y_<node>) per free node in order, by its definition
        else:
            ok = 2 * len(free) == system.n and system.dofs == tuple(d for node in free for d in dof_names(node))
        cache[key] = {node: p for p, node in enumerate(free)} if ok else None
    return cache[key]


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
    pos = _xy_nodes(system)
    if pos is None:
        return None
    parts = []
    for a in range(0, nf, BLOCK):
        part = _link_values(system, omega[a : a + BLOCK], pos)
        if part is None:
            return None
        parts.append(part)

    def join(values):
        return values[0] if np.ndim(values[0]) == 0 else np.concatenate(values)

    joined = []
    for j, (link, a, b, _) in enumerate(parts[0]):
        zx = join([p[j][3][0] for p in parts])
        shared = all(p[j][3][1] is p[j][3][0] for p in parts)
        zy = zx if shared else join([p[j][3][1] for p in parts])
        joined.append((link, a, b, (zx, zy)))
    return _Entries(system, omega, pos, joined)


def _entries(system: System, omega: np.ndarray):
    pos = _xy_nodes(system)
    if pos is None:
        return None
    values = _link_values(system, omega, pos)
    return None if values is None else _Entries(system, omega, pos, values)


def _link_values(system: System, omega: np.ndarray, pos):
    """[(link, node a, node b, (z_x, z_y))] of every link, z = k + i omega c; None when a link couples x and y.

    Each coefficient is evaluated once over the frequencies (its diagonal
    only, :meth:`~rbh.system.Coefficient2x2.diagonal_values`); a direction's
    value is the other's object when they are equal (an isotropic layer, a
    bearing with k_x = k_y), so that it is worked on once.
    """
    out = []
    for link in system.links:
        k = link.stiffness.diagonal_values(omega)
        if k is None:
            return None  # a cross term couples x and y
        c = link.damping.diagonal_values(omega)
        if c is None:
            return None
        zx = _z(k[0], c[0], omega)
        if _same(k[0], k[1]) and _same(c[0], c[1]):
            zy = zx
        else:
            zy = _z(k[1], c[1], omega)
        out.append((link, pos.get(link.a), pos.get(link.b), (zx, zy)))
    return out


def _same(u, v) -> bool:
    """u and v are the same array, or equal numbers."""
    if u is v:
        return True
    return not isinstance(u, np.ndarray) and not isinstance(v, np.ndarray) and u == v


def _z(k, c, omega):
    """k + i omega c of one direction: complex (nf,) array, or a number when constant and undamped.

    ``k`` and ``c`` are numbers or (nf,) arrays; an array ``k`` is never written to (it may be returned).
    """
    if not isinstance(c, np.ndarray):
        cc = complex(c)
        if cc == 0:
            return k
        z = np.empty(omega.size, dtype=complex)
        if cc.imag == 0:
            np.multiply(omega, cc.real, out=z.imag)
            if not isinstance(k, np.ndarray):
                # a constant k: its real part written, its imaginary part added (no complex pass)
                kc = complex(k)
                z.real = kc.real
                if kc.imag != 0:
                    z.imag += kc.imag
                return z
            z.real = 0.0
        else:
            z[...] = 1j * cc * omega
    else:
        z = 1j * omega * c
    z += k
    return z


def _alive(ref) -> System:
    """The system behind a weak reference of its cached entries (only its cache holds them)."""
    found = ref()
    if found is None:
        raise RuntimeError("the system of these FRF entries no longer exists")
    return found


class _Entries:
    """The entries of D per direction over one grid, assembled from the link values on first use.

    ``entries[0][axis]``: {(p, q): (nf,) complex} of direction ``axis``;
    ``entries[1][axis]``: {id(link): z} of its links to the foundation.
    """

    __slots__ = ("_system", "_omega", "_pos", "_values", "_done")

    def __init__(self, system, omega, pos, values):
        # weakly: these are kept in the system's cache, and a strong reference would make a cycle
        self._system, self._omega, self._pos, self._values = weakref.ref(system), omega, pos, values
        self._done = [None, None]

    def axis(self, axis: int):
        """(entries of D, foundation link values) of direction ``axis``, assembled once."""
        found = self._done[axis]
        if found is None:
            found = self._done[axis] = self._assemble(axis)
        return found

    def _assemble(self, axis):
        omega, nf = self._omega, self._omega.size
        Z, G = {}, {}
        own = set()  # entries that are arrays made here (sums), safe to work on in place

        def add(key, z):
            if key not in Z:
                Z[key] = z  # a link's value itself: never written to
            elif key in own:
                Z[key] += z
            else:
                Z[key] = Z[key] + z
                if isinstance(Z[key], np.ndarray) and Z[key].dtype.kind == "c":
                    own.add(key)

        for link, a, b, zs in self._values:
            z = zs[axis]
            if a is not None:
                add((a, a), z)
            if b is not None:
                add((b, b), z)
            if a is not None and b is not None:
                m = -z  # one array for both entries: the entries are only read
                add((a, b), m)
                add((b, a), m)
            if (a is None) != (b is None):
                G[id(link)] = z  # the system keeps its links alive: ids are stable
        w2 = omega * omega
        masses = _alive(self._system).masses
        for node, p in self._pos.items():
            key = (p, p)
            w2m = w2 * masses[node]
            if key in own:
                Z[key] -= w2m
            else:
                # z - w^2 m (a new array: a link's values are never written to)
                Z[key] = Z[key] - w2m if key in Z else -w2m
        for key, z in Z.items():  # every entry a contiguous (nf,) complex array
            if not isinstance(z, np.ndarray):
                Z[key] = np.full(nf, z, dtype=complex)
            elif z.dtype.kind != "c":
                Z[key] = z.astype(complex)
        return Z, G

    def __getitem__(self, i):
        if i not in (0, 1):
            raise IndexError(i)
        return _Side(self, i)

    def __len__(self):
        return 2

    def __iter__(self):
        return iter((_Side(self, 0), _Side(self, 1)))


class _Side:
    """``entries[0]`` (D's entries) or ``entries[1]`` (foundation link values), indexed by direction."""

    __slots__ = ("_entries", "_i")

    def __init__(self, entries, i):
        self._entries, self._i = entries, i

    def __getitem__(self, axis):
        if axis not in (0, 1):
            raise IndexError(axis)
        return self._entries.axis(axis)[self._i]

    def __len__(self):
        return 2

    def __iter__(self):
        return iter((self[0], self[1]))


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
            X = _compiled_pair(kernel, system, omega, pos, in_idx, out_idx)
            if X is not None:
                return X
        plan = _pair_plan(system, pos)
        if plan is not None:
            X = _pair_direct(system, plan, omega, in_idx, out_idx)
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


def _compiled_pair(kernel, system: System, omega: np.ndarray, pos, in_idx, out_idx) -> "np.ndarray | None":
    """The direct solve by the compiled law kernel (:mod:`rbh.analysis._numba_laws`), or None where it does
    not apply: two free nodes, constant diagonal links but one, a shear pad or thin-layer bushing of a
    fractional Zener material without damping coefficient."""
    from ..material_laws import FractionalZener, _fractional_power

    # the constant links' parts of D from the two-node plan (Python numbers, made once per system)
    plan = _pair_plan(system, pos)
    if plan is None or len(plan.varying) != 1:
        return None  # the usual refusal first: x and y coupled, no or a second frequency-dependent link
    link = plan.varying[0]
    spec = getattr(link.stiffness._function, "law_kernel", None)
    if spec is None or link.damping._constant is None:
        return None  # a table, a sum, a frequency-dependent damping
    if any(v for row in link.damping.constant_list[0] for v in row):
        return None
    spec = spec()
    if spec is None:
        return None
    geometry, geo, m = spec
    if type(m) is not FractionalZener:
        return None
    geo = np.array(geo, dtype=float)
    nf = omega.size
    w = np.ascontiguousarray(omega, dtype=float)
    X = np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    plans = []
    for axis in (0, 1):
        cols = [c for c, j in enumerate(in_idx) if j % 2 == axis]
        rows = [r for r, j in enumerate(out_idx) if j % 2 == axis]
        if not cols or not rows:
            continue
        # D's entries: the plan keeps the off-diagonal ones negated (e = 1, 2); the layer enters where its
        # index is among an entry's terms
        kappa, gamma, mu, sign = [], [], [], []
        for e, (k, c, m_e, terms) in enumerate(plan.specs[axis]):
            sg = 1.0 if e in (0, 3) else -1.0
            kappa.append(sg * k)
            gamma.append(sg * c)
            mu.append(m_e)
            sign.append(sg * len(terms))
        pairs = [(r, col, _KEYS.index((out_idx[r] // 2, in_idx[col] // 2))) for r in rows for col in cols]
        wanted = sorted({e for _, _, e in pairs})
        column = {e: j for j, e in enumerate(wanted)}
        kg, ms = np.array([kappa, gamma]), np.array([mu, sign])  # rows of C arrays: contiguous, as the kernel wants
        consts = (kg[0], kg[1], ms[0], ms[1], np.array(wanted, dtype=np.int64))
        plans.append((consts, [(r, col, column[e]) for r, col, e in pairs]))
    # r = (omega tau)^alpha by numpy's vectorised square roots, or log and exp (as
    # FractionalZener.shear_modulus), the rest compiled
    r = np.abs(w)
    r *= m.tau * 10.0 ** m.log10_shift()
    r = _fractional_power(r, m.alpha)
    law = np.array([m.E_0, m.E_inf, math.cos(0.5 * math.pi * m.alpha), math.sin(0.5 * math.pi * m.alpha)])
    elastic, nu_or_k = (0, float(m.nu)) if m.nu is not None else (1, float(m.bulk_modulus))
    nb = min(nf, COMPILED_BLOCK)
    G, GK, mu2, y = np.empty((4, nb), dtype=complex)  # contiguous rows
    keep = CACHE_POINTS[0] <= nf <= CACHE_POINTS[1] and bool(plans)
    z = np.empty(nf if keep else nb, dtype=complex)  # the layer's k*: kept with the grid's entries
    direct_out = nb == nf and len(plans) == 1 and X.shape[1:] == (1, 1)  # one pair: written straight into X
    outs = [X.reshape(nf, 1) if direct_out else np.empty((nb, plan[0][4].size), dtype=complex) for plan in plans]
    for a in range(0, nf, nb):
        n = min(nb, nf - a)
        if not kernel.moduli_mu(r[a : a + n], law, elastic, nu_or_k, geometry, geo, G, GK, mu2, y):
            return None  # an argument outside the compiled formulas: the numpy path
        for ((kappa, gamma, mu, sign, wanted), pairs), out in zip(plans, outs, strict=True):
            zs = z[a : a + n] if keep else z[:n]
            kernel.layer_pair(
                w[a : a + n], geometry, geo, G[:n], GK[:n], mu2[:n], y[:n], zs, kappa, gamma, mu, sign, wanted, out
            )
            if not direct_out:
                for rr, col, j in pairs:
                    X[a : a + n, rr, col] = out[:n, j]
    if keep:
        # as the numpy path: the grid's link values kept, so that another output, kind or a transmissibility
        # on this grid does not evaluate the law again
        # (the constant links' values are made when the entries are first read: most calls never do)
        values = [(lk, pos.get(lk.a), pos.get(lk.b), (z, z) if lk is link else None) for lk in system.links]
        system.cache["frf-direction-entries"] = (w.tobytes(), _LateEntries(system, w, pos, values))
    return X


class _LateEntries:
    """:class:`_Entries` of a grid solved by a two-node solve (the compiled kernel or :func:`_pair_direct`):
    the layer's values kept, the constant links' values (``None`` in ``values``) made on first use.

    ``values`` holds per link (link, node a, node b, zs): zs the values (z_x, z_y), None for a constant link,
    or the link's index in the kept blocks ``parts`` [(start, stop, [(z_x, z_y) per link], {direction: D's
    entries})], joined on first use.
    """

    __slots__ = ("_system", "_omega", "_pos", "_values", "_entries", "parts")

    def __init__(self, system, omega, pos, values, parts=None):
        # weakly: these are kept in the system's cache, and a strong reference would make a cycle
        self._system, self._omega, self._pos, self._values = weakref.ref(system), omega, pos, values
        self._entries = None
        self.parts = parts

    def _made(self) -> _Entries:
        if self._entries is None:
            w, values = self._omega, []
            for lk, a, b, zs in self._values:
                if zs is None:
                    k, c = lk.stiffness.diagonal_values(w), lk.damping.diagonal_values(w)
                    zx = _z(k[0], c[0], w)
                    zs = (zx, zx if _same(k[0], k[1]) and _same(c[0], c[1]) else _z(k[1], c[1], w))
                elif isinstance(zs, int):
                    zs = _joined([p[2][zs] for p in self.parts])
                values.append((lk, a, b, zs))
            self._entries = _Entries(_alive(self._system), w, self._pos, values)
        return self._entries

    def axis(self, axis: int):
        return self._made().axis(axis)

    def __getitem__(self, i):
        return self._made()[i]

    def __len__(self):
        return 2

    def __iter__(self):
        return iter(self._made())


def _joined(blocks):
    """(z_x, z_y) of one link over the whole grid from its values per block (z_y is z_x where it was in each)."""
    if len(blocks) == 1:
        return blocks[0]

    def join(values):
        return values[0] if np.ndim(values[0]) == 0 else np.concatenate(values)

    zx = join([zs[0] for zs in blocks])
    return zx, (zx if all(zs[1] is zs[0] for zs in blocks) else join([zs[1] for zs in blocks]))


# --------------------------------------------------------------------------- two free nodes: the planned solve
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


def _pair_direct(system: System, plan: _PairPlan, omega: np.ndarray, in_idx, out_idx) -> "np.ndarray | None":
    """The direct solve of two free nodes by the plan, block by block; None when a link couples x and y.

    The frequency-dependent links' values of a kept grid (:data:`CACHE_POINTS`) are kept on the system per
    block (another output, kind or a transmissibility on the same grid does not evaluate the law again, and
    solves from the same arrays: the same bits as the first call).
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
    lo, hi = CACHE_POINTS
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
            for a in range(0, nf, BLOCK):
                if _pair_values(plan.varying, w_all[a : a + BLOCK]) is None:
                    return None
        return np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    single = len(axes) == 1 and len(axes[0][1]) == 1 and len(in_idx) == len(out_idx) == 1 and nf <= BLOCK
    X = None if single else np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    made = parts is None
    if made:
        parts = []
    blocks = parts if not made else ((a, min(nf, a + BLOCK), None, None) for a in range(0, nf, BLOCK))
    for a, b, zs, memo in blocks:
        w = w_all if b - a == nf else w_all[a:b]
        if zs is None:
            zs = _pair_values(plan.varying, w)
            if zs is None:
                return None
            if keep:
                # D's entries kept too where the grid is one block (a long grid would hold three more arrays per
                # block of fresh memory: its first call pays the page faults, measured ~10 % at 200 000 points)
                memo = {} if nf <= MEMO_POINTS else None
                parts.append((a, b, zs, memo))
        h = _pair_block(plan, w, zs, axes, X, a, single, memo)
        if single:
            X = h.reshape(nf, 1, 1)
    if keep and made:
        system.cache["frf-direction-entries"] = (key, _LateEntries(system, w_all, plan.pos, plan.values, parts))
    return X
