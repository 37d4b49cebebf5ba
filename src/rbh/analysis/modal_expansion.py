"""Modal expansion of the receptance of a constant system: poles, residues and a real-arithmetic kernel.

For constant M, C, K (viscous, or constant hysteretic K complex) the receptance
of eqs. (2)-(5) is the partial-fraction sum of the first-order (state-space)
form,

.. math::

    H_{kj}(\\omega) = \\sum_r \\frac{R_{kjr}}{i\\omega - \\lambda_r},
    \\qquad R_{kjr} = V_{kr} (V^{-1})_{r, n+j} / m_j,

with the poles lambda_r and eigenvectors V of A = [[0, I], [-M^-1 K, -M^-1 C]].
Each group of DOFs that M, C and K couple (x and y of an isotropic model) is
decomposed on its own: an FRF of one direction needs only that direction's
poles, and an output of another group is exactly 0.  A real group of one or
two DOFs (a direction of the paper model) gets its poles and residues in
closed form (:mod:`rbh.analysis.block_residues`, R_r = adj D(lambda_r) /
p'(lambda_r)); the state matrix is decomposed only when that is refused.

The sum is evaluated in real arithmetic (complex division costs several
times a real one).  A conjugate pair of a real system is one term

    R/(s - lambda) + conj(R)/(s - conj lambda) = (a s + b) / (s^2 + p s + q),

a = 2 Re R, b = -2 Re(R conj lambda), p = -2 Re lambda, q = |lambda|^2; at
s = i omega with A = q - omega^2 and B = p omega it is
[(b A + a omega B) + i (a omega A - b B)] / (A^2 + B^2).  Any other pole
(real, or of a complex K) is R (x + i y) with x + i y = 1/(i omega - lambda).
All terms become rows of one real array Z(omega) (A/den, B/den, omega A/den,
omega B/den per pair; 1/den and (omega - Im lambda)/den per other pole), and
the real and imaginary parts of every requested FRF entry are one matrix
product Z^T G with a constant coefficient matrix G: a handful of array
operations per frequency block, whatever the number of entries.  With numba
installed, large grids run the same sum as one compiled loop
(:mod:`rbh.analysis.compiled`).
"""

from __future__ import annotations

import math

import numpy as np

from ..system import System
from . import compiled
from .block_residues import block_poles_residues

__all__ = ["ModalExpansion", "SELF_CHECK_RTOL", "cached_expansion", "checked_expansion"]

#: Relative agreement with the direct solve required at the self-check's probe frequencies.
SELF_CHECK_RTOL = 1e-9

#: Largest 1-norm condition estimate of the eigenvectors for which the expansion is tried at all.
_COND_LIMIT = 1e8


def _constant_lists(system: System):
    """(diag M, K, C) of a constant system as Python lists, the groups of DOFs they couple, and whether K, C are real.

    Cached on the system.

    The set-up of the expansion works on Python numbers: for a few DOFs each array call costs more than
    the arithmetic it does.
    """
    cache = system.cache
    found = cache.get("constant-lists")
    if found is None:
        m, Cl, Kl = system.constant_lists
        # each matrix is all float or all complex (System.constant_lists)
        real = not m or not (isinstance(Kl[0][0], complex) or isinstance(Cl[0][0], complex))
        found = cache["constant-lists"] = (m, Kl, Cl, _groups(Kl, Cl), real)
    return found


def _groups(Kl, Cl) -> list[list[int]]:
    """Groups of DOFs coupled by the off-diagonal entries of K or C (M is diagonal), as :func:`rbh.system.coupled_groups`."""
    n = len(Kl)
    label = list(range(n))  # per DOF, the smallest index of its group so far
    for i in range(n):
        Ki, Ci = Kl[i], Cl[i]
        for j in range(i + 1, n):
            if Ki[j] or Ci[j] or Kl[j][i] or Cl[j][i]:
                a, b = label[i], label[j]
                if a != b:
                    if a > b:
                        a, b = b, a
                    label = [a if g == b else g for g in label]
    out = {}
    for j, g in enumerate(label):
        out.setdefault(g, []).append(j)
    return list(out.values())


