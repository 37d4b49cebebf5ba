"""Branch switching from a frequency response: the period-2T branches of its period doublings, and the branches
crossing it at its branch points.

Each new branch is continued within the frequency range and gets the
analysis of :func:`rbh.nonlinear.response.frequency_response` (stability,
bifurcation flags, convergence check); :func:`follow_period_doublings` and
:func:`follow_branch_points` attach them to the result they start from.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import InputError, NumericalWarning, user_stacklevel
from ..progress import Progress
from .continuation import Branch, continue_branch, corrector
from .hbm import HarmonicBalance, NewtonFailure
from .model import NonlinearModel
from .response import HBMResult, _assemble, harmonic_balance_problem, one_blas_thread

__all__ = ["branch_point_branch", "follow_branch_points", "follow_period_doublings", "period_doubling_branch"]


def _doubled(X1: np.ndarray, hb1: HarmonicBalance, hb2: HarmonicBalance) -> np.ndarray:
    """Coefficients of a period-T solution (fundamental omega) in the basis of omega / 2."""
    X1m = X1.reshape(hb1.nc, hb1.n)
    X2m = np.zeros((hb2.nc, hb2.n))
    X2m[0] = X1m[0]
    for k in range(1, min(hb1.H, hb2.H // 2) + 1):
        X2m[4 * k - 1], X2m[4 * k] = X1m[2 * k - 1], X1m[2 * k]
    return X2m.reshape(-1)


def _odd_rows(hb2: HarmonicBalance) -> np.ndarray:
    """Flat indices of the odd harmonics (the subharmonic content) of a nu = 2 problem."""
    c = [2 * k - 1 for k in range(1, hb2.H + 1, 2)] + [2 * k for k in range(1, hb2.H + 1, 2)]
    return np.array(sorted(ci * hb2.n + r for ci in c for r in range(hb2.n)))


def follow_period_doublings(model: NonlinearModel, result: HBMResult, fmin: float, fmax: float, **kw) -> HBMResult:
    """``result`` with the period-2T branches of its period doublings (those that can be followed)."""
    import dataclasses

    branches = []
    for p, k in enumerate(result.bifurcation):
        if k != "period-doubling":
            continue
        try:
            b = period_doubling_branch(model, result, p, fmin, fmax, **kw)
        except (InputError, NewtonFailure) as exc:
            warnings.warn(
                f"no period-2T branch followed from {result.f_hz[p]:.4g} Hz: {exc}",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
            continue
        # two period doublings joined by one period-2T branch give it twice: keep it once
        key = (b.f_hz.min(), b.f_hz.max(), b.harmonics[:, 1, :].max())
        if not any(
            np.allclose(key, (o.f_hz.min(), o.f_hz.max(), o.harmonics[:, 1, :].max()), rtol=1e-2) for o in branches
        ):
            branches.append(b)
    return dataclasses.replace(result, branches=branches)


@one_blas_thread
def period_doubling_branch(
    model: NonlinearModel,
    result: HBMResult,
    index: int,
    fmin: float,
    fmax: float,
    *,
    h_check: int | None = None,
    n_checks: int = 8,
    max_points: int = 2000,
    step: float | None = None,
    progress: bool | None = None,
) -> HBMResult:
    """The period-doubled branch born at the period doubling flagged at ``result`` point ``index``.

    Branch switching: the period-T solution is written in the basis of
    omega / 2 (``subharmonic = 2``, 2 H harmonics), where it has no odd
    harmonics.  At the period doubling the odd-harmonic block of the Jacobian
    (which decouples from the even one on that solution) is singular; its
    null vector is the direction of the new branch.  A corrector on the
    hyperplane normal to it, a small step away, lands on the subharmonic
    branch, which is continued away from the period-T branch until it leaves
    [fmin, fmax] or closes on it again (the odd harmonics fall back to zero,
    at the other period doubling).
    """
    if result.subharmonic != 1:
        raise InputError("subharmonic", result.subharmonic, "a period-1 branch to switch from")
    if not 0 < index < len(result) or result.bifurcation[index] != "period-doubling":
        raise InputError("index", index, "a point flagged 'period-doubling'")
    mode = result.mode
    hb1 = harmonic_balance_problem(model, result.H, 1, mode, int(result.info.get("time_samples", 0)) or None)
    hb2 = harmonic_balance_problem(model, 2 * result.H, 2, mode)
    x_ref, f_ref = result.continuation["x_ref_m"], result.continuation["f_ref_n"]
    # the point of the pair whose multiplier is nearest -1
    q = min((index - 1, index), key=lambda i: np.min(np.abs(result.multipliers[i] + 1)))
    w = 2 * np.pi * result.f_hz[q]
    X2, _ = hb2.solve(_doubled(result.X[q], hb1, hb2), w, x_ref, f_ref)
    odd = _odd_rows(hb2)
    _, JX, _ = hb2.residual_and_jacobians(X2, w)
    v = np.linalg.svd(JX[np.ix_(odd, odd)])[2][-1]
    span = abs(fmax - fmin) * 2 * np.pi
    d = np.zeros(hb2.m + 1)
    d[odd] = v
    Y0 = np.append(X2 / x_ref, w / span)
    t_start = time.perf_counter()
    found = None
    for h in (0.05, 0.02, 0.1, 0.01):
        try:
            Y, _, _ = corrector(hb2, Y0 + h * d, d, x_ref, span, f_ref, maxiter=30)
        except NewtonFailure:
            continue
        if np.linalg.norm(Y[odd]) > 0.1 * h:
            found = Y
            break
    if found is None:
        raise InputError(
            "index",
            index,
            "a period doubling from which a period-2T branch can be followed "
            "(the corrector returned to the period-T branch)",
        )
    Xs, ws = found[:-1] * x_ref, found[-1] * span

    def closes():
        """Stop where the odd harmonics fall back to a few per cent of their largest value on the way:
        the branch has returned to the period-T solution (at the other period doubling)."""
        top = {"odd": 0.0}

        def stop(X, omega):
            odd_norm = float(np.linalg.norm(X[odd]))
            top["odd"] = max(top["odd"], odd_norm)
            if odd_norm < 0.03 * top["odd"]:
                return "the period-2T branch closed on the period-T branch"
            return None

        return stop

    bar = Progress(None, "hbm (period 2T)", enabled=progress)
    # one direction suffices: through the period doubling the branch continues as its own copy shifted by T
    d_found = np.append((Xs - X2) / x_ref, (ws - w) / span)
    try:
        branch = continue_branch(
            hb2,
            Xs,
            ws,
            2 * np.pi * fmax,
            x_ref=x_ref,
            f_ref=f_ref,
            omega_ref=span,
            h_max=step,
            max_points=max_points,
            progress=bar,
            stop=closes(),
            tangent0=d_found / np.linalg.norm(d_found),
            bounds=(2 * np.pi * min(fmin, fmax), 2 * np.pi * max(fmin, fmax)),
        )
    except NewtonFailure as exc:
        raise InputError("index", index, f"a period doubling whose period-2T branch can be continued ({exc})") from None
    branch.extra["born_at_f_hz"] = float(result.f_hz[q])
    return _assemble(model, hb2, branch, mode, t_start, 2 * hb2.H if h_check is None else h_check, n_checks, None, bar)


@one_blas_thread
def branch_point_branch(
    model: NonlinearModel,
    result: HBMResult,
    index: int,
    fmin: float,
    fmax: float,
    *,
    max_points: int = 2000,
    step: float | None = None,
    h_check: int | None = 0,
    progress: bool | None = None,
    shooting: bool = True,
) -> HBMResult:
    """The branch crossing ``result`` at the branch point flagged at point ``index`` (e.g. the asymmetric one).

    See :func:`rbh.nonlinear.continuation.switch_branch`; the new branch is
    continued within [fmin, fmax] (Hz) and gets the same stability analysis.
    """
    if not 0 < index < len(result) or result.bifurcation[index] != "branch-point" or result.tangent is None:
        raise InputError("index", index, "a point flagged 'branch-point'")
    from .continuation import switch_branch

    hb = harmonic_balance_problem(
        model, result.H, result.subharmonic, result.mode, int(result.info.get("time_samples", 0)) or None
    )
    c = result.continuation
    branch = Branch(
        result.X,
        2 * np.pi * result.f_hz,
        result.tangent,
        result.iterations,
        c["x_ref_m"],
        c["omega_ref_rad_s"],
        c["f_ref_n"],
    )
    t_start = time.perf_counter()
    bar = Progress(None, "hbm (branch point)", enabled=progress)
    lo, hi = 2 * np.pi * min(fmin, fmax), 2 * np.pi * max(fmin, fmax)
    try:
        new = switch_branch(hb, branch, index, lo, hi, max_points=max_points, h_max=step, progress=bar)
    except NewtonFailure as exc:
        raise InputError("index", index, f"a branch point whose crossing branch can be followed ({exc})") from None
    new.extra["born_at_f_hz"] = float(result.f_hz[index])
    new.extra["reached_end"] = True
    return _assemble(model, hb, new, result.mode, t_start, h_check or 0, 8, None, bar, shooting=shooting)


def follow_branch_points(model: NonlinearModel, result: HBMResult, fmin: float, fmax: float, **kw) -> HBMResult:
    """``result`` with the branches crossing it at its branch points (those that can be followed)."""
    import dataclasses

    out = []
    for p, k in enumerate(result.bifurcation):
        if k != "branch-point":
            continue
        try:
            out.append(branch_point_branch(model, result, p, fmin, fmax, **kw))
        except (InputError, NewtonFailure) as exc:
            warnings.warn(
                f"no branch followed from the branch point at {result.f_hz[p]:.4g} Hz: {exc}",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
    return dataclasses.replace(result, crossing_branches=out)
