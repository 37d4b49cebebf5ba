"""An embedded Runge-Kutta loop for one small second-order ODE, restarted at sign changes of contact gaps.

The shooting (:mod:`rbh.nonlinear.shooting`) integrates the 2n-state
equations of motion over one period a dozen times per stability run, with
a right-hand side of a few tens of microseconds.  scipy's ``solve_ivp``
costs about as much again per call in its own machinery (wrappers, event
objects, dense-output objects, the initial-step selection at every restart
after a contact change), so this module runs the same scheme without it:

* Dormand and Prince's 8(5,3) pair (the coefficients of scipy's DOP853, read
  from the public class attributes of ``scipy.integrate.DOP853``; Hairer,
  Norsett, Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
  Springer 1993, II.5 and II.10), with the same error norm and step-size
  controller as scipy's ``DOP853``;
* contact changes: after every accepted step the gaps are evaluated at its
  end; where one changed sign, its root in the step is located on the
  quintic Hermite interpolant of the displacement (values, velocities and
  accelerations at both ends: error O(h^6)), and the step is *taken again*
  from its start to that root, so that no accepted step straddles the kink
  of the contact law and the state at the change is the integrator's own,
  not an interpolated one;
* dense output of the displacement on each smooth segment between contact
  changes by the same quintic Hermite pieces (for the Magnus monodromy on
  the integrated orbit).

The state is ``y = [q, v]`` with ``q' = v`` (``n`` displacements); the
right-hand side returns ``[v, a]``.  The module is tested against
``solve_ivp`` (DOP853, rtol 1e-10) on the bearing orbit with its contact
changes and against the closed-form response of a forced linear oscillator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

__all__ = ["HermiteDense", "PiecewiseRun", "dop853_tableau", "integrate_piecewise"]

#: the public class attributes of ``scipy.integrate.DOP853`` the loop needs (scipy >= 1.11 has them all)
TABLEAU_ATTRIBUTES = ("n_stages", "A", "B", "C", "E3", "E5")


def dop853_tableau(solver=DOP853) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Butcher tableau of Dormand and Prince's 8(5,3) pair as scipy's ``DOP853`` class carries it.

    Parameters
    ----------
    solver : type
        The solver class to read (``scipy.integrate.DOP853``; a parameter so
        that the error for a scipy without these attributes can be tested).

    Returns
    -------
    n_stages : int
        Stages of one step (12; the right-hand side at the step's end is
        the first stage of the next, "first same as last").
    A : ndarray (n_stages, n_stages)
        Stage coefficients (strictly lower triangular).
    B : ndarray (n_stages,)
        Weights of the 8th-order solution.
    C : ndarray (n_stages,)
        Nodes.
    E3, E5 : ndarray (n_stages + 1,)
        Error estimators of 3rd and 5th order (the last entry weighs the
        right-hand side at the step's end).

    Raises
    ------
    ImportError
        The class lacks one of the attributes (a scipy that changed them):
        the message names the missing ones and the scipy version.
    """
    missing = [name for name in TABLEAU_ATTRIBUTES if not hasattr(solver, name)]
    if missing:
        import scipy

        raise ImportError(
            f"rbh.nonlinear.integrator needs the Dormand-Prince coefficients of scipy.integrate.DOP853 "
            f"(class attributes {', '.join(TABLEAU_ATTRIBUTES)}); scipy {scipy.__version__} lacks "
            f"{', '.join(missing)}: install a scipy that has them (1.11 to 1.17 do)"
        )
    s = int(solver.n_stages)
    A, B, C = (np.asarray(x, dtype=float) for x in (solver.A, solver.B, solver.C))
    E3, E5 = (np.asarray(x, dtype=float) for x in (solver.E3, solver.E5))
    shapes = {"A": (A.shape, (s, s)), "B": (B.shape, (s,)), "C": (C.shape, (s,))}
    shapes.update({"E3": (E3.shape, (s + 1,)), "E5": (E5.shape, (s + 1,))})
    wrong = [f"{k} {got} (expected {want})" for k, (got, want) in shapes.items() if got != want]
    if wrong:
        raise ImportError(f"scipy.integrate.DOP853's coefficients have unexpected shapes: {'; '.join(wrong)}")
    return s, A, B, C, E3, E5


