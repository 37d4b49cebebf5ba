"""The receptance of a block of one or two DOFs as a closed-form rational function of the frequency.

A direction of the paper's model (x_i, x_o or y_i, y_o, eqs. 2-5) is a block
of two DOFs with diagonal M and constant C and K.  Its receptance is
exactly

.. math::

    H(s) = \\frac{\\operatorname{adj} D(s)}{p(s)}, \\qquad
    D(s) = M s^2 + C s + K, \\quad p(s) = \\det D(s),

at s = i omega: p is a real quartic (a quadratic for one DOF) and every entry
of adj D a real polynomial of degree <= 2, so with x = omega^2

    p(i omega) = (p4 x - p2) x + p0 + i omega (p1 - p3 x),
    N(i omega) = (n0 - n2 x) + i omega n1,

a handful of real array operations and one complex division per entry: no
poles, no residues, no eigen-decomposition, nothing to refuse for nearly
repeated roots.  With a complex (hysteretic) K the coefficients are complex
and the same expressions are evaluated in complex arithmetic.  It is Cramer's rule for the 2x2 solve with the determinant
expanded in powers of omega, so its rounding is that of a direct solve of the
block (relative error ~ eps times the condition of D(omega), as for
``numpy.linalg.solve``).  The coefficients are divided by the leading one (the
product of the block's masses) so that p is monic.

:class:`BlockReceptance` is the FRF plan of :mod:`rbh.analysis.receptance` for
a constant system whose requested DOFs lie in groups of one or two DOFs;
it is checked there against the entry-wise 2x2 inverse at probe frequencies
(:meth:`BlockReceptance.check`).  Where numba is used for
the modal sum (large grids, ``RBH_COMPILED=1``), the plan hands the evaluation
to the self-checked modal expansion instead.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from . import compiled
from .modal_expansion import SELF_CHECK_RTOL, _constant_lists, checked_expansion

__all__ = ["BlockReceptance", "block_receptance", "checked_block_receptance"]


def _group_terms(m, K, C, g, pairs):
    """Monic p coefficients (p4, p3, p2, p1, p0), [(flat entry, n2, n1, n0)], D, [(lo, li)] of group ``g``.

    ``pairs``: (flat entry, local output, local input) of the group's requested entries.  D holds
    (mass, damping, stiffness) of D_00, D_01, D_10, D_11 (of D_00 alone for one DOF), D_jk(s) =
    m s^2 + c s + k: what the check inverts entry-wise, at the local (lo, li) of each term.
    """
    if len(g) == 1:
        (j,) = g
        mj, cj, kj = m[j], C[j][j], K[j][j]
        p = (0.0, 0.0, 1.0, cj / mj, kj / mj)
        return p, [(e, 0.0, 0.0, 1.0 / mj) for e, _, _ in pairs], ((mj, cj, kj),), [(0, 0)] * len(pairs)
    a, b = g
    m0, m1 = m[a], m[b]
    Ka, Kb, Ca, Cb = K[a], K[b], C[a], C[b]
    k00, k01, k10, k11 = Ka[a], Ka[b], Kb[a], Kb[b]
    c00, c01, c10, c11 = Ca[a], Ca[b], Cb[a], Cb[b]
    r = 1.0 / (m0 * m1)  # p monic: everything divided by the leading coefficient
    p = (
        1.0,
        (m0 * c11 + m1 * c00) * r,
        (m0 * k11 + m1 * k00 + c00 * c11 - c01 * c10) * r,
        (c00 * k11 + k00 * c11 - c01 * k10 - k01 * c10) * r,
        (k00 * k11 - k01 * k10) * r,
    )
    D = ((m0, c00, k00), (0.0, c01, k01), (0.0, c10, k10), (m1, c11, k11))  # D00, D01, D10, D11
    terms = []
    for e, lo, li in pairs:
        # adj D = [[D11, -D01], [-D10, D00]]
        if lo == li:
            n2, n1, n0 = D[3] if lo == 0 else D[0]
            terms.append((e, n2 * r, n1 * r, n0 * r))
        else:
            _, n1, n0 = D[1] if lo == 0 else D[2]
            terms.append((e, 0.0, -n1 * r, -n0 * r))
    return p, terms, D, [(lo, li) for _, lo, li in pairs]


def _closed_at(p, term, w: float) -> complex:
    """The closed form of one entry at one frequency, in Python numbers (the arithmetic of the array kernel)."""
    p4, p3, p2, p1, p0 = p
    _, n2, n1, n0 = term
    x = w * w
    P = ((x - p2) * x + p0 if p4 else p0 - x) + 1j * w * (p1 - p3 * x)
    return (n0 - n2 * x + 1j * w * n1) / P if P else complex("inf")


def _solve_at(D, lo: int, li: int, w: float) -> complex:
    """Entry (lo, li) of D(i w)^-1 of a block, by the entry-wise inverse (the check's reference)."""
    x = w * w
    if len(D) == 1:
        ((mm, c, k),) = D
        d = k - mm * x + 1j * c * w
        return 1.0 / d if d else complex("inf")
    (m0, c00, k00), (_, c01, k01), (_, c10, k10), (m1, c11, k11) = D
    d00, d11 = k00 - m0 * x + 1j * c00 * w, k11 - m1 * x + 1j * c11 * w
    d01, d10 = k01 + 1j * c01 * w, k10 + 1j * c10 * w
    det = d00 * d11 - d01 * d10
    if not det:
        return complex("inf")
    if lo == li:  # adj D = [[D11, -D01], [-D10, D00]]
        return (d11 if lo == 0 else d00) / det
    return -(d01 if lo == 0 else d10) / det


def _on_imaginary_axis(p) -> bool:
    """Whether p(i omega) can vanish for a real omega (a pole on the imaginary axis: H unbounded there).

    Complex coefficients are not analysed: True (the evaluation then only silences the warnings).
    """
    if any(isinstance(v, complex) for v in p):
        return True
    p4, p3, p2, p1, p0 = p
    if p0 == 0 or (p3 == 0 and p1 == 0):
        return True  # a pole at 0, or no damping in the block
    if p3 == 0:
        return False  # Im p = omega p1 vanishes only at omega = 0, where Re p = p0 != 0
    x = p1 / p3  # Im p = 0 at omega^2 = x
    if x < 0:
        return False
    re = (p4 * x - p2) * x + p0
    return abs(re) <= 1e-12 * (abs(p4) * x * x + abs(p2) * x + abs(p0))


def block_receptance(m, K, C, groups, in_idx, out_idx, real: bool):
    """The closed-form plan for these DOFs, or None when it does not apply.

    Parameters
    ----------
    m : list of float
        diag M (kg).
    K, C : list of list
        Constant stiffness (N/m) and damping (N s/m) of the active DOFs.
    groups : list of list of int
        Groups of DOFs that M, C, K couple.
    in_idx, out_idx : sequence of int
        Input and output DOF indices.
    real : bool
        Whether K and C are real (else each group's coefficients are made
        real where their imaginary parts vanish).

    Returns
    -------
    BlockReceptance or None
        None for a requested group of more than two DOFs, or a coefficient
        that is not finite.
    """
    nin = len(in_idx)
    found, covered = [], 0
    for g in groups:
        pairs = [
            (ro * nin + co, g.index(jo), g.index(ji))
            for ro, jo in enumerate(out_idx)
            if jo in g
            for co, ji in enumerate(in_idx)
            if ji in g
        ]
        if not pairs:
            continue  # no input or no output in this group: those entries are exactly 0
        if len(g) > 2:
            return None
        group = _group_terms(m, K, C, g, pairs)
        if not real:
            group = _real_where_possible(*group)
            finite = cmath.isfinite
        else:
            finite = math.isfinite
        if not all(map(finite, group[0])) or not all(finite(v) for t in group[1] for v in t[1:]):
            return None
        found.append(group)
        covered += len(pairs)
    return BlockReceptance((len(out_idx), nin), found, in_idx, out_idx, covered, (m, K, C, groups, real))


def _real_where_possible(p, terms, D, locs):
    """A group's coefficients as floats when none has an imaginary part (the real kernel then applies)."""
    if any(v.imag for v in p if isinstance(v, complex)) or any(
        v.imag for t in terms for v in t[1:] if isinstance(v, complex)
    ):
        return p, terms, D, locs
    p = tuple(v.real if isinstance(v, complex) else v for v in p)
    terms = [(t[0], *(v.real if isinstance(v, complex) else v for v in t[1:])) for t in terms]
    return p, terms, D, locs


class BlockReceptance:
    """Receptance (m/N) of 1- and 2-DOF groups, evaluated as p(i omega) and adj D(i omega) in closed form.

    Made by :func:`block_receptance`.  Calling it with ``omega`` (rad/s, 1-D)
    returns ndarray (nf, nout, nin) complex; entries whose input and output
    lie in different groups are exactly 0.
    """

    #: Frequencies evaluated per block, so that the temporaries stay in cache on long grids.
    BLOCK = 4096

    def __init__(self, shape, groups_terms, in_idx, out_idx, covered, source):
        self.shape = shape
        self._terms = [(p, terms) for p, terms, _, _ in groups_terms]
        self._complex = [any(isinstance(v, complex) for v in p) for p, _ in self._terms]
        self._blocks_D = [(D, locs) for _, _, D, locs in groups_terms]
        # what the modal expansion is made from, where the compiled sum is used (no reference to the
        # system: a plan kept in its cache would make a cycle, and a fresh system would wait for the gc)
        self._source, self._in, self._out = source, list(in_idx), list(out_idx)
        self._expansion = False  # not made yet
        self._all = covered == shape[0] * shape[1]  # every entry computed: H needs no zeros first
        self._unbounded = any(_on_imaginary_axis(p) for p, _ in self._terms)
        #: pole rows the modal sum would have (its measure of work for :func:`rbh.analysis.compiled.kernels`)
        self.rows = sum(8 if p[0] else 4 for p, _ in self._terms)

    def probe_frequencies(self) -> list[float]:
        """0 and a bound of the blocks' undamped frequencies (rad/s): where the plan is checked.

        The bound is sqrt(k/m) of a single DOF, and sqrt(p2) (the sum of the two omega^2 of the undamped
        pair, plus the damping terms) of a block of two: every coefficient counts there.
        """
        return [0.0, max((math.sqrt(abs(p[2] if p[0] else p[4])) for p, _ in self._terms), default=1.0)]

    def check(self, rtol: float) -> bool:
        """Whether the closed form agrees with the entry-wise inverse of each block at the probe frequencies.

        To ``rtol`` of the largest |H| there, in Python numbers (the arithmetic
        of the array kernel); a singular probe (inf) or a nan fails.
        """
        got, ref = [], []
        probes = self.probe_frequencies()
        for (p, terms), (D, locs) in zip(self._terms, self._blocks_D, strict=True):
            for w in probes:
                for t, (lo, li) in zip(terms, locs, strict=True):
                    got.append(_closed_at(p, t, w))
                    ref.append(_solve_at(D, lo, li, w))
        tol = rtol * (max(map(abs, ref)) if ref else 1.0)
        return math.isfinite(tol) and all(abs(a - b) <= tol for a, b in zip(got, ref, strict=True))

    def _compiled_expansion(self):
        """The self-checked modal expansion of the same DOFs (for the compiled sum), made once; None if refused."""
        if self._expansion is False:
            m, K, C, groups, real = self._source
            self._expansion = checked_expansion((m, K, C), groups, real, self._in, self._out)[0]
        return self._expansion

    def __call__(self, omega) -> np.ndarray:
        omega = np.asarray(omega, dtype=float)
        nf = omega.size
        fast = compiled.kernels(nf * self.rows) if self._terms else None
        if fast is not None and any(self._complex):
            # the compiled modal sum (complex coefficients: the compiled closed form is real)
            expansion = self._compiled_expansion()
            if expansion is not None:
                return expansion(omega)
            fast = None
        H = (np.empty if self._all else np.zeros)((nf, self.shape[0] * self.shape[1]), dtype=complex)
        if fast is not None:  # the same closed form as one compiled loop (it was asked for, or the grid is large)
            self._compiled_blocks(fast, np.ascontiguousarray(omega), H)
            return H.reshape(nf, *self.shape)
        if self._terms:
            if self._unbounded:
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    self._blocks(omega, H)
            else:
                self._blocks(omega, H)
        return H.reshape(nf, *self.shape)

    def _compiled_blocks(self, fast, w, H):
        """The real groups by :func:`rbh.analysis._numba_kernels.block_grid` (num / det, highest power first)."""
        one = np.empty((1, w.size), dtype=complex)
        for (p4, p3, p2, p1, p0), terms in self._terms:
            # s^4 + p3 s^3 + p2 s^2 + p1 s + p0 for two DOFs, s^2 + p1 s + p0 for one
            det = np.array([[1.0, p3, p2, p1, p0]] if p4 else [[0.0, 0.0, 1.0, p1, p0]])
            for e, n2, n1, n0 in terms:
                fast.block_grid(np.array([[float(n2), float(n1), float(n0)]]), det, w, one)
                H[:, e] = one[0]

    def _blocks(self, omega, H):
        nf, block = omega.size, self.BLOCK
        if nf <= block:
            self._block(omega, H)
        else:
            for a in range(0, nf, block):
                self._block(omega[a : a + block], H[a : a + block])

    def _block(self, w, H):
        nf = w.size
        x = w * w
        P = np.empty(nf, dtype=complex)
        N = np.empty(nf, dtype=complex)
        for ((p4, p3, p2, p1, p0), terms), is_complex in zip(self._terms, self._complex, strict=True):
            if is_complex:
                self._complex_group(w, x, P, N, (p4, p3, p2, p1, p0), terms, H)
                continue
            re, im = P.real, P.imag
            if p4:  # p4 = 1 (monic)
                np.subtract(x, p2, out=re)
                re *= x
                re += p0
                np.multiply(x, -p3, out=im)
                im += p1
                im *= w
            else:  # one DOF: p = s^2 + p1 s + p0
                np.subtract(p0, x, out=re)
                np.multiply(w, p1, out=im)
            for e, n2, n1, n0 in terms:
                if n2:
                    np.multiply(x, -n2, out=N.real)
                    N.real += n0
                else:
                    N.real = n0
                np.multiply(w, n1, out=N.imag)
                np.divide(N, P, out=H[:, e])

    @staticmethod
    def _complex_group(w, x, P, N, p, terms, H):
        """The same expressions with complex coefficients (a hysteretic K), in complex arithmetic."""
        p4, p3, p2, p1, p0 = p
        Q = np.empty_like(P)
        if p4:
            np.subtract(x, p2, out=P)
            P *= x
            P += p0
            np.multiply(x, -1j * p3, out=Q)  # i omega (p1 - p3 x)
            Q += 1j * p1
            Q *= w
            P += Q
        else:
            np.subtract(p0, x, out=P)
            np.multiply(w, 1j * p1, out=Q)
            P += Q
        for e, n2, n1, n0 in terms:
            np.multiply(x, -n2, out=N)
            N += n0
            np.multiply(w, 1j * n1, out=Q)
            N += Q
            np.divide(N, P, out=H[:, e])


def checked_block_receptance(system, in_idx, out_idx, omega):
    """(plan, H at ``omega``) of the closed form for a constant system, checked; (None, None) where it does not apply.

    The check (:meth:`BlockReceptance.check`) compares the closed form with the
    entry-wise inverse of each block's D (a different expansion of the same
    2x2 solve) at the probe frequencies, to
    :data:`~rbh.analysis.modal_expansion.SELF_CHECK_RTOL` of the largest |H|
    there.  A plan that fails it is not used.
    """
    m, K, C, groups, real = _constant_lists(system)
    plan = block_receptance(m, K, C, groups, in_idx, out_idx, real)
    if plan is None or not plan.check(SELF_CHECK_RTOL):
        return None, None
    return plan, plan(omega)
