"""Model updating: parameter mapping, recovery of the truth, standard-error coverage, identifiability."""

from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.analysis.frf import receptance
from rbh.errors import InputError
from rbh.identify.estimate import estimate_frf
from rbh.identify.fit import fit_frfs
from rbh.identify.measured import MeasuredFRF
from rbh.identify.parameters import Parameterisation
from rbh.testrig import simulate_test

TRUE = [("support.area", "6e-3 m^2"), ("support.eta", 0.15), ("bearing.c", "6000 N*s/m"), ("bearing.k", "1.2e8 N/m")]
NAMES = ["k_pu", "eta", "k_b", "c_b"]


@pytest.fixture(scope="module")
def start():
    return rbh.load_machine("paper")


@pytest.fixture(scope="module")
def true_machine():
    return rbh.load_machine("paper", TRUE)


def _truth(machine, names):
    p = Parameterisation(machine, [])
    return np.array([p.value(n) for n in names])


def _measure(machine, seed, duration=120.0, df=0.125, **kw):
    test = simulate_test(machine, measured=["y_o", "y_i"], excitation="random", duration=duration, seed=seed, **kw)
    return estimate_frf(
        test.force,
        {f"a_{d}": a for d, a in test.accelerations.items()},
        test.fs,
        df=df,
        outputs={"a_y_o": "y_o", "a_y_i": "y_i"},
        input_dof="y_i",
    ).frfs


def test_parameterisation_refuses_a_vector_of_another_length(start):
    """A vector in `names` order must have one value each: a short one would leave the rest at the machine's."""
    p = Parameterisation(start, ["k_pu", "eta"])
    for values in ([p.initial[0]], [*p.initial, 1.0]):
        for build in (p.system, p.check):
            with pytest.raises(InputError, match=r"one value per parameter \(k_pu, eta\)"):
                build(values)
    # by name, a subset is a choice, not a mistake: the other parameter keeps the machine's value
    K_eta, K0 = p.system({"eta": 2 * p.initial[1]}).K(0.0)[0], p.system(p.initial).K(0.0)[0]
    np.testing.assert_allclose(K_eta.real, K0.real, rtol=1e-12)  # k_pu as configured
    np.testing.assert_allclose(K_eta.imag, 2 * K0.imag, rtol=1e-12)  # the support's eta k doubled


def test_parameterisation_matches_the_config_path(start):
    """Values set without re-reading the TOML give the same matrices as the same values through the config."""
    p = Parameterisation(start, ["k_pu", "eta", "k_b", "c_b", "m_o"])
    theta = p.initial * np.array([1.1, 1.3, 0.9, 1.2, 1.05])
    ours = p.system(theta)
    k_pu = theta[0]
    area = k_pu * start.support.thickness / start.support.G
    ref = start.derive(
        {
            "support.area": area,
            "support.eta": theta[1],
            "bearing.k": theta[2],
            "bearing.c": theta[3],
            "masses.m_o": theta[4],
        }
    ).system()
    for a, b in zip(ours.constant_matrices(), ref.constant_matrices(), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12)
    np.testing.assert_allclose([Parameterisation(start, []).value(n) for n in p.names], p.initial)
    # explicit support: k_pu scales the link, c_pu replaces its damping
    ex = rbh.load_machine("paper", [("support", {"type": "explicit", "k": "5e7 N/m", "c": "2e4 N*s/m"})])
    q = Parameterisation(ex, ["k_pu", "c_pu"])
    _, C, K = q.system([6e7, 3e4]).constant_matrices()
    assert K[3, 3] == pytest.approx(6e7 + ex.system().K(0.0)[0][1, 1].real)
    assert C[3, 3] == pytest.approx(3e4 + 4926)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _same_matrices(a, b, omega=(0.0, 300.0, 1500.0)):
    for w in omega:
        np.testing.assert_allclose(a.dynamic_stiffness(w), b.dynamic_stiffness(w), rtol=1e-12, atol=1e-6)


