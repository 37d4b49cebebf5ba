"""Multi-harmonic balance with alternating frequency-time (AFT) evaluation of the nonlinear forces.

The periodic solution of

.. math::

    M \\ddot q + C \\dot q + K q + g(q, \\tau) = f_s + \\mathrm{Re}\\big[(P_0 + \\omega^2 P_2)
    e^{i \\omega t}\\big]

is sought as a truncated Fourier series in the phase tau = omega_0 t of the
fundamental omega_0 = omega / nu (nu = 1, or 2, 3, ... for subharmonic
responses, e.g. after a period doubling):

.. math::

    q(\\tau) = X_0 + \\sum_{k=1}^{H} X_{c,k} \\cos k\\tau + X_{s,k} \\sin k\\tau .

The coefficients are stored harmonic-major, ``X[c, r]`` with ``c = 0``
(mean), ``2k - 1`` (cos k tau), ``2k`` (sin k tau) and ``r`` the DOF; flat
vectors are ``X.reshape(-1)``.  The residual is

.. math::

    R(X, \\omega) = D(\\omega) X + \\mathcal{F}[g(\\mathcal{F}^{-1}[X], \\tau)] - F(\\omega) ,

with the block-diagonal linear operator D (blocks ``K - (k w0)^2 M`` and
``+-k w0 C``), the nonlinear force sampled at N equally spaced phases
(inverse real FFT), transformed back by a real FFT (the AFT scheme of
Cameron & Griffin, J. Appl. Mech. 56 (1989) 149-154), and the excitation F at
harmonic nu.  The Jacobian dR/dX = D + F[dg/dq E] is assembled by the same
FFT applied to the sampled tangent stiffness times the basis (no finite
differences), and dR/domega analytically.  N defaults to the power of two
>= max(64, 8 H): the contact forces are only C^1, and aliasing of their
higher harmonics into the retained ones falls with N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError

__all__ = ["HBM_MEMORY", "HarmonicBalance", "NewtonFailure", "default_time_samples", "work_bytes"]

#: largest working memory (bytes) one harmonic-balance problem may need; larger ones are refused
HBM_MEMORY = 512 * 2**20


class NewtonFailure(RuntimeError):
    """Newton's method did not converge (a numerical, not an input, problem)."""


def default_time_samples(H: int, exponent: float | None = None) -> int:
    """AFT samples per period: the power of two >= max(64, 8 H), four times that for exponents below 3/2.

    A contact law delta^n has a corner of order n where a contact opens, so
    the Fourier coefficients of the force fall only as k^-(n+1): rollers (n =
    10/9) alias much more than balls (n = 3/2).  The check of
    :func:`rbh.nonlinear.convergence.aliasing` doubles N further when needed.
    """
    base = max(64, 8 * H)
    if exponent is not None and exponent < 1.5:
        base *= 4
    return int(2 ** math.ceil(math.log2(base)))


def work_bytes(H: int, n: int, n_time: int) -> int:
    """Working memory (bytes) of one Newton step: the sampled Jacobian (N, n, n, 2H+1) and a few (m, m)."""
    nc = 2 * H + 1
    m = nc * n
    return 8 * (2 * n_time * n * n * nc + 6 * m * m)


def check_size(H: int, n: int, n_time: int, field_h: str = "harmonics", field_n: str | None = "time_samples") -> None:
    """Refuse a problem whose working memory exceeds :data:`HBM_MEMORY`, naming the field that makes it so.

    ``field_n`` None: the sample count was derived from H (so H is to blame).
    """
    need = work_bytes(H, n, n_time)
    if need <= HBM_MEMORY:
        return
    nc = 2 * H + 1
    by_samples = field_n is not None and 2 * n_time * n * n * nc >= 6 * (nc * n) ** 2
    limit = HBM_MEMORY / 2**20
    if by_samples:
        raise InputError(
            field_n,
            n_time,
            f"fewer AFT samples: {n_time} samples with H = {H} need {need / 2**30:.3g} GiB (bound {limit:.0f} MiB)",
        )
    raise InputError(
        field_h, H, f"fewer harmonics: H = {H} with {n} DOF needs {need / 2**30:.3g} GiB (bound {limit:.0f} MiB)"
    )


