"""numba kernels of a frequency-dependent layer's law and the 2x2 solve (issue 12 section 2).

Imported only through :func:`rbh.analysis.compiled.law_kernels`.  A scalar
loop that calls ``log``, ``exp`` and the complex exponential per point is no
faster than numpy here (numpy's transcendental functions are vectorised,
numba's scalar calls are not: measured 160-200 ns per point for the bushing,
as slow as the numpy passes).  So r = (omega tau)^alpha stays numpy's
whole-array square roots (or log and exp), and the rest, which numpy does in
some sixty passes over memory, is fused into two compiled loops (the one
exponential and one tangent per point that the end factor needs since round
5 are scalar calls in the loop: cheaper than numpy's complex exponential
pass they replace, docs/benchmarks.md):

* :func:`moduli_mu` — from r = (omega tau)^alpha: the
  fractional Zener modulus of :meth:`rbh.material_laws.FractionalZener._modulus`
  (E* = E_inf - (E_inf - E_0)(1 + r e^{i pi alpha / 2}) / |1 + x|^2), G* and 1/K* of
  :meth:`rbh.material_laws.Material.moduli` (nu or a real bulk modulus), and
  for the thin-layer bushing mu^2 = 1/R^2 + 12 G/(K t^2) and y = mu L / 2
  (a real-arithmetic square root, Re mu^2 > 0);
* :func:`layer_pair` — the bushing's end factor 1 - tanh(y) / y with
  tanh y = (tanh p + i tan q) / (1 + i tanh p tan q), y = p + i q
  (``math.exp`` and ``math.tan`` in the loop: no complex exponential, whose
  numpy pass was the largest cost) and thin-layer stiffness
  (:func:`rbh.support.bushing.thin_layer_bush_stiffness`) or the shear
  pad's G* A / t, then D's entries of one direction for two free nodes
  (each a constant part kappa + i omega gamma - omega^2 mu plus the layer's
  value times a sign) and the asked entries of its inverse by the closed
  form n / det of the numpy path (:func:`rbh.analysis.direct_frf.pair_plan._pair_block`; here
  n conj(det) / |det|^2; inf where det = 0).

The formulas are the numpy path's (E* then G*, where the numpy path now uses
the closed form of :meth:`rbh.material_laws.FractionalZener.shear_modulus`),
so the two agree to round-off (tests/test_fd_direct.py, 1e-12).
:func:`moduli_mu` reports arguments outside the fast formulas (|y| < 1/2,
where 1 - tanh(y) / y needs its series, or Re mu^2 <= 0), and the caller
then takes the numpy path.  Signatures are
explicit (compiled or loaded from numba's cache at import);
``error_model="numpy"``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

_OPTS = dict(cache=True, nogil=True, error_model="numpy")

#: geometry codes
SHEAR_PAD, THIN_LAYER_BUSHING = 0, 1

_f8 = types.float64[::1]
_c16 = types.complex128[::1]


@njit(types.complex128(types.complex128, types.complex128), **_OPTS)
def _div(x, y):
    """x / y as x conj(y) / |y|^2 (numba's complex division branches; the arguments here are far from overflow)."""
    yr, yi = y.real, y.imag
    inv = 1.0 / (yr * yr + yi * yi)
    return complex((x.real * yr + x.imag * yi) * inv, (x.imag * yr - x.real * yi) * inv)


@njit(
    types.boolean(
        _f8,  # r = (omega tau)^alpha
        _f8,  # law: E_0, E_inf, cos(pi alpha / 2), sin(pi alpha / 2)
        types.int64,  # elastic: 0 nu, 1 bulk modulus
        types.float64,  # nu or K
        types.int64,  # geometry
        _f8,  # geometry: shear pad (A / t,); bushing (R, t, L)
        _c16,  # out: G*
        _c16,  # out: G* / K* (bushing) or the pad's k* (shear pad)
        _c16,  # out: mu^2 (bushing)
        _c16,  # out: y = mu L / 2 (bushing)
    ),
    **_OPTS,
)
def moduli_mu(r, law, elastic, nu_or_k, geometry, geo, G_out, GK_out, mu2_out, y_out):
    """E*, G*, G*/K* (or the shear pad's k*), mu^2 and y per point; False when an argument leaves the fast formulas.

    One loop per case (elastic constant, geometry), the case tested outside the loop: half the time of one
    loop that branches per point (measured, 15 against 31 ns per point).
    """
    E_0, E_inf, c, s = law[0], law[1], law[2], law[3]
    dE = E_inf - E_0
    n = r.size
    Kc = np.empty(n, dtype=np.complex128)
    if elastic == 0:
        f = 0.5 / (1.0 + nu_or_k)
        q3 = 3.0 * (1.0 - 2.0 * nu_or_k)
        for k in range(n):
            rk = r[k]
            scale = dE / ((rk + 2 * c) * rk + 1)
            Er = E_inf - (rk * c + 1) * scale
            Ei = rk * s * scale
            G_out[k] = complex(Er * f, Ei * f)
            q = q3 / (Er * Er + Ei * Ei)  # 3 (1 - 2 nu) / E* in real arithmetic (0 for nu = 0.5)
            Kc[k] = complex(Er * q, -Ei * q)
    else:
        K3, K9 = 3.0 * nu_or_k, 9.0 * nu_or_k
        Kc[:] = 1.0 / nu_or_k
        for k in range(n):
            rk = r[k]
            scale = dE / ((rk + 2 * c) * rk + 1)
            Er = E_inf - (rk * c + 1) * scale
            Ei = rk * s * scale
            # G* = 3 K E* / (9 K - E*)
            nr, ni = K3 * Er, K3 * Ei
            dr, di = K9 - Er, -Ei
            inv = 1.0 / (dr * dr + di * di)
            G_out[k] = complex((nr * dr + ni * di) * inv, (ni * dr - nr * di) * inv)
    if geometry == SHEAR_PAD:
        for k in range(n):
            GK_out[k] = G_out[k] * geo[0]
        return True
    R, t, L = geo[0], geo[1], geo[2]
    c12, cR = 12 / t**2, 1 / R**2
    ok = True
    for k in range(n):
        gk = G_out[k] * Kc[k]
        GK_out[k] = gk
        ar = gk.real * c12 + cR
        ai = gk.imag * c12
        mu2_out[k] = complex(ar, ai)
        # principal square root, Re > 0: Re = sqrt((|a| + Re a) / 2), Im = Im a / (2 Re) (NaN when Re a <= 0:
        # reported through ok, not branched on)
        sr = math.sqrt(0.5 * (math.sqrt(ar * ar + ai * ai) + ar))
        si = 0.5 * (ai / sr)
        yr, yi = sr * (L / 2), si * (L / 2)
        ok &= (ar > 0) & (yr * yr + yi * yi >= 0.25)
        y_out[k] = complex(yr, yi)
    return ok


@njit(
    types.void(
        _f8,  # w (rad/s)
        types.int64,  # geometry
        _f8,  # geometry (as for moduli_mu)
        _c16,  # G*
        _c16,  # G*/K* (bushing) or k* (shear pad)
        _c16,  # mu^2
        _c16,  # y
        _c16,  # out: the layer's value k* per point
        _c16,  # kappa of D00, D01, D10, D11
        _c16,  # gamma (times i omega)
        _f8,  # mu (times -omega^2)
        _f8,  # sign of the layer's value in each entry
        types.int64[::1],  # wanted entries: 0 (0,0), 1 (0,1), 2 (1,0), 3 (1,1)
        types.complex128[:, :],  # out (nf, nwanted)
    ),
    **_OPTS,
)
def layer_pair(w, geometry, geo, G, GK, mu2, y, z, kappa, gamma, mu, sign, wanted, out):
    """The layer's stiffness and the asked entries of D(omega)^-1 of one direction, per point.

    The bushing's end factor 1 - tanh(y) / y by the addition theorem of
    :func:`rbh.support.bushing._end_factor_of_mu2` (tanh y from exp(-2 Re y) and tan(Im y): two real
    functions in the loop, no complex exponential).  A zero determinant is marked in the loop and mended
    afterwards (inf), not branched on per entry.
    """
    n = w.size
    if geometry == SHEAR_PAD:
        z[:] = GK[:n]
    else:
        R, t, L = geo[0], geo[1], geo[2]
        for k in range(n):
            yk = y[k]
            p, q = yk.real, yk.imag
            ek = math.exp(-2.0 * p)
            T = (1.0 - ek) / (1.0 + ek)  # tanh p (|y| >= 1/2 and Re y >= |Im y|: e <= 0.5, no cancellation)
            tq = math.tan(q)
            u = T * tq
            # 1 - (T + i tq) / ((1 + i u) y)
            ends = 1 - _div(complex(T, tq), complex(p - u * q, q + u * p))
            z[k] = ((_div((GK[k] * (-2 / 3) + 1) * ends, mu2[k]) * (12 / t**3) + 3 / t) * G[k]) * (math.pi * R * L)
    zero = np.empty(n, dtype=np.bool_)
    singular = False
    for k in range(n):
        wk = w[k]
        iw = complex(0.0, wk)
        w2 = wk * wk
        zk = z[k]
        a = kappa[0] + iw * gamma[0] - w2 * mu[0] + sign[0] * zk
        b = kappa[1] + iw * gamma[1] - w2 * mu[1] + sign[1] * zk
        c = kappa[2] + iw * gamma[2] - w2 * mu[2] + sign[2] * zk
        d = kappa[3] + iw * gamma[3] - w2 * mu[3] + sign[3] * zk
        det = a * d - b * c
        dr, di = det.real, det.imag
        abs2 = dr * dr + di * di
        zero[k] = abs2 == 0
        singular |= zero[k]
        inv = complex(dr / abs2, -(di / abs2))
        for j in range(wanted.size):
            ej = wanted[j]
            num = d if ej == 0 else (a if ej == 3 else (-b if ej == 1 else -c))
            out[k, j] = num * inv
    if singular:
        for k in range(n):
            if zero[k]:
                out[k, :] = complex(math.inf, 0.0)  # an undamped resonance on the grid: unbounded, never NaN
