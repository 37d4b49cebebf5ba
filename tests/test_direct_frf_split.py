"""The direct FRF package (rbh.analysis.direct_frf, split into modules): its tunables reach every path.

The block size, the kept-grid range and the memo limit are module attributes
that tests and benchmarks set on ``rbh.analysis.direct_frf``; the solves
live in its submodules.  Each test sets one, checks that the path it
governs followed it (the blocks actually made, the grid kept or not), and
checks the receptance against an independent solve: numpy's inverse of
D(omega) = K(omega) + i omega C(omega) - omega^2 M, eqs. (2)-(5).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_fd_direct import OMEGA, SYSTEMS, _quiet

from rbh.analysis import compiled, direct_frf
from rbh.analysis.direct_frf import entries as entries_module

W = OMEGA[:2001]  # a kept grid: CACHE_POINTS[0] <= 2001 <= CACHE_POINTS[1]

#: numpy's inverse against the closed-form 2x2: both round at ~1e-16 relative; the spread near a resonance
#: of a lightly damped direction stays far below this
RTOL = 1e-10


def _reference(system, w, inp, out):
    """H = D^-1 entry (out, inp) by numpy's dense inverse of the system's own D (no code of direct_frf)."""
    D = system.dynamic_stiffness(w)
    return np.linalg.inv(D)[:, system.index(out), system.index(inp)]


def _solve(system, w, inp, out):
    return _quiet(direct_frf.direct, system, w, [system.index(inp)], [system.index(out)])[:, 0, 0]


def _close(got, ref):
    return np.max(np.abs(got - ref)) <= RTOL * np.max(np.abs(ref))


def test_the_names_others_import_are_still_there():
    for name in ("BLOCK", "CACHE_POINTS", "COMPILED_WORK", "MEMO_POINTS", "COMPILED_BLOCK"):
        assert isinstance(getattr(direct_frf, name), (int, tuple)), name
    for name in direct_frf.__all__:
        assert hasattr(direct_frf, name), name
    assert callable(direct_frf.dense_direct) and callable(direct_frf.direction_entries)


@pytest.mark.parametrize("name", ["Zener bushing", "tabulated K(f), k_x != k_y"])
def test_the_two_node_plan_follows_block_cache_points_and_memo_points(monkeypatch, name):
    monkeypatch.setenv("RBH_COMPILED", "0")  # the numpy two-node plan
    monkeypatch.setattr(direct_frf, "BLOCK", 700)
    system = SYSTEMS[name]()
    H = _solve(system, W, "y_i", "y_o")
    assert _close(H, _reference(system, W, "y_i", "y_o"))
    kept = system.cache["frf-direction-entries"][1]
    assert [(a, b) for a, b, _, _ in kept.parts] == [(0, 700), (700, 1400), (1400, 2001)]
    assert all(isinstance(memo, dict) for _, _, _, memo in kept.parts)  # 2001 <= MEMO_POINTS

    monkeypatch.setattr(direct_frf, "MEMO_POINTS", 1000)
    fresh = SYSTEMS[name]()
    assert np.array_equal(_solve(fresh, W, "y_i", "y_o"), H)  # the memo only keeps arrays: the same bits
    assert all(memo is None for _, _, _, memo in fresh.cache["frf-direction-entries"][1].parts)

    monkeypatch.setattr(direct_frf, "CACHE_POINTS", (64, 1000))
    unkept = SYSTEMS[name]()
    assert _close(_solve(unkept, W, "x_i", "x_o"), _reference(unkept, W, "x_i", "x_o"))
    assert "frf-direction-entries" not in unkept.cache


def test_direction_entries_are_evaluated_in_blocks_of_block(monkeypatch):
    sizes = []
    real = entries_module._link_values

    def spy(system, omega, pos):
        sizes.append(omega.size)
        return real(system, omega, pos)

    monkeypatch.setattr(entries_module, "_link_values", spy)
    monkeypatch.setattr(direct_frf, "BLOCK", 700)
    system = SYSTEMS["compression pad (x != y)"]()
    ent = _quiet(direct_frf.direction_entries, system, W)
    assert sizes == [700, 700, 601]
    D = system.dynamic_stiffness(W)
    for axis in (0, 1):
        Z = ent[0][axis]
        for (p, q), z in Z.items():
            ref = D[:, 2 * p + axis, 2 * q + axis]
            assert np.max(np.abs(z - ref)) <= 1e-12 * np.max(np.abs(ref)), (axis, p, q)


class _Recording:
    """The compiled law kernels, with the block sizes of their calls recorded."""

    def __init__(self, kernel):
        self._kernel, self.sizes = kernel, []

    def moduli_mu(self, r, *args):
        self.sizes.append(r.size)
        return self._kernel.moduli_mu(r, *args)

    def __getattr__(self, name):
        return getattr(self._kernel, name)


def test_the_compiled_pair_follows_compiled_block_and_cache_points(monkeypatch):
    pytest.importorskip("numba")
    monkeypatch.setenv("RBH_COMPILED", "1")
    kernel = compiled.law_kernels(direct_frf.COMPILED_WORK * W.size)
    if kernel is None:
        pytest.skip("the compiled law kernels could not be loaded here")
    recording = _Recording(kernel)
    monkeypatch.setattr(compiled, "law_kernels", lambda work: recording)
    monkeypatch.setattr(direct_frf, "COMPILED_BLOCK", 500)
    system = SYSTEMS["Zener shear pad"]()
    H = _solve(system, W, "x_i", "x_o")
    assert recording.sizes == [500, 500, 500, 500, 1]  # the compiled path was taken, in blocks of 500
    assert _close(H, _reference(system, W, "x_i", "x_o"))
    assert "frf-direction-entries" in system.cache

    monkeypatch.setattr(direct_frf, "CACHE_POINTS", (64, 1000))
    unkept = SYSTEMS["Zener shear pad"]()
    assert np.array_equal(_solve(unkept, W, "x_i", "x_o"), H)
    assert "frf-direction-entries" not in unkept.cache
