"""Equations of motion from the Lagrangian (paper eqs. 2-5), derived symbolically with sympy.

The derivation is built from the same description the numeric assembly uses
(:class:`rbh.system.System`: nodes with masses, links with 2x2 stiffness and
damping, fixed nodes, the static load), so that the symbolic matrices can
be checked against :attr:`System.M`, :meth:`System.K` and :meth:`System.C`.

For the generalized coordinates q (the ``x_<node>, y_<node>`` of the free
nodes, eq. 1):

* kinetic energy (eq. 2): T = 1/2 sum_nodes m_n (dx_n^2 + dy_n^2);
* potential energy (eq. 3): Pi = 1/2 sum_links Delta_l^T K_l^s Delta_l;
* Rayleigh dissipation (eq. 4): R = 1/2 sum_links dDelta_l^T C_l^s dDelta_l;
* Lagrange's equations (eq. 5):
  d/dt(dT/d(dq_k)) - dT/dq_k + dR/d(dq_k) + dPi/dq_k = Q_k,

with Delta_l = q_a - q_b the relative displacement across link l (q_b = 0
for the foundation or a fixed node).  A quadratic form only sees the
symmetric part K^s = (K + K^T)/2 of a link matrix; the skew part
K^a = (K - K^T)/2 (cross-coupled stiffness k_xy != k_yx, e.g. of a fluid-film
or loaded rolling bearing) is a circulatory, non-conservative force and
enters Q_k as -(dDelta_l/dq_k)^T (K^a Delta_l + C^a dDelta_l), the
generalized force of its virtual work.  Q_k also holds the static load Q
(magnitude Q at angle alpha on its node) and an excitation f_k(t).

The matrices follow by differentiation of the assembled equations: M by
the accelerations, C by the velocities, K by the displacements; F = Q^ext.
A linearity check (the equations minus M q'' + C q' + K q must vanish
identically) guards the extraction.

Frequency-dependent or complex (hysteretic) link coefficients are
meaningful for harmonic motion at a frequency omega only: their symbols then
stand for the values K_l(omega), C_l(omega) the numeric model uses.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import sympy as sp
from sympy.physics.vector import dynamicsymbols

from .errors import MISSING, InputError
from .lagrange_printing import _LatexStyle, _render, _TextStyle, latex, text
from .system import System, dof_names

__all__ = [
    "Equations",
    "LinkSymbols",
    "LINK_SYMBOLS",
    "NODE_DESCRIPTIONS",
    "derive",
    "derive_machine",
    "latex",
    "rotating_ball_set",
    "text",
]

#: The time variable of the derivation (the one sympy's dynamic-symbol printers know).
t = dynamicsymbols._t

#: Link name -> (matrix subscript, entry subscript): the paper's K_b (k_bx, k_by) and
#: K_pu (k_px, k_py), and the contacts of the extended model.
LINK_SYMBOLS: dict[str, tuple[str, str]] = {
    "bearing": ("b", "b"),
    "support": ("pu", "p"),
    "inner-contact": ("ir", "ir"),
    "outer-contact": ("ro", "ro"),
    "cage": ("rc", "rc"),
}

#: What a node stands for (shown with the parameters).
NODE_DESCRIPTIONS: dict[str, str] = {
    "i": "shaft + inner ring",
    "o": "outer ring + housing",
    "r": "rolling elements (lumped ring)",
    "c": "cage",
}

_ENTRIES = {(0, 0): "x", (1, 1): "y", (0, 1): "xy", (1, 0): "yx"}
_STRUCTURES = ("auto", "full")
# frequencies (rad/s) at which "auto" looks for identically zero / symmetric entries
_PROBE_OMEGA = 2 * np.pi * np.array([0.0, 1.0, 10.0, 100.0, 1e3, 1e4])


@dataclass(frozen=True)
class LinkSymbols:
    """The symbolic form of one link.

    Attributes
    ----------
    name : str
        The link's name in the system.
    a, b : str or None
        Its nodes as in the system; ``b_free``/``a_free`` tell which move.
    K, C : sympy.Matrix (2, 2)
        Stiffness and damping, entries symbols (or 0).
    K_name, C_name : str
        E.g. ``"K_b"``.
    delta : sympy.Matrix (2, 1)
        Relative displacement q_a - q_b (fixed / foundation = 0).
    entries : dict
        ``(kind, i, j) -> Symbol`` with kind ``"k"`` or ``"c"``.
    """

    name: str
    a: str
    b: str | None
    K: sp.Matrix
    C: sp.Matrix
    K_name: str
    C_name: str
    delta: sp.Matrix
    entries: dict
    to_foundation: bool


@dataclass
class Equations:
    """The equations of motion of a system, as derived from T, Pi, R and eq. (5).

    Attributes
    ----------
    dofs : list of str
        Names of the generalized coordinates, in matrix order.
    q : list of sympy expressions
        The coordinates as functions of :data:`t`.
    T, Pi, R : sympy expressions
        Kinetic energy (eq. 2), potential energy (eq. 3), Rayleigh dissipation (eq. 4).
    Q_ext, Q_nc : list of sympy expressions
        Generalized forces per coordinate: external (static load and
        excitation f_k(t)) and circulatory (skew parts of the link matrices).
    terms : list of tuple
        Per coordinate, the four terms of eq. (5):
        (d/dt dT/d(dq) - dT/dq, dR/d(dq), dPi/dq, Q_k).
    M, C, K : sympy.Matrix
        Mass, damping and stiffness; ``M q'' + C q' + K q = F``.
    F : sympy.Matrix
        Force vector (n, 1): the external generalized forces.
    links : list of LinkSymbols
    parameters : dict
        Symbol -> (description, SI unit).
    fixed : tuple of str
        Nodes fixed to the foundation.
    structure : str
        ``"auto"`` (entries identically zero in the model dropped, symmetric
        cross terms one symbol) or ``"full"`` (every entry its own symbol).
    numeric : bool
        True when the parameters have been substituted by numbers.
    """

    dofs: list
    q: list
    T: sp.Expr
    Pi: sp.Expr
    R: sp.Expr
    Q_ext: list
    Q_nc: list
    terms: list
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    F: sp.Matrix
    links: list
    parameters: dict
    fixed: tuple = ()
    structure: str = "auto"
    numeric: bool = False
    title: str = ""
    load_symbols: dict = field(default_factory=dict)
    forcing: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    # ----- values ---------------------------------------------------------
    @property
    def symbols(self) -> list:
        """All parameter symbols: masses, stiffnesses, dampings, loads (each by name)."""
        order = {"m": 0, "k": 1, "c": 2}
        return sorted(self.parameters, key=lambda s: (order.get(s.name.split("_")[0], 3), s.name))

    def values(self, system: System, omega: float | None = None, load=None) -> dict:
        """Numbers for every parameter symbol, read from ``system`` at ``omega`` (rad/s).

        Parameters
        ----------
        system : System
            The numeric model with the same topology as the derivation.
        omega : float, optional
            Frequency in rad/s at which frequency-dependent coefficients are
            evaluated; required only when the system has such coefficients.
        load : rbh.machine.StaticLoad, optional
            The static load (Q, alpha) when the equations were derived with one.

        Returns
        -------
        dict
            Symbol -> float or complex.
        """
        if omega is None:
            if not system.is_constant:
                raise InputError(
                    "omega",
                    MISSING,
                    "a frequency `omega` (rad/s): the model's coefficients depend on frequency",
                )
            omega = 0.0
        if not (np.isfinite(omega) and omega >= 0):
            raise InputError("omega", omega, "a finite frequency >= 0 (rad/s)")
        vals: dict = {}
        for node, m in system.masses.items():
            sym = _mass_symbol(node)
            if sym in self.parameters:
                vals[sym] = float(m)
        by_name = {link.name: link for link in system.links}
        for ls in self.links:
            if ls.name not in by_name:
                raise ValueError(f"the system has no link {ls.name!r}")
            link = by_name[ls.name]
            for kind, coef in (("k", link.stiffness), ("c", link.damping)):
                value = np.asarray(coef(omega)[0])
                for (i, j), tag in _ENTRIES.items():
                    v = complex(value[i, j])
                    v = v.real if v.imag == 0 else v
                    sym = ls.entries.get((kind, i, j))
                    if sym is None:
                        if v != 0:
                            raise InputError(
                                "structure",
                                self.structure,
                                f"'full': {_matrix_name(kind, ls)}[{tag}] is {v:g} at "
                                f"{omega / (2 * np.pi):g} Hz but was dropped as identically zero",
                            )
                        continue
                    if sym in vals and vals[sym] != v:
                        raise InputError(
                            "structure",
                            self.structure,
                            f"'full': {_matrix_name(kind, ls)} is not symmetric at {omega / (2 * np.pi):g} Hz",
                        )
                    vals[sym] = v
        Q, alpha = self.load_symbols.get("Q"), self.load_symbols.get("alpha")
        if Q is not None:
            if load is None:
                raise ValueError("these equations were derived with a load (Q, alpha): pass load=")
            vals[Q] = float(load.magnitude)
            if alpha is not None:
                vals[alpha] = float(load.angle)
            elif not math.isclose(load.angle % (2 * math.pi), self.load_symbols["angle"], abs_tol=1e-12):
                raise InputError(
                    "structure",
                    self.structure,
                    f"'full': the load angle {load.angle:g} rad differs "
                    f"from the {self.load_symbols['angle']:g} rad these equations were derived for",
                )
        for dof, sym in self.load_symbols.get("per_dof", {}).items():
            vals[sym] = float(system.static_load.get(dof, 0.0))
        missing = [s.name for s in self.parameters if s not in vals]
        if missing:
            raise ValueError(f"no value for {', '.join(missing)}")
        return vals

    def numeric_matrices(self, values: Mapping) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) as numpy arrays for parameter ``values`` (complex where a value is)."""
        out = []
        for mat in (self.M, self.C, self.K):
            f = sp.lambdify(self.symbols, mat, modules="numpy")
            arr = np.array(f(*[values[s] for s in self.symbols]), dtype=complex)
            out.append(arr.real if np.all(arr.imag == 0) else arr)
        return tuple(out)

    def numeric_force(self, values: Mapping) -> sp.Matrix:
        """F with the parameters substituted (the excitation f_k(t) stays symbolic)."""
        return self.F.xreplace({s: sp.sympify(v) for s, v in values.items()})

    def substitute(self, values: Mapping) -> "Equations":
        """A copy with every parameter replaced by its number (``numeric=True``)."""
        rep = {s: sp.sympify(v) for s, v in values.items()}
        notes = list(self.notes)
        if any(isinstance(v, complex) for v in values.values()):
            notes.append(
                "Complex coefficients (hysteretic damping k(1 + i eta)): these equations hold for "
                "harmonic motion at the frequency they were evaluated at, not in the time domain."
            )

        def sub(e):
            return e.xreplace(rep)

        links = [
            LinkSymbols(
                ls.name, ls.a, ls.b, sub(ls.K), sub(ls.C), ls.K_name, ls.C_name, ls.delta, ls.entries, ls.to_foundation
            )
            for ls in self.links
        ]
        return Equations(
            self.dofs,
            self.q,
            sub(self.T),
            sub(self.Pi),
            sub(self.R),
            [sub(e) for e in self.Q_ext],
            [sub(e) for e in self.Q_nc],
            [tuple(sub(e) for e in row) for row in self.terms],
            sub(self.M),
            sub(self.C),
            sub(self.K),
            sub(self.F),
            links,
            {s: d + (rep.get(s),) for s, d in self.parameters.items()},
            self.fixed,
            self.structure,
            True,
            self.title,
            self.load_symbols,
            self.forcing,
            notes,
        )

    # ----- output ---------------------------------------------------------
    def to_text(self) -> str:
        """Plain-text derivation (derivatives as x_i', x_i'')."""
        return _render(self, _TextStyle())

    def to_latex(self) -> str:
        """The derivation as a LaTeX fragment (``align*`` environments), for a document."""
        return _render(self, _LatexStyle(markdown=False))

    def to_markdown(self) -> str:
        """The derivation as Markdown with ``$$`` display maths (for docs)."""
        return _render(self, _LatexStyle(markdown=True))


