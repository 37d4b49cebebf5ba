"""Frequency-dependent layers on a new system (issue 12 section 2): the link values once per frequency.

The direct solve of an x/y-decoupled model now evaluates each coefficient's
diagonal only (:meth:`rbh.system.Coefficient2x2.diagonal_values`; an
isotropic layer's law once for both directions), assembles a direction's
entries of D only when a DOF of it is asked for, and the bushing's
thin-layer law runs in fewer passes (a real-arithmetic square root, one
complex division for its end factor).  Checked here against independent
evaluations: the full 2x2 coefficient, numpy's complex functions, the
previous bushing formula, and a batched LU solve of the assembled D(omega),
on grids from 0 Hz to high frequency.
"""

from __future__ import annotations

import copy
import pickle
import warnings

import numpy as np
import pytest

import rbh
from rbh.analysis import direct_frf
from rbh.analysis.frf import receptance
from rbh.config import machine_from_dict, read_config
from rbh.support.bushing import _ends, _sqrt_right, end_factor, thin_layer_bush_stiffness
from rbh.system import Coefficient2x2, Link, System

from test_law_speed import _ref_bush, _ref_h, _ref_tanh

RTOL = 1e-12

#: 0 Hz, a log grid to 1e6 rad/s and the usual 0-400 Hz grid
OMEGA = 2 * np.pi * np.concatenate([[0.0], np.geomspace(1e-3, 1.6e5, 500), np.linspace(0.0, 400.0, 1501)])

SUPPORTS = {
    "Zener bushing": {
        "type": "bushing",
        "material": "pu-shore-90a-typical",
        "temperature": "40 degC",
        "inner_radius": "70 mm",
        "thickness": "2 mm",
        "length": "38.63 mm",
    },
    "long Zener bushing": {
        "type": "bushing",
        "material": "pu-shore-70a-typical",
        "inner_radius": "40 mm",
        "thickness": "3 mm",
        "length": "60 mm",
        "law": "long",
    },
    "DMA-table shear pad": {
        "type": "shear-pad",
        "material": "pu-shore-90a-dma-typical",
        "thickness": "2 mm",
        "area": "5408 mm^2",
    },
    "Zener shear pad": {
        "type": "shear-pad",
        "material": "pu-shore-90a-typical",
        "thickness": "2 mm",
        "area": "5408 mm^2",
    },
    "compression pad (x != y)": {
        "type": "compression-pad",
        "material": "pu-shore-90a-typical",
        "thickness": "2 mm",
        "width": "60 mm",
        "length": "90 mm",
    },
}


def _config_system(support):
    raw, _ = read_config("paper")
    raw = copy.deepcopy(raw)
    raw["support"] = support
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return machine_from_dict(raw).system()


def _table_system(anisotropic=False, coupled=False):
    f_t = np.array([0.0, 50.0, 120.0, 400.0])
    k_t = np.array([5.0e7, 5.5e7 * (1 + 0.1j), 6.5e7 * (1 + 0.15j), 8e7 * (1 + 0.2j)])
    values = np.zeros((4, 2, 2), dtype=complex)
    values[:, 0, 0] = k_t
    values[:, 1, 1] = k_t * (1.3 if anisotropic else 1.0)
    if coupled:
        values[:, 0, 1] = values[:, 1, 0] = 0.1 * k_t
    links = [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8, 1.2e8), Coefficient2x2.diagonal(4926.0)),
        Link("support", "o", None, Coefficient2x2.table(f_t, values)),
    ]
    return System({"i": 140.0, "o": 115.0}, links)


SYSTEMS = {name: (lambda s=s: _config_system(s)) for name, s in SUPPORTS.items()}
SYSTEMS["tabulated K(f)"] = _table_system
SYSTEMS["tabulated K(f), k_x != k_y"] = lambda: _table_system(anisotropic=True)
SYSTEMS["tabulated K(f), x-y coupled"] = lambda: _table_system(coupled=True)
SYSTEMS["tabulated K(f) scaled + a constant"] = lambda: System(
    {"i": 140.0, "o": 115.0},
    [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
        Link(
            "support",
            "o",
            None,
            _table_system().links[1].stiffness.scaled(0.8) + Coefficient2x2.diagonal(1e7, 2e7),
            Coefficient2x2.diagonal(300.0),
        ),
    ],
)


