"""Time integration of the nonlinear model: transients, run-up, steady state, orbit, spectrum.

The first-order form y = [q, dq/dt] of

.. math::

    M \\ddot q + C \\dot q + K q + \\sum_l B_l^T F_l(B_l q, \\theta_c(t)) = f_s + f_u(t) + f_h(t)

(one contact link l in the 4-DOF model, the inner and the outer raceway
contacts in the extended model: :mod:`rbh.nonlinear.model`) is integrated
with scipy's ``solve_ivp``.  The default is the explicit 8th-order
Dormand-Prince pair ``DOP853`` with tight tolerances: the contact force is
continuous with a continuous first derivative for n > 1 (Hertz), so
a high-order explicit pair with error control resolves contact onset and
loss without event location; ``max_step`` is bounded by a fraction of the
shortest period in play (excitation, ball pass, highest linearised natural
frequency) so that no contact event is stepped over.  For very stiff
contacts (roller bearings on a rigid support) the implicit ``Radau`` or
``BDF`` methods can be chosen; they get the analytic Jacobian.

The shaft angle phi(t) follows the speed (constant, or a linear run-up from
``speed[0]`` to ``speed[1]`` over the run), the cage angle is
``theta_0 + r phi`` (rotating cage), ``theta_0`` (frozen) or averaged out,
and the unbalance force of m_u e at the shaft angle is
``m_u e (phi'^2 cos + phi'' sin, phi'^2 sin - phi'' cos)(phi + phi_u)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import MISSING, InputError
from ..results import Result, finish_plot, plot_axes
from .model import NonlinearModel

__all__ = [
    "TransientResult",
    "equations",
    "fourier_period",
    "integrate",
    "monodromy_time_domain",
    "simulate",
    "speed_profile",
    "steady_state_time",
]

METHODS = ("DOP853", "RK45", "Radau", "BDF", "LSODA")


def integrate(
    M,
    C,
    K,
    restoring: Callable,
    external: Callable,
    y0,
    t_end: float,
    *,
    t0: float = 0.0,
    t_eval=None,
    rtol: float = 1e-9,
    atol=None,
    max_step: float = np.inf,
    method: str = "DOP853",
    stiffness: Callable | None = None,
):
    """Integrate ``M q'' + C q' + K q + g(t, q) = f(t)`` from ``y0 = [q0, v0]``.

    Parameters
    ----------
    restoring : callable
        ``g(t, q (n,)) -> force (n,)``.
    external : callable
        ``f(t) -> force (n,)``.
    stiffness : callable, optional
        ``dg/dq (t, q) -> (n, n)``: the Jacobian for the implicit methods.
    atol : float or array, optional
        Absolute tolerance on y (default ``1e-12 * max(|q0|, 1e-6)`` for q and
        that times the highest natural frequency for v).

    Returns
    -------
    scipy OdeResult
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    MC, MK = Minv @ C, Minv @ K
    y0 = np.asarray(y0, dtype=float)

    def rhs(t, y):
        q, v = y[:n], y[n:]
        return np.concatenate([v, Minv @ (external(t) - restoring(t, q)) - MC @ v - MK @ q])

    def jac(t, y):
        Kt = stiffness(t, y[:n]) if stiffness is not None else np.zeros((n, n))
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -MK - Minv @ Kt
        J[n:, n:] = -MC
        return J

    if atol is None:
        qs = max(np.max(np.abs(y0[:n])), 1e-6)
        wmax = math.sqrt(max(np.max(np.abs(np.linalg.eigvals(MK))), 1.0))
        atol = np.concatenate([np.full(n, 1e-12 * qs), np.full(n, 1e-12 * qs * wmax)])
    kw = {"jac": jac} if method in ("Radau", "BDF", "LSODA") else {}
    sol = solve_ivp(
        rhs, (t0, t0 + t_end), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol, max_step=max_step, **kw
    )
    if not sol.success:
        raise RuntimeError(f"time integration failed: {sol.message}")
    return sol


