"""Fast evaluation of the frequency-dependent laws (issue 12 section 2): same values as before, grid-independent.

The reference functions below are the implementations rbh had before the
laws were rewritten for speed (kept verbatim in substance, standalone), so
the new code is checked against an independent evaluation to 1e-12 relative.
The rectangle's end series is also checked against a much longer series
(its stated truncation bound) and for independence of the evaluation grid.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from rbh.materials import load_material
from rbh.material_laws import FractionalZener, TabulatedMaterial
from rbh.support.bushing import end_factor, thin_layer_bush_stiffness
from rbh.support.compression_pad import _h, pressure_rectangle, rectangle_series_bound
from rbh.temperature_shift import NoShift

RTOL = 1e-12


# --------------------------------------------------------------------------- the previous implementations
def _ref_tanh(z):
    z = np.asarray(z, dtype=complex)
    out = np.tanh(np.where(np.abs(z.real) > 20, 0, z))
    big = np.abs(z.real) > 20
    out[big] = np.sign(z.real[big])
    return out


def _ref_h(z):
    z = np.asarray(z, dtype=complex)
    out = np.empty(z.shape, dtype=complex)
    small = np.abs(z) < 0.05
    zs = z[small] ** 2
    out[small] = 1 - 2 * zs / 5 + 17 * zs**2 / 105 - 62 * zs**3 / 945
    zl = z[~small]
    out[~small] = 3 * (1 - _ref_tanh(zl) / zl) / zl**2
    return out


def _ref_rectangle_one(G, Kc, a, b, t, n_terms=None):
    """The series of one frequency, with the old length rule applied to that frequency alone."""
    a, b = min(a, b), max(a, b)
    beta2 = 12 * G * Kc / t**2
    beta = np.sqrt(beta2)
    strip = a**2 / 12 * _ref_h(np.array([beta * a / 2]))[0]
    if n_terms is None:
        n_terms = int(min(20000, 64 + 4 * math.ceil(abs(beta) * a / math.pi)))
    m = 2 * np.arange(n_terms) + 1.0
    gam = np.sqrt(beta2 + (m * math.pi / a) ** 2)
    ends = np.sum(8 / (m * math.pi) ** 2 * 2 * _ref_tanh(gam * b / 2) / (gam**3 * b))
    return 12 * G / t**2 * (strip - ends), strip - ends


def _ref_zener(E_0, E_inf, tau, alpha, w):
    x = (np.abs(w) * tau) ** alpha * np.exp(0.5j * np.pi * alpha)
    return (E_0 + E_inf * x) / (1.0 + x)


def _ref_table(f_t, E_t, eta_t, w):
    f = np.abs(w) / (2 * np.pi)
    logf = np.log10(np.clip(f, f_t[0], f_t[-1]))
    lf = np.log10(f_t)
    E = 10.0 ** np.interp(logf, lf, np.log10(E_t))
    eta = np.interp(logf, lf, eta_t)
    return E * (1 + 1j * eta)


def _ref_bush(G, Kc, a, t, L):
    R = a + t / 2
    mu2 = 1 / R**2 + 12 * G * Kc / t**2
    y = np.sqrt(mu2) * L / 2
    ends = y**2 * _ref_h(y) / 3
    return np.pi * R * L * ((1 - 2 * G * Kc / 3) * 12 * G / (t**3 * mu2) * ends + 3 * G / t)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


OMEGA = 2 * np.pi * np.concatenate([[0.0], np.geomspace(1e-3, 1e6, 700), np.linspace(0, 400, 301)])


# --------------------------------------------------------------------------- material laws
@pytest.mark.parametrize("alpha", [0.23, 0.5, 1.0])
def test_fractional_zener_matches_the_previous_evaluation(alpha):
    m = FractionalZener(E_0=4e7, E_inf=9e8, tau=3e-6, alpha=alpha, nu=0.49)
    assert _rel(m.youngs(OMEGA), _ref_zener(4e7, 9e8, 3e-6, alpha, OMEGA)) < RTOL
    # closed forms: E_0 at rest, E* at omega tau = 1 is (E_0 + E_inf x) / (1 + x), x = i^alpha
    x = np.exp(0.5j * np.pi * alpha)
    assert m.youngs(0.0)[0] == pytest.approx(4e7, rel=1e-15)
    assert abs(m.youngs(1 / 3e-6)[0] - (4e7 + 9e8 * x) / (1 + x)) < 1e-13 * 9e8


def test_shipped_zener_with_a_wlf_shift_matches_the_previous_evaluation():
    m = load_material("pu-shore-90a-typical").at_temperature(313.15)
    w = OMEGA * 10.0 ** m.log10_shift()
    assert _rel(m.youngs(OMEGA), _ref_zener(m.E_0, m.E_inf, m.tau, m.alpha, w)) < RTOL


def test_table_matches_the_previous_interpolation():
    f_t = np.array([0.1, 1.0, 10.0, 100.0, 1000.0])
    E_t = np.array([3e7, 4e7, 6e7, 9e7, 1.5e8])
    eta_t = np.array([0.05, 0.08, 0.12, 0.18, 0.2])
    m = TabulatedMaterial(f_hz=f_t, storage_modulus=E_t, loss_factor=eta_t, nu=0.49, shift=NoShift())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # outside the table: end values held (and warned about)
        got = m.youngs(OMEGA)
    assert _rel(got, _ref_table(f_t, E_t, eta_t, OMEGA)) < RTOL
    # at a table point the value is the table's
    assert m.youngs(2 * np.pi * 10.0)[0] == pytest.approx(6e7 * (1 + 0.12j), rel=1e-13)


# --------------------------------------------------------------------------- layer laws
def test_h_matches_the_previous_evaluation_on_both_sides_of_its_series_switch():
    r = np.concatenate([np.geomspace(1e-6, 0.049, 50), np.geomspace(0.051, 300, 200)])
    z = r * np.exp(1j * np.linspace(0, 0.7, r.size))
    assert _rel(_h(z), _ref_h(z)) < RTOL
    # h(z) -> 1 - 2 z^2 / 5 for small z
    assert abs(_h(np.array([1e-4]))[0] - (1 - 2e-8 / 5)) < 1e-15


def _moduli_grid(n=400):
    m = load_material("pu-shore-90a-typical").at_temperature(313.15)
    return m.moduli(2 * np.pi * np.linspace(0, 2000, n))


def test_bushing_matches_the_previous_evaluation():
    md = _moduli_grid()
    for a, t, L in [(0.07, 0.002, 0.03863), (0.02, 0.004, 0.01), (0.05, 0.001, 0.2)]:
        ref = _ref_bush(md.G, md.bulk_compliance, a, t, L)
        assert _rel(thin_layer_bush_stiffness(md.G, md.bulk_compliance, a, t, L), ref) < RTOL
    assert np.all(np.isfinite(end_factor(md.G, md.bulk_compliance, 0.07, 0.002, 0.03863)))


@pytest.mark.parametrize("a, b, t", [(0.05, 0.05, 0.002), (0.03, 0.12, 0.003), (0.2, 0.2, 0.001), (0.01, 0.5, 0.004)])
def test_rectangle_matches_the_previous_series_at_each_frequency_and_is_grid_independent(a, b, t):
    md = _moduli_grid(120)
    G, Kc = md.G, md.bulk_compliance
    ref = np.array([_ref_rectangle_one(G[i], Kc[i], a, b, t)[0] for i in range(G.size)])
    together = pressure_rectangle(G, Kc, a, b, t)
    assert _rel(together, ref) < RTOL
    # a frequency's value does not depend on which others it is evaluated with
    for sl in (slice(0, 1), slice(7, 8), slice(119, 120), slice(30, 90, 7)):
        part = pressure_rectangle(G[sl], Kc[sl], a, b, t)
        assert _rel(part, together[sl]) < 1e-14


def test_rectangle_series_truncation_is_within_its_stated_bound():
    # a grid that spans several series lengths (|beta| a from ~0 to ~ 60 pi)
    a, b, t = 0.05, 0.07, 0.002
    G = np.geomspace(1e5, 3e8, 40) * (1 + 0.2j)
    Kc = np.full(G.size, 1 / 2.5e9 + 0j)
    got = pressure_rectangle(G, Kc, a, b, t)
    beta = np.abs(np.sqrt(12 * G * Kc / t**2))
    n = np.minimum(20000, 64 + 4 * np.ceil(beta * a / math.pi))
    assert len(np.unique(n)) > 3
    bound = rectangle_series_bound(a, b, n)
    for i in range(G.size):
        long, bracket = _ref_rectangle_one(G[i], Kc[i], a, b, t, n_terms=40 * int(n[i]))
        err = abs(got[i] - long) / abs(12 * G[i] / t**2)  # in units of the bracket, m^2
        assert err <= bound[i] * 1.01 + 1e-16 * abs(bracket)
    # the bound is not vacuous: at N = 64 it is below 1e-8 of the square's bracket (0.0351 a^2)
    assert rectangle_series_bound(a, a, 64) < 1e-8 * 0.0351 * a**2


def test_tanh_matches_numpy_on_and_off_its_fast_path():
    from rbh.support.compression_pad import _tanh

    r = np.geomspace(1e-6, 800, 3000)
    # phases up to 1.2 rad (the layers' arguments, square roots of moduli ratios, stay below ~0.2); near the
    # imaginary axis tanh itself is ill-conditioned (~eps |z|) and any two evaluations differ by that
    for phase in (0.0, 0.4, 0.8, 1.2):
        z = r * np.exp(1j * phase)
        big = np.abs(z.real) > 20
        ref = np.where(big, 1.0 + 0j, np.tanh(np.where(big, 0, z)))
        fast = z[np.abs(z) >= 0.5]  # one call on the fast path only
        assert _rel(_tanh(fast), ref[np.abs(z) >= 0.5]) < 1e-14
        assert _rel(_tanh(z), ref) < 1e-14
    assert _rel(_tanh(-z), -ref) < 1e-14  # Re z < 0: the general path


def test_table_cache_is_left_out_of_pickles():
    import pickle

    m = load_material("pu-shore-90a-dma-typical")
    before = pickle.dumps(m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e = m.youngs(2 * np.pi * np.array([1.0, 10.0]))
    assert pickle.dumps(m) == before
    back = pickle.loads(before)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.array_equal(back.youngs(2 * np.pi * np.array([1.0, 10.0])), e)


def test_rectangle_refuses_non_finite_moduli_and_takes_empty_grids():
    from rbh.errors import InputError

    with pytest.raises(InputError):
        pressure_rectangle(np.array([np.nan + 0j, 2e7]), 4e-10, 0.05, 0.05, 0.002)
    assert pressure_rectangle(np.array([], dtype=complex), np.array([], dtype=complex), 0.05, 0.05, 0.002).size == 0
