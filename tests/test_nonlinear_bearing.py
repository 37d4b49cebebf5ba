"""Harmonic balance of the bearing model with clearance against time integration (and its stability).

The time integration starts from the HBM state perturbed by 1 % and runs for
many decay times of the slowest mode, so that it forgets its start: it
lands on its own steady state, which must equal the harmonic balance within
1 % (achieved: ~1e-4 with H = 7, limited by the truncation in H).  The
orbits are integrated by rbh's own DOP853 loop on the transient equations
(tests/orbit_reference.py); ``simulate`` (solve_ivp) is checked against the
harmonic balance from the static state and with the rotating cage.
"""

from pathlib import Path

import numpy as np
import pytest

import rbh
from orbit_reference import integrate_orbit
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response, harmonic_balance_problem
from rbh.nonlinear.stability import floquet_multipliers, monodromy
from rbh.nonlinear.transient import equations, monodromy_time_domain, simulate, speed_profile

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TOL = 0.01


@pytest.fixture(scope="module")
def forced():
    """The shipped example: 4 DOF, 15 um clearance, 2.5 kN shaker force, frozen cage."""
    model = build_model(rbh.load_machine(EXAMPLES / "hbm_forced_clearance.toml"))
    return model, frequency_response(model, 20, 200, 7, progress=False)


def solutions_at(result, f):
    """Indices of the points just before each crossing of f along the branch."""
    return np.flatnonzero(np.diff(np.sign(result.f_hz - f)) != 0)


def hbm_at(model, result, i, f, H=7):
    hb = harmonic_balance_problem(model, H)
    X, _ = hb.solve(result.X[i], 2 * np.pi * f, result.continuation["x_ref_m"], result.continuation["f_ref_n"])
    return hb, X


def ti_from(model, hb, X, f, periods, perturb=0.01, rtol=1e-9):
    """The orbit integrated in time from the HBM state at t = 0 perturbed by ``perturb``."""
    q0, v0 = hb.state_at(X, 2 * np.pi * f)
    return integrate_orbit(model, f, q0 + perturb * (q0 - X[: hb.n]), (1 + perturb) * v0, periods, rtol=rtol)


def compare(model, hb, X, f, periods, dofs=("y_i", "y_o")):
    res = ti_from(model, hb, X, f, periods, rtol=1e-10)
    a_hbm = hb.peak_amplitudes(X)
    a_ti = res.amplitude()
    for d in dofs:
        j = model.index(d)
        assert abs(a_ti[d] - a_hbm[j]) / a_hbm[j] < TOL, (d, f, a_ti[d], a_hbm[j])
    return res


def test_example_is_multivalued_with_flagged_folds(forced):
    model, r = forced
    folds = [r.f_hz[p] for p, k in enumerate(r.bifurcation) if k == "fold"]
    assert len(folds) == 2 and 61.0 < min(folds) < max(folds) < 62.0
    assert len(solutions_at(r, 61.4)) == 3
    assert r.h_check["max_relative_change"] < 1e-3
    # near the resonance the rings separate (every contact lost for part of the period): a strongly
    # nonlinear response, not a weakly perturbed one
    hb = harmonic_balance_problem(model, 7)
    p = int(np.argmax(r.amplitude_of("y_i")))
    d = hb.to_time(r.X[p].reshape(hb.nc, hb.n)) @ model.B.T
    assert np.min(d[:, 1]) < model.contact.radial_clearance


@pytest.mark.parametrize("branch", [0, 2])
def test_both_branches_equal_time_integration(forced, branch):
    model, r = forced
    i = solutions_at(r, 61.4)[branch]
    hb, X = hbm_at(model, r, i, 61.4)
    assert np.abs(floquet_multipliers(hb, X, 2 * np.pi * 61.4)[0, 0]) < 1
    compare(model, hb, X, 61.4, 30)