# ----- symbols ----------------------------------------------------------------
def _mass_symbol(node: str) -> sp.Symbol:
    return sp.Symbol(f"m_{node}", positive=True)


def _link_subscripts(link) -> tuple[str, str]:
    if "symbol" in link.info:
        s = str(link.info["symbol"])
        return s, s
    if link.name in LINK_SYMBOLS:
        return LINK_SYMBOLS[link.name]
    s = re.sub(r"\W", "", link.name) or "l"
    return s, s


def _matrix_name(kind: str, ls: LinkSymbols) -> str:
    return ls.K_name if kind == "k" else ls.C_name


def _probe(coef) -> np.ndarray:
    return np.asarray(coef(_PROBE_OMEGA))


def _link_matrix(kind: str, sub: str, coef, structure: str, entries: dict) -> sp.Matrix:
    """2x2 symbolic matrix of a link coefficient; records the symbols in ``entries``."""
    values = _probe(coef) if structure == "auto" else None
    mat = sp.zeros(2, 2)
    for (i, j), tag in _ENTRIES.items():
        if values is not None and np.all(values[:, i, j] == 0):
            continue
        if values is not None and i != j and np.array_equal(values[:, 0, 1], values[:, 1, 0]):
            sym = sp.Symbol(f"{kind}_{sub}xy", real=True)  # symmetric: one symbol for both
        else:
            sym = sp.Symbol(f"{kind}_{sub}{tag}", real=True)
        mat[i, j] = sym
        entries[(kind, i, j)] = sym
    return mat


