"""The FRF of an undamped system: real, with unbounded peaks at the undamped natural frequencies.

Without damping (C = 0, K real and symmetric, constant) the receptance is the
real modal sum

    H(omega) = sum_r phi_r phi_r^T / (omega_r^2 - omega^2),

phi_r M-orthonormal (K phi = omega^2 M phi).  It is real at every frequency
and infinite at each omega_r whose shape moves both the input and the output
DOF: such a resonance has no finite peak, and any number read off a grid
there depends on the grid step.  :func:`undamped_receptance` evaluates the
sum (a complete modal basis, so it is the exact D^-1, not an approximation),
and :func:`resonance_frequencies` gives the frequencies of the unbounded
peaks, exactly from the eigenvalues.

Whether a mode shows in one (output, input) FRF is decided from the FRF
itself, so that it holds for every kind (receptance, mobility, accelerance,
transmissibility): v(omega) = (omega_r^2 - omega^2) H(omega) tends to the
residue as omega -> omega_r.  Evaluated at relative distances 1e-6 and 1e-3
from omega_r, a non-zero residue keeps v (nearly) the same, while a zero
residue leaves only the smooth rest of the FRF, which shrinks in proportion
to the distance (a ratio of 1e-3).
"""

from __future__ import annotations

import numpy as np

from ..system import System

__all__ = ["is_undamped", "participates", "resonance_frequencies", "undamped_receptance"]


def is_undamped(system: System) -> bool:
    """True for a constant system without any damping (C = 0 and K real and symmetric)."""
    if not system.is_constant or system.n == 0:
        return False
    cached = system.cache.get("is-undamped")  # asked by every FRF call; the system is immutable
    if cached is not None:
        return cached
    # on the Python lists of the few DOFs: each array call would cost more than the comparison
    _, C, K = system.constant_lists
    if any(v for row in C for v in row) or any(isinstance(v, complex) for row in K for v in row):
        out = False
    else:
        n = len(K)
        scale = max(abs(v) for row in K for v in row)
        asym = max(abs(K[i][j] - K[j][i]) for i in range(n) for j in range(n))
        out = asym <= 64 * np.finfo(float).eps * scale
    system.cache["is-undamped"] = out
    return out


def _modes(system: System):
    """Undamped omega_r^2 (rad^2/s^2, clipped at 0) and M-orthonormal shapes of the whole system, cached."""
    key = "undamped-modes"
    if key not in system.cache:
        M, _, K = system.constant_matrices()
        import scipy.linalg

        w2, phi = scipy.linalg.eigh(K, M)
        system.cache[key] = (np.maximum(w2, 0.0), phi)
    return system.cache[key]


def undamped_receptance(system: System, omega: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Real receptance (nf, nout, nin) in m/N of an undamped system (see :func:`is_undamped`).

    Infinite exactly at an undamped natural frequency whose shape moves both DOFs.
    """
    w2, phi = _modes(system)
    omega = np.asarray(omega, dtype=float)
    R = phi[out_idx][:, None, :] * phi[in_idx][None, :, :]  # (nout, nin, nmodes)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 1.0 / (w2[None, :] - omega[:, None] ** 2)  # (nf, nmodes)
    H = np.einsum("fr,oir->foi", np.where(np.isfinite(g), g, 0.0), R)
    # exactly on a resonance: +-inf where the (summed, for a repeated root) residue is not zero
    rows = np.flatnonzero(~np.all(np.isfinite(g), axis=1))
    for f in rows:
        w = omega[f] ** 2
        same = np.abs(w2 - w) <= 1e-9 * max(w, 1e-300)
        Rs = R[:, :, same].sum(axis=2)
        moved = np.abs(Rs) > 1e-9 * np.max(np.abs(R))
        H[f][moved] = np.inf * np.sign(Rs[moved])
    return H


def resonance_frequencies(system: System, fmin_hz: float, fmax_hz: float) -> list[float]:
    """Undamped natural frequencies (Hz) in [fmin_hz, fmax_hz]: the unbounded peaks (each once)."""
    w2, _ = _modes(system)
    f = np.sqrt(w2) / (2 * np.pi)
    return [float(v) for v in np.unique(f) if fmin_hz <= v <= fmax_hz]


def participates(evaluate, f_r_hz: float, oi: int, ii: int, f_scale_hz: float) -> bool:
    """True when the resonance at f_r_hz is unbounded in FRF entry (oi, ii) (see the module notes).

    ``evaluate(f_hz) -> (nf, nout, nin)``; ``f_scale_hz`` sets the distance
    for a resonance at 0 Hz (a rigid-body mode).
    """
    w_r = 2 * np.pi * f_r_hz
    base = w_r if w_r > 0 else 2 * np.pi * f_scale_hz
    near, far = w_r + 1e-6 * base * (-1 if w_r > 0 else 1), w_r + 1e-3 * base * (-1 if w_r > 0 else 1)
    v = [(w_r**2 - w**2) * evaluate(np.array([w / (2 * np.pi)]))[0, oi, ii] for w in (near, far)]
    return bool(np.isfinite(v[0]) and abs(v[0]) > 0 and abs(v[0]) > 0.1 * abs(v[1]))
