"""Modal analysis from the state-space form (as the paper does) and the undamped problem.

Damped modes are the eigenvalues lambda of the first-order matrix
A = [[0, I], [-M^-1 K, -M^-1 C]]; each oscillatory pair gives

    f_n = |lambda| / 2 pi,  zeta = -Re(lambda) / |lambda|,  f_d = Im(lambda) / 2 pi.

Real eigenvalues are non-oscillatory (overdamped) roots, reported as decay
rates -lambda (1/s).  An eigenvalue with Re(lambda) > 0 grows: the system is
*unstable* (``ModalResult.unstable``): a real one is a divergence (an
indefinite stiffness), an oscillatory one a flutter (zeta < 0; it stays in
``modes`` too).  Such roots are never reported as decay rates or 0 Hz modes,
and :func:`modal` warns (:class:`rbh.errors.ModelWarning`).

Undamped modes solve K phi = omega^2 M phi.  For a symmetric K (to round-off)
this is the symmetric-definite problem (``scipy.linalg.eigh``): real
omega^2 and M-orthonormal shapes.  A bearing with k_xy != k_yx has a
non-symmetric K, whose skew part (K - K^T)/2 is a *circulatory*
(non-conservative) force; ``eigh`` would read only one triangle of K and give
wrong frequencies, so the general problem (``scipy.linalg.eig``) is solved
instead and the result is flagged ``circulatory``.  Its shapes are right
eigenvectors scaled to phi^T M phi = 1, not M-orthogonal to each other, and a
repeated root may be defective (one shape for two roots).  omega^2 < 0 is a
divergence, a complex omega^2 a flutter of the undamped problem; both are
reported in ``undamped_unstable`` with the growing root lambda, never as a
mode.

Frequency-dependent or hysteretic coefficients: each mode is iterated at its
own natural frequency.  At a trial omega_r the stiffness is split into its
storage part Re K(omega_r) and its loss part Im K(omega_r), which enters as
the equivalent viscous damping Im K(omega_r) / omega_r (the dashpot that
dissipates the same energy per cycle at omega_r); the state-space problem is
solved, the mode whose shape matches best (mass-weighted MAC, the nearest
eigenvalue among equally good ones) is followed, and omega_r is updated until
|delta f| < 1e-10 f.  Each damped mode starts from one undamped mode (itself
iterated the same way on Re K(omega_r)).  A start without an oscillatory
eigenvalue of MAC >= 0.5 has become overdamped: its two real roots of the
state-space problem at that frequency (matched by MAC, each root to one start
only) go to ``overdamped_rates``.  Two starts may not end on the same
eigenvalue: if they do, the eigenvalues near it are shared out one to one by
MAC and a start left without one is overdamped too.  A divergent undamped
start (omega^2 < 0) is evaluated at 0 Hz (the static stiffness).  For a
constant viscous model this is the plain state-space solution (no iteration).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..checks import ensure_checked
from ..errors import ModelWarning
from ..system import System
from .eigen import (  # noqa: F401  (re-exported: tests and callers import the helpers from here)
    _align_degenerate,
    _classify_undamped,
    _defective,
    _floor,
    _grows,
    _is_passive,
    _link_projector,
    _make_mode,
    _oscillatory,
    _real_roots,
    _state_eig,
    _undamped_eig,
    _unstable_root,
)
from .modal_result import Mode, ModalResult, UndampedMode, Unstable, direction, shape_text  # noqa: F401
from .mode_tracking import _iterated_modes, _iterated_undamped, _share_out, _Track  # noqa: F401

__all__ = ["Mode", "ModalResult", "UndampedMode", "Unstable", "modal"]


def modal(system: System) -> ModalResult:
    """Damped and undamped modes of ``system``.

    Returns
    -------
    ModalResult
        ``modes`` sorted by undamped natural frequency f_n (Hz), with f_d (Hz),
        zeta and the complex shape by DOF name (largest component 1);
        ``undamped`` with real shapes (phi^T M phi = 1); the decay rates of
        overdamped roots; growing roots in ``unstable`` (damped problem) and
        ``undamped_unstable``.

    Warns
    -----
    ModelWarning
        When a root grows (an indefinite or circulatory stiffness).

    Notes
    -----
    See the module docstring for non-symmetric stiffness, instability and
    the treatment of frequency-dependent and hysteretic coefficients (each
    mode iterated at its own frequency).
    """
    n = system.n
    if n == 0:
        return ModalResult([], [], info=dict(system.info))
    ensure_checked(system)  # a hand-built system that overflows: its field named, not an eigen-solver error
    M = system.M
    notes = []
    exact_viscous = system.is_constant and np.all(system.K(0.0)[0].imag == 0)
    if exact_viscous:
        _, C, K = system.constant_matrices()
        lam, V = _state_eig(system, K, C)
        floor = _floor(lam)
        passive = _is_passive(K, C)  # then Re lambda <= 0 for every root: none is reported growing
        modes, unstable = [], []
        for j in _oscillatory(lam):
            modes.append(_make_mode(system, lam[j], V[:, j], 0, floor, passive))
            if not passive and _grows(lam[j], floor):
                unstable.append(_unstable_root(system, lam[j], V[:, j]))
        real_roots = []
        for j in _real_roots(lam):
            if not passive and _grows(lam[j], floor):
                unstable.append(_unstable_root(system, lam[j], V[:, j]))
            else:
                real_roots.append(max(float(-lam[j].real), 0.0))
        w2, phi, symmetric = _undamped_eig(K, M, _link_projector(system))
        undamped, undamped_unstable = _classify_undamped(system, w2, phi)
        method = "state space (constant viscous damping)"
    else:
        undamped, undamped_unstable, symmetric, starts = _iterated_undamped(system, notes)
        modes, real_roots, unstable = _iterated_modes(system, starts, notes)
        method = (
            "state space, each mode iterated at its own natural frequency "
            "(storage stiffness Re K(w_r); loss Im K(w_r)/w_r as equivalent viscous damping)"
        )
    if not symmetric:
        method += "; non-conservative: K is not symmetric (circulatory stiffness), general eigenproblem"
        notes.append(
            "K is not symmetric: undamped shapes are right eigenvectors scaled to phi^T M phi = 1, not M-orthogonal"
        )
    # repeated roots in a stable order: by frequency, then by the DOF that dominates the shape (x before y)
    dof_order = {d: k for k, d in enumerate(system.all_dofs)}
    modes.sort(
        key=lambda m: (
            m.f_n_hz,
            min(dof_order[d] for d, v in m.shape.items() if abs(v) >= 0.999 * max(abs(u) for u in m.shape.values())),
        )
    )
    undamped.sort(
        key=lambda m: (
            m.f_hz,
            min(dof_order[d] for d, v in m.shape.items() if abs(v) >= 0.999 * max(abs(u) for u in m.shape.values())),
        )
    )
    notes += _defective(
        [m.eigenvalue for m in modes],
        [np.array([m.shape[d] for d in system.dofs]) for m in modes],
        M,
        "the damped mode",
    )
    notes += _defective(
        [2 * np.pi * u.f_hz for u in undamped],
        [np.array([u.shape[d] for d in system.dofs]) for u in undamped],
        M,
        "the undamped mode",
    )
    notes = list(dict.fromkeys(notes))  # the x and y members of a pair give the same words
    real_roots.sort()
    unstable.sort(key=lambda u: -u.growth_rate)
    undamped_unstable.sort(key=lambda u: -u.growth_rate)
    result = ModalResult(
        modes,
        undamped,
        real_roots,
        method,
        dict(system.info),
        unstable,
        undamped_unstable,
        tuple(system.all_dofs),
        not symmetric,
        notes,
    )
    if unstable:
        warnings.warn(
            "the system is unstable (" + "; ".join(u.describe() for u in unstable) + ")", ModelWarning, stacklevel=2
        )
    elif undamped_unstable:
        warnings.warn(
            "the undamped problem is unstable ("
            + "; ".join(u.describe() for u in undamped_unstable)
            + "); the damping stabilises the system",
            ModelWarning,
            stacklevel=2,
        )
    return result
