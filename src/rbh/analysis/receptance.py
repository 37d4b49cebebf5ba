"""The receptance H(omega) = D(omega)^-1 of a system, by the method that suits it, chosen once per system.

* undamped (C = 0, K real symmetric): the real modal sum of
  :mod:`rbh.analysis.undamped` (unbounded exactly at a resonance);
* constant coefficients, the requested DOFs in groups of one or two DOFs
  (a direction of the paper model): the closed-form rational function
  of :mod:`rbh.analysis.block_receptance`, checked at probe frequencies;
* other constant coefficients (or a closed form that fails its check): the
  self-checked modal expansion of
  :mod:`rbh.analysis.modal_expansion` (poles and residues per coupled
  group of DOFs: in closed form for a real group of one or two DOFs, else
  from one eigen-decomposition);
* frequency-dependent coefficients, or an expansion that fails its
  self-check: the direct solve of :mod:`rbh.analysis.direct_frf`.

The choice and everything it needs (eigen-decomposition, residues, DOF
indices) are kept in the immutable system's :attr:`~rbh.system.System.cache`,
so that a repeated call costs only the evaluation over the frequencies.
"""

from __future__ import annotations

import weakref

import numpy as np

from ..checks import ensure_checked
from ..system import System
from .block_receptance import checked_block_receptance
from .direct_frf import direct
from .direct_frf.entries import alive
from .modal_expansion import cached_expansion
from .undamped import is_undamped, undamped_receptance

__all__ = ["receptance"]


def _as_tuple(names) -> tuple:
    return (names,) if isinstance(names, str) else tuple(names)


class _SystemPlan:
    """A plan that evaluates through its system, held by a weak reference.

    The plan lives in the system's cache: a strong reference back would make
    a cycle, and every fresh system (one per design in a loop) would wait for
    the garbage collector instead of being freed when its last name goes.
    """

    def __init__(self, system, in_idx, out_idx):
        self._system, self.in_idx, self.out_idx = weakref.ref(system), list(in_idx), list(out_idx)

    @property
    def system(self) -> System:
        return alive(self._system)  # only the system's cache holds a plan: a dead reference is a bug


class _Undamped(_SystemPlan):
    """Plan: the real modal sum of an undamped system."""

    def __call__(self, omega):
        # the state-space residues would leave a round-off imaginary part that blows up at the resonance
        return undamped_receptance(self.system, omega, self.in_idx, self.out_idx).astype(complex)


class _Direct(_SystemPlan):
    """Plan: the direct solve at every frequency."""

    def __call__(self, omega):
        return direct(self.system, omega, self.in_idx, self.out_idx)


def _plan_and_evaluate(system: System, in_idx, out_idx, omega):
    """(plan, H at omega) for these DOF indices: the plan made, cached on the system, and evaluated once."""
    key = ("frf-plan", tuple(in_idx), tuple(out_idx))
    found = system.cache.get(key)
    if found is not None:
        return found, found(omega)
    H = None
    if is_undamped(system):
        ensure_checked(system)  # the eigen-decomposition would fail on an infinite stiffness
        found = _Undamped(system, in_idx, out_idx)
    elif system.is_constant:
        # the closed form where it applies, else the modal expansion (its probes evaluated with these frequencies)
        found, H = checked_block_receptance(system, in_idx, out_idx, omega)
        if found is None:
            # The closed form refuses non-finite coefficients: a model that overflows (a system built
            # by hand; Machine.system checks its own) is refused here with the field that made it so,
            # before the expansion and the solve turn it into an OverflowError or a NaN.  Checked
            # only off the fast path: the closed form's own test of its coefficients comes first.
            ensure_checked(system)
            found, H = cached_expansion(system, in_idx, out_idx, omega)
            found = found or _Direct(system, in_idx, out_idx)
    else:
        found = _Direct(system, in_idx, out_idx)
    system.cache[key] = found
    return found, found(omega) if H is None else H


def receptance_idx(system: System, omega: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Receptance (m/N) at ``omega`` (rad/s, 1-D float array) for DOF indices: ndarray (nf, nout, nin)."""
    return _plan_and_evaluate(system, in_idx, out_idx, omega)[1]


def receptance(system: System, omega, inputs, outputs) -> np.ndarray:
    """Receptance (m/N) of ``outputs`` to unit forces at ``inputs``: ndarray (nf, nout, nin).

    Parameters
    ----------
    system : System
    omega : array_like
        Angular frequencies, rad/s.
    inputs, outputs : str or sequence of str
        DOF names.
    """
    omega = np.asarray(omega, dtype=float)
    if not omega.ndim:
        omega = omega.reshape(1)
    key = ("frf-plan-names", _as_tuple(inputs), _as_tuple(outputs))
    found = system.cache.get(key)
    if found is not None:
        return found(omega)
    in_idx = [system.index(d, "input") for d in key[1]]
    out_idx = [system.index(d, "output") for d in key[2]]
    found, H = _plan_and_evaluate(system, in_idx, out_idx, omega)
    system.cache[key] = found
    return H
