"""Modal analysis in the hard cases: non-symmetric K, overdamping on the iterated path,
wide spectra, unstable systems, no oscillatory mode at all.

References are independent of the implementation: closed forms, characteristic
polynomials built with numpy.polynomial (roots Newton-polished on the polynomial),
and scipy.linalg.eigvals of the general problem.
"""

import json
import warnings

import numpy as np
import numpy.polynomial.polynomial as P
import pytest
import scipy.linalg

import rbh
from rbh.analysis.modal import _Track, _align_degenerate, _share_out, modal
from rbh.errors import RbhWarning
from rbh.system import Coefficient2x2, Link, System

from helpers import one_dof

MI, MO, KB, CB = 140.0, 115.0, 1.0833e8, 4926.0


def paper(**over):
    return rbh.load_machine("paper", over).system()


def polish(coefs, roots, steps=6):
    """Newton steps on the polynomial (ascending coefficients): an accurate reference root."""
    d = P.polyder(coefs)
    r = np.array(roots, dtype=complex)
    for _ in range(steps):
        dp = P.polyval(r, d)
        ok = dp != 0
        r[ok] = r[ok] - P.polyval(r[ok], coefs) / dp[ok]
    return r


def chain_poly(mi, mo, kb, cb, kp, cp):
    """det(lambda^2 M + lambda C + K) of one direction of the 2-mass chain (ascending in lambda)."""
    a = [kb, cb, mi]
    d = [kb + kp, cb + cp, mo]
    return P.polysub(P.polymul(a, d), P.polymul([kb, cb], [kb, cb]))


def chain_roots(*args):
    c = chain_poly(*args)
    return polish(c, P.polyroots(c))


def support_effective(system, omega):
    """(k_p, c_p) of the support link at omega: storage stiffness, viscous + equivalent-viscous damping."""
    link = system.link("support")
    k = complex(link.stiffness(omega)[0, 0, 0])
    c = float(link.damping(omega)[0, 0, 0].real)
    return k.real, c + (k.imag / omega if omega > 0 else 0.0)


def undamped_chain(mi, mo, kb, kp):
    """omega^2 of the 2-mass chain: m_i m_o w^4 - (m_i (kb + kp) + m_o kb) w^2 + kb kp = 0 (stable forms)."""
    b = mi * (kb + kp) + mo * kb
    disc = np.sqrt(b * b - 4 * mi * mo * kb * kp + 0j)
    hi = (b + disc) / (2 * mi * mo)
    return np.array([kb * kp / (mi * mo * hi), hi])


# ----- 1. non-symmetric stiffness ---------------------------------------------------------------


def cross_mass(a, b, k=1.0e8, m=140.0, c=3.0e3, function=False, eta=0.0):
    """One mass on a bearing with cross stiffnesses k_xy = a, k_yx = b (outer ring fixed)."""
    K = np.array([[k * (1 + 1j * eta), a], [b, k * (1 + 1j * eta)]])
    if function:
        alpha = 2.0e4
        stiff = Coefficient2x2(function=lambda w: K.real[None] + alpha * w[:, None, None] * np.eye(2))
    else:
        stiff = Coefficient2x2(constant=K)
    link = Link("bearing", "i", "o", stiff, Coefficient2x2.diagonal(c))
    return System({"i": m, "o": 1.0}, [link], fixed=("o",))


@pytest.mark.parametrize("eta", [0.0, 0.05])  # 0: constant viscous path; 0.05: iterated (hysteretic) path
def test_non_symmetric_undamped_closed_form(eta):
    """K = [[k, a], [b, k]]: omega^2 = (k -+ sqrt(a b)) / m; eigh would give (k -+ a)/m or (k -+ b)/m."""
    a, b, k, m = 3.0e7, 1.2e7, 1.0e8, 140.0
    res = modal(cross_mass(a, b, eta=eta))
    ref = np.sqrt((k + np.array([-1, 1]) * np.sqrt(a * b)) / m) / (2 * np.pi)
    np.testing.assert_allclose([u.f_hz for u in res.undamped], ref, rtol=1e-10)
    assert res.circulatory and "non-conservative" in res.method
    assert res.to_dict()["circulatory"] is True
    K = np.array([[k, a], [b, k]])
    M = np.diag([m, m])
    for u in res.undamped:
        phi = np.array([u.shape["x_i"], u.shape["y_i"]])
        w2 = (2 * np.pi * u.f_hz) ** 2
        assert np.linalg.norm(K @ phi - w2 * M @ phi) <= 1e-9 * np.linalg.norm(K @ phi)
        assert phi @ M @ phi == pytest.approx(1.0, rel=1e-12)


