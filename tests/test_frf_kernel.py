"""The single-design FRF kernels against an independent route: numpy.linalg.solve of the dynamic stiffness
D(omega) = K(omega) + i omega C(omega) - omega^2 M at every frequency, to 1e-10 relative, point by point.

Covers the modal expansion (undamped, proportional, non-proportional viscous, constant hysteretic,
overdamped roots, a nearly defective root refused by the self-check), the direct per-direction solve of
frequency-dependent laws (fractional Zener bushing, DMA table, tabulated K(f), shear and compression
pads), the per-grid cache and the frequency blocks of long grids.
"""

import copy
import warnings

import numpy as np
import pytest

import rbh
from rbh.analysis import direct_frf, modal_expansion, receptance as receptance_module
from rbh.analysis.frf import receptance
from rbh.config import machine_from_dict, read_config
from rbh.system import Coefficient2x2, Link, System

RTOL = 1e-10


def _chain(kb=1.0833e8, cb=4926.0, ks=5.444e7, cs=18990.0, mi=140.0, mo=115.0, K_complex=False, eta=0.12):
    """The paper's two masses: bearing i-o and support o-foundation (diagonal, equal in x and y)."""
    if K_complex:
        kb, ks = kb * (1 + 0.02j), ks * (1 + 1j * eta)
    links = [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(kb), Coefficient2x2.diagonal(cb)),
        Link("support", "o", None, Coefficient2x2.diagonal(ks), Coefficient2x2.diagonal(cs)),
    ]
    return System({"i": mi, "o": mo}, links)


def _dense(system, omega, inputs, outputs):
    D = system.dynamic_stiffness(omega)
    rhs = np.zeros((omega.size, system.n, len(inputs)), dtype=complex)
    for c, d in enumerate(inputs):
        rhs[:, system.index(d), c] = 1.0
    return np.linalg.solve(D, rhs)[:, [system.index(d) for d in outputs], :]


def _pointwise(H, ref):
    """Largest difference relative to the response at the same frequency (the largest |H_kj(omega)| over
    the entries compared): an entry passing through 0 (x_o / y_o of a cross-coupled bearing at 0 Hz) is
    judged on the scale of the others, as any solve's round-off is."""
    scale = np.max(np.abs(ref), axis=(1, 2))
    assert np.all(scale > 0)
    return np.max(np.max(np.abs(H - ref), axis=(1, 2)) / scale)


OMEGA = 2 * np.pi * np.linspace(0.0, 400.0, 3001)
DOFS = ["x_i", "y_i", "x_o", "y_o"]


@pytest.mark.parametrize(
    "case",
    ["non-proportional", "proportional", "hysteretic", "overdamped", "one-sided bearing"],
)
def test_modal_expansion_equals_the_direct_solve(case):
    if case == "proportional":
        # C = a M + b K: classical normal modes
        a, b = 2.0, 4e-5
        system = _chain(cb=b * 1.0833e8, cs=b * 5.444e7)
        M, C, K = system.constant_matrices()
        links = [
            Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(b * 1.0833e8)),
            Link("support", "o", None, Coefficient2x2.diagonal(5.444e7), Coefficient2x2.diagonal(b * 5.444e7)),
            Link("mass-damping i", "i", None, Coefficient2x2.zero(), Coefficient2x2.diagonal(a * 140.0)),
            Link("mass-damping o", "o", None, Coefficient2x2.zero(), Coefficient2x2.diagonal(a * 115.0)),
        ]
        system = System({"i": 140.0, "o": 115.0}, links)
        M, C, K = system.constant_matrices()
        assert np.allclose(C, a * M + b * K, rtol=1e-14)
    elif case == "hysteretic":
        system = _chain(K_complex=True, cb=0.0, cs=0.0)
    elif case == "overdamped":
        # a support dashpot far above critical: real roots next to the oscillatory pair
        system = _chain(cs=2.0e6)
    elif case == "one-sided bearing":
        # x and y coupled by a non-symmetric bearing cross stiffness: one 4-DOF group
        kb = np.array([[1.0833e8, 2e7], [-1e7, 1.0e8]])
        links = [
            Link("bearing", "i", "o", Coefficient2x2(constant=kb), Coefficient2x2.diagonal(4926.0)),
            Link("support", "o", None, Coefficient2x2.diagonal(5.444e7), Coefficient2x2.diagonal(18990.0)),
        ]
        system = System({"i": 140.0, "o": 115.0}, links)
    else:
        system = _chain()
    H = receptance(system, OMEGA, DOFS, DOFS)
    expansion = modal_expansion.cached_expansion(system, [0, 1, 2, 3], [0, 1, 2, 3])
    assert expansion is not None  # the expansion itself was used, not the fall-back
    ref = _dense(system, OMEGA, DOFS, DOFS)
    assert _pointwise(H, ref) < RTOL
    # one pair alone (the y direction's poles only) is the same column of the same matrix
    Hy = receptance(system, OMEGA, "y_i", "y_o")[:, 0, 0]
    assert np.max(np.abs(Hy - ref[:, 3, 1]) / np.abs(ref[:, 3, 1])) < RTOL  # point by point


