"""The synchronous (forward, once-per-revolution) response kernel: force, solve, orbits, link forces.

The unbalance force U Omega^2 rotating forward has the complex amplitudes
F_x = U Omega^2 e^{i phi}, F_y = -i U Omega^2 e^{i phi}; the steady response is
Q = D(Omega)^-1 F with D = K(Omega) + i Omega C(Omega) - Omega^2 M (eq. 5),
solved over any leading axes (designs, speeds) at once.  A node with
amplitudes (X, Y) moves on an ellipse: semi-major a_f + a_b, semi-minor
|a_f - a_b| with a_f = |X + i Y| / 2, a_b = |X - i Y| / 2 (see
:mod:`rbh.analysis.unbalance`).
"""

from __future__ import annotations

import numpy as np

from ..system import System

__all__ = [
    "link_forces",
    "node_link_force",
    "orbit_axes",
    "solve_synchronous",
    "system_arrays",
    "unbalance_force",
    "vector_amplitude",
]


def system_arrays(system: System, omega: np.ndarray) -> dict:
    """K, C of the system and of every link at ``omega`` (rad/s), as arrays over speed.

    Returns ``{"K": (ns, n, n), "C": (ns, n, n), "links": [(link, Z (ns, 2, 2))]}`` where
    Z = K_l + i omega C_l is the link's dynamic stiffness.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    links = [(link, link.stiffness(omega) + 1j * omega[:, None, None] * link.damping(omega)) for link in system.links]
    return {"K": system.K(omega), "C": system.C(omega), "links": links}


def unbalance_force(system: System, node: str, U: float, phase: float, omega: np.ndarray) -> np.ndarray:
    """Complex amplitudes (ns, n) of the forward rotating force U omega^2 on ``node``."""
    idx_x = system.index(f"x_{node}", "unbalance.node")
    idx_y = system.index(f"y_{node}", "unbalance.node")
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    F = np.zeros((omega.size, system.n), dtype=complex)
    amp = U * omega**2 * np.exp(1j * phase)
    F[:, idx_x] = amp
    F[:, idx_y] = -1j * amp
    return F


def solve_synchronous(M, K, C, omega, F) -> np.ndarray:
    """Q = (K + i omega C - omega^2 M)^-1 F over any leading axes (designs, speeds)."""
    w = np.asarray(omega, dtype=float)[..., None, None]
    D = K + 1j * w * C - w**2 * M
    return np.linalg.solve(D, F[..., None])[..., 0]


def orbit_axes(X, Y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(semi-major, semi-minor, forward) of the ellipses with complex amplitudes X, Y (any shape)."""
    af = np.abs(X + 1j * Y) / 2
    ab = np.abs(X - 1j * Y) / 2
    return af + ab, np.abs(af - ab), af >= ab


def _node_amplitudes(system: System, Q: np.ndarray, node: str):
    if node in system.fixed:
        z = np.zeros(Q.shape[:-1], dtype=complex)
        return z, z
    return Q[..., system.dofs.index(f"x_{node}")], Q[..., system.dofs.index(f"y_{node}")]


def _link_motion(system: System, Q: np.ndarray, link) -> np.ndarray:
    """Relative amplitude Q_a - Q_b (..., 2) of a link."""

    def node_q(node):
        if node is None or node in system.fixed:
            return np.zeros(Q.shape[:-1] + (2,), dtype=complex)
        j = system.dofs.index(f"x_{node}")
        return Q[..., j : j + 2]

    return node_q(link.a) - node_q(link.b)


def link_forces(system: System, Q: np.ndarray, arrays: dict) -> dict:
    """Complex force vectors (ns, 2): every link by name, and ``"foundation"`` (sum over ground links)."""
    out = {}
    for link, Z in arrays["links"]:
        out[link.name] = np.einsum("sij,sj->si", Z, _link_motion(system, Q, link))
    ground = system.ground_links()
    found = np.zeros(Q.shape[:-1] + (2,), dtype=complex)
    for link, free in ground:
        # the link pushes the foundation with +Z (q_a - q_b) when b is the foundation, with the opposite sign
        # when a is (a fixed node)
        found = found + (out[link.name] if free == link.a else -out[link.name])
    out["foundation"] = found
    return out


def node_link_force(system: System, forces: dict, node: str) -> np.ndarray:
    """Force (ns, 2) the links attached to ``node`` carry away from it (the bearing of the shaft node)."""
    total = None
    for link in system.links:
        if node not in (link.a, link.b):
            continue
        f = forces[link.name] if link.a == node else -forces[link.name]
        total = f if total is None else total + f
    return total


def vector_amplitude(f: np.ndarray) -> np.ndarray:
    """Semi-major axis of a rotating vector with complex components f[..., 0], f[..., 1]."""
    return orbit_axes(f[..., 0], f[..., 1])[0]