def monodromy_time_domain(
    M, C, K, restoring: Callable, stiffness: Callable, external: Callable, y0, period: float, rtol: float = 1e-10
) -> np.ndarray:
    """Monodromy matrix (2n, 2n) by integrating the variational equations along the orbit from ``y0``.

    ``Phi' = A(t, q(t)) Phi``, ``Phi(0) = I``, integrated together with the
    nonlinear state over one period (DOP853).  Independent of the harmonic
    balance (used to validate :func:`rbh.nonlinear.stability.monodromy`).
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    MC, MK = Minv @ C, Minv @ K

    def rhs(t, z):
        q, v = z[:n], z[n : 2 * n]
        P = z[2 * n :].reshape(2 * n, 2 * n)
        a = Minv @ (external(t) - restoring(t, q)) - MC @ v - MK @ q
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -MK - Minv @ stiffness(t, q)
        A[n:, n:] = -MC
        return np.concatenate([v, a, (A @ P).reshape(-1)])

    z0 = np.concatenate([np.asarray(y0, dtype=float), np.eye(2 * n).reshape(-1)])
    sol = solve_ivp(rhs, (0.0, period), z0, method="DOP853", rtol=rtol, atol=1e-14)
    if not sol.success:
        raise RuntimeError(f"variational integration failed: {sol.message}")
    return sol.y[2 * n :, -1].reshape(2 * n, 2 * n)


def steady_state_time(
    t: np.ndarray, q: np.ndarray, period: float, rtol: float = 1e-3, samples_per_period: int | None = None
) -> float | None:
    """Time after which the response repeats with ``period`` (s) to ``rtol`` of its range, or None.

    With ``samples_per_period`` (a grid commensurate with the period) the
    samples of consecutive periods are compared phase by phase; otherwise
    the per-period maxima and minima.  The steady state begins at the first
    period from which all later ones agree with their predecessor (and at
    least three comparisons remain).
    """
    if period is None or t[-1] - t[0] < 4 * period:
        return None
    if samples_per_period:
        spp = int(samples_per_period)
        nper = (q.shape[0] - 1) // spp
        W = q[: nper * spp].reshape(nper, spp, q.shape[1])
        rng = np.max(W.max(axis=(0, 1)) - W.min(axis=(0, 1)))
        change = np.max(np.abs(np.diff(W, axis=0)), axis=(1, 2)) / max(rng, 1e-300)
    else:
        k = np.floor((t - t[0]) / period).astype(int)
        nper = k[-1]  # the last one is incomplete
        idx = np.searchsorted(k, np.arange(nper + 1))
        mx = np.maximum.reduceat(q, idx[:-1], axis=0)[:nper]
        mn = np.minimum.reduceat(q, idx[:-1], axis=0)[:nper]
        rng = np.max(mx - mn)
        change = np.max(np.maximum(np.abs(np.diff(mx, axis=0)), np.abs(np.diff(mn, axis=0))), axis=1) / max(rng, 1e-300)
    if nper < 4:
        return None
    bad = np.flatnonzero(change > rtol)
    first = 0 if bad.size == 0 else bad[-1] + 1
    if change.size - first < 3:
        return None
    return float(t[0] + first * period)


def fourier_period(x: np.ndarray, harmonics: int | None = None) -> np.ndarray:
    """Complex harmonic amplitudes c_k (k = 0..K) of one period sampled at N equal steps: x ~ Re sum c_k e^{ik tau}."""
    N = x.shape[0]
    S = np.fft.rfft(x, axis=0) / N
    S[1:] *= 2
    if N % 2 == 0:
        S[-1] /= 2
    return S if harmonics is None else S[: harmonics + 1]


@dataclass(frozen=True)
class TransientResult(Result):
    """A time history of the nonlinear model.

    Attributes
    ----------
    t : ndarray (nt,)  time, s
    q, v : ndarray (nt, n)  displacements (m) and velocities (m/s) by :attr:`dofs`
    speed_hz : ndarray (nt,)  shaft speed, rev/s
    period : float or None  the period of a periodic excitation, s
    steady_after_s : float or None  where the steady state begins (None: not reached)
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    dofs: tuple
    speed_hz: np.ndarray
    mode: str
    period: float | None
    steady_after_s: float | None
    loaded: np.ndarray
    clearance: float
    relative: np.ndarray = field(repr=False)
    samples_per_period: int | None = None
    shortest_period: float | None = None
    info: dict = field(default_factory=dict)

    def _last(self, periods: float = 1.0) -> slice:
        if self.samples_per_period:
            return slice(self.t.size - int(round(periods * self.samples_per_period)), None)
        span = (self.period or 0.1 * (self.t[-1] - self.t[0])) * periods
        return slice(int(np.searchsorted(self.t, self.t[-1] - span)), None)

    def harmonics(self) -> dict:
        """Complex amplitudes c_k (k = 0..) of each DOF over the last period (periodic runs on a commensurate grid).

        ``q(t) ~ Re sum_k c_k e^{i k omega t}`` with t from the start of that
        period; k = 0 is the mean.
        """
        if not self.samples_per_period:
            raise ValueError("harmonics need a periodic run sampled commensurately with its period")
        s = self._last(1.0)
        return {d: fourier_period(self.q[s, j]) for j, d in enumerate(self.dofs)}

    def amplitude(self, periods: float = 1.0) -> dict:
        """Peak displacement max |q - mean| (m) over the last period(s), by DOF.

        A periodic run on a commensurate grid gives it from the Fourier
        series of the last period evaluated 16 times finer (so the peak is
        not missed between samples); otherwise the sampled maximum.
        """
        if self.samples_per_period:
            s = self._last(1.0)
            N = self.samples_per_period
            fine = 16 * N
            out = {}
            for j, d in enumerate(self.dofs):
                S = np.fft.rfft(self.q[s, j])
                S[0] = 0.0
                out[d] = float(np.max(np.abs(np.fft.irfft(S, n=fine) * (fine / N))))
            return out
        s = self._last(periods)
        q = self.q[s]
        return {d: float(np.max(np.abs(q[:, j] - q[:, j].mean()))) for j, d in enumerate(self.dofs)}

    def mean(self, periods: float = 1.0) -> dict:
        s = self._last(1.0 if self.samples_per_period else periods)
        return {d: float(self.q[s, j].mean()) for j, d in enumerate(self.dofs)}

    def spectrum(self, dof: str):
        """One-sided amplitude spectrum (m) of ``dof`` over the steady part (or the last half), Hann window."""
        j = self.dofs.index(dof)
        start = self.steady_after_s if self.steady_after_s is not None else 0.5 * (self.t[0] + self.t[-1])
        s = slice(int(np.searchsorted(self.t, start)), None)
        x = self.q[s, j] - self.q[s, j].mean()
        if x.size < 8:
            return np.zeros(1), np.zeros(1)
        w = np.hanning(x.size)
        X = np.fft.rfft(x * w)
        dt = float(np.mean(np.diff(self.t[s])))
        return np.fft.rfftfreq(x.size, dt), 2 * np.abs(X) / w.sum()

    def to_dict(self) -> dict:
        return {
            "analysis": "simulate",
            "mode": self.mode,
            "t_end_s": float(self.t[-1]),
            "n_samples": int(self.t.size),
            "dofs": list(self.dofs),
            "speed_hz": {"start": float(self.speed_hz[0]), "end": float(self.speed_hz[-1])},
            "period_s": self.period,
            "steady_after_s": self.steady_after_s,
            "amplitude_m": self.amplitude(),
            "mean_m": self.mean(),
            "loaded_elements": {"min": int(self.loaded.min()), "max": int(self.loaded.max())},
            "max_relative_displacement_m": float(np.max(np.hypot(*self.relative.T))),
            "model": self.info,
        }

    def csv_rows(self):
        header = ["t_s", "speed_hz"] + [f"{d} [m]" for d in self.dofs] + [f"v_{d} [m/s]" for d in self.dofs]
        data = np.column_stack([self.t, self.speed_hz, self.q, self.v])
        return header, data.tolist()

    def summary(self) -> str:
        lines = [
            f"time integration ({self.mode}), {self.t[-1]:g} s, {self.t.size} samples, "
            f"speed {self.speed_hz[0]:g}-{self.speed_hz[-1]:g} rev/s"
        ]
        ss = "not reached" if self.steady_after_s is None else f"after {self.steady_after_s:.4g} s"
        lines.append(f"steady state: {ss}" + (f" (period {self.period:.6g} s)" if self.period else ""))
        lines.append(f"{'dof':<6} {'mean [m]':>14} {'peak |q-mean| [m]':>18}   (last period)")
        amp, mean = self.amplitude(), self.mean()
        for d in self.dofs:
            lines.append(f"{d:<6} {mean[d]:>14.6e} {amp[d]:>18.6e}")
        lines.append(f"elements in contact: {self.loaded.min()}-{self.loaded.max()}")
        return "\n".join(lines)

    def plot(self, path=None, title: str | None = None, ax=None):
        """Time series, ring orbit (with the clearance circle) and spectrum of the steady part."""
        given = ax
        fig, ax = plot_axes(given, (2, 2), lambda f: f.subplots(2, 2), figsize=(10, 7))
        for j, d in enumerate(self.dofs):
            ax[0, 0].plot(self.t, self.q[:, j] * 1e6, lw=0.8, label=d)
        ax[0, 0].set_xlabel("t [s]")
        ax[0, 0].set_ylabel("displacement [um]")
        ax[0, 0].legend(fontsize=8, loc="upper right")  # "best" scans every sample: slow on long runs
        ax[0, 0].grid(alpha=0.3)
        if self.steady_after_s is not None:
            ax[0, 0].axvline(self.steady_after_s, color="k", ls=":", lw=0.8)
        s = self._last(10.0)
        rel = self.relative[s] * 1e6
        ax[0, 1].plot(rel[:, 0], rel[:, 1], lw=0.8)
        # frame the orbit (equal scales); the clearance circle shows when the orbit comes near it
        lo, hi = rel.min(axis=0), rel.max(axis=0)
        half = 0.6 * max(np.max(hi - lo), 1e-3)
        mid = 0.5 * (lo + hi)
        if self.clearance > 0:
            a = np.linspace(0, 2 * np.pi, 400)
            ax[0, 1].plot(
                self.clearance * 1e6 * np.cos(a),
                self.clearance * 1e6 * np.sin(a),
                "k:",
                lw=0.8,
                label=f"clearance {self.clearance * 1e6:.3g} um",
            )
            ax[0, 1].legend(fontsize=8)
        ax[0, 1].set_xlim(mid[0] - half, mid[0] + half)
        ax[0, 1].set_ylim(mid[1] - half, mid[1] + half)
        ax[0, 1].set_aspect("equal", adjustable="box")
        ax[0, 1].set_xlabel("x_i - x_o [um]")
        ax[0, 1].set_ylabel("y_i - y_o [um]")
        ax[0, 1].set_title("orbit of the inner ring (last periods)", fontsize=9)
        ax[0, 1].grid(alpha=0.3)
        for d in self.dofs:
            if d.startswith("y_"):
                f, A = self.spectrum(d)
                ax[1, 0].semilogy(f, np.maximum(A, 1e-18), lw=0.8, label=d)
        if self.shortest_period:
            ax[1, 0].set_xlim(0, min(10.0 / self.shortest_period, 0.5 / float(np.mean(np.diff(self.t)))))
        ax[1, 0].set_xlabel("frequency [Hz]")
        ax[1, 0].set_ylabel("amplitude [m]")
        ax[1, 0].legend(fontsize=8, loc="upper right")
        ax[1, 0].grid(alpha=0.3, which="both")
        ax[1, 0].set_title("spectrum (steady part)", fontsize=9)
        ax[1, 1].plot(self.t, self.loaded, lw=0.8)
        ax[1, 1].set_xlabel("t [s]")
        ax[1, 1].set_ylabel("elements in contact")
        ax[1, 1].grid(alpha=0.3)
        if given is None:  # the caller's figure keeps its own title
            fig.suptitle(title or f"time integration, {self.mode} contact")
        return finish_plot(fig, path, given, ax)


