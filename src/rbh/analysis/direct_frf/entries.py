"""Per direction (x, y), the links' values z = k + i omega c and D's entries over free nodes.

For a model whose every link is diagonal in (x, y) (eqs. (2)-(5) in the
frequency domain): each coefficient is evaluated once per frequency, its
diagonal only, and a direction's entries of D are assembled from the link
values on first use.  The objects here are what
:func:`rbh.analysis.direct_frf.direction_entries` returns and keeps on the
system for a kept grid.
"""

from __future__ import annotations

import weakref

import numpy as np

from ...system import System, dof_names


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


def _entries_in_blocks(system: System, omega: np.ndarray, block: int):
    """:func:`_entries` over blocks of ``block`` frequencies, joined: a law's temporaries stay bounded
    (the rectangular pad's series makes (nf, terms) complex arrays)."""
    nf = omega.size
    if nf <= block:
        return _entries(system, omega)
    pos = _xy_nodes(system)
    if pos is None:
        return None
    parts = []
    for a in range(0, nf, block):
        part = _link_values(system, omega[a : a + block], pos)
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


def alive(ref) -> System:
    """The system behind a weak reference held by something in its own cache (an FRF plan, its entries)."""
    found = ref()
    if found is None:
        raise RuntimeError("the system of this FRF plan no longer exists")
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
        masses = alive(self._system).masses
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
            self._entries = _Entries(alive(self._system), w, self._pos, values)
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
