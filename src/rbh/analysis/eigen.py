"""Eigenproblem kernels of the modal analysis (state space and undamped), and root classification.

Round-off thresholds are relative to the eigenvalues computed together
(``_floor``); repeated roots get shapes aligned with the DOFs
(``_align_degenerate``).  Used by :mod:`rbh.analysis.modal` and
:mod:`rbh.analysis.mode_tracking`.
"""

from __future__ import annotations

import numpy as np

from ..system import System, coupled_groups, state_matrix
from .modal_result import Mode, Unstable, UndampedMode

_EPS = np.finfo(float).eps
_GROWTH_RTOL = 1e-8  # Re(lambda) > this |lambda| (+ round-off floor) is a growing root
_REAL_RTOL = 1e-6  # a non-symmetric problem's omega^2 with |Im| below this |omega^2| is real


def _normalise(vec: np.ndarray) -> np.ndarray:
    """Scale a complex shape so that its largest component is 1 (real)."""
    j = int(np.argmax(np.abs(vec)))
    out = vec / vec[j]
    # complex division v/v can round to 1 - 1e-16 - 1e-17j; the contract is exactly 1
    out[j] = 1.0
    return out


def _floor(values) -> float:
    """Round-off level of eigenvalues computed together: a few eps times the largest magnitude."""
    values = np.abs(np.asarray(values))
    return 8.0 * _EPS * (float(values.max()) if values.size else 0.0) + 1e-300


def _is_symmetric(K: np.ndarray) -> bool:
    """K equals K^T to round-off (then eigh may be used)."""
    scale = float(np.max(np.abs(K))) if K.size else 0.0
    return bool(np.max(np.abs(K - K.T), initial=0.0) <= 64 * _EPS * scale)


def _mac(a, b, M=None) -> float:
    """Modal assurance criterion of two shapes, mass-weighted when M is given."""
    if M is None:
        num, na, nb = np.vdot(a, b), np.vdot(a, a).real, np.vdot(b, b).real
    else:
        num, na, nb = np.vdot(a, M @ b), np.vdot(a, M @ a).real, np.vdot(b, M @ b).real
    return float(abs(num) ** 2 / (na * nb))


def _align_degenerate(lam: np.ndarray, V: np.ndarray, rtol: float = 1e-7):
    """Give repeated eigenvalues eigenvectors aligned with the DOFs.

    For a repeated eigenvalue (e.g. the x and y modes of an isotropic
    assembly) any combination of the eigenvectors is one; the solver returns
    an arbitrary rotation.  The basis is replaced by the one that is 1 at one
    pivot DOF and 0 at the others (pivots by QR with column pivoting), which
    for decoupled directions gives the pure-x and pure-y modes.

    Eigenvalues are "repeated" within rtol |lambda_j| of each other plus the
    round-off level of the decomposition (a few eps max |lambda|): a relative
    test per eigenvalue, so that a wide spectrum (a tiny mass) does not lump
    distinct low eigenvalues.  A group never has more members than V has rows,
    and a group whose eigenvectors are (nearly) parallel -- a defective
    eigenvalue, as with a one-sided bearing cross stiffness -- is left as the
    solver gave it (there is no second shape to align).
    """
    V = V.copy()
    rows = V.shape[0]
    mag = np.abs(lam)
    floor = _floor(lam)
    done = np.zeros(lam.size, bool)
    for j in range(lam.size):
        if done[j]:
            continue
        dist = np.abs(lam - lam[j])
        group = np.flatnonzero(~done & (dist <= rtol * mag[j] + floor))
        if group.size > rows:
            group = group[np.argsort(dist[group], kind="stable")[:rows]]
        done[group] = True
        if group.size < 2:
            continue
        B = V[:, group]
        Bn = B / np.linalg.norm(B, axis=0)
        import scipy.linalg

        _, R, piv = scipy.linalg.qr(Bn.T, pivoting=True)
        if abs(R[group.size - 1, group.size - 1]) <= 1e-6 * abs(R[0, 0]):
            continue  # defective: the eigenvectors span fewer directions than the multiplicity
        V[:, group] = B @ np.linalg.inv(B[piv[: group.size], :])
    return lam, V


def _blocks(*mats) -> list[np.ndarray]:
    """Index groups of DOFs that the matrices couple (x and y of an isotropic model are two).

    Solving each group on its own gives modes that are exactly pure x or pure
    y when the directions do not couple, whatever the frequency (a repeated
    pair solved together comes out in an arbitrary rotation, and at low
    frequency its two roots differ by more than round-off can be told from).
    Groups are ordered by their first DOF (x before y).
    """
    pattern = sum(np.abs(np.asarray(m)) for m in mats) != 0
    return [np.array(g) for g in coupled_groups(pattern)]