def _quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the DMA table is held outside its frequency range
        return fn(*args, **kw)


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.abs(b)))


def _dense(system, omega, inputs, outputs):
    """Batched LU solve of the assembled D(omega): the route that knows nothing of the x/y split."""
    D = _quiet(system.dynamic_stiffness, omega)
    return direct_frf.dense_direct(D, [system.index(d) for d in inputs], [system.index(d) for d in outputs])


def _pointwise(H, ref):
    scale = np.max(np.abs(ref), axis=(1, 2))
    assert np.all(scale > 0)
    return float(np.max(np.max(np.abs(H - ref), axis=(1, 2)) / scale))


# --------------------------------------------------------------------------- link values
@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_diagonal_values_are_the_full_coefficient_s_diagonal(name):
    system = SYSTEMS[name]()
    for link in system.links:
        for coef in (link.stiffness, link.damping):
            full = _quiet(coef, OMEGA)
            got = _quiet(coef.diagonal_values, OMEGA)
            if np.any(full[:, 0, 1]) or np.any(full[:, 1, 0]):
                assert got is None
                continue
            for axis in (0, 1):
                ref = full[:, axis, axis]
                value = np.broadcast_to(got[axis], ref.shape)
                scale = np.maximum(np.abs(ref), 1e-300)
                assert np.max(np.abs(value - ref) / scale) <= RTOL, (link.name, axis)


def test_an_isotropic_layer_evaluates_its_law_once_for_both_directions():
    system = SYSTEMS["Zener bushing"]()
    kx, ky = system.link("support").stiffness.diagonal_values(OMEGA)
    assert kx is ky
    kx, ky = _table_system(anisotropic=True).links[1].stiffness.diagonal_values(OMEGA)
    assert kx is not ky and not np.array_equal(kx, ky)


def test_a_table_s_derived_diagonal_kind_is_left_out_of_pickles():
    coef = _table_system().links[1].stiffness
    before = pickle.dumps(coef)
    coef.diagonal_values(OMEGA)
    assert pickle.dumps(coef) == before


# --------------------------------------------------------------------------- the direct solve
@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_one_pair_on_a_new_system_equals_the_dense_solve(name):
    system = SYSTEMS[name]()
    assert not system.is_constant
    for inp, out in (("y_i", "y_o"), ("x_o", "x_i"), ("y_o", "y_o"), ("x_i", "y_o")):
        H = _quiet(receptance, System(system.masses, system.links), OMEGA, inp, out)
        ref = _dense(system, OMEGA, [inp], [out])
        if inp[0] != out[0] and not np.any(ref):  # x and y decoupled: no response across
            assert not np.any(H)
            continue
        assert _pointwise(H, ref) < RTOL, (inp, out)
    every = ["x_i", "y_i", "x_o", "y_o"]
    H = _quiet(receptance, system, OMEGA, every, every)
    assert _pointwise(H, _dense(system, OMEGA, every, every)) < RTOL


def test_a_pair_in_one_direction_assembles_that_direction_only(monkeypatch):
    monkeypatch.setenv("RBH_COMPILED", "0")  # the numpy path's entries (the compiled kernel assembles none)
    system = SYSTEMS["Zener bushing"]()
    layer = system.link("support").stiffness._function.layer
    calls = []
    law = type(layer).diagonal_stiffness
    monkeypatch.setattr(type(layer), "diagonal_stiffness", lambda self, w: calls.append(w.size) or law(self, w))
    receptance(system, OMEGA[:2000], "y_i", "y_o")
    assert calls == [2000]
    kept = system.cache["frf-direction-entries"][1]
    # the two-node solve made (and keeps) D's y entries only, from the layer's values: no _Entries at all
    assert kept._entries is None
    assert [sorted(memo) for _, _, _, memo in kept.parts] == [[1]]
    # the transmissibility in x then assembles x from the kept link values (the law is not evaluated again)
    f = OMEGA[:2000] / (2 * np.pi)
    T = rbh.frf(system, "x_i", "x", f, kind="transmissibility").H[:, 0, 0]
    assert calls == [2000]
    ent = kept._entries
    assert ent._done[0] is not None
    w = OMEGA[:2000]
    Hoo = _dense(system, w, ["x_i"], ["x_o"])[:, 0, 0]
    ks = system.link("support").stiffness(w)[:, 0, 0]
    assert _rel(T[1:], (ks * Hoo)[1:]) < 1e-10