def test_undamped_receptance_equals_the_direct_solve_off_resonance():
    system = _chain(cb=0.0, cs=0.0)
    M, _, K = system.constant_matrices()
    w_n = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    omega = OMEGA[np.min(np.abs(OMEGA[:, None] - w_n[None, :]), axis=1) > 1e-3 * w_n.max()]
    H = receptance(system, omega, DOFS, DOFS)
    assert np.all(H.imag == 0)
    assert _pointwise(H, _dense(system, omega, DOFS, DOFS)) < RTOL


def test_expansion_outputs_of_another_direction_are_exactly_zero():
    system = _chain()
    H = receptance(system, OMEGA, ["y_i"], ["x_i", "x_o", "y_o"])
    assert np.all(H[:, :2, 0] == 0)
    assert np.all(H[:, 2, 0] != 0)


def test_a_nearly_defective_root_is_refused_by_the_self_check_and_solved_directly(monkeypatch):
    # one mass on a critically damped support: a double real root, eigenvectors nearly parallel
    # (the closed form of rbh.analysis.block_receptance would take this block: tests/test_block_receptance.py)
    monkeypatch.setattr(receptance_module, "checked_block_receptance", lambda *args: (None, None))
    m, k = 10.0, 4.0e6
    c = 2 * np.sqrt(k * m)
    link = Link("support", "i", None, Coefficient2x2.diagonal(k), Coefficient2x2.diagonal(c))
    system = System({"i": m}, [link])
    H = receptance(system, OMEGA, "x_i", "x_i")[:, 0, 0]
    assert modal_expansion.cached_expansion(system, [0], [0]) is None
    assert isinstance(system.cache[("frf-plan", (0,), (0,))], receptance_module._Direct)
    ref = 1.0 / (k - m * OMEGA**2 + 1j * OMEGA * c)
    assert np.max(np.abs(H - ref) / np.abs(ref)) < RTOL