def _is_passive(K: np.ndarray, C: np.ndarray) -> bool:
    """K and C real, symmetric and positive semi-definite (to the round-off of their scale).

    Then no root can grow: for a root lambda with shape phi,
    lambda^2 m + lambda c + k = 0 with m = phi^H M phi > 0 and
    c = phi^H C phi, k = phi^H K phi both real and >= 0, and both roots of
    that quadratic have Re lambda <= 0.  A computed Re lambda > 0 of such a
    system is round-off (e.g. the near-defective double root of a rigid-body
    mode on a very soft support), never an instability.
    """
    for X in (K, C):
        X = np.asarray(X)
        if np.iscomplexobj(X) and np.any(X.imag != 0):
            return False
        X = X.real
        scale = float(np.max(np.abs(X), initial=0.0))
        if scale == 0.0:
            continue
        if np.max(np.abs(X - X.T)) > 64 * _EPS * scale:
            return False
        if np.min(np.linalg.eigvalsh(0.5 * (X + X.T))) < -64 * X.shape[0] * _EPS * scale:
            return False
    return True


def _link_projector(system: System, omega: float = 0.0):
    """``project(Q) -> (Q^T K Q, Q^T C Q)`` summed link by link, for shapes Q (n, r) over the active DOFs.

    Storage and equivalent-viscous damping at ``omega`` as :func:`_effective`.
    Summing (Q_a - Q_b)^T k_l (Q_a - Q_b) over the links keeps a soft link's
    stiffness that the assembled matrix has lost to round-off (k_b + k_pu
    is k_b in floating point when k_pu < eps k_b).
    """
    parts = []

    def project(Q):
        if not parts:  # evaluated only when a small root needs it (most systems never do)
            for link in system.links:
                k = np.asarray(link.stiffness(np.array([omega]))[0])
                c = np.asarray(link.damping(np.array([omega]))[0]).real
                if omega > 0:
                    c = c + k.imag / omega
                parts.append((system._node_slice(link.a), system._node_slice(link.b), k.real, c))
        r = Q.shape[1]
        kr, cr = np.zeros((r, r)), np.zeros((r, r))
        for sa, sb, k, c in parts:
            d = (Q[sa] if sa is not None else 0.0) - (Q[sb] if sb is not None else 0.0)
            d = np.broadcast_to(d, (2, r))
            kr += d.T @ k @ d
            cr += d.T @ c @ d
        return kr, cr

    return project


def _ritz_small_state(lam, X, m, A, rows, n, project):
    """Recompute the roots far below the largest one on their own subspace.

    A (near-)repeated root close to 0 (a rigid-body mode on a very soft
    support) is perturbed by about sqrt(eps ||A||) in the full state matrix
    -- far more than its size, so that a decaying pair can come out as two
    real roots of opposite sign.  The displacement shapes of those roots are
    accurate (the cluster is well separated from the others), so the
    quadratic eigenproblem projected on them (Rayleigh-Ritz: Q^T M Q and,
    link by link, Q^T C Q, Q^T K Q) has the small roots to the accuracy of
    its own scale.  The error is quadratic in the error of the basis, which
    is why the shapes must be real to 1e-8: applied only when the real and
    imaginary parts of the shapes span exactly half as many directions as
    there are small roots (one real shape per pair).  ``rows``:
    the block's DOF indices among the ``n`` active ones.
    """
    # below ~sqrt(eps ||A||) the roots are wrong outright; up to 1e-3 of the largest root a soft link's share
    # of the assembled stiffness is already lost to a relative error eps |lambda_max|^2 / |lambda|^2
    tau = max(10.0 * np.sqrt(_EPS * np.linalg.norm(A, 1)), 1e-3 * float(np.max(np.abs(lam))))
    small = np.flatnonzero(np.abs(lam) <= tau)
    if small.size == 0 or small.size == lam.size or np.iscomplexobj(A) and np.any(A.imag != 0):
        return lam, X
    B = np.hstack([X[:, small].real, X[:, small].imag])
    U, sv, _ = np.linalg.svd(B, full_matrices=False)
    r = int(np.sum(sv > 1e-8 * sv[0])) if sv.size and sv[0] > 0 else 0
    if r == 0 or 2 * r != small.size:
        return lam, X
    Q = U[:, :r]
    Qf = np.zeros((n, r))
    Qf[rows] = Q
    kr, cr = project(Qf)
    mr = Q.T @ (m[:, None] * Q)
    Ar = np.zeros((2 * r, 2 * r))
    Ar[:r, r:] = np.eye(r)
    Ar[r:, :r] = -np.linalg.solve(mr, kr)
    Ar[r:, r:] = -np.linalg.solve(mr, cr)
    import scipy.linalg

    mu, W = scipy.linalg.eig(Ar)
    lam, X = lam.copy(), X.astype(complex)
    lam[small] = mu
    X[:, small] = Q @ W[:r]
    return lam, X


