"""The lean paths of the faster continuation (branch nlfast2) against the laws and transforms they stand for.

Independent references: the force of the full pointwise law (which also
returns the stiffness) and of the batched law, the basis functions evaluated
directly (cos k tau, sin k tau) for the AFT transforms, numpy's FFT for the
forward transform, and the monodromy of shooting with the full law's force
(the default path before this change).
"""

import math
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.nonlinear import build_model
from rbh.nonlinear.contact import HertzContact
from rbh.nonlinear.hbm import HarmonicBalance
from rbh.nonlinear.response import harmonic_balance_problem
from rbh.nonlinear.shooting import shoot

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FORCED = EXAMPLES / "hbm_forced_clearance.toml"


@pytest.fixture(scope="module")
def models():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        four = build_model(rbh.load_machine(FORCED))
        ext = build_model(rbh.load_machine("bearing_6312", {"model.dofs": "extended", "bearing.clearance": "20 um"}))
    return four, ext


@pytest.mark.parametrize(
    "hc",
    [
        HertzContact(8, 1e10, 1.5, 15e-6),
        HertzContact(8, 1e10, 1.5, 0.0),
        HertzContact(10, 5e9, 10 / 9, -4e-6),
        HertzContact(8, 1e9, 1.0, 5e-6),
    ],
)
def test_force_only_cage_average_equals_the_force_of_the_full_law(hc):
    rng = np.random.default_rng(7)
    d = rng.normal(scale=1e-5, size=(150, 2))
    d[:2] = 0.0  # the centre: full contact with preload, none with clearance
    F, _ = hc.averaged_force_and_stiffness(d[:, 0], d[:, 1])
    scale = max(float(np.max(np.abs(F))), 1e-300)
    for i in range(len(d)):
        fx, fy = hc.averaged_force_one(d[i, 0], d[i, 1])
        assert isinstance(fx, float) and isinstance(fy, float)
        assert max(abs(fx - F[i, 0]), abs(fy - F[i, 1])) <= 1e-13 * scale
    # a state with contact has a force: the check above is not passed by zeros
    assert scale > 0 or hc.radial_clearance > 0


@pytest.mark.parametrize("mode", ["frozen", "cage-averaged", "rotating-cage"])
def test_pointwise_force_equals_the_force_of_the_pointwise_law(models, mode):
    from dataclasses import replace

    rng = np.random.default_rng(3)
    for model in models:
        if mode == "rotating-cage":  # the batched law of a rotating cage needs its speed
            model = replace(model, contact=replace(model.contact, cage_speed_ratio=0.4))
        q0 = model.static_equilibrium(mode="cage-averaged" if mode == "rotating-cage" else mode)
        g1 = model.pointwise_nonlinearity(mode)
        f1 = model.pointwise_force(mode)
        g = model.periodic_nonlinearity(mode)
        loaded = 0
        for _ in range(8):
            q = q0 + rng.normal(scale=2e-5, size=model.n)
            tau = float(rng.uniform(0, 2 * np.pi))
            f_full, _ = g1(q, tau)
            f_batch, _ = g(q[None], np.array([tau]))
            f = f1(q, tau)
            scale = max(float(np.max(np.abs(f_full))), 1e-300)
            loaded += scale > 1e-6
            assert f.shape == (model.n,)
            assert np.max(np.abs(f - f_full)) <= 1e-11 * scale
            assert np.max(np.abs(f - f_batch[0])) <= 1e-11 * scale
        assert loaded >= 4  # the comparison is made on loaded states