@pytest.mark.parametrize("name", ["Zener bushing", "tabulated K(f), k_x != k_y"])
def test_long_grids_in_blocks_equal_the_dense_solve(monkeypatch, name):
    monkeypatch.setattr(direct_frf, "BLOCK", 700)
    system = SYSTEMS[name]()
    H = _quiet(receptance, system, OMEGA, "y_i", "y_o")  # kept: link values joined over blocks
    assert "frf-direction-entries" in system.cache
    assert _pointwise(H, _dense(system, OMEGA, ["y_i"], ["y_o"])) < RTOL
    monkeypatch.setattr(direct_frf, "CACHE_POINTS", (64, 1000))
    fresh = System(system.masses, system.links)
    H2 = _quiet(receptance, fresh, OMEGA, ["y_i", "x_i"], ["y_o", "x_o"])  # not kept: block by block
    assert "frf-direction-entries" not in fresh.cache
    assert _pointwise(H2, _dense(system, OMEGA, ["y_i", "x_i"], ["y_o", "x_o"])) < RTOL


def test_an_undamped_resonance_on_the_grid_is_inf_not_nan():
    # a real table (no loss) and no damping: D is singular at the resonances of each direction
    f_t = np.array([0.0, 1000.0])
    values = np.zeros((2, 2, 2))
    values[:, 0, 0] = values[:, 1, 1] = 4.0e6
    system = System({"o": 1.0}, [Link("support", "o", None, Coefficient2x2.table(f_t, values))])
    w = np.array([0.0, 1000.0, 2000.0, 3000.0])  # omega^2 m = k at 2000 rad/s
    H = receptance(system, w, "y_o", "y_o")[:, 0, 0]
    assert np.isinf(H[2]) and np.all(np.isfinite(H[[0, 1, 3]]))
    assert abs(H[0] - 1 / 4.0e6) < 1e-22


# --------------------------------------------------------------------------- the bushing's law
def test_real_arithmetic_square_root_equals_numpy_s_and_falls_back():
    r = np.geomspace(1e-3, 1e9, 2000)
    for phase in (0.0, 0.3, 1.0, 1.5):
        z = r * np.exp(1j * phase)
        assert _rel(_sqrt_right(z), np.sqrt(z)) < 1e-15
    z = np.array([-1.0 + 1e-3j, 4.0 + 0j, 1e200 + 1j])  # Re z < 0 and |z|^2 beyond range: numpy's
    assert np.array_equal(_sqrt_right(z), np.sqrt(z))


def test_end_factor_equals_the_previous_evaluation_from_tiny_to_large_arguments():
    r = np.geomspace(1e-6, 800, 3000)
    for phase in (0.0, 0.2, 0.6, 1.0):
        y = r * np.exp(1j * phase)
        ref = y * y * _ref_h(y) / 3
        assert _rel(_ends(y), ref) < RTOL
        big = y[r >= 0.5]  # the fast path alone
        assert _rel(_ends(big), 1 - _ref_tanh(big) / big) < RTOL


def test_thin_layer_bushing_equals_the_previous_formula_from_0_hz_to_high_frequency():
    for name, T in (("pu-shore-90a-typical", 313.15), ("pu-shore-70a-typical", None), ("pu-paper", None)):
        m = rbh.materials.load_material(name)
        m = m.at_temperature(T) if T else m
        md = _quiet(m.moduli, OMEGA)
        for a, t, L in [(0.07, 0.002, 0.03863), (0.02, 0.004, 0.01), (0.05, 0.001, 0.2), (0.03, 0.0005, 0.003)]:
            ref = _ref_bush(md.G, md.bulk_compliance, a, t, L)
            assert _rel(thin_layer_bush_stiffness(md.G, md.bulk_compliance, a, t, L), ref) < RTOL, (name, a, t, L)
            # end_factor (its own mu) and the stiffness agree on the fraction of the long-bush pressure kept
            assert np.all(np.isfinite(end_factor(md.G, md.bulk_compliance, a, t, L)))


# --------------------------------------------------------------------------- the compiled law kernel
ZENER_NU = {"law": "fractional-zener", "E_0": "40 MPa", "E_inf": "2 GPa", "tau": "1e-9 s", "alpha": 0.3, "nu": 0.49}

