"""The closed-form receptance adj D / det D of real 1- and 2-DOF blocks (rbh.analysis.block_receptance).

Checked against numpy.linalg.solve of the full dynamic stiffness D(omega) = K + i omega C - omega^2 M at
every frequency (1e-12 relative to the response at that frequency), against a 50-digit mpmath solve near
the resonances of a lightly damped block, and for the cases the closed form must hand on: a 4-DOF model
that x and y do not decouple, complex (hysteretic) stiffness, and a spoiled closed form that its check
must refuse.
"""

import warnings

import mpmath
import numpy as np
import pytest

import rbh

from rbh.analysis import block_receptance as block_module, modal_expansion, receptance as receptance_module
from rbh.analysis.block_receptance import BlockReceptance
from rbh.analysis.frf import receptance
from rbh.system import Coefficient2x2, Link, System

DOFS = ["x_i", "y_i", "x_o", "y_o"]
OMEGA = 2 * np.pi * np.linspace(0.0, 400.0, 3001)
TOL = 1e-12


def _chain(kb=1.0833e8, cb=4926.0, ks=5.444e7, cs=18990.0, mi=140.0, mo=115.0, cb_y=None, cs_y=None, kb_xy=None):
    """The paper's two masses: bearing i-o and support o-foundation; optional y damping and bearing x-y term."""
    cb_y = cb if cb_y is None else cb_y
    cs_y = cs if cs_y is None else cs_y
    kb_m = np.diag([kb, kb]) if kb_xy is None else np.array([[kb, kb_xy], [0.5 * kb_xy, kb]])
    links = [
        Link("bearing", "i", "o", Coefficient2x2(constant=kb_m), Coefficient2x2.diagonal(cb, cb_y)),
        Link("support", "o", None, Coefficient2x2.diagonal(ks), Coefficient2x2.diagonal(cs, cs_y)),
    ]
    return System({"i": mi, "o": mo}, links)


def _solve(system, omega, inputs, outputs):
    """numpy.linalg.solve of D(omega) X = E at every frequency: (nf, nout, nin)."""
    D = system.dynamic_stiffness(omega)
    rhs = np.zeros((omega.size, system.n, len(inputs)), dtype=complex)
    for c, d in enumerate(inputs):
        rhs[:, system.index(d), c] = 1.0
    return np.linalg.solve(D, rhs)[:, [system.index(d) for d in outputs], :]


def _pointwise(H, ref):
    """Largest difference relative to the largest |H| at the same frequency."""
    scale = np.max(np.abs(ref), axis=(1, 2))
    assert np.all(scale > 0)
    return np.max(np.max(np.abs(H - ref), axis=(1, 2)) / scale)


def _plan(system, inputs, outputs):
    return system.cache[("frf-plan", tuple(system.index(d) for d in inputs), tuple(system.index(d) for d in outputs))]