def test_parameterisation_of_other_layers_and_the_extended_model():
    """Compression pad (constant material), bushing (frequency-dependent material), 4 + 4 DOF extended model."""
    pad = rbh.load_machine(EXAMPLES / "compression_pad.toml")
    p = Parameterisation(pad, ["E", "eta", "thickness", "k_b"])
    theta = p.initial * np.array([1.2, 0.8, 1.1, 1.3])
    ref = pad.derive(
        {
            "support.material.E": theta[0],
            "support.material.eta": theta[1],
            "support.thickness": theta[2],
            "bearing.k": theta[3],
        }
    ).system()
    _same_matrices(p.system(theta), ref)
    with pytest.raises(InputError, match="shear-pad"):
        Parameterisation(pad, ["area"])
    with pytest.raises(InputError, match="hysteretic"):
        Parameterisation(pad, ["c_pu"])
    # a frequency-dependent material has no single E or eta; k_pu scales the layer's complex stiffness
    bush = rbh.load_machine(EXAMPLES / "bushing.toml")
    with pytest.raises(InputError, match="constant material"):
        Parameterisation(bush, ["eta"])
    q = Parameterisation(bush, ["k_pu"])
    w = np.array([100.0, 600.0])
    k0 = bush.system().link("support").stiffness(w)
    k1 = q.system([2 * q.initial[0]]).link("support").stiffness(w)
    np.testing.assert_allclose(k1, 2 * k0, rtol=1e-12)
    # extended model: k_b and c_b scale both contact links (in series: K_b), the masses are the machine's
    ext = rbh.load_machine(EXAMPLES / "paper_extended.toml")
    e = Parameterisation(ext, ["k_pu", "k_b", "c_b", "m_o"])
    theta = e.initial * np.array([1.1, 0.7, 1.5, 1.2])
    k_pu = theta[0]
    area = k_pu * ext.support.thickness / ext.support.G
    ref = ext.derive(
        {"support.area": area, "bearing.k": theta[1], "bearing.c": theta[2], "masses.m_o": theta[3]}
    ).system()
    _same_matrices(e.system(theta), ref)


def test_noise_free_fit_recovers_truth_exactly(start, true_machine):
    """Second method: fitting the exact model FRF of the true machine returns the true values."""
    f = np.arange(5, 400, 0.5)
    system = true_machine.system()
    frfs = [
        MeasuredFRF(f, receptance(system, 2 * np.pi * f, "y_i", o)[:, 0, 0], "receptance", o, "y_i")
        for o in ("y_o", "y_i")
    ]
    res = fit_frfs(start, frfs, NAMES, show_progress=False)
    np.testing.assert_allclose([p.value for p in res.params], _truth(true_machine, NAMES), rtol=1e-7)
    assert res.success


def test_fit_acceptance_and_report(start, true_machine):
    """Acceptance: 1 % noise; stiffnesses within 1 %, damping within 5 % of the truth; modes cross-checked."""
    frfs = _measure(true_machine, seed=1)
    res = fit_frfs(start, frfs, NAMES, band=(5, 400), show_progress=False)
    truth = _truth(true_machine, NAMES)
    got = np.array([p.value for p in res.params])
    err = np.abs(got / truth - 1)
    assert err[[0, 2]].max() < 0.01  # k_pu, k_b
    assert err[[1, 3]].max() < 0.05  # eta, c_b
    assert res.identified and res.weighting == "coherence"
    assert 0.5 < res.redchi < 2.0  # coherence weights: a genuine chi-square
    # modes of the fitted model vs the true model vs the LSCF modes of the data
    true_modes = rbh.modal(true_machine.system())
    fitted = res.visible_modes()
    np.testing.assert_allclose([m.f_n_hz for m in fitted], true_modes.f_n_hz[[0, 2]], rtol=1e-3)
    np.testing.assert_allclose([m.zeta for m in fitted], true_modes.zeta[[0, 2]], rtol=0.02)
    np.testing.assert_allclose(res.measured_modes.f_n_hz, true_modes.f_n_hz[[0, 2]], rtol=2e-3)
    report = res.fit_report()
    for text in ("[[Variables]]", "[[Correlations]]", "k_pu:", "+/-", "reduced chi-square", "FRAC", "LSCF"):
        assert text in report
    d = res.to_dict()
    assert set(d["params"]) == set(NAMES) and d["params"]["k_pu"]["unit"] == "N/m"
    assert res.elapsed_s > 0  # timed and reported; its speed is bench/fit.py's business


