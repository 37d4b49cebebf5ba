"""The model side of a fit: measured FRFs grouped by grid, model FRFs, weighted residuals and their Jacobian.

For a parameter vector u = log(theta) (and, when fitted, the log of a gain g
on the force channel), the model FRF of each measured FRF is an element of
D(s)^-1, D(s) = K(omega) + s C(omega) + s^2 M at s = i omega (s = i omega + 1/tau
for an exponentially windowed measurement), times the power of i omega of
the measured kind, times g.  The residuals are the real and imaginary parts
of w (g H_model - H_measured); the Jacobian is analytic,
dH/dtheta = -H (dD/dtheta) H, with dD by central differences of the cheap
matrix assembly; dH/d(log g) = g H.

Why a force gain: noise on the force channel biases H1 low by the factor
1 / (1 + G_nn / G_ff) (Bendat & Piersol eq. 9.64), nearly constant over the
band of a flat random excitation.  A physical model cannot absorb a constant
scale without moving its stiffness and damping (the peak height sets the
damping), so the damping comes out several sigma off.  A fitted gain takes
the bias; its uncertainty then enters the covariance of the physical
parameters honestly (an errors-in-variables correction of first order).
"""

from __future__ import annotations

import numpy as np

from ..frfdata import FRFData, kind_power

__all__ = ["FRFModel", "frf_weights", "visible_modes"]

_STEP = 1e-6  # log-parameter step of the dD/dtheta differences


def visible_modes(modes, frfs, threshold=1e-3):
    """The modes of a ModalResult that the FRFs' DOF pairs see (|shape(out) shape(in)| > threshold)."""
    out = []
    for m in modes.modes:
        part = max((abs(m.shape.get(f.output, 0)) * abs(m.shape.get(f.input, 0)) for f in frfs), default=0.0)
        if part > threshold:
            out.append(m)
    return out


def frf_weights(frf: FRFData, mode: str) -> np.ndarray:
    """Weights of one FRF: ``coherence`` 1/sigma_H, ``relative`` 1/|H|, ``uniform`` 1/max|H|."""
    mag = np.abs(frf.H)
    floor = 1e-12 * mag.max()
    if mode == "coherence":
        rel = frf.relative_sigma()
        return 1.0 / (np.maximum(mag, floor) * np.maximum(rel, 1e-6))
    if mode == "relative":
        return 1.0 / np.maximum(mag, floor)
    return np.full(mag.shape, 1.0 / mag.max())


class _Group:
    """Measured FRFs sharing a frequency grid and window: one inverse of D per evaluation."""

    def __init__(self, omega, tau):
        self.omega = omega
        self.tau = tau
        self.s = 1j * omega + (1.0 / tau if tau else 0.0)
        self.items = []  # (frf, out_idx, in_idx, factor, weights)


def _matrices(system):
    """(M, C, K) of a constant system, else None (K(omega), C(omega) are then assembled per frequency)."""
    if not system.is_constant:
        return None
    K, C = system.K(0.0)[0], system.C(0.0)[0]
    return system.M, C, K


def _dynamic(system, g, mck=None):
    if mck is not None:  # constant coefficients: three n x n matrices broadcast over frequency
        M, C, K = mck
        return K[None] + g.s[:, None, None] * C[None] + (g.s**2)[:, None, None] * M[None]
    K, C = system.K(g.omega), system.C(g.omega)
    return K + g.s[:, None, None] * C + (g.s**2)[:, None, None] * system.M[None]