def _state_eig(system: System, K: np.ndarray, C: np.ndarray, omega: float = 0.0):
    """State-space roots and displacement shapes (n, 2n), solved per uncoupled group of DOFs.

    ``omega`` (rad/s): where K and C were evaluated (for the small-root refinement).
    """
    n = system.n
    m = np.diag(system.M)
    project = _link_projector(system, omega)
    lam_all = np.zeros(2 * n, dtype=complex)
    V_all = np.zeros((n, 2 * n), dtype=complex)
    col = 0
    for g in _blocks(K, C):
        Kg, Cg = K[np.ix_(g, g)], C[np.ix_(g, g)]
        A = state_matrix(m[g], Kg, Cg)
        import scipy.linalg

        lam, V = scipy.linalg.eig(A)
        lam, X = _ritz_small_state(lam, V[: g.size], m[g], A, g, n, project)
        lam, X = _align_degenerate(lam, X)
        lam_all[col : col + 2 * g.size] = lam
        V_all[g, col : col + 2 * g.size] = X
        col += 2 * g.size
    return lam_all, V_all


def _undamped_eig(K: np.ndarray, M: np.ndarray, project=None):
    """Undamped eigenpairs (omega^2, shapes) with degenerate pairs aligned to the DOFs.

    Returns ``(w2, phi, symmetric)``.  Solved per uncoupled group of DOFs
    (see :func:`_blocks`).  Symmetric K: ``eigh``, real w2 and
    M-orthonormal real shapes, the roots far below the round-off of K
    recomputed on their own subspace.  Otherwise ``eig`` of the general
    problem: w2 complex where it is not real to round-off; shapes of real w2
    made real and scaled to phi^T M phi = 1, those of complex w2 to
    phi^H M phi = 1.  ``project``: as made by :func:`_link_projector` (the
    small roots' Q^T K Q link by link); None uses the assembled K.
    """
    n = K.shape[0]
    parts = [_undamped_block(K[np.ix_(g, g)], M[np.ix_(g, g)], g, n, project) for g in _blocks(K)]
    symmetric = all(p[2] for p in parts)
    complex_out = any(np.iscomplexobj(p[0]) or np.iscomplexobj(p[1]) for p in parts)
    w2 = np.zeros(n, dtype=complex if complex_out else float)
    phi = np.zeros((n, n), dtype=complex if complex_out else float)
    col = 0
    for g, (w, f, _) in zip(_blocks(K), parts, strict=True):
        w2[col : col + g.size] = w
        phi[g, col : col + g.size] = f
        col += g.size
    return w2, phi, symmetric


def _undamped_block(K: np.ndarray, M: np.ndarray, rows, n, project):
    if _is_symmetric(K):
        import scipy.linalg

        w2, phi = scipy.linalg.eigh(K, M)
        tau = 100 * K.shape[0] * _EPS * float(np.max(np.abs(w2), initial=0.0))
        small = np.flatnonzero(np.abs(w2) <= tau)
        if 0 < small.size < w2.size:
            # Rayleigh-Ritz on the small roots' shapes: their omega^2 to the accuracy of its own scale
            Q, _ = np.linalg.qr(phi[:, small])
            if project is None:
                kr = Q.T @ K @ Q
            else:
                Qf = np.zeros((n, small.size))
                Qf[rows] = Q
                kr = project(Qf)[0]
            import scipy.linalg

            mu, W = scipy.linalg.eigh(0.5 * (kr + kr.T), Q.T @ M @ Q)
            w2, phi = w2.copy(), phi.copy()
            w2[small], phi[:, small] = mu, Q @ W
        w2, phi = _align_degenerate(w2, phi)
        phi = phi.real / np.sqrt(np.einsum("ij,ik,kj->j", phi.real, M, phi.real))
        return w2, phi, True
    import scipy.linalg

    w2, phi = scipy.linalg.eig(K, M)
    floor = _floor(w2)
    real = np.abs(w2.imag) <= _REAL_RTOL * np.abs(w2) + floor
    w2 = np.where(real, w2.real, w2)
    # a real eigenvalue of a real pencil has a real eigenvector, up to a phase
    big = phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])]
    phi = phi * (np.abs(big) / big)
    phi[:, real] = phi[:, real].real
    w2, phi = _align_degenerate(w2, phi)
    norm = np.einsum("ij,ik,kj->j", phi.conj(), M, phi).real
    phi = phi / np.sqrt(norm)
    if np.all(real):
        w2, phi = w2.real, phi.real
    return w2, phi, False


