"""The lab-to-model chain on the command line: simulate-test -> estimate-frf -> fit."""

import csv
import json

import numpy as np
import pytest


def _one_line_error(r):
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("rbh: error:"), r.stderr
    assert "Traceback" not in r.stderr


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    """A simulated test of a 'true' machine (stiffer layer, more damping) — module-wide, made once."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import rbh

    d = tmp_path_factory.mktemp("sim")
    env = dict(os.environ, PYTHONPATH=str(Path(rbh.__file__).resolve().parents[1]), MPLBACKEND="Agg", RBH_PROGRESS="0")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "rbh",
            "simulate-test",
            "paper",
            "--out",
            "test",
            "--measure",
            "y_o,y_i",
            "--duration",
            "120 s",
            "--seed",
            "7",
            "--set",
            'support.area="6e-3 m^2"',
            "--set",
            "support.eta=0.15",
        ],
        cwd=d,
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    return d


@pytest.fixture(scope="module")
def frf_uff(sim):
    """estimate-frf on the simulated CSV: H1 FRFs with coherence in frf.uff (and a plot)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import rbh

    env = dict(os.environ, PYTHONPATH=str(Path(rbh.__file__).resolve().parents[1]), MPLBACKEND="Agg")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "rbh",
            "estimate-frf",
            str(sim / "test" / "time.csv"),
            "--force-channel",
            "force",
            "--response",
            "a_y_o,a_y_i",
            "--input-dof",
            "y_i",
            "--df",
            "0.25",
            "--out",
            "frf.uff",
            "--plot",
            "est.png",
        ],
        cwd=sim,
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert "H1 estimate" in r.stdout and (sim / "est.png").stat().st_size > 10_000
    return sim / "frf.uff"


def test_simulate_test_outputs(sim):
    out = sim / "test"
    with open(out / "time.csv") as fh:
        header = next(csv.reader(fh))
    assert header == ["t", "force", "a_y_o", "a_y_i"]
    truth = json.loads((out / "truth.json").read_text())
    assert truth["parameters"]["area"]["value"] == pytest.approx(6e-3)
    assert truth["parameters"]["eta"]["value"] == pytest.approx(0.15)
    assert truth["parameters"]["k_pu"]["unit"] == "N/m"
    assert truth["test"]["fs_hz"] == 1024 and truth["test"]["n_samples"] == 120 * 1024
    assert (out / "time.uff").stat().st_size > 0 and (out / "exact_frf.csv").is_file()


def test_estimate_then_fit_json(sim, frf_uff, cli, monkeypatch):
    monkeypatch.setenv("RBH_PROGRESS", "1")  # progress is asserted below, whatever the environment says
    r = cli(
        "fit",
        "paper",
        "frf.uff",
        "--params",
        "k_pu,eta,k_b,c_b",
        "--band",
        "5:400",
        "--plot",
        "fit.png",
        "--json",
        cwd=sim,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    truth = json.loads((sim / "test" / "truth.json").read_text())["parameters"]
    for name in ("k_pu", "eta", "k_b", "c_b"):
        p = d["params"][name]
        assert set(p) >= {"value", "stderr", "unit"}
        tol = 0.01 if name.startswith("k") else 0.05
        assert p["value"] == pytest.approx(truth[name]["value"], rel=tol), name
        assert p["unit"] == truth[name]["unit"]
    assert (sim / "fit.png").stat().st_size > 10_000
    assert "fit:" in r.stderr  # progress on stderr, JSON alone on stdout


def test_estimate_from_uff_time_records_and_csv_out(sim, cli):
    r = cli("estimate-frf", sim / "test" / "time.uff", "--out", "frf.csv", "--json", cwd=sim)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert [f["output"] for f in d["frfs"]] == ["y_o", "y_i"] and d["frfs"][0]["input"] == "y_i"
    r = cli("fit", "paper", "frf.csv", "--params", "k_pu,eta", "--band", "20:120", cwd=sim)
    assert r.returncode == 0, r.stderr
    assert "[[Variables]]" in r.stdout and "k_pu:" in r.stdout


def test_cli_bad_input(sim, frf_uff, cli, tmp_path):
    rows = list(csv.reader(open(sim / "test" / "time.csv")))[:20001]  # 20 s: enough to be refused quickly
    data = tmp_path / "small.csv"
    data.write_text("\n".join(",".join(r) for r in rows) + "\n")
    _one_line_error(cli("estimate-frf", data, "--force-channel", "nope", "--response", "a_y_o"))
    _one_line_error(cli("estimate-frf", data, "--force-channel", "force", "--response", "a_y_o", "--fs", "1000"))
    _one_line_error(cli("estimate-frf", data, "--force-channel", "force", "--response", "a_y_o", "--df", "0.0001"))
    r = cli("estimate-frf", data, "--force-channel", "force", "--response", "a_y_o", "--out", "x.txt")
    _one_line_error(r)
    # a record with a NaN is refused and nothing is written
    rows = rows[:5000]
    rows[100][2] = "nan"
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(",".join(r) for r in rows) + "\n")
    r = cli("estimate-frf", bad, "--force-channel", "force", "--response", "a_y_o", "--out", "o.uff")
    _one_line_error(r)
    assert "non-finite" in r.stderr and not (tmp_path / "o.uff").exists()
    # a UFF output needs model DOFs for the force
    r = cli("estimate-frf", data, "--force-channel", "force", "--response", "a_y_o", "--out", "o.uff")
    _one_line_error(r)
    assert not (tmp_path / "o.uff").exists()
    ok = frf_uff
    _one_line_error(cli("fit", "paper", ok, "--params", "E,area"))
    _one_line_error(cli("fit", "paper", ok, "--params", "k_pu", "--bounds", "k_pu=1e9:1e10"))
    _one_line_error(cli("fit", "paper", ok, "--params", "k_pu", "--band", "300:200"))
    _one_line_error(cli("fit", "paper", "missing.uff", "--params", "k_pu"))
    _one_line_error(cli("simulate-test", "paper", "--out", "s", "--band", "1:900"))
    _one_line_error(cli("simulate-test", "paper", "--out", "s", "--measure", "y_q"))
    assert not (tmp_path / "s").exists()


def test_uff_channels_with_different_sampling_rates_are_refused(cli, tmp_path):
    from rbh.io.uff import write_time_uff

    rng = np.random.default_rng(0)
    a = write_time_uff(
        tmp_path / "a.uff", {"force": rng.standard_normal(4096)}, 1024.0, {"force": "force"}, {"force": "y_i"}
    )
    b = write_time_uff(
        tmp_path / "b.uff", {"a_y_o": rng.standard_normal(4096)}, 1000.0, {"a_y_o": "acceleration"}, {"a_y_o": "y_o"}
    )
    (tmp_path / "both.uff").write_bytes(a.read_bytes() + b.read_bytes())
    r = cli("estimate-frf", "both.uff", "--df", "4")
    _one_line_error(r)
    assert "one sampling rate" in r.stderr


def test_flagged_fit_warns(sim, frf_uff, cli):
    r = cli("fit", "paper", "frf.uff", "--params", "k_pu,k_b,m_i,m_o,c_b", "--band", "5:30", "--json", cwd=sim)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["identified"] is False and d["reasons"]
    assert "rbh: warning: not identified" in r.stderr