_S, _A, _B, _C, _E3, _E5 = dop853_tableau()
# per stage: its row of A and its node as Python floats (numpy scalars cost more per operation)
_ROWS = [np.ascontiguousarray(_A[s, :s]) for s in range(_S)]
_NODES = [float(c) for c in _C]

#: step-size controller of scipy's DOP853 (Hairer's): safety factor, bounds of the change per step
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / 8.0  # the error estimate is of order 7

#: largest number of attempted steps of one integration (a runaway step-size collapse is an error, not a hang)
MAX_STEPS = 200_000


class HermiteDense:
    """Displacement ``q(t)`` on one smooth segment: quintic Hermite pieces between the accepted steps.

    Parameters
    ----------
    t : ndarray (k + 1,)
        Step ends, increasing.
    q, v, a : ndarray (k + 1, n)
        Displacement, velocity and acceleration there.

    ``self(t)`` returns ``q`` at the times ``t (N,)`` as an (n, N) array
    (the layout of scipy's dense output, so that callers can use either).
    """

    def __init__(self, t, q, v, a):
        self.t = np.asarray(t, dtype=float)
        self.q, self.v, self.a = (np.asarray(x, dtype=float) for x in (q, v, a))

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = (self.t[i + 1] - self.t[i])[:, None]
        return _hermite(
            ((t - self.t[i])[:, None] / h),
            h,
            self.q[i],
            self.v[i],
            self.a[i],
            self.q[i + 1],
            self.v[i + 1],
            self.a[i + 1],
        ).T


def _hermite(s, h, q0, v0, a0, q1, v1, a1):
    """Quintic Hermite interpolant at the fractions ``s`` of a step ``h``: exact for polynomials of degree 5."""
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5)
    h21 = 0.5 * (s3 - 2 * s4 + s5)
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    return h00 * q0 + h01 * q1 + h * (h10 * v0 + h11 * v1) + h * h * (h20 * a0 + h21 * a1)


@dataclass(frozen=True)
class PiecewiseRun:
    """Result of :func:`integrate_piecewise`.

    Attributes
    ----------
    y : ndarray (2n,)
        State at the end time.
    events : int
        Contact changes located (restarts).
    segments : list of (t_a, t_b, HermiteDense)
        The smooth pieces between contact changes, in time order (with
        ``dense``; else empty).
    nfev : int
        Right-hand-side evaluations.
    steps : int
        Accepted steps (the re-taken steps to the contact changes included).
    rejected : int
        Rejected steps.
    """

    y: np.ndarray
    events: int
    segments: list
    nfev: int
    steps: int
    rejected: int


def _error_norm(K, h, scale):
    """Hairer's DOP853 error norm (scipy's): the 5th-order estimate damped by the 3rd-order one."""
    e5 = (_E5 @ K) / scale
    e3 = (_E3 @ K) / scale
    n5, n3 = float(e5 @ e5), float(e3 @ e3)
    if n5 == 0.0 and n3 == 0.0:
        return 0.0
    return abs(h) * n5 / np.sqrt((n5 + 0.01 * n3) * scale.size)


