"""The Hertz bearing's static equilibrium and K_b for many designs at once (sweeps).

:meth:`rbh.bearing.rolling.RollingBearing.equilibrium` solves the ring
equilibrium of *one* bearing under many loads.  A sweep over the bearing's
own fields (its clearance, its number of elements Z, its element diameter:
the load-deflection constant K_n) needs the same solve with those
parameters different from row to row.  :func:`equilibrium` is that solve:
the same damped Newton method on the same convex potential, from the same
start, with the same force tolerance, vectorised over rows whose Z, K_n and
clearance are their own (elements beyond a row's Z are masked out), each row
leaving the iteration when it has converged.  :func:`pass_stiffness` gives
the linear model's K_b of every design (the tangent stiffness averaged over
one ball pass, or at a cage angle), as :func:`rbh.bearing.distribution.analyse`
does for one bearing.
"""

from __future__ import annotations

import math

import numpy as np

from .. import newton
from .distribution import drop_cross_round_off, drop_round_off
from .hertz_kernel import powers

__all__ = ["equilibrium", "pass_stiffness"]


def _angles(cage, Z, z_max: int):
    """Element angles (R, z_max) and the mask of the elements a row has (j < Z)."""
    j = np.arange(z_max)
    psi = cage[:, None] + (2.0 * math.pi / Z[:, None]) * j[None, :]
    return psi, j[None, :] < Z[:, None]


def _approach(dx, dy, c, s, cr):
    """d . e_j - c_r with round-off snapped to 0 (as :func:`rbh.bearing.hertz_kernel.snapped_approach`)."""
    raw = dx[:, None] * c + dy[:, None] * s - cr[:, None]
    eps = 1e-12 * (np.hypot(dx, dy) + np.abs(cr))[:, None]
    return np.where(np.abs(raw) <= eps, 0.0, raw)


