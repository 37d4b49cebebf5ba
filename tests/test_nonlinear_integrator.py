"""The shooting's own DOP853 loop (rbh.nonlinear.integrator) against closed forms and scipy's solve_ivp.

Independent references: the order conditions of the Runge-Kutta tableau
read from scipy's public ``DOP853`` class, the closed-form response of a forced, damped
linear oscillator (state, dense output, crossing times), scipy's DOP853 at
rtol 1e-10 on the bearing orbit with its contact changes, and the shot set
of the stability policy with Hill's estimate computed at every point of its
window (the integrator's caller skips it where it cannot change the label).
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import rbh
from rbh.nonlinear import build_model
from rbh.nonlinear.integrator import HermiteDense, dop853_tableau, integrate_piecewise
from rbh.nonlinear.response import harmonic_balance_problem
from rbh.nonlinear.shooting import shoot
from rbh.nonlinear.stability import HILL_WINDOW, STABILITY_TOL, floquet_multipliers, hill_multipliers, stability

FORCED = Path(__file__).resolve().parents[1] / "examples" / "hbm_forced_clearance.toml"


# ----- the tableau: scipy's public DOP853 class attributes, checked by the order conditions -----------------
def test_the_tableau_read_from_scipy_satisfies_the_order_conditions():
    """Rows of A sum to C; the weights integrate t^k exactly for k < 8 (order 8), the error pairs 5 and 3."""
    s, A, B, C, E3, E5 = dop853_tableau()
    assert s == 12 and A.shape == (12, 12) and E3.shape == E5.shape == (13,)
    assert np.all(np.triu(A) == 0)  # explicit
    assert np.max(np.abs(A.sum(axis=1) - C)) < 1e-14
    assert abs(B.sum() - 1) < 1e-14
    for k in range(8):
        assert abs(B @ C**k - 1 / (k + 1)) < 1e-14, k
    # and not for k = 8 (the quadrature conditions stop at the order: the check can fail)
    assert abs(B @ C**8 - 1 / 9) > 1e-5
    # one more family of order conditions, B A C^k = 1 / ((k + 1)(k + 2)), for k < 7
    for k in range(7):
        assert abs(B @ (A @ C**k) - 1 / ((k + 1) * (k + 2))) < 1e-14, k
    # the embedded weights B - E (the 13th stage is the right-hand side at the step's end) are of order 5 and 3
    for E, order in ((E5, 5), (E3, 3)):
        b = np.append(B, 0.0) - E
        nodes = np.append(C, 1.0)
        assert all(abs(b @ nodes**k - 1 / (k + 1)) < 1e-14 for k in range(order)), order
        assert abs(b @ nodes**order - 1 / (order + 1)) > 1e-4, order


def test_a_scipy_without_the_public_coefficients_is_a_clear_error():
    class Moved:  # a DOP853 class that no longer carries its tableau
        n_stages = 12
        A = np.zeros((12, 12))

    with pytest.raises(ImportError, match=r"lacks B, C, E3, E5.*scipy"):
        dop853_tableau(Moved)

    class Reshaped(Moved):
        B = C = np.zeros(12)
        E3 = E5 = np.zeros(12)

    with pytest.raises(ImportError, match=r"E3 \(12,\) \(expected \(13,\)\)"):
        dop853_tableau(Reshaped)


# ----- a forced, damped linear oscillator m q'' + c q' + k q = F cos(w t): closed form ---------------------
M1, C1, K1, F1, W1 = 2.0, 0.3, 50.0, 1.5, 3.0
Q0, V0 = 0.2, -0.4


def _closed_form(t):
    """q(t) of the oscillator from (Q0, V0): the particular solution plus the free decay that matches them."""
    t = np.asarray(t, dtype=float)
    den = (K1 - M1 * W1**2) ** 2 + (C1 * W1) ** 2
    a, b = F1 * (K1 - M1 * W1**2) / den, F1 * C1 * W1 / den  # q_p = a cos + b sin
    sigma = C1 / (2 * M1)
    wd = math.sqrt(K1 / M1 - sigma**2)
    A = Q0 - a
    B = (V0 - b * W1 + sigma * A) / wd
    q = a * np.cos(W1 * t) + b * np.sin(W1 * t) + np.exp(-sigma * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))
    v = (
        -a * W1 * np.sin(W1 * t)
        + b * W1 * np.cos(W1 * t)
        + np.exp(-sigma * t) * ((B * wd - sigma * A) * np.cos(wd * t) - (A * wd + sigma * B) * np.sin(wd * t))
    )
    return q, v


def _oscillator(t, y):
    return np.array([y[1], (F1 * math.cos(W1 * t) - C1 * y[1] - K1 * y[0]) / M1])


def test_linear_oscillator_matches_its_closed_form():
    t1 = 4 * 2 * math.pi / W1
    run = integrate_piecewise(_oscillator, 0.0, t1, [Q0, V0], rtol=1e-10, atol=1e-12, dense=True)
    q, v = _closed_form(t1)
    assert abs(run.y[0] - q) < 1e-9 and abs(run.y[1] - v) < 1e-8
    assert run.events == 0 and len(run.segments) == 1
    # the dense output (quintic Hermite between the steps) between the steps, not only at them
    a, b, dense = run.segments[0]
    assert a == 0.0 and b == pytest.approx(t1, rel=1e-14)
    ts = np.linspace(0, t1, 997)
    assert np.max(np.abs(dense(ts)[0] - _closed_form(ts)[0])) < 1e-7
    # at tolerance 1e-6 the error is larger but controlled (the step control does work)
    coarse = integrate_piecewise(_oscillator, 0.0, t1, [Q0, V0], rtol=1e-6, atol=1e-8)
    assert 1e-11 < abs(coarse.y[0] - q) < 1e-5
    assert coarse.nfev < run.nfev


def test_crossings_are_located_where_the_closed_form_crosses():
    """A gap q - 0.05 with no kink in the law: the restarts are at the closed form's roots."""
    t1 = 3 * 2 * math.pi / W1
    qc = 0.05
    run = integrate_piecewise(
        _oscillator,
        0.0,
        t1,
        [Q0, V0],
        rtol=1e-10,
        atol=1e-12,
        gaps=lambda t, q: np.array([q[0] - qc]),
        dense=True,
    )
    grid = np.linspace(0, t1, 20001)
    g = _closed_form(grid)[0] - qc
    idx = np.flatnonzero(np.sign(g[1:]) != np.sign(g[:-1]))
    roots = [brentq(lambda t: _closed_form(t)[0] - qc, grid[i], grid[i + 1], xtol=1e-15) for i in idx]
    assert run.events == len(roots) >= 4
    ends = [seg[1] for seg in run.segments[:-1]]
    assert np.max(np.abs(np.array(ends) - np.array(roots))) < 1e-9 * t1
    # the state is the integrator's own at each change: the end state agrees as without events
    plain = integrate_piecewise(_oscillator, 0.0, t1, [Q0, V0], rtol=1e-10, atol=1e-12)
    q, _ = _closed_form(t1)
    assert abs(run.y[0] - q) < 1e-9 and abs(plain.y[0] - q) < 1e-9


