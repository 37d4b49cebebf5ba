"""Standard errors that cover the truth with noise on both channels (issue 13), and when not to trust them."""

from dataclasses import replace

import numpy as np
import pytest

import rbh
from rbh.errors import RbhWarning
from rbh.identify.estimate import estimate_frf
from rbh.identify.fit import fit_frfs
from rbh.identify.parameters import Parameterisation
from rbh.testrig import simulate_test

TRUE = [("support.area", "6e-3 m^2"), ("support.eta", 0.15), ("bearing.c", "6000 N*s/m"), ("bearing.k", "1.2e8 N/m")]
NAMES = ["k_pu", "eta", "k_b", "c_b"]


@pytest.fixture(scope="module")
def machines():
    start, true = rbh.load_machine("paper"), rbh.load_machine("paper", TRUE)
    p = Parameterisation(true, [])
    return start, true, np.array([p.value(n) for n in NAMES])


def _frfs(machine, seed, noise, duration=60.0):
    # the simulated noise is white on every channel, force included, at `noise` x the channel's RMS
    test = simulate_test(
        machine, measured=["y_o", "y_i"], excitation="random", duration=duration, seed=seed, noise=noise
    )
    return estimate_frf(
        test.force,
        {f"a_{d}": a for d, a in test.accelerations.items()},
        test.fs,
        df=0.25,
        outputs={"a_y_o": "y_o", "a_y_i": "y_i"},
        input_dof="y_i",
    ).frfs


def _z(start, frfs, truth, **kw):
    res = fit_frfs(start, frfs, NAMES, band=(5, 400), show_progress=False, measured_modes=False, **kw)
    return np.array([(p.value - t) / p.stderr for p, t in zip(res.params, truth, strict=True)]), res


@pytest.mark.slow
@pytest.mark.parametrize("noise", [0.01, 0.05])
def test_standard_errors_cover_the_truth_with_force_noise(machines, noise):
    """Over 24 seeds, 1 sigma covers 60-76 % and 2 sigma 90-98 % of the (estimate - truth) of 4 parameters.

    The true coverages 68.3 % / 95.4 %; with 96 (correlated) z values the
    bands allow about two standard errors of a coverage estimate.  The old
    fit (H1, (J^T J)^-1 chi^2/dof) gave 45 % / 72 % at 5 % noise here: H1 is
    biased low by the force noise and the two FRFs share that noise.
    """
    start, true, truth = machines
    z = np.abs(np.array([_z(start, _frfs(true, 500 + s, noise), truth)[0] for s in range(24)]))
    within1, within2 = float(np.mean(z < 1)), float(np.mean(z < 2))
    assert 0.60 <= within1 <= 0.76, (within1, within2, np.median(z, axis=0))
    assert 0.90 <= within2 <= 0.98, (within1, within2, np.median(z, axis=0))


def test_the_output_says_how_the_errors_were_made(machines):
    start, true, truth = machines
    frfs = _frfs(true, 11, 0.05)
    z, res = _z(start, frfs, truth)
    assert res.force_gain is not None and res.force_gain[0] < 1  # H1 biased low by force noise: gain < 1
    # the bias is 1 / (1 + G_nn/G_ff): white noise of 5 % RMS over fs/2 vs a force flat over 1 Hz..0.4 fs
    # (densities: noise 0.05^2 RMS^2 / (fs/2), force RMS^2 / (0.4 fs - 1))
    bias = 1 / (1 + 0.05**2 * (0.4 * 1024 - 1) / (1024 / 2))
    assert res.force_gain[0] == pytest.approx(bias, abs=4 * res.force_gain[1])
    d = res.to_dict()
    assert "force-channel gain" in d["uncertainty"] and "sandwich" in d["uncertainty"]
    assert d["force_gain"]["unit"] == "-" and "force gain" in res.fit_report()
    # without the gain the damping of the bearing is biased by several sigma; the classical errors say nothing of it
    _, plain = _z(start, frfs, truth, force_gain=False, robust=False)
    assert "not corrected for force-channel noise" in plain.uncertainty


def test_reduced_chi_square_far_from_one_is_explained(machines):
    start, true, _ = machines
    frfs = _frfs(true, 12, 0.01)
    # one impact record: coherence 1 by construction; here: the averages overstated a thousandfold
    overstated = [replace(f, n_averages=f.n_averages * 1000) for f in frfs]
    with pytest.warns(RbhWarning, match="reduced chi-square .* far from 1"):
        res = fit_frfs(start, overstated, NAMES, band=(5, 400), show_progress=False, measured_modes=False)
    assert res.redchi > 100 and any("standard errors" in n for n in res.notes)
    single = [replace(f, n_averages=1) for f in frfs]
    with pytest.warns(RbhWarning, match="one average"):
        fit_frfs(start, single, NAMES, band=(5, 400), show_progress=False, measured_modes=False)
