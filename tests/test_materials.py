"""Elastomer laws: limits, closed forms, temperature shift, shipped data, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from rbh.errors import InputError, RbhWarning
from rbh.fields import Fields
from rbh.materials import (
    WLF,
    Arrhenius,
    ConstantMaterial,
    FractionalZener,
    TabulatedMaterial,
    load_material,
    material_from_fields,
    read_material,
    shipped_materials,
)

ZENER = dict(E_0=40e6, E_inf=2.5e9, tau=1e-9, alpha=0.4, nu=0.49)


def test_constant_material_is_the_papers_complex_modulus():
    m = ConstantMaterial(60e6, 0.12, nu=0.49)
    w = np.array([0.0, 1.0, 1e3, 1e6])
    mod = m.moduli(w)
    assert np.allclose(mod.E, 60e6 * (1 + 0.12j))
    assert np.allclose(mod.G, 60e6 * (1 + 0.12j) / 2.98)
    assert np.allclose(mod.bulk_compliance, 3 * 0.02 / (60e6 * (1 + 0.12j)))
    assert m.is_constant


def test_incompressible_and_bulk_modulus_forms_of_the_elastic_constants():
    E = 6e7
    inc = ConstantMaterial(E, 0.1, nu=0.5).moduli(1.0)
    assert inc.bulk_compliance[0] == 0 and np.isinf(inc.K[0])
    assert np.isclose(inc.G[0], E * (1 + 0.1j) / 3)
    # a real bulk modulus K: G = 3KE/(9K - E) reproduces nu = (3K - 2G)/(2(3K + G)) of the elastic case
    K = 2.5e9
    m = ConstantMaterial(E, 0.0, bulk_modulus=K).moduli(1.0)
    G = m.G[0].real
    nu = (3 * K - 2 * G) / (2 * (3 * K + G))
    assert np.isclose(E, 2 * G * (1 + nu), rtol=1e-12)
    # the volume change is lossless: K stays real when E is complex
    lossy = ConstantMaterial(E, 0.2, bulk_modulus=K).moduli(1.0)
    assert lossy.bulk_compliance[0].imag == 0 and lossy.G[0].imag > 0


def test_fractional_zener_limits_monotone_storage_and_single_loss_peak():
    m = FractionalZener(**ZENER)
    f = np.logspace(-8, 24, 6001)
    E, eta = m.storage_and_loss(f)
    assert np.isclose(m.youngs(0.0)[0].real, ZENER["E_0"])
    assert np.isclose(E[0], ZENER["E_0"], rtol=1e-3) and np.isclose(E[-1], ZENER["E_inf"], rtol=1e-3)
    assert np.all(np.diff(E) > 0), "storage modulus must rise monotonically"
    d = np.sign(np.diff(eta))
    assert np.count_nonzero(d[1:] != d[:-1]) == 1, "loss factor must have a single peak"
    # the peak against Pritz's closed form, found by an independent 1-D search
    res = minimize_scalar(
        lambda lf: -m.storage_and_loss([10**lf])[1][0], bounds=(-8, 24), method="bounded", options={"xatol": 1e-10}
    )
    f_peak, eta_peak = m.loss_peak()
    assert np.isclose(10**res.x, f_peak, rtol=1e-6)
    assert np.isclose(-res.fun, eta_peak, rtol=1e-10)


def test_fractional_zener_alpha_one_is_the_classical_standard_solid():
    m = FractionalZener(E_0=1e6, E_inf=5e6, tau=1e-3, alpha=1.0, nu=0.45)
    w = np.logspace(0, 6, 50)
    # standard linear solid: E* = E_inf - (E_inf - E_0) / (1 + i w tau)
    ref = 5e6 - 4e6 / (1 + 1j * w * 1e-3)
    assert np.allclose(m.youngs(w), ref, rtol=1e-12)


@pytest.mark.parametrize("shift", [WLF(293.15, 8.86, 101.6), Arrhenius(293.15, 143e3)])
def test_temperature_shift_is_a_pure_translation_in_log_frequency(shift):
    ref = FractionalZener(**ZENER, shift=shift)
    hot = ref.at_temperature(313.15)
    log_a = hot.log10_shift()
    assert log_a < 0  # warmer: softer, the curve moves to higher frequencies
    f = np.logspace(-2, 4, 61)
    # same values at the translated frequency
    assert np.allclose(hot.youngs(2 * np.pi * f), ref.youngs(2 * np.pi * f * 10**log_a), rtol=1e-12)
    # independently: for each f find where the reference curve takes the hot E'; the offset is constant
    E_hot, _ = hot.storage_and_loss(f)
    offsets = [
        brentq(lambda lf, target=e: ref.storage_and_loss([10**lf])[0][0] - target, -12, 12, xtol=1e-13) - math.log10(fi)
        for fi, e in zip(f, E_hot, strict=True)
    ]
    assert np.allclose(offsets, log_a, atol=1e-8)
    # no vertical shift: the limits and the loss peak height are unchanged
    assert np.isclose(hot.youngs(0.0)[0], ref.youngs(0.0)[0])
    assert np.isclose(hot.storage_and_loss([1e40])[0][0], ref.storage_and_loss([1e40])[0][0], rtol=1e-9)
    assert hot.loss_peak()[1] == ref.loss_peak()[1]


def test_wlf_and_arrhenius_factors_against_hand_values():
    wlf = WLF(293.15, 8.86, 101.6)
    assert wlf.log10_factor(293.15) == 0
    assert np.isclose(wlf.log10_factor(293.15 + 101.6), -8.86 / 2)
    arr = Arrhenius(293.15, 143e3)
    expected = 143e3 / (8.314462618 * math.log(10)) * (1 / 303.15 - 1 / 293.15)
    assert np.isclose(arr.log10_factor(303.15), expected)
    with pytest.raises(InputError, match="WLF shift diverges"):
        wlf.log10_factor(293.15 - 101.6)


def test_table_interpolates_in_log_frequency_and_holds_the_ends():
    m = TabulatedMaterial([1.0, 100.0], [10e6, 40e6], [0.1, 0.3], nu=0.49)
    E, eta = m.storage_and_loss([10.0])
    assert np.isclose(E[0], 20e6)  # geometric mean: linear in log E' vs log f
    assert np.isclose(eta[0], 0.2)
    E0, _ = m.storage_and_loss([0.0])  # statics: the lowest value, no warning
    assert np.isclose(E0[0], 10e6)
    with pytest.warns(RbhWarning, match="outside its table"):
        E_hi, eta_hi = m.storage_and_loss([1e4])
    assert np.isclose(E_hi[0], 40e6) and np.isclose(eta_hi[0], 0.3)


def test_table_temperature_shift_translates_the_table():
    base = TabulatedMaterial(
        [1.0, 10.0, 100.0], [10e6, 20e6, 40e6], [0.1, 0.2, 0.3], nu=0.49, shift=WLF(293.15, 8.86, 101.6)
    )
    cold = base.at_temperature(283.15)
    a = 10 ** cold.log10_shift()
    assert a > 1
    f = np.array([2.0, 5.0, 9.0])
    assert np.allclose(cold.youngs(2 * np.pi * f), base.youngs(2 * np.pi * f * a))


def test_shipped_materials_are_marked_and_load():
    names = shipped_materials()
    assert {"pu-paper", "pu-shore-90a-typical", "pu-shore-70a-typical", "pu-shore-90a-dma-typical"} <= set(names)
    for name, status in names.items():
        m = load_material(name)
        d = m.describe()
        assert d["source"] and "not measured" in status, name
        E, eta = m.storage_and_loss([70.0])
        assert E[0] > 0 and eta[0] >= 0
    # the typical 90A law was fitted to the paper's E and eta at 70 Hz and 20 degC
    E, eta = load_material("pu-shore-90a-typical").storage_and_loss([70.0])
    assert np.isclose(E[0], 60e6, rtol=0.01) and np.isclose(eta[0], 0.12, rtol=0.01)
    # the DMA example was generated from it (three digits): they agree to rounding
    E2, eta2 = load_material("pu-shore-90a-dma-typical").storage_and_loss([10.0, 100.0])
    E3, eta3 = load_material("pu-shore-90a-typical").storage_and_loss([10.0, 100.0])
    assert np.allclose(E2, E3, rtol=5e-3) and np.allclose(eta2, eta3, rtol=5e-3)


def test_dma_csv_with_loss_modulus_and_units(tmp_path):
    (tmp_path / "dma.csv").write_text(
        "# a comment\nf_hz,storage_modulus_pa,loss_modulus_pa\n1,10 MPa,1 MPa\n10 Hz,20e6,4e6\n"
    )
    f = Fields({"law": "table", "file": "dma.csv", "nu": 0.49}, "support.material", tmp_path)
    m = material_from_fields(f)
    f.finish()
    assert np.allclose(m.loss_factor, [0.1, 0.2]) and np.allclose(m.storage_modulus, [10e6, 20e6])


def _read(table, tmp_path=None):
    f = Fields({"material": table}, "support", tmp_path)
    m = read_material(f)
    f.finish()
    return m


def test_material_table_based_on_a_shipped_one():
    m = _read({"base": "pu-shore-90a-typical", "alpha": 0.3})
    assert m.alpha == 0.3 and m.E_0 == 42.5e6
    assert "modified" in m.source and "based on" in m.status


@pytest.mark.parametrize(
    "table, field, words",
    [
        (
            {"law": "fractional-zener", "E_0": "50 MPa", "E_inf": "40 MPa", "tau": "1 ns", "alpha": 0.3, "nu": 0.49},
            "support.material.E_inf",
            "E_0",
        ),
        (
            {"law": "fractional-zener", "E_0": "5 MPa", "E_inf": "40 MPa", "tau": "1 ns", "alpha": 1.5, "nu": 0.49},
            "support.material.alpha",
            "<= 1",
        ),
        (
            {"law": "fractional-zener", "E_0": "5 MPa", "E_inf": "40 MPa", "tau": "-1 ns", "alpha": 0.5, "nu": 0.49},
            "support.material.tau",
            "> 0",
        ),
        ({"law": "constant", "E": "60 MPa", "nu": 0.6}, "support.material.nu", "0.5"),
        (
            {"law": "constant", "E": "60 MPa", "nu": 0.4, "bulk_modulus": "2 GPa"},
            "support.material.bulk_modulus",
            "not both",
        ),
        (
            {"law": "constant", "E": "60 MPa", "nu": 0.4, "shift": "wlf", "T_ref": "20 degC", "C1": 8, "C2": "100 K"},
            "support.material.shift",
            "constant",
        ),
        (
            {
                "law": "table",
                "f_hz": [10, 1],
                "storage_modulus": ["1 MPa", "2 MPa"],
                "loss_factor": [0.1, 0.1],
                "nu": 0.49,
            },
            "support.material.f_hz",
            "increasing",
        ),
        (
            {"law": "table", "f_hz": [1, 10], "storage_modulus": ["1 MPa"], "loss_factor": [0.1, 0.1], "nu": 0.49},
            "support.material.storage_modulus",
            "as many",
        ),
        (
            {
                "law": "fractional-zener",
                "E_0": "5 MPa",
                "E_inf": "40 MPa",
                "tau": "1 ns",
                "alpha": 0.5,
                "nu": 0.49,
                "shift": "wlf",
                "T_ref": "20 degC",
                "C1": 8,
                "C2": "100 degC",
            },
            "support.material.C2",
            "temperature difference",
        ),
        ({"law": "zener", "E": "1 MPa"}, "support.material.law", "constant"),
        ({"law": "constant", "E": "60 MPa", "nu": 0.4, "colour": "red"}, "support.material.colour", "no such key"),
    ],
)
def test_bad_material_tables(table, field, words):
    with pytest.raises(InputError) as exc:
        _read(table)
    assert exc.value.field == field and words in str(exc.value), str(exc.value)


def test_bad_material_names_and_files(tmp_path):
    with pytest.raises(InputError, match="a shipped material"):
        _read("pu-unobtainium")
    (tmp_path / "bad.csv").write_text("f_hz,E\n1,2\n")
    with pytest.raises(InputError, match="columns f_hz, storage_modulus_pa"):
        _read({"law": "table", "file": "bad.csv", "nu": 0.49}, tmp_path)
    with pytest.raises(InputError, match="existing file"):
        _read({"law": "table", "file": "missing.csv", "nu": 0.49}, tmp_path)


def test_temperature_needs_a_shift_and_range_warns():
    with pytest.raises(InputError, match="no temperature shift"):
        ConstantMaterial(60e6, 0.1, nu=0.49).at_temperature(300.0)
    m = load_material("pu-shore-90a-typical").at_temperature(273.15 + 90)
    assert m.temperature_warnings() and "outside the range" in m.temperature_warnings()[0]