@dataclass
class HarmonicBalance:
    """The harmonic-balance equations of one periodic problem.

    Parameters
    ----------
    M, C, K : ndarray (n, n)
        Linear mass, damping and stiffness.
    nonlinearity : callable or None
        ``g(q (N, n), tau (N,)) -> (f (N, n), dg/dq (N, n, n))``.
    H : int
        Number of harmonics of omega_0 = omega / nu.
    nu : int
        Subharmonic order: the excitation is harmonic nu of the fundamental.
    static_force : ndarray (n,)
    P0, P2 : ndarray (n,) complex
        Excitation ``Re((P0 + omega^2 P2) e^{i omega t})``.
    n_time : int, optional
        AFT samples per period (default :func:`default_time_samples`).
    switching : callable or None
        ``gaps(q (N, n), tau (N,)) -> (N, k)``: quantities whose sign changes
        are the non-smooth points of ``g`` (contact gaps).  Used to find
        contact changes along an orbit and as events of the shooting
        (:mod:`rbh.nonlinear.shooting`); None: ``g`` is smooth.
    pointwise : callable or None
        ``g1(q (n,), tau) -> (f (n,), dg/dq (n, n))``: the same law for one
        state, faster for integrators (default: ``nonlinearity`` on one
        sample).
    force : callable or None
        ``f(q (N, n), tau (N,)) -> (N, n)``: the force of ``nonlinearity``
        alone, for residuals without Jacobian (default: ``nonlinearity``'s
        force).
    pointwise_force : callable or None
        ``f1(q (n,), tau) -> f (n,)``: the force of ``pointwise`` alone, for
        the right-hand side of a state integration (default: ``pointwise``'s
        force).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    nonlinearity: Callable | None
    H: int
    nu: int = 1
    static_force: np.ndarray | None = None
    P0: np.ndarray | None = None
    P2: np.ndarray | None = None
    n_time: int | None = None
    switching: Callable | None = None
    pointwise: Callable | None = None
    pointwise_force: Callable | None = None
    force: Callable | None = None

    def __post_init__(self):
        self.M = np.atleast_2d(np.asarray(self.M, dtype=float))
        self.C = np.atleast_2d(np.asarray(self.C, dtype=float))
        self.K = np.atleast_2d(np.asarray(self.K, dtype=float))
        n = self.n = self.M.shape[0]
        if not (isinstance(self.H, (int, np.integer)) and self.H >= 1):
            raise InputError("harmonics", self.H, "an integer number of harmonics >= 1")
        if not (isinstance(self.nu, (int, np.integer)) and self.nu >= 1):
            raise InputError("subharmonic", self.nu, "an integer >= 1")
        if self.nu > self.H:
            raise InputError(
                "harmonics",
                self.H,
                f"at least the subharmonic order ({self.nu}) so that the excitation is a retained harmonic",
            )
        if self.n_time is not None and int(self.n_time) < 2 * self.H + 2:
            raise InputError("time_samples", self.n_time, f"at least 2 H + 2 = {2 * self.H + 2} samples")
        # the memory bound before anything of that size is allocated
        if self.n_time is None:
            check_size(int(self.H), n, 2 ** math.ceil(math.log2(max(64, 8 * self.H))), field_n=None)
        else:
            check_size(int(self.H), n, int(self.n_time))
        self.n_time = default_time_samples(self.H) if self.n_time is None else int(self.n_time)
        z = np.zeros(n)
        self.static_force = z.copy() if self.static_force is None else np.asarray(self.static_force, dtype=float)
        self.P0 = z.astype(complex) if self.P0 is None else np.asarray(self.P0, dtype=complex)
        self.P2 = z.astype(complex) if self.P2 is None else np.asarray(self.P2, dtype=complex)
        self.nc = 2 * self.H + 1
        self.m = self.nc * n
        self.tau = 2 * np.pi * np.arange(self.n_time) / self.n_time
        self.E = self.basis(self.tau)
        # the forward transform of the AFT samples as a matrix: for the few harmonics and samples of the
        # harmonic balance one small matrix product costs a tenth of an FFT call (whose overhead dominates)
        self._W = (2.0 / self.n_time) * self.E.T
        self._W[0] *= 0.5
        self._build_linear()

    # ----- Fourier machinery ------------------------------------------------
    def basis(self, tau) -> np.ndarray:
        """Basis functions at phases ``tau``: (len(tau), 2H+1) = [1, cos tau, sin tau, cos 2tau, ...]."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        k = np.arange(1, self.H + 1)
        out = np.empty((tau.size, self.nc))
        out[:, 0] = 1.0
        out[:, 1::2] = np.cos(np.outer(tau, k))
        out[:, 2::2] = np.sin(np.outer(tau, k))
        return out

    def to_time(self, X: np.ndarray, n_time: int | None = None) -> np.ndarray:
        """Samples ``(..., N, n)`` at tau_j = 2 pi j / N of coefficients ``X (..., 2H+1, n)`` (inverse FFT)."""
        N = self.n_time if n_time is None else int(n_time)
        if N < 2 * self.H + 2:
            raise ValueError("need at least 2 H + 2 samples")
        X = np.asarray(X, dtype=float)
        if N == self.n_time:
            return self.E @ X
        spec = np.zeros(X.shape[:-2] + (N // 2 + 1, X.shape[-1]), dtype=complex)
        spec[..., 0, :] = N * X[..., 0, :]
        spec[..., 1 : self.H + 1, :] = 0.5 * N * (X[..., 1::2, :] - 1j * X[..., 2::2, :])
        return np.fft.irfft(spec, n=N, axis=-2)

    def to_freq(self, f: np.ndarray) -> np.ndarray:
        """Fourier coefficients (2H+1, ...) of samples ``f (N, ...)`` (real FFT along axis 0)."""
        N = f.shape[0]
        if N == self.n_time:
            return (self._W @ f.reshape(N, -1)).reshape((self.nc,) + f.shape[1:])
        S = np.fft.rfft(f, axis=0)
        out = np.empty((self.nc,) + f.shape[1:])
        out[0] = S[0].real / N
        out[1::2] = 2.0 * S[1 : self.H + 1].real / N
        out[2::2] = -2.0 * S[1 : self.H + 1].imag / N
        return out

    # ----- the equations ----------------------------------------------------
    def _build_linear(self):
        n, H, nu = self.n, self.H, self.nu
        DK = np.kron(np.eye(self.nc), self.K)
        DM = np.zeros((self.m, self.m))
        DC = np.zeros((self.m, self.m))
        for k in range(1, H + 1):
            w = k / nu
            ic, is_ = slice((2 * k - 1) * n, 2 * k * n), slice(2 * k * n, (2 * k + 1) * n)
            DM[ic, ic] = DM[is_, is_] = w * w * self.M
            DC[ic, is_] = w * self.C
            DC[is_, ic] = -w * self.C
        self.DK, self.DM, self.DC = DK, DM, DC
        self._Fs = np.zeros(self.m)
        self._Fs[:n] = self.static_force
        ic, is_ = slice((2 * nu - 1) * n, 2 * nu * n), slice(2 * nu * n, (2 * nu + 1) * n)
        self._F0, self._F2 = np.zeros(self.m), np.zeros(self.m)
        self._F0[ic], self._F0[is_] = self.P0.real, -self.P0.imag
        self._F2[ic], self._F2[is_] = self.P2.real, -self.P2.imag

    def linear_operator(self, omega: float) -> np.ndarray:
        """D(omega) (m, m)."""
        return self.DK - omega * omega * self.DM + omega * self.DC

    def excitation(self, omega: float) -> np.ndarray:
        """F(omega) (m,): static load in the mean, forcing at harmonic nu."""
        return self._Fs + self._F0 + omega * omega * self._F2

    def nonlinear_terms(self, X: np.ndarray, jacobian: bool = True):
        """Fourier coefficients of g (m,) and, if asked, dF_nl/dX (m, m)."""
        if self.nonlinearity is None:
            return np.zeros(self.m), (np.zeros((self.m, self.m)) if jacobian else None)
        Xm = X.reshape(self.nc, self.n)
        q = self.to_time(Xm)
        if not jacobian and self.force is not None:
            return self.to_freq(self.force(q, self.tau)).reshape(-1), None
        f, Kt = self.nonlinearity(q, self.tau)
        Fn = self.to_freq(f).reshape(-1)
        if not jacobian:
            return Fn, None
        # dF[c, r]/dX[d, s] = FFT_t[ Kt[t, r, s] E[t, d] ]
        G = Kt[:, :, :, None] * self.E[:, None, None, :]
        J = self.to_freq(G).transpose(0, 1, 3, 2).reshape(self.m, self.m)
        return Fn, J

    def residual(self, X: np.ndarray, omega: float) -> np.ndarray:
        Fn, _ = self.nonlinear_terms(X, jacobian=False)
        return self.linear_operator(omega) @ X + Fn - self.excitation(omega)

    def residual_and_jacobians(self, X: np.ndarray, omega: float):
        """R (m,), dR/dX (m, m) and dR/domega (m,)."""
        Fn, Jn = self.nonlinear_terms(X)
        R = self.linear_operator(omega) @ X + Fn - self.excitation(omega)
        JX = self.linear_operator(omega) + Jn
        Jw = (-2.0 * omega * self.DM + self.DC) @ X - 2.0 * omega * self._F2
        return R, JX, Jw

    # ----- starting point and solution at a fixed frequency ------------------
    def linear_guess(self, omega: float, q0: np.ndarray, Kt0: np.ndarray | None = None) -> np.ndarray:
        """Coefficients of the response linearised about the static state ``q0`` (``Kt0`` = dg/dq there)."""
        X = np.zeros((self.nc, self.n))
        X[0] = q0
        Kt = self.K + (np.zeros_like(self.K) if Kt0 is None else Kt0)
        D = Kt - omega * omega * self.M + 1j * omega * self.C
        P = self.P0 + omega * omega * self.P2
        Q = np.linalg.solve(D, P)
        X[2 * self.nu - 1] = Q.real
        X[2 * self.nu] = -Q.imag
        return X.reshape(-1)

    def solve(
        self, X0: np.ndarray, omega: float, x_scale: float, f_scale: float, tol: float = 1e-10, maxiter: int = 50
    ) -> tuple[np.ndarray, int]:
        """Newton's method with a backtracking line search at fixed omega.

        Convergence: ``|R| <= tol f_scale`` and the last step ``<= tol x_scale``
        (root-mean-square norms).

        Raises
        ------
        NewtonFailure
        """
        X = np.array(X0, dtype=float)
        R, J, _ = self.residual_and_jacobians(X, omega)
        norm = np.linalg.norm(R) / f_scale
        for it in range(1, maxiter + 1):
            dX = _solve(J, -R)
            lam = 1.0
            for _ in range(40):
                Xn = X + lam * dX
                Rn = self.residual(Xn, omega)
                nn = np.linalg.norm(Rn) / f_scale
                if nn <= (1 - 1e-4 * lam) * norm or nn < tol:
                    break
                lam *= 0.5
            X, norm = Xn, nn
            step = lam * np.linalg.norm(dX) / x_scale
            if norm < tol and step < tol * max(1.0, np.linalg.norm(X) / x_scale):
                return X, it
            R, J, _ = self.residual_and_jacobians(X, omega)
        raise NewtonFailure(f"harmonic balance did not converge at {omega / 2 / np.pi:.6g} Hz (residual {norm:.3g})")

    # ----- post-processing ----------------------------------------------------
    def padded(self, X: np.ndarray, H: int) -> np.ndarray:
        """Coefficients ``X`` (flat) of this H as coefficients of ``H`` harmonics (zeros added, or truncated)."""
        Xm = X.reshape(self.nc, self.n)
        out = np.zeros((2 * H + 1, self.n))
        c = min(self.nc, 2 * H + 1)
        out[:c] = Xm[:c]
        return out.reshape(-1)

    def with_harmonics(self, H: int, n_time: int | None = None) -> "HarmonicBalance":
        return HarmonicBalance(
            self.M,
            self.C,
            self.K,
            self.nonlinearity,
            H,
            self.nu,
            self.static_force,
            self.P0,
            self.P2,
            n_time,
            self.switching,
            self.pointwise,
            self.pointwise_force,
            self.force,
        )

    def contact_changes(self, X: np.ndarray, n_time: int | None = None) -> np.ndarray:
        """Whether any gap of :attr:`switching` changes sign along the orbits ``X (..., m)`` (...,) bool."""
        X = np.asarray(X, dtype=float)
        lead = X.shape[:-1]
        if self.switching is None:
            return np.zeros(lead, dtype=bool)
        N = n_time or self.n_time
        q = self.to_time(X.reshape(lead + (self.nc, self.n)), N)
        tau = 2 * np.pi * np.arange(N) / N
        G = np.asarray(self.switching(q, tau))  # (..., N, k)
        return np.any(np.any(G > 0, axis=-2) & np.any(G <= 0, axis=-2), axis=-1)

    def state_at(self, X: np.ndarray, omega: float, tau: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Displacement (n,) and velocity (n,) of the orbit at phase ``tau`` (t = tau / omega_0)."""
        Xm = np.asarray(X).reshape(self.nc, self.n)
        k = np.arange(1, self.H + 1)[:, None]
        c, s = np.cos(k * tau), np.sin(k * tau)
        q = Xm[0] + np.sum(Xm[1::2] * c + Xm[2::2] * s, axis=0)
        w0 = omega / self.nu
        v = w0 * np.sum(k * (-Xm[1::2] * s + Xm[2::2] * c), axis=0)
        return q, v

    def harmonic_amplitudes(self, X: np.ndarray) -> np.ndarray:
        """|X_k| (..., H+1, n): the mean (k = 0) and the amplitude of each harmonic k omega_0."""
        Xm = np.asarray(X).reshape(X.shape[:-1] + (self.nc, self.n))
        out = np.empty(Xm.shape[:-2] + (self.H + 1, self.n))
        out[..., 0, :] = Xm[..., 0, :]
        out[..., 1:, :] = np.hypot(Xm[..., 1::2, :], Xm[..., 2::2, :])
        return out

    def peak_amplitudes(self, X: np.ndarray, n_time: int | None = None) -> np.ndarray:
        """max over the period of |q(t) - mean| (..., n) in m, on a fine grid (>= 32 samples per harmonic)."""
        N = n_time or max(512, 32 * self.H)
        Xm = np.asarray(X).reshape(X.shape[:-1] + (self.nc, self.n))
        q = self.to_time(Xm, N)
        return np.max(np.abs(q - Xm[..., None, 0, :]), axis=-2)


def _solve(J, b):
    try:
        return np.linalg.solve(J, b)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(J, b, rcond=None)[0]
