"""Bare numbers are SI and the CLI says so once; implausible sizes warn."""

from __future__ import annotations

import re
import warnings

import pytest

import rbh
from rbh import plausibility
from rbh.config import BUILTIN_EXAMPLES
from rbh.errors import InputError, RbhWarning, ValidityWarning


def test_cli_notes_a_bare_number_once_with_its_si_reading(run_cli):
    r = run_cli("modal", "paper", "--set", "support.thickness=4")
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stderr.splitlines() if ln.startswith("rbh: note:")]
    assert len(notes) == 1 and "support.thickness = 4 → 4 m" in notes[0]
    # and it warns: 4 m is no elastomer layer, and thicker than the side of its 5.4e-3 m² area
    assert "implausible value: support.thickness = 4 m is outside" in r.stderr
    assert "larger than √support.area" in r.stderr
    # with units there is nothing to note
    r2 = run_cli("modal", "paper", "--set", 'support.thickness="4 mm"')
    assert r2.returncode == 0 and "rbh: note:" not in r2.stderr and "implausible" not in r2.stderr


@pytest.mark.filterwarnings("ignore::rbh.errors.RbhWarning")
def test_first_mode_of_the_bare_4_is_the_4_m_layer():
    """The note tells the truth: the bare 4 is read as 4 m, the same model as '4 m' with units."""
    a = rbh.modal(rbh.load_machine("paper", {"support.thickness": 4}).system()).modes[0].f_n_hz
    b = rbh.modal(rbh.load_machine("paper", {"support.thickness": "4 m"}).system()).modes[0].f_n_hz
    assert a == b and a < 3.0  # k_pu = G A / t is 2000 times softer than at 2 mm


def test_notes_are_given_once_per_process():
    plausibility._bare.clear()
    plausibility._shown.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rbh.load_machine("paper", {"masses.m_i": 140})
        rbh.load_machine("paper", {"masses.m_i": 140})
    first = plausibility.bare_si_notes()
    assert first == "bare numbers are read in SI units: masses.m_i = 140 → 140 kg"
    rbh.load_machine("paper", {"masses.m_i": 140})
    assert plausibility.bare_si_notes() is None


#: the warnings that are the point of an example: the compression pad sits at S = 9.2, where the
#: Gent-Lindley and thin-layer laws differ by 11 % whichever is chosen (rbh.support.compression_pad)
EXPECTED_WARNINGS = {"compression_pad": r"Gent-Lindley modulus differs by \+1[0-2] %"}


@pytest.mark.parametrize("name", sorted(BUILTIN_EXAMPLES))
def test_builtin_examples_are_plausible(name):
    seen_before = dict(plausibility._bare)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rbh.load_machine(name)
    ours = [w for w in caught if issubclass(w.category, RbhWarning)]
    texts = [str(w.message) for w in ours]
    assert not [t for t in texts if "implausible" in t], texts
    expected = EXPECTED_WARNINGS.get(name)
    assert len(texts) == (expected is not None), texts
    if expected:
        assert issubclass(ours[0].category, ValidityWarning) and re.search(expected, texts[0]), texts
    assert plausibility._bare == seen_before  # the examples write every dimensional value with its unit


def test_clearance_implausible_below_the_geometric_bound_warns_and_above_it_is_refused():
    ball = rbh.load_machine("bearing_6312").bearing.rolling
    D, bound = ball.element_diameter, 2 * (ball.f_inner + ball.f_outer - 1) * ball.element_diameter
    assert plausibility.CLEARANCE_SHARE * D < bound  # the warning has room below the hard bound
    # a C5 clearance of the 6312 (about 70 um, 0.3 % of its 22.225 mm ball) is plausible
    with warnings.catch_warnings():
        warnings.simplefilter("error", RbhWarning)
        rbh.load_machine("bearing_6312", {"bearing.clearance": "70 um"})
    # 2 % of D: the geometry holds it (bound 8 % of D) but no catalogue class is near it
    with pytest.warns(RbhWarning, match=r"bearing.clearance = .* larger than 1 % of the rolling element's diam"):
        rbh.load_machine("bearing_6312", {"bearing.clearance": f"{0.02 * D * 1e3} mm"})
    # at the bound the free contact angle no longer exists: refused, not warned
    for c in (1.01 * bound, 1.5 * D):
        with pytest.raises(InputError, match="bearing.clearance"):
            rbh.load_machine("bearing_6312", {"bearing.clearance": f"{c * 1e3} mm"})


def test_pad_thicker_than_wide_warns():
    with pytest.warns(RbhWarning, match="support.thickness = 0.1 m is larger than support.width"):
        rbh.load_machine("compression_pad", {"support.thickness": "100 mm"})


def test_bad_input_stays_one_line_with_a_bare_number(run_cli):
    r = run_cli("modal", "paper", "--set", "masses.m_i=140", "--set", "support.nu=0.7")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "support.nu" in r.stderr


@pytest.mark.parametrize(
    "vary, noted",
    [
        ("1.5 mm:2.5 mm:5", False),  # every value carries its unit: rbh's SI conversions are not bare numbers
        ("1.5 mm,2.5 mm", False),
        ("0.0015:0.0025:3", True),  # bare numbers: read as SI, and said so
        ("0.0015,0.0025", True),
    ],
)
def test_sweep_notes_only_the_users_bare_numbers(cli, tmp_path, monkeypatch, vary, noted):
    xr = pytest.importorskip("xarray")
    monkeypatch.setenv("RBH_PROGRESS", "0")
    out = tmp_path / "s.nc"
    r = cli("sweep", "paper", "--vary", f"support.thickness={vary}", "--out", out)
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stderr.splitlines() if ln.startswith("rbh: note:")]
    assert notes == (["rbh: note: bare numbers are read in SI units: support.thickness = 0.0015 → 0.0015 m"] * noted)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        # a bare number is SI: the coordinate is in m either way (not a dimensionless "1")
        assert ds["support.thickness"].attrs["units"] == "m"
        assert float(ds["support.thickness"][0]) == pytest.approx(1.5e-3, rel=1e-12)


def test_sampled_values_are_not_the_users_bare_numbers():
    pytest.importorskip("SALib")
    from rbh.study.uncertainty import propagate

    raw = dict(rbh.config.read_config("paper")[0])
    raw["uncertainty"] = {"support.E": {"dist": "normal", "mean": "60 MPa", "std": "3 MPa"}, "sobol_base": 0}
    plausibility.forget_bare_numbers()
    propagate(raw, samples=8, method="lhs", seed=1, outputs=("modes",), progress=False)
    assert plausibility.bare_si_notes() is None
    # a bare number of the user's beside the samples is still noted
    propagate(raw, samples=8, method="lhs", seed=1, outputs=("modes",), overrides={"masses.m_i": 140}, progress=False)
    assert plausibility.bare_si_notes() == "bare numbers are read in SI units: masses.m_i = 140 → 140 kg"
