"""Static equilibrium under the load Q: K(0) q = F, with the nonlinear links' own law.

At 0 Hz a frequency-dependent or complex (hysteretic) stiffness enters with
its real part, the storage stiffness at 0 Hz.

A link may carry a nonlinear static law (:attr:`rbh.system.Link.static_deflection`,
e.g. the Hertz contacts of a rolling bearing, whose ``stiffness`` is the
*tangent* stiffness at the operating point).  Its static deflection is then
the law's, not K_t^-1 Q: for balls at zero clearance the tangent stiffness
is n = 3/2 times the secant one, and K_t^-1 Q would be 2/3 of the real
deflection.  The equilibrium is solved in mixed form, the displacements q and
the forces p_l of the nonlinear links being the unknowns::

    K_lin q + sum_l B_l p_l = F        (node equilibrium)
    B_l^T q = delta_l(p_l)             (compatibility with each link's law)

by Newton's method (Jacobian ``[[K_lin, B], [B^T, -dDelta/dp]]``, step
halving on the scaled residual), started from the linear solution with the
tangent stiffness.  ``B_l`` (n, 2) maps a link's force into the node
equations (+I on node a, -I on node b).  For a statically determinate load
path (the 4-DOF chain: Q through the bearing to the support) the first step
is already exact.  Any topology is allowed (links in parallel, the extended
model), provided each nonlinear link provides its law.

A singular or negative static stiffness (no unique or no stable
equilibrium) is an :class:`~rbh.errors.InputError` naming the links that
fail to hold the offending motion.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import newton
from ..errors import InputError, ModelWarning
from ..results import Result
from ..system import System, dof_names

#: Relative tolerance of the nonlinear equilibrium (force and deflection residuals).
RTOL = 1e-10
MAX_NEWTON = 50

__all__ = ["StaticResult", "static"]


@dataclass(frozen=True)
class LinkState:
    """Deflection (m) and force (N) of one link at equilibrium, with component checks."""

    name: str
    deflection: np.ndarray
    force: np.ndarray
    checks: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "deflection_m": {
                "x": self.deflection[0],
                "y": self.deflection[1],
                "magnitude": float(np.hypot(*self.deflection)),
            },
            "force_n": {"x": self.force[0], "y": self.force[1], "magnitude": float(np.hypot(*self.force))},
            **self.checks,
        }


@dataclass(frozen=True)
class StaticResult(Result):
    """Static displacements (m) by DOF name, and the state of each link."""

    displacement: dict
    links: dict
    load: dict
    foundation_force: np.ndarray
    info: dict

    def __getitem__(self, dof: str) -> float:
        return self.displacement[dof]

    def to_dict(self) -> dict:
        return {
            "analysis": "static",
            "unit": "m",
            "displacement_m": self.displacement,
            "load_n": self.load,
            "links": {k: v.to_dict() for k, v in self.links.items()},
            "foundation_force_n": {"x": self.foundation_force[0], "y": self.foundation_force[1]},
            "model": self.info,
        }

    def csv_rows(self):
        return ["dof", "displacement_m", "load_n"], [
            [d, v, self.load.get(d, 0.0)] for d, v in self.displacement.items()
        ]

    def summary(self) -> str:
        lines = ["static equilibrium under the load", f"{'dof':<6} {'displacement [m]':>18} {'load [N]':>12}"]
        for d, v in self.displacement.items():
            lines.append(f"{d:<6} {v:>18.6e} {self.load.get(d, 0.0):>12.4g}")
        for name, st in self.links.items():
            mag = np.hypot(*st.deflection)
            extra = "".join(f", {k} = {v:.4g}" for k, v in st.checks.items())
            lines.append(f"{name}: deflection {mag:.6e} m, force {np.hypot(*st.force):.6g} N{extra}")
        fx, fy = self.foundation_force
        lines.append(f"force on the foundation: F_x = {fx:.6g} N, F_y = {fy:.6g} N")
        return "\n".join(lines)


def static(system: System) -> StaticResult:
    """Equilibrium displacements under the static load of ``system``.

    Returns
    -------
    StaticResult
        Displacements of every DOF (fixed DOFs are 0), deflection and force
        of every link (with the layer's strain/stress where the component
        reports them) and the total force on the foundation.

    Raises
    ------
    InputError
        When the static stiffness K(0) is singular or has a negative
        stiffness along some motion (no unique, or no stable, equilibrium).
    """
    K0 = system.K(0.0)[0].real
    f = system.static_force()
    if system.n:
        _check_static_stiffness(system, K0)
    laws = [
        (link, B)
        for link in system.links
        if link.static_deflection is not None and (B := _incidence(system, link)) is not None
    ]
    _warn_tangent_only(system, laws)
    if not system.n:
        q, link_forces = np.zeros(0), {}
    elif laws:
        q, link_forces = _nonlinear_equilibrium(system, K0, f, laws)
    else:
        q, link_forces = np.linalg.solve(K0, f), {}
    disp = {d: 0.0 for d in system.all_dofs}
    for d, v in zip(system.dofs, q, strict=True):
        disp[d] = float(v)

    def node_q(node):
        if node is None:
            return np.zeros(2)
        x, y = dof_names(node)
        return np.array([disp[x], disp[y]])

    links = {}
    foundation = np.zeros(2)
    ground = {link.name for link, _ in system.ground_links()}
    for link in system.links:
        delta = node_q(link.a) - node_q(link.b)
        force = link_forces.get(link.name)
        if force is None:
            force = system_link_force(link, delta)
        checks = link.report(delta, force) if link.report else {}
        links[link.name] = LinkState(link.name, delta, force, checks)
        if link.name in ground:
            foundation += force if link.a not in system.fixed else -force
    # loads applied directly to fixed nodes go straight to the foundation
    for dof, value in system.static_load.items():
        if dof not in system.dofs:
            foundation[0 if dof.startswith("x_") else 1] += value
    load = {d: float(system.static_load.get(d, 0.0)) for d in system.all_dofs}
    return StaticResult(disp, links, load, foundation, dict(system.info))


def _incidence(system: System, link) -> np.ndarray | None:
    """B (n, 2): the link's force p into the node equations, +I at node a, -I at node b (None: acts on no DOF)."""
    B = np.zeros((system.n, 2))
    for node, sign in ((link.a, 1.0), (link.b, -1.0)):
        if node is not None and node not in system.fixed:
            i = system.dofs.index(f"x_{node}")
            B[i : i + 2] = sign * np.eye(2)
    return B if np.any(B) else None