def test_middle_branch_is_unstable_and_time_integration_leaves_it(forced):
    model, r = forced
    i = solutions_at(r, 61.4)[1]
    hb, X = hbm_at(model, r, i, 61.4)
    assert np.abs(floquet_multipliers(hb, X, 2 * np.pi * 61.4)[0, 0]) > 1
    res = ti_from(model, hb, X, 61.4, 40, perturb=1e-4)
    a = hb.peak_amplitudes(X)[model.index("y_i")]
    assert abs(res.amplitude()["y_i"] - a) / a > 0.02


def test_time_integration_from_the_static_state_lands_on_the_harmonic_balance(forced):
    # away from the multivalued range there is one steady state: reach it from the static equilibrium
    model, r = forced
    f = 100.0
    i = solutions_at(r, f)[0]
    hb, X = hbm_at(model, r, i, f)
    res = simulate(model, 0.5, 0.0, forcing_frequency_hz=f, rtol=1e-10)
    assert res.steady_after_s is not None and res.steady_after_s < 0.4
    a_hbm = hb.peak_amplitudes(X)
    for d in ("y_i", "y_o"):
        assert abs(res.amplitude()[d] - a_hbm[model.index(d)]) / a_hbm[model.index(d)] < TOL
    h = res.harmonics()["y_o"]
    # harmonics, not only the peak: the second harmonic (contact nonlinearity) agrees too
    c2 = hb.harmonic_amplitudes(X)[2, model.index("y_o")]
    assert abs(abs(h[2]) - c2) / c2 < 0.02


def test_floquet_multipliers_match_the_variational_equations(forced):
    model, r = forced
    f = 61.4
    i = solutions_at(r, f)[0]
    hb, X = hbm_at(model, r, i, f)
    w = 2 * np.pi * f
    _, _, phi = speed_profile(0.0)
    restoring, stiffness, external = equations(model, "frozen", phi, f)
    y0 = np.concatenate(hb.state_at(X, w))
    ref = np.linalg.eigvals(monodromy_time_domain(model.M, model.C, model.K, restoring, stiffness, external, y0, 1 / f))
    mu = np.linalg.eigvals(monodromy(hb, X, w)[0])
    ref, mu = ref[np.argsort(-np.abs(ref))], mu[np.argsort(-np.abs(mu))]
    assert np.max(np.abs(np.abs(mu) - np.abs(ref))) < 2e-3


# (61.4 Hz, inside the multivalued range, is test_both_branches_equal_time_integration's)
@pytest.mark.parametrize("f", [30.0, 61.0, 65.0, 150.0])
def test_more_frequencies_equal_time_integration(forced, f):
    model, r = forced
    compared = 0
    for i in solutions_at(r, f):
        hb, X = hbm_at(model, r, i, f)
        if np.abs(floquet_multipliers(hb, X, 2 * np.pi * f)[0, 0]) < 1:
            compare(model, hb, X, f, 40)
            compared += 1
    # a forced, damped response has a stable periodic solution at every frequency of this branch
    assert compared >= 1, f"no stable harmonic-balance solution at {f} Hz to compare"


@pytest.fixture(scope="module")
def rigid():
    """The paper's "without PU" case with clearance: a broad softening resonance with two stable branches."""
    m = rbh.load_machine(
        EXAMPLES / "hbm_forced_clearance.toml", {"support.type": "rigid", "forcing.0.amplitude": "500 N"}
    )
    model = build_model(m)
    return model, frequency_response(model, 80, 200, 7, progress=False)


@pytest.mark.slow
@pytest.mark.parametrize("f", [120.0, 132.8, 133.3, 150.0])
def test_rigid_support_both_branches_equal_time_integration(rigid, f):
    model, r = rigid
    found = 0
    for i in solutions_at(r, f):
        hb, X = hbm_at(model, r, i, f)
        if np.abs(floquet_multipliers(hb, X, 2 * np.pi * f)[0, 0]) < 1:
            compare(model, hb, X, f, 120, dofs=("y_i",))
            found += 1
    assert found == (2 if 132 < f < 134 else 1)


