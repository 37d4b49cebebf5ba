"""Monodromy on the true orbit: shooting from the harmonic-balance state, with events at contact changes.

The harmonic-balance orbit is a truncated Fourier series; where contacts
open and close along it its tangent stiffness ``dg/dq(q*(t))`` carries the
Gibbs ripple of the truncation, and the multipliers of a monodromy built on
it (:func:`rbh.nonlinear.stability.monodromy`) can be wrong near the unit
circle.  Here the *true* periodic orbit of

.. math::

    M \\ddot q + C \\dot q + K q + g(q, \\tau) = f_s + \\mathrm{Re}\\big[(P_0 + \\omega^2 P_2)
    e^{i \\omega t}\\big], \\qquad \\tau = \\omega_0 t,

is found by shooting from the state of the HBM orbit at t = 0 (Newton on
``y(T; y_0) - y_0 = 0`` with the monodromy as its Jacobian).  The state is
integrated with DOP853, stopped and restarted at every contact change (a
sign change of one of the gaps the model declares), so that no step
straddles the kink of the contact law and the error control stays in
charge.  The monodromy ``Phi(T)`` of ``Phi' = A(t) Phi`` along that orbit is
then obtained in one of two ways:

``"magnus"`` (default)
    the state by the DOP853 loop of :mod:`rbh.nonlinear.integrator` (no
    solve_ivp machinery, whose per-step overhead was as large as the
    right-hand side itself; each step that crosses a contact change is
    taken again to the change), then the fourth-order Magnus product of
    :mod:`rbh.nonlinear.stability` on the *integrated* orbit (its dense
    output at the Gauss points), with the sub-intervals aligned to the
    contact changes: between them the tangent stiffness is smooth, so no
    exponential straddles a kink.  The variational equations are linear;
    integrating them with the state (the second method) makes every step 9
    times larger for the 4-DOF model and costs about four times as much.
``"variational"``
    the 4 n^2 variational equations integrated with the state (scipy's
    solve_ivp, DOP853, its event root finding at the contact changes): the
    reference the tests compare the first with.

References: R. Seydel, *Practical Bifurcation and Stability Analysis*, 3rd
ed., Springer 2010, ch. 7 (shooting, monodromy); A. Nayfeh, B. Balachandran,
*Applied Nonlinear Dynamics*, Wiley 1995, ch. 3 (Floquet theory).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from .hbm import HarmonicBalance
from .integrator import integrate_piecewise

__all__ = ["METHODS", "ShootingResult", "shoot"]

#: largest number of contact events handled in one period before the rest is integrated without events
MAX_EVENTS = 400

#: how the monodromy along the shot orbit is computed (see the module docstring)
METHODS = ("magnus", "variational")

#: Magnus sub-intervals per period of the "magnus" method (spread over the segments between contact changes)
MAGNUS_STEPS = 256


@dataclass(frozen=True)
class ShootingResult:
    """The periodic orbit found by shooting and its monodromy matrix.

    Attributes
    ----------
    y0 : ndarray (2n,)
        State [q (m), v (m/s)] at t = 0 on the orbit.
    monodromy : ndarray (2n, 2n)
        Phi(T) in the state [q, v].
    multipliers : ndarray (2n,)
        Eigenvalues of ``monodromy``, by decreasing modulus.
    newton_iterations : int
    residual : float
        ``|y(T) - y(0)|`` after the last integration, scaled by the orbit
        (dimensionless).
    converged : bool
        Whether the residual fell below the tolerance.
    events : int
        Contact changes located in the last period integrated.
    """

    y0: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    newton_iterations: int
    residual: float
    converged: bool
    events: int


class _Event:
    """Gap ``j`` as a terminal solve_ivp event crossing in ``direction``."""

    def __init__(self, values, j, direction):
        self.values, self.j = values, j
        self.terminal = True
        self.direction = float(direction)

    def __call__(self, t, z):
        return self.values(t, z)[self.j]


def _period(hb: HarmonicBalance, omega: float) -> float:
    return 2 * np.pi * hb.nu / omega


def shoot(
    hb: HarmonicBalance,
    X: np.ndarray,
    omega: float,
    *,
    rtol: float = 1e-8,
    tol: float = 1e-6,
    max_newton: int = 4,
    method: str = "magnus",
    steps: int = MAGNUS_STEPS,
) -> ShootingResult:
    """Shooting from the HBM solution ``X`` at ``omega`` (rad/s); the monodromy on the orbit found.

    Parameters
    ----------
    hb : HarmonicBalance
        Its ``switching`` (optional) gives the gaps whose sign changes are
        contact changes; without it the integration has no events.
    X : ndarray (m,)
        Harmonic-balance coefficients: the start of the shooting.
    rtol : float
        Relative tolerance of the integrator.
    tol : float
        Convergence of the shooting: ``|y(T) - y0|`` in units of the orbit's
        size (displacement and velocity scaled separately).
    max_newton : int
        Largest number of shooting (Newton) corrections.
    method : {"magnus", "variational"}
        How the monodromy along the orbit is obtained (module docstring).
    steps : int
        Magnus sub-intervals per period (``method="magnus"``).
    """
    if method not in METHODS:
        raise InputError("method", method, "one of " + ", ".join(METHODS))
    n = hb.n
    T = _period(hb, omega)
    w0 = omega / hb.nu
    Minv = np.linalg.inv(hb.M)
    MC, MK = Minv @ hb.C, Minv @ hb.K
    fs = hb.static_force
    P = hb.P0 + omega * omega * hb.P2
    g = hb.nonlinearity
    gaps = getattr(hb, "switching", None)

    Xm = np.asarray(X, dtype=float).reshape(hb.nc, n)
    q_orbit = hb.to_time(Xm)
    x_s = max(float(np.max(np.abs(q_orbit - Xm[0]))), 1e-3 * float(np.max(np.abs(Xm[0]))), 1e-300)
    if g is not None:
        _, Kt = g(q_orbit, hb.tau)
        lam = np.abs(np.linalg.eigvals(MK[None] + Minv @ Kt))
    else:
        lam = np.abs(np.linalg.eigvals(MK))
    w_s = math.sqrt(max(float(np.max(lam)), w0 * w0))
    s = np.concatenate([np.ones(n), np.full(n, w_s)])
    atol = rtol * np.concatenate([x_s * s, (s[:, None] / s[None, :]).reshape(-1)])

    g1 = getattr(hb, "pointwise", None)
    zero_f, zero_k = np.zeros(n), np.zeros((n, n))

    def forces(t, q):
        if g1 is not None:
            return g1(q, w0 * t)
        if g is None:
            return zero_f, zero_k
        f, K = g(q[None, :], np.array([w0 * t]))
        return f[0], K[0]

    def rhs(t, z):
        q, v = z[:n], z[n : 2 * n]
        Phi = z[2 * n :].reshape(2 * n, 2 * n)
        f, Kt = forces(t, q)
        ext = fs + np.real(P * np.exp(1j * omega * t))
        a = Minv @ (ext - f) - MC @ v - MK @ q
        dPhi = np.empty_like(Phi)
        dPhi[:n] = Phi[n:]
        dPhi[n:] = -(MK + Minv @ Kt) @ Phi[:n] - MC @ Phi[n:]
        return np.concatenate([v, a, dPhi.reshape(-1)])

    # the state's right-hand side needs the force alone (the stiffness enters only the monodromy, by Magnus
    # steps afterwards).  The whole right-hand side is one matrix product, [v; a] = A_full [q, v, 1, cos wt,
    # sin wt, f], since the per-call overhead, not the arithmetic, is what thousands of calls pay for
    f1 = getattr(hb, "pointwise_force", None)
    if f1 is None and (g1 is not None or g is not None):

        def f1(q, tau):
            return forces(tau / w0, q)[0]

    A_full = np.zeros((2 * n, 3 * n + 3))
    A_full[:n, n : 2 * n] = np.eye(n)
    A_full[n:, : 2 * n] = -np.hstack([MK, MC])
    A_full[n:, 2 * n] = Minv @ fs
    A_full[n:, 2 * n + 1] = Minv @ P.real
    A_full[n:, 2 * n + 2] = -(Minv @ P.imag)
    A_full[n:, 2 * n + 3 :] = -Minv
    buf = np.zeros(3 * n + 3)
    buf[2 * n] = 1.0

    def rhs_state(t, z):
        wt = omega * t
        buf[: 2 * n] = z
        buf[2 * n + 1] = math.cos(wt)
        buf[2 * n + 2] = math.sin(wt)
        if f1 is not None:
            buf[2 * n + 3 :] = f1(z[:n], w0 * t)
        return A_full @ buf

    k = 0
    if gaps is not None:
        k = int(np.asarray(gaps(q_orbit[:1], hb.tau[:1])).shape[-1])
        cache = {}

        def gap_values(t, z):
            key = (t, z[0], z[1])
            if key not in cache:
                cache.clear()
                cache[key] = np.asarray(gaps(z[None, :n], np.array([w0 * t])))[0]
            return cache[key]

    def across_contacts(fun, z, atol_z):
        """One period of ``fun`` from ``z``, restarted at every change of a contact gap's sign.

        Returns the end state and the number of changes.
        """
        t, count = 0.0, 0
        # the side of each gap; the next change of gap j can only be away from it (event direction), so a
        # restart on a root (within the root finder's tolerance on either side) does not find it again
        side = np.where(gap_values(0.0, z) >= 0, 1.0, -1.0) if k else np.zeros(0)
        while True:
            events = [_Event(gap_values, j, -side[j]) for j in range(k)] if count < MAX_EVENTS else []
            sol = solve_ivp(fun, (t, T), z, method="DOP853", rtol=rtol, atol=atol_z, events=events or None)
            if not sol.success and sol.status != 1:
                raise RuntimeError(f"shooting: the integration failed ({sol.message})")
            if sol.status != 1:
                return sol.y[:, -1], count
            hit = [
                (te[0], j, ye[0]) for j, (te, ye) in enumerate(zip(sol.t_events, sol.y_events, strict=True)) if len(te)
            ]
            te, j, z = min(hit, key=lambda h: h[0])
            # this gap, and any that change with it (e.g. pairs symmetric about the load line), changed side
            together = np.flatnonzero(np.abs(gap_values(te, z)) <= 1e-9 * x_s)
            side[j] = -side[j]
            for jj in together:
                if jj != j:
                    side[jj] = -side[jj]
            count += 1
            if T - te <= 1e-14 * T:
                return z, count
            t = te

    atol_state = atol[: 2 * n]

    gap_one = None
    if k:

        def gap_one(t, q):
            return np.asarray(gaps(q[None, :], np.array([w0 * t])))[0]

    def one_period(y0):
        """The state after one period, the monodromy (variational equations or Magnus steps), the events."""
        if method == "magnus":
            run = integrate_piecewise(
                rhs_state,
                0.0,
                T,
                y0,
                rtol=rtol,
                atol=atol_state,
                gaps=gap_one,
                gap_tol=1e-9 * x_s,
                max_events=MAX_EVENTS,
                dense=True,
            )
            return run.y, _magnus_on_orbit(hb, run.segments, T, w0, steps, Minv), run.events
        z, count = across_contacts(rhs, np.concatenate([y0, np.eye(2 * n).reshape(-1)]), atol)
        return z[: 2 * n], z[2 * n :].reshape(2 * n, 2 * n), count

    q0, v0 = hb.state_at(X, omega, 0.0)
    y0 = np.concatenate([q0, v0])
    it, converged = 0, False
    while True:
        yT, Phi, count = one_period(y0)
        r = yT - y0
        res = float(np.max(np.abs(r) / (x_s * s)))
        if res < tol:
            converged = True
            break
        if it >= max_newton:
            break
        it += 1
        try:
            dy = np.linalg.solve(Phi - np.eye(2 * n), -r)
        except np.linalg.LinAlgError:
            dy = np.linalg.lstsq(Phi - np.eye(2 * n), -r, rcond=None)[0]
        if not np.all(np.isfinite(dy)):
            break
        y0 = y0 + dy
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    return ShootingResult(y0, Phi, mu, it, res, converged, count)


def _magnus_on_orbit(hb: HarmonicBalance, segments, T: float, w0: float, steps: int, Minv: np.ndarray) -> np.ndarray:
    """Phi(T) (2n, 2n) of the variational equations along an integrated orbit: Magnus-4 on each smooth segment.

    ``segments``: (t_a, t_b, dense output) between contact changes, in time
    order.  Each gets sub-intervals in proportion to its length (at least
    one); q(t) at the two Gauss points of each comes from the integrator's
    dense output, the tangent stiffness from the batched law.
    """
    from .stability import _G1, _G2, _tree_product, expm_batched

    n = hb.n
    h_all, t1_all, t2_all = [], [], []
    q1_all, q2_all = [], []
    for a, b, sol in segments:
        k = max(1, int(round(steps * (b - a) / T)))
        edges = np.linspace(a, b, k + 1)
        h = np.diff(edges)
        t1, t2 = edges[:-1] + _G1 * h, edges[:-1] + _G2 * h
        y = sol(np.concatenate([t1, t2]))
        h_all.append(h)
        t1_all.append(t1)
        t2_all.append(t2)
        q1_all.append(y[:n, :k].T)
        q2_all.append(y[:n, k:].T)
    h = np.concatenate(h_all)
    t12 = np.concatenate([np.concatenate(t1_all), np.concatenate(t2_all)])
    q12 = np.concatenate([np.concatenate(q1_all), np.concatenate(q2_all)])
    S = h.size
    if hb.nonlinearity is None:
        Kt = np.zeros((2 * S, n, n))
    else:
        _, Kt = hb.nonlinearity(q12, w0 * t12)
        Kt = np.broadcast_to(Kt, (2 * S, n, n))
    # balanced state [q, v / w_s] as in :func:`rbh.nonlinear.stability.monodromy`
    MK = -Minv @ (hb.K + Kt)
    w_s = math.sqrt(max(float(np.max(np.abs(MK))), 1e-300))
    A = np.zeros((2 * S, 2 * n, 2 * n))
    A[:, :n, n:] = w_s * np.eye(n)
    A[:, n:, :n] = MK / w_s
    A[:, n:, n:] = -Minv @ hb.C
    A1, A2 = A[:S], A[S:]
    hh = h[:, None, None]
    Om = 0.5 * hh * (A1 + A2) + (math.sqrt(3) / 12) * hh * hh * (A2 @ A1 - A1 @ A2)
    Phi = _tree_product(expm_batched(Om))
    Phi[:, n:] /= w_s  # back to [q, v] (see stability._monodromy)
    Phi[n:, :] *= w_s
    return Phi
