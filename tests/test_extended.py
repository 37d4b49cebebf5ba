"""The extended model (ball set and cage as DOFs) against the 4-DOF model and closed forms."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
import scipy.linalg

from rbh.analysis.frf import frf
from rbh.analysis.modal import modal
from rbh.analysis.static import static
from rbh.config import load_machine, machine_from_dict
from rbh.errors import InputError
from rbh.bearing.designations import lookup
from rbh.extended import DEFAULTS, PAPER_BEARING, cage_mass, element_set_mass, hertz_inner_share, table_bearing

from conftest import EXAMPLES

EXT = EXAMPLES / "paper_extended.toml"
F = np.arange(0.1, 200.0001, 0.5)


def ext(overrides=()):
    return load_machine(EXT, overrides)


def four(overrides=()):
    return load_machine("paper", overrides)


def test_example_is_the_paper_case_with_the_defaults():
    """examples/paper_extended.toml = paper.toml + dofs = "extended" with the documented defaults."""
    a = ext().system()
    b = four([("model.dofs", "extended")]).system()
    assert a.dofs == b.dofs == ("x_i", "y_i", "x_o", "y_o", "x_r", "y_r", "x_c", "y_c")
    np.testing.assert_allclose(a.M, b.M, rtol=1e-15)
    np.testing.assert_allclose(a.K(0.0), b.K(0.0), rtol=1e-12)
    np.testing.assert_allclose(a.C(0.0), b.C(0.0), rtol=1e-12)
    raw = tomllib.loads(EXT.read_text())
    assert raw["extended"]["inner_share"] == DEFAULTS["inner_share"]
    assert float(raw["extended"]["m_r"].split()[0]) == DEFAULTS["m_r"]
    assert float(raw["extended"]["m_c"].split()[0]) == DEFAULTS["m_c"]


def test_defaults_are_the_6312_of_the_bearing_table():
    """m_r, m_c, s of the paper case: the 6312 row of rbh/data/bearings.csv, by the formulas written out."""
    row = lookup("6312")
    b = PAPER_BEARING
    assert (b.element, b.Z, b.element_diameter, b.pitch_diameter, b.f_inner, b.f_outer) == (
        row["element"],
        row["Z"],
        row["element_diameter"],
        row["pitch_diameter"],
        row["f_inner"],
        row["f_outer"],
    )
    D, dm = row["element_diameter"], row["pitch_diameter"]
    m_r = row["Z"] * 7850 * math.pi * D**3 / 6
    m_c = 7850 * 2 * math.pi * dm * (0.55 * D) * (0.07 * D) * (1 - 0.15)
    assert element_set_mass(b) == pytest.approx(m_r, rel=1e-14)
    assert cage_mass(b) == pytest.approx(m_c, rel=1e-14)
    assert DEFAULTS["m_r"] == pytest.approx(m_r, rel=2e-3)
    assert DEFAULTS["m_c"] == pytest.approx(m_c, rel=2e-3)
    assert DEFAULTS["inner_share"] == pytest.approx(hertz_inner_share(b), abs=5e-4)
    assert 0.1 < m_c / m_r < 0.3  # a pressed-steel cage weighs a fraction of its ball set


def test_default_bearing_is_the_one_of_the_hertz_model():
    """[bearing] designation = "6312" and the extended defaults describe one and the same bearing."""
    rolling = load_machine(EXAMPLES / "bearing_6312.toml").bearing.rolling
    for a, b in zip(rolling.contacts, PAPER_BEARING.contacts, strict=True):
        assert (a.R_x, a.R_y, a.E_prime, a.constant) == (b.R_x, b.R_y, b.E_prime, b.constant)
    assert rolling.K_n == PAPER_BEARING.K_n


@pytest.mark.parametrize("designation", ["6312", "6205", "NU212"])
def test_hertz_share_is_the_ratio_of_tangent_compliances(designation):
    """s = (d delta_in/dP) / (d delta_in/dP + d delta_out/dP) at equal element loads, by finite differences
    of the bearing package's own contact deflections (balls: Hertz, rollers: Palmgren)."""
    b = table_bearing(designation)
    inner, outer = b.contacts
    P, h = 2000.0, 1e-3

    def compliance(contact):
        return (contact.deflection(P * (1 + h)) - contact.deflection(P * (1 - h))) / (2 * h * P)

    ci, co = compliance(inner), compliance(outer)
    assert hertz_inner_share(b) == pytest.approx(ci / (ci + co), rel=1e-6)