def constant_groups(system: System) -> list[list[int]]:
    """Groups of active DOFs coupled through the constant M, C, K (cached on the system)."""
    return _constant_lists(system)[3]


def _eig(A: np.ndarray):
    """Eigenvalues, right eigenvectors and their inverse of a small matrix, as Python lists; None on failure.

    LAPACK's geev and gesv called directly (``scipy.linalg.lapack``): on a 4x4 matrix the checks and
    conversions of ``numpy.linalg.eig`` and ``inv`` cost several times the factorisations themselves.
    """
    from scipy.linalg import lapack

    N = A.shape[0]
    if not np.isfinite(A).all():  # LAPACK is not asked about inf or nan (numpy.linalg refuses them too)
        return None
    if A.dtype == complex:
        w, _, vr, info = lapack.zgeev(A, compute_vl=0)
        if info != 0:
            return None
        lam, V = w.tolist(), vr.tolist()
    else:
        wr, wi, _, vr, info = lapack.dgeev(A, compute_vl=0)
        if info != 0:
            return None
        wi = wi.tolist()
        lam = [complex(a, b) for a, b in zip(wr.tolist(), wi, strict=True)]
        V = vr.tolist()
        j = 0
        while j < N:  # a complex pair is stored as (re, im) in columns j, j+1
            if wi[j] != 0.0 and j + 1 < N:
                for row in V:
                    row[j], row[j + 1] = complex(row[j], row[j + 1]), complex(row[j], -row[j + 1])
                j += 2
            else:
                j += 1
    _, _, W, info = lapack.zgesv(np.array(V, dtype=complex), _identity(N))
    if info != 0:
        return None
    return lam, V, W.tolist()


_IDENTITY = {}


def _identity(N: int) -> np.ndarray:
    """A read-only complex identity of order N (kept: zgesv does not overwrite its right-hand side by default)."""
    eye = _IDENTITY.get(N)
    if eye is None:
        eye = _IDENTITY[N] = np.eye(N, dtype=complex)
        eye.flags.writeable = False
    return eye