def equilibrium(
    load,
    cage,
    Z,
    K_n,
    exponent: float,
    radial_clearance,
    contact_angle: float,
    element_diameter,
    *,
    rtol: float = 1e-11,
    max_iter: int = 200,
):
    """Ring displacement (dx, dy) at which each row's elements carry its load; and which rows converged.

    Parameters
    ----------
    load : ndarray (R, 2)
        Load on the inner ring, N.
    cage : ndarray (R,)
        Cage angle (element 0 from +x), rad.
    Z, K_n, radial_clearance, element_diameter : ndarray (R,)
        Each row's number of elements, load-deflection constant (N/m^n), radial gap per
        element (m, negative: preload) and element diameter (m, the scale of the first step
        where no element touches yet).
    exponent, contact_angle : float
        Hertz exponent n and contact angle (rad), the same for every row.

    Returns
    -------
    dx, dy : ndarray (R,)
        Inner minus outer ring displacement, m (NaN where a row did not converge).
    converged : ndarray (R,) of bool

    Notes
    -----
    The iteration is that of :meth:`RollingBearing.equilibrium` (start along the load at
    Stribeck's estimate of the most loaded element, Newton steps with a regularised
    Hessian, Armijo backtracking on the potential or a smaller residual), row by row the
    same arithmetic: a row's result equals the one-bearing solve's to its tolerance.
    """
    load = np.asarray(load, dtype=float)
    Wx, Wy = load[:, 0].copy(), load[:, 1].copy()
    R = Wx.size
    Z = np.asarray(Z, dtype=np.int64)
    Kn = np.broadcast_to(np.asarray(K_n, dtype=float), (R,))
    cr = np.broadcast_to(np.asarray(radial_clearance, dtype=float), (R,))
    Dw = np.broadcast_to(np.asarray(element_diameter, dtype=float), (R,))
    n = float(exponent)
    ca = math.cos(contact_angle)
    psi, mask = _angles(np.asarray(cage, dtype=float), Z, int(Z.max()))
    c, s = np.where(mask, np.cos(psi), 0.0), np.where(mask, np.sin(psi), 0.0)
    W = np.hypot(Wx, Wy)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(W > 0, Wx / np.where(W > 0, W, 1), 0.0)
        uy = np.where(W > 0, Wy / np.where(W > 0, W, 1), 0.0)
    r0 = np.maximum(cr, 0.0) + (5.0 * W / (Z * ca * Kn)) ** (1.0 / n) / ca
    dx, dy = r0 * ux, r0 * uy
    tol = rtol * (W + Z * Kn * (np.abs(cr) * ca) ** n)

    def evaluate(x, y, rows):
        delta = np.maximum(_approach(x, y, c[rows], s[rows], cr[rows]), 0.0) * ca * mask[rows]
        dn, dn1 = powers(delta, n)
        energy = Kn[rows] * (dn * delta).sum(axis=1) / (n + 1) - Wx[rows] * x - Wy[rows] * y
        q = Kn[rows, None] * dn * ca
        gx = (q * c[rows]).sum(axis=1) - Wx[rows]
        gy = (q * s[rows]).sum(axis=1) - Wy[rows]
        return energy, gx, gy, dn1 * mask[rows]

    active = np.arange(R)
    for _ in range(max_iter):
        if active.size == 0:
            break
        x, y = dx[active], dy[active]
        energy, gx, gy, dn1 = evaluate(x, y, active)
        keep = ~(np.hypot(gx, gy) <= tol[active])
        if not keep.any():
            active = active[:0]
            break
        active, x, y, energy, gx, gy, dn1 = (v[keep] for v in (active, x, y, energy, gx, gy, dn1))
        w = n * Kn[active, None] * dn1 * ca * ca
        cc, ss = c[active], s[active]
        hxx = (w * cc * cc).sum(axis=1)
        hxy = (w * cc * ss).sum(axis=1)
        hyy = (w * ss * ss).sum(axis=1)
        reg = 1e-12 * (hxx + hyy) + 1e-300
        hxx, hyy = hxx + reg, hyy + reg
        det = hxx * hyy - hxy * hxy
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            px = -(hyy * gx - hxy * gy) / det
            py = -(hxx * gy - hxy * gx) / det
        with np.errstate(invalid="ignore", over="ignore"):
            slope = gx * px + gy * py
        flat = ~(slope < 0)
        if np.any(flat):  # no element in contact yet: along the load by the clearance scale
            step = np.maximum(np.abs(cr[active][flat]), 1e-6 * Dw[active][flat])
            gnorm = np.hypot(gx[flat], gy[flat])
            px[flat] = -gx[flat] / gnorm * step
            py[flat] = -gy[flat] / gnorm * step
            slope[flat] = -gnorm * step
        gnorm0 = np.hypot(gx, gy)

        def accept(tp, rows, x=x, y=y, px=px, py=py, energy=energy, slope=slope, gnorm0=gnorm0, active=active):
            trial, tgx, tgy, _ = evaluate(x[rows] + tp * px[rows], y[rows] + tp * py[rows], active[rows])
            ok = trial <= energy[rows] + 1e-4 * tp * slope[rows]
            return ok | (np.hypot(tgx, tgy) <= (1 - 1e-4 * tp) * gnorm0[rows])

        t = newton.backtrack(accept, x.size, 60)
        dx[active] = x + t * px
        dy[active] = y + t * py
    converged = np.ones(R, dtype=bool)
    converged[active] = False
    dx[active] = np.nan
    dy[active] = np.nan
    return dx, dy, converged


def tangent_stiffness(dx, dy, cage, Z, K_n, exponent: float, radial_clearance, contact_angle: float) -> np.ndarray:
    """Tangent stiffness (R, 2, 2), N/m, of each row's elements at its displacement (the kernel's law)."""
    Z = np.asarray(Z, dtype=np.int64)
    R = dx.size
    psi, mask = _angles(np.asarray(cage, dtype=float), Z, int(Z.max()))
    c, s = np.cos(psi), np.sin(psi)
    cr = np.broadcast_to(np.asarray(radial_clearance, dtype=float), (R,))
    Kn = np.broadcast_to(np.asarray(K_n, dtype=float), (R,))
    ca = math.cos(contact_angle)
    delta = np.maximum(_approach(dx, dy, c, s, cr), 0.0) * ca * mask
    _, p = powers(delta, exponent)
    kq = (exponent * ca * ca) * Kn[:, None] * p * mask
    kxx = np.sum(kq * c * c, axis=-1)
    kxy = np.sum(kq * c * s, axis=-1)
    kyy = np.sum(kq * s * s, axis=-1)
    return np.stack([np.stack([kxx, kxy], axis=-1), np.stack([kxy, kyy], axis=-1)], axis=-2)