def integrate_piecewise(
    fun,
    t0: float,
    t1: float,
    y0: np.ndarray,
    *,
    rtol: float,
    atol,
    gaps=None,
    gap_tol: float = 0.0,
    max_events: int = 400,
    dense: bool = False,
    h0: float | None = None,
) -> PiecewiseRun:
    """Integrate ``y' = fun(t, y)``, ``y = [q, v]``, from ``t0`` to ``t1`` with restarts at gap sign changes.

    Parameters
    ----------
    fun : callable
        ``fun(t, y (2n,)) -> (2n,)`` with ``[v, a]``: the first half of the
        state is the displacement, whose derivative is the second half.
    rtol, atol : float, float or ndarray (2n,)
        Tolerances of the error control (as scipy's ``DOP853``).
    gaps : callable, optional
        ``gaps(t, q (n,)) -> (k,)``: a sign change of one of them is a
        contact change (the law is not smooth there).
    gap_tol : float
        Gaps within this of zero at a located change change side with it
        (e.g. pairs symmetric about the load line).
    max_events : int
        Contact changes located before the rest is integrated without
        events.
    dense : bool
        Keep the displacement's dense output per smooth segment.
    h0 : float, optional
        First trial step (default a 64th of the interval).

    Raises
    ------
    RuntimeError
        The step size collapses (a non-finite right-hand side or more than
        :data:`MAX_STEPS` attempts).
    """
    y = np.array(y0, dtype=float)
    d = y.size
    n = d // 2
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (d,))
    span = t1 - t0
    t = float(t0)
    h = float(h0) if h0 else span / 64.0
    K = np.empty((_S + 1, d))
    f = np.asarray(fun(t, y), dtype=float)
    nfev, steps, rejected, events = 1, 0, 0, 0
    k = 0
    side = np.zeros(0, dtype=bool)
    if gaps is not None:
        g = np.asarray(gaps(t, y[:n]), dtype=float)
        k = g.size
        # the side of each gap: a change is the end of a step on the other side
        side = g >= 0
    # the last accepted step size per contact state (the sides of the gaps): after a change the step starts
    # from the one last accepted in the state entered, since the contact stiffness changes the time scale
    memory = {}
    segments = []
    seg_t, seg_q, seg_v, seg_a = [t], [y[:n].copy()], [y[n:].copy()], [f[n:].copy()]
    t_end_tol = 1e-14 * abs(span)
    rejected_last = False
    # a step to a contact change: "exact" (its root on the interpolant of an accepted step: the step is taken
    # again to it) or "guess" (from a rejected step, or a secant after a guess fell short); the free step size
    # to go on with after it, the gap that changes there, and that gap at the guessing step's start
    kind, target, h_keep, pending, t_guess, g_guess = None, 0.0, h, -1, t, 0.0

    def arrive():
        """The change reached: its gap (and any that change with it) on the other side, a new segment."""
        nonlocal events, seg_t, seg_q, seg_v, seg_a, h
        _flip(side, gaps, t, y[:n], pending, gap_tol)
        events += 1
        _close(segments, seg_t, seg_q, seg_v, seg_a, dense)
        seg_t, seg_q, seg_v, seg_a = [t], [y[:n].copy()], [y[n:].copy()], [f[n:].copy()]
        h = min(h_keep, memory.get(side.tobytes(), h_keep))

    while True:
        if steps + rejected > MAX_STEPS:
            raise RuntimeError(f"integration: more than {MAX_STEPS} steps from t = {t0:g} to {t1:g}")
        h = target - t if kind else min(h, t1 - t)
        # one DOP853 step
        K[0] = f
        for s in range(1, _S):
            K[s] = fun(t + _NODES[s] * h, y + h * (_ROWS[s] @ K[:s]))
        y_new = y + h * (_B @ K[:_S])
        f_new = np.asarray(fun(t + h, y_new), dtype=float)
        K[_S] = f_new
        nfev += _S
        scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
        err = _error_norm(K, h, scale)
        if not np.isfinite(err):
            raise RuntimeError(f"integration: non-finite state at t = {t + h:g}")
        # a contact change inside the step: its time from the interpolant of the step (accurate when the step
        # is accepted, a first guess when it is rejected, which near a change is mostly because of the kink)
        change = None
        if k and kind != "exact" and events < max_events:
            change = _first_change(gaps, side, t, h, y, f, y_new, f_new, n)
        if err > 1.0 and kind != "exact":
            # rejected (a step re-taken to an exact change is shorter than an accepted one: always taken)
            rejected += 1
            if kind is None and change is not None and change[0] * h > t_end_tol:
                # (a guess is made from a free step only: a rejected guess is too long for the smooth part)
                h_keep = h
                kind, target, pending = "guess", t + change[0] * h, change[1]
                t_guess, g_guess = t, _gap(gaps, t, y[:n], pending)
                continue
            kind = None
            h *= max(_MIN_FACTOR, _SAFETY * err**_EXPONENT)
            rejected_last = True
            if abs(h) < 1e-15 * abs(span):
                raise RuntimeError(f"integration: step size collapsed at t = {t:g}")
            continue
        if kind == "guess":
            # how far the guess is from the change: a secant on the gap from the guessing step's start; within
            # a millionth of the free step it is taken as reached (what a step then straddles is negligible)
            g_end = _gap(gaps, t + h, y_new[:n], pending)
            slope = (g_end - g_guess) / (t + h - t_guess)
            dt = -g_end / slope if slope != 0.0 else math.inf
            near = abs(dt) <= 1e-6 * h_keep
            if change is not None and change[0] * h > t_end_tol and (not near or change[1] != pending):
                # past it: the step is taken again to the change's root on this step's interpolant
                kind, target, pending = "exact", t + change[0] * h, change[1]
                continue
            steps += 1
            t, y, f = t + h, y_new, f_new
            _append(dense, seg_t, seg_q, seg_v, seg_a, t, y, f, n)
            if near or change is not None:
                kind = None
                arrive()
            elif 0.0 < dt < min(h_keep, t1 - t):
                # short of it: a secant step
                target, t_guess, g_guess = t + dt, t, g_end  # the next secant through this point
            else:
                kind, h = None, h_keep
            rejected_last = False
            if t1 - t <= t_end_tol:
                break
            continue
        if change is not None:
            if change[0] * h > t_end_tol:
                # take the step again, to the change: no accepted step straddles the kink of the law
                kind, target, h_keep, pending = "exact", t + change[0] * h, h, change[1]
                continue
            # the change is at the step's start: only the side changes, and the step is taken again
            pending, h_keep = change[1], h
            arrive()
            continue
        # accept
        steps += 1
        if kind is None:
            memory[side.tobytes()] = h
        t, y, f = t + h, y_new, f_new
        _append(dense, seg_t, seg_q, seg_v, seg_a, t, y, f, n)
        if kind == "exact":
            kind = None
            arrive()
            rejected_last = False
            if t1 - t <= t_end_tol:
                break
            continue
        if t1 - t <= t_end_tol:
            break
        factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err**_EXPONENT)
        if rejected_last:
            factor = min(1.0, factor)
        rejected_last = False
        h *= factor
    _close(segments, seg_t, seg_q, seg_v, seg_a, dense)
    return PiecewiseRun(y, events, segments, nfev, steps, rejected)


