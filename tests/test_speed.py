"""Running-speed check: margins against the modes, transmissibility, bearing frequencies, speed units."""

import json
import math

import pytest

import rbh
from rbh.analysis.speed import bearing_frequencies, speed_check
from rbh.errors import InputError
from rbh.units import parse_speed

from helpers import one_dof


@pytest.mark.parametrize(
    "text,rev_s",
    [
        ("1500 rpm", 25.0),
        ("25 Hz", 25.0),
        ("50 rad/s", 50 / (2 * math.pi)),
        ("1.5 krpm", 25.0),
        (12.5, 12.5),
        ("0.5 rps", 0.5),
    ],
)
def test_parse_speed(text, rev_s):
    assert parse_speed(text, "speed") == pytest.approx(rev_s, rel=1e-12)


@pytest.mark.parametrize("bad", ["3 kg", "-10 rpm", "0 Hz", "fast", None])
def test_parse_speed_refuses(bad):
    with pytest.raises(InputError, match="speed"):
        parse_speed(bad, "speed")


def test_margins_and_transmissibility_one_dof():
    m, k, c = 140.0, 1.0e8, 5.0e3
    fn = math.sqrt(k / m) / (2 * math.pi)
    zeta = c / (2 * math.sqrt(k * m))
    res = speed_check(one_dof(m, k, c), speed_hz=100.0, orders=(1, 2), margin=0.15, force_dof="x_i")
    (mode,) = res.modes
    assert mode.f_n_hz == pytest.approx(fn, rel=1e-12)
    for p in res.pairs():
        assert p["separation_margin"] == pytest.approx(abs(fn - p["f_excitation_hz"]) / p["f_excitation_hz"])
        assert p["amplification_factor"] == pytest.approx(1 / (2 * zeta))
    # 2x = 200 Hz is within 15 % of f_n = 134.5 Hz? no: 32.7 % -> fine; 1x = 100 Hz -> 34.5 %
    assert res.ok
    for f, t in res.transmissibility.values():
        w = 2 * math.pi * f
        exact = math.sqrt((k**2 + (c * w) ** 2) / ((k - m * w**2) ** 2 + (c * w) ** 2))
        assert t == pytest.approx(exact, rel=1e-9)
    near = speed_check(one_dof(m, k, c), speed_hz=fn * 1.05, orders=(1,), force_dof="x_i")
    assert not near.ok and near.pairs()[0]["too_close"]


def test_bearing_frequencies_closed_form():
    m = rbh.load_machine("paper", {"bearing": {"model": "hertz", "designation": "6312", "c": 1000.0}})
    b = m.bearing
    D, dm, Z = b.rolling.element_diameter, b.rolling.pitch_diameter, b.Z
    f = bearing_frequencies(b, 25.0)
    assert f["FTF (cage)"] == pytest.approx(25.0 / 2 * (1 - D / dm), rel=1e-12)
    assert f["BPFO"] == pytest.approx(Z * 25.0 / 2 * (1 - D / dm), rel=1e-12)
    assert f["BPFI"] == pytest.approx(Z * 25.0 / 2 * (1 + D / dm), rel=1e-12)
    assert bearing_frequencies(rbh.load_machine("paper").bearing, 25.0) == {}


def test_speed_cli(cli, tmp_path):
    r = cli("speed", "paper", "--speed", "1500 rpm", "--json", "--csv", tmp_path / "s.csv")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["speed_hz"] == pytest.approx(25.0) and d["speed_rpm"] == pytest.approx(1500.0)
    assert {p["excitation"] for p in d["pairs"]} == {"1x", "2x"}
    assert (tmp_path / "s.csv").read_text().startswith("excitation,")
    bad = cli("speed", "paper", "--speed", "3 kg", "--csv", tmp_path / "t.csv")
    assert bad.returncode == 2 and "--speed" in bad.stderr and not (tmp_path / "t.csv").exists()
    bad2 = cli("speed", "paper", "--speed", "1500 rpm", "--margin", "150")
    assert bad2.returncode == 2 and "--margin" in bad2.stderr