COMPILED = {
    "Zener bushing (bulk modulus, WLF shift)": SUPPORTS["Zener bushing"],
    "Zener bushing (nu)": {**SUPPORTS["Zener bushing"], "material": ZENER_NU, "temperature": None},
    "Zener bushing (nu = 0.5)": {
        **SUPPORTS["Zener bushing"],
        "material": {**ZENER_NU, "nu": 0.5, "alpha": 1.0},
        "temperature": None,
        "length": "150 mm",  # incompressible: mu = 1/R, and |mu L / 2| >= 1/2 needs L >= R
    },
    "Zener shear pad (bulk modulus)": SUPPORTS["Zener shear pad"],
    "Zener shear pad (nu)": {**SUPPORTS["Zener shear pad"], "material": ZENER_NU},
}


def _both_paths(monkeypatch, system, omega, inputs, outputs):
    """(numpy, compiled) receptances, each on a new System of the same links."""
    out = []
    for mode in ("0", "1"):
        monkeypatch.setenv("RBH_COMPILED", mode)
        out.append(_quiet(receptance, System(system.masses, system.links), omega, inputs, outputs))
    return out


@pytest.mark.parametrize("name", sorted(COMPILED))
def test_the_compiled_law_kernel_equals_the_numpy_path_and_the_dense_solve(monkeypatch, name):
    pytest.importorskip("numba")
    from rbh.analysis import compiled

    support = {k: v for k, v in COMPILED[name].items() if v is not None}
    system = _config_system(support)
    monkeypatch.setenv("RBH_COMPILED", "1")
    assert compiled.law_kernels(0) is not None, compiled.load_error()
    every = ["x_i", "y_i", "x_o", "y_o"]
    ref, got = _both_paths(monkeypatch, system, OMEGA, every, every)
    assert not np.array_equal(got, ref)  # the compiled kernel ran (round-off differs from the numpy passes)
    assert _pointwise(got, ref) < RTOL
    assert _pointwise(got, _dense(system, OMEGA, every, every)) < RTOL
    ref, got = _both_paths(monkeypatch, system, OMEGA, "y_i", "y_o")
    assert _pointwise(got, ref) < RTOL


def test_the_compiled_kernel_leaves_arguments_outside_its_formulas_to_numpy(monkeypatch):
    pytest.importorskip("numba")
    # a bushing so short and soft that |mu L / 2| < 1/2 at low frequency: the end factor's series (numpy)
    support = {**SUPPORTS["Zener bushing"], "length": "1 mm", "thickness": "0.5 mm"}
    system = _config_system(support)
    ref, got = _both_paths(monkeypatch, system, OMEGA, "y_i", "y_o")
    assert np.array_equal(got, ref)


def test_the_compiled_kernel_is_not_used_for_a_one_design_command_by_default(monkeypatch):
    monkeypatch.delenv("RBH_COMPILED", raising=False)
    from rbh.analysis import compiled

    assert compiled.law_kernels(direct_frf.COMPILED_WORK * 200_000) is None


def test_the_compiled_kernel_keeps_the_grid_s_link_values_and_repeats_its_bits(monkeypatch):
    pytest.importorskip("numba")
    monkeypatch.setenv("RBH_COMPILED", "1")
    system = SYSTEMS["Zener bushing"]()
    w = OMEGA[1:2001]
    H1 = receptance(system, w, "y_i", "y_o")
    assert "frf-direction-entries" in system.cache  # kept as on the numpy path
    assert np.array_equal(receptance(system, w, ["y_i"], ["y_o", "y_i"])[:, :1], H1)
    # the transmissibility reads the kept layer values: k* H, checked against the dense solve
    T = rbh.frf(system, "y_i", "y", w / (2 * np.pi), kind="transmissibility").H[:, 0, 0]
    Hoo = _dense(system, w, ["y_i"], ["y_o"])[:, 0, 0]
    ks = system.link("support").stiffness(w)[:, 1, 1]
    assert _rel(T, ks * Hoo) < 1e-10


def _material(name):
    if name == "nu-zener":
        from rbh.material_laws import FractionalZener

        return FractionalZener(40e6, 2e9, 1e-9, 0.3, nu=0.49)
    m = rbh.materials.load_material(name)
    return m.at_temperature(313.15) if name == "pu-shore-90a-typical" else m


