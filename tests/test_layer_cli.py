"""``rbh layer`` and the layer supports through the command line."""

from __future__ import annotations

import json
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_layer_json_of_the_paper_case(cli):
    r = cli("layer", "paper", "--json", "--points", "11")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "k_x",
        "k_y",
        "static_deflection_m",
        "strain",
        "spectrum",
        "natural_frequencies",
        "reference_frequency_hz",
    ):
        assert key in d
    k = 60e6 / 2.98 * 5.408e-3 / 0.002
    assert np.isclose(d["k_x"], k) and np.isclose(d["k_y"], k)
    assert np.isclose(d["static_deflection_m"], 9000 / k, rtol=1e-9)
    assert np.isclose(d["strain"], 9000 / k / 0.002, rtol=1e-9)
    assert len(d["spectrum"]) == 11 and d["spectrum"][-1]["f_hz"] == 200.0
    for s in d["spectrum"]:
        assert set(s) >= {"f_hz", "storage_modulus_pa", "loss_factor"}
        assert s["storage_modulus_pa"] == 60e6 and np.isclose(s["loss_factor"], 0.12)
    # the reference is the first natural frequency; the paper's viscous law gives the link a loss factor
    # omega c / k = 2 eta omega / omega_n there
    f1 = d["natural_frequencies"][0]["f_n_hz"]
    assert np.isclose(d["reference_frequency_hz"], f1)
    wn = np.sqrt(k / 115.0)
    assert np.isclose(d["eta_x"], 2 * 0.12 * 2 * np.pi * f1 / wn, rtol=1e-9)
    assert np.isclose(d["c_x"], 2 * 0.12 * k / wn, rtol=1e-9)


def test_layer_compression_pad_per_direction_and_plot(cli, tmp_path):
    png = tmp_path / "layer.png"
    r = cli("layer", EXAMPLES / "compression_pad.toml", "--json", "--plot", png, "--frequency", "100 Hz")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["reference_frequency_hz"] == 100.0
    G = 60e6 / 2.98
    assert np.isclose(d["k_x"], G * 0.07354**2 / 0.002, rtol=1e-12)
    assert d["k_y"] > 30 * d["k_x"]
    assert np.isclose(d["eta_y"], 0.12) and np.isclose(d["c_y"], 0.12 * d["k_y"] / (2 * np.pi * 100))
    dirs = [m["direction"] for m in d["natural_frequencies"]]
    assert dirs[:2] == ["x", "y"]
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


def test_layer_frequency_dependent_material_reports_properties_at_each_mode(cli):
    r = cli("layer", EXAMPLES / "bushing.toml", "--json", "--points", "5")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    modes = d["natural_frequencies"]
    # E' rises with frequency: higher modes see a stiffer material
    assert modes[-1]["storage_modulus_pa"] > modes[0]["storage_modulus_pa"]
    assert d["support"]["material"]["status"] == "typical, not measured"
    E = [s["storage_modulus_pa"] for s in d["spectrum"]]
    assert len(E) == 5 and all(b > a for a, b in pairwise(E))


def test_static_cli_warns_above_allowable_strain(cli):
    r = cli("static", "paper", "--set", "support.allowable_strain=0.05")
    assert r.returncode == 0
    assert "rbh: warning:" in r.stderr and "allowable strain 0.05" in r.stderr
    r = cli("static", "paper")
    assert r.returncode == 0 and "warning" not in r.stderr


def test_modal_and_frf_run_with_a_frequency_dependent_bushing(cli):
    r = cli("modal", EXAMPLES / "bushing.toml", "--json")
    assert r.returncode == 0, r.stderr
    assert "iterated at its own natural frequency" in json.loads(r.stdout)["method"]
    r = cli("frf", EXAMPLES / "bushing.toml", "--json", "--df", "1")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["peaks"]


@pytest.mark.parametrize(
    "args, words",
    [
        (("layer", "paper", "--set", "support.type=rigid"), "support.type"),
        (("layer", "paper", "--frequency", "-3 Hz"), "--frequency"),
        (("layer", "paper", "--points", "1"), "--points"),
        (("layer", "paper", "--plot", "out.jpg"), "--plot"),
        (("layer", EXAMPLES / "bushing.toml", "--set", 'support.material="pu-nothing"'), "support.material"),
        (("layer", "paper", "--set", 'support.temperature="40 degC"'), "support.temperature"),
        (("static", "paper", "--set", 'support.type="bushing"'), "support"),
        (("modal", "paper", "--set", 'support.damping="viscous"'), "support.damping"),
        (("layer", "paper", "--set", "support.allowable_strain=0"), "support.allowable_strain"),
    ],
)
def test_bad_input_through_the_cli(cli, tmp_path, args, words):
    r = cli(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rbh: error:") and words in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out.jpg").exists()


def test_bad_material_file_through_the_cli(cli, tmp_path):
    cfg = (
        (EXAMPLES / "compression_pad.toml")
        .read_text()
        .replace(
            '[support.material]            # the paper\'s material, inline\nname = "paper PU"\nE = "60 MPa"',
            '[support.material]\nname = "paper PU"\nE = "sixty MPa"',
        )
    )
    (tmp_path / "bad.toml").write_text(cfg)
    r = cli("layer", "bad.toml", "--plot", "x.png")
    assert r.returncode == 2 and "support.material.E" in r.stderr
    assert not (tmp_path / "x.png").exists()
