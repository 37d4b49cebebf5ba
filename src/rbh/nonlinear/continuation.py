"""Pseudo-arclength continuation of harmonic-balance solutions in the excitation frequency.

Unknowns and residual are scaled, ``Y = [X / x_ref, omega / omega_ref]`` and
``R / f_ref``, so that one unit of arclength is comparable in amplitude and
frequency.  Each step:

1. predictor ``Y_p = Y + h t`` along the unit tangent ``t``;
2. corrector: Newton's method with a backtracking line search on
   ``[R(Y); t . (Y - Y_p)] = 0`` — the point is sought on the hyperplane
   normal to the tangent, so turning points (folds) are passed;
3. new tangent from ``[dR/dY; t_old^T] t_new = [0; 1]`` (keeps the
   orientation), normalised;
4. step control: ``h`` scaled by ``(n_target / n_iter)^(1/2)`` within
   [0.5, 2], halved on a failed corrector or on a tangent turning by more than
   ``max_angle``, bounded by ``[h_min, h_max]``;
5. kinks: where a contact opens or closes the branch of a non-smooth
   nonlinearity (exponent 1, or the cage-averaged onset) has a corner — the
   tangent jumps by the same angle however small the step.  A smooth curve
   turns by an angle proportional to the step, so when a halved step still
   turns by more than 3/4 of the angle of the step before (and the corrector
   converged both times) the corner is accepted as a ``kink`` and recorded
   (``Branch.extra["kinks_hz"]``).

References: E. L. Allgower, K. Georg, *Introduction to Numerical Continuation
Methods*, SIAM 2003 (ch. 2); M. Krack, J. Gross, *Harmonic Balance for
Nonlinear Vibration Problems*, Springer 2019 (ch. 4).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import NumericalWarning, user_stacklevel
from .hbm import HarmonicBalance, NewtonFailure, _solve

__all__ = ["Branch", "branch_point_direction", "continue_branch", "refine_fold", "switch_branch"]


@dataclass
class Branch:
    """Points of a continued branch in continuation order (unscaled).

    Attributes
    ----------
    X : ndarray (P, m)
        Fourier coefficients (m).
    omega : ndarray (P,)
        Excitation frequency, rad/s.
    tangent : ndarray (P, m + 1)
        Unit tangent in the scaled variables.
    iterations : ndarray (P,)
        Corrector iterations.
    stopped : str
        Why the continuation ended.
    """

    X: np.ndarray
    omega: np.ndarray
    tangent: np.ndarray
    iterations: np.ndarray
    x_ref: float
    omega_ref: float
    f_ref: float
    stopped: str = ""
    steps_rejected: int = 0
    extra: dict = field(default_factory=dict)
    #: sign of det [dR/dY; t^T] at each point (scaled), from the continuation's own augmented Jacobians
    det_sign: np.ndarray | None = None


def _augmented(hb: HarmonicBalance, Y, t, Yp, x_ref, w_ref, f_ref, jac=True):
    X, w = Y[:-1] * x_ref, Y[-1] * w_ref
    if not jac:
        R = hb.residual(X, w) / f_ref
        return np.append(R, t @ (Y - Yp)), None, None
    R, JX, Jw = hb.residual_and_jacobians(X, w)
    G = np.append(R / f_ref, t @ (Y - Yp))
    J = np.empty((Y.size, Y.size))
    J[:-1, :-1] = JX * (x_ref / f_ref)
    J[:-1, -1] = Jw * (w_ref / f_ref)
    J[-1] = t
    return G, J, (JX, Jw)


def corrector(hb: HarmonicBalance, Yp, t, x_ref, w_ref, f_ref, tol=1e-9, maxiter=10):
    """Newton on the hyperplane through ``Yp`` normal to ``t``; returns (Y, J, iterations)."""
    Y = Yp.copy()
    G, J, _ = _augmented(hb, Y, t, Yp, x_ref, w_ref, f_ref)
    norm = np.linalg.norm(G)
    for it in range(1, maxiter + 1):
        dY = _solve(J, -G)
        if not np.all(np.isfinite(dY)):
            raise NewtonFailure("singular augmented Jacobian")
        # the full step is nearly always taken, and the Jacobian is needed where it is taken (the next
        # iteration, or the tangent after the last): the full step is evaluated with its Jacobian at once,
        # the backtracking steps (if any) with the residual alone
        lam = 1.0
        Yn = Y + dY
        Gn, Jn, _ = _augmented(hb, Yn, t, Yp, x_ref, w_ref, f_ref)
        nn = np.linalg.norm(Gn)
        if not (nn <= (1 - 1e-4) * norm or nn < tol):
            Jn = None
            lam = 0.5
            for _ in range(11):
                Yn = Y + lam * dY
                Gn, _, _ = _augmented(hb, Yn, t, Yp, x_ref, w_ref, f_ref, jac=False)
                nn = np.linalg.norm(Gn)
                if nn <= (1 - 1e-4 * lam) * norm or nn < tol:
                    break
                lam *= 0.5
        Y, norm = Yn, nn
        step = lam * np.linalg.norm(dY)
        if Jn is None:
            G, J, _ = _augmented(hb, Y, t, Yp, x_ref, w_ref, f_ref)
        else:
            G, J = Gn, Jn
        if norm < tol and step < tol * max(1.0, np.linalg.norm(Y)):
            return Y, J, it
    raise NewtonFailure(f"corrector did not converge (residual {norm:.3g})")


def tangent_from(J: np.ndarray, t_old: np.ndarray) -> np.ndarray:
    """Unit tangent: ``[dR/dY; t_old] t = [0; 1]`` with ``J`` the augmented Jacobian (last row replaced)."""
    A = J.copy()
    A[-1] = t_old
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = _solve(A, rhs)
    return t / np.linalg.norm(t)


def _land(hb, Xs, ws, ts, its, omega_end, x_ref, w_ref, f_ref, tol, signs=None):
    """Replace the point that overshot omega_end by the solution at omega_end (if Newton finds it)."""
    w1, w2 = ws[-2], ws[-1]
    if w2 == omega_end or w1 == w2:
        return
    a = (omega_end - w1) / (w2 - w1)
    if not 0.0 <= a <= 1.0:
        return
    guess = (1 - a) * Xs[-2] + a * Xs[-1]
    try:
        X, it = hb.solve(guess, omega_end, x_ref, f_ref, tol=tol)
    except NewtonFailure:
        return
    Y = np.append(X / x_ref, omega_end / w_ref)
    _, J, _ = _augmented(hb, Y, ts[-1], Y, x_ref, w_ref, f_ref)
    t = tangent_from(J, ts[-1])
    if t @ ts[-1] < 0.9:  # not the same branch
        return
    Xs[-1], ws[-1], ts[-1], its[-1] = X, omega_end, t, it
    if signs is not None:
        signs[-1] = float(np.linalg.slogdet(J)[0])


def continue_branch(
    hb: HarmonicBalance,
    X0: np.ndarray,
    omega0: float,
    omega_end: float,
    *,
    x_ref: float,
    f_ref: float,
    omega_ref: float | None = None,
    h0: float | None = None,
    h_max: float | None = None,
    h_min: float | None = None,
    max_points: int = 5000,
    n_target: int = 4,
    max_angle: float = math.radians(20.0),
    tol: float = 1e-9,
    progress=None,
    stop=None,
    tangent0: np.ndarray | None = None,
    bounds: tuple[float, float] | None = None,
    kinks: bool = True,
) -> Branch:
    """Continue the periodic solution from (X0, omega0) towards omega_end.

    Parameters
    ----------
    hb : HarmonicBalance
    X0 : ndarray (m,)
        A converged (or nearly converged) solution at omega0.
    omega0, omega_end : float
        Start and end excitation frequencies, rad/s (either direction).
    x_ref, f_ref : float
        Displacement (m) and force (N) scales.
    omega_ref : float, optional
        Frequency scale, rad/s (default |omega_end - omega0|: the whole range
        is one unit of arclength).
    h0, h_max, h_min : float, optional
        Initial, largest and smallest steps in scaled arclength (defaults
        1/100, 1/50 and 1e-6 of the range).
    max_points : int
        Stop after this many points.
    n_target : int
        Desired corrector iterations per step.
    max_angle : float
        Largest accepted turn of the tangent per step, rad (except at a
        detected kink).
    kinks : bool
        Accept corners of the branch (see the module docstring).
    stop : callable, optional
        ``stop(X, omega) -> str or None``: end the branch at a point (the
        string says why).
    tangent0 : ndarray (m + 1,), optional
        Initial direction in the scaled variables (default: dX/domega
        towards omega_end), e.g. the direction of a bifurcating branch.
    bounds : (float, float), optional
        Stop when omega leaves [lo, hi] (rad/s) instead of at omega_end.

    Returns
    -------
    Branch
    """
    span = abs(omega_end - omega0)
    w_ref = omega_ref or span
    h_max = h_max or 1.0 / 50
    h = min(h0 or 1.0 / 100, h_max)
    h_min = h_min or 1e-6
    direction = math.copysign(1.0, omega_end - omega0)

    X, it0 = hb.solve(X0, omega0, x_ref, f_ref)
    Y = np.append(X / x_ref, omega0 / w_ref)
    # first tangent: dX/domega from the Jacobians, pointing towards omega_end
    if tangent0 is None:
        _, JX, Jw = hb.residual_and_jacobians(X, omega0)
        dX = _solve(JX, -Jw)
        t = np.append(dX * (w_ref / x_ref), 1.0) * direction
    else:
        Y0 = np.append(X / x_ref, omega0 / w_ref)
        _, J, _ = _augmented(hb, Y0, tangent0, Y0, x_ref, w_ref, f_ref)
        t = tangent_from(J, tangent0)
    t /= np.linalg.norm(t)
    Y0 = np.append(X / x_ref, omega0 / w_ref)
    signs = [float(np.linalg.slogdet(_augmented(hb, Y0, t, Y0, x_ref, w_ref, f_ref)[1])[0])]
    Xs, ws, ts, its = [X.copy()], [omega0], [t.copy()], [it0]
    rejected = 0
    stopped = "reached the end frequency"
    kink_hz, kink_deg = [], []
    last_angle = None  # turn of the last step rejected for its angle (corrector converged), rad
    while True:
        if len(Xs) >= max_points:
            stopped = f"reached max_points = {max_points}"
            break
        try:
            Yn, J, it = corrector(hb, Y + h * t, t, x_ref, w_ref, f_ref, tol=tol)
            tn = tangent_from(J, t)
            angle = math.acos(max(-1.0, min(1.0, float(tn @ t))))
            ok = angle <= max_angle
            if not ok and kinks and last_angle is not None and angle > 0.75 * last_angle:
                # the turn does not shrink with the step: a corner, converged on both sides
                ok = True
                kink_hz.append(float(Yn[-1] * w_ref / 2 / np.pi))
                kink_deg.append(math.degrees(angle))
            last_angle = None if ok else angle
        except NewtonFailure:
            ok, it, last_angle = False, None, None
        if not ok:
            rejected += 1
            h *= 0.5
            if h < h_min:
                stopped = f"step below h_min at {Y[-1] * w_ref / 2 / np.pi:.6g} Hz"
                warnings.warn(
                    f"harmonic-balance continuation stopped at {Y[-1] * w_ref / 2 / np.pi:.6g} Hz: "
                    "the corrector fails even with the smallest step",
                    NumericalWarning,
                    stacklevel=user_stacklevel(),
                )
                break
            continue
        Y, t = Yn, tn
        # det [dR/dY; t_new] = det [dR/dY; t_old] |u| with u the unnormalised tangent (t_old . u = 1): the
        # corrector's Jacobian J (last row t_old) has the sign of the extended determinant at the new point
        signs.append(float(np.linalg.slogdet(J)[0]))
        w = Y[-1] * w_ref
        Xs.append(Y[:-1] * x_ref)
        ws.append(w)
        ts.append(t.copy())
        its.append(it)
        if progress is not None:
            progress.update(message=f"{w / 2 / np.pi:.4g} Hz")
        if bounds is not None:
            if not bounds[0] <= w <= bounds[1]:
                stopped = "left the frequency range"
                _land(hb, Xs, ws, ts, its, bounds[0] if w < bounds[0] else bounds[1], x_ref, w_ref, f_ref, tol, signs)
                break
        elif (w - omega_end) * direction >= 0:
            _land(hb, Xs, ws, ts, its, omega_end, x_ref, w_ref, f_ref, tol, signs)
            break
        elif (w - omega0) * direction < -0.05 * span:
            stopped = "the branch turned back below the start frequency"
            break
        why = stop(Xs[-1], w) if stop is not None else None
        if why:
            stopped = why
            break
        h = min(h_max, max(h_min, h * min(2.0, max(0.5, math.sqrt(n_target / max(it, 1))))))
    extra = {"kinks_hz": kink_hz, "kink_angles_deg": kink_deg, "max_angle_deg": math.degrees(max_angle)}
    return Branch(
        np.array(Xs),
        np.array(ws),
        np.array(ts),
        np.array(its),
        x_ref,
        w_ref,
        f_ref,
        stopped,
        rejected,
        extra,
        np.array(signs),
    )


def refine_fold(hb: HarmonicBalance, branch: Branch, i: int, tol: float = 1e-10, maxiter: int = 30):
    """The turning point between points ``i - 1`` and ``i`` of ``branch``: (X, omega) with d omega / ds = 0.

    Secant (Illinois) iteration on the frequency component of the tangent,
    phi(s), along the chord between the two points: each evaluation is a
    corrector on the hyperplane normal to the chord through ``Y_{i-1} + s
    (Y_i - Y_{i-1})`` and the tangent of the point found.  phi changes sign
    at the fold; the result is the fold to the corrector's tolerance instead
    of the nearest continuation point.

    Returns
    -------
    (ndarray (m,), float) or None
        None if a corrector fails.
    """
    x_ref, w_ref, f_ref = branch.x_ref, branch.omega_ref, branch.f_ref
    Y0 = np.append(branch.X[i - 1] / x_ref, branch.omega[i - 1] / w_ref)
    Y1 = np.append(branch.X[i] / x_ref, branch.omega[i] / w_ref)
    d = Y1 - Y0
    d /= np.linalg.norm(d)
    t_prev = branch.tangent[i - 1]

    def phi(s):
        Y, J, _ = corrector(hb, Y0 + s * (Y1 - Y0), d, x_ref, w_ref, f_ref, tol=tol, maxiter=30)
        return float(tangent_from(J, t_prev)[-1]), Y

    a, b = 0.0, 1.0
    fa, fb = float(branch.tangent[i - 1, -1]), float(branch.tangent[i, -1])
    if fa * fb > 0:
        return None
    Y = Y1
    try:
        for _ in range(maxiter):
            c = b - fb * (b - a) / (fb - fa)
            fc, Y = phi(c)
            if abs(fc) < 1e-12 or abs(c - b) < 1e-12:
                break
            if fc * fb < 0:
                a, fa = b, fb
            else:
                fa *= 0.5  # Illinois: the end kept twice in a row counts half
            b, fb = c, fc
    except NewtonFailure:
        return None
    return Y[:-1] * x_ref, float(Y[-1] * w_ref)


def branch_point_direction(hb: HarmonicBalance, branch: Branch, i: int) -> np.ndarray:
    """Direction (scaled, unit) of the branch crossing ``branch`` at the branch point flagged at point ``i``.

    At a simple branch point the extended Jacobian [dR/dX dR/domega] (m x
    m+1) has a two-dimensional null space: the tangent of the branch
    followed and that of the crossing branch.  Near it, the two right
    singular vectors of the smallest singular values span it; of these, the
    direction orthogonal to the current tangent is returned (for a
    symmetry-breaking point, the asymmetric one).
    """
    j = min((i - 1, i), key=lambda p: _smallest_singular(hb, branch, p))
    X, w, t = branch.X[j], branch.omega[j], branch.tangent[j]
    _, JX, Jw = hb.residual_and_jacobians(X, w)
    J = np.column_stack([JX * (branch.x_ref / branch.f_ref), Jw * (branch.omega_ref / branch.f_ref)])
    V = np.linalg.svd(J)[2][-2:]
    cand = [v - (v @ t) * t for v in V]
    d = max(cand, key=np.linalg.norm)
    return d / np.linalg.norm(d), j


def _smallest_singular(hb, branch, p):
    _, JX, Jw = hb.residual_and_jacobians(branch.X[p], branch.omega[p])
    J = np.column_stack([JX * (branch.x_ref / branch.f_ref), Jw * (branch.omega_ref / branch.f_ref)])
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def switch_branch(
    hb: HarmonicBalance,
    branch: Branch,
    i: int,
    omega_lo: float,
    omega_hi: float,
    *,
    max_points: int = 2000,
    h_max: float | None = None,
    progress=None,
) -> Branch:
    """Continue the branch that crosses ``branch`` at the branch point flagged at point ``i``.

    A corrector on the hyperplane normal to the crossing direction
    (:func:`branch_point_direction`), a small step along it, lands on the
    other branch (for a symmetry-breaking point: the asymmetric solution);
    it is continued from there, away from the branch point, until it leaves
    [omega_lo, omega_hi] (rad/s) or ``max_points``.

    Raises
    ------
    NewtonFailure
        When no step lands off the original branch.
    """
    d, j = branch_point_direction(hb, branch, i)
    x_ref, w_ref, f_ref = branch.x_ref, branch.omega_ref, branch.f_ref
    Y0 = np.append(branch.X[j] / x_ref, branch.omega[j] / w_ref)
    found = None
    for h in (0.02, 0.05, 0.01, 0.1, 0.005, 0.002, 0.001):
        try:
            Y, _, _ = corrector(hb, Y0 + h * d, d, x_ref, w_ref, f_ref, maxiter=30)
        except NewtonFailure:
            continue
        # the hyperplane is normal to the crossing direction, which is orthogonal to the original branch there:
        # a solution near the branch point on it is on the crossing branch (the original one is a distance
        # ~ sqrt(h) or more away along its own curve)
        if np.linalg.norm(Y - Y0) < 3 * h:
            found = Y
            break
    if found is None:
        raise NewtonFailure("no solution off the branch near the branch point")
    t0 = found - Y0
    t0 /= np.linalg.norm(t0)
    return continue_branch(
        hb,
        found[:-1] * x_ref,
        found[-1] * w_ref,
        omega_hi,
        x_ref=x_ref,
        f_ref=f_ref,
        omega_ref=w_ref,
        h_max=h_max,
        max_points=max_points,
        progress=progress,
        tangent0=t0,
        bounds=(omega_lo, omega_hi),
    )
