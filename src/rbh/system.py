"""The assembled planar system: named DOFs, mass matrix, links, loads.

A system is a set of *nodes* (lumped masses moving in the plane, each with
the two DOFs ``x_<node>`` and ``y_<node>``) joined by *links* (2x2 stiffness
and damping between two nodes, or between a node and the foundation).  The
paper's model (eq. 1) has the nodes ``i`` (shaft + inner ring, m_i) and ``o``
(outer ring + housing, m_o), the bearing link ``i``-``o`` (K_b, C_b) and the
support link ``o``-foundation (K_pu, C_pu).  Assembling the links gives the
matrices of eqs. (2)-(5):

.. math::

    M\\ddot q + C(\\omega)\\dot q + K(\\omega) q = F

where K may be complex (hysteretic damping, k(1 + i eta)) and both K and C
may depend on frequency.  A node may be *fixed* (the paper's rigid "without
PU" support): its DOFs are removed and links to it act on the foundation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import math

import numpy as np

from .errors import InputError
from .results import Travels

__all__ = ["Coefficient2x2", "Link", "System", "coupled_groups", "dof_names", "state_matrix"]


class cached_property:
    """A value computed once per instance on first access and kept in its ``__dict__``.

    As :func:`functools.cached_property`, without the lock that Python 3.11's
    version takes on every first access (a fresh System reads several of these
    before its first FRF point, and the instance is immutable: there is
    nothing to guard).
    """

    def __init__(self, func):
        self.func, self.attrname, self.__doc__ = func, func.__name__, func.__doc__

    def __set_name__(self, owner, name):
        self.attrname = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = instance.__dict__[self.attrname] = self.func(instance)
        return value


def state_matrix(m: np.ndarray, K: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A = [[0, I], [-M^-1 K, -M^-1 C]] for a diagonal mass matrix with diagonal ``m``."""
    n = m.size
    A = np.zeros((2 * n, 2 * n), dtype=np.result_type(K, C, float))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -K / m[:, None]
    A[n:, n:] = -C / m[:, None]
    return A


def dof_names(node: str) -> tuple[str, str]:
    """The two DOF names of a node: ``("x_<node>", "y_<node>")``."""
    return (f"x_{node}", f"y_{node}")