def _evaluate_law(link, p):
    delta, compliance = link.static_deflection(p)
    delta = np.asarray(delta, dtype=float).reshape(2)
    compliance = np.asarray(compliance, dtype=float).reshape(2, 2)
    return delta, compliance


def _nonlinear_equilibrium(system: System, K0, f, laws):
    """Mixed Newton solve of the equilibrium with the nonlinear links' laws: (q (n,), {link name: force (2,)})."""
    n, m = system.n, len(laws)
    nonlinear = {link.name for link, _ in laws}
    K_lin = np.zeros((n, n))
    for link in system.links:
        B = None if link.name in nonlinear else _incidence(system, link)
        if B is not None:
            K_lin += B @ link.stiffness(0.0)[0].real @ B.T
    Bs = [B for _, B in laws]
    q = np.linalg.solve(K0, f)  # start: the linear solution with the tangent stiffnesses
    p = [link.stiffness(0.0)[0].real @ B.T @ q for link, B in laws]
    # unknowns x = [q, p_1 .. p_m]: displacements (m) and the nonlinear links' forces (N)
    blocks = [slice(0, n)] + [slice(n + 2 * j, n + 2 * j + 2) for j in range(m)]

    def residual(x):
        q = x[:n]
        ev = [_evaluate_law(link, x[b]) for (link, _), b in zip(laws, blocks[1:], strict=True)]
        r1 = K_lin @ q + sum(B @ x[b] for B, b in zip(Bs, blocks[1:], strict=True)) - f
        r2 = [B.T @ q - d for B, (d, _) in zip(Bs, ev, strict=True)]
        J = np.zeros((n + 2 * m, n + 2 * m))
        J[:n, :n] = K_lin
        for B, (_, C), s in zip(Bs, ev, blocks[1:], strict=True):
            J[:n, s] = B
            J[s, :n] = B.T
            J[s, s] = -C
        return np.concatenate([r1, *r2]), J

    def scales(x, r):
        """Force scale of the equations of the nodes, displacement scale of the links' laws."""
        q = x[:n]
        f_scale = max(np.linalg.norm(f), max(np.linalg.norm(x[b]) for b in blocks[1:]))
        # the law's deflection d = B^T q - r2
        d_scale = max(
            max(np.linalg.norm(B.T @ q - r[b]) for B, b in zip(Bs, blocks[1:], strict=True)),
            float(np.abs(q).max(initial=0.0)),
        )
        return [f_scale] + [d_scale] * m

    # step halving (any decrease of the merit): the laws are monotone, so it rarely acts
    result = newton.solve(
        residual,
        np.concatenate([q, *p]),
        rtol=RTOL,
        scale=scales,
        blocks=blocks,
        max_iter=MAX_NEWTON,
        max_halvings=30,
        sufficient=0.0,
    )
    if result.converged:
        x = result.x
        return x[:n], {link.name: np.array(x[b], dtype=float) for (link, _), b in zip(laws, blocks[1:], strict=True)}
    raise InputError(
        "load",
        {d: v for d, v in system.static_load.items() if v},
        f"a static load the nonlinear links ({', '.join(sorted(nonlinear))}) carry: their "
        f"equilibrium did not converge in {MAX_NEWTON} Newton steps",
    )


