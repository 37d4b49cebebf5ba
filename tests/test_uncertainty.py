"""Uncertainty propagation and Sobol sensitivity against the delta method and closed forms."""

import json

import numpy as np
import pytest
from scipy import stats

import rbh
from rbh.cli import main
from rbh.study.uncertainty import Distribution, propagate, sample_unit, sobol_indices

pytest.importorskip("SALib")
pytest.importorskip("xarray")

PAPER = rbh.config.read_config("paper")[0]


def _config(entries: dict, **settings) -> dict:
    raw = {k: v for k, v in PAPER.items()}
    raw["uncertainty"] = {**settings, **entries}
    return raw


def _f1(E: float) -> float:
    return rbh.modal(rbh.load_machine("paper", {"support.E": E}).system()).f_n_hz[0]


def test_monte_carlo_matches_delta_method_for_a_small_spread():
    """E ~ N(60 MPa, 0.6 MPa): mean f1 ~ f1(mu) + f''/2 sigma^2, std f1 ~ |f'| sigma (first-order propagation)."""
    mu, sigma, n = 60e6, 0.6e6, 600
    raw = _config({"support.E": {"dist": "normal", "mean": "60 MPa", "std": "0.6 MPa"}}, seed=7, sobol_base=0)
    res = propagate(raw, samples=n, method="mc", outputs=("modes",), progress=False)
    h = 0.5 * sigma
    f0, fp, fm = _f1(mu), _f1(mu + h), _f1(mu - h)
    d1 = (fp - fm) / (2 * h)
    d2 = (fp - 2 * f0 + fm) / h**2
    s = res.statistics()["f1_hz"]
    sd = abs(d1) * sigma
    assert abs(s["mean"] - (f0 + 0.5 * d2 * sigma**2)) < 4 * sd / np.sqrt(n)
    assert s["std"] == pytest.approx(sd, rel=0.12)  # standard error of a std from 600 samples ~ 3 %
    assert s["p05"] < s["p50"] < s["p95"]


def test_sobol_indices_of_an_additive_function_match_closed_form():
    """y = x1 + 2 x2 + 0 x3, x_i ~ U(0, 1): S1 = ST = (1, 4, 0) / 5."""
    ppf = [lambda u: u] * 3
    out = sobol_indices(["x1", "x2", "x3"], ppf, lambda X: {"y": X[:, 0] + 2 * X[:, 1] + 0 * X[:, 2]}, 4096, 1)
    exact = {"x1": 0.2, "x2": 0.8, "x3": 0.0}
    for k, v in exact.items():
        assert out["y"][k]["S1"] == pytest.approx(v, abs=0.03)
        assert out["y"][k]["ST"] == pytest.approx(v, abs=0.03)
        assert out["y"][k]["S1_conf"] < 0.1


def test_seed_reproduces_exactly_and_another_seed_differs():
    raw = _config(
        {
            "support.E": {"dist": "normal", "mean": "60 MPa", "std": "6 MPa"},
            "support.thickness": {"dist": "uniform", "low": "1.9 mm", "high": "2.1 mm"},
        },
        sobol_base=8,
    )
    a = propagate(raw, samples=24, method="lhs", seed=5, progress=False).to_dict()
    b = propagate(raw, samples=24, method="lhs", seed=5, progress=False).to_dict()
    c = propagate(raw, samples=24, method="lhs", seed=6, progress=False).to_dict()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert a["quantities"]["f1_hz"]["mean"] != c["quantities"]["f1_hz"]["mean"]
    assert set(a["sobol"]["f1_hz"]) == {"support.E", "support.thickness"}


@pytest.mark.parametrize(
    "d, ref",
    [
        (Distribution("k", "normal", {"mean": 3.0, "std": 0.5}), stats.norm(3.0, 0.5)),
        (Distribution("k", "uniform", {"low": 1.0, "high": 4.0}), stats.uniform(1.0, 3.0)),
        (Distribution("k", "lognormal", {"median": 2.0, "sigma": 0.3}), stats.lognorm(0.3, scale=2.0)),
        (Distribution("k", "triangular", {"low": 0.0, "mode": 1.0, "high": 4.0}), stats.triang(0.25, 0.0, 4.0)),
    ],
)
def test_distributions_against_scipy(d, ref):
    assert d.mean == pytest.approx(ref.mean(), rel=1e-12)
    assert d.std == pytest.approx(ref.std(), rel=1e-12)
    u = sample_unit(4000, 1, "sobol", 3)[:, 0]
    x = d.ppf(u)
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3
    for method in ("mc", "lhs"):
        x = d.ppf(sample_unit(4000, 1, method, 3)[:, 0])
        assert abs(x.mean() - ref.mean()) < 5 * ref.std() / np.sqrt(4000)