#: (design x cage angle x element) entries one block of :func:`pass_stiffness` holds at most
_BLOCK = 1 << 20


def _part(v, a: int, step: int, N: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(v, dtype=float), (N,))[a : a + step]


def pass_stiffness(
    load,
    Z,
    K_n,
    exponent: float,
    radial_clearance,
    contact_angle: float,
    element_diameter,
    *,
    cage_angle: float | None = None,
    samples: int = 32,
    basis: str = "mean",
) -> dict:
    """K_b (N, 2, 2) of N designs under their loads (N, 2): :func:`rbh.bearing.distribution.analyse` over arrays.

    The cage angles of a design start at ``cage_angle`` (default: element 0 on its load line,
    90 deg without load) and span one ball pass of its own Z in ``samples`` steps.  Returns
    ``K_b`` (the pass mean, or the stiffness at the first angle for ``basis="cage_angle"``),
    ``displacement`` (N, samples, 2) m, ``q_max`` (N, samples) N (the largest element load)
    and ``converged`` (N,) bool (K_b NaN where a design's equilibrium did not converge).
    """
    load = np.asarray(load, dtype=float).reshape(-1, 2)
    N = load.shape[0]
    Z = np.broadcast_to(np.asarray(Z, dtype=np.int64), (N,))
    per_design = samples * int(Z.max(initial=1))
    if N > 1 and N * per_design > _BLOCK:
        # memory: the iteration holds a few (rows, Z) arrays; designs are independent, so blocks give the same values
        step = max(1, _BLOCK // per_design)
        parts = [
            pass_stiffness(
                load[a : a + step],
                Z[a : a + step],
                _part(K_n, a, step, N),
                exponent,
                _part(radial_clearance, a, step, N),
                contact_angle,
                _part(element_diameter, a, step, N),
                cage_angle=cage_angle,
                samples=samples,
                basis=basis,
            )
            for a in range(0, N, step)
        ]
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    if cage_angle is None:
        start = np.where(np.any(load != 0, axis=1), np.arctan2(load[:, 1], load[:, 0]), math.pi / 2)
    else:
        start = np.full(N, float(cage_angle))
    cages = start[:, None] + (2.0 * math.pi / Z[:, None]) * np.arange(samples)[None, :] / samples
    rep = [
        np.repeat(np.broadcast_to(np.asarray(v, dtype=float), (N,)), samples)
        for v in (K_n, radial_clearance, element_diameter)
    ]
    Zr = np.repeat(Z, samples)
    loads = np.repeat(load, samples, axis=0)
    dx, dy, ok = equilibrium(loads, cages.ravel(), Zr, rep[0], exponent, rep[1], contact_angle, rep[2])
    K = drop_cross_round_off(
        tangent_stiffness(
            np.nan_to_num(dx), np.nan_to_num(dy), cages.ravel(), Zr, rep[0], exponent, rep[1], contact_angle
        )
    )
    K = K.reshape(N, samples, 2, 2)
    # the largest element load of each sample (for the contact-pressure check)
    psi, mask = _angles(cages.ravel(), Zr, int(Z.max()))
    delta = np.maximum(_approach(np.nan_to_num(dx), np.nan_to_num(dy), np.cos(psi), np.sin(psi), rep[1]), 0.0)
    delta = delta * math.cos(contact_angle) * mask
    q = (rep[0][:, None] * powers(delta, exponent)[0]).max(axis=1).reshape(N, samples)
    converged = ok.reshape(N, samples).all(axis=1)
    Kb = K[:, 0] if basis == "cage_angle" else drop_cross_round_off(K.mean(axis=1))
    Kb = np.where(converged[:, None, None], Kb, np.nan)
    d = drop_round_off(np.stack([dx, dy], axis=-1)).reshape(N, samples, 2)
    return {"K_b": Kb, "displacement": d, "q_max": q, "converged": converged}
