"""Harmonic balance, continuation and Floquet stability on the Duffing oscillator.

m x'' + c x' + k x + k3 x^3 = F cos(omega t): independent references are
its first-order frequency-amplitude relation (exact for the one-harmonic
balance), the backbone omega = omega_0 (1 + 3 k3 A^2 / (8 k)) for small
nonlinearity, and time integration.
"""

import numpy as np
import pytest

from rbh.nonlinear.continuation import continue_branch
from rbh.nonlinear.hbm import HarmonicBalance
from rbh.nonlinear.stability import bifurcations, expm_batched, floquet_multipliers, monodromy
from rbh.nonlinear.transient import integrate, monodromy_time_domain

m, c, k = 1.0, 0.02, 1.0


def duffing(k3, F, H, nu=1, damping=c):
    def g(q, tau):
        return k3 * q**3, (3 * k3 * q**2)[..., None]

    return HarmonicBalance([[m]], [[damping]], [[k]], g, H, nu, P0=np.array([F]))


def branch(hb, F, w0=0.5, w1=2.0, **kw):
    return continue_branch(hb, hb.linear_guess(w0, np.zeros(1)), w0, w1, x_ref=1.0, f_ref=F, **kw)


def first_order_residual(A, w, k3, F):
    """A^2 [(k - m w^2 + 3/4 k3 A^2)^2 + (c w)^2] - F^2 (harmonic balance with one harmonic)."""
    return A**2 * ((k - m * w**2 + 0.75 * k3 * A**2) ** 2 + (c * w) ** 2) - F**2


def state_at_zero(hb, X, omega):
    """q(0), dq/dt(0) of the HBM orbit."""
    Xm = X.reshape(hb.nc, hb.n)
    kk = np.arange(1, hb.H + 1)[:, None] / hb.nu
    return Xm[0] + Xm[1::2].sum(0), omega * (kk * Xm[2::2]).sum(0)


def test_one_harmonic_balance_is_the_first_order_relation_through_both_folds():
    k3, F = 0.1, 0.1
    hb = duffing(k3, F, H=1)
    br = branch(hb, F)
    A = hb.harmonic_amplitudes(br.X)[:, 1, 0]
    assert np.max(np.abs(first_order_residual(A, br.omega, k3, F))) / F**2 < 1e-9
    # the branch turns twice: the multivalued response of a hardening oscillator
    turns = np.flatnonzero(np.diff(np.sign(np.diff(br.omega))) != 0)
    assert len(turns) == 2
    assert br.omega[turns[0] + 1] > br.omega[turns[1] + 1]


def test_stability_changes_at_the_folds_and_the_middle_branch_is_unstable():
    # with enough harmonics for the orbit to solve the ODE (the monodromy is that of the true orbit)
    k3, F = 0.1, 0.1
    hb = duffing(k3, F, H=9)
    br = branch(hb, F)
    turns = np.flatnonzero(np.diff(np.sign(np.diff(br.omega))) != 0) + 1
    mu = floquet_multipliers(hb, br.X, br.omega)
    flags = bifurcations(mu, br.tangent[:, -1])
    flagged = [i for i, f in enumerate(flags) if f]
    assert len(flagged) == 2 and np.all(np.abs(np.array(flagged) - turns) <= 1)
    assert all(flags[i] == "fold" for i in flagged)
    stable = np.abs(mu[:, 0]) <= 1 + 1e-6
    changes = np.flatnonzero(np.diff(stable.astype(int)) != 0) + 1
    assert len(changes) == 2 and np.all(np.abs(changes - turns) <= 1)
    assert not stable[turns[0] + 1 : turns[1] - 1].any()
    assert stable[: turns[0] - 1].all() and stable[turns[1] + 1 :].all()
    # the crossing multiplier is real and near +1 at a fold
    for i in turns:
        assert np.min(np.abs(mu[i] - 1)) < 0.05


