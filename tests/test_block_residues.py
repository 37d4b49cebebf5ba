"""Closed-form poles and residues of 1- and 2-DOF blocks (rbh.analysis.block_residues) against numpy.linalg.eig."""

import numpy as np
import pytest

from rbh.analysis.block_residues import block_poles_residues


def _state_expansion(m, K, C):
    """Poles and residues R[r, out, in] = V[out, r] (V^-1)[r, n + in] / m_in of the state matrix (numpy.linalg.eig)."""
    m = np.asarray(m, float)
    n = m.size
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.asarray(K) / m[:, None]
    A[n:, n:] = -np.asarray(C) / m[:, None]
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    R = np.einsum("or,ri->roi", V[:n], W[:, n:] / m[None, :])
    return lam, R


def _match(closed, lam_ref):
    """Index into lam_ref of each closed-form pole (nearest), asserting a one-to-one match."""
    idx = [int(np.argmin(np.abs(lam_ref - x))) for x in closed]
    assert sorted(idx) == list(range(len(lam_ref)))
    return idx


def _blocks():
    rng = np.random.default_rng(12)
    out = [
        # the paper's y direction (m_i, m_o; bearing + PU layer), proportional-ish light damping
        ([140.0, 115.0], [[2.4e8, -2.4e8], [-2.4e8, 2.4e8 + 6.0e7]], [[2.0e4, -2.0e4], [-2.0e4, 2.0e4 + 1.5e4]]),
        # one DOF, under- and over-damped
        ([2.0], [[8.0e4]], [[30.0]]),
        ([2.0], [[8.0e4]], [[3000.0]]),
        # heavily damped two-DOF: a pair of real roots and a complex pair
        ([1.0, 3.0], [[5.0e3, -1.0e3], [-1.0e3, 4.0e3]], [[400.0, -50.0], [-50.0, 20.0]]),
        # non-symmetric (cross-coupled) stiffness
        ([1.0, 1.0], [[1.0e4, 3.0e3], [-2.0e3, 2.0e4]], [[2.0, 0.5], [0.1, 4.0]]),
    ]
    for _ in range(20):  # random non-proportional blocks over a range of scales
        m = rng.uniform(0.5, 200.0, 2)
        k = 10 ** rng.uniform(3, 9, 3)
        c = 10 ** rng.uniform(-1, 4, 3)
        K = [[k[0] + k[1], -k[1]], [-k[1], k[1] + k[2]]]
        C = [[c[0] + c[1], -c[1]], [-c[1], c[1] + c[2]]]
        out.append((list(m), K, C))
    return out


@pytest.mark.parametrize("m, K, C", _blocks())
def test_poles_and_residues_match_eig(m, K, C):
    found = block_poles_residues(m, K, C)
    assert found is not None
    poles, residue = found
    lam_ref, R_ref = _state_expansion(m, K, C)
    idx = _match(poles, lam_ref)
    scale = np.max(np.abs(lam_ref))
    np.testing.assert_allclose(poles, lam_ref[idx], rtol=0, atol=1e-11 * scale)
    n = len(m)
    for r, (x, j) in enumerate(zip(poles, idx, strict=True)):
        got = np.array([[residue(r, x, lo, li) for li in range(n)] for lo in range(n)])
        ref = R_ref[j]
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.max(np.abs(R_ref)))


def test_residues_sum_rules():
    """sum_r R_r = 0 and sum_r lambda_r R_r = M^-1 (the expansion of D^-1 at large s)."""
    m, K, C = _blocks()[3]
    poles, residue = block_poles_residues(m, K, C)
    R = np.array([[[residue(r, x, lo, li) for li in range(2)] for lo in range(2)] for r, x in enumerate(poles)])
    lam = np.array(poles)
    scale = np.max(np.abs(R))
    np.testing.assert_allclose(R.sum(axis=0), 0, atol=1e-10 * scale)
    np.testing.assert_allclose(
        np.einsum("r,roi->oi", lam, R), np.diag(1 / np.array(m)), atol=1e-9 * scale * np.max(np.abs(lam))
    )


def test_repeated_roots_are_refused():
    # critically damped single DOF: c^2 = 4 m k, a double real root
    assert block_poles_residues([1.0], [[1.0e4]], [[200.0]]) is None
    # undamped, two identical uncoupled DOFs: double conjugate pairs
    assert block_poles_residues([1.0, 1.0], [[1.0e4, 0.0], [0.0, 1.0e4]], [[1.0, 0.0], [0.0, 1.0]]) is None


def test_non_finite_is_refused():
    assert block_poles_residues([1.0, 1.0], [[np.inf, 0.0], [0.0, 1.0]], [[0.0, 0.0], [0.0, 0.0]]) is None


def test_frf_closed_form_equals_state_matrix_path(monkeypatch):
    """The paper model's FRF with closed-form residues against the geev path and numpy.linalg.solve of D(omega)."""
    import rbh
    from rbh.analysis import modal_expansion

    system = rbh.load_machine("paper").system()
    M, C, K = system.constant_matrices()
    w = 2 * np.pi * np.linspace(0.0, 300.0, 801)
    groups = modal_expansion.constant_groups(system)
    ins, outs = [0, 1, 2, 3], [0, 1, 2, 3]
    closed = modal_expansion.ModalExpansion(M, C, K, groups, ins, outs)(w)
    monkeypatch.setattr(modal_expansion, "block_poles_residues", lambda *a: None)
    via_eig = modal_expansion.ModalExpansion(M, C, K, groups, ins, outs)(w)
    D = K[None] + 1j * w[:, None, None] * C[None] - w[:, None, None] ** 2 * M[None]
    ref = np.linalg.inv(D)
    scale = np.max(np.abs(ref), axis=(1, 2))[:, None, None]
    assert np.max(np.abs(closed - ref) / scale) < 1e-10
    assert np.max(np.abs(closed - via_eig) / scale) < 1e-10