def _restoring(model: NonlinearModel, mode: str, theta0: float, r: float, phi: Callable):
    """Contact force g(t, q) (n,) and its Jacobian for one state: lean code for the integrator's inner loop.

    The sum over the model's contact links (one in the 4-DOF model; the inner and the outer raceway
    contacts in the extended model), all at the same cage angle.
    """
    if len(model.link_contacts) == 1:
        return _restoring_link(*model.link_contacts[0], mode, theta0, r, phi)
    # several links: the model's lean law of all their contacts at once, at the cage angle
    # theta_0 + r phi(t) = theta_0 + tau / Z with tau = Z r phi(t); the integrator's right-hand side needs the
    # force alone (the force-only law skips the stiffness, most of the arithmetic), the implicit methods both
    at_theta0 = replace(model, cage_angle=theta0)
    f1 = at_theta0.pointwise_force(mode)
    g1 = at_theta0.pointwise_nonlinearity(mode)
    Zr = model.contact.Z * r

    def restoring(t, q):
        return f1(q, Zr * phi(t)[0] if mode == "rotating-cage" else 0.0)

    def stiffness(t, q):
        return g1(q, Zr * phi(t)[0] if mode == "rotating-cage" else 0.0)[1]

    return restoring, stiffness


def _restoring_link(B, c, mode: str, theta0: float, r: float, phi: Callable):
    """:func:`_restoring` of one contact link ``d = B q`` with the contact law ``c``."""
    BT = B.T
    ca = math.cos(c.contact_angle)
    kca, n, cr = c.K_n * ca, c.exponent, c.radial_clearance
    offsets = c.element_offsets

    def elements(d, cs, sn):
        delta = (d[0] * cs + d[1] * sn - cr) * ca
        delta[delta < 0] = 0.0
        return delta * np.sqrt(delta) if n == 1.5 else delta**n

    if mode == "cage-averaged":

        def restoring(t, q):
            return BT @ c.averaged_force_and_stiffness(*(B @ q))[0]

        def stiffness(t, q):
            return BT @ c.averaged_force_and_stiffness(*(B @ q))[1] @ B

        return restoring, stiffness

    if mode == "frozen":
        cs0, sn0 = np.cos(theta0 + offsets), np.sin(theta0 + offsets)

        def angles(t):
            return cs0, sn0
    else:

        def angles(t):
            th = theta0 + r * phi(t)[0] + offsets
            return np.cos(th), np.sin(th)

    def restoring(t, q):
        d = B @ q
        cs, sn = angles(t)
        qe = kca * elements(d, cs, sn)
        return BT @ np.array([qe @ cs, qe @ sn])

    def stiffness(t, q):
        d = B @ q
        return (
            BT @ c.force_and_stiffness(d[0], d[1], theta0 + (r * phi(t)[0] if mode == "rotating-cage" else 0.0))[1] @ B
        )

    return restoring, stiffness