def _coordinates(system: System) -> tuple[list, dict]:
    q, by_node = [], {}
    for node in system.nodes:
        if node in system.fixed:
            continue
        x, y = (dynamicsymbols(name) for name in dof_names(node))
        q += [x, y]
        by_node[node] = sp.Matrix([x, y])
    return q, by_node


def derive(system: System, load=None, structure: str = "auto", title: str = "") -> Equations:
    """Derive the equations of motion of ``system`` from T, Pi, R and Lagrange's equations.

    Parameters
    ----------
    system : System
        Nodes, masses, links, fixed nodes: the model the numeric assembly uses.
    load : rbh.machine.StaticLoad, optional
        Static load written as a magnitude Q at an angle alpha on its node.
        Without it, each loaded DOF gets a force symbol ``Qs_<dof>``.
    structure : {"auto", "full"}
        ``"full"``: every entry of every link matrix is its own symbol (the
        general 2x2 case, cross terms k_xy != k_yx included).  ``"auto"``:
        entries identically zero in ``system`` are dropped and equal cross
        terms share one symbol, so the paper's diagonal K_b reads
        ``diag(k_bx, k_by)``.
    title : str
        Heading of the printed derivation.

    Returns
    -------
    Equations
    """
    if structure not in _STRUCTURES:
        raise InputError("structure", structure, "one of " + ", ".join(_STRUCTURES))
    q, qn = _coordinates(system)
    qd = [c.diff(t) for c in q]
    zero = sp.zeros(2, 1)
    params: dict = {}

    # eq. (2): kinetic energy of the free nodes
    T = sp.Integer(0)
    for node in system.nodes:
        if node in system.fixed:
            continue
        m = _mass_symbol(node)
        params[m] = (f"mass of node {node}: {NODE_DESCRIPTIONS.get(node, node)}", "kg")
        v = qn[node].diff(t)
        T += sp.Rational(1, 2) * m * (v.T * v)[0]

    links = []
    for link in system.links:
        msub, esub = _link_subscripts(link)
        entries: dict = {}
        K = _link_matrix("k", esub, link.stiffness, structure, entries)
        C = _link_matrix("c", esub, link.damping, structure, entries)
        for (kind, i, j), sym in entries.items():
            what = "stiffness" if kind == "k" else "damping"
            unit = "N/m" if kind == "k" else "N*s/m"
            tag = (
                "xy/yx"
                if (i != j and sym.name.endswith("xy") and (kind, j, i) in entries and entries[(kind, j, i)] == sym)
                else _ENTRIES[(i, j)]
            )
            params[sym] = (f"{link.name} {what} [{tag}]", unit)
        qa = qn.get(link.a, zero)
        qb = zero if link.b is None else qn.get(link.b, zero)
        to_foundation = link.b is None or link.b in system.fixed or link.a in system.fixed
        links.append(
            LinkSymbols(link.name, link.a, link.b, K, C, f"K_{msub}", f"C_{msub}", qa - qb, entries, to_foundation)
        )

    # eqs. (3), (4): the quadratic forms 1/2 Delta^T K Delta see only the symmetric part of K;
    # the skew parts are circulatory forces (generalized forces of their virtual work)
    Pi_l, R_l, nc_l = [], [], []
    for ls in links:
        d, dd = ls.delta, ls.delta.diff(t)
        Pi_l.append(sp.Rational(1, 2) * sp.Add(*[ls.K[i, j] * d[i] * d[j] for i in range(2) for j in range(2)]))
        R_l.append(sp.Rational(1, 2) * sp.Add(*[ls.C[i, j] * dd[i] * dd[j] for i in range(2) for j in range(2)]))
        Ka, Ca = (ls.K - ls.K.T) / 2, (ls.C - ls.C.T) / 2
        nc_l.append(-(Ka * d + Ca * dd))  # circulatory force on the "a" side of the link
    Pi = sp.Add(*[sp.factor_terms(p) for p in Pi_l])
    R = sp.Add(*[sp.factor_terms(r) for r in R_l])

    # external generalized forces: the static load and an excitation f_k(t) per coordinate
    load_symbols: dict = {}
    static = {dof: sp.Integer(0) for dof in system.dofs}
    if load is not None:
        Q = sp.Symbol("Q", nonnegative=True)
        alpha = sp.Symbol("alpha", real=True)
        load_symbols["Q"] = Q
        params[Q] = (f"static load on node {load.node}", "N")
        fx, fy = Q * sp.cos(alpha), Q * sp.sin(alpha)
        if structure == "auto" and math.isclose(load.angle % (2 * math.pi), math.pi / 2, abs_tol=1e-12):
            fx, fy = sp.Integer(0), Q
            load_symbols["angle"] = math.pi / 2
        elif structure == "auto" and math.isclose(load.angle % (2 * math.pi), 0.0, abs_tol=1e-12):
            fx, fy = Q, sp.Integer(0)
            load_symbols["angle"] = 0.0
        else:
            load_symbols["alpha"] = alpha
            params[alpha] = ("angle of the static load from +x towards +y", "rad")
        if load.node in qn:
            x, y = dof_names(load.node)
            static[x], static[y] = fx, fy
    else:
        per = {}
        for dof in system.dofs:
            if system.static_load.get(dof, 0.0) != 0.0 or (structure == "full" and dof in system.static_load):
                per[dof] = sp.Symbol(f"Qs_{dof}", real=True)
                params[per[dof]] = (f"static force on {dof}", "N")
                static[dof] = per[dof]
        load_symbols["per_dof"] = per
    forcing = {dof: dynamicsymbols(f"f_{dof}") for dof in system.dofs}

    terms, Q_ext, Q_nc, residual_eqs = [], [], [], []
    for qk, qdk, dof in zip(q, qd, system.dofs, strict=True):
        inertia = sp.diff(sp.diff(T, qdk), t) - sp.diff(T, qk)
        dissip = sp.Add(*[sp.factor_terms(sp.diff(r, qdk)) for r in R_l])
        elastic = sp.Add(*[sp.factor_terms(sp.diff(p, qk)) for p in Pi_l])
        nc = sp.Integer(0)
        for ls, f in zip(links, nc_l, strict=True):
            jac = ls.delta.diff(qk)  # dDelta/dq_k: +e on node a, -e on node b
            nc += sp.factor_terms((jac.T * f)[0])
        ext = static[dof] + forcing[dof]
        terms.append((inertia, dissip, elastic, nc + ext))
        Q_ext.append(ext)
        Q_nc.append(nc)
        residual_eqs.append(inertia + dissip + elastic - nc)

    M, Cm, Km = _matrices(residual_eqs, q)
    F = sp.Matrix(Q_ext)
    notes = []
    if any(ls.K != ls.K.T or ls.C != ls.C.T for ls in links):
        notes.append(
            "The skew-symmetric parts of the link matrices (k_xy != k_yx) do no work in a potential "
            "(a quadratic form sees only the symmetric part): they enter eq. (5) as circulatory "
            "generalized forces Q_k^nc, and the assembled K, C are not symmetric."
        )
    return Equations(
        list(system.dofs),
        q,
        T,
        Pi,
        R,
        Q_ext,
        Q_nc,
        terms,
        M,
        Cm,
        Km,
        F,
        links,
        params,
        tuple(system.fixed),
        structure,
        False,
        title,
        load_symbols,
        forcing,
        notes,
    )


