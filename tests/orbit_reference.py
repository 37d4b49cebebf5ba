"""A time-integration reference for periodic orbits: rbh's own DOP853 loop on the transient equations of motion.

The harmonic balance of the nonlinear model is checked against time
integration.  The equations integrated here are those of
:mod:`rbh.nonlinear.transient` (:func:`~rbh.nonlinear.transient.equations`:
the lean contact law of the time domain and the external forces), not the
harmonic balance's; the integrator is :func:`rbh.nonlinear.integrator.integrate_piecewise`
(tested on its own against closed forms and scipy's ``solve_ivp`` in
tests/test_nonlinear_integrator.py), here without events: the Hertz law is
continuous with its first derivative, and the error control resolves
contact onset and loss as ``solve_ivp``'s does in ``simulate`` (locating
the changes costs a third more for the same orbit).  It takes the steps its
error control needs, where :func:`~rbh.nonlinear.transient.simulate`
is bounded to an eighth of the shortest period of the model and pays
``solve_ivp``'s machinery per step: the same orbit for a fraction of the
cost.  :func:`~rbh.nonlinear.transient.simulate` itself keeps its own checks
against the harmonic balance (the rotating cage, the start from the static
state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rbh.nonlinear.integrator import integrate_piecewise
from rbh.nonlinear.transient import equations, speed_profile

#: samples per period of the returned orbit (a peak of harmonic k falls between samples by at most ~(pi k / N)^2 / 2:
#: 6e-5 of it for k = 7)
SAMPLES = 2048


@dataclass(frozen=True)
class Orbit:
    """The last period(s) of a forced time integration.

    Attributes
    ----------
    t : ndarray (N,)
        Times, s (``periods_kept`` periods, equally spaced, the end excluded).
    q : ndarray (N, n)
        Displacements, m.
    dofs : tuple of str
    nfev : int
        Right-hand-side evaluations over the whole run.
    """

    t: np.ndarray
    q: np.ndarray
    dofs: tuple
    nfev: int

    def amplitude(self) -> dict:
        """Peak displacement max |q - mean| (m) over the samples kept, by DOF (as ``TransientResult.amplitude``)."""
        a = np.max(np.abs(self.q - self.q.mean(axis=0)), axis=0)
        return {d: float(a[j]) for j, d in enumerate(self.dofs)}


def integrate_orbit(model, f_hz: float, q0, v0, periods: int, *, rtol: float, periods_kept: int = 1) -> Orbit:
    """Integrate ``model`` (frozen or cage-averaged contacts) forced at ``f_hz`` from (q0, v0) for ``periods``.

    The absolute tolerance is ``rtol`` times the size of the start state
    (displacements) and that times the angular frequency (velocities).
    """
    mode = model.mode
    if mode not in ("frozen", "cage-averaged"):
        raise ValueError(f"integrate_orbit: a forced response at rest, not the {mode!r} contact mode (use simulate)")
    n = model.n
    w = 2 * np.pi * f_hz
    restoring, _, external = equations(model, mode, speed_profile(0.0)[2], f_hz)
    Minv = np.linalg.inv(model.M)
    MC, MK = Minv @ model.C, Minv @ model.K

    def rhs_transient(t, y):
        q, v = y[:n], y[n:]
        return np.concatenate([v, Minv @ (external(t) - restoring(t, q)) - MC @ v - MK @ q])

    # the same right-hand side as one matrix product [v; a] = A [q, v, 1, cos wt, sin wt, g(q)]: at rest (no
    # unbalance force) the external force is f_s + Re(P0 e^{i w t}); the per-call overhead, not the arithmetic,
    # is what thousands of calls pay for
    A = np.zeros((2 * n, 3 * n + 3))
    A[:n, n : 2 * n] = np.eye(n)
    A[n:, : 2 * n] = -np.hstack([MK, MC])
    A[n:, 2 * n] = Minv @ model.static_force
    A[n:, 2 * n + 1] = Minv @ model.forcing.real
    A[n:, 2 * n + 2] = -(Minv @ model.forcing.imag)
    A[n:, 2 * n + 3 :] = -Minv
    buf = np.zeros(3 * n + 3)
    buf[2 * n] = 1.0

    def rhs(t, y):
        buf[: 2 * n] = y
        buf[2 * n + 1] = math.cos(w * t)
        buf[2 * n + 2] = math.sin(w * t)
        buf[2 * n + 3 :] = restoring(t, y[:n])
        return A @ buf

    q0, v0 = np.asarray(q0, dtype=float), np.asarray(v0, dtype=float)
    # it is the transient module's right-hand side: checked at a few phases of the start state
    for t in np.linspace(0.0, 1.0 / f_hz, 5):
        ref = rhs_transient(t, np.concatenate([q0, v0]))
        got = rhs(t, np.concatenate([q0, v0]))
        if not np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref)):
            raise AssertionError(f"integrate_orbit: the right-hand side differs from the transient one at t = {t:g}")
    x_s = max(float(np.max(np.abs(q0))), 1e-12)
    atol = rtol * np.concatenate([np.full(n, x_s), np.full(n, x_s * w)])
    T = 1.0 / f_hz
    t_keep = (periods - periods_kept) * T
    kw = {"rtol": rtol, "atol": atol, "h0": T / 64}  # a first trial step of a period's 64th, not of the run's
    head = integrate_piecewise(rhs, 0.0, t_keep, np.concatenate([q0, v0]), **kw)
    tail = integrate_piecewise(rhs, t_keep, periods * T, head.y, dense=True, **kw)
    N = SAMPLES * periods_kept
    t = t_keep + np.arange(N) * (periods_kept * T / N)
    q = np.full((N, n), np.nan)
    for a, b, dense in tail.segments:
        inside = (t >= a) & (t <= b)
        q[inside] = dense(t[inside]).T
    if not np.all(np.isfinite(q)):
        raise RuntimeError("integrate_orbit: the dense output does not cover the last periods")
    return Orbit(t, q, tuple(model.dofs), head.nfev + tail.nfev)
