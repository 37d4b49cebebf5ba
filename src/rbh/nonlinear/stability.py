"""Stability of periodic solutions: Floquet multipliers from a monodromy matrix built on the HBM orbit.

A periodic solution q*(t) (period T = 2 pi nu / omega) is stable when every
eigenvalue (Floquet multiplier) of the monodromy matrix Phi(T) of the
linearised equations

.. math::

    \\dot y = A(t) y, \\quad A(t) = \\begin{bmatrix} 0 & I \\\\
    -M^{-1}(K + \\partial g/\\partial q(q^*(t), t)) & -M^{-1} C \\end{bmatrix}

lies inside the unit circle.  Phi is built from the harmonic-balance orbit
itself — A(t) is evaluated from the Fourier series, no time integration of
the nonlinear system — as a product of exponentials over S sub-intervals with
the fourth-order Magnus step on two Gauss points,

.. math::

    \\Omega_j = \\tfrac{h}{2}(A_1 + A_2) + \\tfrac{\\sqrt 3}{12} h^2 [A_2, A_1], \\qquad
    \\Phi(T) = e^{\\Omega_{S-1}} \\cdots e^{\\Omega_0} .

Matrix exponentials are exact for the stiff, fast contact modes that make
Hill's method (eigenvalues of the HBM Jacobian, sorted) unreliable when they
lie far above the retained harmonics; the tests check the multipliers
against the monodromy of the variational equations integrated in time.
(Iserles & Norsett, Phil. Trans. R. Soc. A 357 (1999) 983; Peletan et al.,
Nonlinear Dyn. 75 (2014) 489 for the comparison with Hill's method.)

Where contacts open and close along the orbit that tangent stiffness is
only as good as the truncated Fourier series (Gibbs ripple at the contact
edges), and labels near the unit circle can be wrong.  :func:`stability`
therefore also computes Hill's estimate (eigenvalues of the quadratic
eigenproblem of the HBM Jacobian) and, at every point whose orbit changes
contact state and whose label is not clear-cut — the largest multiplier
within ``margin`` of the unit circle, or Hill's label different — replaces
the multipliers by those of the monodromy on the *true* orbit
(:func:`rbh.nonlinear.shooting.shoot`: shooting with events at the contact
changes).  The method that gave each label is returned with it.

Bifurcations between consecutive points are flagged by the multiplier that
leaves (or enters) the unit circle: through +1 a ``fold`` when the
continuation turns in frequency there, a ``branch-point`` when it does not
(the determinant of the extended Jacobian [dR/dX dR/domega; t^T] changes
sign there, not at a fold: Seydel, *Practical Bifurcation and Stability
Analysis*, ch. 5), through -1 a ``period-doubling``, as a complex pair a
``neimark-sacker`` (secondary Hopf: quasi-periodic response).
"""

from __future__ import annotations

import math

import numpy as np

from dataclasses import dataclass

from .hbm import HarmonicBalance

__all__ = [
    "STABILITY_TOL",
    "Stability",
    "bifurcations",
    "expm_batched",
    "floquet_multipliers",
    "hill_multipliers",
    "monodromy",
    "stability",
]

#: a solution is stable when max |mu| <= 1 + STABILITY_TOL
STABILITY_TOL = 1e-6

_G1, _G2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6


# Pade [m/m] coefficients and the 1-norm bounds theta_m below which they are accurate to double precision
# (Higham, SIAM J. Matrix Anal. Appl. 26 (2005) 1179, Table 2.3 and Algorithm 2.3)
_PADE = {
    3: (120.0, 60.0, 12.0, 1.0),
    5: (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0),
    7: (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0),
    9: (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0, 110880.0, 3960.0, 90.0, 1.0),
}
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1, 9: 2.097847961257068}
_B13 = (
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
)
_THETA13 = 5.371920351148152