def test_hertz_share_follows_conformity():
    """Equal grooves: the inner contact (convex race, smaller R_x) is the softer one, s > 1/2; a tighter
    inner groove makes it stiffer (smaller share), a looser one softer."""
    b = PAPER_BEARING
    assert b.f_inner == b.f_outer and hertz_inner_share(b) > 0.5
    tight = hertz_inner_share(dataclasses.replace(b, f_inner=0.51))
    loose = hertz_inner_share(dataclasses.replace(b, f_inner=0.54))
    assert tight < hertz_inner_share(b) < loose


def test_contacts_in_series_give_back_K_b():
    s = ext().system()
    kb = four().system().link("bearing").stiffness.constant
    ki = s.link("inner-contact").stiffness.constant
    ko = s.link("outer-contact").stiffness.constant
    np.testing.assert_allclose(np.linalg.inv(np.linalg.inv(ki) + np.linalg.inv(ko)), kb, rtol=1e-14)


@pytest.mark.parametrize("over", [[], [("support.type", "rigid")]], ids=["layer", "rigid"])
def test_static_displacements_equal_the_4dof_model(over):
    a, b = static(ext(over).system()), static(four(over).system())
    for dof in ("x_i", "y_i", "x_o", "y_o"):
        assert a[dof] == pytest.approx(b[dof], rel=1e-12, abs=1e-18)
    s = DEFAULTS["inner_share"]
    Q = 9000.0
    kb = 1.0833e8
    assert a["y_i"] - a["y_r"] == pytest.approx(s * Q / kb, rel=1e-12)
    assert a["y_r"] - a["y_o"] == pytest.approx((1 - s) * Q / kb, rel=1e-12)
    assert a["y_c"] == pytest.approx(a["y_r"], rel=1e-12)  # the cage carries no static load
    np.testing.assert_allclose(a.foundation_force, [0.0, Q], atol=1e-9)


def test_dynamic_condensation_matches_the_closed_form():
    """Schur complement of D(omega) over the r, c DOFs = the closed form of docs/lagrange.md."""
    system = ext().system()
    omega = 2 * np.pi * np.array([5.0, 68.0, 150.0, 1800.0])
    D = system.dynamic_stiffness(omega)
    idx = {d: system.index(d) for d in system.dofs}
    keep = [idx[d] for d in ("x_i", "x_o")]
    drop = [idx[d] for d in ("x_r", "y_r", "x_c", "y_c")]
    keep_all = [idx[d] for d in ("x_i", "y_i", "x_o", "y_o")]
    Dc = D[:, keep_all][:, :, keep_all] - D[:, keep_all][:, :, drop] @ np.linalg.solve(
        D[:, drop][:, :, drop], D[:, drop][:, :, keep_all]
    )
    m = system.masses
    w = omega

    def z(name):
        link = system.link(name)
        return link.stiffness(w)[:, 0, 0] + 1j * w * link.damping(w)[:, 0, 0]

    Zi, Zo, Zc, Zp = z("inner-contact"), z("outer-contact"), z("cage"), z("support")
    m_eff = m["r"] + m["c"] * Zc / (Zc - w**2 * m["c"])
    Dr = Zi + Zo - w**2 * m_eff
    closed = np.stack(
        [
            np.stack([-(w**2) * m["i"] + Zi - Zi**2 / Dr, -Zi * Zo / Dr], -1),
            np.stack([-Zi * Zo / Dr, -(w**2) * m["o"] + Zo + Zp - Zo**2 / Dr], -1),
        ],
        -2,
    )
    got = Dc[:, [0, 2]][:, :, [0, 2]]  # x rows and columns of (x_i, y_i, x_o, y_o)
    np.testing.assert_allclose(got, closed, rtol=1e-10)
    assert keep  # x_i, x_o are the rows compared


def test_massless_limit_is_the_4dof_model():
    h4 = frf(four().system(), "y_i", ["y_i", "y_o"], F).H
    eps = np.array([1e-2, 1e-3, 1e-4, 1e-6])
    errs = []
    for e in eps:
        m = ext([("extended.m_r", DEFAULTS["m_r"] * e), ("extended.m_c", DEFAULTS["m_c"] * e)])
        he = frf(m.system(), "y_i", ["y_i", "y_o"], F).H
        errs.append(np.max(np.abs(he - h4) / np.abs(h4)))
    errs = np.array(errs)
    # the difference is linear in the masses: a log-log slope of 1 where it is far above round-off
    # (at eps = 1e-6 round-off of the ~1e-8 difference is a few per cent, so only a bound there)
    slope = np.polyfit(np.log(eps[:3]), np.log(errs[:3]), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.01)
    assert errs[3] < 2 * errs[2] * eps[3] / eps[2]


