"""Nonlinear modes: backbone curves, amplitude-dependent natural frequency and damping (EPMC).

The extended periodic motion concept (Krack, Comput. Struct. 154 (2015)
59-71) defines the damped nonlinear mode of

.. math::

    M \\ddot q + C \\dot q + K q + g(q) = f_s

as the periodic motion of the autonomous system with an artificial negative
damping term that exactly cancels the dissipation over a period,

.. math::

    M \\ddot q + (C - \\xi M) \\dot q + K q + g(q) = f_s .

The unknowns are the Fourier coefficients X of q (the harmonic balance of
:class:`rbh.nonlinear.hbm.HarmonicBalance`, AFT for g), the frequency omega
and the self-excitation xi.  Two conditions close the system at a given
amplitude ``a`` of a reference DOF r:

* amplitude: the fundamental cosine coefficient ``X[cos 1, r] = a``;
* phase: ``X[sin 1, r] = 0`` (the time origin of the autonomous motion is free).

The modal damping ratio is ``zeta(a) = xi / (2 omega)``: for a linear system
with proportional damping ``xi = 2 zeta_r omega_r`` and omega is the undamped
natural frequency.  For non-proportional damping the small-amplitude EPMC
(real omega, real xi) differs from the complex eigenvalue by terms of the
order of the damping coupling between modes; :func:`linear_epmc` solves that
limit exactly.  The undamped system's nonlinear mode (xi = 0, C = 0) is the
backbone of the conservative system; with damping the EPMC backbone is what a
forced response's peaks lie on for light damping.

The amplitude is continued from small to large in the given sequence
(log-spaced by default), the previous point scaled to the new amplitude being
the Newton predictor; an amplitude where Newton fails is approached in
smaller steps (bisection in log a) before the curve is stopped.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, NumericalWarning, user_stacklevel
from ..progress import Progress
from ..results import Result, finish_plot, plot_axes
from .hbm import HarmonicBalance, check_size, default_time_samples

__all__ = ["EPMC", "EPMCFailure", "NonlinearModesResult", "linear_epmc", "linear_modes", "nonlinear_modes"]

#: relative change of frequency or damping from H to H_check above which a warning is given
H_TOLERANCE = 0.01


class EPMCFailure(RuntimeError):
    """Newton's method on the EPMC equations did not converge."""


def linear_modes(M, C, K) -> tuple[np.ndarray, np.ndarray]:
    """Oscillatory eigenvalues (Im > 0) of ``lambda^2 M + lambda C + K`` by increasing |lambda|, and shapes (n,)."""
    M, C, K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam, V = np.linalg.eig(A)
    keep = lam.imag > 1e-9 * np.abs(lam)
    lam, V = lam[keep], V[:n, keep]
    order = np.argsort(np.abs(lam))
    return lam[order], V[:, order]


def linear_epmc(M, C, K, lam0: complex, phi0: np.ndarray, tol: float = 1e-13, maxiter: int = 50):
    """The EPMC of a linear system: real omega, xi and phi with ``(K - w^2 M + i w (C - xi M)) phi = 0``.

    Newton from the complex mode (lambda, phi); the reference component of
    phi (its largest) is held at 1.  Returns (omega, xi, phi).
    """
    M, C, K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
    n = M.shape[0]
    r = int(np.argmax(np.abs(phi0)))
    phi = np.asarray(phi0, dtype=complex) / phi0[r]
    w, xi = abs(lam0), -2.0 * lam0.real
    scale = np.linalg.norm(K, 2)
    for _ in range(maxiter):
        D = K - w * w * M + 1j * w * (C - xi * M)
        R = D @ phi / scale
        # unknowns: phi (complex, phi_r fixed) as real/imag, w, xi
        J = np.zeros((2 * n, 2 * n), dtype=float)
        cols = [j for j in range(n) if j != r]
        Dc = D / scale
        dw = ((-2 * w * M + 1j * (C - xi * M)) @ phi) / scale
        dxi = (-1j * w * M @ phi) / scale
        blocks = [Dc[:, j] for j in cols] + [1j * Dc[:, j] for j in cols] + [dw, dxi]
        for c, b in enumerate(blocks):
            J[:n, c], J[n:, c] = b.real, b.imag
        if not np.linalg.cond(J) < 1e12:  # repeated frequencies: the shape within their plane is not determined
            raise EPMCFailure("the linear mode's frequency is repeated (or its EPMC is singular)")
        d = np.linalg.solve(J, -np.concatenate([R.real, R.imag]))
        k = len(cols)
        phi[cols] += d[:k] + 1j * d[k : 2 * k]
        w += d[2 * k]
        xi += d[2 * k + 1]
        if np.max(np.abs(d)) < tol * max(1.0, w):
            return w, xi, phi
    raise EPMCFailure("the linear EPMC did not converge")


