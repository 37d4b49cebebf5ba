"""The steady self-heating temperature of many layer designs (the ``temperature`` metric).

At the band speed of largest loss, the loss of every tabulated temperature's
moduli heats a 1-D slab (:func:`rbh.analysis.thermal.slab_temperature`,
vectorised here); the fixed point T = T_out(T) is the first crossing in the
table, refined by linear interpolation; +inf under thermal runaway.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.thermal import ThermalSettings, layer_volume

__all__ = ["layer_temperatures"]


def _slab_temperature(t, k, qdot, T1, T2, h1, h2, which="mean"):
    """Mean (or peak) temperature of the slab of :func:`rbh.analysis.thermal.slab_temperature`, vectorised."""
    R1 = 0.0 if h1 is None else 1.0 / h1
    R2 = 0.0 if h2 is None else 1.0 / h2
    a = (T2 - T1 + qdot * t**2 / (2 * k) + R2 * qdot * t) / (t + (R1 + R2) * k)
    T0 = T1 + R1 * k * a
    if which == "mean":
        return T0 + a * t / 2 - qdot * t**2 / (6 * k)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(qdot > 0, np.clip(a * k / np.where(qdot > 0, qdot, 1.0), 0.0, t), np.where(a > 0, t, 0.0))
    return T0 + a * z - qdot * z**2 / (2 * k)


def layer_temperatures(cat, supports, Zb, ZT, qo_band):
    th: ThermalSettings = cat.thermal
    N = len(supports)
    w_b = cat.omega_band
    # loss at ambient moduli over the band; the heating is taken at the band speed of the largest loss
    P_b = 0.5 * np.real(np.sum(np.conj(1j * w_b[None, :, None] * qo_band) * Zb * qo_band, axis=-1))
    b = np.argmax(P_b, axis=1)
    rows = np.arange(N)
    ZTb = ZT[rows, :, b, :]  # (N, nT, 2)
    w = w_b[b][:, None]  # (N, 1)
    Dr = cat.D_band[b][:, None]  # (N, 1, n, n)
    F = cat.F_band[b][:, None]  # (N, 1, n)
    Q = cat._solve(Dr, ZTb, F)  # (N, nT, n)
    qo = Q[..., cat.jo : cat.jo + 2]
    P = 0.5 * np.real(np.sum(np.conj(1j * w[..., None] * qo) * ZTb * qo, axis=-1))  # (N, nT)
    V = np.array([layer_volume(s) for s in supports])
    t = np.array([s.thickness for s in supports])
    T_out = _slab_temperature(
        t[:, None], th.conductivity, P / V[:, None], cat.T1, cat.T2, th.h_housing, th.h_foundation, th.modulus_at
    )
    g = T_out - cat.T_table[None, :]
    result = np.full(N, math.inf)
    nonpos = g <= 0
    has = nonpos.any(axis=1)
    first = np.argmax(nonpos, axis=1)
    for d in np.flatnonzero(has):
        j = first[d]
        if j == 0:
            result[d] = T_out[d, 0]
            continue
        g0, g1 = g[d, j - 1], g[d, j]
        x0, x1 = cat.T_table[j - 1], cat.T_table[j]
        result[d] = x0 + (x1 - x0) * g0 / (g0 - g1)
    return result