def test_self_check_catches_a_wrong_expansion(monkeypatch):
    """A test that cannot fail is a defect: spoil the residues and the self-check must refuse them."""
    original = modal_expansion.ModalExpansion.__init__

    def spoiled(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.G = self.G * (1 + 1e-6)

    monkeypatch.setattr(modal_expansion.ModalExpansion, "__init__", spoiled)
    system = _chain()
    assert modal_expansion.cached_expansion(system, [1], [3]) is None
    H = receptance(system, OMEGA, "y_i", "y_o")
    assert _pointwise(H, _dense(system, OMEGA, ["y_i"], ["y_o"])) < RTOL


def test_long_grids_in_blocks_equal_one_block(monkeypatch):
    system = _chain()
    omega = 2 * np.pi * np.linspace(0.0, 300.0, 3 * modal_expansion.ModalExpansion.BLOCK + 17)
    H = receptance(system, omega, ["y_i", "x_o"], ["y_o", "x_o", "y_i"])
    monkeypatch.setattr(modal_expansion.ModalExpansion, "BLOCK", 10**9)
    H1 = receptance(_chain(), omega, ["y_i", "x_o"], ["y_o", "x_o", "y_i"])
    assert np.max(np.abs(H - H1)) <= 1e-14 * np.max(np.abs(H1))


# ----------------------------------------------------------------------------- frequency-dependent laws
BUSHING = {
    "type": "bushing",
    "material": "pu-shore-90a-typical",
    "temperature": "40 degC",
    "inner_radius": "70 mm",
    "thickness": "2 mm",
    "length": "38.63 mm",
}


def _config_system(support):
    raw, _ = read_config("paper")
    raw = copy.deepcopy(raw)
    raw["support"] = support
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return machine_from_dict(raw).system()


def _table_system():
    f_t = np.array([0.0, 50.0, 120.0, 400.0])
    k_t = np.array([5.0e7, 5.5e7 * (1 + 0.1j), 6.5e7 * (1 + 0.15j), 8e7 * (1 + 0.2j)])
    values = np.zeros((4, 2, 2), dtype=complex)
    values[:, 0, 0] = values[:, 1, 1] = k_t
    links = [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
        Link("support", "o", None, Coefficient2x2.table(f_t, values)),
    ]
    return System({"i": 140.0, "o": 115.0}, links)


FREQUENCY_DEPENDENT = {
    "fractional Zener bushing": lambda: _config_system(BUSHING),
    "DMA table shear pad": lambda: _config_system(
        {
            "type": "shear-pad",
            "material": "pu-shore-90a-dma-typical",
            "thickness": "2 mm",
            "area": "5408 mm^2",
        }
    ),
    "compression pad": lambda: _config_system(
        {"type": "compression-pad", "material": "pu-shore-90a-typical", "thickness": "2 mm", "width": "73.54 mm"}
    ),
    "tabulated K(f)": _table_system,
}


@pytest.mark.parametrize("name", sorted(FREQUENCY_DEPENDENT))
def test_frequency_dependent_direct_solve_equals_the_dense_solve(name):
    system = FREQUENCY_DEPENDENT[name]()
    assert not system.is_constant
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a DMA table warns outside its frequency range
        H = receptance(system, OMEGA, DOFS, DOFS)
        ref = _dense(system, OMEGA, DOFS, DOFS)
    assert _pointwise(H, ref) < RTOL
    # the second call on the same grid reads the cached link values: the same numbers
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = receptance(system, OMEGA, "y_i", "y_o")[:, 0, 0]
    assert np.array_equal(again, H[:, 3, 1])


def test_the_grid_cache_is_keyed_by_the_values_not_the_size():
    system = _config_system(BUSHING)
    w1 = 2 * np.pi * np.linspace(0.0, 200.0, 2000)
    w2 = 2 * np.pi * np.linspace(10.0, 300.0, 2000)
    receptance(system, w1, "y_i", "y_o")
    H2 = receptance(system, w2, "y_i", "y_o")
    assert _pointwise(H2, _dense(system, w2, ["y_i"], ["y_o"])) < RTOL
    # a changed array (same object, other values) is not mistaken for the cached grid
    w1[:] = w2
    H3 = receptance(system, w1, "y_i", "y_o")
    assert np.array_equal(H3, H2)


def test_long_frequency_dependent_grids_go_in_blocks(monkeypatch):
    monkeypatch.setattr(direct_frf, "CACHE_POINTS", (64, 1000))
    monkeypatch.setattr(direct_frf, "BLOCK", 777)
    system = _config_system(BUSHING)
    omega = 2 * np.pi * np.linspace(0.0, 300.0, 5001)
    H = receptance(system, omega, ["y_i", "x_i"], ["y_o", "x_o"])
    assert "frf-direction-entries" not in system.cache  # too long to keep
    assert _pointwise(H, _dense(system, omega, ["y_i", "x_i"], ["y_o", "x_o"])) < RTOL


def test_transmissibility_of_a_frequency_dependent_layer_is_k_times_receptance():
    system = _config_system(BUSHING)
    f = np.linspace(1.0, 300.0, 400)
    T = rbh.frf(system, "y_i", "y", f, kind="transmissibility").H[:, 0, 0]
    w = 2 * np.pi * f
    Hoo = _dense(system, w, ["y_i"], ["y_o"])[:, 0, 0]
    ks = system.link("support").stiffness(w)[:, 1, 1]
    assert np.max(np.abs(T - ks * Hoo) / np.abs(ks * Hoo)) < RTOL


def test_kept_grids_are_evaluated_in_blocks_and_joined(monkeypatch):
    monkeypatch.setattr(direct_frf, "BLOCK", 300)
    system = _config_system(BUSHING)
    f = np.linspace(1.0, 300.0, 2000)
    w = 2 * np.pi * f
    H = receptance(system, w, ["y_i"], ["y_o", "y_i"])
    assert "frf-direction-entries" in system.cache  # kept, though evaluated in 7 blocks
    assert _pointwise(H, _dense(system, w, ["y_i"], ["y_o", "y_i"])) < RTOL
    T = rbh.frf(system, "y_i", "y", f, kind="transmissibility").H[:, 0, 0]
    ks = system.link("support").stiffness(w)[:, 1, 1]
    assert np.max(np.abs(T - ks * H[:, 0, 0]) / np.abs(ks * H[:, 0, 0])) < RTOL


def test_a_non_finite_model_is_not_expanded():
    system = _chain(cs=np.inf)
    assert modal_expansion.cached_expansion(system, [1], [3]) is None


@pytest.mark.parametrize(
    ("system", "field", "expected"),
    [
        (_chain(cs=np.inf), "support", "a value giving a finite support damping"),
        (_chain(kb=np.inf), "bearing", "a value giving a finite bearing stiffness"),
        # finite entries whose ratio overflows: (c/m)^2 = 1e622 (the quartic's closed form raised OverflowError)
        (_chain(cs=1e308, mo=1e-3), "support", "would overflow floating point"),
        (_chain(cs=1e3, mo=1e-300), "masses.m_o", "would overflow floating point"),
        (_chain(cb=0.0, cs=0.0, ks=1e300, mo=1e-300), "masses.m_o", "would overflow floating point"),  # undamped
        (_chain(K_complex=True, ks=1e200, mo=1e-200), "masses.m_o", "would overflow floating point"),  # hysteretic
    ],
)
def test_a_model_that_overflows_is_refused_naming_the_field_never_nan(system, field, expected):
    """A system built by hand that floating point cannot carry: one InputError, not a NaN or a traceback."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no RuntimeWarning of numpy on the way
        with pytest.raises(rbh.InputError, match=expected) as exc:
            receptance(system, OMEGA[:50], "y_i", "y_o")
        assert exc.value.field == field
        with pytest.raises(rbh.InputError, match=expected):
            rbh.frf(system, "y_i", "y_o", np.linspace(0.0, 200.0, 11))
        with pytest.raises(rbh.InputError, match=expected):
            rbh.modal(system)
