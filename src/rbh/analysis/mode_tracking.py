"""Modes of frequency-dependent systems: each root followed to its own natural frequency.

The iteration described in :mod:`rbh.analysis.modal` (storage stiffness
Re K(omega_r), loss Im K(omega_r)/omega_r as equivalent viscous damping),
following each root by its shape (mass-weighted MAC) and sharing out roots
that two starts ended on.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import NumericalWarning
from ..system import System
from .eigen import (
    _EPS,
    _REAL_RTOL,
    _effective,
    _floor,
    _grows,
    _is_passive,
    _link_projector,
    _mac,
    _make_mode,
    _oscillatory,
    _real_roots,
    _state_eig,
    _undamped_eig,
    _undamped_unstable,
    _unstable_root,
)
from .modal_result import UndampedMode

_RTOL = 1e-10
_MAXITER = 100
_MAC_MIN = 0.5  # a followed mode must keep at least this mass-weighted MAC with its last shape
_SAME_RTOL = 1e-7  # two roots closer than this (relative) are the same root


@dataclass
class _Track:
    """One followed root: where it ended (``lost``: no partner with MAC >= threshold there)."""

    start: int
    s: complex
    vec: np.ndarray
    omega: float
    iterations: int
    lost: bool = False


def _follow(start: int, s0: complex, v0: np.ndarray, solve, at, M, mac_min: float, what: str) -> _Track:
    """Follow one root from (s0, v0) to self-consistency.

    ``solve(omega) -> (roots, vectors, candidates, noise)``; ``at(s)`` is the
    frequency (rad/s) at which the coefficients of root ``s`` are evaluated.
    The root followed is the candidate of best mass-weighted MAC with the
    last shape (the nearest among equally good ones); if no candidate
    reaches ``mac_min`` the start is returned ``lost`` at that frequency.
    Converged when the frequency changes by less than 1e-10 of itself, or
    when the steps have stopped shrinking below the round-off ``noise`` of
    the decomposition (a wide spectrum, e.g. a tiny mass, limits the
    absolute accuracy of the small roots).
    """
    s_prev, v_prev = complex(s0), np.asarray(v0, complex)
    step_prev = np.inf
    for it in range(1, _MAXITER + 1):
        omega = at(s_prev)
        s, V, cand, noise = solve(omega)
        mac = np.array([_mac(V[:, k], v_prev, M) for k in cand])
        if not cand or mac.max() < mac_min:
            return _Track(start, s_prev, v_prev, omega, it, lost=True)
        best = [k for k, m in zip(cand, mac, strict=True) if m >= mac.max() - 1e-6]
        j = min(best, key=lambda k: abs(s[k] - s_prev))
        new = at(s[j])
        s_prev, v_prev = complex(s[j]), V[:, j]
        step = abs(new - omega)
        # converged; or stalled at the round-off of the decomposition (steps no longer shrink)
        if step <= _RTOL * max(new, omega) or (step <= noise and step >= 0.5 * step_prev):
            return _Track(start, s_prev, v_prev, omega, it)
        step_prev = step
    raise RuntimeError(
        f"{what} iteration did not converge near {at(s_prev) / 2 / np.pi:.4g} Hz in {_MAXITER} iterations"
    )


def _share_out(tracks: list, solve, M, mac_min: float) -> list:
    """Two starts may not end on the same root: share the roots there out one to one.

    Starts that ended on the same root (within ``_SAME_RTOL``, shapes with
    MAC >= 0.9) are re-assigned at one common frequency, by maximum total
    MAC, to the candidate roots near it (a defective pair has two); a start
    left without one (or with MAC < ``mac_min``) is marked lost.
    """
    found = [t for t in tracks if not t.lost]
    seen = set()
    for a in found:
        if id(a) in seen:
            continue
        tol = _SAME_RTOL * abs(a.s) + 1e-300
        group = [b for b in found if id(b) not in seen and abs(b.s - a.s) <= tol]
        seen.update(id(b) for b in group)
        clash = any(_mac(b.vec, c.vec, M) >= 0.9 for i, b in enumerate(group) for c in group[i + 1 :])
        if not clash:
            continue
        s, V, cand, _ = solve(a.omega)
        near = [k for k in cand if abs(s[k] - a.s) <= 10 * tol]
        cost = np.array([[-_mac(b.vec, V[:, k], M) for k in near] for b in group]).reshape(len(group), len(near))
        taken = {}
        if near:
            from scipy.optimize import linear_sum_assignment

            rows, cols = linear_sum_assignment(cost)
            taken = {r: near[c] for r, c in zip(rows, cols, strict=True) if -cost[r, c] >= mac_min}
        for r, b in enumerate(group):
            if r in taken:
                b.s, b.vec = complex(s[taken[r]]), V[:, taken[r]]
            else:
                b.lost, b.omega = True, a.omega
    return tracks


def _iterated_undamped(system: System, notes: list):
    """Undamped modes of a frequency-dependent system, each iterated at its own frequency.

    Each mode is followed from its 0 Hz estimate by its shape (largest MAC,
    the nearest root among equally good ones), not by its index: the index of
    a repeated mode (the x and y modes of an isotropic assembly) is arbitrary
    in each decomposition, and following it made both members of such a pair
    converge to the same shape.  A root is s = sqrt(omega^2) (principal), its
    coefficients evaluated at Re s: a divergence (omega^2 < 0) stays at 0 Hz.

    Returns
    -------
    undamped, undamped_unstable, symmetric, starts
        ``starts`` are the (s, shape) of all roots, to start the damped modes from.
    """
    M = system.M
    symmetric = [True]

    def solve(omega):
        w_eval = max(omega, 1e-9)
        w2, phi, sym = _undamped_eig(_effective(system, w_eval)[0], M, _link_projector(system, w_eval))
        symmetric[0] &= sym
        s = np.sqrt(np.asarray(w2, complex))
        floor = _floor(w2)  # round-off of omega^2, as an error of sqrt(omega^2) at the smallest root
        return s, phi, list(range(s.size)), floor / (2 * float(np.min(np.abs(s))) + np.sqrt(floor))

    def at(s):
        return max(float(s.real), 0.0)

    s0, phi0, _, _ = solve(0.0)
    tracks = [_follow(j, s0[j], phi0[:, j], solve, at, M, 0.0, "undamped modal") for j in range(s0.size)]
    tracks = _share_out(tracks, solve, M, 0.0)
    undamped, unstable, starts = [], [], []
    for t in tracks:
        if t.lost:
            notes.append(
                f"two undamped starts converged on one root near {at(t.s) / 2 / np.pi:.4g} Hz; "
                "one undamped root is missing"
            )
            warnings.warn(notes[-1], NumericalWarning, stacklevel=3)
            continue
        w2 = complex(t.s**2)
        floor = _floor([w2]) + 8 * _EPS * float(np.max(np.abs(s0)) ** 2)
        if abs(w2.imag) <= _REAL_RTOL * abs(w2) + floor and w2.real >= -floor:
            big = t.vec[np.argmax(np.abs(t.vec))]
            vec = (t.vec * (abs(big) / big)).real  # real already (eigh, or a real root of eig): drop the phase
            vec = vec / np.sqrt(vec @ M @ vec)
            undamped.append(
                UndampedMode(
                    float(np.sqrt(max(w2.real, 0.0)) / (2 * np.pi)), dict(zip(system.dofs, vec.tolist(), strict=True))
                )
            )
        else:
            if abs(w2.imag) <= _REAL_RTOL * abs(w2) + floor:
                w2 = complex(w2.real, 0.0)
            if w2.imag <= 0:  # one report per conjugate pair (see _undamped_unstable)
                unstable.append(_undamped_unstable(system, w2, t.vec))
        starts.append((t.s, t.vec))
    return undamped, unstable, symmetric[0], starts


def _describe_start(s: complex) -> str:
    """Words for an undamped root s = sqrt(omega^2) (in notes)."""
    w2 = s * s
    if abs(s.imag) <= 1e-9 * abs(s):
        return f"the mode starting at {s.real / 2 / np.pi:.4g} Hz"
    if abs(s.real) <= 1e-9 * abs(s):
        return f"the divergent undamped root (omega^2 = {w2.real:.4g} rad^2/s^2)"
    return f"the undamped flutter root at {s.real / 2 / np.pi:.4g} Hz"


def _iterated_modes(system: System, starts, notes: list):
    """Damped modes, each followed from one undamped root to self-consistency.

    Returns ``(modes, overdamped_rates, unstable)``.  See the module docstring
    for starts that become overdamped and for conflicts between starts.
    """
    M = system.M
    full = {}

    def state(omega):
        if omega not in full:
            full[omega] = _state_eig(system, *_effective(system, omega), omega)
        return full[omega]

    def solve(omega):
        lam, V = state(omega)
        return lam, V, _oscillatory(lam), _floor(lam)

    tracks = []
    for j, (s, vec) in enumerate(starts):
        lam0 = 1j * s  # e^{i s t}: the root with Im >= 0 (Re s >= 0)
        if lam0.imag <= 1e-12 * max(abs(lam0), 1.0):
            tracks.append(_Track(j, lam0, np.asarray(vec, complex), 0.0, 0, lost=True))  # divergence: static
        else:
            tracks.append(_follow(j, lam0, vec, solve, abs, M, _MAC_MIN, "modal"))
    tracks = _share_out(tracks, solve, M, _MAC_MIN)

    modes, rates, unstable = [], [], []
    for t in tracks:
        if not t.lost:
            lam, V = state(t.omega)
            passive = _is_passive(*_effective(system, t.omega))
            modes.append(_make_mode(system, t.s, t.vec, t.iterations, _floor(lam), passive))
            if not passive and _grows(t.s, _floor(lam)):
                unstable.append(_unstable_root(system, t.s, t.vec))
    # starts that became non-oscillatory: two real roots each, at the frequency where they were lost
    lost = [t for t in tracks if t.lost]
    groups: list[list[_Track]] = []
    for t in lost:
        for g in groups:
            if abs(g[0].omega - t.omega) <= 1e-9 * max(g[0].omega, t.omega):
                g.append(t)
                break
        else:
            groups.append([t])
    for g in groups:
        omega = g[0].omega
        lam, V = state(omega)
        floor = _floor(lam)
        passive = _is_passive(*_effective(system, omega))
        real = _real_roots(lam)
        rows = [t for t in g for _ in range(2)]
        got = {id(t): 0 for t in g}
        if real:
            cost = np.array([[-_mac(t.vec, V[:, k], M) for k in real] for t in rows])
            from scipy.optimize import linear_sum_assignment

            for r, c in zip(*linear_sum_assignment(cost), strict=True):
                k = real[c]
                got[id(rows[r])] += 1
                if not passive and _grows(lam[k], floor):
                    unstable.append(_unstable_root(system, lam[k], V[:, k]))
                else:
                    rates.append(max(float(-lam[k].real), 0.0))
        for t in g:
            what = _describe_start(starts[t.start][0])
            notes.append(f"{what} has no oscillatory root at {omega / 2 / np.pi:.4g} Hz (its real roots are reported)")
            if got[id(t)] < 2:
                notes.append(f"only {got[id(t)]} real root(s) found for {what}")
                warnings.warn(
                    f"modal: {what} lost its oscillatory partner but has {got[id(t)]} real root(s) "
                    f"at {omega / 2 / np.pi:.4g} Hz",
                    NumericalWarning,
                    stacklevel=3,
                )
    return modes, rates, unstable
