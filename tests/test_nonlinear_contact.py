"""Rolling-element contact forces: against a plain loop, finite differences, quadrature, Stribeck."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rbh.errors import InputError
from rbh.nonlinear.contact import HertzContact


def loop_force(hc: HertzContact, dx, dy, cage):
    """The contact law written out element by element (the reference for the vectorised code)."""
    F = np.zeros(2)
    for j in range(hc.Z):
        th = cage + 2 * math.pi * j / hc.Z
        delta = (dx * math.cos(th) + dy * math.sin(th) - hc.radial_clearance) * math.cos(hc.contact_angle)
        if delta > 0:
            q = hc.K_n * delta**hc.exponent
            F += q * math.cos(hc.contact_angle) * np.array([math.cos(th), math.sin(th)])
    return F


CASES = [
    HertzContact(8, 1e10, 1.5, 10e-6, 0.0),
    HertzContact(11, 3e9, 10 / 9, 5e-6, math.radians(15)),
    HertzContact(9, 8e9, 1.5, -4e-6, 0.0),
    HertzContact(12, 2e9, 1.5, 0.0, math.radians(25)),
]


@pytest.mark.parametrize("hc", CASES)
def test_vectorised_force_equals_the_element_loop(hc):
    rng = np.random.default_rng(1)
    d = rng.normal(scale=3e-5, size=(40, 2))
    cage = rng.uniform(0, 2 * np.pi, 40)
    F = hc.force(d[:, 0], d[:, 1], cage)
    ref = np.array([loop_force(hc, *d[i], cage[i]) for i in range(40)])
    assert np.max(np.abs(F - ref)) <= 1e-12 * np.max(np.abs(ref))
    F2, _ = hc.force_and_stiffness(d[:, 0], d[:, 1], cage)
    assert np.array_equal(F, F2)


@pytest.mark.parametrize("hc", CASES)
@pytest.mark.parametrize("averaged", [False, True])
def test_tangent_stiffness_is_the_derivative_of_the_force(hc, averaged):
    rng = np.random.default_rng(2)
    for _ in range(10):
        d = rng.normal(scale=3e-5, size=2) + np.array([0.0, 4e-5])
        cage = rng.uniform(0, 2 * np.pi)

        def F(x, cage=cage):
            if averaged:
                return hc.averaged_force_and_stiffness(x[0], x[1])[0]
            return hc.force(x[0], x[1], cage)

        K = hc.averaged_force_and_stiffness(*d)[1] if averaged else hc.stiffness(d[0], d[1], cage)
        h = 1e-10
        K_fd = np.column_stack([(F(d + h * e) - F(d - h * e)) / (2 * h) for e in np.eye(2)])
        assert np.max(np.abs(K - K_fd)) <= 1e-5 * np.max(np.abs(K)) + 1e-3


@pytest.mark.parametrize("hc", CASES)
def test_cage_average_against_adaptive_quadrature(hc):
    n, c = hc.exponent, hc.radial_clearance
    ca = math.cos(hc.contact_angle)
    A = hc.Z * hc.K_n * ca ** (n + 1) / (2 * math.pi)
    for r in (abs(c) * 1.7 + 1e-6, 3e-5, 1e-4):
        phi0 = math.acos(max(-1.0, min(1.0, c / r)))
        f = A * quad(lambda p, r=r: (r * math.cos(p) - c) ** n * math.cos(p), -phi0, phi0, epsabs=0, epsrel=1e-13)[0]
        k = (
            A
            * n
            * quad(
                lambda p, r=r: (r * math.cos(p) - c) ** (n - 1) * math.cos(p) ** 2,
                -phi0,
                phi0,
                epsabs=0,
                epsrel=1e-12,
                limit=200,
            )[0]
        )
        ang = 0.3
        F, K = hc.averaged_force_and_stiffness(r * math.cos(ang), r * math.sin(ang))
        assert abs(np.hypot(*F) - f) <= 1e-10 * f
        e = np.array([math.cos(ang), math.sin(ang)])
        t = np.array([-e[1], e[0]])
        assert abs(e @ K @ e - k) <= 1e-8 * k  # radial: f'(r)
        assert abs(t @ K @ t - f / r) <= 1e-10 * f / r  # tangential: f(r) / r
        # and the brute-force average over many cage positions converges to it
        Fs, _ = hc.averaged_force_sampled(r * math.cos(ang), r * math.sin(ang), 4000)
        assert np.max(np.abs(Fs - F)) <= 1e-6 * f


def test_averaged_bearing_is_isotropic():
    hc = CASES[1]
    r = 4e-5
    angles = np.linspace(0, 2 * np.pi, 13)
    F, _ = hc.averaged_force_and_stiffness(r * np.cos(angles), r * np.sin(angles))
    assert np.allclose(np.hypot(F[:, 0], F[:, 1]), np.hypot(*F[0]), rtol=1e-13)
    unit = F / np.hypot(F[:, 0], F[:, 1])[:, None]
    assert np.allclose(unit, np.column_stack([np.cos(angles), np.sin(angles)]), atol=1e-13)


def test_clearance_and_homogeneity():
    hc = HertzContact(8, 1e10, 1.5, 10e-6)
    assert np.all(hc.force(9e-6, 0.0, np.linspace(0, 1, 5)) == 0)  # inside the clearance: no force
    z = HertzContact(8, 1e10, 1.5, 0.0)
    d = np.array([2e-5, 3e-5])
    for lam in (0.5, 2.0, 7.0):
        assert np.allclose(z.force(*(lam * d), 0.3), lam**1.5 * z.force(*d, 0.3), rtol=1e-13)


def test_stribeck_zero_clearance_maximum_element_load():
    # Stribeck: Q_max = 4.37 F_r / Z for a zero-clearance ball bearing (many elements)
    hc = HertzContact(40, 1e10, 1.5, 0.0)
    Fr = 9000.0
    from scipy.optimize import brentq

    s = brentq(lambda y: hc.force(0.0, y, math.pi / 2)[1] - Fr, 1e-9, 1e-3, xtol=1e-16)
    q_max = hc.K_n * s**1.5
    assert abs(q_max * hc.Z / Fr - 4.37) < 0.01


def test_bad_contact_constants_are_refused():
    with pytest.raises(InputError, match="nonlinear.Z"):
        HertzContact(2, 1e10)
    with pytest.raises(InputError, match="exponent"):
        HertzContact(8, 1e10, 0.9)
    with pytest.raises(InputError, match="K_n"):
        HertzContact(8, -1.0)
    with pytest.raises(InputError, match="contact_angle"):
        HertzContact(8, 1e10, 1.5, 0.0, 2.0)