def _mass_operator(hb: HarmonicBalance) -> np.ndarray:
    """The harmonic-balance operator of the velocity term ``M q'`` divided by omega (m, m)."""
    n = hb.n
    D = np.zeros((hb.m, hb.m))
    for k in range(1, hb.H + 1):
        ic, is_ = slice((2 * k - 1) * n, 2 * k * n), slice(2 * k * n, (2 * k + 1) * n)
        D[ic, is_] = k * hb.M
        D[is_, ic] = -k * hb.M
    return D


@dataclass
class EPMC:
    """The EPMC equations of an autonomous harmonic-balance problem (no forcing; ``hb.nu`` = 1).

    Parameters
    ----------
    hb : HarmonicBalance
        M, C, K, the nonlinear force and the static force; its forcing is ignored.
    ref : int
        Reference DOF of the amplitude and phase conditions.
    k_scale : float
        Stiffness scale (N/m) of the residual: force residuals are divided by ``k_scale a``.
    """

    hb: HarmonicBalance
    ref: int
    k_scale: float

    def __post_init__(self):
        if self.hb.nu != 1:
            raise InputError("subharmonic", self.hb.nu, "1 for nonlinear modes")
        self.DMv = _mass_operator(self.hb)
        n = self.hb.n
        self.ic, self.is_ = n + self.ref, 2 * n + self.ref
        self.Fs = np.zeros(self.hb.m)
        self.Fs[:n] = self.hb.static_force

    def equations(self, y: np.ndarray, a: float):
        """Scaled residual (m + 2,) and Jacobian (m + 2, m + 2) at amplitude ``a``; y = [X, omega, xi]."""
        hb, m = self.hb, self.hb.m
        X, w, xi = y[:m], y[m], y[m + 1]
        Fn, Jn = hb.nonlinear_terms(X)
        L = hb.DK - w * w * hb.DM + w * (hb.DC - xi * self.DMv)
        fs = self.k_scale * a
        res = np.empty(m + 2)
        res[:m] = (L @ X + Fn - self.Fs) / fs
        res[m] = (X[self.ic] - a) / a
        res[m + 1] = X[self.is_] / a
        J = np.zeros((m + 2, m + 2))
        J[:m, :m] = (L + Jn) / fs
        J[:m, m] = ((-2.0 * w * hb.DM + hb.DC - xi * self.DMv) @ X) / fs
        J[:m, m + 1] = (-w * self.DMv @ X) / fs
        J[m, self.ic] = J[m + 1, self.is_] = 1.0 / a
        return res, J

    def solve(self, y0: np.ndarray, a: float, tol: float = 1e-9, maxiter: int = 40) -> tuple[np.ndarray, int]:
        """Newton with a backtracking line search; convergence on the scaled residual and step."""
        y = np.array(y0, dtype=float)
        m = self.hb.m
        res, J = self.equations(y, a)
        norm = np.linalg.norm(res)
        for it in range(1, maxiter + 1):
            try:
                dy = np.linalg.solve(J, -res)
            except np.linalg.LinAlgError:
                dy = np.linalg.lstsq(J, -res, rcond=None)[0]
            lam = 1.0
            for _ in range(30):
                yn = y + lam * dy
                rn, Jn = self.equations(yn, a)
                nn = np.linalg.norm(rn)
                if nn <= (1 - 1e-4 * lam) * norm or nn < tol:
                    break
                lam *= 0.5
            y, res, J, norm = yn, rn, Jn, nn
            step = lam * max(np.linalg.norm(dy[:m]) / a, abs(dy[m]) / abs(y[m]), abs(dy[m + 1]) / abs(y[m]))
            if not (np.all(np.isfinite(y)) and y[m] > 0):
                break  # no periodic motion here (the frequency went to zero or the iteration diverged)
            if norm < tol and step < 10 * tol:
                return y, it
        raise EPMCFailure(f"EPMC did not converge at amplitude {a:.4g} m (residual {norm:.3g})")

    def scaled_start(self, y: np.ndarray, a_old: float, a: float) -> np.ndarray:
        """The point ``y`` at amplitude ``a_old`` with its oscillating harmonics scaled to ``a``."""
        out = y.copy()
        n = self.hb.n
        out[n : self.hb.m] *= a / a_old
        return out