class FRFModel:
    """Weighted residuals of the model against measured FRFs, as functions of u = log(theta) [, log g].

    Parameters
    ----------
    param : Parameterisation
    frfs : list of FRFData
        Mapped onto DOFs of ``param.base_system``.
    weight : str
        Weighting (see :func:`frf_weights`).
    gain : bool
        Fit a gain on the force channel (the last entry of u).
    progress : Progress, optional
    """

    def __init__(self, param, frfs, weight: str, gain: bool = False, progress=None):
        self.param = param
        self.names = list(param.names)
        self.gain = bool(gain)
        self.progress = progress
        system0 = param.base_system
        self.groups: list[_Group] = []
        for f in frfs:
            g = next(
                (
                    g
                    for g in self.groups
                    if g.omega.shape == f.omega.shape and np.array_equal(g.omega, f.omega) and g.tau == f.exp_tau_s
                ),
                None,
            )
            if g is None:
                g = _Group(f.omega, f.exp_tau_s)
                self.groups.append(g)
            p_kind = kind_power(f.kind)
            if f.exp_tau_s:
                # the window acts on the measured quantity's impulse response: (s')^p_q, then converted by (i omega)^dp
                q = f.info.get("response_quantity")
                p_q = {"displacement": 0, "velocity": 1, "acceleration": 2}.get(q, p_kind)
                factor = g.s**p_q * (1j * g.omega) ** (p_kind - p_q)
            else:
                factor = (1j * g.omega) ** p_kind
            g.items.append((f, system0.index(f.output), system0.index(f.input), factor, frf_weights(f, weight)))
        self._cache: dict = {}

    @property
    def frfs(self) -> list:
        """The measured FRFs in residual order."""
        return [f for g in self.groups for f, *_ in g.items]

    @property
    def weights(self) -> list:
        """The weights of each measured FRF, in residual order."""
        return [w for g in self.groups for *_, w in g.items]

    @property
    def n_data(self) -> int:
        return 2 * sum(f.f_hz.size for f in self.frfs)

    def clusters(self, bins: int = 8) -> np.ndarray:
        """Frequency-block label of every residual (blocks of ``bins`` lines of the coarsest grid, all FRFs)."""
        df = max(float(np.median(np.diff(f.f_hz))) for f in self.frfs)
        ids = [np.floor(f.f_hz / (bins * df)).astype(np.int64) for f in self.frfs]
        return np.concatenate([np.concatenate([k, k]) for k in ids])

    def _split(self, u):
        u = np.asarray(u, dtype=float)
        if self.gain:
            return u[:-1], float(np.exp(u[-1]))
        return u, 1.0

    def _inverses(self, u_theta):
        key = u_theta.tobytes()
        if key not in self._cache:
            self._cache.clear()
            system = self.param.system(np.exp(u_theta))
            mck = _matrices(system)
            self._cache[key] = (system, [np.linalg.inv(_dynamic(system, g, mck)) for g in self.groups])
        return self._cache[key]

    def model(self, u) -> list:
        """Model FRFs (gain included), one array per measured FRF, in residual order."""
        u_theta, gain = self._split(u)
        _, invs = self._inverses(u_theta)
        return [
            gain * fac * inv[:, o, i] for g, inv in zip(self.groups, invs, strict=True) for (f, o, i, fac, w) in g.items
        ]

    def residual(self, u) -> np.ndarray:
        hs = self.model(u)
        items = [it for g in self.groups for it in g.items]
        r = np.concatenate(
            [
                np.concatenate([(w * (h - f.H)).real, (w * (h - f.H)).imag])
                for (f, o, i, fac, w), h in zip(items, hs, strict=True)
            ]
        )
        if self.progress is not None:
            theta, _ = self._split(u)
            self.progress.update(
                message=f"cost {0.5 * float(r @ r):.6g} at "
                + ", ".join(f"{n}={v:.5g}" for n, v in zip(self.names, np.exp(theta), strict=True))
            )
        return r

    def jacobian(self, u) -> np.ndarray:
        u_theta, gain = self._split(u)
        _, invs = self._inverses(u_theta)
        cols = []
        for j in range(len(self.names)):
            up, um = u_theta.copy(), u_theta.copy()
            up[j] += _STEP
            um[j] -= _STEP
            sp, sm = self.param.system(np.exp(up)), self.param.system(np.exp(um))
            mp, mm = _matrices(sp), _matrices(sm)
            col = []
            for g, inv in zip(self.groups, invs, strict=True):
                if mp is not None and mm is not None:
                    # dD/du = dK + s dC + s^2 dM with constant n x n differences; dH = -H dD H
                    dM, dC, dK = ((a - b) / (2 * _STEP) for a, b in zip(mp, mm, strict=True))
                    for _f, o, i, fac, w in g.items:
                        a, b = inv[:, o, :], inv[:, :, i]
                        dh = (
                            -gain
                            * fac
                            * (
                                np.einsum("ka,ab,kb->k", a, dK, b)
                                + g.s * np.einsum("ka,ab,kb->k", a, dC, b)
                                + g.s**2 * np.einsum("ka,ab,kb->k", a, dM, b)
                            )
                        )
                        col.append(np.concatenate([(w * dh).real, (w * dh).imag]))
                    continue
                dD = (_dynamic(sp, g) - _dynamic(sm, g)) / (2 * _STEP)
                for _f, o, i, fac, w in g.items:
                    dh = -gain * fac * np.einsum("ka,kab,kb->k", inv[:, o, :], dD, inv[:, :, i])
                    col.append(np.concatenate([(w * dh).real, (w * dh).imag]))
            cols.append(np.concatenate(col))
        if self.gain:
            items = [it for g in self.groups for it in g.items]
            cols.append(
                np.concatenate(
                    [
                        np.concatenate([(w * h).real, (w * h).imag])
                        for (f, o, i, fac, w), h in zip(items, self.model(u), strict=True)
                    ]
                )
            )
        return np.column_stack(cols)
