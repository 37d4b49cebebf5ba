"""Physics at the edges (issue 15): undamped FRFs, passive systems, repeated low-frequency pairs.

Each test checks a physical fact against an independent reference (closed
form, a polynomial root finder in extended precision, the structure of the
equations), not the code's own earlier output.
"""

from __future__ import annotations

import json
import warnings

import mpmath as mp
import numpy as np
import pytest

from rbh.analysis.frf import frf, frequency_grid
from rbh.analysis.modal import modal
from rbh.config import load_machine
from rbh.errors import RbhWarning

from helpers import as_frequency_dependent, chain_receptance, two_mass

MI, MO, KB, KP = 140.0, 115.0, 1.0e8, 5.0e7


def _chain_roots(mi, mo, kb, cb, kp, cp):
    """Roots lambda of det(lambda^2 M + lambda C + K) of the 2-mass chain (one direction), 50 digits."""
    mp.mp.dps = 50
    kb, cb, kp, cp = (mp.mpf(repr(float(v))) for v in (kb, cb, kp, cp))
    coeffs = [
        mi * mo,
        mi * (cb + cp) + cb * mo,
        mi * (kb + kp) + cb * (cb + cp) + kb * mo - cb**2,
        cb * (kb + kp) + kb * (cb + cp) - 2 * cb * kb,
        kb * (kb + kp) - kb**2,
    ]
    return [complex(r) for r in mp.polyroots(coeffs, maxsteps=400, extraprec=400)]


def _undamped_f_hz():
    """The chain's two undamped natural frequencies (Hz), closed form of the 2x2 eigenproblem."""
    a, b, c = MI * MO, -(MI * (KB + KP) + MO * KB), KB * KP
    w2 = np.array([(-b - np.sqrt(b * b - 4 * a * c)) / (2 * a), (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)])
    return np.sqrt(w2) / (2 * np.pi)


# ----- 1. undamped FRF: real, unbounded peaks at the exact frequencies -----------------------------


def test_undamped_frf_is_real_and_matches_the_closed_form():
    s = two_mass(cb=0.0, cp=0.0)
    f = frequency_grid(0.0, 300.0, 0.1)
    res = frf(s, "y_i", ["y_i", "y_o"], f)
    assert np.all(res.H.imag == 0.0)  # a real undamped system has a real FRF, also at the resonances
    hii, hoi, _ = chain_receptance(2 * np.pi * f, MI, MO, KB, 0.0, KP, 0.0)
    np.testing.assert_allclose(res["y_i", "y_i"].real, hii.real, rtol=1e-8)
    np.testing.assert_allclose(res["y_o", "y_i"].real, hoi.real, rtol=1e-8)


@pytest.mark.parametrize("df", [0.1, 0.07, 0.03])
def test_undamped_peak_is_unbounded_at_the_exact_frequency_whatever_the_grid(df):
    s = two_mass(cb=0.0, cp=0.0)
    res = frf(s, "y_i", "y_o", frequency_grid(0.0, 300.0, df))
    peaks = res.peaks()
    exact = _undamped_f_hz()
    assert [p.f_hz for p in peaks] == pytest.approx(list(exact), rel=1e-12)
    assert all(p.unbounded and p.amplitude == np.inf for p in peaks)
    d = json.loads(res.to_json())
    assert [p["amplitude"] for p in d["peaks"]] == [None, None] and all(p["unbounded"] for p in d["peaks"])
    assert "unbounded" in res.summary()


def test_undamped_peak_only_where_the_mode_moves_input_and_output():
    # the x modes (same frequencies) do not show in a y/y FRF; the x/y cross FRF has no peak at all
    s = two_mass(cb=0.0, cp=0.0)
    res = frf(s, ["y_i", "x_i"], ["y_o", "x_o"], frequency_grid(0.0, 300.0, 0.1))
    assert len(res.peaks("y_o", "y_i")) == 2 and len(res.peaks("x_o", "x_i")) == 2
    assert res.peaks("x_o", "y_i") == [] and res.peaks("y_o", "x_i") == []
    for kind in ("mobility", "accelerance", "transmissibility"):
        out = "y" if kind == "transmissibility" else "y_o"
        peaks = frf(s, "y_i", out, frequency_grid(1.0, 300.0, 0.1), kind).peaks()
        assert [p.f_hz for p in peaks] == pytest.approx(list(_undamped_f_hz()), rel=1e-12), kind


def test_damped_peak_is_finite_and_unchanged():
    s = two_mass()
    p = frf(s, "y_i", "y_o", frequency_grid(0.0, 300.0, 0.1)).peaks()
    assert p and not any(q.unbounded for q in p) and all(np.isfinite(q.amplitude) for q in p)