def test_low_frequency_agreement_with_the_4dof_model():
    f = np.array([1.0, 2.0, 5.0, 10.0, 20.0])
    h4 = frf(four().system(), "y_i", "y_o", f)["y_o", "y_i"]
    he = frf(ext().system(), "y_i", "y_o", f)["y_o", "y_i"]
    rel = np.abs(he - h4) / np.abs(h4)
    assert np.all(rel < 2e-4)
    # quasi-static inertia of the extra mass: the difference grows as f^2 (next term f^4: 8 % at 20 Hz)
    np.testing.assert_allclose(rel[:4] / f[:4] ** 2, rel[0] / f[0] ** 2, rtol=0.03)
    # over the whole band the largest difference sits at the resonance and stays near 1 %
    h4b = frf(four().system(), "y_i", "y_o", F)["y_o", "y_i"]
    heb = frf(ext().system(), "y_i", "y_o", F)["y_o", "y_i"]
    assert np.max(np.abs(heb - h4b) / np.abs(h4b)) < 0.02


def test_first_mode_shift_matches_first_order_perturbation():
    s = DEFAULTS["inner_share"]
    sys4 = four().system()
    u = modal(sys4).undamped[0]
    phi = np.array([u.shape[d] for d in sys4.dofs])
    d = "y" if abs(u.shape["y_i"]) > abs(u.shape["x_i"]) else "x"
    ur = (1 - s) * u.shape[f"{d}_i"] + s * u.shape[f"{d}_o"]
    est = u.f_hz * (1 - 0.5 * (DEFAULTS["m_r"] + DEFAULTS["m_c"]) * ur**2 / (phi @ sys4.M @ phi))
    got = modal(ext().system()).undamped[0].f_hz
    assert got == pytest.approx(est, rel=1e-5)
    assert got < u.f_hz


@pytest.mark.parametrize("over", [[], [("support.type", "rigid")]], ids=["layer", "rigid"])
def test_extra_modes_lie_far_above_the_band(over):
    me = ext(over).system()
    res = modal(me)
    n4 = len(modal(four(over).system()).modes)
    assert len(res.modes) == n4 + 4
    in_band = [m for m in res.modes if m.f_n_hz <= 200.0]
    four_band = [m for m in modal(four(over).system()).modes if m.f_n_hz <= 200.0]
    assert len(in_band) == len(four_band)  # no added mode in 0-200 Hz
    for a, b in zip(in_band, four_band, strict=True):
        assert a.f_n_hz == pytest.approx(b.f_n_hz, rel=1e-3)
    # ball set + cage with i and o held still: a two-mass problem
    k = {n: me.link(n).stiffness.constant[0, 0] for n in ("inner-contact", "outer-contact", "cage")}
    K = np.array([[k["inner-contact"] + k["outer-contact"] + k["cage"], -k["cage"]], [-k["cage"], k["cage"]]])
    est = np.sqrt(scipy.linalg.eigh(K, np.diag([me.masses["r"], me.masses["c"]]), eigvals_only=True)) / (2 * np.pi)
    und = sorted(u.f_hz for u in res.undamped)[-4:]
    np.testing.assert_allclose(und[::2], est, rtol=0.01)
    assert min(und) > 1000.0


def test_cage_coupling_does_not_matter_in_the_band():
    h0 = frf(ext().system(), "y_i", "y_o", F)["y_o", "y_i"]
    for k in ("1e6 N/m", "1e8 N/m"):
        h = frf(ext([("extended.cage.k", k)]).system(), "y_i", "y_o", F)["y_o", "y_i"]
        assert np.max(np.abs(h - h0) / np.abs(h0)) < 1e-4


def test_frf_and_modal_by_extra_dof_names():
    system = ext().system()
    r = frf(system, "y_i", ["y_r", "y_c"], F)
    # at low frequency the ball set sits between the raceways: y_r = (1 - s) y_i + s y_o
    s = DEFAULTS["inner_share"]
    h = frf(system, "y_i", ["y_i", "y_o", "y_r"], np.array([0.5]))
    hi, ho, hr = h.H[0, :, 0]
    assert hr == pytest.approx((1 - s) * hi + s * ho, rel=1e-5)
    assert r["y_c", "y_i"].shape == F.shape


def test_hysteretic_and_tabulated_coefficients_split_too():
    m = ext([("support.damping", "hysteretic"), ("bearing.c", {"f_hz": [0, 200], "value": ["4 kN*s/m", "6 kN*s/m"]})])
    system = m.system()
    assert not system.is_constant
    w = 2 * np.pi * np.array([10.0, 150.0])
    zi = system.link("inner-contact").damping(w)
    zo = system.link("outer-contact").damping(w)
    cb = m.bearing.link(m).damping(w)
    np.testing.assert_allclose(np.linalg.inv(np.linalg.inv(zi) + np.linalg.inv(zo)), cb, rtol=1e-12)
    res = modal(system)
    assert len(res.modes) == 8