@pytest.mark.slow  # a statistical check over many seeded fits (~30 s)
def test_standard_errors_cover_the_truth(start, true_machine):
    """Over several seeds, |estimate - truth| < 1 stderr about 68 % and < 2 stderr about 95 % of the time."""
    truth = _truth(true_machine, NAMES)
    z = []
    for seed in range(8):
        res = fit_frfs(
            start,
            _measure(true_machine, seed=100 + seed),
            NAMES,
            band=(5, 400),
            show_progress=False,
            measured_modes=False,
        )
        z.append([(p.value - t) / p.stderr for p, t in zip(res.params, truth, strict=True)])
    z = np.abs(np.array(z))
    within1, within2 = float(np.mean(z < 1)), float(np.mean(z < 2))
    assert 0.40 <= within1 <= 0.95, z
    assert within2 >= 0.80, z
    assert np.median(z) < 1.3  # stderr not grossly under- (or over-) stated


def test_unidentifiable_sets_are_refused_or_flagged(start, true_machine):
    frfs = _measure(true_machine, seed=3, duration=60, df=0.5)
    with pytest.raises(InputError, match="cannot be identified together"):
        fit_frfs(start, frfs, ["E", "area"], show_progress=False)
    with pytest.raises(InputError, match="both set the support damping"):
        fit_frfs(start, frfs, ["eta", "c_pu"], show_progress=False)
    with pytest.raises(InputError, match="do not depend on k_bx"):
        fit_frfs(start, frfs, ["k_bx"], show_progress=False)  # y-excitation and y-responses only
    with pytest.raises(InputError, match="mapped onto model DOFs"):
        fit_frfs(start, [MeasuredFRF(frfs[0].f_hz, frfs[0].H)], ["k_pu"], show_progress=False)
    with pytest.raises(InputError, match="one of"):
        fit_frfs(start, frfs, ["k_x"], show_progress=False)
    # only the driving point below the first mode: the masses and stiffnesses trade off
    res = fit_frfs(
        start, [frfs[1]], ["k_pu", "k_b", "m_i", "m_o", "c_b"], band=(5, 30), show_progress=False, measured_modes=False
    )
    assert not res.identified
    assert any("outside the band" in r for r in res.reasons)
    assert any("poorly determined" in r or "correlated" in r for r in res.reasons)
    assert "NOT IDENTIFIED" in res.fit_report()


def test_start_from_the_measured_modes(start):
    """Far from the configuration (layer 3x stiffer, damping 3x), the modal start lands near the truth."""
    far = rbh.load_machine("paper", [("support.area", 3 * 5.408e-3), ("support.eta", 0.36), ("bearing.c", 14778)])
    frfs = _measure(far, seed=9, duration=60, df=0.5)
    res = fit_frfs(start, frfs, NAMES, band=(5, 400), start_from="modes", show_progress=False)
    truth = _truth(far, NAMES)
    init = np.array([p.initial for p in res.params])
    # two modes' frequencies and damping ratios fix two stiffnesses and two damping parameters: the start is
    # near the truth (c_b, which mostly sets the heavily damped second mode, least well)
    np.testing.assert_allclose(init[[0, 2]], truth[[0, 2]], rtol=0.02)
    np.testing.assert_allclose(init[[1, 3]], truth[[1, 3]], rtol=0.2)
    fitted_f = [m.f_n_hz for m in res.visible_modes()]
    np.testing.assert_allclose([m["f_n_hz"] for m in res.to_dict()["start_modes"]], fitted_f, rtol=1e-2)
    np.testing.assert_allclose([p.value for p in res.params], truth, rtol=0.01)
    with pytest.raises(InputError, match="config or modes"):
        fit_frfs(start, frfs, NAMES, start_from="elsewhere", show_progress=False)


def test_four_parameter_fit_to_2000_points(start, true_machine):
    """The issue's benchmark case: 4 parameters, 2000 frequency points (its speed: bench/fit.py)."""
    frfs = _measure(true_machine, seed=5, duration=80, df=0.2)
    frf = frfs[0].band(0.1, 400.0)
    assert frf.f_hz.size == 2000
    res = fit_frfs(start, frf, NAMES, show_progress=False, measured_modes=False)
    assert res.success
    # each estimate within 4 of its standard errors of the truth (a noisy 1-FRF fit; coverage is tested above)
    truth = _truth(true_machine, NAMES)
    for p, t in zip(res.params, truth, strict=True):
        assert abs(p.value - t) < 4 * p.stderr, (p.name, p.value, t, p.stderr)