def _check_static_stiffness(system: System, K0) -> None:
    """Refuse a singular or negative static stiffness: the equilibrium is not unique, or not stable."""
    s = 1.0 / np.sqrt(np.diag(system.M))
    A = K0 * s[:, None] * s[None, :]  # eigenvalues of M^-1 K: omega^2 of the undamped modes
    lam, vec = np.linalg.eig(A)
    scale = float(np.abs(lam).max()) if np.all(np.isfinite(lam)) else np.inf
    if not np.isfinite(scale):
        raise InputError("static stiffness", "K(0) not finite", "finite link stiffnesses")
    real = np.abs(lam.imag) <= 1e-9 * max(scale, 1e-300)
    bad = np.flatnonzero(real & (lam.real <= 1e-12 * scale))
    if bad.size == 0:
        return
    j = bad[np.argmin(lam.real[bad])]
    u = (s * vec[:, j]).real
    u = u / np.abs(u).max()
    moving = [d for d, v in zip(system.dofs, u, strict=True) if abs(v) > 1e-6]
    nodes = {d.split("_", 1)[1] for d in moving}
    holders = [link.name for link in system.links if link.a in nodes or link.b in nodes] or ["no link"]
    kind = "singular" if abs(lam[j]) <= 1e-12 * scale or scale == 0 else "negative"
    motion = ", ".join(f"{d}: {v:+.3g}" for d, v in zip(system.dofs, u, strict=True) if abs(v) > 1e-6)
    raise InputError(
        ", ".join(holders),
        f"a {kind} static stiffness K(0) along the motion ({motion})",
        "a statically stable assembly, K(0) positive along every motion (an unstable or "
        "singular support: cross terms kxy, kyx as large as kx, ky, a negative stiffness, or "
        "a node no link holds, have no unique stable equilibrium)",
    )


def _warn_tangent_only(system: System, laws) -> None:
    """A model built from a Hertz bearing whose links dropped its static law gets the tangent deflection: say so."""
    bearing = system.info.get("bearing")
    if laws or not isinstance(bearing, dict) or bearing.get("model") != "hertz":
        return
    warnings.warn(
        "static: no link of this model carries the Hertz bearing's static law, so the bearing "
        "deflection is K_t^-1 Q with the tangent stiffness, smaller than the Hertz equilibrium "
        "(2/3 of it for balls at zero clearance); the 4-DOF model ([model] dofs = 4) solves it",
        ModelWarning,
        stacklevel=3,
    )


def system_link_force(link, delta) -> np.ndarray:
    """Static force (N) carried by a link for relative deflection ``delta`` = q_a - q_b."""
    return link.stiffness(0.0)[0].real @ delta