def test_non_symmetric_frequency_dependent_undamped():
    """k(w) = k0 + alpha w with cross terms: m w^2 = k0 + alpha w -+ sqrt(a b) (a quadratic in w)."""
    a, b, k0, m, alpha = 3.0e7, 1.2e7, 1.0e8, 140.0, 2.0e4
    res = modal(cross_mass(a, b, function=True))
    got = [u.f_hz for u in res.undamped]
    for sign, f in zip((-1, 1), got, strict=True):
        kk = k0 + sign * np.sqrt(a * b)
        w = (alpha + np.sqrt(alpha**2 + 4 * m * kk)) / (2 * m)
        assert f == pytest.approx(w / (2 * np.pi), rel=1e-9)
    assert res.circulatory and "iterated" in res.method


@pytest.mark.parametrize("over", [{}, {"support.damping": "hysteretic"}])
def test_one_sided_cross_stiffness_matches_general_eigenproblem(over):
    """The reviewer's case k_xy = 1e9, k_yx = 0: eigvals(K, M) gives 68.00 x2 and 225.45 x2 Hz."""
    system = paper(**{"bearing.kxy": 1e9, **over})
    res = modal(system)
    K = system.K(0.0)[0].real
    ref = np.sort(np.sqrt(scipy.linalg.eigvals(K, system.M).real) / (2 * np.pi))
    np.testing.assert_allclose([u.f_hz for u in res.undamped], ref, rtol=1e-7)
    np.testing.assert_allclose(ref, [68.0012, 68.0012, 225.4528, 225.4528], atol=1e-3)
    # K is block-triangular in (x, y): the damped roots are those of the x chain, each twice (defective)
    lam = np.array([m.eigenvalue for m in res.modes])
    assert len(res.modes) == 4
    for m in res.modes:
        kp, cp = support_effective(system, abs(m.eigenvalue)) if over else support_effective(system, 0.0)
        roots = chain_roots(MI, MO, KB, CB, kp, cp)
        assert np.min(np.abs(roots - m.eigenvalue)) <= 1e-8 * abs(m.eigenvalue)
    assert abs(lam[0] - lam[1]) <= 1e-6 * abs(lam[0]) and abs(lam[2] - lam[3]) <= 1e-6 * abs(lam[2])
    assert any("defective" in n for n in res.notes)


def test_symmetric_stiffness_keeps_mass_orthonormal_shapes():
    res = modal(paper(**{"bearing.kxy": 2e7, "bearing.kyx": 2e7}))
    assert not res.circulatory and "non-conservative" not in res.method
    M = np.diag([MI, MI, MO, MO])
    phi = np.array([[u.shape[d] for d in ("x_i", "y_i", "x_o", "y_o")] for u in res.undamped]).T
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(4), atol=1e-10)


# ----- 2. overdamping on the iterated path --------------------------------------------------------


def test_iterated_path_does_not_invent_modes_when_a_start_is_overdamped():
    """Hysteretic support, c_b = 1e7: two modes (x, y) and four real roots, not four copies of 73.5 Hz."""
    system = paper(**{"support.damping": "hysteretic", "bearing.c": 1e7})
    cb = 1e7
    res = modal(system)
    assert len(res.modes) == 2
    shapes = [(abs(m.shape["x_i"]), abs(m.shape["y_i"])) for m in res.modes]
    assert sorted(np.argmax(s) for s in shapes) == [0, 1]  # one x mode, one y mode
    for m in res.modes:
        w = abs(m.eigenvalue)
        roots = chain_roots(MI, MO, KB, cb, *support_effective(system, w))
        j = np.argmin(np.abs(roots - m.eigenvalue))
        assert abs(roots[j] - m.eigenvalue) <= 1e-9 * w  # a root of the characteristic polynomial at w ...
        assert abs(roots[j]) == pytest.approx(w, rel=1e-9)  # ... at its own frequency
        assert m.f_n_hz == pytest.approx(73.52, abs=0.01)
    # the upper start (225.45 Hz) is overdamped there: its two real roots per direction
    w_up = 2 * np.pi * max(u.f_hz for u in res.undamped)
    roots = chain_roots(MI, MO, KB, cb, *support_effective(system, w_up))
    real = np.sort(-roots[np.abs(roots.imag) <= 1e-9 * np.abs(roots)].real)
    assert real.size == 2
    np.testing.assert_allclose(res.overdamped_rates, np.repeat(real, 2), rtol=1e-9)
    assert res.stable and not res.unstable