def _matrices(eqs, q):
    """M, C, K of linear equations in q, q', q'' (with a linearity check)."""
    n = len(q)
    a2 = sp.symbols(f"_a0:{n}")
    a1 = sp.symbols(f"_v0:{n}")
    a0 = sp.symbols(f"_u0:{n}")
    rep = {}
    for c, s2, s1, s0 in zip(q, a2, a1, a0, strict=True):
        rep[c.diff(t, 2)] = s2
        rep[c.diff(t)] = s1
        rep[c] = s0
    E = sp.Matrix([sp.expand(e.xreplace(rep)) for e in eqs])
    M = E.jacobian(a2)
    C = E.jacobian(a1)
    K = E.jacobian(a0)
    rest = sp.expand(E - M * sp.Matrix(a2) - C * sp.Matrix(a1) - K * sp.Matrix(a0))
    if rest != sp.zeros(n, 1) or any(s in (M.free_symbols | C.free_symbols | K.free_symbols) for s in (*a2, *a1, *a0)):
        raise ValueError("the equations of motion are not linear in q, q', q''")
    return M, C, K


def derive_machine(machine, structure: str = "auto") -> Equations:
    """Equations of a :class:`rbh.machine.Machine` (its assembled system and static load)."""
    return derive(machine.system(), load=machine.load, structure=structure, title=machine.name)