@pytest.mark.parametrize(
    "name", ["pu-shore-90a-typical", "pu-shore-90a-dma-typical", "pu-shore-70a-typical", "pu-paper", "nu-zener"]
)
def test_shear_modulus_alone_equals_moduli_g_times_the_scale(name):
    from rbh.material_laws import FractionalZener

    m = _material(name)
    # the fractional Zener law's own closed form (no cancellation) against E* - E_inf + ... and 3 K E / (9 K - E),
    # which lose up to ~6 bits at low frequency (E_inf / E_0 ~ 60): the closed form is checked against mpmath
    # below; the others are the same formula with the scale folded in
    tol = 2e-13 if isinstance(m, FractionalZener) else 1e-15
    for scale in (1.0, 5408e-6 / 0.002):
        ref = _quiet(m.moduli, OMEGA).G * scale
        assert _rel(_quiet(m.shear_modulus, OMEGA, scale), ref) < tol


def _mp_shear_modulus(m, omega):
    """G* of a fractional Zener material at 40 digits: E* = E_inf - (E_inf - E_0) / (1 + (i omega tau a_T)^alpha)."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(40):
        tau = mpmath.mpf(m.tau) * mpmath.mpf(10) ** mpmath.mpf(m.log10_shift())
        out = []
        for w in omega:
            x = (1j * mpmath.mpf(float(w)) * tau) ** mpmath.mpf(m.alpha) if w else mpmath.mpc(0)
            E = m.E_inf - (mpmath.mpf(m.E_inf) - m.E_0) / (1 + x)
            if m.nu is not None:
                G = E / (2 * (1 + mpmath.mpf(m.nu)))
            else:
                K = mpmath.mpf(m.bulk_modulus)
                G = 3 * K * E / (9 * K - E)
            out.append(complex(G))
    return np.array(out)


@pytest.mark.parametrize("name", ["pu-shore-90a-typical", "pu-shore-70a-typical", "nu-zener"])
def test_the_fractional_zener_shear_modulus_equals_mpmath_from_rest_to_the_glassy_plateau(name):
    m = _material(name)
    w = 2 * np.pi * np.concatenate([[0.0], np.geomspace(1e-6, 1e14, 300)])
    ref = _mp_shear_modulus(m, w)
    got = m.shear_modulus(w)
    assert got[0].imag == 0 and got[0].real == pytest.approx(ref[0].real, rel=1e-15)
    # a few ulp, real and imaginary parts each (r = (omega tau)^alpha by numpy's exp and log adds ~1 ulp)
    assert np.max(np.abs(got.real - ref.real) / np.abs(ref.real)) < 2e-15
    assert np.max(np.abs(got.imag - ref.imag)[1:] / np.abs(ref.imag)[1:]) < 4e-15


def test_the_fractional_zener_shear_modulus_beyond_r_squared_s_range_equals_mpmath():
    from rbh.material_laws import FractionalZener

    m = FractionalZener(40e6, 2e9, 1e-9, 1.0, nu=0.49)  # alpha = 1: r = omega tau reaches 1e291
    w = np.array([1e300, 1e200, 1e9, 1.0, 0.0])  # r^2 would overflow: the fractions in 1 / r above r = 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        G = m.shear_modulus(w)
    ref = _mp_shear_modulus(m, w)
    assert _rel(G, ref) < 2e-15
    assert np.all(np.isfinite(G)) and G[0] == pytest.approx(2e9 / (2 * 1.49), rel=1e-15)


def _mp_end_factor(y):
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(40):
        return np.array([complex(1 - mpmath.tanh(mpmath.mpc(v)) / mpmath.mpc(v)) for v in y])


def test_the_end_factor_from_mu_squared_equals_mpmath_and_leaves_other_arguments_to_the_series():
    from rbh.support.bushing import _end_factor_of_mu2

    L = 0.04
    # |y| from 1/2 to 2000, arg(mu^2) from 0 to 89.9 deg either way (Im y up to Re y: tan q through its poles)
    r = np.geomspace(1.001 / L**2, (4000 / L) ** 2, 400)
    for phase in (0.0, 0.3, -0.9, 1.4, -1.5693):
        mu2 = r * np.exp(1j * phase)
        got = _end_factor_of_mu2(mu2, L)
        y = np.sqrt(mu2) * L / 2
        ref = _mp_end_factor(y)
        assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-13, phase
        assert _rel(got, _ends(y)) < 1e-13  # and the complex-exponential route
    assert _end_factor_of_mu2(np.array([0.9 / L**2 + 0j, 4.0 / L**2]), L) is None  # |y| < 1/2: the series
    assert _end_factor_of_mu2(np.array([-1.0 + 1e6j, 4.0 / L**2]), L) is None  # Re mu^2 <= 0
    assert _end_factor_of_mu2(np.array([1e160 + 1e160j]), L) is None  # |mu^2|^2 beyond the double range
    assert _end_factor_of_mu2(np.array([], dtype=complex), L) is None


@pytest.mark.parametrize("alpha", [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0, 0.3, 0.61])
def test_the_fractional_power_equals_mpmath_and_is_exact_at_rest(alpha):
    mpmath = pytest.importorskip("mpmath")
    from rbh.material_laws import _fractional_power

    x = np.concatenate([[0.0, 5e-324, 1e-300], np.geomspace(1e-200, 1e300, 1000)])
    got = _fractional_power(x.copy(), alpha)
    with mpmath.workdps(30):
        ref = np.array([float(mpmath.mpf(float(v)) ** mpmath.mpf(alpha)) for v in x])
    assert got[0] == 0.0 and np.all(got[1:] > 0)
    # alpha = j / 8 by square roots: a few ulp; else exp(alpha ln x): ~|alpha ln x| ulp (ln x up to 690)
    tol = 6e-16 if alpha * 8 == int(alpha * 8) else 1e-13
    assert np.max(np.abs(got - ref)[1:] / ref[1:]) < tol
    assert np.array_equal(_fractional_power(np.array([np.inf]), alpha), [np.inf])


@pytest.mark.parametrize("name", ["Zener bushing", "DMA-table shear pad", "tabulated K(f), k_x != k_y"])
def test_the_two_node_solve_repeats_its_bits_on_a_kept_grid_alone_or_with_other_entries(monkeypatch, name):
    monkeypatch.setenv("RBH_COMPILED", "0")
    monkeypatch.setattr(direct_frf, "BLOCK", 700)  # a kept grid of several blocks
    system = SYSTEMS[name]()
    w = OMEGA[:2001]
    H = _quiet(receptance, System(system.masses, system.links), w, "y_i", "y_o")
    assert np.array_equal(_quiet(receptance, system, w, "y_i", "y_o"), H)  # law evaluated
    assert np.array_equal(_quiet(receptance, system, w, "y_i", "y_o"), H)  # the kept values
    both = _quiet(receptance, system, w, ["x_i", "y_i"], ["y_o", "x_o", "y_i"])
    assert np.array_equal(both[:, :1, 1:], H)
    assert not np.any(both[:, 0, 0]) and not np.any(both[:, 1, 1])  # x and y decoupled
    assert _pointwise(both, _dense(system, w, ["x_i", "y_i"], ["y_o", "x_o", "y_i"])) < RTOL


def test_a_cross_pair_sees_an_x_y_coupling_that_starts_in_a_later_block(monkeypatch):
    monkeypatch.setattr(direct_frf, "BLOCK", 500)
    f_t = np.array([0.0, 300.0, 310.0, 400.0])  # off-diagonal terms only from 300 Hz on
    values = np.zeros((4, 2, 2), dtype=complex)
    values[:, 0, 0] = values[:, 1, 1] = 6e7 * (1 + 0.1j)
    values[2:, 0, 1] = values[2:, 1, 0] = 1e7
    links = [
        Link("bearing", "i", "o", Coefficient2x2.diagonal(1.0833e8), Coefficient2x2.diagonal(4926.0)),
        Link("support", "o", None, Coefficient2x2.table(f_t, values)),
    ]
    system = System({"i": 140.0, "o": 115.0}, links)
    w = 2 * np.pi * np.linspace(0.0, 400.0, 1501)
    H = receptance(system, w, "x_i", "y_o")
    ref = _dense(system, w, ["x_i"], ["y_o"])
    assert np.any(ref[w > 2 * np.pi * 310]) and not np.any(ref[w < 2 * np.pi * 300])
    assert np.max(np.abs(H - ref)) <= RTOL * np.max(np.abs(ref))
