"""The faster stability of issue 14 against the slower reference methods it replaces.

Independent references: the variational equations integrated with the
state (the shooting's second method), the vectorised cage-averaged law
against its one-state path, and the physical-state monodromy of the HBM
orbit against shooting on an orbit without contact changes (where the two
orbits coincide).
"""

import math
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.errors import InputError
from rbh.nonlinear import build_model
from rbh.nonlinear.contact import HertzContact
from rbh.nonlinear.response import harmonic_balance_problem
from rbh.nonlinear.shooting import shoot
from rbh.nonlinear.stability import monodromy

FORCED = Path(__file__).resolve().parents[1] / "examples" / "hbm_forced_clearance.toml"


@pytest.fixture(scope="module")
def forced():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_model(rbh.load_machine(FORCED), mode="cage-averaged")
    hb = harmonic_balance_problem(model, 7)
    q0 = model.static_equilibrium()
    Kt0 = model.bearing(q0)[1]

    def solution(f_hz):
        w = 2 * math.pi * f_hz
        X, _ = hb.solve(hb.linear_guess(w, q0, Kt0), w, 1e-4, 1e3)
        return X, w

    return hb, solution


def _blockwise(A, B, n):
    """Largest difference of each (q, v) block relative to that block's size: the blocks differ by ~w^2."""
    worst = 0.0
    for r in (slice(0, n), slice(n, 2 * n)):
        for c in (slice(0, n), slice(n, 2 * n)):
            worst = max(worst, float(np.max(np.abs(A[r, c] - B[r, c])) / np.max(np.abs(B[r, c]))))
    return worst


def test_magnus_shooting_equals_the_variational_equations_where_contacts_change(forced):
    hb, solution = forced
    X, w = solution(65.0)  # on the upper branch of the resonance: the contacts open and close
    assert hb.contact_changes(X)
    a = shoot(hb, X, w, method="variational")
    b = shoot(hb, X, w)
    assert a.converged and b.converged and a.events == b.events >= 2
    assert _blockwise(b.monodromy, a.monodromy, hb.n) < 1e-4
    assert np.max(np.abs(np.sort_complex(a.multipliers) - np.sort_complex(b.multipliers))) < 1e-5


def test_hbm_monodromy_is_in_the_physical_state(forced):
    """The balanced state [q, v / w_s] is transformed back (the v columns / w_s, the v rows * w_s): the whole
    matrix, not only its eigenvalues, equals the monodromy of the variational equations."""
    hb, solution = forced
    X, w = solution(75.0)
    assert not hb.contact_changes(X)  # smooth orbit: the HBM orbit is the true one to the truncation error
    Phi = monodromy(hb, X, w)[0]
    ref = shoot(hb, X, w, method="variational").monodromy
    assert _blockwise(Phi, ref, hb.n) < 1e-4


def test_shooting_refuses_an_unknown_method(forced):
    hb, solution = forced
    X, w = solution(75.0)
    with pytest.raises(InputError, match="magnus"):
        shoot(hb, X, w, method="euler")


@pytest.mark.parametrize(
    "hc",
    [
        HertzContact(8, 1e10, 1.5, 10e-6, 0.0),
        HertzContact(11, 3e9, 10 / 9, 5e-6, math.radians(15)),
        HertzContact(9, 8e9, 1.5, -4e-6, 0.0),
        HertzContact(12, 2e9, 1.5, 0.0, math.radians(25)),
        HertzContact(8, 1e9, 1.0, 5e-6, 0.0),
    ],
)
def test_one_state_cage_average_equals_the_batched_law(hc):
    rng = np.random.default_rng(4)
    d = rng.normal(scale=1e-5, size=(200, 2))
    d[:2] = 0.0  # the centre (full contact with preload, none with clearance)
    F, K = hc.averaged_force_and_stiffness(d[:, 0], d[:, 1])
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(K))
    for i in range(len(d)):
        F1, K1 = hc.averaged_force_and_stiffness(d[i, 0], d[i, 1])
        assert np.max(np.abs(F1 - F[i])) <= 1e-13 * max(np.max(np.abs(F)), 1e-300)
        assert np.max(np.abs(K1 - K[i])) <= 1e-13 * np.max(np.abs(K))


def test_extended_determinant_signs_from_the_continuation_equal_the_recomputed_ones(forced):
    """det [dR/dY; t_new] = det [dR/dY; t_old] |u| (u the unnormalised tangent): the continuation's own
    Jacobians give the signs that extended_det_signs otherwise recomputes point by point."""
    import dataclasses

    from rbh.nonlinear.continuation import continue_branch
    from rbh.nonlinear.response import extended_det_signs

    hb, solution = forced
    X0, w0 = solution(55.0)
    br = continue_branch(hb, X0, w0, 2 * math.pi * 70.0, x_ref=1e-4, f_ref=1e3, max_points=80)
    assert br.det_sign is not None and len(br.det_sign) == len(br.omega)
    again = extended_det_signs(hb, dataclasses.replace(br, det_sign=None))
    assert np.array_equal(br.det_sign, again)
    assert np.any(again > 0) or np.any(again < 0)