def continue_amplitude(
    ep: EPMC, y0: np.ndarray, a0: float, amplitudes, progress: Progress | None = None, max_halvings: int = 8
):
    """Solve the EPMC at each amplitude in turn from ``y0`` (a guess at ``a0``).

    Returns (Y (P, m + 2), amplitudes reached (P,), iterations (P,), stopped: str).
    """
    Ys, As, its = [], [], []
    y, a_prev = y0, a0
    stopped = "reached the last amplitude"
    for a in amplitudes:
        target, halvings, ok, attempts = a, 0, False, 0
        while True:
            attempts += 1
            try:
                y_new, it = ep.solve(ep.scaled_start(y, a_prev, target), target)
            except EPMCFailure as exc:
                # bounded: bisections of one step, and solves per requested amplitude
                if halvings >= max_halvings or not Ys or attempts > 8 * max_halvings:
                    stopped = str(exc)
                    break
                halvings += 1
                target = math.sqrt(a_prev * target)  # half the step in log a
                continue
            y, a_prev = y_new, target
            if target == a:
                ok = True
                break
            target, halvings = a, 0
        if not ok:
            break
        Ys.append(y)
        As.append(a)
        its.append(it)
        if progress is not None:
            progress.update(message=f"a = {a:.3g} m, f = {y[-2] / 2 / np.pi:.5g} Hz")
    m2 = ep.hb.m + 2
    return (np.array(Ys).reshape(-1, m2), np.array(As, dtype=float), np.array(its, dtype=int), stopped)


