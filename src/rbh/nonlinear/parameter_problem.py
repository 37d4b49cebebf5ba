"""The harmonic-balance equations at a fixed frequency as functions of a model parameter (interpolated models).

:class:`ParameterProblem` builds the nonlinear model at Chebyshev nodes of
the parameter's range and interpolates its numeric arrays in p, so that the
continuation (:func:`rbh.nonlinear.parameter.parameter_response`) evaluates
the residual at any p without rebuilding the model; see that module for the
method and its checks.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .hbm import HarmonicBalance, NewtonFailure

__all__ = ["ParameterProblem"]


class ParameterProblem:
    """The harmonic-balance equations at fixed omega as functions of the parameter p.

    Duck-types the :class:`HarmonicBalance` interface that the continuation
    uses (``residual``, ``residual_and_jacobians``, ``solve``, ``m``) with p
    in place of omega.

    Parameters
    ----------
    models : callable
        ``models(p) -> NonlinearModel`` (already with the fixed contact
        constants and mode).
    lo, hi : float
        Range of p (SI).
    omega : float
        Excitation frequency, rad/s.
    H, n_time : int
    nodes : int
        Chebyshev nodes of the interpolation.
    margin : float
        The model is evaluated on the range widened by this fraction of its
        span on each side (room for the last step before landing on an end);
        further out the continuation sees no solution (:attr:`domain`).
    """

    _FIELDS = ("M", "C", "K", "static_force", "forcing", "unbalance")

    def __init__(self, models, lo, hi, omega, H, n_time=None, nodes=11, margin=0.25):
        from scipy.interpolate import BarycentricInterpolator

        from .response import harmonic_balance_problem

        self._hbp = harmonic_balance_problem
        self.omega, self.H = float(omega), int(H)
        a, b = min(lo, hi), max(lo, hi)
        self.span = b - a
        # The interpolating polynomial is the model only on and near its nodes: outside the range its round-off
        # grows like |T_{nodes-1}| (x 8e3 a quarter span beyond, x 2e7 one span beyond; a force amplitude
        # interpolated from 2.2-2.5 kN nodes comes out as 256 N at -470 N, and can come out as exactly 0 N).
        # The corrector's line search tries points that far out (Newton steps of 20 kN near a fold), so the
        # equations are not evaluated there at all.
        self.domain = (a - margin * self.span, b + margin * self.span)
        k = np.arange(nodes)
        ps = 0.5 * (a + b) - 0.5 * (b - a) * np.cos(np.pi * k / (nodes - 1))
        built = [models(float(p)) for p in ps]
        self.base = built[0]
        self.varying = [
            f for f in self._FIELDS if any(not np.array_equal(getattr(m, f), getattr(self.base, f)) for m in built)
        ]
        if any(m.contact.radial_clearance != self.base.contact.radial_clearance for m in built):
            self.varying.append("clearance")
        if any(m.contact.K_n != self.base.contact.K_n for m in built):
            self.varying.append("K_n")
        self._interp = {
            f: BarycentricInterpolator(ps, np.array([self._value(m, f) for m in built])) for f in self.varying
        }
        mid = 0.5 * (ps[1:] + ps[:-1])
        err = 0.0
        for p in mid[:: max(1, len(mid) // 3)]:
            direct = models(float(p))
            for f in self.varying:
                v, w = self._value(direct, f), self._interp[f](p)
                scale = max(float(np.max(np.abs(v))), 1e-300)
                err = max(err, float(np.max(np.abs(w - v))) / scale)
        self.interpolation_error = err
        self.hb0 = self._hbp(self.base, self.H, n_time=n_time)
        self.n_time = self.hb0.n_time
        self.m = self.hb0.m
        self._cache: dict[float, HarmonicBalance] = {}

    def with_time_samples(self, n_time: int) -> None:
        """Use ``n_time`` AFT samples from now on (the problems built at earlier values are dropped)."""
        self.hb0 = self._hbp(self.base, self.H, n_time=int(n_time))
        self.n_time = self.hb0.n_time
        self._cache.clear()

    @staticmethod
    def _value(model, f):
        if f == "clearance":
            return np.array(model.contact.radial_clearance)
        if f == "K_n":
            return np.array(model.contact.K_n)
        return np.asarray(getattr(model, f))

    def model_at(self, p: float):
        """The nonlinear model at p (interpolated arrays)."""
        kw = {f: self._interp[f](p) for f in self.varying if f not in ("clearance", "K_n")}
        for f in ("static_force",):
            if f in kw:
                kw[f] = np.real(kw[f]).astype(float)
        contact = self.base.contact
        if "clearance" in self.varying:
            contact = replace(contact, radial_clearance=float(np.real(self._interp["clearance"](p))))
        if "K_n" in self.varying:
            contact = replace(contact, K_n=float(np.real(self._interp["K_n"](p))))
        for f in ("M", "C", "K"):
            if f in kw:
                kw[f] = np.real(kw[f])
        return replace(self.base, contact=contact, **kw)

    def hb_at(self, p: float) -> HarmonicBalance:
        p = float(p)
        hb = self._cache.get(p)
        if hb is None:
            if len(self._cache) > 256:
                self._cache.clear()
            hb = self._cache[p] = self._hbp(self.model_at(p), self.H, n_time=self.n_time)
        return hb

    def inside(self, p) -> bool:
        """Whether p is in :attr:`domain`, where the interpolated model is the model."""
        return bool(self.domain[0] <= p <= self.domain[1])

    def residual(self, X, p):
        if not self.inside(p):  # an infinite residual: the corrector's line search steps back towards the range
            return np.full(self.m, np.inf)
        return self.hb_at(p).residual(X, self.omega)

    def residual_and_jacobians(self, X, p):
        if not self.inside(p):
            raise NewtonFailure(f"parameter value {float(p):.6g} outside the interpolated range {self.domain}")
        R, JX, _ = self.hb_at(p).residual_and_jacobians(X, self.omega)
        d = 1e-6 * self.span
        Jp = (self.hb_at(p + d).residual(X, self.omega) - self.hb_at(p - d).residual(X, self.omega)) / (2 * d)
        return R, JX, Jp

    def solve(self, X0, p, x_scale, f_scale, tol=1e-10, maxiter=50):
        return self.hb_at(p).solve(X0, self.omega, x_scale, f_scale, tol=tol, maxiter=maxiter)