class Coefficient2x2:
    """A 2x2 link coefficient (stiffness or damping), constant or K(omega).

    Parameters
    ----------
    constant : array_like (2, 2), optional
        The value when it does not depend on frequency.
    function : callable, optional
        ``function(omega) -> ndarray (nf, 2, 2)`` for ``omega`` in rad/s, an
        array of shape ``(nf,)``.  Must be vectorised.
    description : str
        Where the value comes from (shown in outputs).

    Notes
    -----
    Exactly one of ``constant`` and ``function`` is given.  Values may be
    complex: a complex stiffness k(1 + i eta) is hysteretic damping.
    """

    def __init__(self, constant=None, function: Callable | None = None, description: str = ""):
        if (constant is None) == (function is None):
            raise ValueError("give exactly one of constant and function")
        if constant is not None:
            constant = np.asarray(constant, dtype=complex)
            if constant.shape != (2, 2):
                raise ValueError(f"a 2x2 coefficient needs shape (2, 2), got {constant.shape}")
            if np.all(constant.imag == 0):
                constant = constant.real.astype(float)
        self._constant = constant
        self._function = function
        self.description = description

    @classmethod
    def zero(cls) -> "Coefficient2x2":
        return cls(constant=np.zeros((2, 2)))

    @classmethod
    def diagonal(cls, cx: complex, cy: complex | None = None, description: str = "") -> "Coefficient2x2":
        """Diagonal coefficient ``diag(cx, cy)`` (``cy = cx`` if omitted)."""
        cy = cx if cy is None else cy
        return cls(constant=np.diag([cx, cy]), description=description)

    @classmethod
    def table(cls, f_hz, values, description: str = "") -> "Coefficient2x2":
        """A coefficient tabulated over frequency, interpolated linearly.

        Parameters
        ----------
        f_hz : array_like (nt,)
            Strictly increasing frequencies in Hz.
        values : array_like (nt, 2, 2)
            The coefficient at each frequency.

        Notes
        -----
        Outside the table the end values are held (no extrapolation).
        """
        f_hz = np.asarray(f_hz, dtype=float)
        values = np.asarray(values, dtype=complex)
        if values.shape != (f_hz.size, 2, 2):
            raise ValueError(f"table values need shape ({f_hz.size}, 2, 2), got {values.shape}")
        return cls(function=_Table(2 * np.pi * f_hz, values.reshape(f_hz.size, 4)), description=description)

    def scaled(self, factor, description: str | None = None) -> "Coefficient2x2":
        """This coefficient times ``factor`` (a number)."""
        description = self.description if description is None else description
        if self.is_constant:
            return Coefficient2x2(constant=self.constant * factor, description=description)
        return Coefficient2x2(function=_Scaled(self, factor), description=description)

    @property
    def is_constant(self) -> bool:
        return self._constant is not None

    @property
    def constant(self) -> np.ndarray:
        """The constant value (raises if the coefficient depends on frequency)."""
        if self._constant is None:
            raise ValueError("this coefficient depends on frequency")
        return self._constant

    @property
    def constant_list(self) -> tuple[list, bool]:
        """(the constant value as nested Python lists, whether it is complex), made once per coefficient."""
        found = self.__dict__.get("_constant_list")
        if found is None:
            c = self.constant
            found = self._constant_list = (c.tolist(), c.dtype.kind == "c")
        return found

    def __call__(self, omega) -> np.ndarray:
        """The coefficient at ``omega`` (rad/s): ndarray (nf, 2, 2)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if self._constant is not None:
            return np.broadcast_to(self._constant, (omega.size, 2, 2))
        out = np.asarray(self._function(omega))
        if out.shape != (omega.size, 2, 2):
            raise ValueError(f"coefficient function returned shape {out.shape}, expected ({omega.size}, 2, 2)")
        return out

    def diagonal_values(self, omega):
        """(v_xx, v_yy) at ``omega`` (rad/s, 1-D float array), or None when an off-diagonal entry is non-zero.

        Each value is a number when the coefficient is constant, else an (nf,) complex array (v_yy may be
        the same array as v_xx: an isotropic value is evaluated once).  A coefficient function that knows
        it is diagonal (it has a ``diagonal(omega) -> (v_xx, v_yy)`` method) gives only those two entries;
        any other is evaluated in full and its off-diagonal entries checked.
        """
        if self._constant is not None:
            c = self._constant
            if c[0, 1] != 0 or c[1, 0] != 0:
                return None
            return c[0, 0].item(), c[1, 1].item()
        diagonal = getattr(self._function, "diagonal", None)
        if diagonal is not None:
            found = diagonal(omega)
            if found is not None:
                return found
        v = self(omega)
        if np.any(v[:, 0, 1]) or np.any(v[:, 1, 0]):
            return None
        return np.ascontiguousarray(v[:, 0, 0], dtype=complex), np.ascontiguousarray(v[:, 1, 1], dtype=complex)

    def __add__(self, other: "Coefficient2x2") -> "Coefficient2x2":
        desc = " + ".join(d for d in (self.description, other.description) if d)
        if self.is_constant and other.is_constant:
            return Coefficient2x2(constant=self.constant + other.constant, description=desc)
        return Coefficient2x2(function=_Sum(self, other), description=desc)


# The frequency-dependent coefficients are small callable objects, not closures, so that a System pickles
# (a distributed sweep ships it to other processes) and its state can be written as JSON.
class _Table:
    """Linear interpolation of a tabulated 2x2 coefficient (omega_t in rad/s, flat values (nt, 4))."""

    def __init__(self, omega_t, flat):
        self.omega_t = np.asarray(omega_t, dtype=float)
        self.flat = np.asarray(flat, dtype=complex)

    def __call__(self, omega):
        omega = np.asarray(omega, dtype=float)
        out = np.empty((omega.size, 4), dtype=complex)
        for j in range(4):  # four entries, not one loop per frequency
            out[:, j] = np.interp(omega, self.omega_t, self.flat[:, j].real) + 1j * np.interp(
                omega, self.omega_t, self.flat[:, j].imag
            )
        return out.reshape(omega.size, 2, 2)

    def diagonal(self, omega):
        """(v_xx, v_yy) when the table has no off-diagonal values (else None): two entries interpolated, not four."""
        kind = self.__dict__.get("_diagonal_kind")
        if kind is None:  # derived once from the immutable table: "coupled", "isotropic" or "diagonal"
            flat = self.flat
            kind = "coupled" if np.any(flat[:, 1]) or np.any(flat[:, 2]) else "diagonal"
            if kind == "diagonal" and np.array_equal(flat[:, 0], flat[:, 3]):
                kind = "isotropic"
            self._diagonal_kind = kind
        if kind == "coupled":
            return None
        omega = np.asarray(omega, dtype=float)
        # np.interp of the complex column: its real and imaginary parts with one search of the table
        x = np.interp(omega, self.omega_t, self._columns[0])
        return x, (x if kind == "isotropic" else np.interp(omega, self.omega_t, self._columns[3]))

    @property
    def _columns(self):
        """The table's four entries as contiguous complex columns, made once (the table is immutable)."""
        found = self.__dict__.get("_columns_value")
        if found is None:
            found = self._columns_value = [np.ascontiguousarray(self.flat[:, j]) for j in range(4)]
        return found

    def __getstate__(self):
        # the diagonal kind is derived: pickles and saved states stay the same whether or not it was found
        state = dict(self.__dict__)
        state.pop("_diagonal_kind", None)
        state.pop("_columns_value", None)
        return state