@dataclass(frozen=True)
class NonlinearModesResult(Result):
    """A damped nonlinear mode (EPMC) continued in amplitude.

    Attributes
    ----------
    amplitude_m : ndarray (P,)
        Amplitude of the fundamental harmonic of the reference DOF, m.
    f_hz : ndarray (P,)
        Amplitude-dependent natural frequency omega / 2 pi, Hz.
    zeta : ndarray (P,)
        Modal damping ratio xi / (2 omega), -.
    xi : ndarray (P,)
        The self-excitation that makes the motion periodic, 1/s.
    peak : ndarray (P, n)
        max_t |q(t) - mean| per DOF, m.
    mean : ndarray (P, n)
        Mean displacement, m.
    harmonics : ndarray (P, H+1, n)
        Amplitude of each harmonic, m.
    """

    amplitude_m: np.ndarray
    f_hz: np.ndarray
    zeta: np.ndarray
    xi: np.ndarray
    X: np.ndarray = field(repr=False)
    dofs: tuple = ()
    ref_dof: str = ""
    mode_index: int = 1
    H: int = 7
    contact_mode: str = ""
    peak: np.ndarray = field(default=None, repr=False)
    mean: np.ndarray = field(default=None, repr=False)
    harmonics: np.ndarray = field(default=None, repr=False)
    iterations: np.ndarray = field(default=None, repr=False)
    linear: dict = field(default_factory=dict)
    h_check: dict = field(default_factory=dict)
    continuation: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.f_hz.size)

    @property
    def reached_end(self) -> bool:
        return self.continuation.get("reached_end", True)

    def points(self) -> list[dict]:
        return [
            {
                "amplitude_m": float(self.amplitude_m[p]),
                "f_hz": float(self.f_hz[p]),
                "zeta": float(self.zeta[p]),
                "xi_1_per_s": float(self.xi[p]),
                "peak_m": {d: float(self.peak[p, j]) for j, d in enumerate(self.dofs)},
                "mean_m": {d: float(self.mean[p, j]) for j, d in enumerate(self.dofs)},
                "iterations": int(self.iterations[p]),
            }
            for p in range(len(self))
        ]

    def to_dict(self) -> dict:
        return {
            "analysis": "nonlinear-modes",
            "method": "extended periodic motion concept (damped nonlinear mode, harmonic balance with AFT)",
            "mode": self.mode_index,
            "contact_mode": self.contact_mode,
            "harmonics": self.H,
            "reference_dof": self.ref_dof,
            "dofs": list(self.dofs),
            "amplitude": "amplitude of the fundamental harmonic of the reference DOF",
            "units": {
                "amplitude_m": "m",
                "f_hz": "Hz",
                "zeta": "- (xi / (2 omega))",
                "xi_1_per_s": "1/s",
                "peak_m": "m (max of |q - mean|)",
                "mean_m": "m",
            },
            "linear": self.linear,
            "points": self.points(),
            "h_convergence": self.h_check,
            "continuation": self.continuation,
            **({"model": self.info["model"]} if "model" in self.info else {}),
        }

    def csv_rows(self):
        header = ["amplitude_m", "f_hz", "zeta", "xi_1_per_s"] + [f"peak_{d}_m" for d in self.dofs]
        rows = [[self.amplitude_m[p], self.f_hz[p], self.zeta[p], self.xi[p], *self.peak[p]] for p in range(len(self))]
        return header, rows

    def summary(self) -> str:
        lines = [
            f"nonlinear mode {self.mode_index} (EPMC, H = {self.H}, {self.contact_mode or 'model'}): "
            f"{len(self)} points, amplitude of {self.ref_dof} {self.amplitude_m.min():.3g}-"
            f"{self.amplitude_m.max():.3g} m"
        ]
        if self.linear:
            lines.append(f"linear mode: f_n = {self.linear['f_hz']:.6g} Hz, zeta = {self.linear['zeta']:.4g}")
        lines.append(f"{'amplitude [m]':>14} {'f [Hz]':>12} {'zeta [-]':>11}")
        for p in range(len(self)):
            lines.append(f"{self.amplitude_m[p]:>14.4e} {self.f_hz[p]:>12.6g} {self.zeta[p]:>11.5g}")
        if self.h_check:
            hc = self.h_check
            lines.append(
                f"convergence in H: H = {hc['H']} -> {hc['H_check']} at {hc['amplitude_m']:.3g} m: "
                f"f changes by {hc['relative_change_f']:.3g}, zeta by {hc['relative_change_zeta']:.3g} "
                "(relative)"
            )
        lines.append(f"continuation: {self.continuation.get('stopped', '')}")
        return "\n".join(lines)

    def plot(self, path=None, title: str | None = None, ax=None):
        """Backbone f(a) and damping zeta(a) against the amplitude (log scale)."""
        fig, axes = plot_axes(ax, (2,), lambda f: f.subplots(2, 1, sharex=True), figsize=(6.4, 6.0))
        a = self.amplitude_m
        axes[0].semilogx(a, self.f_hz, "o-", ms=3)
        axes[0].set_ylabel("natural frequency [Hz]")
        axes[0].grid(True, which="both", alpha=0.3)
        axes[1].semilogx(a, 100 * self.zeta, "o-", ms=3, color="C1")
        axes[1].set_ylabel("damping ratio [%]")
        axes[1].set_xlabel(f"amplitude of {self.ref_dof} (fundamental) [m]")
        axes[1].grid(True, which="both", alpha=0.3)
        axes[0].set_title(title or f"nonlinear mode {self.mode_index} (EPMC, H = {self.H})")
        return finish_plot(fig, path, ax, axes)


def _check_amplitudes(amplitudes) -> np.ndarray:
    a = np.asarray(amplitudes, dtype=float).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError("amplitudes", list(np.asarray(amplitudes).ravel()), "amplitudes > 0 m")
    if a.size > 1 and not (np.all(np.diff(a) > 0) or np.all(np.diff(a) < 0)):
        raise InputError("amplitudes", list(a), "a monotonic sequence of amplitudes")
    return a


