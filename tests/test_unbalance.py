"""Unbalance response over speed against closed forms and independent computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import rbh
from rbh.analysis.unbalance import UnbalanceSpec, orbit_axes, required_margin, separation_margin, unbalance_response
from rbh.errors import InputError

M_I = 140.0
K_B = 1.0833e8
C_B = 4926.0


def single_mass(kx=K_B, ky=None, c=C_B):
    bearing = {"model": "linear", "c": c}
    if ky is None:
        bearing["k"] = kx
    else:
        bearing.update({"kx": kx, "ky": ky})
    return rbh.machine_from_dict(
        {
            "masses": {"m_i": M_I, "m_o": 115.0},
            "bearing": bearing,
            "support": {"type": "rigid"},
            "frf": {"input": "y_i", "output": "y_i"},
        }
    )


def test_single_mass_closed_form():
    e = 20e-6
    machine = single_mass()
    wn = math.sqrt(K_B / M_I)
    zeta = C_B / (2 * math.sqrt(K_B * M_I))
    speeds = np.linspace(0, 3 * wn / (2 * math.pi), 901)
    res = unbalance_response(machine.system(), UnbalanceSpec(eccentricity=e), speeds)
    r = 2 * np.pi * speeds / wn
    exact = e * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    major, minor, forward = res.orbit("i")
    np.testing.assert_allclose(major, exact, rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(minor, exact, rtol=1e-9, atol=1e-20)  # isotropic: a circle
    assert forward[1:].all()
    # the critical speed is the peak of r^2/sqrt(...): r = 1/sqrt(1 - 2 zeta^2)
    (crit,) = res.criticals
    expected = wn / math.sqrt(1 - 2 * zeta**2) / (2 * math.pi)
    assert crit["speed_hz"] == pytest.approx(expected, rel=1e-7)
    # half-power points of the closed form, solved independently
    from scipy.optimize import brentq

    peak = e / (2 * zeta * math.sqrt(1 - zeta**2))
    amp = lambda rr: e * rr**2 / math.sqrt((1 - rr**2) ** 2 + (2 * zeta * rr) ** 2) - peak / math.sqrt(2)
    r_pk = 1 / math.sqrt(1 - 2 * zeta**2)
    r1, r2 = brentq(amp, 0.5, r_pk), brentq(amp, r_pk, 2.9)
    assert crit["amplification_factor"] == pytest.approx(r_pk / (r2 - r1), rel=1e-7)
    assert crit["amplification_factor"] == pytest.approx(1 / (2 * zeta), rel=0.02)  # light damping: 1/(2 zeta)


def test_isotropic_chain_gives_circular_forward_orbits():
    machine = rbh.load_machine("paper", [("unbalance.eccentricity", "20 um")])
    res = unbalance_response(machine.system(), machine.extras["unbalance"], np.linspace(1, 200, 300))
    for n in ("i", "o"):
        major, minor, forward = res.orbit(n)
        np.testing.assert_allclose(minor, major, rtol=1e-9)
        assert forward.all()
        # forward circle: Y = -i X
        np.testing.assert_allclose(res.Y[n], -1j * res.X[n], rtol=1e-9)


def test_anisotropic_bearing_gives_ellipses_and_two_criticals():
    kx, ky = 0.6e8, 1.5e8
    machine = single_mass(kx, ky)
    res = unbalance_response(machine.system(), UnbalanceSpec(eccentricity=10e-6), np.linspace(1, 250, 2000))
    major, minor, _ = res.orbit("i")
    assert np.all(minor[1:] < 0.999 * major[1:])
    assert len(res.criticals) == 2
    for c, k in zip(res.criticals, (kx, ky), strict=True):
        wn = math.sqrt(k / M_I)
        zeta = C_B / (2 * math.sqrt(k * M_I))
        # each direction is a single-mass system; the other direction's tail moves the peak a little
        assert c["speed_hz"] == pytest.approx(wn / math.sqrt(1 - 2 * zeta**2) / (2 * math.pi), rel=2e-3)
    # between the criticals x is above its resonance and y below: the whirl is backward there
    mid = (res.speed_hz > res.criticals[0]["speed_hz"] * 1.05) & (res.speed_hz < res.criticals[1]["speed_hz"] * 0.95)
    assert not orbit_axes(res.X["i"], res.Y["i"])[2][mid].any()


def test_low_speed_asymptote_is_omega_squared():
    machine = rbh.load_machine("paper", [("unbalance.moment", "500 g*mm")])
    system = machine.system()
    res = unbalance_response(system, machine.extras["unbalance"], np.array([0.01, 0.02, 0.04]))
    major = res.orbit("i")[0]
    np.testing.assert_allclose(major[1:] / major[:-1], 4.0, rtol=1e-6)
    # the quasi-static limit U Omega^2 K(0)^-1 (forward force), independently
    K = system.K(0.0)[0]
    U = 5e-4
    w = 2 * np.pi * 0.01
    q = np.linalg.solve(K, U * w**2 * np.array([1, -1j, 0, 0]))
    assert major[0] == pytest.approx(orbit_axes(q[0], q[1])[0], rel=1e-6)


@pytest.mark.parametrize("example", ["paper", "bushing", "compression_pad"])
def test_foundation_force_equals_layer_force(example):
    machine = rbh.load_machine(example, [("unbalance.eccentricity", "20 um")])
    system = machine.system()
    speeds = np.linspace(1, 150, 50)
    res = unbalance_response(system, machine.extras["unbalance"], speeds)
    w = 2 * np.pi * speeds
    layer = machine.support
    K = layer.directional_stiffness(w)  # complex (k*_x, k*_y) from the layer's own law
    if layer.damping_law != "hysteretic":  # a viscous law keeps k' and puts the loss into c
        K = K.real
    link = system.link("support")
    c = link.damping(w)
    fx = (K[:, 0] + 1j * w * c[:, 0, 0]) * res.X["o"]
    fy = (K[:, 1] + 1j * w * c[:, 1, 1]) * res.Y["o"]
    f = res.forces["foundation"]
    np.testing.assert_allclose(f[:, 0], fx, rtol=1e-9)
    np.testing.assert_allclose(f[:, 1], fy, rtol=1e-9)
    # Newton for the whole assembly: foundation force = unbalance force + sum of m Omega^2 q
    U = res.moment_kg_m
    F = U * w[:, None] ** 2 * np.array([1, -1j])[None, :]
    inertia = sum(machine.masses[n] * w[:, None] ** 2 * np.stack([res.X[n], res.Y[n]], axis=1) for n in ("i", "o"))
    np.testing.assert_allclose(f, F + inertia, rtol=1e-7, atol=1e-9 * np.abs(F).max())
    ecc = np.abs(orbit_axes(f[:, 0], f[:, 1])[0] - res.force_foundation_n)
    assert ecc.max() <= 1e-12 * res.force_foundation_n.max()


def test_grade_uses_service_speed():
    machine = rbh.load_machine("paper", [("unbalance.grade", "G6.3"), ("unbalance.service_speed", "1500 rpm")])
    res = unbalance_response(machine.system(), machine.extras["unbalance"], np.linspace(0, 50, 11))
    assert res.moment_kg_m == pytest.approx(M_I * 6.3e-3 / (2 * math.pi * 25.0), rel=1e-12)


def test_api_margins():
    assert required_margin(2.0, True) == 0.0
    assert required_margin(None, True) == 0.0
    assert required_margin(5.0, True) == pytest.approx(0.17 * (1 - 1 / 3.5))
    assert required_margin(5.0, False) == pytest.approx(0.10 + 0.17 * (1 - 1 / 3.5))
    assert required_margin(1e6, True) == pytest.approx(0.16)
    assert required_margin(1e6, False) == pytest.approx(0.26)
    assert float(separation_margin(20.0, 24.0, 26.0)) == pytest.approx(0.2)
    assert float(separation_margin(31.2, 24.0, 26.0)) == pytest.approx(0.2)
    assert float(separation_margin(25.0, 24.0, 26.0)) < 0


def test_critical_in_band_fails(cli, tmp_path):
    r = cli(
        "unbalance",
        "paper",
        "--speed",
        "0:8000 rpm",
        "--operating",
        "4000:4200 rpm",
        "--set",
        "unbalance.grade=G6.3",
        "--json",
        "--plot",
        "u.png",
        "--csv",
        "u.csv",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["ok"] is False and d["critical_speeds"][0]["ok"] is False
    p = d["points"][10]
    assert {"speed_rpm", "speed_hz", "orbit", "force_bearing_n", "force_foundation_n"} <= set(p)
    assert {"major_m", "minor_m"} <= set(p["orbit"]["i"]) and "o" in p["orbit"]
    c = d["critical_speeds"][0]
    assert {"speed_rpm", "amplification_factor", "separation_margin", "required_margin", "ok"} <= set(c)
    assert d["grade"] == "G6.3" and "units" in d
    assert (tmp_path / "u.png").stat().st_size > 1000
    assert (tmp_path / "u.csv").read_text().startswith("speed_rpm,speed_hz,major_i_m")


@pytest.mark.parametrize(
    "args",
    [
        ["--speed", "6000:0 rpm"],
        ["--speed", "0:6000 kg"],
        ["--speed", "0:6000 rpm", "--points", "2"],
        ["--speed", "0:6000 rpm", "--operating", "1500 rpm"],
        ["--speed", "0:6000 rpm", "--set", "unbalance.grade=G7"],
        ["--speed", "0:6000 rpm", "--set", "unbalance.eccentricity=-1 um"],
        ["--speed", "0:6000 rpm", "--set", "unbalance.node=x"],
        ["--speed", "0:1e308 rpm"],  # omega^2 M overflows: a range error, not NaN orbits (or a traceback with --json)
        ["--speed", "0:1e308 rpm", "--json"],
    ],
)
def test_bad_input_one_line_exit_2(cli, tmp_path, args):
    if not any("unbalance." in a for a in args):
        args = args + ["--set", "unbalance.grade=G6.3"]
    r = cli("unbalance", "paper", *args, "--plot", "bad.png")
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "error" in r.stderr
    assert not (tmp_path / "bad.png").exists()


def test_missing_section_is_an_input_error(cli):
    r = cli("unbalance", "paper", "--speed", "0:6000 rpm")
    assert r.returncode == 2 and "unbalance" in r.stderr


def test_spec_validation():
    with pytest.raises(InputError):
        UnbalanceSpec()
    with pytest.raises(InputError):
        UnbalanceSpec(eccentricity=1e-6, moment=1e-4)


def test_bearing_force_is_the_shaft_links_force():
    """Newton for the shaft alone: the bearing carries the unbalance force minus the shaft's inertia."""
    for name in ("paper", "paper_extended"):
        machine = rbh.load_machine(name, [("unbalance.eccentricity", "20 um")])
        res = unbalance_response(machine.system(), machine.extras["unbalance"], np.linspace(1, 150, 40))
        w = 2 * np.pi * res.speed_hz
        F = res.moment_kg_m * w**2
        f = F[:, None] * np.array([1, -1j]) + machine.masses["i"] * w[:, None] ** 2 * np.stack(
            [res.X["i"], res.Y["i"]], axis=1
        )
        np.testing.assert_allclose(res.force_bearing_n, orbit_axes(f[:, 0], f[:, 1])[0], rtol=1e-7)


def test_orbits_at_chosen_speeds(cli, tmp_path):
    r = cli(
        "unbalance",
        "paper",
        "--speed",
        "0:6000 rpm",
        "--set",
        "unbalance.eccentricity=20 um",
        "--orbits",
        "1500,3000 rpm",
        "--json",
        "--plot",
        "o.png",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert [o["speed_rpm"] for o in d["orbits"]] == pytest.approx([1500, 1500, 3000, 3000])
    # the orbit at 3000 rpm agrees with the grid point at 3000 rpm
    (p,) = [p for p in d["points"] if abs(p["speed_rpm"] - 3000) < 1e-6]
    o = [o for o in d["orbits"] if o["node"] == "i" and o["speed_rpm"] == pytest.approx(3000)][0]
    assert o["major_m"] == pytest.approx(p["orbit"]["i"]["major_m"], rel=1e-12)
    assert (tmp_path / "o.png").exists()
