"""Load distribution, equilibrium and tangent stiffness of a rolling bearing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import root
from scipy.special import gamma

from rbh.bearing.distribution import analyse, sweep_stiffness
from rbh.bearing.rolling import RollingBearing


def ball(Z=9, D=21e-3, dm=95e-3, clearance=0.0, alpha=0.0):
    return RollingBearing("ball", Z, D, dm, clearance=clearance, contact_angle=alpha)


def roller(Z=16, D=12.5e-3, dm=85e-3, clearance=0.0):
    return RollingBearing("roller", Z, D, dm, clearance=clearance, roller_length=13.2e-3)


def stribeck_limit(n):
    """Z Q_max / Q for Z -> infinity at zero clearance: pi / int_0^{pi/2} cos^(n+1)."""
    p = n + 1
    integral = math.sqrt(math.pi) / 2 * gamma((p + 1) / 2) / gamma(p / 2 + 1)
    return math.pi / integral


def test_stribeck_constant_for_many_balls_and_rollers():
    assert stribeck_limit(1.5) == pytest.approx(4.37, abs=5e-3)  # Stribeck's 4.37
    assert stribeck_limit(10 / 9) == pytest.approx(4.08, abs=5e-3)  # the line-contact 4.08
    Q = 5000.0
    b = RollingBearing("ball", 200, 1e-3, 100e-3)
    q = analyse(b, [0, Q], samples=1).q_max
    assert q * 200 / Q == pytest.approx(stribeck_limit(1.5), rel=1e-3)
    r = RollingBearing("roller", 200, 1e-3, 100e-3, roller_length=1e-3)
    assert analyse(r, [0, Q], samples=1).q_max * 200 / Q == pytest.approx(stribeck_limit(10 / 9), rel=1e-3)
    # with a contact angle: Q_max = 4.37 Q / (Z cos alpha)
    a = RollingBearing("ball", 200, 1e-3, 100e-3, contact_angle=math.radians(30))
    qa = analyse(a, [0, Q], samples=1).q_max
    assert qa * 200 * math.cos(math.radians(30)) / Q == pytest.approx(stribeck_limit(1.5), rel=1e-3)


@pytest.mark.parametrize("Z", [8, 9, 12, 17])
def test_stribeck_discrete_sum_at_zero_clearance(Z):
    # element 0 on the load line: delta_j = delta_max cos psi_j, so Q = Q_max sum cos^(5/2) psi_j
    b = ball(Z=Z, D=8e-3, dm=95e-3)
    Q = 7000.0
    res = analyse(b, [0, Q], samples=1)
    c = np.cos(2 * np.pi * np.arange(Z) / Z)
    expected = Z / np.sum(np.where(c > 0, c, 0) ** 2.5)
    assert res.q_max * Z / Q == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("clearance", [0.0, 20e-6, -10e-6])
@pytest.mark.parametrize("make", [ball, roller])
def test_equilibrium_balances_the_load_and_agrees_with_scipy_root(make, clearance):
    b = make(clearance=clearance)
    rng = np.random.default_rng(1)
    loads = rng.uniform(-20e3, 20e3, size=(40, 2))
    cages = rng.uniform(0, 2 * np.pi, size=40)
    dx, dy = b.equilibrium(loads, cages)
    Fx, Fy = b.force(dx, dy, cages)
    scale = np.hypot(*loads.T)
    assert np.max(np.hypot(Fx + loads[:, 0], Fy + loads[:, 1]) / scale) < 1e-9
    for j in range(0, 40, 13):  # an independent solver on a few cases
        sol = root(
            lambda d, j=j: np.array(b.force(d[0], d[1], cages[j])) + loads[j],
            [dx[j] * 1.1, dy[j] * 0.9],
            method="hybr",
            options={"xtol": 1e-13},
        )
        assert np.hypot(*(np.array(b.force(*sol.x, cages[j])) + loads[j])) < 1e-8 * scale[j]
        assert np.hypot(*(sol.x - [dx[j], dy[j]])) < 1e-6 * np.hypot(dx[j], dy[j])


@pytest.mark.parametrize("clearance", [0.0, 15e-6, -8e-6])
@pytest.mark.parametrize("make", [ball, roller])
def test_tangent_stiffness_is_minus_the_force_jacobian(make, clearance):
    b = make(clearance=clearance)
    rng = np.random.default_rng(2)
    for _ in range(5):
        load = rng.uniform(-10e3, 10e3, 2)
        cage = rng.uniform(0, 2 * np.pi)
        dx, dy = b.equilibrium(load, cage)
        K = b.stiffness(dx, dy, cage)
        h = 1e-4 * math.hypot(dx, dy)
        J = np.empty((2, 2))
        for col, (ex, ey) in enumerate(((h, 0), (0, h))):
            fp = np.array(b.force(dx + ex, dy + ey, cage))
            fm = np.array(b.force(dx - ex, dy - ey, cage))
            J[:, col] = (fp - fm) / (2 * h)
        assert np.allclose(-J, K, rtol=2e-5, atol=2e-5 * np.abs(K).max())
        assert K[0, 1] == K[1, 0]
        assert np.all(np.linalg.eigvalsh(K) >= 0)


def test_symmetry_of_the_stiffness_matrix():
    b = ball(clearance=10e-6)
    res = analyse(b, [0, 9000.0], samples=64)
    # load along y with an element on the load line: mirror symmetry about y, k_xy = 0
    assert abs(res.stiffness[0, 1]) < 1e-9 * res.stiffness[1, 1]
    # and over a ball pass sampled symmetrically about the load line
    assert abs(res.mean_stiffness[0, 1]) < 1e-9 * res.mean_stiffness[1, 1]
    assert np.max(np.abs(res.pass_stiffness[:, 0, 1])) > 1e-4 * res.mean_stiffness[1, 1]  # but not pointwise
    # a load in the direction theta gives the stiffness rotated by theta
    theta = math.radians(37)
    R = np.array(
        [
            [math.cos(theta - math.pi / 2), -math.sin(theta - math.pi / 2)],
            [math.sin(theta - math.pi / 2), math.cos(theta - math.pi / 2)],
        ]
    )
    rot = analyse(b, 9000.0 * np.array([math.cos(theta), math.sin(theta)]), samples=64)
    assert np.allclose(
        rot.mean_stiffness, R @ res.mean_stiffness @ R.T, rtol=1e-8, atol=1e-6 * res.mean_stiffness[1, 1]
    )
    assert np.allclose(rot.loads, res.loads, rtol=1e-8)


def test_stiffness_scales_as_load_to_the_one_third_for_balls_at_zero_clearance():
    b = ball()
    k1 = analyse(b, [0, 1000.0]).mean_stiffness
    k8 = analyse(b, [0, 8000.0]).mean_stiffness
    assert np.allclose(k8, 2.0 * k1, rtol=1e-9, atol=1e-3)
    r = roller()
    k1 = analyse(r, [0, 1000.0]).mean_stiffness
    k1e5 = analyse(r, [0, 1e5]).mean_stiffness  # rollers: k ~ Q^((n-1)/n) = Q^0.1
    assert np.allclose(k1e5, 100.0**0.1 * k1, rtol=1e-9, atol=1e-3)
    k1 = analyse(b, [0, 1000.0]).mean_stiffness
    # a clearance breaks the power law: softer at the same load, and more so at light load
    c = ball(clearance=20e-6)
    kc1 = analyse(c, [0, 1000.0]).mean_stiffness[1, 1]
    kc8 = analyse(c, [0, 8000.0]).mean_stiffness[1, 1]
    assert kc1 < analyse(b, [0, 1000.0]).mean_stiffness[1, 1]
    assert kc8 / kc1 > 2.0


def test_preloaded_bearing_at_zero_load_is_isotropic_closed_form():
    for b in (ball(clearance=-10e-6, alpha=math.radians(15)), roller(clearance=-6e-6)):
        res = analyse(b, [0.0, 0.0], samples=4)
        n, ca = b.exponent, math.cos(b.contact_angle)
        k = n * b.K_n * (abs(b.radial_clearance) * ca) ** (n - 1) * ca * ca * b.Z / 2
        assert np.allclose(res.mean_stiffness, k * np.eye(2), rtol=1e-9, atol=1e-9 * k)
        assert res.load_zone["half_angle_deg"] == 180.0


def test_clearance_raises_q_max_and_narrows_the_load_zone():
    Q = 9000.0
    tight = analyse(ball(), [0, Q])
    loose = analyse(ball(clearance=40e-6), [0, Q])
    assert loose.q_max > tight.q_max
    assert tight.load_zone["half_angle_deg"] == pytest.approx(90.0)
    e = loose.displacement[1]
    assert loose.load_zone["half_angle_deg"] == pytest.approx(math.degrees(math.acos(20e-6 / e)), rel=1e-12)
    # elements outside the zone carry nothing; inside they do
    inside = np.cos(loose.angles - math.pi / 2) * e > 20e-6
    assert np.all(loose.loads[inside] > 0) and np.all(loose.loads[~inside] == 0)


def test_ball_pass_average_converges_and_sweep_matches_single_analyses():
    b = ball(clearance=10e-6)
    coarse = analyse(b, [0, 9000.0], samples=32).mean_stiffness
    fine = analyse(b, [0, 9000.0], samples=512).mean_stiffness
    assert np.allclose(coarse, fine, rtol=5e-3, atol=5e-3 * fine[1, 1])
    loads = np.stack([np.linspace(500, 2e4, 7) * 0.3, np.linspace(500, 2e4, 7)], axis=1)
    swept = sweep_stiffness(b, loads)
    for j, load in enumerate(loads):
        assert np.allclose(swept[j], analyse(b, load).mean_stiffness, rtol=1e-10)


def test_force_and_stiffness_are_vectorised_over_any_shape():
    b = ball(clearance=5e-6)
    t = np.linspace(0, 1, 1000)
    dx = 1e-6 * np.sin(40 * t)
    dy = 3e-5 + 1e-6 * np.cos(40 * t)
    cage = 2 * np.pi * 25 * t
    Fx, Fy = b.force(dx, dy, cage)
    assert Fx.shape == Fy.shape == (1000,)
    assert b.stiffness(dx, dy, cage).shape == (1000, 2, 2)
    grid = b.stiffness(np.zeros((4, 1)), np.full((4, 1), 3e-5), np.linspace(0, 1, 5)[None, :])
    assert grid.shape == (4, 5, 2, 2)
    # each entry equals the scalar evaluation
    j = 321
    Fj = b.force(float(dx[j]), float(dy[j]), float(cage[j]))
    assert Fx[j] == pytest.approx(float(Fj[0]), rel=1e-14) and Fy[j] == pytest.approx(float(Fj[1]), rel=1e-14)
