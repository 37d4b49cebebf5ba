"""The unbalance response of constant-coefficient designs from the sweep's batched modal expansion.

:func:`rbh.analysis.batch.expansion` decomposes the stacked M, C, K of the
designs (one expansion per direction when x and y decouple) and gives poles and
residues; the forward unbalance force combines the two input columns of the
residues once.  Grid and band responses are pole sums; the critical speeds are
refined by bisection on the analytic slope of the orbit amplitude.
"""

from __future__ import annotations

import numpy as np

from ..analysis import batch
from ..analysis.criticals import batch_criticals
from ..analysis.synchronous import orbit_axes

__all__ = ["response_modal"]


class _Modal:
    """The unbalance response of constant-coefficient designs from the poles and residues of
    :func:`rbh.analysis.batch.expansion`.

    The forward force U w^2 e^{i phi} (1, -i) on (x_u, y_u) combines the two input columns of the residues
    once, R_u = R_x - i R_y, so that Q(w) = U w^2 e^{i phi} sum_r R_u,r / (i w - lambda_r): one pole sum
    per output instead of two.
    """

    def __init__(self, cat, kc, cv):
        M, C, K = cat.matrices(kc, cv)
        ju, jo = cat.ju, cat.jo
        outputs = [ju, ju + 1, jo, jo + 1]
        self.cat = cat
        self._sub = None
        if any(ju in b and ju + 1 in b for b in batch.blocks(M, C, K)):
            exp = batch.expansion(M, C, K, [ju, ju + 1], outputs)
            self.lam, self.ok = exp.lam, exp.ok
            self.R = exp.R[..., 0] - 1j * exp.R[..., 1]  # (N, 2n, 4 outputs x_u y_u x_o y_o)
        else:
            # x and y uncoupled (an isotropic or orthotropic machine): one expansion per direction, each of
            # its own block (half the size: an eigen-decomposition costs ~ n^3), their poles side by side
            ex = batch.expansion(M, C, K, [ju], outputs)
            ey = batch.expansion(M, C, K, [ju + 1], outputs)
            self.lam = np.concatenate([ex.lam, ey.lam], axis=1)
            self.R = np.concatenate([ex.R[..., 0], -1j * ey.R[..., 0]], axis=1)
            self.ok = ex.ok & ey.ok

    def response(self, omega):
        """Q (N, nw, 4) at ``omega`` (nw,) rad/s."""
        g = 1.0 / (1j * omega[None, :, None] - self.lam[:, None, :])  # (N, nw, 2n)
        c = self.cat.U * omega**2 * np.exp(1j * self.cat.phase)
        return c[None, :, None] * (g @ self.R)

    def amplitude(self, idx, s_hz, slope: bool = False):
        """Orbit semi-major axis at the unbalance node of designs ``idx`` at speeds ``s_hz`` (P,), or its
        derivative in omega (``slope``): dQ/dw = c' H + c H' with H' = sum -i R / (i w - lambda)^2."""
        w = 2 * np.pi * np.asarray(s_hz, dtype=float)
        if self._sub is None or self._sub[0] is not idx:
            # the refinement asks for the same peaks many times: gather their poles and residues once
            self._sub = (idx, self.lam[idx], self.R[idx][:, :, :2])
        _, lam, R = self._sub  # (P, 2n), (P, 2n, 2)
        g = 1.0 / (1j * w[:, None] - lam)  # (P, 2n)
        H = np.einsum("pr,pro->po", g, R)  # (P, 2)
        rot = self.cat.U * np.exp(1j * self.cat.phase)
        q = (rot * w**2)[:, None] * H  # X, Y
        fwd, bwd = q[:, 0] + 1j * q[:, 1], q[:, 0] - 1j * q[:, 1]
        af, ab = np.abs(fwd), np.abs(bwd)
        if not slope:
            return (af + ab) / 2
        dH = np.einsum("pr,pro->po", -1j * g * g, R)
        dq = (2 * rot * w)[:, None] * H + (rot * w**2)[:, None] * dH
        dfwd, dbwd = dq[:, 0] + 1j * dq[:, 1], dq[:, 0] - 1j * dq[:, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            # a circular orbit has no backward part (ab = 0): its term vanishes
            t_f = np.where(af > 0, (np.conj(fwd) * dfwd).real / af, 0.0)
            t_b = np.where(ab > 0, (np.conj(bwd) * dbwd).real / ab, 0.0)
        return (t_f + t_b) / 2


def response_modal(cat, kc, cv):
    """Grid amplitude, criticals, band response of constant-coefficient designs (rbh.analysis.batch); the
    designs whose expansion failed its self-check are flagged (``ok`` False) for the direct path."""
    modal = _Modal(cat, kc, cv)
    Q = modal.response(cat.omega)
    amp = orbit_axes(Q[..., 0], Q[..., 1])[0]
    ok = modal.ok
    crit = batch_criticals(
        cat.speeds,
        np.where(ok[:, None], amp, 0.0),  # failed designs: no peak here, the direct path finds them
        modal.amplitude,
        slope=lambda idx, s: modal.amplitude(idx, s, True),
    )
    Qb = modal.response(cat.omega_band)
    return amp, crit, Qb[..., 0:2], Qb[..., 2:4], ok