def expm_batched(A: np.ndarray) -> np.ndarray:
    """exp of a stack of matrices (..., k, k): Higham's scaling and squaring, vectorised over the stack.

    The Pade degree (3 ... 13) is chosen for the largest 1-norm of the stack;
    above theta_13 every matrix gets its own scaling 2^-s.  (scipy's expm
    loops over a stack in Python.)
    """
    shape = A.shape
    A = A.reshape((-1,) + shape[-2:])
    eye = np.eye(shape[-1])
    norm = np.max(np.sum(np.abs(A), axis=-2), axis=-1)
    top = float(norm.max(initial=0.0))
    for m in (3, 5, 7, 9):
        if top <= _THETA[m]:
            b = _PADE[m]
            A2 = A @ A
            P = [eye, A2]
            for _ in range(2, m // 2 + 1):
                P.append(P[-1] @ A2)
            U = A @ sum(b[2 * j + 1] * P[j] for j in range(m // 2 + 1))
            V = sum(b[2 * j] * P[j] for j in range(m // 2 + 1))
            return np.linalg.solve(V - U, V + U).reshape(shape)
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / _THETA13))).astype(int)
    A = A / (2.0**s)[:, None, None]
    b = _B13
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye
    R = np.linalg.solve(V - U, V + U)
    for k in range(int(s.max(initial=0))):
        sel = s > k
        R[sel] = R[sel] @ R[sel]
    return R.reshape(shape)


def _tree_product(E: np.ndarray) -> np.ndarray:
    """E[..., S-1, :, :] @ ... @ E[..., 0, :, :] by pairwise products (log2 S batched steps)."""
    while E.shape[-3] > 1:
        if E.shape[-3] % 2:
            eye = np.broadcast_to(np.eye(E.shape[-1]), E.shape[:-3] + (1,) + E.shape[-2:])
            E = np.concatenate([E, eye], axis=-3)
        E = E[..., 1::2, :, :] @ E[..., 0::2, :, :]
    return E[..., 0, :, :]


#: Hill's estimate is computed where the HBM monodromy's largest |multiplier| is within this of 1
HILL_WINDOW = 0.25

#: bytes of work arrays the batched monodromy may hold at once (points are processed in chunks)
MONODROMY_MEMORY = 256 * 2**20


def monodromy(hb: HarmonicBalance, X: np.ndarray, omega, steps: int | None = None) -> np.ndarray:
    """Monodromy matrices (..., 2n, 2n) of the solutions ``X (..., m)`` at ``omega (...)`` (rad/s).

    Parameters
    ----------
    steps : int, optional
        Sub-intervals per period (default ``2 * hb.n_time``).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    omega = np.broadcast_to(np.atleast_1d(np.asarray(omega, dtype=float)), X.shape[:1])
    S = int(steps or 2 * hb.n_time)
    n = hb.n
    # about ten (2S, 2n, 2n) arrays per point are alive at once: chunk the points to bound the memory
    per_point = 10 * 8 * 2 * S * (2 * n) ** 2
    chunk = max(1, int(MONODROMY_MEMORY // per_point))
    if X.shape[0] > chunk:
        return np.concatenate(
            [_monodromy(hb, X[a : a + chunk], omega[a : a + chunk], S) for a in range(0, X.shape[0], chunk)]
        )
    return _monodromy(hb, X, omega, S)


def _monodromy(hb: HarmonicBalance, X: np.ndarray, omega: np.ndarray, S: int) -> np.ndarray:
    n, P = hb.n, X.shape[0]
    T = 2 * np.pi * hb.nu / omega  # (P,)
    tau = 2 * np.pi * (np.arange(S)[:, None] + np.array([_G1, _G2])[None, :]).reshape(-1) / S  # (2S,)
    q = hb.basis(tau) @ X.reshape(P, hb.nc, n)  # (P, 2S, n)
    if hb.nonlinearity is None:
        Kt = np.zeros((P, 2 * S, n, n))
    else:
        _, Kt = hb.nonlinearity(q, tau)
        Kt = np.broadcast_to(Kt, (P, 2 * S, n, n))
    Minv = np.linalg.inv(hb.M)
    # balanced state [q, v / w_s] (a similarity transform: the multipliers do not change) so that h A has a
    # small norm and the exponentials need no squaring; w_s ~ the highest natural frequency
    MK = -Minv @ (hb.K + Kt)
    w_s = math.sqrt(max(float(np.max(np.abs(MK))), 1e-300))
    A = np.zeros((P, 2 * S, 2 * n, 2 * n))
    A[..., :n, n:] = w_s * np.eye(n)
    A[..., n:, :n] = MK / w_s
    A[..., n:, n:] = -Minv @ hb.C
    A = A.reshape(P, S, 2, 2 * n, 2 * n)
    h = (T / S)[:, None, None, None]
    A1, A2 = A[:, :, 0], A[:, :, 1]
    Om = 0.5 * h * (A1 + A2) + (np.sqrt(3) / 12) * h * h * (A2 @ A1 - A1 @ A2)
    E = expm_batched(Om)
    Phi = _tree_product(E)
    # back to [q, v]: Phi = D^-1 Phi' D with D = diag(1, 1/w_s), i.e. the v columns / w_s and the v rows * w_s
    Phi[..., :, n:] /= w_s
    Phi[..., n:, :] *= w_s
    return Phi


def floquet_multipliers(hb: HarmonicBalance, X, omega, steps: int | None = None) -> np.ndarray:
    """Floquet multipliers (..., 2n), sorted by decreasing modulus."""
    mu = np.linalg.eigvals(monodromy(hb, X, omega, steps))
    order = np.argsort(-np.abs(mu), axis=-1)
    return np.take_along_axis(mu, order, axis=-1)


def hill_multipliers(hb: HarmonicBalance, X: np.ndarray, omega) -> np.ndarray:
    """Hill's estimate of the Floquet multipliers (P, 2n) of the solutions ``X (P, m)`` at ``omega (P,)``.

    A perturbation ``p(t) e^{lambda t}`` with ``p`` in the harmonic basis
    solves ``(J + lambda D1 + lambda^2 D2) p = 0`` with J the HBM Jacobian,
    ``D1 = 2 M nabla + C`` and ``D2 = M`` blockwise (nabla the time
    derivative of the coefficients).  Of its 2m exponents the 2n with the
    smallest imaginary parts are kept (the others are copies shifted by
    multiples of i omega_0) and ``mu = exp(lambda T)``.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    omega = np.broadcast_to(np.atleast_1d(np.asarray(omega, dtype=float)), X.shape[:1])
    n, m = hb.n, hb.m
    out = np.empty((X.shape[0], 2 * n), dtype=complex)
    D2 = np.kron(np.eye(hb.nc), hb.M)
    D2inv = np.kron(np.eye(hb.nc), np.linalg.inv(hb.M))
    Cb = np.kron(np.eye(hb.nc), hb.C)
    for p in range(X.shape[0]):
        w = float(omega[p])
        _, JX, _ = hb.residual_and_jacobians(X[p], w)
        nab = np.zeros((m, m))
        for k in range(1, hb.H + 1):
            wk = k * w / hb.nu
            ic, is_ = slice((2 * k - 1) * n, 2 * k * n), slice(2 * k * n, (2 * k + 1) * n)
            nab[ic, is_] = wk * np.eye(n)
            nab[is_, ic] = -wk * np.eye(n)
        D1 = 2 * D2 @ nab + Cb
        A = np.zeros((2 * m, 2 * m))
        A[:m, m:] = np.eye(m)
        A[m:, :m] = -D2inv @ JX
        A[m:, m:] = -D2inv @ D1
        lam = np.linalg.eigvals(A)
        lam = lam[np.argsort(np.abs(lam.imag), kind="stable")[: 2 * n]]
        mu = np.exp(lam * 2 * np.pi * hb.nu / w)
        out[p] = mu[np.argsort(-np.abs(mu))]
    return out


@dataclass(frozen=True)
class Stability:
    """Floquet multipliers of the points of a branch and how each was obtained.

    Attributes
    ----------
    multipliers : ndarray (P, 2n) complex
        The multipliers used for the labels, by decreasing modulus.
    method : list of str
        Per point: ``"hb-monodromy"`` (Magnus product on the HBM orbit) or
        ``"shooting"`` (monodromy on the true orbit, events at contact
        changes).
    hill_max : ndarray (P,)
        Largest |multiplier| of Hill's estimate (computed where contacts
        change and the HBM monodromy's is within :data:`HILL_WINDOW` of 1,
        except, with shooting, where it is within the margin of 1 and the
        point is shot whatever Hill says; elsewhere the HBM monodromy's).
    hb_max : ndarray (P,)
        Largest |multiplier| of the monodromy on the HBM orbit.
    contact_changes : ndarray (P,) of bool
        Whether a contact opens or closes along the orbit.
    shooting : dict
        Shooting diagnostics per point index (converged, residual, events).
    """

    multipliers: np.ndarray
    method: list
    hill_max: np.ndarray
    hb_max: np.ndarray
    contact_changes: np.ndarray
    shooting: dict

    @property
    def stable(self) -> np.ndarray:
        return np.abs(self.multipliers[:, 0]) <= 1 + STABILITY_TOL


def stability(
    hb: HarmonicBalance,
    X: np.ndarray,
    omega,
    *,
    steps: int | None = None,
    margin: float = 0.05,
    shooting: bool = True,
    progress=None,
) -> Stability:
    """Multipliers of the solutions ``X (P, m)`` at ``omega (P,)``: HBM monodromy, Hill's check, shooting.

    Parameters
    ----------
    margin : float
        A label is clear-cut when the largest |multiplier| is farther than
        this from 1 and Hill's estimate gives the same label; the others,
        where contacts change along the orbit, are decided by shooting.
    shooting : bool
        False: the HBM monodromy everywhere (the method before shooting).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    omega = np.broadcast_to(np.atleast_1d(np.asarray(omega, dtype=float)), X.shape[:1])
    mu = floquet_multipliers(hb, X, omega, steps)
    hb_max = np.abs(mu[:, 0])
    changes = hb.contact_changes(X)
    # Hill's estimate where a disagreement could matter: contacts changing and the label not far from 1.  With
    # shooting, the points within ``margin`` of 1 are shot whatever Hill says: there it decides nothing
    hill_max = hb_max.copy()
    distance = np.abs(hb_max - 1)
    window = (distance < HILL_WINDOW) & ((distance >= margin) if shooting else True)
    near = np.flatnonzero(changes & window)
    if near.size:
        hill_max[near] = np.abs(hill_multipliers(hb, X[near], omega[near])[:, 0])
    method = ["hb-monodromy"] * len(omega)
    diag = {}
    if shooting:
        from .shooting import shoot

        unclear = (np.abs(hb_max - 1) < margin) | ((hb_max > 1 + STABILITY_TOL) != (hill_max > 1 + STABILITY_TOL))
        todo = np.flatnonzero(changes & unclear)
        for i in todo:
            try:
                r = shoot(hb, X[i], float(omega[i]))
            except RuntimeError as exc:
                diag[int(i)] = {"error": str(exc)}
                continue
            mu[i] = r.multipliers
            method[i] = "shooting"
            diag[int(i)] = {
                "converged": r.converged,
                "residual": r.residual,
                "events": r.events,
                "newton_iterations": r.newton_iterations,
            }
            if progress is not None:
                progress.update(message=f"shooting {omega[i] / 2 / np.pi:.4g} Hz")
    return Stability(mu, method, hill_max, hb_max, changes, diag)


def _kind(mu: complex) -> str:
    if abs(mu.imag) <= 1e-7 * max(abs(mu), 1e-300):
        return "fold" if mu.real > 0 else "period-doubling"
    return "neimark-sacker"


def bifurcations(
    multipliers: np.ndarray, tangent_omega: np.ndarray | None = None, extended_det_sign: np.ndarray | None = None
) -> list:
    """Flag each point where stability changes since the previous one (None where it does not).

    Parameters
    ----------
    multipliers : ndarray (P, 2n)
    tangent_omega : ndarray (P,), optional
        Frequency component of the continuation tangent; a sign change is a
        fold.  With it, a real multiplier through +1 where the branch does
        not turn is a ``branch-point``.
    extended_det_sign : ndarray (P,), optional
        Sign of det [dR/dX dR/domega; t^T]; a change confirms a branch point
        (it keeps its sign through a fold).
    """
    mods = np.abs(multipliers)
    n_out = np.sum(mods > 1 + STABILITY_TOL, axis=1)
    P = len(multipliers)
    flags: list = [None] * P
    turns = set()
    if tangent_omega is not None:
        for i in range(1, P):
            if tangent_omega[i - 1] * tangent_omega[i] < 0:
                flags[i] = "fold"
                turns.add(i)
    for i in range(1, P):
        if n_out[i] == n_out[i - 1] or flags[i]:
            continue
        j = i if n_out[i] > n_out[i - 1] else i - 1
        outside = multipliers[j][mods[j] > 1 + STABILITY_TOL]
        kind = _kind(complex(outside[np.argmin(np.abs(outside))]))
        if kind == "fold" and any(abs(i - t) <= 2 for t in turns):
            continue  # the same fold, already seen as the turn of the branch
        if kind == "fold" and tangent_omega is not None:
            kind = "branch-point"  # through +1 without a turn of the branch
        flags[i] = kind
    if extended_det_sign is not None:
        # a sign change of the extended determinant without a multiplier crossing (e.g. a pair of branch
        # points within one step cancels in the count) is a branch point too
        for i in range(1, P):
            if (
                flags[i] is None
                and extended_det_sign[i] * extended_det_sign[i - 1] < 0
                and not any(abs(i - t) <= 1 for t in turns)
            ):
                flags[i] = "branch-point"
    return flags