class _Sum:
    """a(omega) + b(omega) of two coefficients."""

    def __init__(self, a, b):
        self.a, self.b = a, b

    def __call__(self, omega):
        return self.a(omega) + self.b(omega)

    def diagonal(self, omega):
        """(v_xx, v_yy) of the sum when both parts are diagonal (else None)."""
        a, b = self.a.diagonal_values(omega), self.b.diagonal_values(omega)
        if a is None or b is None:
            return None
        x = np.asarray(a[0] + b[0], dtype=complex)
        y = x if a[1] is a[0] and b[1] is b[0] else np.asarray(a[1] + b[1], dtype=complex)
        return np.broadcast_to(x, omega.shape).copy() if x.ndim == 0 else x, (
            np.broadcast_to(y, omega.shape).copy() if y.ndim == 0 else y
        )


class _Scaled:
    """factor * coef(omega)."""

    def __init__(self, coef, factor):
        self.coef, self.factor = coef, factor

    def __call__(self, omega):
        return self.coef(omega) * self.factor

    def diagonal(self, omega):
        """(v_xx, v_yy) times the factor when the coefficient is diagonal (else None)."""
        found = self.coef.diagonal_values(omega)
        if found is None:
            return None
        x = np.asarray(found[0] * self.factor, dtype=complex)
        y = x if found[1] is found[0] else np.asarray(found[1] * self.factor, dtype=complex)
        return np.broadcast_to(x, omega.shape).copy() if x.ndim == 0 else x, (
            np.broadcast_to(y, omega.shape).copy() if y.ndim == 0 else y
        )


class _EntryScaled:
    """coef(omega) with its (i, j) entry times factor."""

    def __init__(self, coef, ij, factor):
        self.coef, self.ij, self.factor = coef, tuple(ij), factor

    def __call__(self, omega):
        out = np.array(self.coef(omega), dtype=complex)
        out[:, self.ij[0], self.ij[1]] *= self.factor
        return out