def test_backbone_for_small_nonlinearity():
    # peak of the forced response vs omega_0 (1 + 3 k3 A^2 / (8 k)); eps = k3 A^2 / k ~ 0.02
    k3, F = 0.02, 0.02
    hb = duffing(k3, F, H=5)
    br = branch(hb, F, 0.8, 1.2)
    A = hb.harmonic_amplitudes(br.X)[:, 1, 0]
    p = int(np.argmax(A))
    backbone = np.sqrt(k / m) * (1 + 3 * k3 * A[p] ** 2 / (8 * k))
    eps = k3 * A[p] ** 2 / k
    assert eps > 0.005  # the shift is measurable
    assert abs(br.omega[p] - backbone) / backbone < 0.1 * eps  # O(eps^2) and the damping's shift
    assert abs(br.omega[p] - np.sqrt(k / m)) > 0.3 * eps  # and it is not the linear peak


def test_jacobians_match_finite_differences():
    hb = duffing(0.3, 0.2, H=5)
    rng = np.random.default_rng(3)
    X = rng.normal(scale=0.5, size=hb.m)
    w = 1.1
    R, JX, Jw = hb.residual_and_jacobians(X, w)
    h = 1e-6
    J_fd = np.column_stack([(hb.residual(X + h * e, w) - hb.residual(X - h * e, w)) / (2 * h) for e in np.eye(hb.m)])
    assert np.max(np.abs(JX - J_fd)) < 1e-7 * np.max(np.abs(JX))
    Jw_fd = (hb.residual(X, w + h) - hb.residual(X, w - h)) / (2 * h)
    assert np.max(np.abs(Jw - Jw_fd)) < 1e-7 * np.max(np.abs(Jw))


def test_fourier_transforms_are_inverse_and_exact_for_the_cubic():
    hb = duffing(1.0, 1.0, H=4, nu=1)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(hb.nc, 1))
    assert np.allclose(hb.to_freq(hb.to_time(X)), X, atol=1e-14)
    # x^3 of a degree-H trigonometric polynomial has degree 3H: with N > 6H samples its first H
    # coefficients are exact; compare with a much finer grid
    hb512 = hb.with_harmonics(4, n_time=512)
    fine = hb512.to_freq(hb512.to_time(X) ** 3)
    assert np.allclose(hb.to_freq(hb.to_time(X) ** 3), fine, atol=1e-12)


def test_linear_limit_is_the_receptance():
    hb = HarmonicBalance([[m]], [[c]], [[k]], None, 3, P0=np.array([1.0]))
    for w in (0.3, 1.0, 1.7):
        X, _ = hb.solve(np.zeros(hb.m), w, 1.0, 1.0)
        Q = X[1] - 1j * X[2]
        assert abs(Q - 1 / (k - m * w**2 + 1j * c * w)) < 1e-12


@pytest.mark.parametrize("top", [1e-3, 0.1, 0.5, 1.5, 4.0, 30.0])  # every Pade degree of the algorithm
def test_batched_matrix_exponential_matches_scipy(top):
    import scipy.linalg

    rng = np.random.default_rng(5)
    A = rng.normal(size=(50, 6, 6))
    A *= rng.uniform(0.01, 1.0, size=(50, 1, 1)) * top / np.max(np.sum(np.abs(A), axis=-2))
    E = expm_batched(A)
    for j in range(50):
        ref = scipy.linalg.expm(A[j])
        assert np.max(np.abs(E[j] - ref)) <= 1e-10 * np.max(np.abs(ref))