# ----- rotation of the rolling elements and the cage ---------------------------------
def rotating_ball_set(Z: int, spacing=None):
    """Translational equation of a ball set whose balls orbit and spin.

    The balls (mass m_b each, spin inertia J_b) sit at angles
    theta(t) + phi_j on the pitch circle of radius rho around the ring
    centre (x_r, y_r); they spin at psi(t).  The function builds the exact
    kinetic energy of the discrete set and applies Lagrange's equation to
    x_r, y_r and theta.

    Parameters
    ----------
    Z : int
        Number of balls.
    spacing : sequence of sympy angles, optional
        phi_j; default evenly spaced 2 pi j / Z.

    Returns
    -------
    dict
        ``T`` (kinetic energy), ``x``, ``y``, ``theta`` (left-hand sides of
        the three Lagrange equations, simplified), and the symbols.

    Notes
    -----
    For evenly spaced balls the sums of cos(theta + phi_j) and
    sin(theta + phi_j) vanish (sympy proves it for Z whose angles it can
    simplify, e.g. Z = 4, 6, 8, 12), so the x_r, y_r equations are m_r x_r'' and
    m_r y_r'' with no theta or psi: orbit and spin are cyclic coordinates that
    decouple from the planar translation.
    """
    Z = int(Z)
    if Z < 1:
        raise InputError("Z", Z, "a number of balls >= 1")
    phi = [2 * sp.pi * j / Z for j in range(Z)] if spacing is None else [sp.sympify(p) for p in spacing]
    x, y, theta, psi = dynamicsymbols("x_r y_r theta psi")
    m_b, J_b, rho = sp.symbols("m_b J_b rho", positive=True)
    T = sp.Integer(0)
    for p in phi:
        bx = x + rho * sp.cos(theta + p)
        by = y + rho * sp.sin(theta + p)
        T += sp.Rational(1, 2) * m_b * (bx.diff(t) ** 2 + by.diff(t) ** 2) + sp.Rational(1, 2) * J_b * psi.diff(t) ** 2

    T = sp.trigsimp(sp.expand(T))  # the trigonometric sums over the balls collapse here

    def lagrange(c):
        e = sp.diff(sp.diff(T, c.diff(t)), t) - sp.diff(T, c)
        return sp.factor_terms(sp.trigsimp(sp.expand(e)))

    return {
        "T": T,
        "x": lagrange(x),
        "y": lagrange(y),
        "theta": lagrange(theta),
        "psi": lagrange(psi),
        "symbols": {"x_r": x, "y_r": y, "theta": theta, "psi": psi, "m_b": m_b, "J_b": J_b, "rho": rho},
    }
