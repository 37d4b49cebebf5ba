"""The receptance of a real block of one or two DOFs as a closed-form rational function of the frequency.

A direction of the paper's model (x_i, x_o or y_i, y_o, eqs. 2-5) is a block
of two DOFs with diagonal M and real, constant C and K.  Its receptance is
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
repeated roots.  It is Cramer's rule for the 2x2 solve with the determinant
expanded in powers of omega, so its rounding is that of a direct solve of the
block (relative error ~ eps times the condition of D(omega), as for
``numpy.linalg.solve``).  The coefficients are divided by the leading one (the
product of the block's masses) so that p is monic.

:class:`BlockReceptance` is the FRF plan of :mod:`rbh.analysis.receptance` for
a real constant system whose requested DOFs lie in groups of one or two DOFs;
it is checked there against the entry-wise 2x2 inverse at probe frequencies
(:func:`rbh.analysis.modal_expansion._probe_direct`).  Where numba is used for
the modal sum (large grids, ``RBH_COMPILED=1``), the plan hands the evaluation
to the self-checked modal expansion instead.
"""

from __future__ import annotations

import math

import numpy as np

from . import compiled

__all__ = ["BlockReceptance", "block_receptance", "checked_block_receptance"]


def _group_terms(m, K, C, g, rows, cols, nin):
    """(monic p coefficients (p4, p3, p2, p1, p0), [(flat entry, n2, n1, n0)]) of group ``g``; None if not finite."""
    if len(g) == 1:
        (j,) = g
        mj = m[j]
        p = (0.0, 0.0, 1.0, C[j][j] / mj, K[j][j] / mj)
        terms = [(ro * nin + co, 0.0, 0.0, 1.0 / mj) for ro, _ in rows for co, _ in cols]
    else:
        a, b = g
        m0, m1 = m[a], m[b]
        k00, k01, k10, k11 = K[a][a], K[a][b], K[b][a], K[b][b]
        c00, c01, c10, c11 = C[a][a], C[a][b], C[b][a], C[b][b]
        lead = m0 * m1
        p = (
            1.0,
            (m0 * c11 + m1 * c00) / lead,
            (m0 * k11 + m1 * k00 + c00 * c11 - c01 * c10) / lead,
            (c00 * k11 + k00 * c11 - c01 * k10 - k01 * c10) / lead,
            (k00 * k11 - k01 * k10) / lead,
        )
        # adj D = [[D11, -D01], [-D10, D00]], D_jk(s) = m_j s^2 [j = k] + C_jk s + K_jk
        entry = {
            (0, 0): (m1, c11, k11),
            (1, 1): (m0, c00, k00),
            (0, 1): (0.0, -c01, -k01),
            (1, 0): (0.0, -c10, -k10),
        }
        terms = []
        for ro, lo in rows:
            for co, li in cols:
                n2, n1, n0 = entry[(lo, li)]
                terms.append((ro * nin + co, n2 / lead, n1 / lead, n0 / lead))
    if not all(math.isfinite(v) for v in p) or not all(math.isfinite(v) for t in terms for v in t[1:]):
        return None
    return p, terms


