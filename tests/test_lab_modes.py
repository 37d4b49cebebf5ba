"""Modes from data alone (issue 13): ``rbh modal-fit``, LSCF robust to band width, --start-from modes."""

import json
import warnings

import numpy as np
import pytest

import rbh
from rbh.errors import RbhWarning
from rbh.frfdata import FRFData
from rbh.identify.estimate import estimate_frf
from rbh.identify.fit import fit_frfs
from rbh.identify.modal_fit import modal_fit
from rbh.io.uff import write_frf_uff
from rbh.testrig import simulate_test

FN = 200.0


def _sdof(f, zeta, noise, seed):
    """Receptance of a unit-mass oscillator (closed form) with 1 % complex noise relative to |H|."""
    w, wn = 2 * np.pi * f, 2 * np.pi * FN
    H = 1.0 / (wn**2 - w**2 + 2j * zeta * wn * w)
    rng = np.random.default_rng(seed)
    return H + noise * np.abs(H) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) / np.sqrt(2)


# bands from +-5 % to two decades; the +-5 % band at zeta = 5 % would be one half-power width: +-10 % there
BANDS = {"+-5%": (190.0, 210.0), "+-30%": (140.0, 260.0), "octave": (141.4, 282.8), "two decades": (20.0, 2000.0)}


@pytest.mark.parametrize("zeta", [0.0005, 0.005, 0.05])
@pytest.mark.parametrize("band", list(BANDS))
def test_lscf_finds_lightly_damped_modes_in_any_band(zeta, band):
    lo, hi = BANDS[band]
    if zeta == 0.05 and band == "+-5%":
        lo, hi = 180.0, 220.0
    half_power = 2 * zeta * FN
    df = float(np.clip(min(half_power / 8, (hi - lo) / 400), (hi - lo) / 20000, None))
    f = np.arange(lo, hi + df / 2, df)
    res = modal_fit(FRFData(f, _sdof(f, zeta, 0.01, 1), "receptance", "y_o", "y_i"), (lo, hi))
    near = [m for m in res.modes if abs(m.f_n_hz / FN - 1) < 0.01]
    assert len(near) == 1, [(m.f_n_hz, m.zeta) for m in res.modes]
    assert near[0].f_n_hz == pytest.approx(FN, rel=2e-3)
    assert near[0].zeta == pytest.approx(zeta, rel=0.1)
    assert res.settings["pole_weights"].startswith("uniform")


@pytest.fixture(scope="module")
def estimated(tmp_path_factory):
    """H1 estimates (y_o/y_i, y_i/y_i) of a simulated random test with 2 % noise, written to UFF."""
    machine = rbh.load_machine("paper")
    test = simulate_test(machine, measured=["y_o", "y_i"], excitation="random", duration=60, seed=4, noise=0.02)
    est = estimate_frf(
        test.force,
        {f"a_{d}": a for d, a in test.accelerations.items()},
        test.fs,
        df=0.25,
        outputs={"a_y_o": "y_o", "a_y_i": "y_i"},
        input_dof="y_i",
    )
    path = write_frf_uff(tmp_path_factory.mktemp("m") / "frf.uff", est)
    return machine, est, path


def test_modal_fit_command(estimated, tmp_path, capsys, monkeypatch):
    from rbh import cli

    machine, est, path = estimated
    true = rbh.modal(machine.system())
    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)
    code = cli.main(
        [
            "modal-fit",
            str(path),
            "--band",
            "20:400",
            "--model-orders",
            "2:30",
            "--json",
            "--plot",
            str(tmp_path / "stab.png"),
        ]
    )
    out = capsys.readouterr()
    assert code == 0, out.err
    d = json.loads(out.out)
    assert d["band_hz"] == d["band"] and d["band_hz"][0] >= 20 and d["band_hz"][1] <= 400
    assert d["orders"][0] == 2 and d["orders"][-1] == 30 and d["units"]["f_hz"] == "Hz"
    # second method: the modes of the model that made the data (the y-modes at 68 and 225 Hz)
    np.testing.assert_allclose([m["f_hz"] for m in d["modes"]], true.f_n_hz[[0, 2]], rtol=3e-3)
    np.testing.assert_allclose([m["zeta"] for m in d["modes"]], true.zeta[[0, 2]], rtol=0.1)
    for m in d["modes"]:
        assert set(m["residue_abs"]) == {"y_o/y_i", "y_i/y_i"} and min(m["residue_abs"].values()) > 0
    assert (tmp_path / "stab.png").stat().st_size > 10_000
    code = cli.main(["modal-fit", str(path), "--model-orders", "2:4"])
    out = capsys.readouterr()
    assert code == 2 and out.err.startswith("rbh: error: --model-orders: ") and "Traceback" not in out.err


def test_wide_band_on_measured_data(estimated):
    """The issue's case: a wide band (two decades down to 2 Hz) still finds both modes."""
    machine, est, _ = estimated
    true = rbh.modal(machine.system())
    res = modal_fit(est.frfs, (2.0, 500.0))
    np.testing.assert_allclose(res.f_n_hz, true.f_n_hz[[0, 2]], rtol=5e-3)


def test_start_from_modes_says_when_it_found_none(estimated):
    machine, est, _ = estimated
    with pytest.warns(RbhWarning, match="no mode identified"):
        res = fit_frfs(
            machine, est.frfs, ["k_pu"], band=(5, 30), start_from="modes", show_progress=False, measured_modes=False
        )
    assert res.start_from == "config (no modes found)"
    assert "LSCF found no modes" in res.fit_report() and res.to_dict()["notes"]
    assert res.measured_modes is None and "skipped" in res.measured_modes_error