def test_failure_probability_counts_the_limit():
    raw = _config(
        {"support.thickness": {"dist": "uniform", "low": "1 mm", "high": "3 mm"}},
        limits={"f1_hz": {"min": "68 Hz"}},
        sobol_base=0,
    )
    res = propagate(raw, samples=64, method="lhs", seed=2, outputs=("modes", "static"), progress=False)
    f1 = res.values["f1_hz"]
    assert res.failure["f1_hz < 68"] == pytest.approx(np.mean(f1 < 68.0), abs=0)
    assert 0 < res.failure["f1_hz < 68"] < 1
    strain = res.values["support_strain"]
    assert res.failure["support_strain > support_allowable_strain"] == pytest.approx(np.mean(strain > 0.1), abs=0)


def run_main(argv, capsys):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_and_plot(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("RBH_PROGRESS", "0")
    png = tmp_path / "u.png"
    code, out, err = run_main(
        [
            "uncertainty",
            "paper_uncertainty",
            "--samples",
            "32",
            "--sobol-base",
            "8",
            "--sampling",
            "sobol",
            "--json",
            "--plot",
            png,
        ],
        capsys,
    )
    assert code == 0, err
    info = json.loads(out)
    assert set(info["quantities"]["f1_hz"]) >= {"mean", "std", "p05", "p50", "p95"}
    assert set(info["sobol"]["f1_hz"]["support.E"]) == {"S1", "S1_conf", "ST", "ST_conf"}
    assert info["units"]["f1_hz"] == "Hz"
    assert "f1_hz < 60" in info["failure_probability"]
    assert png.stat().st_size > 1000


@pytest.mark.parametrize(
    "entry, field",
    [
        ({"dist": "gauss", "mean": "60 MPa", "std": "6 MPa"}, "dist"),
        ({"dist": "normal", "mean": "60 MPa", "std": "-6 MPa"}, "std"),
        ({"dist": "normal", "mean": "60 MPa"}, "std"),
        ({"dist": "uniform", "low": "2 mm", "high": "1 mm"}, "high"),
        ({"dist": "normal", "mean": "60 MPa", "std": "6 mm"}, "support.E"),
    ],
)
def test_bad_entries(tmp_path, capsys, entry, field):
    import tomllib  # noqa: F401  (the entry is written as TOML below)

    text = (
        rbh.config.resolve_config("paper")[0]
        + '\n[uncertainty]\n"support.E" = {'
        + ", ".join(f'{k} = "{v}"' for k, v in entry.items())
        + "}\n"
    )
    path = tmp_path / "c.toml"
    path.write_text(text)
    code, out, err = run_main(["uncertainty", path, "--samples", "4"], capsys)
    assert code == 2 and field in err and err.count("\n") == 1, err


def test_no_uncertainty_section(capsys):
    code, out, err = run_main(["uncertainty", "paper", "--samples", "4"], capsys)
    assert code == 2 and "uncertainty" in err


@pytest.mark.parametrize(
    "section, field",
    [
        ('sampels = 10\n"support.E" = {dist = "normal", mean = "60 MPa", std = "6 MPa"}', "uncertainty.sampels"),
        ('"support.Ee" = {dist = "normal", mean = "60 MPa", std = "6 MPa"}', "support.Ee"),
        ('method = "grid"\n"support.E" = {dist = "normal", mean = "60 MPa", std = "6 MPa"}', "uncertainty.method"),
    ],
)
def test_bad_settings_and_keys(tmp_path, capsys, section, field):
    path = tmp_path / "c.toml"
    path.write_text(rbh.config.resolve_config("paper")[0] + "\n[uncertainty]\n" + section + "\n")
    code, out, err = run_main(["uncertainty", path, "--samples", "4", "--sobol-base", "0"], capsys)
    assert code == 2 and err.startswith(f"rbh: error: {field}") and err.count("\n") == 1, err