def _on_imaginary_axis(p) -> bool:
    """Whether p(i omega) can vanish for a real omega (a pole on the imaginary axis: H unbounded there)."""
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
        Whether K and C are real.

    Returns
    -------
    BlockReceptance or None
        None for complex coefficients, a requested group of more than two
        DOFs, or a coefficient that is not finite.
    """
    if not real:
        return None
    nin = len(in_idx)
    found = []
    for g in groups:
        rows = [(r, g.index(j)) for r, j in enumerate(out_idx) if j in g]
        if not rows:
            continue
        cols = [(c, g.index(j)) for c, j in enumerate(in_idx) if j in g]
        if not cols:
            continue  # no input in this group: those entries are exactly 0
        if len(g) > 2:
            return None
        group = _group_terms(m, K, C, g, rows, cols, nin)
        if group is None:
            return None
        found.append(group)
    return BlockReceptance((len(out_idx), nin), found, groups, in_idx, out_idx)


class BlockReceptance:
    """Receptance (m/N) of real 1- and 2-DOF groups, evaluated as p(i omega) and adj D(i omega) in closed form.

    Made by :func:`block_receptance`.  Calling it with ``omega`` (rad/s, 1-D)
    returns ndarray (nf, nout, nin) complex; entries whose input and output
    lie in different groups are exactly 0.
    """

    #: Frequencies evaluated per block, so that the temporaries stay in cache on long grids.
    BLOCK = 4096

    def __init__(self, shape, groups_terms, groups, in_idx, out_idx):
        self.shape = shape
        self._terms = groups_terms
        # the modal expansion (for the compiled sum) is found by these
        self._groups, self._in, self._out = groups, list(in_idx), list(out_idx)
        self._unbounded = any(_on_imaginary_axis(p) for p, _ in groups_terms)
        #: pole rows the modal sum would have (its measure of work for :func:`rbh.analysis.compiled.kernels`)
        self.rows = sum(8 if p[0] else 4 for p, _ in groups_terms)

    def probe_frequencies(self) -> np.ndarray:
        """0, 0.5 and 2 times a bound of the blocks' undamped frequencies (rad/s): where the plan is checked.

        The bound is sqrt(k/m) of a single DOF, and sqrt(p2) (the sum of the two omega^2 of the undamped
        pair, plus the damping terms) of a block of two.
        """
        scale = max((math.sqrt(abs(p[2] if p[0] else p[4])) for p, _ in self._terms), default=1.0)
        return np.array([0.0, 0.5 * scale, 2.0 * scale])

    #: the system whose modal expansion is used where the compiled sum is (set once the plan is checked)
    system = None

    def __call__(self, omega) -> np.ndarray:
        omega = np.asarray(omega, dtype=float)
        nf = omega.size
        system = self.system
        if system is not None and self._terms and compiled.kernels(nf * self.rows) is not None:
            # the compiled modal sum is faster on such a grid (it was asked for, or the grid is large)
            from .modal_expansion import cached_expansion

            expansion = cached_expansion(system, self._in, self._out)
            if expansion is not None:
                return expansion(omega)
        H = np.zeros((nf, self.shape[0] * self.shape[1]), dtype=complex)
        if self._terms:
            if self._unbounded:
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    self._blocks(omega, H)
            else:
                self._blocks(omega, H)
        return H.reshape(nf, *self.shape)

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
        for (p4, p3, p2, p1, p0), terms in self._terms:
            re, im = P.real, P.imag
            if p4:
                np.multiply(x, p4, out=re)
                re -= p2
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


def checked_block_receptance(system, in_idx, out_idx, omega):
    """(plan, H at ``omega``) of the closed form for a constant system, checked; (None, None) where it does not apply.

    The check compares the plan at :meth:`BlockReceptance.probe_frequencies`
    with the entry-wise inverse of each block's D (a different expansion of
    the same 2x2 solve) to :data:`~rbh.analysis.modal_expansion.SELF_CHECK_RTOL`
    of the largest |H| there; the probes are evaluated together with
    ``omega`` (one pass).  A plan that fails it is not used.
    """
    from .modal_expansion import SELF_CHECK_RTOL, _constant_lists, _probe_direct

    *lists, groups, real = _constant_lists(system)
    plan = block_receptance(*lists, groups, in_idx, out_idx, real)
    if plan is None:
        return None, None
    probe = plan.probe_frequencies()
    ref = _probe_direct(None, None, None, groups, probe, in_idx, out_idx, lists)
    # the numpy path (plan.system is not set yet); the grid with it unless the compiled sum takes it
    fast = bool(plan._terms) and compiled.kernels(omega.size * plan.rows) is not None
    both = plan(probe if fast else np.concatenate([probe, omega]))
    got = both[:3].ravel().tolist()
    # in Python numbers (a few entries); a singular probe (inf) or a nan anywhere fails the check
    tol = SELF_CHECK_RTOL * (max(abs(b) for b in ref) or 1.0)
    if not (math.isfinite(tol) and all(abs(a - b) <= tol for a, b in zip(got, ref))):
        return None, None
    plan.system = system
    return plan, plan(omega) if fast else both[3:]
