"""Poles and receptance residues of one real 1- or 2-DOF block in closed form, in Python numbers.

A direction of the paper's model (x_i, x_o or y_i, y_o, eqs. 2-5) is a block
of two DOFs with diagonal M.  Its receptance is
H(s) = adj D(s) / p(s) with D(s) = M s^2 + C s + K and p(s) = det D(s), a
quartic (a quadratic for one DOF).  At a simple root lambda_r of p the
residue of H is exactly

    R_r = adj D(lambda_r) / p'(lambda_r),

the same R_r as the state-space expansion V (V^-1) / m of
:mod:`rbh.analysis.modal_expansion`, without an eigen-decomposition or an
inverse.  The roots follow :func:`rbh.analysis.batch.block_poles` (scaling by
omega_0 = sqrt(tr K / tr M), Ferrari's solution, Newton polishing with the
same acceptance criteria :data:`~rbh.analysis.batch.POLISH_STEPS` and
:data:`~rbh.analysis.batch.POLISH_RTOL`), written for one block in scalar
arithmetic: for one design the array version costs ~1 ms of call overhead
against ~10 us here.  A block whose roots are not converged or lie too close
together (nearly repeated: the residues then lose accuracy) is refused
(None) and the caller decomposes the state matrix instead.
"""

from __future__ import annotations

import cmath
import math

from .batch.poles import POLISH_RTOL, POLISH_STEPS

__all__ = ["block_poles_residues"]

_CUBE_ROOT_OF_UNITY = cmath.exp(2j * math.pi / 3)


def _char_poly(m, K, C) -> list[float]:
    """Coefficients, highest power first, of det(M s^2 + C s + K) for a block of 1 or 2 DOFs (diag M = m)."""
    if len(m) == 1:
        return [m[0], C[0][0], K[0][0]]
    a = (m[0], C[0][0], K[0][0])
    d = (m[1], C[1][1], K[1][1])
    b = (0.0, C[0][1], K[0][1])
    c = (0.0, C[1][0], K[1][0])
    out = [0.0] * 5
    for i in range(3):
        for j in range(3):
            out[i + j] += a[i] * d[j] - b[i] * c[j]
    return out


def _quartic_roots(c1, c2, c3, c4) -> list[complex]:
    """The four roots of s^4 + c1 s^3 + c2 s^2 + c3 s + c4 (Ferrari, as batch._quartic_roots, for one quartic)."""
    b, cc, d, e = complex(c1), complex(c2), complex(c3), complex(c4)
    p = cc - 3 * b * b / 8
    q = d - b * cc / 2 + b**3 / 8
    r = e - b * d / 4 + b * b * cc / 16 - 3 * b**4 / 256
    A, B, Cc = p, p * p / 4 - r, -q * q / 8
    P = B - A * A / 3
    Q = 2 * A**3 / 27 - A * B / 3 + Cc
    disc = cmath.sqrt(Q * Q / 4 + P**3 / 27)
    u3 = -Q / 2 + disc if abs(-Q / 2 + disc) >= abs(-Q / 2 - disc) else -Q / 2 - disc
    u = u3 ** (1 / 3) if u3 != 0 else 0j
    cand = []
    for k in range(3):
        uk = u * _CUBE_ROOT_OF_UNITY**k
        cand.append(uk - (P / (3 * uk) if uk != 0 else 0) - A / 3)
    mm = max(cand, key=abs)  # the largest root of the resolvent cubic
    s2m = cmath.sqrt(2 * mm)
    half = q / (2 * s2m) if s2m != 0 else 0
    roots = []
    for sign in (1, -1):
        bb, c0 = sign * s2m, p / 2 + mm - sign * half
        dq = cmath.sqrt(bb * bb - 4 * c0)
        roots += [(-bb + dq) / 2 - b / 4, (-bb - dq) / 2 - b / 4]
    return roots