def test_constant_viscous_overdamping_matches_polynomial():
    """c_b = 3e5 (the constant-viscous path the iterated one must agree with in kind)."""
    system = paper(**{"bearing.c": 3e5})
    res = modal(system)
    kp, cp = support_effective(system, 0.0)
    roots = chain_roots(MI, MO, KB, 3e5, kp, cp)
    real = np.sort(-roots[np.abs(roots.imag) <= 1e-9 * np.abs(roots)].real)
    osc = roots[roots.imag > 1e-9 * np.abs(roots)]
    assert len(res.modes) == 2 and osc.size == 1
    np.testing.assert_allclose([m.eigenvalue for m in res.modes], [osc[0], osc[0]], rtol=1e-9)
    np.testing.assert_allclose(res.overdamped_rates, np.repeat(real, 2), rtol=1e-9)


@pytest.mark.parametrize("eta", [0.0, 0.3])
def test_overdamped_one_dof_closed_form(eta):
    """zeta > 1: roots -zeta w +- w sqrt(zeta^2 - 1); with eta the loss adds eta k / w_n (iterated path)."""
    m, k, c = 140.0, 1.0e8, 3.0e5
    wn = np.sqrt(k / m)
    zeta = (c + eta * k / wn) / (2 * np.sqrt(k * m))
    assert zeta > 1
    fast = zeta * wn + wn * np.sqrt(zeta**2 - 1)
    slow = wn**2 / fast  # the product of the two roots is w_n^2 (no cancellation)
    res = modal(one_dof(m, k, c, hysteretic_eta=eta))
    assert res.modes == []
    np.testing.assert_allclose(res.overdamped_rates, [slow, slow, fast, fast], rtol=1e-9)
    assert ("iterated" in res.method) == (eta > 0)


def test_two_starts_never_share_one_root():
    """Two starts ending on one root: the better-matching keeps it, the other is lost (not a copy).

    A defective pair (two equal roots, one shape) is two roots: both starts keep one each.
    """
    M = np.eye(2)
    lam = 1j * 400.0
    v = np.array([1.0, 0.2], complex)

    def one(omega):  # one root near lam
        return np.array([lam, -lam]), np.array([[1.0, 1.0], [0.2, 0.2]], complex), [0], 0.0

    def two(omega):  # a defective pair: two roots, (nearly) one shape
        return (np.array([lam, lam * (1 + 1e-12)]), np.array([[1.0, 1.0], [0.2, 0.2 + 1e-9]], complex), [0, 1], 0.0)

    a = _Track(0, lam, v, 400.0, 3)
    b = _Track(1, lam, np.array([1.0, 0.5], complex), 400.0, 3)
    _share_out([a, b], one, M, 0.5)
    assert not a.lost and b.lost
    c, d = _Track(0, lam, v, 400.0, 3), _Track(1, lam, v, 400.0, 3)
    _share_out([c, d], two, M, 0.5)
    assert not c.lost and not d.lost and {c.s, d.s} == {lam, lam * (1 + 1e-12)}