def test_aft_matrices_equal_the_basis_and_the_fft():
    rng = np.random.default_rng(5)
    n, H = 3, 6
    hb = HarmonicBalance(np.eye(n), 0.1 * np.eye(n), np.eye(n), None, H, n_time=40)
    X = rng.normal(size=(2, hb.nc, n))
    # to_time: the series evaluated term by term at the samples
    k = np.arange(1, H + 1)
    tau = 2 * np.pi * np.arange(40) / 40
    direct = X[:, None, 0, :] + np.einsum("tk,bkn->btn", np.cos(np.outer(tau, k)), X[:, 1::2, :])
    direct += np.einsum("tk,bkn->btn", np.sin(np.outer(tau, k)), X[:, 2::2, :])
    q = hb.to_time(X)
    assert np.max(np.abs(q - direct)) <= 1e-13 * np.max(np.abs(direct))
    # another sample count takes the FFT route: the same series
    q64 = hb.to_time(X, 64)
    tau64 = 2 * np.pi * np.arange(64) / 64
    assert np.max(np.abs(q64 - np.einsum("tc,bcn->btn", hb.basis(tau64), X))) <= 1e-13 * np.max(np.abs(q64))
    # to_freq: inverse of to_time on band-limited samples, and numpy's real FFT on any samples
    assert np.max(np.abs(hb.to_freq(q[0]) - X[0])) <= 1e-13 * np.max(np.abs(X))
    f = rng.normal(size=(40, n, 2))
    S = np.fft.rfft(f, axis=0)
    ref = np.empty((hb.nc, n, 2))
    ref[0] = S[0].real / 40
    ref[1::2] = 2 * S[1 : H + 1].real / 40
    ref[2::2] = -2 * S[1 : H + 1].imag / 40
    assert np.max(np.abs(hb.to_freq(f) - ref)) <= 1e-13 * np.max(np.abs(ref))


def test_shooting_with_the_force_only_law_equals_the_full_law():
    import warnings
    from dataclasses import replace

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_model(rbh.load_machine(FORCED), mode="cage-averaged")
    hb = harmonic_balance_problem(model, 7)
    assert hb.pointwise_force is not None
    q0 = model.static_equilibrium()
    Kt0 = model.bearing(q0)[1]
    w = 2 * math.pi * 64.0  # near the resonance: contacts open and close along the orbit
    X, _ = hb.solve(hb.linear_guess(w, q0, Kt0), w, 1e-4, 1e3)
    assert hb.contact_changes(X)
    lean = shoot(hb, X, w)
    full = shoot(replace(hb, pointwise_force=None), X, w)
    assert lean.converged and full.converged and lean.events > 0
    assert np.max(np.abs(lean.y0 - full.y0)) <= 1e-6 * np.max(np.abs(full.y0))
    assert np.max(np.abs(np.abs(lean.multipliers) - np.abs(full.multipliers))) <= 1e-6


@pytest.mark.parametrize("mode", ["frozen", "cage-averaged", "rotating-cage"])
def test_periodic_force_equals_the_force_of_the_periodic_law(models, mode):
    from dataclasses import replace

    rng = np.random.default_rng(11)
    for model in models:
        if mode == "rotating-cage":
            model = replace(model, contact=replace(model.contact, cage_speed_ratio=0.4))
        q0 = model.static_equilibrium(mode="cage-averaged" if mode == "rotating-cage" else mode)
        q = q0 + rng.normal(scale=2e-5, size=(64, model.n))
        q[0] = 0.0  # the centre
        tau = rng.uniform(0, 2 * np.pi, size=64)
        f_full, _ = model.periodic_nonlinearity(mode)(q, tau)
        f = model.periodic_force(mode)(q, tau)
        scale = float(np.max(np.abs(f_full)))
        assert scale > 0 and f.shape == f_full.shape
        assert np.max(np.abs(f - f_full)) <= 1e-12 * scale


def test_residual_with_the_force_only_law_equals_the_full_law():
    from dataclasses import replace

    for mode in ("frozen", "cage-averaged"):
        model = build_model(rbh.load_machine(FORCED), mode=mode)
        hb = harmonic_balance_problem(model, 7)
        assert hb.force is not None
        q0 = model.static_equilibrium()
        w = 2 * math.pi * 64.0
        X, _ = hb.solve(hb.linear_guess(w, q0, model.bearing(q0)[1]), w, 1e-4, 1e3)
        full = replace(hb, force=None)
        R, R_full = hb.residual(X, w), full.residual(X, w)
        scale = np.max(np.abs(hb.excitation(w)))
        assert np.max(np.abs(R - R_full)) <= 1e-12 * scale
        Fn = hb.nonlinear_terms(X, jacobian=False)[0]
        assert np.max(np.abs(Fn - full.nonlinear_terms(X)[0])) <= 1e-12 * np.max(np.abs(Fn))