def _roots(coef: list[float]) -> list[complex] | None:
    """Polished roots of a real quadratic or quartic (leading coefficient non-zero); None if not accepted."""
    deg = len(coef) - 1
    lead = coef[0]
    if deg == 2:
        c1, c2 = coef[1] / lead, coef[2] / lead
        dq = cmath.sqrt(c1 * c1 - 4 * c2)
        z = [(-c1 + dq) / 2, (-c1 - dq) / 2]
    else:
        c1, c2, c3, c4 = coef[1] / lead, coef[2] / lead, coef[3] / lead, coef[4] / lead
        z = _quartic_roots(c1, c2, c3, c4)
    tol2 = POLISH_RTOL * POLISH_RTOL
    # the polynomial is real: a root below the real axis is the conjugate of one above, polished once
    # (a root within round-off of the real axis is polished on its own)
    tiny = 1e-8 * max(max(abs(x) for x in z), 1.0)
    upper = [x for x in z if x.imag > tiny]
    near_real = [x for x in z if abs(x.imag) <= tiny]
    if 2 * len(upper) + len(near_real) != len(z):
        upper = z  # not in conjugate pairs (not expected of a real polynomial): polish every root
    out = []
    for x in upper if upper is z else upper + near_real:
        step = 0j
        for _ in range(POLISH_STEPS):  # Newton on the monic polynomial, Horner's scheme unrolled
            if deg == 2:
                pv, dv = (x + c1) * x + c2, 2 * x + c1
            else:
                pv = (((x + c1) * x + c2) * x + c3) * x + c4
                dv = ((4 * x + 3 * c1) * x + 2 * c2) * x + c3
            step = pv / dv if dv != 0 else 0j
            x = x - step
        if not (cmath.isfinite(x) and step.real**2 + step.imag**2 <= tol2 * max(x.real**2 + x.imag**2, 1.0)):
            return None
        out.append(x)
    if upper is not z:
        out += [x.conjugate() for x in out[: len(upper)]]
    for a in range(deg):
        za = out[a]
        for b in range(a + 1, deg):
            zb = out[b]
            dz = za - zb
            size2 = max(za.real**2 + za.imag**2, zb.real**2 + zb.imag**2, 1.0)
            if not dz.real**2 + dz.imag**2 > 1e-12 * size2:
                return None  # (nearly) repeated root: Newton and the residue formula lose accuracy
    return out


def block_poles_residues(m, K, C):
    """Poles and residues of the receptance of one real block of 1 or 2 DOFs; None where refused.

    Parameters
    ----------
    m : list of float
        Masses (kg) of the block's DOFs (M diagonal).
    K, C : list of list of float
        The block's real stiffness (N/m) and damping (N s/m).

    Returns
    -------
    (poles, residue) or None
        ``poles``: the 2n roots of det(M s^2 + C s + K) (rad/s), equal to the
        eigenvalues of the state matrix; ``residue(r, lam, lo, li)`` the residue
        of H[lo, li] at the pole ``lam`` (root r, possibly cleaned of a round-off imaginary part) (m/N rad/s).  None when a root is
        not accepted (see the module notes), when a coefficient is not
        finite, or when the scaled leading coefficient vanishes.
    """
    n = len(m)
    trK = sum(K[i][i] for i in range(n))
    trM = sum(m)
    w0 = math.sqrt(abs(trK / trM)) if trM else 0.0
    if not (math.isfinite(w0) and w0 > 0):
        w0 = 1.0
    # scaled pencil M z^2 + (C / w0) z + K / w0^2, s = w0 z: O(1) coefficients, as block_poles does
    Ks = [[x / (w0 * w0) for x in row] for row in K]
    Cs = [[x / w0 for x in row] for row in C]
    coef = _char_poly(m, Ks, Cs)
    if not all(math.isfinite(x) for x in coef) or coef[0] == 0:
        return None
    z = _roots(coef)
    if z is None:
        return None
    poles = [x * w0 for x in z]
    # p(s) in unscaled form: p(s) = w0^(2n) P(s / w0), so p'(s) = w0^(2n - 1) P'(s / w0)
    deg = 2 * n
    dscale = w0 ** (deg - 1)
    dcoef = [coef[j] * (deg - j) for j in range(deg)]

    def residue(r: int, lam: complex, lo: int, li: int) -> complex:
        zz = lam / w0
        dv = dcoef[0]
        for j in range(1, deg):
            dv = dv * zz + dcoef[j]
        dp = dv * dscale
        if n == 1:
            return 1.0 / dp
        # adj D(lam) = [[D11, -D01], [-D10, D00]]
        a, b = (1 - lo, 1 - li) if lo == li else (lo, li)
        D = (m[a] * lam * lam if a == b else 0.0) + C[a][b] * lam + K[a][b]
        return (D if lo == li else -D) / dp

    return poles, residue