# ----- 2. a passive system is never reported unstable ------------------------------------------


def _assert_passive_result(r):
    assert r.stable and not r.unstable
    assert all(m.zeta >= 0 for m in r.modes)
    assert all(rate >= 0 for rate in r.overdamped_rates)


@pytest.mark.parametrize("kp, cp", [(1e-8, 1e-3), (1e-4, 1e-2), (1e-4, 2.0), (1e-8, 0.0)])
def test_soft_support_is_stable_and_keeps_every_mode(kp, cp):
    s = two_mass(kp=kp, cp=cp, cb=4.0e3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RbhWarning)  # no "unstable" warning either
        r = modal(s)
    _assert_passive_result(r)
    roots = _chain_roots(MI, MO, KB, 4.0e3, kp, cp)
    exact = [z for z in roots if z.imag > 1e-30]
    decay = sorted(-z.real for z in roots if abs(z.imag) <= 1e-30)
    assert len(r.modes) == 2 * len(exact)  # x and y: no root is lost
    assert r.overdamped_rates == pytest.approx(sorted(decay * 2), rel=1e-6)
    for z in exact:
        got = [m for m in r.modes if abs(m.eigenvalue - z) <= 1e-6 * abs(z)]
        assert len(got) == 2, (z, [m.eigenvalue for m in r.modes])
        assert got[0].zeta == pytest.approx(-z.real / abs(z), rel=1e-6, abs=1e-12)


def test_soft_support_paper_case_is_stable():
    # the report of issue 15: `rbh modal paper --set support.area="1e-18 m^2"` said "UNSTABLE: divergence"
    m = load_machine("paper", {"support.area": "1e-18 m^2"})
    with warnings.catch_warnings():
        warnings.simplefilter("error", RbhWarning)
        r = modal(m.system())
    _assert_passive_result(r)
    assert len(r.modes) == 4 and "UNSTABLE" not in r.summary()
    # the rigid-body pair: both masses on the support alone, m_i + m_o on (k_pu, c_pu), x and y alike
    link = m.system().link("support")
    k, c = link.stiffness(np.array([0.0]))[0][0, 0].real, link.damping(np.array([0.0]))[0][0, 0].real
    zeta = c / (2 * np.sqrt(k * (m.system().masses["i"] + m.system().masses["o"])))
    low = [q for q in r.modes if q.f_n_hz < 1.0]
    assert len(low) == 2 and all(q.zeta == pytest.approx(zeta, rel=1e-6) for q in low)


def test_a_negative_stiffness_is_still_unstable():
    # the passivity argument must not hide a real divergence
    s = two_mass(kp=-1.0e6)
    with pytest.warns(RbhWarning, match="unstable"):
        r = modal(s)
    assert not r.stable and r.unstable[0].kind == "divergence"


# ----- 3. repeated pairs: pure x / pure y in a fixed order; zeta of an undamped mode is +0 -----------


@pytest.mark.parametrize("kp", [1e-4, 1.0, 5e7])
@pytest.mark.parametrize("frequency_dependent", [False, True])
def test_repeated_pairs_are_pure_x_then_y(kp, frequency_dependent):
    s = two_mass(kp=kp, cp=0.1 * np.sqrt(kp * (MI + MO)))  # 5 % of critical for the rigid-body pair
    if frequency_dependent:
        s = as_frequency_dependent(s)
    r = modal(s)
    assert len(r.modes) == 4
    for j, m in enumerate(r.modes):
        own, other = ("x", "y") if j % 2 == 0 else ("y", "x")
        assert abs(m.shape[f"{other}_i"]) == 0.0 and abs(m.shape[f"{other}_o"]) == 0.0, (j, m.shape)
        assert max(abs(m.shape[f"{own}_i"]), abs(m.shape[f"{own}_o"])) == pytest.approx(1.0)
    assert len(r.undamped) == 4
    for j, u in enumerate(r.undamped):
        own = "x" if j % 2 == 0 else "y"
        other = "y" if own == "x" else "x"
        assert u.shape[f"{other}_i"] == 0.0 and u.shape[f"{other}_o"] == 0.0


def test_undamped_modes_have_zero_damping_ratio_printed_without_sign():
    r = modal(two_mass(cb=0.0, cp=0.0))
    assert all(m.zeta == 0.0 and np.copysign(1.0, m.zeta) == 1.0 for m in r.modes)
    assert "-0.00000" not in r.summary()
    np.testing.assert_allclose(r.f_n_hz, np.repeat(_undamped_f_hz(), 2), rtol=1e-12)