def _gap(gaps, t, q, j) -> float:
    return float(np.asarray(gaps(t, q), dtype=float)[j])


def _append(dense, seg_t, seg_q, seg_v, seg_a, t, y, f, n):
    if dense:
        seg_t.append(t)
        seg_q.append(y[:n].copy())
        seg_v.append(y[n:].copy())
        seg_a.append(f[n:].copy())


def _first_change(gaps, side, t, h, y, f, y_new, f_new, n):
    """(fraction of the step, gap index) of the first gap sign change in a step, or None.

    A gap whose side is already different at the step's start (it sat on its
    root at the last change and went back) has no crossing inside the step:
    only its side is corrected.
    """
    g_new = np.asarray(gaps(t + h, y_new[:n]), dtype=float)
    changed = np.flatnonzero((g_new >= 0) != side)
    if not changed.size:
        return None
    q0, v0, a0 = y[:n], y[n:], f[n:]
    q1, v1, a1 = y_new[:n], y_new[n:], f_new[n:]
    g_old = np.asarray(gaps(t, q0), dtype=float)
    best = None
    for j in changed:
        if (g_old[j] >= 0) == (g_new[j] >= 0):
            side[j] = not side[j]
            continue
        if g_old[j] == 0.0:
            s_root = 0.0
        else:

            def gj(s, j=j):
                return float(np.asarray(gaps(t + s * h, _hermite(s, h, q0, v0, a0, q1, v1, a1)), dtype=float)[j])

            s_root = brentq(gj, 0.0, 1.0, xtol=1e-13, rtol=4 * np.finfo(float).eps)
        if best is None or s_root < best[0]:
            best = (s_root, int(j))
    return best


def _flip(side, gaps, t, q, j, gap_tol):
    """Gap ``j``, and any gap within ``gap_tol`` of zero with it, changed side."""
    side[j] = not side[j]
    if gap_tol > 0:
        g = np.asarray(gaps(t, q), dtype=float)
        for jj in np.flatnonzero(np.abs(g) <= gap_tol):
            if jj != j:
                side[jj] = not side[jj]


def _close(segments, seg_t, seg_q, seg_v, seg_a, dense):
    if dense and len(seg_t) > 1:
        segments.append((seg_t[0], seg_t[-1], HermiteDense(seg_t, seg_q, seg_v, seg_a)))