def _classify_undamped(system: System, w2, phi):
    """Split undamped eigenpairs into modes (omega^2 >= 0) and growing roots."""
    floor = _floor(w2)
    modes, unstable = [], []
    for j, w in enumerate(np.asarray(w2)):
        w = complex(w)
        shape = dict(zip(system.dofs, phi[:, j].tolist(), strict=True))
        if w.imag == 0 and w.real >= -floor:
            modes.append(
                UndampedMode(
                    float(np.sqrt(max(w.real, 0.0)) / (2 * np.pi)), {d: float(np.real(v)) for d, v in shape.items()}
                )
            )
        elif w.imag <= 0:
            unstable.append(_undamped_unstable(system, w, phi[:, j]))
        # Im omega^2 > 0: the decaying partner of the conjugate omega^2 (same frequency, -growth)
    return modes, unstable


def _undamped_unstable(system: System, w2: complex, vec) -> Unstable:
    """The growing root of omega^2 < 0 or Im omega^2 <= 0: lambda = i sqrt(omega^2), or its negative.

    (A complex omega^2 and its conjugate give the roots +-(q + i p) and
    +-(q - i p); one growing oscillation, reported once, from the member
    with Im omega^2 < 0.)
    """
    s = np.sqrt(complex(w2))  # principal root; the roots are lambda = +-i s
    lam = complex(abs(s.imag), abs(s.real))  # the growing member with Im >= 0
    kind = "divergence" if complex(w2).imag == 0 else "flutter"
    return Unstable(kind, lam, "undamped", complex(w2), _shape_dict(system, _normalise(np.asarray(vec, complex))))


def _effective(system: System, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Storage stiffness and viscous + equivalent-viscous damping at omega (rad/s)."""
    K = system.K(omega)[0]
    C = system.C(omega)[0].real
    if omega > 0:
        C = C + K.imag / omega
    return K.real, C


def _shape_dict(system: System, vec) -> dict:
    shape = {d: 0j for d in system.all_dofs}
    for d, v in zip(system.dofs, vec, strict=True):
        shape[d] = complex(v)
    return shape


def _oscillatory(lam):
    """Indices of eigenvalues with Im > 0 (one of each conjugate pair)."""
    scale = max(np.max(np.abs(lam)), 1.0)
    return [j for j in range(lam.size) if lam[j].imag > 1e-12 * scale]


def _real_roots(lam):
    """Indices of the real eigenvalues (|Im| at round-off)."""
    scale = max(np.max(np.abs(lam)), 1.0)
    return [j for j in range(lam.size) if abs(lam[j].imag) <= 1e-12 * scale]


def _grows(lam: complex, floor: float) -> bool:
    return lam.real > _GROWTH_RTOL * abs(lam) + floor


def _make_mode(
    system: System, lam: complex, vec: np.ndarray, iterations: int, floor: float = 0.0, passive: bool = False
) -> Mode:
    """A mode from root ``lam``: Re lambda within the round-off ``floor`` (or > 0 in a passive system) is 0."""
    re = lam.real
    if abs(re) <= floor or (passive and re > 0):
        re = 0.0
    lam = complex(re, lam.imag)
    wn = abs(lam)
    return Mode(
        float(wn / (2 * np.pi)),
        float(lam.imag / (2 * np.pi)),
        float(-re / wn) + 0.0,
        _shape_dict(system, _normalise(vec)),
        lam,
        iterations,
    )


def _unstable_root(system: System, lam: complex, vec) -> Unstable:
    kind = "flutter" if lam.imag > 0 else "divergence"
    return Unstable(
        kind,
        complex(lam.real, abs(lam.imag)),
        "damped",
        None,
        _shape_dict(system, _normalise(np.asarray(vec, complex))),
    )


def _defective(roots, vecs, M, what: str) -> list:
    """Notes on repeated roots that share one shape (defective: t e^{lambda t} terms in the free response)."""
    out = []
    for j in range(len(roots)):
        for k in range(j + 1, len(roots)):
            if abs(roots[j] - roots[k]) <= 1e-6 * abs(roots[j]) + 1e-300 and _mac(vecs[j], vecs[k], M) >= 0.999:
                out.append(
                    f"{what} near {abs(roots[j]) / 2 / np.pi:.4g} Hz is defective (a repeated root "
                    "with a single shape); both copies are listed"
                )
    return out
