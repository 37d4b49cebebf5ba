"""``rbh equations``: formats, numeric substitution, errors."""

from __future__ import annotations

import pytest

from rbh.cli import main

from conftest import EXAMPLES


class _Result:
    def __init__(self, code, out, err):
        self.returncode, self.stdout, self.stderr = code, out, err


@pytest.fixture
def rbh(capsys, monkeypatch, tmp_path):
    """``rbh ARGS...`` in this process (the CLI is exercised as a subprocess in the first test)."""
    monkeypatch.chdir(tmp_path)

    def run(*args):
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        out = capsys.readouterr()
        return _Result(code, out.out, out.err)

    return run


def test_text_is_the_default_and_names_the_paper_equations(cli):
    r = cli("equations", "paper")
    assert r.returncode == 0, r.stderr
    for needle in (
        "(eq. 1)",
        "(eq. 2)",
        "(eq. 3)",
        "(eq. 4)",
        "(eq. 5)",
        "K_b = [[k_bx, 0], [0, k_by]]",
        "m_i*y_i'' + c_by*(y_i' - y_o') + k_by*(y_i - y_o) = Q + f_y_i",
        "k_bx + k_px",
    ):
        assert needle in r.stdout, needle


def test_numeric_latex_and_markdown(rbh):
    r = rbh("equations", "paper", "--numeric")
    assert r.returncode == 0 and "1.0833e+08" in r.stdout and "f_y_i + 9000" in r.stdout
    r = rbh("equations", EXAMPLES / "paper_extended.toml", "--latex")
    assert r.returncode == 0 and r"\begin{align*}" in r.stdout and "m_{r}" in r.stdout and "x_{c}" in r.stdout
    r = rbh("equations", "paper", "--markdown", "--full")
    assert r.returncode == 0 and "$$" in r.stdout and "k_{b,xy}" in r.stdout and "k_{b,yx}" in r.stdout


def test_rigid_support_has_two_coordinates(rbh):
    r = rbh("equations", "paper", "--set", "support.type=rigid", "--numeric")
    assert r.returncode == 0
    assert "2 DOFs" in r.stdout and "Fixed to the foundation: node(s) o" in r.stdout


def test_frequency_dependent_numeric_needs_a_frequency(rbh, tmp_path):
    cfg = tmp_path / "hyst.toml"
    cfg.write_text(
        (EXAMPLES / "paper.toml")
        .read_text()
        .replace('damping = "paper"', 'damping = "hysteretic"')
        .replace('c = "4926 N*s/m"', 'c = { f_hz = [0, 200], value = ["4 kN*s/m", "6 kN*s/m"] }')
    )
    r = rbh("equations", cfg, "--numeric")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "frequency" in r.stderr
    r = rbh("equations", cfg, "--numeric", "--frequency", "100 Hz")
    assert r.returncode == 0, r.stderr
    assert "5000" in r.stdout  # c_b interpolated at 100 Hz
    assert "6.53315e+06*I" in r.stdout and "hysteretic" in r.stdout  # complex k_pu (1 + i eta)
    r = rbh("equations", "paper", "--frequency", "10 Hz")
    assert r.returncode == 2 and "--frequency" in r.stderr


def test_output_file_and_bad_paths(cli, rbh, tmp_path):
    out = tmp_path / "eq.tex"
    r = cli("equations", "paper", "--latex", "--out", out)
    assert r.returncode == 0 and r.stdout == "" and r"\begin{align*}" in out.read_text()
    r = rbh("equations", "paper", "--out", tmp_path)
    assert r.returncode == 2 and "--out" in r.stderr
    r = rbh("equations", "paper", "--latex", "--text")
    assert r.returncode == 2
    r = rbh("equations", "nosuch.toml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
