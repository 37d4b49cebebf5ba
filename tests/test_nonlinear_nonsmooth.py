"""Stability, continuation and bifurcations where contacts open and close (issue 14), and the size bounds.

Independent references: finite-difference monodromy from plain time
integrations (no variational equations), the closed-form fold of the
one-harmonic Duffing balance, and time integration of the symmetric
whirling system after its branch point (of the bearing model there: rbh's
own DOP853 loop on the transient equations, tests/orbit_reference.py).
"""

import math

import numpy as np
import pytest

import rbh
from rbh.errors import InputError
from rbh.nonlinear import build_model
from rbh.nonlinear.continuation import continue_branch, refine_fold, switch_branch
from rbh.nonlinear.hbm import HarmonicBalance, default_time_samples
from rbh.nonlinear.integrator import integrate_piecewise
from rbh.nonlinear.response import aliasing, extended_det_signs, harmonic_balance_problem
from rbh.nonlinear.shooting import shoot
from rbh.nonlinear.stability import STABILITY_TOL, bifurcations, stability
from rbh.nonlinear.transient import integrate

from pathlib import Path

FORCED = Path(__file__).resolve().parents[1] / "examples" / "hbm_forced_clearance.toml"

# ----- a unilateral-spring 2-DOF: m2 hits a linear spring k_c beyond a gap (contact on one side only) -------
M2 = np.eye(2)
K2 = np.array([[2.0, -1.0], [-1.0, 1.0]])
C2 = 0.02 * K2 + 0.01 * M2
KC, GAP, F2 = 4.0, 0.3, 0.1


def _contact(q, tau):
    x = q[..., 1] - GAP
    f = np.zeros_like(q)
    f[..., 1] = KC * np.maximum(x, 0)
    Kt = np.zeros(q.shape + (2,))
    Kt[..., 1, 1] = KC * (x > 0)
    return f, Kt


def unilateral(H=7):
    return HarmonicBalance(
        M2, C2, K2, _contact, H, P0=np.array([F2, 0.0]), switching=lambda q, tau: (q[..., 1] - GAP)[..., None]
    )


@pytest.fixture(scope="module")
def unilateral_branch():
    hb = unilateral()
    return hb, continue_branch(hb, hb.linear_guess(0.2, np.zeros(2)), 0.2, 2.0, x_ref=1.0, f_ref=F2)


def test_continuation_passes_contact_onset_with_default_settings(unilateral_branch):
    hb, br = unilateral_branch
    assert br.stopped == "reached the end frequency" and br.omega[-1] == 2.0
    assert br.extra["kinks_hz"], "the corner at contact onset is recorded"
    # regression: without kink detection the fixed 20 deg tangent limit stops the curve at contact onset
    with pytest.warns(rbh.errors.RbhWarning):
        stuck = continue_branch(hb, hb.linear_guess(0.2, np.zeros(2)), 0.2, 2.0, x_ref=1.0, f_ref=F2, kinks=False)
    assert stuck.omega[-1] < 1.0
    # the corner is a contact onset: the orbit just before it does not reach the gap, just after it does
    f_kink = br.extra["kinks_hz"][0]
    i = int(np.argmin(np.abs(br.omega / 2 / np.pi - f_kink)))
    q = hb.to_time(br.X[i - 2].reshape(hb.nc, hb.n))
    assert q[:, 1].max() < GAP + 1e-3


def _fd_monodromy(hb, y0, w, eps=1e-6):
    """Monodromy by finite differences of plain time integrations (independent of the variational equations)."""
    T = 2 * np.pi / w

    def flow(y):
        sol = integrate(
            M2,
            C2,
            K2,
            lambda t, q: _contact(q, 0.0)[0],
            lambda t: np.array([F2 * np.cos(w * t), 0.0]),
            y,
            T,
            rtol=1e-11,
            atol=1e-13,
        )
        return sol.y[:, -1]

    cols = [(flow(y0 + eps * e) - flow(y0 - eps * e)) / (2 * eps) for e in np.eye(4)]
    return np.column_stack(cols)


