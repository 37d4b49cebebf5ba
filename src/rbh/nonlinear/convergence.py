"""Checks of a continued harmonic-balance branch: convergence in H, AFT aliasing, extended-determinant signs.

:func:`h_convergence` re-solves points of a branch with more harmonics and
compares their amplitudes, largest Floquet multipliers and stability
labels; :func:`aliasing` compares the nonlinear force's retained harmonics
from N to 2N AFT samples; :func:`extended_det_signs` gives the sign of the
continuation's extended Jacobian at each point (its changes are branch
points).  Used by the frequency response (:mod:`rbh.nonlinear.response`)
and the parameter continuation (:mod:`rbh.nonlinear.parameter`), with the
tolerances and bounds defined here.
"""

from __future__ import annotations

import numpy as np

from .continuation import Branch, corrector
from .hbm import HarmonicBalance, NewtonFailure, default_time_samples
from .stability import STABILITY_TOL, stability

__all__ = [
    "ALIASING_TOLERANCE",
    "H_TOLERANCE",
    "MAX_STABILITY_STEPS",
    "MAX_TIME_SAMPLES",
    "aliasing",
    "extended_det_signs",
    "h_convergence",
]

#: relative change of the nonlinear force's retained harmonics from N to 2N AFT samples above which N is doubled
ALIASING_TOLERANCE = 1e-3

#: most AFT samples the aliasing check may raise N to
MAX_TIME_SAMPLES = 4096

#: default number of Magnus steps of the HBM monodromy is 2 N, at most this
MAX_STABILITY_STEPS = 2048

#: relative change of the peak amplitudes from H to H_check above which a warning is given
H_TOLERANCE = 0.01


def h_convergence(
    hb: HarmonicBalance, branch: Branch, H_check: int, indices, multipliers=None, shooting: bool = True
) -> dict:
    """Re-solve points of ``branch`` with ``H_check`` harmonics; the change of amplitudes, multipliers, labels.

    Each point is re-solved on the hyperplane through it normal to its
    tangent (so that points near folds are found too).  The change at a point
    is max over DOFs of |A_check - A| / max over DOFs of A.  With
    ``multipliers (P, 2n)`` (those of the branch), the stability of the
    re-solved points is computed the same way (:func:`stability`) and the
    largest |multiplier| and the labels are compared too.
    """
    hb2 = hb.with_harmonics(H_check, n_time=max(hb.n_time, default_time_samples(H_check)))
    changes = []
    X2s, w2s, kept = [], [], []
    A1 = hb.peak_amplitudes(branch.X[indices])
    for p, i in enumerate(indices):
        Yp = np.append(hb.padded(branch.X[i], H_check) / branch.x_ref, branch.omega[i] / branch.omega_ref)
        t = np.append(hb.padded(branch.tangent[i, :-1], H_check), branch.tangent[i, -1])
        t /= np.linalg.norm(t)
        try:
            Y, _, _ = corrector(hb2, Yp, t, branch.x_ref, branch.omega_ref, branch.f_ref, maxiter=30)
        except NewtonFailure:
            changes.append((float(branch.omega[i] / 2 / np.pi), float("inf")))
            continue
        A2 = hb2.peak_amplitudes(Y[:-1] * branch.x_ref)
        rel = float(np.max(np.abs(A2 - A1[p])) / max(np.max(A1[p]), 1e-300))
        changes.append((float(Y[-1] * branch.omega_ref / 2 / np.pi), rel))
        X2s.append(Y[:-1] * branch.x_ref)
        w2s.append(Y[-1] * branch.omega_ref)
        kept.append((p, i))
    worst = max(changes, key=lambda c: c[1])
    out = {
        "H": hb.H,
        "H_check": H_check,
        "max_relative_change": worst[1],
        "at_f_hz": worst[0],
        "points_checked": len(changes),
        "tolerance": H_TOLERANCE,
        "per_point": [{"f_hz": f, "relative_change": r} for f, r in changes],
    }
    if multipliers is not None and kept:
        st2 = stability(
            hb2, np.array(X2s), np.array(w2s), steps=min(2 * hb2.n_time, MAX_STABILITY_STEPS), shooting=shooting
        )
        m1 = np.abs(np.asarray(multipliers)[[i for _, i in kept], 0])
        m2 = np.abs(st2.multipliers[:, 0])
        s1, s2 = m1 <= 1 + STABILITY_TOL, m2 <= 1 + STABILITY_TOL
        for (p, _), a, b, meth in zip(kept, m1, m2, st2.method, strict=True):
            out["per_point"][p].update(
                {"max_multiplier": float(a), "max_multiplier_check": float(b), "stability_method_check": meth}
            )
        out.update(
            {
                "max_multiplier_change": float(np.max(np.abs(m2 - m1))),
                "labels_agree": bool(np.all(s1 == s2)),
                "label_differences_hz": [float(w2s[j] / 2 / np.pi) for j in np.flatnonzero(s1 != s2)],
            }
        )
    return out


def aliasing(hb: HarmonicBalance, X: np.ndarray) -> float:
    """Largest relative change of the retained harmonics of the nonlinear force from N to 2N AFT samples.

    Relative to the oscillating part of the force (harmonics 1..H) of each
    solution ``X (P, m)``; the mean carries the static load and would hide
    the error.  Small when N resolves the contact edges.
    """
    if hb.nonlinearity is None:
        return 0.0
    hb2 = hb.with_harmonics(hb.H, n_time=2 * hb.n_time)
    worst = 0.0
    for x in np.atleast_2d(X):
        F1 = hb.nonlinear_terms(x, jacobian=False)[0].reshape(hb.nc, hb.n)
        F2 = hb2.nonlinear_terms(x, jacobian=False)[0].reshape(hb.nc, hb.n)
        scale = max(float(np.linalg.norm(F2[1:])), 1e-9 * float(np.linalg.norm(F2)), 1e-300)
        worst = max(worst, float(np.linalg.norm(F1 - F2)) / scale)
    return worst


def extended_det_signs(hb: HarmonicBalance, branch: Branch) -> np.ndarray:
    """Sign of det [dR/dX dR/domega; t^T] (scaled as in the continuation) at each point of ``branch``.

    ``hb`` may be any problem with ``residual_and_jacobians(X, s)`` and ``m`` (a parameter continuation too).
    A branch that carries the signs from its continuation (``branch.det_sign``) is not re-evaluated."""
    signs = getattr(branch, "det_sign", None)
    if signs is not None and len(signs) == len(branch.omega):
        return np.asarray(signs, dtype=float)
    out = np.empty(len(branch.omega))
    for p, (X, w, t) in enumerate(zip(branch.X, branch.omega, branch.tangent, strict=True)):
        _, JX, Jw = hb.residual_and_jacobians(X, w)
        J = np.empty((hb.m + 1, hb.m + 1))
        J[:-1, :-1] = JX * (branch.x_ref / branch.f_ref)
        J[:-1, -1] = Jw * (branch.omega_ref / branch.f_ref)
        J[-1] = t
        out[p] = np.linalg.slogdet(J)[0]
    return out


def check_indices(hb, branch, n_checks) -> list:
    """Points of the convergence checks: evenly spread, plus the largest response."""
    P = len(branch.omega)
    A = hb.peak_amplitudes(branch.X)
    return sorted(set(np.linspace(0, P - 1, min(n_checks, P)).astype(int).tolist()) | {int(np.argmax(A.max(axis=1)))})