def equations(model: NonlinearModel, mode: str, phi: Callable, forcing_frequency_hz: float | None = None):
    """``(restoring(t, q), stiffness(t, q), external(t))`` of the model for the shaft angle ``phi(t)``.

    ``phi(t) -> (angle, speed, acceleration)`` of the shaft in rad, rad/s,
    rad/s^2 (see :func:`speed_profile`).
    """
    has_forcing = bool(np.any(model.forcing != 0))
    wf = 2 * np.pi * (forcing_frequency_hz or 0.0)
    P0, P2 = model.forcing, model.unbalance
    fs = model.static_force
    r = model.cage_speed_ratio() if mode == "rotating-cage" else 0.0

    def external(t):
        ph, dph, ddph = phi(t)
        f = fs.copy()
        if has_forcing:
            f += np.real(P0 * np.exp(1j * wf * t))
        if P2.any():
            # Re(P2 e^{i phi}) (phi'^2 - i phi''): centrifugal and tangential parts of the unbalance force
            f += np.real(P2 * np.exp(1j * ph) * (dph * dph - 1j * ddph))
        return f

    restoring, stiffness = _restoring(model, mode, model.cage_angle, r, phi)
    return restoring, stiffness, external


def speed_profile(speed_hz, t_end: float = 1.0):
    """Start and end speed (rev/s) and ``phi(t) -> (angle, speed, acceleration)`` of a constant speed or a
    linear run-up over ``t_end``."""
    return _speed_profile(speed_hz, t_end)