def test_monodromy_from_the_orbit_matches_the_variational_equations():
    k3, F = 0.1, 0.1
    hb = duffing(k3, F, H=9)
    br = branch(hb, F)
    g = lambda t, q: k3 * q**3  # noqa: E731
    gk = lambda t, q: np.atleast_2d(3 * k3 * q**2)  # noqa: E731
    for i in (int(np.argmax(br.X[:, 1] ** 2 + br.X[:, 2] ** 2)), len(br.omega) // 3):
        w = br.omega[i]
        Phi = monodromy(hb, br.X[i], w)[0]
        y0 = np.concatenate(state_at_zero(hb, br.X[i], w))
        ref = monodromy_time_domain(
            [[m]], [[c]], [[k]], g, gk, lambda t, w=w: np.array([F * np.cos(w * t)]), y0, 2 * np.pi / w
        )
        mu = np.sort_complex(np.linalg.eigvals(Phi))
        mu_ref = np.sort_complex(np.linalg.eigvals(ref))
        assert np.max(np.abs(mu - mu_ref)) < 1e-5


def test_subharmonic_representation_squares_the_multipliers():
    k3, F = 0.1, 0.1
    hb1, hb2 = duffing(k3, F, H=7), duffing(k3, F, H=14, nu=2)
    w = 1.2
    X1, _ = hb1.solve(hb1.linear_guess(w, np.zeros(1)), w, 1.0, F)
    X2, _ = hb2.solve(hb2.linear_guess(w, np.zeros(1)), w, 1.0, F)
    # the period-T solution seen with fundamental w/2: only even harmonics
    assert np.max(np.abs(X2.reshape(-1, 1)[1::4])) < 1e-12 and np.max(np.abs(X2.reshape(-1, 1)[2::4])) < 1e-12
    assert np.allclose(hb2.harmonic_amplitudes(X2)[2::2], hb1.harmonic_amplitudes(X1)[1:], atol=1e-12)
    mu1 = np.sort_complex(floquet_multipliers(hb1, X1, w)[0] ** 2)
    mu2 = np.sort_complex(floquet_multipliers(hb2, X2, w)[0])
    assert np.max(np.abs(mu1 - mu2)) < 1e-8


@pytest.mark.parametrize("which", ["upper", "lower", "single"])
def test_harmonic_balance_equals_time_integration(which):
    """Steady states from time integration started near the HBM state (perturbed by 2 %) on each branch.

    c = 0.1: a perturbation decays as exp(-c t / 2m); 100 periods at 1.35 rad/s are 23 decay times, so the
    time integration forgets its start and lands on its own steady state.
    """
    cd, k3, F = 0.1, 0.2, 0.4
    hb = duffing(k3, F, H=9, damping=cd)
    br = branch(hb, F, 0.5, 2.5)
    w_target = 1.35 if which != "single" else 0.8
    cross = np.flatnonzero(np.diff(np.sign(br.omega - w_target)) != 0)
    if which == "single":
        assert len(cross) == 1
        i = cross[0]
    else:
        assert len(cross) == 3  # upper, unstable middle and lower solution at 1.35 rad/s
        i = cross[0] if which == "upper" else cross[2]  # continuation order: the upper branch comes first
    X, _ = hb.solve(br.X[i], w_target, 1.0, F)
    a_hbm = hb.peak_amplitudes(X)[0]
    q0, v0 = state_at_zero(hb, X, w_target)
    T = 2 * np.pi / w_target
    nper, spp = 100, 128
    t_eval = np.arange(nper * spp + 1) * (T / spp)
    sol = integrate(
        [[m]],
        [[cd]],
        [[k]],
        lambda t, q: k3 * q**3,
        lambda t: np.array([F * np.cos(w_target * t)]),
        np.concatenate([1.02 * q0, 1.02 * v0]),
        nper * T,
        t_eval=t_eval,
        rtol=1e-11,
    )
    x = sol.y[0, -spp:]
    S = np.fft.rfft(x)
    S[0] = 0
    a_ti = np.max(np.abs(np.fft.irfft(S, n=16 * spp) * 16))
    assert abs(a_ti - a_hbm) / a_hbm < 1e-5
    if which != "single":
        mu = floquet_multipliers(hb, X, w_target)
        assert np.abs(mu[0, 0]) < 1


def test_time_integration_leaves_the_unstable_middle_branch():
    cd, k3, F = 0.1, 0.2, 0.4
    hb = duffing(k3, F, H=9, damping=cd)
    br = branch(hb, F, 0.5, 2.5)
    cross = np.flatnonzero(np.diff(np.sign(br.omega - 1.35)) != 0)
    X, _ = hb.solve(br.X[cross[1]], 1.35, 1.0, F)
    assert np.abs(floquet_multipliers(hb, X, 1.35)[0, 0]) > 1
    q0, v0 = state_at_zero(hb, X, 1.35)
    T = 2 * np.pi / 1.35
    sol = integrate(
        [[m]],
        [[cd]],
        [[k]],
        lambda t, q: k3 * q**3,
        lambda t: np.array([F * np.cos(1.35 * t)]),
        np.concatenate([q0, v0]),
        60 * T,
        t_eval=np.linspace(59 * T, 60 * T, 129),
        rtol=1e-11,
    )
    a_ti = np.max(np.abs(sol.y[0] - sol.y[0].mean()))
    a_mid = hb.peak_amplitudes(X)[0]
    assert abs(a_ti - a_mid) / a_mid > 0.2