def test_hermite_pieces_are_exact_for_quintics():
    c = np.array([0.3, -1.0, 2.0, 0.5, -0.7, 0.25])  # q = sum c_k t^k
    P = np.polynomial.Polynomial(c)
    t = np.array([0.0, 0.4, 1.1])
    dense = HermiteDense(t, P(t)[:, None], P.deriv(1)(t)[:, None], P.deriv(2)(t)[:, None])
    ts = np.linspace(0, 1.1, 51)
    assert np.max(np.abs(dense(ts)[0] - P(ts))) < 1e-13


def test_a_non_finite_right_hand_side_is_an_error_not_a_result():
    def bad(t, y):
        return np.array([y[1], math.inf if t > 0.5 else -y[0]])

    with np.errstate(invalid="ignore"), pytest.raises(RuntimeError, match="non-finite"):
        integrate_piecewise(bad, 0.0, 1.0, [1.0, 0.0], rtol=1e-8, atol=1e-10)


# ----- the bearing orbit with its contact changes against scipy --------------------------------------------
@pytest.fixture(scope="module")
def bearing():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_model(rbh.load_machine(FORCED), mode="cage-averaged")
    hb = harmonic_balance_problem(model, 7)
    q0 = model.static_equilibrium()
    Kt0 = model.bearing(q0)[1]
    w = 2 * math.pi * 65.0  # the upper branch of the resonance: contacts open and close
    X, _ = hb.solve(hb.linear_guess(w, q0, Kt0), w, 1e-4, 1e3)
    return hb, X, w


def _bearing_rhs(hb, w):
    n = hb.n
    Minv = np.linalg.inv(hb.M)
    P = hb.P0 + w * w * hb.P2
    f1 = hb.pointwise_force

    def rhs(t, y):
        q, v = y[:n], y[n:]
        ext = hb.static_force + np.real(P * np.exp(1j * w * t))
        return np.concatenate([v, Minv @ (ext - f1(q, w * t) - hb.C @ v - hb.K @ q)])

    return rhs