@dataclass(frozen=True)
class Link:
    """A 2x2 spring-damper between two nodes, or a node and the foundation.

    Parameters
    ----------
    name : str
        E.g. ``"bearing"`` or ``"support"``.
    a : str
        First node.
    b : str or None
        Second node; ``None`` is the foundation.
    stiffness, damping : Coefficient2x2
        K (N/m, possibly complex) and C (N s/m) of the link.  The force on
        node ``a`` is ``-K (q_a - q_b) - C (dq_a - dq_b)``.
    info : dict
        Provenance shown in outputs (e.g. the damping law used).
    report : callable, optional
        ``report(deflection (2,), force (2,)) -> dict`` of static checks of the
        component behind the link (e.g. strain and stress of a layer).
    static_deflection : callable, optional
        The nonlinear static law of a component whose ``stiffness`` is a
        tangent (linearised) one, e.g. Hertz contacts:
        ``static_deflection(force (2,)) -> (deflection (2,), compliance (2, 2))``,
        the relative deflection q_a - q_b (m) at which the link carries
        ``force`` (N; ``K (q_a - q_b)`` for a linear link) and its derivative
        d deflection / d force (m/N).  The static analysis solves the
        equilibrium with it (the secant, not the tangent, stiffness); the
        dynamics use ``stiffness``.  ``None``: the link is linear.
    """

    name: str
    a: str
    b: str | None
    stiffness: Coefficient2x2
    damping: Coefficient2x2 = field(default_factory=Coefficient2x2.zero)
    info: Mapping[str, object] = field(default_factory=dict)
    report: Callable | None = None
    static_deflection: Callable | None = None

    @property
    def is_constant(self) -> bool:
        return self.stiffness.is_constant and self.damping.is_constant


#: attributes a System derives and caches; not part of its state (rebuilt where a pickled system lands)
# cached on the instance, not state
_DERIVED = ("_constant_mck", "constant_lists", "cache", "dofs", "all_dofs", "is_constant", "_dof_index")