def _speed_profile(speed_hz, t_end):
    if np.ndim(speed_hz) == 0:
        s0 = s1 = float(speed_hz)
    else:
        s0, s1 = (float(v) for v in speed_hz)
    if s0 < 0 or s1 < 0 or not (math.isfinite(s0) and math.isfinite(s1)):
        raise InputError("speed", speed_hz, "a shaft speed >= 0")
    acc = 2 * np.pi * (s1 - s0) / t_end  # phi'' (rad/s^2)

    def phi(t):
        return 2 * np.pi * s0 * t + 0.5 * acc * t * t, 2 * np.pi * s0 + acc * t, acc

    return s0, s1, phi


def simulate(
    model: NonlinearModel,
    t_end: float,
    speed_hz=0.0,
    *,
    mode: str | None = None,
    forcing_frequency_hz: float | None = None,
    initial="static",
    rtol: float = 1e-9,
    atol=None,
    max_step: float | None = None,
    method: str = "DOP853",
    samples_per_period: int = 64,
    steady_rtol: float = 1e-3,
    t_eval=None,
) -> TransientResult:
    """Integrate the nonlinear model in time.

    Parameters
    ----------
    model : NonlinearModel
    t_end : float
        Duration, s.
    speed_hz : float or (float, float)
        Shaft speed in rev/s, or a linear run-up (start, end).
    mode : str, optional
        Contact mode (default the model's).
    forcing_frequency_hz : float, optional
        Frequency of the ``[[forcing]]`` forces (required when there are any).
    initial : "static", "rest" or (q0, v0)
        Start from the static equilibrium of the mode, from rest at q = 0,
        or from the given state.
    rtol, atol, max_step, method
        Passed to :func:`integrate` (``max_step`` defaults to 1/8 of the
        shortest period in play).
    samples_per_period : int
        Output samples per shortest period.
    steady_rtol : float
        Tolerance of :func:`steady_state_time`.
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError("t_end", t_end, "a duration > 0 s")
    if method not in METHODS:
        raise InputError("method", method, "one of " + ", ".join(METHODS))
    mode = mode or model.mode
    model = model.with_mode(mode)
    s0, s1, phi = _speed_profile(speed_hz, t_end)
    has_forcing = bool(np.any(model.forcing != 0))
    if has_forcing and forcing_frequency_hz is None:
        raise InputError(
            "nonlinear.forcing_frequency",
            MISSING,
            "the frequency of the [[forcing]] forces, Hz (or `forcing_frequency_hz`)",
        )
    restoring, stiffness, external = equations(model, mode, phi, forcing_frequency_hz)
    P2 = model.unbalance
    r = model.cage_speed_ratio() if mode == "rotating-cage" else 0.0
    theta0 = model.cage_angle

    # periods in play: forcing, unbalance (shaft), ball pass, highest linearised mode
    q_static = model.static_equilibrium(mode) if not isinstance(initial, str) or initial == "static" else None
    if isinstance(initial, str):
        if initial == "static":
            y0 = np.concatenate([q_static, np.zeros(model.n)])
        elif initial == "rest":
            y0 = np.zeros(2 * model.n)
        else:
            raise InputError("initial", initial, "'static', 'rest' or a state (q0, v0)")
    else:
        q0, v0 = initial
        y0 = np.concatenate([np.asarray(q0, dtype=float), np.asarray(v0, dtype=float)])
    Kt = model.bearing(
        q_static if q_static is not None else y0[: model.n], mode=mode if mode != "rotating-cage" else "cage-averaged"
    )[1]
    w_nat = np.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(model.M, model.K + Kt)))))
    periods = [2 * np.pi / w_nat] if w_nat > 0 else []
    smax = max(s0, s1)
    if has_forcing:
        periods.append(1.0 / forcing_frequency_hz)
    if P2.any() and smax > 0:
        periods.append(1.0 / smax)
    if mode == "rotating-cage" and smax > 0:
        periods.append(1.0 / (model.contact.Z * r * smax))
    T_short = min(periods) if periods else t_end
    if max_step is None:
        max_step = T_short / 8

    # the period of a periodic excitation (constant speed, one frequency)
    period = None
    if s0 == s1:
        freqs = []
        if has_forcing:
            freqs.append(forcing_frequency_hz)
        if P2.any() and s0 > 0:
            freqs.append(s0)
        if mode == "rotating-cage" and s0 > 0:
            freqs.append(model.contact.Z * r * s0)
        if freqs and np.allclose(freqs, freqs[0], rtol=1e-12):
            period = 1.0 / freqs[0]
    spp = None
    if t_eval is None:
        if period is not None:
            # a grid commensurate with the period: phase-by-phase steady-state test, exact harmonics
            spp = int(samples_per_period * math.ceil(period / T_short - 1e-9))
            spp += spp % 2
            n_out = int(math.floor(t_end / period * spp + 1e-9))
            if n_out > 2_000_000:
                raise InputError("t_end", t_end, f"a run of at most 2e6 output samples ({n_out} needed)")
            t_eval = np.arange(n_out + 1) * (period / spp)
        else:
            n_out = int(min(2_000_000, max(200, math.ceil(t_end / T_short * samples_per_period))))
            t_eval = np.linspace(0.0, t_end, n_out + 1)
    t_eval = np.asarray(t_eval, dtype=float)
    sol = integrate(
        model.M,
        model.C,
        model.K,
        restoring,
        external,
        y0,
        max(t_end, float(t_eval[-1])),
        t_eval=t_eval,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        method=method,
        stiffness=stiffness,
    )
    q, v = sol.y[: model.n].T, sol.y[model.n :].T
    ph, dph, _ = phi(sol.t)
    speed = dph / (2 * np.pi)

    steady = steady_state_time(sol.t, q, period, steady_rtol, spp) if period else None
    d = q @ model.B.T
    cage = theta0 + r * ph if mode == "rotating-cage" else np.full(sol.t.size, theta0)
    loaded = model.loaded_elements(q, cage)
    info = model.describe()
    info.update(
        {
            "method": method,
            "rtol": rtol,
            "max_step_s": max_step,
            "n_rhs": int(sol.nfev),
            "initial": initial if isinstance(initial, str) else "given state",
        }
    )
    if has_forcing:
        info["forcing_frequency_hz"] = forcing_frequency_hz
    return TransientResult(
        sol.t,
        q,
        v,
        model.dofs,
        speed,
        mode,
        period,
        steady,
        loaded,
        model.contact.radial_clearance,
        d,
        spp,
        T_short,
        info,
    )