def test_bearing_orbit_matches_solve_ivp_dop853_at_rtol_1e_10(bearing):
    hb, X, w = bearing
    n = hb.n
    T = 2 * math.pi / w
    q, v = hb.state_at(X, w, 0.0)
    y0 = np.concatenate([q, v])
    rhs = _bearing_rhs(hb, w)
    x_s = float(np.max(np.abs(hb.to_time(X.reshape(hb.nc, n)) - X.reshape(hb.nc, n)[0])))
    v_s = float(np.max(np.abs(v))) + x_s * w
    atol = 1e-10 * np.concatenate([np.full(n, x_s), np.full(n, v_s)])

    def gaps(t, q):
        return np.asarray(hb.switching(q[None, :], np.array([w * t])))[0]

    run = integrate_piecewise(rhs, 0.0, T, y0, rtol=1e-10, atol=atol, gaps=gaps, gap_tol=1e-9 * x_s, dense=True)
    ref = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=1e-10, atol=atol, dense_output=True)
    assert ref.success
    err = np.abs(run.y - ref.y[:, -1]) / np.concatenate([np.full(n, x_s), np.full(n, v_s)])
    assert np.max(err) < 1e-8
    # the contact changes: as many as sign changes of the gaps along scipy's orbit, at the same times
    ts = np.linspace(0, T, 4001)
    G = np.asarray(hb.switching(ref.sol(ts)[:n].T, w * ts))
    flips = np.flatnonzero(np.any(np.sign(G[1:]) != np.sign(G[:-1]), axis=1))
    assert run.events == flips.size >= 2
    roots = []
    for i in flips:
        j = int(np.flatnonzero(np.sign(G[i + 1]) != np.sign(G[i]))[0])
        roots.append(brentq(lambda t, j=j: gaps(t, ref.sol(t)[:n])[j], ts[i], ts[i + 1], xtol=1e-16))
    ends = np.array([seg[1] for seg in run.segments[:-1]])
    assert np.max(np.abs(ends - np.array(roots))) < 1e-8 * T
    # the dense output of the segments follows scipy's orbit between the steps
    worst = 0.0
    for a, b, dense in run.segments:
        tt = np.linspace(a, b, 50)
        worst = max(worst, float(np.max(np.abs(dense(tt) - ref.sol(tt)[:n])) / x_s))
    assert worst < 2e-7


def test_shooting_with_the_own_integrator_equals_the_variational_equations_tightly(bearing):
    """At rtol 1e-10 both routes of the monodromy (own loop + Magnus, solve_ivp + variational) agree closely."""
    hb, X, w = bearing
    a = shoot(hb, X, w, method="variational", rtol=1e-10)
    b = shoot(hb, X, w, rtol=1e-10, steps=1024)
    assert a.converged and b.converged and a.events == b.events >= 2
    scale = np.concatenate([np.ones(hb.n), np.full(hb.n, w)])
    assert np.max(np.abs(a.y0 - b.y0) / scale) < 1e-8 * np.max(np.abs(a.y0 / scale))
    assert np.max(np.abs(np.sort_complex(a.multipliers) - np.sort_complex(b.multipliers))) < 1e-6


# ----- Hill's estimate skipped where shooting decides anyway ----------------------------------------------
def _unilateral():
    """A 2-DOF whose second mass meets a linear spring beyond a gap (one-sided contact)."""
    from rbh.nonlinear.hbm import HarmonicBalance

    K = np.array([[2.0, -1.0], [-1.0, 1.0]])

    def contact(q, tau):
        x = q[..., 1] - 0.3
        f = np.zeros_like(q)
        f[..., 1] = 4.0 * np.maximum(x, 0)
        Kt = np.zeros(q.shape + (2,))
        Kt[..., 1, 1] = 4.0 * (x > 0)
        return f, Kt

    return HarmonicBalance(
        np.eye(2),
        0.02 * K + 0.01 * np.eye(2),
        K,
        contact,
        7,
        P0=np.array([0.1, 0.0]),
        switching=lambda q, tau: (q[..., 1] - 0.3)[..., None],
    )


def test_the_shot_set_is_the_policy_with_hill_everywhere_in_its_window():
    from rbh.nonlinear.continuation import continue_branch

    hb = _unilateral()
    br = continue_branch(hb, hb.linear_guess(0.2, np.zeros(2)), 0.2, 2.0, x_ref=1.0, f_ref=0.1)
    X, w = br.X[::6], br.omega[::6]
    st = stability(hb, X, w)
    hb_max = np.abs(floquet_multipliers(hb, X, w)[:, 0])
    near = np.flatnonzero(st.contact_changes & (np.abs(hb_max - 1) < HILL_WINDOW))
    hill = hb_max.copy()
    hill[near] = np.abs(hill_multipliers(hb, X[near], w[near])[:, 0])
    unclear = (np.abs(hb_max - 1) < 0.05) | ((hb_max > 1 + STABILITY_TOL) != (hill > 1 + STABILITY_TOL))
    expected = st.contact_changes & unclear
    assert [m == "shooting" for m in st.method] == expected.tolist()
    # points are shot, and Hill's estimate was needed (outside the margin) at more points than it was skipped
    within = np.abs(hb_max - 1) < 0.05
    assert np.any(expected & within)
    assert near.size > 2 * np.sum(st.contact_changes & within)