def _near_resonances(system, rel=1e-3, n=401):
    """Frequencies within +-rel of the damped natural frequencies of every block (rad/s)."""
    M, C, K = system.constant_matrices()
    n_dof = M.shape[0]
    A = np.block([[np.zeros((n_dof, n_dof)), np.eye(n_dof)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    wd = np.unique(np.round(np.abs(np.linalg.eigvals(A).imag), 6))
    wd = wd[wd > 0]
    return np.sort((wd[:, None] * (1 + np.linspace(-rel, rel, n))[None, :]).ravel())


@pytest.mark.parametrize(
    "case",
    ["paper", "lightly damped", "heavily damped", "no bearing damping"],
)
def test_closed_form_equals_numpy_solve_everywhere_and_near_the_resonances(case):
    system = {
        "paper": _chain(),
        "lightly damped": _chain(cb=49.26, cs=189.9),
        "heavily damped": _chain(cb=4.926e5, cs=1.899e6),
        "no bearing damping": _chain(cb=0.0),
    }[case]
    omega = np.concatenate([OMEGA, _near_resonances(system)])
    H = receptance(system, omega, DOFS, DOFS)
    assert isinstance(_plan(system, DOFS, DOFS), BlockReceptance)  # the closed form was used
    assert _pointwise(H, _solve(system, omega, DOFS, DOFS)) < TOL
    # one pair alone: the same numbers, point by point (relative to that entry)
    Hy = receptance(system, omega, "y_i", "y_o")[:, 0, 0]
    ref = _solve(system, omega, ["y_i"], ["y_o"])[:, 0, 0]
    assert np.max(np.abs(Hy - ref) / np.abs(ref)) < TOL


def test_outputs_of_the_other_direction_are_exactly_zero():
    system = _chain()
    H = receptance(system, OMEGA, ["y_i", "x_o"], DOFS)
    assert np.all(H[:, [0, 2], 0] == 0) and np.all(H[:, [1, 3], 1] == 0)
    assert np.all(H[:, [1, 3], 0] != 0) and np.all(H[:, [0, 2], 1] != 0)


def _exact(system, omega):
    """y_i and y_o for a unit force at y_i from a 50-digit solve of the (float) assembled D: (nf, 2)."""
    M, C, K = (np.asarray(X) for X in system.constant_matrices())
    with mpmath.workdps(50):
        exact = np.empty((omega.size, 2), dtype=complex)
        for f, w in enumerate(omega.tolist()):
            w = mpmath.mpf(w)
            D = mpmath.matrix(
                [[mpmath.mpf(K[r, c]) - w**2 * M[r, c] + 1j * w * C[r, c] for c in range(4)] for r in range(4)]
            )
            x = mpmath.lu_solve(D, mpmath.matrix([0, 1, 0, 0]))
            exact[f] = [complex(x[1]), complex(x[3])]
    return exact


@pytest.mark.parametrize("damping", [1.0, 0.01, 0.001])
def test_closed_form_near_a_resonance_against_a_50_digit_solve(damping):
    """Within 1e-6 of the resonances, paper damping scaled down to zeta ~ 6 %, 0.6 % and 0.06 %: within
    1e-12 of the exact D^-1 for the first two, and never farther from it than numpy.linalg.solve (whose
    round-off grows as 1/zeta there: ~5e-12 at 0.06 %)."""
    system = _chain(cb=4926.0 * damping, cs=18990.0 * damping)
    omega = _near_resonances(system, rel=1e-6, n=21)
    H = receptance(system, omega, "y_i", ["y_i", "y_o"])[:, :, 0]
    exact = _exact(system, omega)
    err = np.max(np.abs(H - exact) / np.abs(exact))
    err_solve = np.max(np.abs(_solve(system, omega, ["y_i"], ["y_i", "y_o"])[:, :, 0] - exact) / np.abs(exact))
    assert err <= max(err_solve, 1e-15)
    assert err < (TOL if damping >= 0.01 else 1e-11)


def test_a_nearly_singular_block_is_as_accurate_as_numpy_solve():
    """A stiff bearing on a soft support (K of condition ~4e5, first mode nearly rigid): the data themselves
    lose ~kb/ks digits, so no route reaches 1e-12 near the first resonance; the closed form must stay
    within the error of numpy.linalg.solve (both against a 50-digit solve of the same float matrices)."""
    system = _chain(kb=1.0833e10, ks=5.444e4, cs=50.0)
    omega = np.concatenate([OMEGA[::20], _near_resonances(system, n=41)])
    H = receptance(system, omega, "y_i", ["y_i", "y_o"])[:, :, 0]
    assert isinstance(_plan(system, ["y_i"], ["y_i", "y_o"]), BlockReceptance)
    exact = _exact(system, omega)
    scale = np.max(np.abs(exact), axis=1)
    err = np.max(np.abs(H - exact), axis=1) / scale
    err_solve = np.max(np.abs(_solve(system, omega, ["y_i"], ["y_i", "y_o"])[:, :, 0] - exact), axis=1) / scale
    assert np.max(err_solve) > 1e-11  # the case is as ill-conditioned as claimed
    assert np.max(err) <= np.max(err_solve)
    assert np.max(err) < 1e-8


def test_an_undamped_block_next_to_a_damped_one():
    # x undamped, y damped: the system is not undamped, the x block has poles on the imaginary axis
    system = _chain(cb=0.0, cs=0.0, cb_y=4926.0, cs_y=18990.0)
    M, _, K = system.constant_matrices()
    w_n = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M[::2, ::2], K[::2, ::2])).real))
    off = OMEGA[np.min(np.abs(OMEGA[:, None] - w_n[None, :]), axis=1) > 1e-3 * w_n.max()]
    H = receptance(system, off, DOFS, DOFS)
    assert isinstance(_plan(system, DOFS, DOFS), BlockReceptance)
    assert _pointwise(H, _solve(system, off, DOFS, DOFS)) < TOL
    assert np.all(H[:, 0, 0].imag == 0)  # no damping in x: a real receptance
    # exactly at a resonance the x response is unbounded, silently (rbh.frf refuses non-finite values)
    at = np.array([w_n[0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Hx = receptance(system, at, "x_i", "x_i")[0, 0, 0]
    assert not np.isfinite(Hx) or abs(Hx) > 1e6 * np.max(np.abs(H[:, 0, 0]))


def test_one_critically_damped_dof_which_the_modal_expansion_refuses():
    m, k = 10.0, 4.0e6
    c = 2 * np.sqrt(k * m)
    system = System({"i": m}, [Link("support", "i", None, Coefficient2x2.diagonal(k), Coefficient2x2.diagonal(c))])
    H = receptance(system, OMEGA, "x_i", "x_i")[:, 0, 0]
    assert isinstance(_plan(system, ["x_i"], ["x_i"]), BlockReceptance)
    assert modal_expansion.cached_expansion(system, [0], [0]) is None  # a double root: refused there
    ref = 1.0 / (k - m * OMEGA**2 + 1j * OMEGA * c)
    assert np.max(np.abs(H - ref) / np.abs(ref)) < TOL


def test_a_model_x_and_y_do_not_decouple_uses_the_modal_expansion():
    system = _chain(kb_xy=2.0e7)  # a non-symmetric cross stiffness: one group of all 4 DOFs
    assert modal_expansion.constant_groups(system) == [[0, 1, 2, 3]]
    H = receptance(system, OMEGA, DOFS, DOFS)
    assert isinstance(_plan(system, DOFS, DOFS), modal_expansion.ModalExpansion)
    assert _pointwise(H, _solve(system, OMEGA, DOFS, DOFS)) < TOL


@pytest.mark.parametrize("case", ["hysteretic", "hysteretic and viscous", "one hysteretic DOF"])
def test_complex_stiffness_in_complex_arithmetic(case):
    if case == "one hysteretic DOF":
        k, eta = 4.0e6, 0.2
        link = Link("support", "i", None, Coefficient2x2.diagonal(k * (1 + 1j * eta)))
        system = System({"i": 10.0}, [link])
        dofs = ["x_i", "y_i"]
    else:
        cb = 4926.0 if case == "hysteretic and viscous" else 0.0
        links = [
            Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8 * (1 + 0.02j)), Coefficient2x2.diagonal(cb)),
            Link("support", "o", None, Coefficient2x2.diagonal(5.444e7 * (1 + 0.12j))),
        ]
        system = System({"i": 140.0, "o": 115.0}, links)
        dofs = DOFS
    omega = np.concatenate([OMEGA, _near_resonances(system)]) if case != "one hysteretic DOF" else OMEGA
    H = receptance(system, omega, dofs, dofs)
    plan = _plan(system, dofs, dofs)
    assert isinstance(plan, BlockReceptance) and all(plan._complex)
    assert _pointwise(H, _solve(system, omega, dofs, dofs)) < TOL


def test_a_complex_model_with_a_real_direction_takes_the_real_kernel():
    # hysteretic in y only: the matrices are complex, the x block's coefficients are real
    links = [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
        Link(
            "support",
            "o",
            None,
            Coefficient2x2.diagonal(5.444e7, 5.444e7 * (1 + 0.12j)),
            Coefficient2x2.diagonal(18990.0),
        ),
    ]
    system = System({"i": 140.0, "o": 115.0}, links)
    H = receptance(system, OMEGA, DOFS, DOFS)
    plan = _plan(system, DOFS, DOFS)
    assert plan._complex == [False, True]
    assert _pointwise(H, _solve(system, OMEGA, DOFS, DOFS)) < TOL


def test_the_check_refuses_a_spoiled_closed_form(monkeypatch):
    """A test that cannot fail is a defect: spoil one coefficient and the check must refuse the plan."""
    original = block_module._group_terms

    def spoiled(*args):
        p, terms, D, locs = original(*args)
        return (p[0], p[1], p[2] * (1 + 1e-7), p[3], p[4]), terms, D, locs

    monkeypatch.setattr(block_module, "_group_terms", spoiled)
    system = _chain()
    H = receptance(system, OMEGA, "y_i", "y_o")
    assert isinstance(_plan(system, ["y_i"], ["y_o"]), modal_expansion.ModalExpansion)  # handed on
    assert _pointwise(H, _solve(system, OMEGA, ["y_i"], ["y_o"])) < TOL


def test_a_non_finite_model_is_not_taken():
    system = _chain(cs=np.inf)
    m, K, C, groups, real = modal_expansion._constant_lists(system)
    assert block_module.block_receptance(m, K, C, groups, [1], [3], real) is None
    # nor expanded or solved into NaN: refused, naming the link (tests/test_frf_kernel.py has the overflow)
    with pytest.raises(rbh.InputError, match="finite support damping") as exc:
        _plan_after(system)
    assert exc.value.field == "support"


def _plan_after(system):
    receptance(system, OMEGA[:10], "y_i", "y_o")
    return _plan(system, ["y_i"], ["y_o"])


def test_long_grids_in_blocks_equal_one_block(monkeypatch):
    omega = 2 * np.pi * np.linspace(0.0, 300.0, 3 * BlockReceptance.BLOCK + 17)
    H = receptance(_chain(), omega, ["y_i", "x_o"], ["y_o", "x_o", "y_i"])
    monkeypatch.setattr(BlockReceptance, "BLOCK", 10**9)
    H1 = receptance(_chain(), omega, ["y_i", "x_o"], ["y_o", "x_o", "y_i"])
    assert np.max(np.abs(H - H1)) <= 1e-14 * np.max(np.abs(H1))


@pytest.mark.parametrize(
    "case", ["one pair", "several entries, near the resonances", "one-DOF group (rigid support)", "undamped"]
)
def test_where_compiled_kernels_are_used_the_closed_form_runs_compiled(monkeypatch, case):
    """RBH_COMPILED=1: the same closed form as one compiled loop (no modal expansion made), = the solve."""
    pytest.importorskip("numba")
    monkeypatch.setenv("RBH_COMPILED", "1")
    inputs, outputs = ["y_i"], ["y_o"]
    omega = OMEGA
    if case == "one-DOF group (rigid support)":
        system = System(
            {"i": 140.0},
            [Link("bearing", "i", None, Coefficient2x2.diagonal(1.0833e8, 9e7), Coefficient2x2.diagonal(4926.0))],
        )
        inputs, outputs = ["x_i", "y_i"], ["y_i", "x_i"]
    elif case == "undamped":
        system = _chain(cb=0.0, cs=0.0)
        omega = OMEGA[1:-1:7]  # away from the undamped resonances (it is unbounded there)
    else:
        system = _chain(cb_y=800.0)
        if case != "one pair":
            inputs, outputs = ["y_i", "x_o"], ["y_o", "x_o", "y_i"]
            omega = np.concatenate([OMEGA, _near_resonances(system)])
    H = receptance(system, omega, inputs, outputs)
    plan = _plan(system, inputs, outputs)
    if case != "undamped":
        assert isinstance(plan, BlockReceptance)
        assert plan._expansion is False  # no modal expansion was made for the compiled path
    assert _pointwise(H, _solve(system, omega, inputs, outputs)) < (1e-11 if case != "one pair" else TOL)
    monkeypatch.setenv("RBH_COMPILED", "0")
    fresh = System(system.masses, system.links, system.fixed, system.static_load, system.info)
    assert _pointwise(H, receptance(fresh, omega, inputs, outputs)) < 1e-13


def test_where_compiled_kernels_are_used_a_complex_block_takes_the_compiled_modal_sum(monkeypatch):
    pytest.importorskip("numba")
    monkeypatch.setenv("RBH_COMPILED", "1")
    system = System(
        {"i": 140.0, "o": 115.0},
        [
            Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
            Link("support", "o", None, Coefficient2x2.diagonal(5.444e7 * (1 + 0.1j))),
        ],
    )
    H = receptance(system, OMEGA, "y_i", "y_o")
    plan = _plan(system, ["y_i"], ["y_o"])
    if isinstance(plan, BlockReceptance):
        assert isinstance(plan._expansion, modal_expansion.ModalExpansion)  # made for the compiled sum
    assert _pointwise(H, _solve(system, OMEGA, ["y_i"], ["y_o"])) < TOL


def test_the_plan_is_kept_and_gives_the_same_numbers(monkeypatch):
    system = _chain()
    H = receptance(system, OMEGA, "y_i", "y_o")
    monkeypatch.setattr(receptance_module, "checked_block_receptance", lambda *a: pytest.fail("planned again"))
    assert np.array_equal(receptance(system, OMEGA, "y_i", "y_o"), H)