def test_shooting_monodromy_matches_finite_differences_of_time_integration(unilateral_branch):
    hb, br = unilateral_branch
    changes = hb.contact_changes(br.X)
    i = int(np.flatnonzero(changes)[len(np.flatnonzero(changes)) // 2])
    r = shoot(hb, br.X[i], br.omega[i])
    assert r.converged and r.events >= 2  # the contact closes and opens once per period at least
    # eps = 1e-5: with 1e-6 the differences of the flows (rtol 1e-11, event location) scatter the multipliers
    # by up to 2e-3 between neighbouring start states; 1e-5 is converged to ~5e-6
    Phi = _fd_monodromy(hb, r.y0, br.omega[i], eps=1e-5)
    mu_fd = np.sort_complex(np.linalg.eigvals(Phi))
    assert np.max(np.abs(np.sort_complex(r.multipliers) - mu_fd)) < 1e-4


def test_labels_agree_with_shooting_where_they_are_not_clear_cut(unilateral_branch):
    hb, br = unilateral_branch
    X, w = br.X[::6], br.omega[::6]
    st = stability(hb, X, w)
    assert set(st.method) == {"hb-monodromy", "shooting"}
    assert all(st.contact_changes[i] for i, m in enumerate(st.method) if m == "shooting")
    # the points nearest the unit circle that the policy left to the HBM monodromy: shooting agrees
    left = [i for i in np.argsort(np.abs(st.hb_max - 1)) if st.method[i] == "hb-monodromy" and st.contact_changes[i]]
    for i in left[:3]:
        mu = abs(shoot(hb, X[i], w[i]).multipliers[0])
        assert (mu <= 1 + STABILITY_TOL) == st.stable[i]


@pytest.mark.slow
def test_labels_agree_with_shooting_on_every_contact_changing_point(unilateral_branch):
    hb, br = unilateral_branch
    st = stability(hb, br.X, br.omega)
    changing = np.flatnonzero(st.contact_changes)
    # every 5th contact-changing point (the full set, 347 points, costs minutes of shooting); the labels
    # within 0.05 of the unit circle are shooting's own, so an even spread over the branch tests the rest
    check = changing[::5]
    assert check.size >= 60
    for i in check:
        mu = abs(shoot(hb, br.X[i], br.omega[i]).multipliers[0])
        assert (mu <= 1 + STABILITY_TOL) == st.stable[i], br.omega[i]


# ----- folds refined -------------------------------------------------------------------------------------
def test_fold_refined_to_the_closed_form_fold_of_the_one_harmonic_duffing():
    from scipy.optimize import fsolve

    k3, F, c = 0.1, 0.1, 0.02

    def g(q, tau):
        return k3 * q**3, (3 * k3 * q**2)[..., None]

    hb = HarmonicBalance([[1.0]], [[c]], [[1.0]], g, 1, P0=np.array([F]))
    br = continue_branch(hb, hb.linear_guess(0.5, np.zeros(1)), 0.5, 2.0, x_ref=1.0, f_ref=F)
    turns = [i for i in range(1, len(br.omega)) if br.tangent[i - 1, -1] * br.tangent[i, -1] < 0]
    assert len(turns) == 2

    def G(A, w):  # F^2 = A^2 [(1 - w^2 + 3/4 k3 A^2)^2 + (c w)^2]
        return A**2 * ((1 - w**2 + 0.75 * k3 * A**2) ** 2 + (c * w) ** 2) - F**2

    h = 1e-6  # finite-difference step of dG/dA (the same for every fold)
    for i in turns:
        X, w = refine_fold(hb, br, i)
        A = math.hypot(X[1], X[2])
        ref = fsolve(lambda z: [G(z[0], z[1]), (G(z[0] + h, z[1]) - G(z[0] - h, z[1])) / (2 * h)], [A, w], xtol=1e-13)
        assert abs(w - ref[1]) < 1e-7 * ref[1]
        assert abs(br.omega[i] - ref[1]) > 10 * abs(w - ref[1])  # the nearest point is farther


def test_example_fold_is_refined():
    model = build_model(rbh.load_machine(FORCED))
    r = rbh.nonlinear.frequency_response(model, 60, 63, 7, progress=False, h_check=0)
    folds = [b for b in r.bifurcation_points if b["kind"] == "fold"]
    assert len(folds) == 2 and all(b.get("refined") for b in folds)
    lower = min(folds, key=lambda b: b["f_hz"])
    upper = max(folds, key=lambda b: b["f_hz"])
    # turning points: the refined frequencies bound the points around them
    near = r.f_hz[lower["index"] - 3 : lower["index"] + 3]
    assert (
        lower["f_hz"] <= near.min() + 1e-9
        and upper["f_hz"] >= r.f_hz[upper["index"] - 3 : upper["index"] + 3].max() - 1e-9
    )
    # issue 14: shooting puts the lower fold at 61.3180 Hz (the nearest point said 61.3268)
    assert abs(lower["f_hz"] - 61.3180) < 3e-4


# ----- branch points named and followed -------------------------------------------------------------------
def _whirl(H=5):
    """Isotropic cubic radial spring (k3 |q|^2 q) forced along x: planar motion loses stability to whirling."""
    k3 = 0.5

    def g(q, tau):
        r2 = np.sum(q**2, axis=-1)[..., None]
        return k3 * r2 * q, k3 * (r2[..., None] * np.eye(2) + 2 * q[..., :, None] * q[..., None, :])

    return HarmonicBalance(np.eye(2), 0.02 * np.eye(2), np.eye(2), g, H, P0=np.array([0.05, 0.0])), g


@pytest.mark.slow  # branch switching and time integration of the asymmetric orbit
def test_symmetry_breaking_is_a_branch_point_and_its_branch_equals_time_integration():
    hb, g = _whirl()
    br = continue_branch(hb, hb.linear_guess(0.5, np.zeros(2)), 0.5, 2.0, x_ref=1.0, f_ref=0.05)
    st = stability(hb, br.X, br.omega)
    ds = extended_det_signs(hb, br)
    flags = bifurcations(st.multipliers, br.tangent[:, -1], ds)
    bps = [i for i, f in enumerate(flags) if f == "branch-point"]
    assert bps
    i = bps[0]
    # no turn there, the extended determinant changes sign, and a real multiplier passes +1
    assert br.tangent[i - 1, -1] * br.tangent[i, -1] > 0 and ds[i - 1] * ds[i] < 0
    crossing = [m for m in st.multipliers[i] if abs(m) > 1 + STABILITY_TOL] or [
        m for m in st.multipliers[i - 1] if abs(m) > 1 + STABILITY_TOL
    ]
    assert abs(crossing[-1].imag) < 1e-6 and crossing[-1].real > 0
    # the old label: a "fold" where the curve does not turn
    assert bifurcations(st.multipliers)[i] == "fold"
    b2 = switch_branch(hb, br, i, 0.5, 2.0, max_points=300)
    Ay = hb.harmonic_amplitudes(b2.X)[:, 1, 1]
    assert Ay.max() > 0.3  # the asymmetric (whirling) branch
    w = 1.1
    T = 2 * np.pi / w

    def run(y0, periods):
        """q (2, 129) over the last of ``periods`` periods: rbh's DOP853 loop (tests/test_nonlinear_integrator.py),
        the tolerances of rbh.nonlinear.transient.integrate (rtol 1e-10, atol 1e-12 of the start's size)."""

        def rhs(t, y):
            q, v = y[:2], y[2:]
            return np.concatenate([v, np.array([0.05 * np.cos(w * t), 0.0]) - g(q, 0)[0] - 0.02 * v - q])

        # (a first trial step of a 64th of the period: one of the whole span overflows the cubic law)
        kw = {"rtol": 1e-10, "atol": 1e-12 * max(float(np.max(np.abs(y0[:2]))), 1e-6), "h0": T / 64}
        head = integrate_piecewise(rhs, 0.0, (periods - 1) * T, y0, **kw)
        tail = integrate_piecewise(rhs, (periods - 1) * T, periods * T, head.y, dense=True, **kw)
        ((_, _, dense),) = tail.segments
        return dense(np.linspace((periods - 1) * T, periods * T, 129))

    # the planar solution past the branch point: a lateral nudge of 1e-6 grows (time integration)
    j = [p for p in range(1, len(br.omega)) if (br.omega[p - 1] - w) * (br.omega[p] - w) <= 0][0]
    Xp, _ = hb.solve(br.X[j], w, 1.0, 0.05)
    q0, v0 = hb.state_at(Xp, w)
    grown = np.max(np.abs(run(np.concatenate([q0 + [0, 1e-6], v0]), 40)[1]))
    assert grown > 1e-4
    # the asymmetric solution at that frequency is the steady state time integration returns to
    p = [p for p in range(1, len(b2.omega)) if (b2.omega[p - 1] - w) * (b2.omega[p] - w) <= 0][0]
    Xa, _ = hb.solve(b2.X[p], w, 1.0, 0.05)
    a_hbm = hb.peak_amplitudes(Xa)
    assert a_hbm[1] > 0.3 and np.all(np.abs(stability(hb, Xa, w).multipliers) < 1)
    qa, va = hb.state_at(Xa, w)
    a_ti = np.ptp(run(1.02 * np.concatenate([qa, va]), 300), axis=1) / 2
    assert np.max(np.abs(a_ti - a_hbm)) / np.max(a_hbm) < 1e-3


@pytest.fixture(scope="module")
def rigid_20kn():
    model = build_model(rbh.load_machine(FORCED, [("support.type", "rigid"), ("forcing.0.amplitude", "20 kN")]))
    return model, rbh.nonlinear.frequency_response(model, 60, 200, 7, progress=False, h_check=0)


def test_rigid_support_20kn_names_branch_points_not_folds(rigid_20kn):
    """Issue 14: 'folds' were flagged at 71.6, 74.6, 87.6 and 129.1 Hz where the curve does not turn."""
    model, r = rigid_20kn
    bps = [b for b in r.bifurcation_points if b["kind"] == "branch-point"]
    assert len(bps) == 4
    assert np.allclose([b["f_hz"] for b in bps], [71.6, 74.6, 87.6, 129.1], atol=0.1)
    t = r.tangent[:, -1]
    for b in bps:  # no turn of the branch there
        assert t[b["index"] - 1] * t[b["index"]] > 0
    for b in r.bifurcation_points:
        if b["kind"] == "fold":
            assert t[b["index"] - 1] * t[b["index"]] < 0


def test_rigid_support_20kn_asymmetric_branch_is_followed(rigid_20kn):
    from rbh.nonlinear.response import branch_point_branch

    model, r = rigid_20kn
    i = [b["index"] for b in r.bifurcation_points if b["kind"] == "branch-point"][0]
    b2 = branch_point_branch(model, r, i, 60, 200, max_points=150, shooting=False)
    # lateral motion (x_i) where the symmetric branch has none
    assert b2.amplitude_of("x_i").max() > 1e-6 and r.amplitude_of("x_i").max() < 1e-12


# ----- AFT samples for rollers -----------------------------------------------------------------------------
def test_time_samples_adapt_to_the_roller_exponent():
    assert default_time_samples(7) == 64 and default_time_samples(7, 10 / 9) >= 256
    model = build_model(rbh.load_machine(FORCED, [("nonlinear.exponent", 10 / 9)]))
    q0 = model.static_equilibrium()
    Kt0 = model.bearing(q0)[1]
    w = 2 * np.pi * 68.0  # near the resonance, where contacts open and close along the orbit
    errs, alias = {}, {}
    ref = None
    for N in (2048, 64, default_time_samples(7, 10 / 9)):
        hb = harmonic_balance_problem(model, 7, n_time=N)
        X, _ = hb.solve(hb.linear_guess(w, q0, Kt0) if ref is None else ref[1], w, 1e-4, 1e4)
        a = hb.peak_amplitudes(X)[model.index("y_i")]
        if ref is None:
            ref = (a, X)
        errs[N], alias[N] = abs(a - ref[0]) / ref[0], aliasing(hb, X)
    N = default_time_samples(7, 10 / 9)
    assert harmonic_balance_problem(model, 7).n_time == N
    assert errs[N] < errs[64] / 3
    assert alias[64] > alias[N]


# ----- the 500 um clearance refusal names its cause ------------------------------------------------------------
def test_large_clearance_refusal_names_the_single_loaded_element():
    with pytest.raises(InputError) as e:
        build_model(rbh.load_machine(FORCED, [("nonlinear.clearance", "500 um")]))
    assert e.value.field == "nonlinear.clearance"
    assert "1 loaded element" in str(e.value) and "lateral" in str(e.value)


# ----- bounds (issue 15) ----------------------------------------------------------------------------------------
def test_huge_harmonic_balance_is_refused_before_allocating():
    with pytest.raises(InputError) as e:
        HarmonicBalance(np.eye(4), np.eye(4), np.eye(4), None, 100000)
    assert e.value.field == "harmonics"
    with pytest.raises(InputError) as e:
        HarmonicBalance(np.eye(4), np.eye(4), np.eye(4), None, 200, n_time=65536)
    assert e.value.field == "time_samples"


def test_cli_bounds_and_exit_status(cli, tmp_path):
    # in-process: the exit status is main()'s return value, which the console script exits with
    for args, field in (
        (["--harmonics", "100000"], "--harmonics"),
        (["--h-check", "100000"], "--h-check"),
        (["--max-angle", "0"], "--max-angle"),
    ):
        p = cli("hbm", FORCED, "--fmin", "55", "--fmax", "56", *args)
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and field in p.stderr, p.stderr
    cfg = tmp_path / "big.toml"
    cfg.write_text(FORCED.read_text().replace("harmonics = 7", "harmonics = 200\ntime_samples = 65536"))
    p = cli("hbm", cfg, "--fmin", "55", "--fmax", "56")
    assert p.returncode == 2 and "time_samples" in p.stderr and "GiB" in p.stderr
    # a curve that stops short of --fmax: exit 3 with a message, the points are still written
    p = cli("hbm", FORCED, "--fmin", "55", "--fmax", "70", "--max-points", "5", "--h-check", "0", "--json")
    assert p.returncode == 3 and "did not reach --fmax" in p.stderr
    import json

    assert len(json.loads(p.stdout)["points"]) == 5


def test_pointwise_law_equals_the_batched_law():
    model = build_model(rbh.load_machine(FORCED))
    rng = np.random.default_rng(1)
    q0 = model.static_equilibrium()
    for mode in ("frozen", "cage-averaged"):
        g = model.periodic_nonlinearity(mode)
        g1 = model.pointwise_nonlinearity(mode)
        for _ in range(5):
            q = q0 + rng.normal(scale=2e-5, size=4)
            f, K = g(q[None], np.zeros(1))
            f1, K1 = g1(q, 0.0)
            assert np.allclose(f1, f[0], rtol=1e-12, atol=1e-9) and np.allclose(K1, K[0], rtol=1e-12, atol=1e-3)


@pytest.mark.slow
def test_rigid_support_20kn_asymmetric_branch_equals_time_integration(rigid_20kn):
    """Issue 14 on the bearing model itself: past the branch point the symmetric (vertical) solution is unstable
    and a lateral nudge of 10 nm grows; the asymmetric solution of the switched branch is the steady state time
    integration keeps (x_i and y_i within 1 %)."""
    from orbit_reference import integrate_orbit
    from rbh.nonlinear.response import branch_point_branch
    from rbh.nonlinear.stability import floquet_multipliers

    model, r = rigid_20kn
    bps = [b["index"] for b in r.bifurcation_points if b["kind"] == "branch-point"]
    b2 = branch_point_branch(model, r, bps[0], 60, 200, max_points=40, shooting=False)
    hb = harmonic_balance_problem(model, 7)
    x_ref, f_ref = r.continuation["x_ref_m"], r.continuation["f_ref_n"]
    ix, iy = model.index("x_i"), model.index("y_i")
    # a stable asymmetric point with lateral motion well above round-off, away from the branch's ends
    p = max(range(len(b2)), key=lambda j: b2.amplitude[j, ix] if b2.stable[j] else 0.0)
    f = float(b2.f_hz[p])
    w = 2 * np.pi * f
    Xa, _ = hb.solve(b2.X[p], w, x_ref, f_ref)
    a_hbm = hb.peak_amplitudes(Xa)
    assert a_hbm[ix] > 1e-5 and np.abs(floquet_multipliers(hb, Xa, w)[0, 0]) < 0.9
    q0, v0 = hb.state_at(Xa, w)
    res = integrate_orbit(model, f, q0 + 0.01 * (q0 - Xa[: hb.n]), 1.01 * v0, 40, rtol=1e-9)
    a_ti = res.amplitude()
    for d, j in (("x_i", ix), ("y_i", iy)):
        assert abs(a_ti[d] - a_hbm[j]) / a_hbm[j] < 0.01, (d, a_ti[d], a_hbm[j])
    # the symmetric solution at the same frequency (between the first two branch points): a lateral nudge grows
    i = [i for i in range(bps[0], bps[1]) if (r.f_hz[i] - f) * (r.f_hz[i + 1] - f) <= 0][0]
    Xs, _ = hb.solve(r.X[i], w, x_ref, f_ref)
    assert hb.peak_amplitudes(Xs)[ix] < 1e-12 and np.abs(floquet_multipliers(hb, Xs, w)[0, 0]) > 1.1
    q0, v0 = hb.state_at(Xs, w)
    nudge = np.zeros(hb.n)
    nudge[ix] = 1e-8
    grown = integrate_orbit(model, f, q0 + nudge, v0, 30, rtol=1e-9).amplitude()["x_i"]
    assert grown > 100 * 1e-8