class ModalExpansion:
    """Poles and residues of a constant system for chosen outputs and inputs, evaluated in real arithmetic.

    Parameters
    ----------
    M, C, K : ndarray (n, n) or None
        Constant matrices (M diagonal; K and C may be complex); None when ``lists`` is given.
    groups : list of list of int
        Groups of DOFs that M, C, K couple (:func:`constant_groups`).
    in_idx, out_idx : sequence of int
        Input and output DOF indices.
    lists : tuple, optional
        (diag M, K, C) as Python lists (:func:`_constant_lists`), when already made.
    real : bool, optional
        Whether K and C are real, when already known.

    Attributes
    ----------
    ok : bool
        False when the eigenvectors of a group are too ill-conditioned to try
        (the caller then solves directly).  The self-check against a direct
        solve is made by :func:`cached_expansion`.
    poles : ndarray
        All poles used (rad/s), for the probe frequencies of the self-check.
    """

    #: Frequencies evaluated per block: on large grids the Z temporaries stay in cache
    #: (bench/frf_grid.py measures the difference).
    BLOCK = 4096

    def __init__(self, M, C, K, groups, in_idx, out_idx, lists=None, real=None):
        # The matrices are small (a few DOFs per group): the set-up works on Python numbers, with numpy only
        # for the eigen-decomposition and the inverse -- each array call costs more than the arithmetic.
        nout, nin = len(out_idx), len(in_idx)
        self.shape = (nout, nin)
        nio = nout * nin
        m_all, Kl, Cl = lists if lists is not None else (np.diagonal(M).tolist(), K.tolist(), C.tolist())
        if real is None:
            real = not any(isinstance(v, complex) for X in (Kl, Cl) for row in X for v in row)
        real_system = real
        pairs, singles = [], []  # (lambda, residues over the nio entries) per pole
        poles = []
        self.ok = True
        self._probe_scale = 0.0
        for g in groups:
            cols = [(c, g.index(j)) for c, j in enumerate(in_idx) if j in g]
            rows = [(r, g.index(j)) for r, j in enumerate(out_idx) if j in g]
            if not cols or not rows:
                continue  # no input in this group, or no output: those entries are exactly 0
            nb = len(g)
            m = [m_all[j] for j in g]
            closed = None
            if real_system and nb <= 2:
                # poles and residues in closed form (no eigen-decomposition); None -> the state matrix below
                closed = block_poles_residues(m, [[Kl[i][j] for j in g] for i in g], [[Cl[i][j] for j in g] for i in g])
            if closed is not None:
                lam, res = closed
            else:
                found = self._decompose(m, Kl, Cl, g, real_system)
                if found is None:
                    self.ok = False
                    return
                lam, res = found
            poles += lam
            self._probe_scale = max(self._probe_scale, max(abs(x) for x in lam))
            tol = 1e-12 * max(max(abs(x) for x in lam), 1.0)
            upper = [r for r, x in enumerate(lam) if x.imag > tol]
            real_roots = [r for r, x in enumerate(lam) if abs(x.imag) <= tol]
            paired = real_system and 2 * len(upper) + len(real_roots) == len(lam)
            for r in upper + real_roots if paired else range(len(lam)):
                lr = lam[r] if not paired or lam[r].imag > tol else complex(lam[r].real, 0.0)
                R = [0j] * nio  # R[(row, col)]: the residue of H[out, in] at lambda_r
                for ro, lo in rows:
                    for co, li in cols:
                        R[ro * nin + co] = res(r, lr, lo, li)
                if paired and lam[r].imag > tol:
                    pairs.append((lam[r], R))
                else:
                    singles.append((lr, R))
        self.poles = np.array(poles, dtype=complex)
        self.npair, self.nsingle = npair, ns = len(pairs), len(singles)
        # G: rows of Z -> columns (re, im) of every entry, interleaved so that Z^T G is the complex result
        G = [[0.0] * (2 * nio) for _ in range(4 * npair + 2 * ns)]
        for k, (lu, R) in enumerate(pairs):
            for e, x in enumerate(R):
                a, b = 2 * x.real, -2 * (x * lu.conjugate()).real
                G[k][2 * e] = b  # A/den
                G[npair + k][2 * e + 1] = -b  # B/den
                G[2 * npair + k][2 * e + 1] = a  # omega A/den
                G[3 * npair + k][2 * e] = a  # omega B/den
        o = 4 * npair
        for k, (ls, R) in enumerate(singles):
            for e, x in enumerate(R):
                G[o + k][2 * e] = -ls.real * x.real  # 1/den
                G[o + k][2 * e + 1] = -ls.real * x.imag
                G[o + ns + k][2 * e] = x.imag  # (omega - beta)/den
                G[o + ns + k][2 * e + 1] = -x.real
        self.G = np.array(G).reshape(4 * npair + 2 * ns, 2 * nio)
        if npair:  # column vectors: broadcast along the contiguous frequency axis
            pq = np.array([[-2 * lu.real for lu, _ in pairs], [lu.real**2 + lu.imag**2 for lu, _ in pairs]])
            self.p, self.q = pq[0][:, None], pq[1][:, None]
        if ns:
            ab = np.array([[ls.real**2 for ls, _ in singles], [ls.imag for ls, _ in singles]])
            self.alpha2, self.beta = ab[0][:, None], ab[1][:, None]
        # the sums divide by (q - w^2)^2 + (p w)^2 and alpha^2 + (w - beta)^2: zero only for p = 0 or alpha = 0
        self._exact_zero_division = any(lu.real == 0 for lu, _ in pairs) or any(ls.real == 0 for ls, _ in singles)

    @staticmethod
    def _decompose(m, Kl, Cl, g, real_system):
        """(poles, residue(r, lam, lo, li)) of group ``g`` from its state matrix; None if refused.

        Refused: LAPACK fails, or the eigenvectors are too ill-conditioned (:data:`_COND_LIMIT`).
        """
        nb = len(g)
        A = [[0.0] * (2 * nb) for _ in range(2 * nb)]  # [[0, I], [-M^-1 K, -M^-1 C]]
        for i, gi in enumerate(g):
            A[i][nb + i] = 1.0
            Ki, Ci, mi = Kl[gi], Cl[gi], m[i]
            for j, gj in enumerate(g):
                A[nb + i][j] = -Ki[gj] / mi
                A[nb + i][nb + j] = -Ci[gj] / mi
        found = _eig(np.array(A, dtype=complex if not real_system else float))
        if found is None:
            return None
        lam, Vl, Wl = found
        # conditioning in the 1-norm from the inverse needed anyway (no SVD): within 2n of the 2-norm one;
        # the self-check judges the result itself
        cond = max(sum(abs(row[r]) for row in Vl) for r in range(2 * nb)) * max(
            sum(abs(row[r]) for row in Wl) for r in range(2 * nb)
        )
        if not cond < _COND_LIMIT:
            return None

        def residue(r, lam_r, lo, li):  # V[out, r] W[r, n + in] / m_in
            return Vl[lo][r] * Wl[r][nb + li] / m[li]

        return lam, residue

    @property
    def probe_scale(self) -> float:
        """The largest pole magnitude (rad/s): the probe frequencies of the self-check are multiples of it."""
        return self._probe_scale

    def __call__(self, omega) -> np.ndarray:
        """H at ``omega`` (rad/s, 1-D): ndarray (nf, nout, nin) complex."""
        omega = np.asarray(omega, dtype=float)
        nf = omega.size
        H = np.empty((nf, self.shape[0] * self.shape[1]), dtype=complex)
        if not self.G.shape[0]:
            H[...] = 0.0
            return H.reshape(nf, *self.shape)
        Hf = H.view(float)  # (nf, 2 nio): re, im interleaved
        fast = compiled.kernels(nf * self.G.shape[0])
        if fast is not None:  # one loop over the frequencies, no temporaries (and no blocks needed)
            fast.modal_sum(np.ascontiguousarray(omega), *self._rows(), self.G, Hf)
            return H.reshape(nf, *self.shape)
        block = self.BLOCK
        if self._exact_zero_division:
            # a pole on the imaginary axis: H is unbounded exactly there (inf or nan, refused by rbh.frf)
            with np.errstate(divide="ignore", invalid="ignore"):
                for a in range(0, nf, block):
                    self._block(omega[a : a + block], Hf[a : a + block])
        elif nf <= block:
            self._block(omega, Hf)
        else:
            for a in range(0, nf, block):
                self._block(omega[a : a + block], Hf[a : a + block])
        return H.reshape(nf, *self.shape)

    def _rows(self):
        """(p, q, alpha^2, beta) as contiguous 1-D arrays (empty where there is no such pole), for the compiled sum."""
        found = getattr(self, "_rows_1d", None)
        if found is None:
            empty = np.empty(0)
            pq = (self.p[:, 0].copy(), self.q[:, 0].copy()) if self.npair else (empty, empty)
            ab = (self.alpha2[:, 0].copy(), self.beta[:, 0].copy()) if self.nsingle else (empty, empty)
            found = self._rows_1d = pq + ab
        return found

    def _block(self, w, out):
        nf, npair, ns = w.size, self.npair, self.nsingle
        Z = np.empty((4 * npair + 2 * ns, nf))
        if npair:
            A, B = Z[:npair], Z[npair : 2 * npair]
            np.subtract(self.q, w * w, out=A)
            np.multiply(self.p, w, out=B)
            den = A * A
            den += B * B
            A /= den  # den > 0 unless a pole lies on the imaginary axis (see _exact_zero_division)
            B /= den
            np.multiply(Z[: 2 * npair], w, out=Z[2 * npair : 4 * npair])
        if ns:
            S, V = Z[4 * npair : 4 * npair + ns], Z[4 * npair + ns :]
            np.subtract(w, self.beta, out=V)
            np.multiply(V, V, out=S)
            S += self.alpha2
            np.reciprocal(S, out=S)
            V *= S
        np.matmul(Z.T, self.G, out=out)


