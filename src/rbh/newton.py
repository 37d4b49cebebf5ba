"""Damped Newton's method for static equilibria: the one solver of ``R(x) = 0``.

Used by the linear system's static analysis with nonlinear link laws
(:mod:`rbh.analysis.static`, a mixed displacement/force system) and by the
nonlinear model's static displacements
(:meth:`rbh.nonlinear.model.NonlinearModel.static_equilibrium`); the
bearing's load distribution (:meth:`rbh.bearing.rolling.RollingBearing.equilibrium`)
keeps its own loop, vectorised over loads and cage angles and descending its
convex potential, and takes its step lengths from :func:`backtrack`, the
line search that :func:`solve` uses too.

The residual may be made of *blocks* of different units (forces and
displacements in the mixed formulation): each block is measured by its norm
over a scale the caller gives for the current iterate, so the tolerance is
relative to the problem's size and the blocks are comparable.  The step is
the Newton step ``J dx = -R``, shortened by halving until the merit — the
sum of the scaled block norms, scales frozen at the current iterate — falls
by the Armijo fraction ``sufficient * t``.

The solver does not raise on non-convergence: it returns a
:class:`NewtonResult` with ``converged = False`` and the caller says what
the failure means for its input.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

__all__ = ["NewtonResult", "backtrack", "solve"]


@dataclass(frozen=True)
class NewtonResult:
    """Outcome of :func:`solve`.

    Attributes
    ----------
    x : ndarray
        The last iterate (the solution when ``converged``).
    converged : bool
        Every scaled block norm is within the tolerance at ``x``.
    iterations : int
        Newton steps taken.
    error : float
        Largest scaled block norm ``||R_b(x)|| / scale_b`` at ``x`` (dimensionless).
    """

    x: np.ndarray
    converged: bool
    iterations: int
    error: float


def _block_norms(r: np.ndarray, blocks: Sequence[slice]) -> np.ndarray:
    return np.array([np.linalg.norm(r[b]) for b in blocks])


def backtrack(accept: Callable[[np.ndarray, np.ndarray], np.ndarray], size: int, max_halvings: int) -> np.ndarray:
    """Step lengths by halving, vectorised over ``size`` independent problems.

    Parameters
    ----------
    accept : callable
        ``accept(t (k,), rows (k,)) -> bool (k,)``: whether the step of
        length ``t`` is accepted for the problems ``rows`` still pending.
    size : int
        Number of problems.
    max_halvings : int
        Largest number of trials; a problem that accepts none keeps the
        last trial length halved once more.

    Returns
    -------
    ndarray (size,)
        The accepted step lengths, in (0, 1].
    """
    t = np.ones(size)
    pending = np.arange(size)
    for _ in range(max_halvings):
        ok = np.asarray(accept(t[pending], pending), dtype=bool)
        pending = pending[~ok]
        if pending.size == 0:
            break
        t[pending] *= 0.5
    return t


def solve(
    fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    x0,
    *,
    rtol: float,
    scale: Callable[[np.ndarray, np.ndarray], Sequence[float]] | float = 1.0,
    blocks: Sequence[slice] | None = None,
    max_iter: int = 50,
    max_halvings: int = 30,
    sufficient: float = 0.0,
) -> NewtonResult:
    """Solve ``R(x) = 0`` by Newton's method with a backtracking line search.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (R (k,), J (k, k))``: the residual and its Jacobian dR/dx.
    x0 : array_like (k,)
        Start.
    rtol : float
        Converged when ``||R_b|| <= rtol * scale_b`` for every block b.
    scale : float or callable
        The blocks' scales (units of R), or ``scale(x, R) -> (n_blocks,)``
        for scales that follow the iterate (evaluated once per iterate).
        A scale is floored at 1e-300 so that a zero problem converges at once.
    blocks : sequence of slice, optional
        The residual's blocks (default: one block, all of R).
    max_iter : int
        Largest number of Newton steps.
    max_halvings : int
        Largest number of trial steps in the line search; when none is
        accepted the last trial length halved once more is taken.
    sufficient : float
        Armijo fraction: a step of length t is accepted when the merit falls
        below ``(1 - sufficient * t)`` times its current value (0: any decrease).

    Returns
    -------
    NewtonResult
    """
    x = np.array(x0, dtype=float)
    blocks = list(blocks) if blocks is not None else [slice(None)]
    r, J = fun(x)

    def scales_at(x, r):
        s = scale(x, r) if callable(scale) else [scale] * len(blocks)
        return np.maximum(np.asarray(s, dtype=float), 1e-300)

    s = scales_at(x, r)
    for it in range(max_iter + 1):
        scaled = _block_norms(r, blocks) / s
        if np.all(scaled <= rtol):
            return NewtonResult(x, True, it, float(scaled.max()))
        if it == max_iter:
            break
        try:
            dx = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:  # a singular tangent (no contact yet): the least-squares step
            dx = np.linalg.lstsq(J, -r, rcond=None)[0]
        phi0 = float(scaled.sum())
        trial = {}

        # backtrack() calls accept() within this iteration only: the loop's current x, dx, s, phi0 and
        # trial are the ones meant (the B023 late binding cannot happen)
        def accept(t, rows):
            trial["t"], trial["rJ"] = float(t[0]), fun(x + t[0] * dx)  # noqa: B023
            return np.array(
                [float((_block_norms(trial["rJ"][0], blocks) / s).sum()) < (1.0 - sufficient * t[0]) * phi0]  # noqa: B023
            )

        t = float(backtrack(accept, 1, max_halvings)[0])
        xt = x + t * dx
        rt, Jt = trial["rJ"] if t == trial["t"] else fun(xt)
        x, r, J = xt, rt, Jt
        s = scales_at(x, r)
    return NewtonResult(x, False, max_iter, float((_block_norms(r, blocks) / s).max()))