@dataclass(frozen=True)
class System(Travels):
    """The assembled linear system.

    Parameters
    ----------
    masses : dict
        Node name -> mass in kg (the same in x and y).
    links : sequence of Link
    fixed : tuple of str
        Nodes held at zero displacement (removed from the DOFs; links to them
        act on the foundation).
    static_load : dict
        DOF name -> static force in N (the paper's Q).
    info : dict
        Provenance of the model (shown in outputs).
    """

    masses: Mapping[str, float]
    links: Sequence[Link]
    fixed: tuple[str, ...] = ()
    static_load: Mapping[str, float] = field(default_factory=dict)
    info: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        for node, m in self.masses.items():
            if not (math.isfinite(m) and m > 0):  # math: one Python number (np.isfinite costs ~1 us a call)
                raise InputError(f"masses.m_{node}", m, "a mass > 0 in kg")
        known = self.masses
        for link in self.links:
            a, b = link.a, link.b
            if (a is not None and a not in known) or (b is not None and b not in known):
                node = a if a is not None and a not in known else b
                raise ValueError(f"link {link.name!r} names unknown node {node!r}")
        for node in self.fixed:
            if node not in known:
                raise ValueError(f"fixed node {node!r} is not a node")
        for dof in self.static_load:
            # the DOF names are "x_<node>" and "y_<node>" of every node (all_dofs, not built for this)
            if not (isinstance(dof, str) and dof[:2] in ("x_", "y_") and dof[2:] in known):
                node = dof.split("_", 1)[-1]
                raise InputError("load.node", node, "a node of the model, one of " + ", ".join(self.nodes))

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in _DERIVED}

    # ----- DOFs -----------------------------------------------------------
    @property
    def nodes(self) -> tuple[str, ...]:
        return tuple(self.masses)

    @cached_property
    def all_dofs(self) -> tuple[str, ...]:
        """Every DOF name, including those of fixed nodes."""
        return tuple(d for node in self.nodes for d in dof_names(node))

    @cached_property
    def dofs(self) -> tuple[str, ...]:
        """The active (free) DOF names, in matrix order."""
        fixed = self.fixed
        return tuple(d for node in self.masses if node not in fixed for d in (f"x_{node}", f"y_{node}"))

    @property
    def n(self) -> int:
        return len(self.dofs)

    def _all_index(self, dof: str, what: str) -> int:
        if dof not in self.all_dofs:
            raise InputError(what, dof, f"a DOF name, one of {', '.join(self.all_dofs)}")
        return self.all_dofs.index(dof)

    @cached_property
    def _dof_index(self) -> dict:
        """Active DOF name -> matrix index."""
        return {d: i for i, d in enumerate(self.dofs)}

    def index(self, dof: str, what: str = "dof") -> int:
        """Matrix index of an active DOF; a clear error for unknown or fixed DOFs."""
        found = self._dof_index.get(dof) if isinstance(dof, str) else None
        if found is not None:
            return found
        self._all_index(dof, what)
        if dof not in self.dofs:
            node = dof.split("_", 1)[1]
            raise InputError(
                what, dof, f"a free DOF (node {node!r} is fixed to the foundation: {', '.join(self.dofs)} are free)"
            )
        return self.dofs.index(dof)

    def _node_slice(self, node: str | None) -> slice | None:
        """Slice of a node's DOFs in the active matrices (None for ground/fixed)."""
        if node is None or node in self.fixed:
            return None
        i = self.dofs.index(f"x_{node}")
        return slice(i, i + 2)

    # ----- matrices -------------------------------------------------------
    @property
    def M(self) -> np.ndarray:
        """Mass matrix (n, n) in kg."""
        masses = self.masses
        return np.diag([float(masses[d[2:]]) for d in self.dofs])  # a DOF name is "x_<node>" or "y_<node>"

    @cached_property
    def is_constant(self) -> bool:
        """True when no coefficient depends on frequency (asked by every analysis: cached, the system is immutable)."""
        return all(link.is_constant for link in self.links)

    def _assemble(self, which: str, omega) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.zeros((omega.size, self.n, self.n), dtype=complex)
        for link in self.links:
            k = getattr(link, which)(omega)
            sa, sb = self._node_slice(link.a), self._node_slice(link.b)
            if sa is not None:
                out[:, sa, sa] += k
            if sb is not None:
                out[:, sb, sb] += k
            if sa is not None and sb is not None:
                out[:, sa, sb] -= k
                out[:, sb, sa] -= k
        return out

    def K(self, omega=0.0) -> np.ndarray:
        """Stiffness (nf, n, n) at ``omega`` (rad/s); complex for hysteretic damping."""
        return self._assemble("stiffness", omega)

    def C(self, omega=0.0) -> np.ndarray:
        """Viscous damping (nf, n, n) at ``omega`` (rad/s)."""
        return self._assemble("damping", omega)

    def constant_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of a frequency-independent system; K may be complex (read-only arrays)."""
        if not self.is_constant:
            raise ValueError("the system has frequency-dependent coefficients")
        return self._constant_mck

    @cached_property
    def constant_lists(self) -> tuple[list, list, list]:
        """(diag M, C, K) of a frequency-independent system as Python lists (floats, or complex where a link is).

        For the small-matrix set-up of the analyses (a few DOFs: each array call costs more than the arithmetic).
        """
        if not self.is_constant:
            raise ValueError("the system has frequency-dependent coefficients")
        # a System is immutable: assemble once, from the links' constant 2x2 blocks (as _assemble does), in
        # Python numbers: a 4-DOF model is a few dozen scalar additions, where array slices cost a call each
        dofs = self.dofs
        n = len(dofs)
        masses = self.masses
        m = [float(masses[d[2:]]) for d in dofs]  # a DOF name is "x_<node>" or "y_<node>"
        start = {dofs[i][2:]: i for i in range(0, n, 2)}  # a node's DOFs are x then y
        blocks = [(link, link.stiffness.constant_list, link.damping.constant_list) for link in self.links]
        # complex only where a link is: Coefficient2x2 stores a constant without imaginary part as float;
        # each matrix is then all float or all complex (its zeros 0j), which the analyses read off K[0][0]
        k_complex = c_complex = False
        for _, (_, kc), (_, cc) in blocks:
            k_complex, c_complex = k_complex or kc, c_complex or cc
        zero = 0j if k_complex else 0.0
        K = [[zero] * n for _ in range(n)]
        zero = 0j if c_complex else 0.0
        C = [[zero] * n for _ in range(n)]
        for link, (k_const, _), (c_const, _) in blocks:
            a = None if link.a is None else start.get(link.a)
            b = None if link.b is None else start.get(link.b)
            for out, ((v00, v01), (v10, v11)) in ((K, k_const), (C, c_const)):
                # the 2x2 block unrolled; its x-y terms only where there are any (adding 0 changes nothing)
                cross = bool(v01 or v10)
                if a is not None:
                    r0, r1 = out[a], out[a + 1]
                    r0[a] += v00
                    r1[a + 1] += v11
                    if cross:
                        r0[a + 1] += v01
                        r1[a] += v10
                if b is not None:
                    r0, r1 = out[b], out[b + 1]
                    r0[b] += v00
                    r1[b + 1] += v11
                    if cross:
                        r0[b + 1] += v01
                        r1[b] += v10
                    if a is not None:
                        r0[a] -= v00
                        r1[a + 1] -= v11
                        if cross:
                            r0[a + 1] -= v01
                            r1[a] -= v10
                        r0, r1 = out[a], out[a + 1]
                        r0[b] -= v00
                        r1[b + 1] -= v11
                        if cross:
                            r0[b + 1] -= v01
                            r1[b] -= v10
        # complex parts that cancel in the sum leave a real matrix (as the links' own constants are stored)
        if k_complex and not any(v.imag for row in K for v in row):
            K = [[v.real for v in row] for row in K]
        if c_complex and not any(v.imag for row in C for v in row):
            C = [[v.real for v in row] for row in C]
        return m, C, K

    @cached_property
    def _constant_mck(self):
        m, C, K = self.constant_lists
        n = len(m)
        out = (np.diag(m).reshape(n, n), np.array(C).reshape(n, n), np.array(K).reshape(n, n))
        for a in out:
            a.flags.writeable = False
        return out

    @cached_property
    def cache(self) -> dict:
        """Per-system store for derived data (e.g. modal expansions of the FRF); the system is immutable."""
        return {}

    def components(self) -> list[list[int]]:
        """Groups of active DOF indices coupled through M, C or K (e.g. x and y of an isotropic model).

        The coupling pattern is taken at 0 Hz and at 1 kHz, so that a
        frequency-dependent cross term counts wherever it is non-zero there.
        """
        w = np.array([0.0, 2 * np.pi * 1000.0])
        pattern = (np.abs(self.K(w)) + np.abs(self.C(w))).sum(axis=0) + np.abs(self.M)
        return coupled_groups(pattern)

    def dynamic_stiffness(self, omega) -> np.ndarray:
        """D(omega) = K(omega) + i omega C(omega) - omega^2 M, shape (nf, n, n)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        w = omega[:, None, None]
        return self.K(omega) + 1j * w * self.C(omega) - w**2 * self.M

    def state_matrix(self, K: np.ndarray, C: np.ndarray) -> np.ndarray:
        """First-order form x = [q, dq/dt]: dx/dt = A x + [0; M^-1 F] (the paper's state space)."""
        return state_matrix(np.diag(self.M), K, C)

    def static_force(self) -> np.ndarray:
        """Static load vector (n,) on the active DOFs, in N (loads on fixed DOFs go to the foundation)."""
        f = np.zeros(self.n)
        for dof, value in self.static_load.items():
            if dof in self.dofs:
                f[self.dofs.index(dof)] += value
        return f

    def ground_links(self) -> list[tuple[Link, str]]:
        """Links that act on the foundation, with the free node they connect.

        A link to ``None`` or to a fixed node transmits its force to the
        foundation.
        """
        out = []
        for link in self.links:
            a_free = link.a not in self.fixed
            b_free = link.b is not None and link.b not in self.fixed
            if a_free and not b_free:
                out.append((link, link.a))
            elif b_free and not a_free:
                out.append((link, link.b))
        return out

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)


def coupled_groups(pattern) -> list[list[int]]:
    """Groups of indices coupled through the non-zero entries of a square ``pattern`` (connected components).

    ``pattern[j, k]`` or ``pattern[k, j]`` non-zero couples j and k; groups are ordered by their first index.
    ``pattern`` is an array or nested lists.
    """
    if isinstance(pattern, list):  # nested lists (a few DOFs): no array calls at all
        n = len(pattern)
        linked = [[bool(pattern[j][k] or pattern[k][j]) for k in range(n)] for j in range(n)]
    else:
        pattern = np.asarray(pattern) != 0
        linked = (pattern | pattern.T).tolist()  # Python lists: a small graph is walked faster than with arrays
    n = len(linked)
    seen, groups = [False] * n, []
    for start in range(n):
        if seen[start]:
            continue
        stack, group = [start], []
        seen[start] = True
        while stack:
            j = stack.pop()
            group.append(j)
            for k, on in enumerate(linked[j]):
                if on and not seen[k]:
                    seen[k] = True
                    stack.append(k)
        groups.append(sorted(group))
    return groups