def _probe_direct(M, C, K, groups, omega, in_idx, out_idx, lists=None) -> list:
    """Direct solve of D(omega) X = E at a few frequencies, group by group: X flattened (nw, nout, nin).

    A handful of DOFs: the set-up is Python arithmetic, a 2x2 group is inverted in closed form, a larger
    one with all probes as one block-diagonal system in one LAPACK call.  inf where D is singular.
    """
    m, Kl, Cl = lists if lists is not None else (np.diagonal(M).tolist(), K.tolist(), C.tolist())
    w_list = omega.tolist()
    nw, nout, nin = len(w_list), len(out_idx), len(in_idx)
    X = [0j] * (nw * nout * nin)
    for g in groups:
        cols = [(c, g.index(j)) for c, j in enumerate(in_idx) if j in g]
        rows = [(r, g.index(j)) for r, j in enumerate(out_idx) if j in g]
        if not cols or not rows:
            continue
        nb = len(g)
        blocks = []
        for w in w_list:
            Dw = [[Kl[gi][gj] + 1j * w * Cl[gi][gj] for gj in g] for gi in g]
            for i, gi in enumerate(g):
                Dw[i][i] -= w * w * m[gi]
            blocks.append(Dw)
        if nb == 2:
            inv = []
            for (a, b), (c, d) in blocks:
                det = a * d - b * c
                inv.append([[d / det, -b / det], [-c / det, a / det]] if det != 0 else [[complex("inf")] * 2] * 2)
        else:
            from scipy.linalg import lapack

            D = np.zeros((nb * nw, nb * nw), dtype=complex)
            for k, Dw in enumerate(blocks):
                D[k * nb : (k + 1) * nb, k * nb : (k + 1) * nb] = Dw
            _, _, sol, info = lapack.zgesv(D, np.eye(nb * nw, dtype=complex))
            if info != 0:  # singular at a probe frequency: the expansion cannot be verified there
                return [complex("inf")] * len(X)
            sol = sol.tolist()
            inv = [[row[k * nb : (k + 1) * nb] for row in sol[k * nb : (k + 1) * nb]] for k in range(nw)]
        for k in range(nw):
            for r, lo in rows:
                for c, li in cols:
                    X[(k * nout + r) * nin + c] = inv[k][lo][li]
    return X


