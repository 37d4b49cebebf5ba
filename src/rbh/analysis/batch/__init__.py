"""Batched linear analyses over many designs: the design axis first.

The functions here take stacked matrices of N designs, ``M``, ``C``, ``K`` of
shape (N, n, n) (K may be complex only where stated), and return arrays whose
first axis is the design.  One design is the N = 1 case.  They are the
numerical kernel of :func:`rbh.study.sweep.sweep`; nothing here knows about
configurations, units or DOF names.

Method (the same equations as the one-design analyses, eqs. 2-5):

* modes: the poles of every group of DOFs that no design couples
  (:func:`blocks`; x and y of an isotropic model are two).  Groups of 1 or 2
  DOFs: the roots of det(M s^2 + C s + K) in closed form, polished by Newton
  and checked (:func:`block_poles`; a design that fails the check is
  decomposed by ``numpy.linalg.eigvals``); larger groups: a batched
  ``eigvals`` of the state matrices A = [[0, I], [-M^-1 K, -M^-1 C]];
* receptance of a pair whose input lies in a group of <= 2 DOFs: the
  closed-form inverse H = adj(D)_oi / det D (:class:`BlockInverse`, a direct
  solve in a few real operations per point); otherwise modal superposition
  H_jk(omega) = sum_r R_jkr / (i omega - lambda_r) with residues from a
  batched eigen-decomposition (:class:`Expansion`), evaluated over chunks of
  designs and checked against a batched direct solve of D(omega) at three
  frequencies per design; a design that fails the check (ill-conditioned
  eigenvectors) is solved directly;
* peaks: local maxima of |H| on the grid, refined by a bracketed regula falsi
  on d|H|^2/domega evaluated analytically (closed form, or poles and residues);
* static: a batched solve of K(0) q = f;
* synchronous (unbalance) response: a batched solve of D(Omega) Q = F over
  designs and speeds (:func:`synchronous_response`).

With numba installed (``rbh[fast]``) the closed-form H and |H|^2, the pole-pair
sum, the grid maxima and the peak refinement of large batches run as compiled
loops (:mod:`rbh.analysis.compiled`; the same answers to round-off).

Where each part lives: :mod:`~rbh.analysis.batch.stacking` (shapes, state
matrices, uncoupled groups), :mod:`~rbh.analysis.batch.poles` (modes),
:mod:`~rbh.analysis.batch.direct_solves` (direct, static and synchronous
solves), :mod:`~rbh.analysis.batch.modal_sums` (modal superposition),
:mod:`~rbh.analysis.batch.closed_form` (the closed-form inverse of small
blocks) and :mod:`~rbh.analysis.batch.peak_search` (peaks).  This package
re-exports their public names: ``rbh.analysis.batch.modes`` and the like.
"""

from __future__ import annotations

from .closed_form import BlockInverse, block_inverse, receptance_block, receptance_squared
from .direct_solves import direct_receptance, static_deflection, synchronous_response
from .modal_sums import SELF_CHECK_RTOL, Expansion, expansion
from .peak_search import GridMaxima, peaks
from .poles import POLISH_RTOL, POLISH_STEPS, block_poles, iterated_modes, modes
from .stacking import MAX_BYTES, blocks, state_matrices

__all__ = [
    "BlockInverse",
    "Expansion",
    "GridMaxima",
    "MAX_BYTES",
    "POLISH_RTOL",
    "POLISH_STEPS",
    "SELF_CHECK_RTOL",
    "block_inverse",
    "block_poles",
    "blocks",
    "direct_receptance",
    "expansion",
    "iterated_modes",
    "modes",
    "peaks",
    "receptance_block",
    "receptance_squared",
    "static_deflection",
    "state_matrices",
    "synchronous_response",
]