def epmc_backbone(
    M,
    C,
    K,
    nonlinearity,
    H: int,
    amplitudes,
    *,
    mode: int = 1,
    static_force=None,
    q0=None,
    Kt0=None,
    n_time: int | None = None,
    h_check: int | None = 0,
    progress: bool | None = None,
    dofs=None,
    contact_mode: str = "",
    info: dict | None = None,
) -> NonlinearModesResult:
    """The EPMC nonlinear mode ``mode`` (1-based, by increasing linear frequency) at each amplitude (m).

    Parameters
    ----------
    M, C, K : ndarray (n, n)
    nonlinearity : callable or None
        ``g(q (N, n), tau (N,)) -> (f, dg/dq)`` as for :class:`HarmonicBalance` (autonomous: tau unused).
    H : int
    amplitudes : sequence of float
        Amplitudes of the fundamental harmonic of the reference DOF, m, monotonic.
    mode : int
        Which linear mode (about ``q0``) the nonlinear mode starts from.
    static_force, q0, Kt0 : ndarray, optional
        Static load (N), the static state it gives (m) and ``dg/dq`` there (N/m).
    h_check : int or None
        Re-solve the largest amplitude with this many harmonics (None: 2 H; 0: skip).
    """
    a = _check_amplitudes(amplitudes)
    M = np.atleast_2d(np.asarray(M, dtype=float))
    n = M.shape[0]
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    Kt = np.atleast_2d(np.asarray(K, dtype=float)) + (0 if Kt0 is None else np.asarray(Kt0, dtype=float))
    lam, V = linear_modes(M, C, Kt)
    if not (isinstance(mode, (int, np.integer)) and 1 <= mode <= lam.size):
        raise InputError("mode", mode, f"a mode number 1..{lam.size} (oscillatory modes of the linearised system)")
    try:
        w_lin, xi_lin, phi = linear_epmc(M, C, Kt, lam[mode - 1], V[:, mode - 1])
    except EPMCFailure as exc:
        raise InputError(
            "mode",
            mode,
            f"a mode with a single (not repeated) linear frequency: {exc} — "
            "e.g. load the bearing so that its stiffness differs between directions",
        ) from None
    ref = int(np.argmax(np.abs(phi)))
    if n_time is None:
        n_time = default_time_samples(H)
    check_size(H, n, n_time)
    hb = HarmonicBalance(M, C, K, nonlinearity, H, 1, static_force, n_time=n_time)
    ep = EPMC(hb, ref, float(np.linalg.norm(Kt, 2)))
    y0 = np.zeros(hb.m + 2)
    y0[:n] = q0
    # q = Re(a phi e^{i tau}) = a Re(phi) cos tau - a Im(phi) sin tau, phi_ref = 1
    y0[n : 2 * n] = a[0] * phi.real
    y0[2 * n : 3 * n] = -a[0] * phi.imag
    y0[hb.m], y0[hb.m + 1] = w_lin, xi_lin
    bar = Progress(a.size, "nonlinear-modes", enabled=progress)
    Y, A, its, stopped = continue_amplitude(ep, y0, a[0], a, bar)
    if A.size == 0:
        raise InputError("amplitudes", float(a[0]), f"a starting amplitude where the EPMC converges ({stopped})")
    reached = A.size == a.size
    if not reached:
        warnings.warn(
            f"nonlinear mode continuation stopped at {A[-1]:.4g} m: {stopped}",
            NumericalWarning,
            stacklevel=user_stacklevel(),
        )
    X = Y[:, : hb.m]
    w, xi = Y[:, hb.m], Y[:, hb.m + 1]
    hc = {}
    H2 = 2 * H if h_check is None else h_check
    if H2:
        if H2 <= H:
            raise InputError("h_check", H2, f"a number of harmonics > H = {H} (or 0 to skip the check)")
        nt2 = max(n_time, default_time_samples(H2))
        check_size(H2, n, nt2, field_h="h_check", field_n=None)
        hb2 = hb.with_harmonics(H2, nt2)
        ep2 = EPMC(hb2, ref, ep.k_scale)
        y2 = np.concatenate([hb.padded(X[-1], H2), Y[-1, hb.m :]])
        try:
            y2, _ = ep2.solve(y2, A[-1])
            hc = {
                "H": H,
                "H_check": H2,
                "amplitude_m": float(A[-1]),
                "relative_change_f": float(abs(y2[-2] - w[-1]) / w[-1]),
                "relative_change_zeta": float(abs(y2[-1] / y2[-2] - xi[-1] / w[-1]) / max(abs(xi[-1] / w[-1]), 1e-300)),
            }
        except EPMCFailure as exc:
            hc = {"H": H, "H_check": H2, "amplitude_m": float(A[-1]), "failed": str(exc)}
            warnings.warn(
                f"convergence check in H failed: {exc}",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
        if "relative_change_f" in hc and max(hc["relative_change_f"], hc["relative_change_zeta"]) > H_TOLERANCE:
            warnings.warn(
                f"nonlinear mode not converged in H: from H = {H} to {H2} the frequency changes by "
                f"{hc['relative_change_f']:.2g} and the damping by {hc['relative_change_zeta']:.2g}; "
                "raise the number of harmonics",
                NumericalWarning,
                stacklevel=user_stacklevel(),
            )
    bar.done(f"{A.size} points")
    dofs = tuple(dofs) if dofs is not None else tuple(f"q{j}" for j in range(n))
    return NonlinearModesResult(
        A,
        w / (2 * np.pi),
        xi / (2 * w),
        xi,
        X,
        dofs,
        dofs[ref],
        int(mode),
        int(H),
        contact_mode,
        hb.peak_amplitudes(X),
        X.reshape(-1, hb.nc, n)[:, 0, :],
        hb.harmonic_amplitudes(X),
        its,
        {
            "f_hz": float(w_lin / 2 / np.pi),
            "zeta": float(xi_lin / 2 / w_lin),
            "eigenvalue_f_n_hz": float(abs(lam[mode - 1]) / 2 / np.pi),
            "eigenvalue_zeta": float(-lam[mode - 1].real / abs(lam[mode - 1])),
        },
        hc,
        {"stopped": stopped, "reached_end": bool(reached), "requested_points": int(a.size)},
        dict(info or {}),
    )


def nonlinear_modes(
    model,
    mode: int = 1,
    amplitudes=None,
    H: int | None = None,
    *,
    contact_mode: str | None = None,
    n_time: int | None = None,
    h_check: int | None = None,
    progress: bool | None = None,
) -> NonlinearModesResult:
    """The damped nonlinear mode ``mode`` of a :class:`rbh.nonlinear.model.NonlinearModel` (EPMC).

    The mode starts from the linear mode about the static equilibrium (the
    contacts' tangent stiffness there); amplitudes default to 30 log-spaced
    values from 1 um to 100 um.  Contact modes ``frozen`` and
    ``cage-averaged`` are autonomous; the rotating cage is not (varying
    compliance) and is refused.
    """
    contact_mode = contact_mode or model.mode
    if contact_mode == "rotating-cage":
        raise InputError(
            "nonlinear.mode",
            contact_mode,
            "'frozen' or 'cage-averaged' for nonlinear modes (a rotating "
            "cage makes the system time-varying, not autonomous)",
        )
    model = model.with_mode(contact_mode)
    H = model.settings.harmonics if H is None else H
    if not (isinstance(H, (int, np.integer)) and H >= 1):
        raise InputError("harmonics", H, "an integer number of harmonics >= 1")
    if amplitudes is None:
        amplitudes = np.geomspace(1e-6, 1e-4, 30)
    if n_time is None:
        n_time = model.settings.time_samples or default_time_samples(H, model.contact.exponent)
    q0 = model.static_equilibrium(contact_mode)
    Kt0 = model.bearing(q0, mode=contact_mode)[1]
    return epmc_backbone(
        model.M,
        model.C,
        model.K,
        model.periodic_nonlinearity(contact_mode),
        H,
        amplitudes,
        mode=mode,
        static_force=model.static_force,
        q0=q0,
        Kt0=Kt0,
        n_time=n_time,
        h_check=h_check,
        progress=progress,
        dofs=model.dofs,
        contact_mode=contact_mode,
        info={"model": model.describe()},
    )
