"""The analysis of a branch continued in a parameter: stability labels, amplitudes, AFT aliasing, convergence in H.

The frequency response's checks (:mod:`rbh.nonlinear.convergence`) and
stability analysis (:func:`rbh.nonlinear.stability.stability`) applied at
each point's own parameter value, for
:func:`rbh.nonlinear.parameter.parameter_response`.  The tolerances and
bounds are the frequency mode's, read from :mod:`rbh.nonlinear.response`
when the functions run (as that mode reads them).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import NumericalWarning, user_stacklevel
from .continuation import refine_fold
from .hbm import NewtonFailure, default_time_samples
from .stability import bifurcations, stability

__all__ = [
    "PointProgress",
    "branch_amplitudes",
    "branch_labels",
    "continued_with_aliasing_check",
    "h_convergence_at_values",
]


def h_convergence_at_values(prob, branch, A, flags, H2, x_ref, f_ref, n_checks=6, mu=None, shooting=True) -> dict:
    """Re-solve a few points (away from bifurcations, at their p) with ``H2`` harmonics: the change of the peaks,
    and with ``mu (P, 2n)`` (the branch's multipliers) of the largest |multiplier| and of the stability labels.

    The re-solved points get the same stability analysis as the branch
    (:func:`rbh.nonlinear.stability.stability`: HBM monodromy, Hill's check,
    shooting where contacts change and the label is not clear-cut)."""
    from .response import MAX_STABILITY_STEPS
    from .stability import STABILITY_TOL

    if not H2:
        return {}
    P = len(branch.omega)
    near = {j for i, k in enumerate(flags) if k for j in range(i - 2, i + 3)}
    idx = [i for i in sorted(set(np.linspace(0, P - 1, min(n_checks, P)).astype(int).tolist())) if i not in near]
    changes, at, per_point = [], [], []
    for i in idx:
        hb = prob.hb_at(branch.omega[i])
        hb2 = hb.with_harmonics(H2, n_time=max(hb.n_time, default_time_samples(H2, prob.base.contact.exponent)))
        try:
            X2, _ = hb2.solve(hb.padded(branch.X[i], H2), prob.omega, x_ref, f_ref)
        except NewtonFailure:
            continue
        A2 = hb2.peak_amplitudes(X2)
        changes.append(float(np.max(np.abs(A2 - A[i])) / max(float(np.max(A[i])), 1e-300)))
        at.append(float(branch.omega[i]))
        rec = {"value": float(branch.omega[i]), "relative_change": changes[-1]}
        if mu is not None:
            st2 = stability(
                hb2, X2[None], np.array([prob.omega]), steps=min(2 * hb2.n_time, MAX_STABILITY_STEPS), shooting=shooting
            )
            m1, m2 = float(np.abs(mu[i, 0])), float(np.abs(st2.multipliers[0, 0]))
            rec.update(
                {
                    "max_multiplier": m1,
                    "max_multiplier_check": m2,
                    "stable": bool(m1 <= 1 + STABILITY_TOL),
                    "stable_check": bool(m2 <= 1 + STABILITY_TOL),
                    "stability_method_check": st2.method[0],
                }
            )
        per_point.append(rec)
    if not changes:
        return {"H_check": H2, "points_checked": 0}
    j = int(np.argmax(changes))
    out = {
        "H": prob.H,
        "H_check": H2,
        "points_checked": len(changes),
        "max_relative_change": changes[j],
        "at_value": at[j],
        "per_point": per_point,
    }
    if mu is not None:
        out.update(
            {
                "max_multiplier_change": max(abs(r["max_multiplier_check"] - r["max_multiplier"]) for r in per_point),
                "labels_agree": all(r["stable"] == r["stable_check"] for r in per_point),
                "label_differences_at_value": [r["value"] for r in per_point if r["stable"] != r["stable_check"]],
            }
        )
    return out


def branch_labels(prob, branch, shooting):
    """Multipliers, methods, labels, extended-determinant signs, flags and (refined) bifurcation points."""
    from .response import extended_det_signs
    from .stability import STABILITY_TOL

    mus, methods = [], []
    for i in range(len(branch.omega)):
        st = stability(prob.hb_at(branch.omega[i]), branch.X[i : i + 1], np.array([prob.omega]), shooting=shooting)
        mus.append(st.multipliers[0])
        methods.append(st.method[0])
    mu = np.array(mus)
    stable = np.abs(mu[:, 0]) <= 1 + STABILITY_TOL
    det = extended_det_signs(prob, branch)
    flags = bifurcations(mu, branch.tangent[:, -1], det)
    points = []
    for i, k in enumerate(flags):
        if not k:
            continue
        rec = {"index": i, "kind": k, "value": float(branch.omega[i])}
        if k == "fold":
            got = refine_fold(prob, branch, i)
            if got is not None:
                rec.update({"value": got[1], "refined": True, "nearest_point_value": float(branch.omega[i])})
        points.append(rec)
    return mu, methods, stable, det, flags, points


def branch_amplitudes(prob, branch):
    """Peak amplitudes (P, n) at each point's p and the means (P, n)."""
    A = np.array([prob.hb_at(p).peak_amplitudes(X) for X, p in zip(branch.X, branch.omega, strict=True)])
    return A, branch.X.reshape(len(branch.omega), -1, prob.hb0.n)[:, 0, :]


def continued_with_aliasing_check(prob, run, n_time):
    """Run the continuation, doubling the AFT samples (up to the frequency mode's bound) until the retained
    harmonics of the nonlinear force change by at most the frequency mode's tolerance from N to 2N samples on a few
    points of the branch; ``n_time`` given: no adaptation.  Returns (branch, the checks made)."""
    from .response import ALIASING_TOLERANCE, MAX_TIME_SAMPLES, aliasing

    checks = []
    while True:
        branch = run()
        P = len(branch.omega)
        idx = sorted(set(np.linspace(0, P - 1, min(8, P)).astype(int).tolist()))
        a = max(aliasing(prob.hb_at(branch.omega[i]), branch.X[i : i + 1]) for i in idx)
        checks.append({"time_samples": prob.n_time, "relative_change": a})
        if n_time is not None or a <= ALIASING_TOLERANCE or 2 * prob.n_time > MAX_TIME_SAMPLES:
            break
        prob.with_time_samples(2 * prob.n_time)
    if checks[-1]["relative_change"] > ALIASING_TOLERANCE:
        warnings.warn(
            f"AFT aliasing: the nonlinear force's harmonics change by {checks[-1]['relative_change']:.2g} "
            f"(relative) from {prob.n_time} to {2 * prob.n_time} time samples; raise [nonlinear] time_samples",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    return branch, checks


class PointProgress:
    """Progress of the continuation without its frequency message (the continued value is not one)."""

    def __init__(self, bar, key):
        self.bar, self.key = bar, key

    def update(self, step=1, message=""):
        self.bar.update(step, message=f"continuing in {self.key}")