@pytest.mark.parametrize(
    "key,value,field",
    [
        ("extended.inner_share", 1.0, "extended.inner_share"),
        ("extended.inner_share", 0, "extended.inner_share"),
        ("extended.m_r", "-1 kg", "extended.m_r"),
        ("extended.m_c", "3 m", "extended.m_c"),
        ("extended.cage.kk", "1e7 N/m", "extended.cage.kk"),
        ("extended.mass", "1 kg", "extended.mass"),
    ],
)
def test_bad_extended_input_is_refused(key, value, field):
    with pytest.raises(InputError) as exc:
        ext([(key, value)])
    assert exc.value.field == field


def test_unknown_model_is_refused_and_4dof_config_unchanged():
    with pytest.raises(InputError) as exc:
        four([("model.dofs", "eight")])
    assert exc.value.field == "model.dofs" and "extended" in str(exc.value)
    assert four().system().dofs == ("x_i", "y_i", "x_o", "y_o")


def test_load_on_the_ball_set():
    raw = tomllib.loads(EXT.read_text())
    raw["load"]["node"] = "r"
    m = machine_from_dict(raw)
    st = static(m.system())
    assert st["y_r"] > st["y_o"] and st["y_i"] == pytest.approx(st["y_r"], rel=1e-12)
    with pytest.raises(InputError):
        machine_from_dict(tomllib.loads((EXAMPLES / "paper.toml").read_text()), [("load.node", "r")])


def test_cli_on_the_extended_example(cli):
    import json

    r = cli("modal", EXT, "--json")
    assert r.returncode == 0, r.stderr
    modes = json.loads(r.stdout)["modes"]
    assert len(modes) == 8 and sum(m["f_n_hz"] <= 200 for m in modes) == 2
    r = cli("static", "paper", "--set", "extended.inner_share=2", "--set", 'model.dofs="extended"')
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "extended.inner_share" in r.stderr


def test_frf_and_static_commands_on_the_extended_example(capsys):
    import json

    from rbh.cli import main

    assert main(["frf", str(EXT), "--input", "y_i", "--output", "y_r", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["outputs"] == ["y_r"]
    assert main(["static", str(EXT)]) == 0
    out = capsys.readouterr().out
    assert "inner-contact" in out and "y_c" in out


def test_with_a_hertz_bearing_the_split_and_masses_come_from_its_geometry():
    m = load_machine(EXAMPLES / "bearing_6312.toml", [("model.dofs", "extended")])
    system = m.system()
    rolling = m.bearing.rolling
    s = system.link("inner-contact").info["inner_share"]
    inner, outer = rolling.contacts
    assert s == pytest.approx(outer.constant ** (2 / 3) / (inner.constant ** (2 / 3) + outer.constant ** (2 / 3)))
    assert s == hertz_inner_share(rolling)
    D = rolling.element_diameter
    assert system.masses["r"] == pytest.approx(rolling.Z * 7850 * math.pi * D**3 / 6)
    assert system.masses["c"] == cage_mass(rolling)
    # the same 6312 as the defaults of the linear-K_b paper case (which are rounded to 3 digits)
    assert system.masses["r"] == pytest.approx(DEFAULTS["m_r"], rel=2e-3)
    assert system.masses["c"] == pytest.approx(DEFAULTS["m_c"], rel=2e-3)
    assert s == pytest.approx(DEFAULTS["inner_share"], abs=5e-4)
    # in series the contacts are the Hertz K_b of the 4-DOF model (full 2x2 from the load zone)
    kb = m.bearing.link(m).stiffness.constant
    ki, ko = system.link("inner-contact").stiffness.constant, system.link("outer-contact").stiffness.constant
    np.testing.assert_allclose(np.linalg.inv(np.linalg.inv(ki) + np.linalg.inv(ko)), kb, rtol=1e-12)
    assert system.info["extended"]["sources"]["inner_share"].startswith("from the Hertz")
    assert system.info["extended"]["sources"]["m_c"].startswith("from the [bearing] geometry")
    # explicit values win
    m2 = load_machine(
        EXAMPLES / "bearing_6312.toml",
        [("model.dofs", "extended"), ("extended.inner_share", 0.3), ("extended.m_c", "0.2 kg")],
    )
    s2 = m2.system()
    assert s2.link("inner-contact").info["inner_share"] == 0.3
    assert s2.masses["c"] == 0.2 and s2.info["extended"]["sources"]["m_c"] == "given"
    # the default cage damping follows the cage mass: zeta = 5 % of the cage on k_rc
    c_rc = s2.link("cage").damping.constant[0, 0]
    assert c_rc == pytest.approx(2 * 0.05 * math.sqrt(1e7 * 0.2), rel=1e-12)
    # the static deflections of the two models with a Hertz bearing: tests/test_review_fixes_b.py