def checked_expansion(lists, groups, real, in_idx, out_idx, omega=None):
    """(the self-checked modal expansion or None if unusable, H at ``omega`` or None), from the constant lists.

    ``lists`` is (diag M, K, C) as Python lists, ``groups`` the groups of DOFs
    they couple and ``real`` whether K and C are real (:func:`_constant_lists`).
    See :func:`cached_expansion` for the check.
    """
    M = C = K = None  # the set-up needs only the Python lists (no arrays of M, C, K are made for it)
    expansion = ModalExpansion(M, C, K, groups, in_idx, out_idx, lists, real)
    H = None
    if expansion.ok:
        probe = np.array([0.0, 0.5, 2.0]) * expansion.probe_scale
        ref = _probe_direct(M, C, K, groups, probe, in_idx, out_idx, lists)
        if omega is None:
            got = expansion(probe)
        else:
            both = expansion(np.concatenate([probe, omega]))
            got, H = both[:3], both[3:]
        # in Python numbers (a few entries); a singular probe (inf) or a nan anywhere fails the check
        tol = SELF_CHECK_RTOL * (max(abs(b) for b in ref) or 1.0)
        expansion.ok = math.isfinite(tol) and all(
            abs(a - b) <= tol for a, b in zip(got.ravel().tolist(), ref, strict=True)
        )
    return (expansion, H) if expansion.ok else (None, None)


def cached_expansion(system: System, in_idx, out_idx, omega=None):
    """The self-checked modal expansion of a constant system for these DOFs, cached on it; None if unusable.

    The self-check compares the expansion with a direct solve at 0, 0.5 and 2
    times the largest pole magnitude (to :data:`SELF_CHECK_RTOL` of the
    largest |H| there): an expansion that loses accuracy (nearly defective
    eigenvalues) is refused, and the caller solves directly.

    With ``omega`` (rad/s), returns ``(expansion, H)``: the probes are
    evaluated together with these frequencies (one pass instead of two), and
    ``H`` is the receptance there (None when the expansion is refused).
    """
    key = ("frf-expansion", tuple(in_idx), tuple(out_idx))
    cache = system.cache
    if key in cache:
        found = cache[key]
        return found if omega is None else (found, None if found is None else found(omega))
    *lists, groups, real = _constant_lists(system)
    found, H = checked_expansion(lists, groups, real, in_idx, out_idx, omega)
    cache[key] = found
    return found if omega is None else (found, H)