def test_cli_iterated_overdamped(cli):
    r = cli("modal", "paper", "--set", "support.damping=hysteretic", "--set", "bearing.c=1e7", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert len(d["modes"]) == 2 and len(d["overdamped_decay_rates_1_per_s"]) == 4
    assert d["stable"] is True


# ----- 3. wide spectrum: degenerate-root alignment --------------------------------------------------


@pytest.mark.parametrize("over", [{}, {"support.damping": "hysteretic"}])
def test_tiny_housing_mass_wide_spectrum(over):
    """m_o = 1e-9 kg: eigenvalues span 1e10; no crash, the low pair is pure x / pure y and right."""
    mo = 1e-9
    system = paper(**{"masses.m_o": mo, **over})
    res = modal(system)
    assert len(res.modes) == 2
    for m in res.modes:
        xs, ys = abs(m.shape["x_i"]), abs(m.shape["y_i"])
        assert min(xs, ys) <= 1e-9 * max(xs, ys)
        w = abs(m.eigenvalue)
        roots = chain_roots(MI, mo, KB, CB, *support_effective(system, w if over else 0.0))
        # eig of the state matrix (entries up to 1e17) resolves the small roots to ~1e-7 relative here
        assert np.min(np.abs(roots - m.eigenvalue)) <= 1e-6 * w
    kp = support_effective(system, 2 * np.pi * res.undamped[0].f_hz)[0]
    f_ref = np.sqrt(undamped_chain(MI, mo, KB, kp).real) / (2 * np.pi)
    # eigh resolves the low roots of this graded problem to ~eps max/min ~ 1e-4 relative, no better
    np.testing.assert_allclose([u.f_hz for u in res.undamped[:2]], [f_ref[0]] * 2, rtol=1e-4)
    np.testing.assert_allclose([u.f_hz for u in res.undamped[2:]], [f_ref[1]] * 2, rtol=1e-9)
    assert len(res.overdamped_rates) == 4


def test_align_degenerate_is_relative_per_eigenvalue():
    """Distinct close low roots beside a huge one are not mixed; a true pair is aligned; no group > rows."""
    c, s = np.cos(0.3), np.sin(0.3)
    V = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    # gap 1e3: far above rtol |lambda| (0.1) and the round-off floor 8 eps 1e17 = 178, but below the
    # old rtol max|lambda| = 1e10, which rotated these two resolved shapes to the DOFs
    lam = np.array([1.0e6, 1.0e6 + 1.0e3, 1.0e17])
    _, out = _align_degenerate(lam, V)
    np.testing.assert_array_equal(out, V)
    lam2 = np.array([1.0e6, 1.0e6 + 1.0e-2, 1.0e17])
    _, out2 = _align_degenerate(lam2, V)
    np.testing.assert_allclose(out2[:2, :2], np.eye(2), atol=1e-12)
    lam3 = np.zeros(4)
    V3 = np.array([[1.0, 0.0, 1.0, 1.0], [0.0, 1.0, 1.0, -1.0]])
    _, out3 = _align_degenerate(lam3, V3)  # four equal roots, two rows: no LinAlgError
    assert np.all(np.isfinite(out3))


# ----- 4. unstable systems -------------------------------------------------------------------------


def test_indefinite_stiffness_is_reported_unstable():
    """k_xy = k_yx = a > k_b: in u = (x + y)/sqrt2, v = (x - y)/sqrt2 the chain decouples; v has k_b - a < 0."""
    a = 2e8
    system = paper(**{"bearing.kxy": a, "bearing.kyx": a})
    with pytest.warns(RbhWarning, match="unstable"):
        res = modal(system)
    kp, cp = support_effective(system, 0.0)
    roots_v = chain_roots(MI, MO, KB - a, CB, kp, cp)
    grow = roots_v[(np.abs(roots_v.imag) <= 1e-9 * np.abs(roots_v)) & (roots_v.real > 0)].real
    assert grow.size == 1
    assert not res.stable and len(res.unstable) == 1
    u = res.unstable[0]
    assert u.kind == "divergence" and u.problem == "damped"
    assert u.growth_rate == pytest.approx(grow[0], rel=1e-9)
    assert all(r > 0 for r in res.overdamped_rates)  # the growing root is not a decay rate
    # undamped: omega^2 < 0 of the v chain is reported unstable, never as a 0 Hz mode
    w2_v = undamped_chain(MI, MO, KB - a, kp)
    neg = w2_v.real[w2_v.real < 0]
    assert len(res.undamped_unstable) == 1 and neg.size == 1
    assert res.undamped_unstable[0].omega_squared.real == pytest.approx(neg[0], rel=1e-9)
    assert res.undamped_unstable[0].growth_rate == pytest.approx(np.sqrt(-neg[0]), rel=1e-9)
    assert len(res.undamped) == 3 and min(m.f_hz for m in res.undamped) > 1.0
    d = json.loads(res.to_json())
    assert d["stable"] is False and d["unstable"][0]["kind"] == "divergence"
    assert "UNSTABLE" in res.summary()


def test_indefinite_stiffness_iterated_path():
    a = 2e8
    system = paper(**{"bearing.kxy": a, "bearing.kyx": a, "support.damping": "hysteretic"})
    with pytest.warns(RbhWarning, match="unstable"):
        res = modal(system)
    kp, cp = support_effective(system, 0.0)  # a divergence is static: coefficients at 0 Hz
    roots_v = chain_roots(MI, MO, KB - a, CB, kp, cp)
    grow = roots_v[(np.abs(roots_v.imag) <= 1e-9 * np.abs(roots_v)) & (roots_v.real > 0)].real
    assert len(res.unstable) == 1 and res.unstable[0].growth_rate == pytest.approx(grow[0], rel=1e-9)
    assert len(res.modes) == 3 and len(res.undamped) == 3 and len(res.undamped_unstable) == 1


def test_circulatory_flutter_closed_form():
    """K = [[k, a], [-a, k]], C = c I: (m l^2 + c l + k)^2 + a^2 = 0; a large enough makes one root grow."""
    m, k, c, a = 140.0, 1.0e8, 3.0e3, 3.0e7
    system = cross_mass(a, -a, k=k, m=m, c=c)
    with pytest.warns(RbhWarning, match="flutter"):
        res = modal(system)
    q = [k, c, m]
    poly = P.polyadd(P.polymul(q, q), [a * a])
    roots = polish(poly, P.polyroots(poly))
    up = roots[(roots.imag > 0) & (roots.real > 0)]
    assert up.size == 1
    assert len(res.unstable) == 1 and res.unstable[0].kind == "flutter"
    assert abs(res.unstable[0].eigenvalue - up[0]) <= 1e-9 * abs(up[0])
    flutter = [md for md in res.modes if md.zeta < 0]
    assert len(flutter) == 1 and flutter[0].zeta == pytest.approx(-up[0].real / abs(up[0]), rel=1e-9)
    # undamped problem: omega^2 = (k -+ i a) / m, one growing oscillation per conjugate pair
    assert res.undamped == [] and len(res.undamped_unstable) == 1
    w2 = (k - 1j * a) / m
    assert res.undamped_unstable[0].omega_squared == pytest.approx(w2, rel=1e-10)
    assert res.undamped_unstable[0].growth_rate == pytest.approx(abs(np.sqrt(w2).imag), rel=1e-10)


@pytest.mark.parametrize("factor", [0.99, 1.01])
def test_circulatory_stability_threshold(factor):
    """m l^2 + c l + k -+ i a = 0 has a root on the imaginary axis when c sqrt(k/m) = a (closed form)."""
    m, k, a = 140.0, 1.0e8, 3.0e7
    c = factor * a / np.sqrt(k / m)
    with pytest.warns(RbhWarning) as record:
        res = modal(cross_mass(a, -a, k=k, m=m, c=c))
    assert res.stable == (factor > 1)
    assert len(res.undamped_unstable) == 1  # the undamped problem flutters either way
    assert ("the damping stabilises" in str(record[0].message)) == (factor > 1)


def test_stable_systems_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", RbhWarning)
        res = modal(paper())
    assert res.stable and res.to_dict()["stable"] is True and not res.undamped_unstable


def test_cli_unstable(cli):
    r = cli("modal", "paper", "--set", "bearing.kxy=2e8", "--set", "bearing.kyx=2e8")
    assert r.returncode == 0, r.stderr
    assert "UNSTABLE" in r.stdout and "unstable" in r.stderr
    assert "undamped: 0.0000" not in r.stdout and "nan" not in r.stdout.lower()


# ----- 5. no oscillatory mode ---------------------------------------------------------------------


def test_no_oscillatory_modes_outputs(tmp_path):
    """Rigid support, c_b = 1e9: m_i on (k_b, c_b), zeta = 4e4; plot, CSV and summary still work."""
    c = 1e9
    res = modal(paper(**{"support.type": "rigid", "bearing.c": c}))
    wn = np.sqrt(KB / MI)
    zeta = c / (2 * np.sqrt(KB * MI))
    fast = zeta * wn + wn * np.sqrt(zeta**2 - 1)
    slow = wn**2 / fast
    assert res.modes == []
    np.testing.assert_allclose(res.overdamped_rates, [slow, slow, fast, fast], rtol=1e-7)
    res.plot(tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 0
    header, rows = res.csv_rows()
    assert rows == [] and "|x_i|" in header and "|y_o|" in header
    assert "no oscillatory modes" in res.summary()


def test_cli_no_oscillatory_modes(cli, tmp_path):
    r = cli(
        "modal",
        "paper",
        "--set",
        "support.type=rigid",
        "--set",
        "bearing.c=1e9",
        "--plot",
        tmp_path / "m.png",
        "--csv",
        tmp_path / "m.csv",
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "m.png").exists() and (tmp_path / "m.csv").read_text().startswith("mode,f_n_hz")