def test_rotating_cage_balanced_rotor_equals_time_integration():
    model = build_model(rbh.load_machine(EXAMPLES / "hbm_rotating_cage.toml"))
    f_bp = 64.0  # ball-pass frequency near the horizontal resonance
    r = frequency_response(model, 60, 70, 7, progress=False, h_check=0)
    hb = harmonic_balance_problem(model, 7)
    i = solutions_at(r, f_bp)[0]
    X, _ = hb.solve(r.X[i], 2 * np.pi * f_bp, r.continuation["x_ref_m"], r.continuation["f_ref_n"])
    speed = f_bp / (model.contact.Z * model.contact.cage_speed_ratio)
    q0, v0 = hb.state_at(X, 2 * np.pi * f_bp)
    res = simulate(model, 30 / f_bp, speed, initial=(q0, 1.01 * v0), rtol=1e-10)
    assert res.period == pytest.approx(1 / f_bp, rel=1e-12)
    a = hb.peak_amplitudes(X)
    for d in ("x_i", "y_i", "x_o"):
        assert abs(res.amplitude()[d] - a[model.index(d)]) / a[model.index(d)] < TOL


@pytest.mark.slow  # a period-2T branch at H = 14 and 30 periods of time integration
def test_period_doubled_branch_equals_time_integration():
    """Without the layer, 1 kN: the y response parametrically excites the lateral mode at half its frequency.

    The period-2T branch is found by branch switching at the period doubling; a stable point of it is
    a period-2T orbit of the time integration with the same half-harmonic in x_i.
    """
    from rbh.nonlinear.response import follow_period_doublings
    from rbh.nonlinear.transient import fourier_period

    m = rbh.load_machine(
        EXAMPLES / "hbm_forced_clearance.toml", {"support.type": "rigid", "forcing.0.amplitude": "1000 N"}
    )
    model = build_model(m)
    r = follow_period_doublings(
        model, frequency_response(model, 100, 160, 7, progress=False, h_check=0), 100, 160, h_check=0, progress=False
    )
    assert any(k == "period-doubling" for k in r.bifurcation)
    b = max(r.branches, key=lambda b: np.sum(b.stable))
    assert b.subharmonic == 2 and b.H == 14
    f = 132.0
    i = solutions_at(b, f)[0]
    hb2 = harmonic_balance_problem(model, 14, 2)
    X, _ = hb2.solve(b.X[i], 2 * np.pi * f, b.continuation["x_ref_m"], b.continuation["f_ref_n"])
    half = hb2.harmonic_amplitudes(X)[1]
    assert half[model.index("x_i")] > 1e-5 and half[model.index("y_i")] < 1e-15  # lateral, half frequency
    assert np.abs(floquet_multipliers(hb2, X, 2 * np.pi * f)[0, 0]) < 1
    # the period-T solution at that frequency is unstable: the period-2T orbit is what the machine does
    for j in solutions_at(r, f):
        hb1 = harmonic_balance_problem(model, 7)
        X1, _ = hb1.solve(r.X[j], 2 * np.pi * f, r.continuation["x_ref_m"], r.continuation["f_ref_n"])
        if abs(hb1.peak_amplitudes(X1)[1] - hb2.peak_amplitudes(X)[1]) < 0.05 * hb2.peak_amplitudes(X)[1]:
            assert np.abs(floquet_multipliers(hb1, X1, 2 * np.pi * f)[0, 0]) > 1
    q0, v0 = hb2.state_at(X, 2 * np.pi * f)
    # 30 periods at rtol 1e-9 land within 1.2e-4 of the HBM half-harmonic (60 at 1e-10: 8.8e-5), far inside TOL
    orbit = integrate_orbit(model, f, q0, 1.01 * v0, 30, rtol=1e-9, periods_kept=2)
    c = fourier_period(orbit.q[:, model.index("x_i")])
    assert abs(abs(c[1]) - half[model.index("x_i")]) / half[model.index("x_i")] < TOL
